# ISO 12100:2010: the risk-assessment process and the hazard groups of Annex B (Table B.1).
# Taken from public summaries of the standard; the ISO text was not consulted, hence
# `verified: false` on every entry. Origins and consequences are the typical examples the
# summaries give, not the full lists of the standard.
schema_version: 1

groups:
  - id: ISO12100-B.1
    number: 1
    name: mechanical
    origins:
      - acceleration, deceleration
      - moving element approaching a fixed part
      - moving or rotating elements
      - sharp edges
      - falling objects
      - stored energy
      - gravity
    consequences:
      - crushing
      - shearing
      - cutting or severing
      - drawing-in or trapping
      - entanglement
      - friction or abrasion
      - impact
      - stabbing or puncture
      - being thrown
    references: [ISO12100]
    source: ISO 12100:2010 Annex B Table B.1, from public summaries
    verified: false
  - id: ISO12100-B.2
    number: 2
    name: electrical
    origins: [live parts, arcs, electrostatic phenomena, short circuits]
    consequences: [burns, shock, electrocution, fire]
    references: [ISO12100]
    source: ISO 12100:2010 Annex B Table B.1, from public summaries
    verified: false
  - id: ISO12100-B.3
    number: 3
    name: thermal
    origins: [hot or cold surfaces, flames, radiation from heat sources]
    consequences: [burns, scalds, frostbite, discomfort]
    references: [ISO12100]
    source: ISO 12100:2010 Annex B Table B.1, from public summaries
    verified: false
  - id: ISO12100-B.4
    number: 4
    name: noise
    origins: [moving parts, process noise, pneumatics]
    consequences: [hearing loss, tinnitus, loss of awareness, stress]
    references: [ISO12100]
    source: ISO 12100:2010 Annex B Table B.1, from public summaries
    verified: false
  - id: ISO12100-B.5
    number: 5
    name: vibration
    origins: [unbalanced parts, vibrating equipment]
    consequences: [discomfort, musculoskeletal disorders, vascular disorders]
    references: [ISO12100]
    source: ISO 12100:2010 Annex B Table B.1, from public summaries
    verified: false
  - id: ISO12100-B.6
    number: 6
    name: radiation
    origins: [ionising radiation, optical radiation (laser), electromagnetic fields]
    consequences: [burns, eye damage, skin damage]
    references: [ISO12100]
    source: ISO 12100:2010 Annex B Table B.1, from public summaries
    verified: false
  - id: ISO12100-B.7
    number: 7
    name: materials and substances
    origins: [dust, fumes, gases, fluids, biological agents]
    consequences: [poisoning, breathing difficulty, sensitisation, fire, explosion]
    references: [ISO12100]
    source: ISO 12100:2010 Annex B Table B.1, from public summaries
    verified: false
  - id: ISO12100-B.8
    number: 8
    name: ergonomic
    origins: [posture, effort, repetition, visibility, controls and displays, mental load]
    consequences: [musculoskeletal disorders, fatigue, stress, human error]
    references: [ISO12100]
    source: ISO 12100:2010 Annex B Table B.1, from public summaries
    verified: false
  - id: ISO12100-B.9
    number: 9
    name: environment
    origins: [temperature, moisture, lighting, electromagnetic disturbance]
    consequences: [slipping, falling, burns]
    references: [ISO12100]
    source: ISO 12100:2010 Annex B Table B.1, from public summaries
    verified: false
  - id: ISO12100-B.10
    number: 10
    name: combinations
    origins: [combinations of the above, e.g. repetitive activity with effort and heat]
    consequences: [dehydration, loss of awareness]
    references: [ISO12100]
    source: ISO 12100:2010 Annex B Table B.1, from public summaries
    verified: false

# The steps of the risk-assessment process, in order. Step numbers are this catalog's, not
# clause numbers of the standard.
process_steps:
  - id: ISO12100-STEP-1
    number: 1
    name: determination of the limits of the machinery
    description: >-
      Use limits (intended use, reasonably foreseeable misuse, operators), space limits
      (range of motion, shared workspace), time limits and other limits of the cell.
    items: []
    references: [ISO12100]
    source: ISO 12100:2010 risk-assessment process, from public summaries
    verified: false
  - id: ISO12100-STEP-2
    number: 2
    name: hazard identification
    description: >-
      Identify the hazards, hazardous situations and hazardous events over all phases and
      tasks; the Annex B groups serve as a checklist. dra_report supports this step with
      the hazard indicators and the HRC hazard entries they map to.
    items: []
    references: [ISO12100, KATRANIS2025]
    source: ISO 12100:2010 risk-assessment process, from public summaries
    verified: false
  - id: ISO12100-STEP-3
    number: 3
    name: risk estimation
    description: >-
      Estimate the risk of each hazardous situation from the severity of the possible harm
      and the probability of its occurrence (exposure, occurrence of the hazardous event,
      possibility of avoiding or limiting the harm).
    items:
      - risk matrix
      - risk graph
      - numerical scoring
      - hybrid methods
    references: [ISO12100, ISO14121-2]
    source: >-
      ISO 12100:2010 risk-assessment process; tools as listed for ISO/TR 14121-2:2012 in
      public summaries
    verified: false
  - id: ISO12100-STEP-4
    number: 4
    name: risk evaluation
    description: >-
      Decide whether risk reduction is required, i.e. whether the risk has been adequately
      reduced.
    items: []
    references: [ISO12100]
    source: ISO 12100:2010 risk-assessment process, from public summaries
    verified: false
  - id: ISO12100-STEP-5
    number: 5
    name: risk reduction
    description: >-
      Reduce the risk by the three-step method, in this order of priority; after each
      measure the process is repeated from hazard identification.
    items:
      - inherently safe design measures
      - safeguarding and complementary protective measures
      - information for use
    references: [ISO12100]
    source: ISO 12100:2010 three-step method, from public summaries
    verified: false
  - id: ISO12100-STEP-6
    number: 6
    name: documentation
    description: >-
      Record the limits, the hazards identified, the risk estimation and evaluation, the
      measures taken and the residual risk.
    items: []
    references: [ISO12100]
    source: ISO 12100:2010 risk-assessment process, from public summaries
    verified: false
