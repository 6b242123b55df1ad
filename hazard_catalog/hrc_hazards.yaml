# Hazards of human-robot collaboration that dra_report's indicators give evidence of.
#
#   iso12100_group  id of an ISO 12100 Annex B group (iso12100_groups.yaml)
#   indicators      the indicators whose exceedance is evidence of the hazard:
#                   distance, velocity, phh, total, and the ISO/TS 15066 violations ssm
#                   (closer than the protective separation distance S_p while the robot
#                   moves) and pfl (contact unavoidable above the permissible contact speed
#                   v_PFL of the body region). An empty list means that no indicator
#                   shows the hazard; the entry is listed in the report for the assessor
#                   to check by other means and never appears in the exceedance table.
#   body_regions    ISO/TS 15066 body regions (body_model.yaml) at which the closest body
#                   part of an exceedance must lie for the entry to apply, or `any`
#   references      ids from references.yaml
#   contact         the kind of body contact, which decides the severity S of the initial risk
#                   (docs/method.md section 8): transient (impact: S2 if the unrestricted
#                   speed exceeds v_PFL of a region), quasi_static (clamping, crushing: S2 if
#                   it exceeds v_QS), none (no body contact of its own: `severity` below)
#   severity        S1 or S2, only for contact none, with `severity_source` (why)
#   design_measures inherently-safe-design options (ISO 12100 6.2) that remove or reduce the
#                   hazard without a safety function; the report names them when no safety
#                   function of the register can reach the situation's PLr
#
# An exceedance of indicator I whose closest body part lies in region R maps to every entry
# that lists I and lists R (or `any`). Entries are evidence-based but not exhaustive: the
# assessor completes the hazard identification (ISO 12100) for the cell.
schema_version: 1

hazards:
  # ---- impact: transient contact of the moving robot with a body region -------------------
  - id: HRC-IMPACT-HEAD
    title: Impact of the robot on the head or face
    iso12100_group: ISO12100-B.1
    description: >-
      The moving robot, its tool or its payload strikes the skull, forehead or face. ISO/TS
      15066 does not permit transient contact with these regions: the application must
      prevent it.
    indicators: [distance, velocity, total, ssm, pfl]
    body_regions: [skull and forehead, face]
    consequences: [impact, head injury, eye injury]
    references: [ISO15066, ISO12100, KATRANIS2025]
    source: ISO/TS 15066:2016 Annex A (transient contact not permitted); ISO 12100 Annex B group 1
    verified: false
    contact: transient
    design_measures:
      - Lay out the tasks so that the robot, its tool and payload can never reach the head's height or position (transient contact with the head is not permitted)
      - Separate the person from the robot's path at head height by a fixed guard or by the layout (ISO 13857 safety distances)
  - id: HRC-IMPACT-NECK
    title: Impact of the robot on the neck
    iso12100_group: ISO12100-B.1
    description: The moving robot, its tool or its payload strikes the neck (transient contact).
    indicators: [distance, velocity, total, ssm, pfl]
    body_regions: [neck]
    consequences: [impact, contusion]
    references: [ISO15066, ISO12100]
    source: ISO/TS 15066:2016 Annex A body model; ISO 12100 Annex B group 1
    verified: false
    contact: transient
    design_measures:
      - Lay out the tasks so that the robot's path never crosses the region's position (keep the motion away from where the person stands, sits or reaches)
      - Limit the robot's speed inherently (lighter robot or tool, lower maximum joint speeds in the program) so that v_u stays below the region's permissible contact speed
      - Pad and round the tool and payload (larger contact area, softer surfaces)
  - id: HRC-IMPACT-TRUNK
    title: Impact of the robot on the trunk
    iso12100_group: ISO12100-B.1
    description: >-
      The moving robot, its tool or its payload strikes the back, shoulders, chest, abdomen
      or pelvis (transient contact).
    indicators: [distance, velocity, total, ssm, pfl]
    body_regions: [back and shoulders, chest, abdomen, pelvis]
    consequences: [impact, contusion]
    references: [ISO15066, ISO12100]
    source: ISO/TS 15066:2016 Annex A body model; ISO 12100 Annex B group 1
    verified: false
    contact: transient
    design_measures:
      - Lay out the tasks so that the robot's path never crosses the region's position (keep the motion away from where the person stands, sits or reaches)
      - Limit the robot's speed inherently (lighter robot or tool, lower maximum joint speeds in the program) so that v_u stays below the region's permissible contact speed
      - Pad and round the tool and payload (larger contact area, softer surfaces)
  - id: HRC-IMPACT-ARM
    title: Impact of the robot on the arm
    iso12100_group: ISO12100-B.1
    description: >-
      The moving robot, its tool or its payload strikes the upper arm, elbow, forearm or
      wrist (transient contact).
    indicators: [distance, velocity, total, ssm, pfl]
    body_regions: [upper arms and elbow joints, lower arms and wrist joints]
    consequences: [impact, contusion]
    references: [ISO15066, ISO12100]
    source: ISO/TS 15066:2016 Annex A body model; ISO 12100 Annex B group 1
    verified: false
    contact: transient
    design_measures:
      - Lay out the tasks so that the robot's path never crosses the region's position (keep the motion away from where the person stands, sits or reaches)
      - Limit the robot's speed inherently (lighter robot or tool, lower maximum joint speeds in the program) so that v_u stays below the region's permissible contact speed
      - Pad and round the tool and payload (larger contact area, softer surfaces)
  - id: HRC-IMPACT-HAND
    title: Impact of the robot on the hand or fingers
    iso12100_group: ISO12100-B.1
    description: >-
      The moving robot, its tool or its payload strikes the hand or fingers (transient
      contact), typically while the operator reaches into the shared workspace or takes a
      part from the gripper.
    indicators: [distance, velocity, total, ssm, pfl]
    body_regions: [hands and fingers]
    consequences: [impact, contusion]
    references: [ISO15066, ISO12100, KATRANIS2025]
    source: ISO/TS 15066:2016 Annex A body model; ISO 12100 Annex B group 1
    verified: false
    contact: transient
    design_measures:
      - Lay out the tasks so that the robot's path never crosses the region's position (keep the motion away from where the person stands, sits or reaches)
      - Limit the robot's speed inherently (lighter robot or tool, lower maximum joint speeds in the program) so that v_u stays below the region's permissible contact speed
      - Pad and round the tool and payload (larger contact area, softer surfaces)
  - id: HRC-IMPACT-LEG
    title: Impact of the robot on the leg
    iso12100_group: ISO12100-B.1
    description: >-
      The moving robot, its tool or its payload strikes the thigh, knee or lower leg
      (transient contact).
    indicators: [distance, velocity, total, ssm, pfl]
    body_regions: [thighs and knees, lower legs]
    consequences: [impact, contusion]
    references: [ISO15066, ISO12100]
    source: ISO/TS 15066:2016 Annex A body model; ISO 12100 Annex B group 1
    verified: false
    contact: transient
    design_measures:
      - Lay out the tasks so that the robot's path never crosses the region's position (keep the motion away from where the person stands, sits or reaches)
      - Limit the robot's speed inherently (lighter robot or tool, lower maximum joint speeds in the program) so that v_u stays below the region's permissible contact speed
      - Pad and round the tool and payload (larger contact area, softer surfaces)

  # ---- clamping: quasi-static contact, body region trapped against a fixed part ----------
  - id: HRC-CLAMP-HEAD
    title: Clamping or crushing of the head or face
    iso12100_group: ISO12100-B.1
    description: >-
      The head or face is trapped between the robot (tool, payload) and a fixed part of the
      cell or between robot links (quasi-static contact).
    indicators: [distance, total, ssm, pfl]
    body_regions: [skull and forehead, face]
    consequences: [crushing, head injury]
    references: [ISO15066, ISO12100]
    source: ISO/TS 15066:2016 quasi-static contact; ISO 12100 Annex B group 1 (moving element approaching a fixed part)
    verified: false
    contact: quasi_static
    design_measures:
      - Keep clearances of at least the ISO 13854 minimum gaps between the robot, its tool and payload and every fixed part (table, fixture, wall) in the shared workspace
      - Move the fixture or handover position so that the region cannot be trapped (free space around it, no fixed part behind it)
      - Limit the robot's speed inherently so that v_u stays below the region's quasi-static contact speed v_QS
  - id: HRC-CLAMP-NECK
    title: Clamping or crushing of the neck
    iso12100_group: ISO12100-B.1
    description: >-
      The neck is trapped between the robot (tool, payload) and a fixed part of the cell or
      between robot links (quasi-static contact).
    indicators: [distance, total, ssm, pfl]
    body_regions: [neck]
    consequences: [crushing]
    references: [ISO15066, ISO12100]
    source: ISO/TS 15066:2016 quasi-static contact; ISO 12100 Annex B group 1 (moving element approaching a fixed part)
    verified: false
    contact: quasi_static
    design_measures:
      - Keep clearances of at least the ISO 13854 minimum gaps between the robot, its tool and payload and every fixed part (table, fixture, wall) in the shared workspace
      - Move the fixture or handover position so that the region cannot be trapped (free space around it, no fixed part behind it)
      - Limit the robot's speed inherently so that v_u stays below the region's quasi-static contact speed v_QS
  - id: HRC-CLAMP-TRUNK
    title: Clamping or crushing of the trunk
    iso12100_group: ISO12100-B.1
    description: >-
      The back, shoulders, chest, abdomen or pelvis is trapped between the robot (tool,
      payload) and a fixed part of the cell such as a table, fixture or wall (quasi-static
      contact).
    indicators: [distance, total, ssm, pfl]
    body_regions: [back and shoulders, chest, abdomen, pelvis]
    consequences: [crushing]
    references: [ISO15066, ISO12100]
    source: ISO/TS 15066:2016 quasi-static contact; ISO 12100 Annex B group 1 (moving element approaching a fixed part)
    verified: false
    contact: quasi_static
    design_measures:
      - Keep clearances of at least the ISO 13854 minimum gaps between the robot, its tool and payload and every fixed part (table, fixture, wall) in the shared workspace
      - Move the fixture or handover position so that the region cannot be trapped (free space around it, no fixed part behind it)
      - Limit the robot's speed inherently so that v_u stays below the region's quasi-static contact speed v_QS
  - id: HRC-CLAMP-ARM
    title: Clamping or crushing of the arm
    iso12100_group: ISO12100-B.1
    description: >-
      The upper arm, elbow, forearm or wrist is trapped between the robot (tool, payload)
      and a fixed part of the cell or between robot links (quasi-static contact).
    indicators: [distance, total, ssm, pfl]
    body_regions: [upper arms and elbow joints, lower arms and wrist joints]
    consequences: [crushing, shearing]
    references: [ISO15066, ISO12100]
    source: ISO/TS 15066:2016 quasi-static contact; ISO 12100 Annex B group 1 (moving element approaching a fixed part)
    verified: false
    contact: quasi_static
    design_measures:
      - Keep clearances of at least the ISO 13854 minimum gaps between the robot, its tool and payload and every fixed part (table, fixture, wall) in the shared workspace
      - Move the fixture or handover position so that the region cannot be trapped (free space around it, no fixed part behind it)
      - Limit the robot's speed inherently so that v_u stays below the region's quasi-static contact speed v_QS
  - id: HRC-CLAMP-HAND
    title: Clamping or crushing of the hand or fingers
    iso12100_group: ISO12100-B.1
    description: >-
      The hand or fingers are trapped between the robot, its gripper or payload and a fixed
      part, a workpiece or between robot links (quasi-static contact), e.g. during a
      handover or while loading a fixture.
    indicators: [distance, total, ssm, pfl]
    body_regions: [hands and fingers]
    consequences: [crushing, shearing, drawing-in or trapping]
    references: [ISO15066, ISO12100]
    source: ISO/TS 15066:2016 quasi-static contact; ISO 12100 Annex B group 1 (moving element approaching a fixed part)
    verified: false
    contact: quasi_static
    design_measures:
      - Keep clearances of at least the ISO 13854 minimum gaps between the robot, its tool and payload and every fixed part (table, fixture, wall) in the shared workspace
      - Move the fixture or handover position so that the region cannot be trapped (free space around it, no fixed part behind it)
      - Limit the robot's speed inherently so that v_u stays below the region's quasi-static contact speed v_QS
  - id: HRC-CLAMP-LEG
    title: Clamping or crushing of the leg
    iso12100_group: ISO12100-B.1
    description: >-
      The thigh, knee or lower leg is trapped between the robot (tool, payload) and a fixed
      part of the cell (quasi-static contact).
    indicators: [distance, total, ssm, pfl]
    body_regions: [thighs and knees, lower legs]
    consequences: [crushing]
    references: [ISO15066, ISO12100]
    source: ISO/TS 15066:2016 quasi-static contact; ISO 12100 Annex B group 1 (moving element approaching a fixed part)
    verified: false
    contact: quasi_static
    design_measures:
      - Keep clearances of at least the ISO 13854 minimum gaps between the robot, its tool and payload and every fixed part (table, fixture, wall) in the shared workspace
      - Move the fixture or handover position so that the region cannot be trapped (free space around it, no fixed part behind it)
      - Limit the robot's speed inherently so that v_u stays below the region's quasi-static contact speed v_QS

  # ---- situations that are not tied to one body region ------------------------------------
  - id: HRC-SEPARATION
    title: Operator inside the protective separation distance
    iso12100_group: ISO12100-B.1
    description: >-
      A body part is closer to the moving robot than the minimum separation (d_min, from the
      stopping time or the ISO/TS 15066 protective separation distance): the robot may not
      be able to stop before contact.
    indicators: [distance, total, ssm]
    body_regions: [any]
    consequences: [impact, crushing]
    references: [ISO15066, ISO13855, MARVEL2017, KATRANIS2025]
    source: ISO/TS 15066:2016 speed and separation monitoring; Katranis et al. 2025 (distance indicator)
    verified: false
    contact: none
    severity: S2
    severity_source: "A person inside the protective separation distance of a robot that cannot stop before contact can suffer an impact at full speed: serious injury (ISO/TS 15066 5.5.4)"
    design_measures:
      - Lay out the cell so that the person's work positions lie outside the robot's reach plus the protective separation distance
  - id: HRC-INATTENTION
    title: Operator not watching the robot
    iso12100_group: ISO12100-B.8
    description: >-
      The operator's head is turned away from the robot's end effector, so the operator
      cannot see the robot coming and cannot avoid a contact; an otherwise safe motion
      becomes hazardous through human behaviour.
    indicators: [phh, total]
    body_regions: [any]
    consequences: [human error, impact, crushing]
    references: [KATRANIS2025, ISO12100]
    source: Katranis et al. 2025 (PHH indicator, handover case study); ISO 12100 Annex B group 8 (visibility, mental load)
    verified: false
    contact: none
    severity: S2
    severity_source: "Inattention removes the possibility of avoidance; the contact it leads to can be an impact at full speed: serious injury assumed (ISO 12100 5.5.2, possibility of avoidance)"
    design_measures:
      - Place the person's work position so that the robot's working area lies in their field of view
  - id: HRC-HIGH-SPEED
    title: Robot moving fast near the operator
    iso12100_group: ISO12100-B.1
    description: >-
      The robot moves above the reduced speed (250 mm/s) near the operator, possibly
      towards them: higher impact energy and longer stopping distance.
    indicators: [velocity, total, pfl]
    body_regions: [any]
    consequences: [impact, crushing]
    references: [ISO10218-1, ISO10218-2, ISO15066, KULIC2006, KATRANIS2025]
    source: ISO 10218-1/-2:2011 reduced speed; Kulić and Croft 2006; Katranis et al. 2025 (velocity indicator)
    verified: false
    contact: none
    severity: S2
    severity_source: "Above the reduced speed (250 mm/s) an impact or a crushing can exceed the ISO/TS 15066 limits: serious injury assumed (ISO 10218-2)"
    design_measures:
      - Limit the robot's speed inherently (lower maximum joint speeds in the program, lighter robot) near the person's work positions
  - id: HRC-DROPPED-PAYLOAD
    title: Payload dropped or thrown by the fast-moving robot
    iso12100_group: ISO12100-B.1
    description: >-
      A robot moving fast might drop or throw the object held by its gripper, even while it
      moves away from the operator.
    indicators: [velocity]
    body_regions: [any]
    consequences: [impact, crushing]
    references: [KATRANIS2025, ISO12100]
    source: Katranis et al. 2025 (section on the velocity indicator); ISO 12100 Annex B group 1 (falling objects)
    verified: false
    contact: none
    severity: S2
    severity_source: "A falling or thrown part of up to the robot's payload can cause fractures of the foot or impact injuries: serious injury (ISO 12100 Annex B, falling objects)"
    design_measures:
      - Grippers that keep the part on loss of energy (self-locking jaws, check valves)
      - Robot paths that never carry the part over a person's work position
  - id: HRC-UNEXPECTED-START
    title: Unexpected start-up or restart of the robot
    iso12100_group: ISO12100-B.1
    description: >-
      The robot starts, or restarts after a protective stop, while the operator is inside
      the collaborative workspace and does not expect it. The indicators cannot tell a
      restart from a planned motion: check the restart conditions of the cell.
    indicators: []
    body_regions: [any]
    consequences: [impact, crushing]
    references: [ISO12100, ISO10218-2]
    source: ISO 12100:2010 (unexpected start-up); ISO 10218-2:2011 (restart after protective stop), from public summaries
    verified: false
    contact: none
    severity: S2
    severity_source: "An unexpected start at normal-mode speed with a person at the tool can cause serious injury (ISO 12100, unexpected start-up; ISO 14118)"
    design_measures:
      - Isolation and energy dissipation by lockable devices (ISO 12100 6.3.5.4, ISO 14118)
  # ---- ergonomic: ISO 12100 Annex B group 8 ------------------------------------------------
  - id: HRC-ERGONOMICS
    title: Awkward posture or repeated reach at a shared work position
    iso12100_group: ISO12100-B.8
    description: >-
      The person takes or places parts at a height or distance set by the robot's positions:
      bending, reaching or twisting many times per shift strains the back, shoulders and arms.
      The recordings show the posture but no indicator rates it: estimate it by hand.
    indicators: []
    body_regions: [any]
    consequences: [musculoskeletal disorders, fatigue]
    references: [ISO12100]
    source: ISO 12100:2010 Annex B group 8 (posture, repetitive activity), from public summaries
    verified: false
    contact: none
    severity: S1
    severity_source: "Strain of posture or repetition leads to slight, normally reversible injury when the work position is adjusted (ISO 12100 Annex B, ergonomic hazards)"
    design_measures:
      - Set the handover and fixture positions to the person's working height and within a forearm's reach (ISO 14738 work positions)
