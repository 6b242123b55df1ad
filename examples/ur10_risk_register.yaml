# dra_report risk register, schema version 2: the risk assessment (ISO 12100) of the UR10
# handover cell of ur10_cell.yaml (docs/formats.md section 4, docs/method.md section 8).
#
# Each situation (task, hazard) gets an initial risk, which sets PLr: S from the hazard's kind
# of contact at the task's unrestricted speed (unrestricted_speed_mps, else the cell's V_max of
# 1.0 m/s), F from frequency_per_hour x exposure_s (given below for the tasks without a
# recording, measured from the scenes for the others), P from the unrestricted speed and the
# attention in the recordings. The recordings (examples/scenes, all synthetic) show the
# residual risk. Verdicts wait for the validation results recorded at the end of the file.
#
# Hazards are ids of the hazard catalog (hazard_catalog/hrc_hazards.yaml). That catalog holds
# the hazards of human-robot collaboration (mechanical, and the ergonomic and attention hazards
# of the shared work); the other ISO 12100 Annex B groups are covered by the integrator's
# general machine risk assessment RA-CELL-UR10-A-GEN or declared not relevant, in
# hazard_groups at the end of the file.
schema_version: 2

register:
  id: RA-UR10-A
  title: Risk assessment of the UR10 handover cell (collaborative operation)
  cell: CELL-UR10-A
  machinery: >-
    UR10 (CB3) on a fixed pedestal with a pneumatic two-jaw gripper, a table with the
    handover position at its front edge, a part fixture beside the robot, a safety laser
    scanner on the pedestal, an emergency stop button and a reset button at the operator
    station.
  revision: "1"

# ISO 12100:2010 5.3: limits of the machinery.
limits:
  intended_use: >-
    The robot picks machined aluminium housings (up to 6 kg; gripper and part together at
    most the 10 kg payload) from the infeed on the left of the table and hands them to one
    operator at the front of the table, or places them in the shared fixture for the operator
    to deburr; the operator takes the part by hand. Collaborative operation by power and force
    limiting in the shared workspace, with speed reduced and the robot stopped by the safety
    laser scanner as a person approaches.
  # Each misuse leads to the situations it is assessed in; an item without situations is an
  # open item before sign-off (the last one is not assessed yet).
  foreseeable_misuse:
    - description: The operator stands inside the robot's reach while waiting for the handover instead of at the marked waiting position.
      situations:
        - {task: T-HANDOVER, hazard: HRC-IMPACT-HAND}
        - {task: T-HANDOVER, hazard: HRC-IMPACT-HEAD}
    - description: The operator takes the part without looking at the robot (talking to a colleague, looking at a phone or a tablet).
      situations:
        - {task: T-HANDOVER, hazard: HRC-INATTENTION}
        - {task: T-HANDOVER, hazard: HRC-CLAMP-HAND}
    - description: The operator reaches into the fixture while the robot is still placing the part.
      situations:
        - {task: T-FIXTURE, hazard: HRC-CLAMP-HAND}
    - description: The operator leans over the fixture to look at a part while the robot approaches.
      situations:
        - {task: T-FIXTURE, hazard: HRC-IMPACT-HEAD}
    - description: A colleague walks along the table edge inside the robot's reach instead of on the marked walkway.
      situations:
        - {task: T-BENCH, hazard: HRC-SEPARATION}
        - {task: T-BENCH, hazard: HRC-IMPACT-TRUNK}
    - description: A second person restarts the robot from the teach pendant while someone clears a jam at the gripper.
      situations:
        - {task: T-FAULT, hazard: HRC-UNEXPECTED-START}
    - A trolley is parked in the scanner's field, so that the robot stops repeatedly and the operator is tempted to change the field configuration.
  use:
    - "Operating modes: automatic operation (normal-mode limits; reduced mode while a person is in the scanner's outer field) and teaching in reduced mode with freedrive; no other mode."
    - Operation by instructed machine operators, one at the handover station per shift; teaching and fault finding by setters; maintenance by the plant's UR-trained technicians; installation, commissioning and decommissioning by the integrator.
    - "Parts: machined aluminium housings, deburred edges, at room temperature; no sharp-edged, hot or oily parts."
    - "Personal protective equipment in the cell: safety shoes (S1P or better); no gloves that can be caught in the gripper."
  space:
    - Robot on a fixed pedestal at the back of the table; reach 1.3 m; the shared workspace is the front half of the table (handover position) and the fixture on the right of the robot.
    - Operator station in front of the table, at 0.8 m from the handover position; a bench on the right of the robot and a walkway along the table edge, partly inside the robot's reach.
    - "Safety laser scanner on the pedestal, 150 mm above the floor: outer field 1.6 m around the robot base (reduced mode), protective field at the side and rear (bench, walkway; safeguard stop); field borders marked on the floor."
    - Controller cabinet and main switch outside the robot's reach, at the rear access of the cell.
  time:
    - Two 8-hour shifts a day, 5 days a week; cycle time about 2 minutes per part.
    - Gripper jaws replaced every 500 h of operation; robot inspection per the UR service manual every 6 months.
    - Safety functions tested after every change of the safety configuration or of the scanner fields, and at least once a year.
    - Cell planned for 8 years of production, then decommissioned or rebuilt.

persons:
  - id: operator
    role: operator
    description: Machine operators of the production line, one per shift at the handover station.
    training: >-
      Instruction on the cell before first use and yearly (operating instructions, residual
      risks, emergency stop, reset after a stop, what to report); recorded in the training
      register of the line.
  - id: setter
    role: maintenance
    description: Setters and maintenance technicians of the plant (teaching, fault finding, cleaning of the gripper, maintenance).
    training: >-
      UR robot training (programming, freedrive, safety configuration read-only), the cell's
      maintenance instructions and the site lockout procedure; electrical work only by
      qualified electricians.
  - id: integrator
    role: other
    description: Commissioning engineers of the integrator (transport on site, installation, commissioning, decommissioning).
    training: UR certified training including the safety configuration; qualified for electrical work; the integrator's commissioning procedure.
  - id: passer_by
    role: other
    description: Other persons of the plant passing the cell on the walkway (colleagues, accompanied visitors).
    training: General site safety instruction only; visitors are accompanied.

# ISO 12100:2010 5.4: the tasks of every life-cycle phase.
tasks:
  - id: T-TRANSPORT
    name: Bring the packed robot arm, controller and pedestal into the hall and unpack them
    phase: transport
    description: Arm in its transport packaging, lifted with the hall crane and a sling at the designated points; joints braked, never released during transport.
    persons: [integrator]
    frequency_per_hour: 0
    unrestricted_speed_mps: 0       # the arm is unpowered, moved by the crane
    exposure_s: 3600
    scenes: []
    hazards: [HRC-CLAMP-HAND]
  - id: T-INSTALL
    name: Mount the robot on the pedestal, connect it, set the safety configuration and the scanner fields, and run the first test cycles
    phase: installation_and_commissioning
    persons: [integrator]
    frequency_per_hour: 0
    exposure_s: 14400         # about 4 h of commissioning near the moving robot
    scenes: []
    hazards: [HRC-CLAMP-HAND, HRC-UNEXPECTED-START, HRC-HIGH-SPEED]
  - id: T-TEACH
    name: Teach the pick, handover and fixture positions for a new part
    phase: setting_and_teaching
    description: Freedrive and jogging from the teach pendant in reduced mode, the setter standing next to the gripper.
    persons: [setter]
    frequency_per_hour: 0.025
    exposure_s: 900           # a quarter of an hour of jogging and freedrive per new part
    scenes: []
    hazards: [HRC-CLAMP-HAND, HRC-IMPACT-HEAD, HRC-UNEXPECTED-START]
  - id: T-HANDOVER
    name: Take the finished part from the gripper at the handover position
    phase: operation
    description: >-
      Recorded twice with the same robot motion: as instructed (the operator waits outside the
      reach and watches the TCP) and with foreseeable misuse (inside the reach throughout,
      head turned away, taking the part without looking).
    persons: [operator]
    frequency_per_hour: 30
    scenes: [handover_dangerous, handover_non_dangerous]
    hazards:
      - HRC-IMPACT-HAND
      - HRC-CLAMP-HAND
      - HRC-IMPACT-ARM
      - HRC-IMPACT-HEAD
      - HRC-INATTENTION
      - HRC-DROPPED-PAYLOAD
      - HRC-ERGONOMICS
  - id: T-FIXTURE
    name: Deburr the part in the shared fixture while the robot places and fetches parts
    phase: operation
    description: >-
      Recorded as instructed (the operator steps back while the robot places, works once it
      is parked) and with foreseeable misuse (reaching in while the robot places, looking at a
      tablet while it approaches).
    persons: [operator]
    frequency_per_hour: 20
    scenes: [collaboration_dangerous, collaboration_non_dangerous]
    hazards:
      - HRC-CLAMP-HAND
      - HRC-IMPACT-HAND
      - HRC-CLAMP-ARM
      - HRC-IMPACT-HEAD
      - HRC-INATTENTION
      - HRC-HIGH-SPEED
  - id: T-BENCH
    name: Work at the bench beside the robot and walk to the second bench while the robot sorts parts
    phase: operation
    description: >-
      Recorded as instructed (outside the reach, on the walkway) and with foreseeable misuse
      (back to the robot at the bench, walking along the table edge inside the reach while
      looking at a phone).
    persons: [operator, passer_by]
    frequency_per_hour: 6
    scenes: [coexistence_dangerous, coexistence_non_dangerous]
    hazards:
      - HRC-IMPACT-TRUNK
      - HRC-IMPACT-ARM
      - HRC-IMPACT-HEAD
      - HRC-HIGH-SPEED
      - HRC-SEPARATION
  - id: T-CLEAN
    name: Remove chips from the gripper jaws and the fixture
    phase: cleaning
    description: Once per shift, with the robot in a safeguard stop at its home position; brush and vacuum cleaner, no compressed air.
    persons: [setter, operator]
    frequency_per_hour: 0.125
    exposure_s: 300
    scenes: []
    hazards: [HRC-CLAMP-HAND, HRC-UNEXPECTED-START]
  - id: T-MAINT
    name: Replace the gripper jaws and inspect the robot
    phase: maintenance
    description: Every 500 h of operation (jaws) and every 6 months (inspection per the UR service manual), with the cell locked out.
    persons: [setter]
    frequency_per_hour: 0.002
    exposure_s: 3600
    scenes: []
    hazards: [HRC-UNEXPECTED-START, HRC-CLAMP-HAND]
  - id: T-FAULT
    name: Clear a part jammed in the gripper or the fixture after a protective stop
    phase: fault_finding
    description: About every 2 hours; the setter opens the gripper with its manual release while holding the part, then moves the robot home in freedrive.
    persons: [setter]
    frequency_per_hour: 0.5
    exposure_s: 180
    scenes: []
    hazards: [HRC-UNEXPECTED-START, HRC-CLAMP-HAND, HRC-DROPPED-PAYLOAD]
  - id: T-DECOMMISSION
    name: Disconnect and dismount the robot, pack it for transport
    phase: decommissioning
    persons: [integrator]
    frequency_per_hour: 0
    unrestricted_speed_mps: 0       # the arm is unpowered, moved by the crane
    exposure_s: 3600
    scenes: []
    hazards: [HRC-CLAMP-HAND]

# ISO 13849-1 safety functions. The UR CB3 safety functions are certified PL d, category 3
# (robot certificate); the functions built with the scanner and the external buttons are
# designed for PL d and computed in SISTEMA, but not yet validated on the cell.
safety_functions:
  - id: SF-FORCE
    name: TCP force limit (UR safety system)
    kind: power_and_force_limiting
    description: Force at the TCP limited to 150 N in normal mode and 120 N in reduced mode; a violation stops the robot (stop category 0).
    pl_achieved: d
    category: 3
    evidence: UR CB3 safety system, EN ISO 13849-1 PL d category 3 (TÜV certificate of the robot); safety configuration checksum recorded in the commissioning log.
  - id: SF-SPEED
    name: TCP speed limit (UR safety system)
    kind: speed_limit
    description: TCP speed limited to 1.0 m/s in normal mode and 0.25 m/s in reduced mode; a violation stops the robot (stop category 0).
    pl_achieved: d
    category: 3
    evidence: UR CB3 safety system, EN ISO 13849-1 PL d category 3 (TÜV certificate of the robot); safety configuration checksum recorded in the commissioning log.
  - id: SF-MOMENTUM
    name: Momentum and power limits (UR safety system)
    kind: power_and_force_limiting
    description: Robot momentum limited to 25 kg m/s and power to 300 W in normal mode, 10 kg m/s and 200 W in reduced mode.
    pl_achieved: d
    category: 3
    evidence: UR CB3 safety system, EN ISO 13849-1 PL d category 3 (TÜV certificate of the robot); safety configuration checksum recorded in the commissioning log.
  - id: SF-SSM
    name: Speed reduction and safeguard stop by the safety laser scanner
    kind: separation_monitoring
    description: >-
      Type 3 safety laser scanner (IEC 61496-3) on the pedestal. A person in the outer field
      (1.6 m around the robot base) switches the robot to reduced mode; a person in the
      protective field at the side and rear (sized to the protective separation distance)
      triggers a safeguard stop (stop category 2).
    pl_achieved: d
    category: 3
    evidence: SISTEMA project ur10_handover_cell.ssm (scanner PL d per the manufacturer's data, UR safeguard-stop and reduced-mode inputs PL d category 3); field configuration report pending.
  - id: SF-RESTART
    name: Restart interlock after a safeguard stop
    kind: restart_interlock
    description: After a safeguard stop the robot resumes only when the reset button outside the protective field, with a view of the whole cell, is pressed and released (safeguard reset input).
    pl_achieved: d
    category: 3
    evidence: SISTEMA project ur10_handover_cell.ssm; wiring per drawing E-101 sheet 4.
  - id: SF-ESTOP
    name: Emergency stop
    kind: emergency_stop
    description: Emergency stop buttons on the teach pendant and at the operator station, on the controller's emergency stop input (stop category 1).
    pl_achieved: d
    category: 3
    evidence: UR CB3 certificate (pendant button and controller input); external button wired dual-channel per drawing E-101 sheet 3, wiring test pending.

# ISO 12100:2010 6.1: the three-step method. `tasks` restricts a measure to some tasks.
measures:
  - id: M-01
    kind: inherently_safe_design
    description: >-
      Handover position 0.35 m in front of the table edge at chest height with free space
      around it, so that the hand cannot be trapped against the table or the fixture; the
      robot approaches it from above and from the side, never towards the operator's head.
    hazards: [HRC-CLAMP-HAND, HRC-IMPACT-HEAD]
    tasks: [T-HANDOVER]
    evidence: Layout drawing L-001 rev. B; robot program handover_v3 reviewed.
  - id: M-02
    kind: inherently_safe_design
    description: Gripper jaws with rounded edges (radius at least 5 mm) and padded outer faces; gripping force limited to 80 N by the gripper's pressure regulator.
    hazards: [HRC-IMPACT-HAND, HRC-CLAMP-HAND, HRC-IMPACT-ARM]
    tasks: [T-HANDOVER, T-FIXTURE, T-TEACH, T-FAULT]
    evidence: Gripper data sheet; jaws and regulator setting inspected at commissioning.
  - id: M-03
    kind: inherently_safe_design
    description: Programmed TCP speed at most 0.25 m/s in the last 0.5 m before the handover and the fixture positions.
    hazards: [HRC-IMPACT-HAND, HRC-IMPACT-ARM, HRC-HIGH-SPEED]
    tasks: [T-HANDOVER, T-FIXTURE]
    evidence: Program review pending; the recordings show higher speeds near the operator.
  - id: M-04
    kind: inherently_safe_design
    description: The gripper keeps the part on loss of air (pilot-operated check valves); the manual release opens the jaws only while its button is held.
    hazards: [HRC-DROPPED-PAYLOAD]
    tasks: [T-HANDOVER, T-FAULT]
    evidence: Pneumatic diagram P-002; tested at commissioning by venting the supply with a part gripped.
  - id: M-05
    kind: safeguarding
    description: Power and force limiting set in the UR safety configuration (force 150 N normal, 120 N reduced mode).
    safety_function: SF-FORCE
    hazards: [HRC-IMPACT-HAND, HRC-CLAMP-HAND, HRC-IMPACT-ARM, HRC-CLAMP-ARM, HRC-IMPACT-TRUNK]
    tasks: [T-HANDOVER, T-FIXTURE, T-BENCH]
    evidence: Safety configuration report, checksum in the commissioning log.
  - id: M-06
    kind: safeguarding
    description: Momentum and power limits set in the UR safety configuration (25 kg m/s and 300 W normal, 10 kg m/s and 200 W reduced mode).
    safety_function: SF-MOMENTUM
    hazards: [HRC-IMPACT-HAND, HRC-IMPACT-ARM, HRC-IMPACT-TRUNK]
    tasks: [T-HANDOVER, T-FIXTURE, T-BENCH]
    evidence: Safety configuration report, checksum in the commissioning log.
  - id: M-07
    kind: safeguarding
    description: TCP speed limit set in the UR safety configuration (1.0 m/s normal, 0.25 m/s reduced mode).
    safety_function: SF-SPEED
    hazards: [HRC-HIGH-SPEED, HRC-IMPACT-HAND, HRC-IMPACT-ARM, HRC-IMPACT-TRUNK, HRC-DROPPED-PAYLOAD]
    tasks: [T-HANDOVER, T-FIXTURE, T-BENCH]
    evidence: Safety configuration report, checksum in the commissioning log.
  - id: M-08
    kind: safeguarding
    description: Safety laser scanner with the outer field (reduced mode) and the protective field at the side and rear (safeguard stop); field borders marked on the floor.
    safety_function: SF-SSM
    hazards: [HRC-SEPARATION, HRC-HIGH-SPEED, HRC-IMPACT-HEAD, HRC-IMPACT-TRUNK, HRC-INATTENTION]
    tasks: [T-HANDOVER, T-FIXTURE, T-BENCH]
    evidence: Field configuration file ur10_cell_fields; validation on the cell pending.
  - id: M-09
    kind: safeguarding
    description: Freedrive and jogging only in reduced mode, selected with a key switch on the reduced-mode input; the setter carries the teach pendant.
    safety_function: SF-FORCE
    hazards: [HRC-CLAMP-HAND, HRC-IMPACT-HEAD]
    tasks: [T-TEACH]
    evidence: Commissioning checklist item 12 (reduced-mode limits active with the key switch).
  - id: M-10
    kind: safeguarding
    description: Reset button outside the protective field with a view of the whole cell; no restart after a safeguard stop without reset.
    safety_function: SF-RESTART
    hazards: [HRC-UNEXPECTED-START]
    tasks: [T-CLEAN, T-FAULT]
  - id: M-11
    kind: safeguarding
    description: Emergency stop buttons on the teach pendant and at the operator station (complementary protective measure).
    safety_function: SF-ESTOP
    hazards: [HRC-UNEXPECTED-START]
    tasks: [T-INSTALL, T-TEACH, T-CLEAN, T-FAULT]
  - id: M-12
    kind: safeguarding
    description: Lockable main switch of the controller and lockable exhaust valve of the gripper's air supply; every person working in the cell puts their own padlock on both.
    hazards: [HRC-UNEXPECTED-START, HRC-CLAMP-HAND]
    tasks: [T-MAINT]
    evidence: Main switch and valve fitted; lockout procedure LO-UR10-A to be written and trained.
  - id: M-13
    kind: information_for_use
    description: >-
      Operating instructions, marking and training: wait at the marked position, take the
      part only when the robot has stopped at the handover position, keep the hands off the
      gripper jaws, watch the robot while it moves in the shared workspace, do not reach into
      or lean over the fixture while the robot places.
    hazards: [HRC-IMPACT-HAND, HRC-CLAMP-HAND, HRC-INATTENTION, HRC-IMPACT-HEAD]
    tasks: [T-HANDOVER, T-FIXTURE]
    evidence: Operating instructions BA-UR10-A draft; instruction of the operators to be recorded.
  - id: M-14
    kind: information_for_use
    description: Walkway outside the robot's reach marked on the floor; sign at the bench "do not enter the marked robot area while the robot runs".
    hazards: [HRC-SEPARATION, HRC-IMPACT-TRUNK]
    tasks: [T-BENCH]
  - id: M-15
    kind: information_for_use
    description: Maintenance, cleaning and fault-finding instructions (lockout procedure, freedrive only with the pendant in hand, manual brake release only with the arm supported, hold the part before the manual release of the gripper).
    hazards: [HRC-UNEXPECTED-START, HRC-CLAMP-HAND, HRC-DROPPED-PAYLOAD]
    tasks: [T-MAINT, T-FAULT, T-CLEAN]
  - id: M-16
    kind: information_for_use
    description: Transport, mounting and dismounting per the UR hardware installation manual (arm lifted with a hoist and sling at the designated points, never by hand; two persons; brakes not released).
    hazards: [HRC-CLAMP-HAND]
    tasks: [T-TRANSPORT, T-INSTALL, T-DECOMMISSION]
  - id: M-17
    kind: information_for_use
    description: >-
      Commissioning procedure: first cycles in reduced mode, nobody inside the scanner's outer
      field while the robot runs at full speed, safety configuration and fields checked before
      the first automatic cycle.
    hazards: [HRC-HIGH-SPEED, HRC-UNEXPECTED-START]
    tasks: [T-INSTALL]
  - id: M-18
    kind: inherently_safe_design
    description: >-
      Handover position at the operator's elbow height (1.05 m above the floor, adjustable
      table) and at most 0.45 m in front of the operator station, so that the part is taken
      without bending or reaching (ISO 14738).
    hazards: [HRC-ERGONOMICS]
    tasks: [T-HANDOVER]

# Hand estimates of S, F or P where the rules cannot give one, each with its justification
# (printed in the report as the source of the value). With the arm unpowered (v_u = 0) P
# would need a recording of the person's attention.
estimates:
  - task: T-HANDOVER
    hazard: HRC-ERGONOMICS
    severity:
      value: S1
      justification: >-
        Taking a part of at most 2 kg at a fixed position strains the shoulder and back at worst;
        the strain is reversible once the position is adjusted (no indicator rates posture).
    frequency:
      value: F2
      justification: >-
        30 handovers per hour, the whole shift: frequent exposure.
    avoidance:
      value: P1
      justification: >-
        The operator chooses the posture and can step closer or wait; nothing forces the reach
        within a short time.
  - task: T-TRANSPORT
    hazard: HRC-CLAMP-HAND
    avoidance:
      value: P1
      justification: >-
        The arm is unpowered and braked; it moves only as the crane lifts it, slowly and in
        full view of the two persons, who keep their hands off the sling points while it moves.
  - task: T-DECOMMISSION
    hazard: HRC-CLAMP-HAND
    avoidance:
      value: P1
      justification: >-
        The arm is unpowered and braked once disconnected; it moves only as the crane lifts it,
        slowly and in full view of the two persons.

# Situations whose risk rests on measures that are not safety functions (ISO 12100 6.3.5.4
# isolation and lockout; transport by crane with the arm unpowered): PLr is informative, the
# verdict follows the validation of these measures.
reduced_by_measures:
  - task: T-HANDOVER
    hazard: HRC-ERGONOMICS
    measures: [M-18]
    justification: >-
      An ergonomic hazard is reduced by the design of the work position, not by a safety
      function: PLr is informative, the verdict follows the check of the handover position.
  - task: T-MAINT
    hazard: HRC-UNEXPECTED-START
    measures: [M-12, M-15]
    justification: >-
      The cell is isolated and locked out (main switch and air exhaust valve, a personal
      padlock per person) before any work: no energy can start the robot, so no safety
      function of the control system is relied on.
  - task: T-MAINT
    hazard: HRC-CLAMP-HAND
    measures: [M-12, M-15]
    justification: >-
      With the cell locked out the robot cannot move and the gripper has no air: the jaws are
      changed by hand with the arm braked.
  - task: T-TRANSPORT
    hazard: HRC-CLAMP-HAND
    measures: [M-16]
    justification: The arm is unpowered and braked during transport; lifting by crane per the UR installation manual.
  - task: T-DECOMMISSION
    hazard: HRC-CLAMP-HAND
    measures: [M-16]
    justification: The arm is disconnected and braked before it is dismounted; lifting by crane per the UR installation manual.

residual_risks:
  - hazard: HRC-IMPACT-HAND
    tasks: [T-HANDOVER, T-FIXTURE]
    description: >-
      Transient contact of the hand with the gripper or the part at up to 0.25 m/s in reduced
      mode remains possible; it is tolerable only if the force and pressure measurements on
      the cell stay below the ISO/TS 15066 limits.
    information_for_use: >-
      Operating instructions: the robot may touch the hand during the handover; take the part
      only when the robot has stopped at the handover position and report every contact that
      hurts.
  - hazard: HRC-CLAMP-HAND
    tasks: [T-HANDOVER, T-FIXTURE]
    description: Fingers between the gripper jaws, or between the part and the fixture, can be squeezed by the gripping force (80 N) when the gripper closes.
    information_for_use: Pinch-point pictogram on the gripper; operating instructions - never reach between the jaws or into the fixture while the robot is there.
  - hazard: HRC-INATTENTION
    tasks: [T-HANDOVER, T-FIXTURE]
    description: The robot cannot tell whether the operator watches it; an inattentive operator relies on the force and speed limits alone.
    information_for_use: Training - watch the robot while it moves in the shared workspace; no phone, tablet or conversation during the handover.
  - hazard: HRC-IMPACT-HEAD
    tasks: [T-FIXTURE]
    description: Leaning over the fixture brings the head into the robot's path; transient contact with the head is not permitted and no safety function limits it to a tolerable value.
    information_for_use: Operating instructions and sign at the fixture - do not lean over the fixture while the robot moves.
  - hazard: HRC-DROPPED-PAYLOAD
    tasks: [T-HANDOVER, T-FAULT]
    description: A part of up to 6 kg can fall on the feet when the operator takes it or when a jam is cleared.
    information_for_use: Safety shoes (S1P or better) required in the cell; hold the part before pressing the gripper's manual release.
  - hazard: HRC-UNEXPECTED-START
    tasks: [T-MAINT, T-FAULT, T-CLEAN]
    description: A restart by a second person remains possible when the lockout procedure or the reset rule is not followed.
    information_for_use: Maintenance instructions - personal padlock on the main switch and on the air exhaust valve before any work at the gripper; the person who resets checks that the cell is empty.

# The test protocol's results (the validation plan of the report, section 7, lists every
# item with its id): a measure, a safety function or a plan item (VP-...). The latest result
# of an id counts. What has no result here is still open.
validation_results:
  - id: SF-FORCE
    result: passed
    date: 2026-12-10
    by: A. Example
    evidence: UR CB3 safety system certificate (PL d, cat. 3); force limits in the safety configuration report, checksum in the commissioning log.
  - id: SF-SPEED
    result: passed
    date: 2026-12-10
    by: A. Example
    evidence: UR CB3 safety system certificate (PL d, cat. 3); speed limits in the safety configuration report, checksum in the commissioning log.
  - id: SF-MOMENTUM
    result: passed
    date: 2026-12-10
    by: A. Example
    evidence: UR CB3 safety system certificate (PL d, cat. 3); momentum and power limits in the safety configuration report.
  - id: M-01
    result: passed
    date: 2026-12-10
    by: A. Example
    evidence: Layout drawing L-001 rev. B; robot program handover_v3 reviewed.
  - id: M-02
    result: passed
    date: 2026-12-10
    by: A. Example
    evidence: Gripper data sheet; jaws and regulator setting inspected at commissioning.
  - id: M-04
    result: passed
    date: 2026-12-10
    by: A. Example
    evidence: Pneumatic diagram P-002; tested at commissioning by venting the supply with a part gripped.
  - id: M-05
    result: passed
    date: 2026-12-10
    by: A. Example
    evidence: Safety configuration report, checksum in the commissioning log.
  - id: M-06
    result: passed
    date: 2026-12-10
    by: A. Example
    evidence: Safety configuration report, checksum in the commissioning log.
  - id: M-07
    result: passed
    date: 2026-12-10
    by: A. Example
    evidence: Safety configuration report, checksum in the commissioning log.
  - id: M-09
    result: passed
    date: 2026-12-10
    by: A. Example
    evidence: Commissioning checklist item 12 (reduced-mode limits active with the key switch).
  - id: M-16
    result: passed
    date: 2026-12-08
    by: A. Example
    evidence: Transport and mounting per the UR hardware installation manual, recorded in the installation log.

# Residual risks accepted by name, date and justification (none yet): an approved sign-off
# needs every situation adequately reduced or listed here.
accepted_risks: []

# ISO 12100:2010 Annex B: every hazard group with its disposition. Groups with situations above
# are assessed here; the rest are covered by the general machine risk assessment or are not
# relevant, with the reason.
hazard_groups:
  - group: ISO12100-B.1
    covered_by:
      id: RA-CELL-UR10-A-GEN
      revision: "2"
      title: General machine risk assessment of the cell (pneumatics, lifting, the table and fixture edges)
  - group: ISO12100-B.2
    covered_by:
      id: RA-CELL-UR10-A-GEN
      revision: "2"
      title: General machine risk assessment of the cell (controller cabinet, cabling, 230 V supply)
  - group: ISO12100-B.3
    not_relevant: No hot or cold surfaces or media in the cell; the parts arrive at room temperature, the motors stay below 60 degC (UR data sheet).
  - group: ISO12100-B.4
    covered_by:
      id: RA-CELL-UR10-A-GEN
      revision: "2"
      title: General machine risk assessment of the cell (noise of the gripper exhaust valve and the deburring tool)
  - group: ISO12100-B.5
    covered_by:
      id: RA-CELL-UR10-A-GEN
      revision: "2"
      title: General machine risk assessment of the cell (hand-arm vibration of the deburring tool)
  - group: ISO12100-B.6
    not_relevant: The only source of radiation is the safety laser scanner, laser class 1 (eye-safe under all conditions of use, scanner data sheet); no welding or UV curing.
  - group: ISO12100-B.7
    covered_by:
      id: RA-CELL-UR10-A-GEN
      revision: "2"
      title: General machine risk assessment of the cell (aluminium chips and dust from deburring, gripper lubricant)
  - group: ISO12100-B.9
    covered_by:
      id: RA-CELL-UR10-A-GEN
      revision: "2"
      title: General machine risk assessment of the cell (lighting of the work positions, hall climate)
  - group: ISO12100-B.10
    covered_by:
      id: RA-CELL-UR10-A-GEN
      revision: "2"
      title: General machine risk assessment of the cell (combinations, e.g. noise masking the robot's approach)

sign_off:
  status: draft
  prepared_by:
    name: A. Example
    role: Safety engineer, Example Integrator GmbH
    date: 2026-12-14
  reviewed_by:
    role: Head of safety engineering, Example Integrator GmbH
  approved_by:
    role: Plant manager (operator of the cell)
