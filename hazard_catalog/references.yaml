# Bibliography of the hazard catalog. Every `references:` list in the other catalog files
# names ids from this file. `source` says where the bibliographic data was taken from;
# `verified: false` until someone has checked it against the document itself.
schema_version: 1
references:
  - id: ISO12100
    title: Safety of machinery - General principles for design - Risk assessment and risk reduction
    citation: ISO 12100:2010. International Organization for Standardization, Geneva.
    year: 2010
    kind: standard
    source: standard's catalogue title as cited in public summaries
    verified: false
  - id: ISO10218-1
    title: Robots and robotic devices - Safety requirements for industrial robots - Part 1 - Robots
    citation: ISO 10218-1:2011. International Organization for Standardization, Geneva.
    year: 2011
    kind: standard
    source: standard's catalogue title as cited in public summaries
    verified: false
  - id: ISO10218-2
    title: >-
      Robots and robotic devices - Safety requirements for industrial robots - Part 2 -
      Robot systems and integration
    citation: >-
      ISO 10218-2:2011. International Organization for Standardization, Geneva (cited as
      Technical Report ISO 10218-2:2011 in Katranis et al. 2025).
    year: 2011
    kind: standard
    source: bibliography of Katranis et al. (ESREL 2025)
    verified: false
  - id: ISO10218-2025
    title: Robotics - Safety requirements (Part 1 - Industrial robots; Part 2 - Industrial robot applications and robot cells)
    citation: >-
      ISO 10218-1:2025 and ISO 10218-2:2025. International Organization for Standardization,
      Geneva. The revision merges the ISO/TS 15066 content into ISO 10218 and introduces
      robot classes.
    year: 2025
    kind: standard
    source: public summaries of the 2025 revision (ISO text not consulted)
    verified: false
  - id: ISO15066
    title: Robots and robotic devices - Collaborative robots
    citation: ISO/TS 15066:2016. International Organization for Standardization, Geneva.
    year: 2016
    kind: standard
    source: bibliography of Katranis et al. (ESREL 2025)
    verified: false
  - id: ISO13855
    title: >-
      Safety of machinery - Positioning of safeguards with respect to the approach speeds of
      parts of the human body
    citation: ISO 13855:2010. International Organization for Standardization, Geneva.
    year: 2010
    kind: standard
    source: standard's catalogue title as cited in public summaries
    verified: false
  - id: ISO13849-1
    title: Safety of machinery - Safety-related parts of control systems - Part 1 - General principles for design
    citation: >-
      ISO 13849-1:2015. International Organization for Standardization, Geneva (a 2023
      edition exists; the risk graph used here is the one described in public summaries).
    year: 2015
    kind: standard
    source: standard's catalogue title as cited in public summaries
    verified: false
  - id: ISO14121-2
    title: Safety of machinery - Risk assessment - Part 2 - Practical guidance and examples of methods
    citation: ISO/TR 14121-2:2012. International Organization for Standardization, Geneva.
    year: 2012
    kind: standard
    source: bibliography of Katranis et al. (ESREL 2025)
    verified: false
  - id: KATRANIS2025
    title: Dynamic Risk Assessment for Human-Robot Collaboration Using a Heuristics-based Approach
    citation: >-
      Katranis, G., Plahl, F., Grimstadt, J., Mamaev, I., Vock, S. and Morozov, A. (2025).
      Dynamic Risk Assessment for Human-Robot Collaboration Using a Heuristics-based
      Approach. European Safety and Reliability Conference (ESREL 2025).
    year: 2025
    kind: paper
    source: title block of the paper
    verified: false
  - id: KULIC2006
    title: Real-time safety for human-robot interaction
    citation: >-
      Kulić, D. and Croft, E. A. (2006). Real-time safety for human-robot interaction.
      Robotics and Autonomous Systems 54(1), 1-12.
    year: 2006
    kind: paper
    source: bibliography of Katranis et al. (ESREL 2025)
    verified: false
  - id: MARVEL2017
    title: Implementing speed and separation monitoring in collaborative robot workcells
    citation: >-
      Marvel, J. A. and Norcross, R. (2017). Implementing speed and separation monitoring in
      collaborative robot workcells. Robotics and Computer-Integrated Manufacturing 44,
      144-155.
    year: 2017
    kind: paper
    source: bibliography of Katranis et al. (ESREL 2025)
    verified: false
