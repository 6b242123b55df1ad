# Formulas and limits of the standards that the method and the report use besides the body
# model: speed and separation monitoring (ISO/TS 15066), minimum distances (ISO 13855),
# reduced speed and robot classes (ISO 10218), the performance-level risk graph
# (ISO 13849-1). Values from public secondary sources; ISO texts not consulted.
#
# constants: name (unit in the name), value, unit, note. table: a plain lookup (text -> text).
schema_version: 1

facts:
  - id: ISO15066-SSM-SEPARATION
    title: Protective separation distance (speed and separation monitoring)
    statement: >-
      The robot must keep at least the protective separation distance S_p from the
      operator; dra_report can use S_p as d_min of the distance indicator.
    formula: "S_p(t0) = S_h + S_r + S_s + C + Z_d + Z_r"
    terms:
      S_h: "operator travel during robot reaction time plus stopping time: v_h (T_r + T_s)"
      S_r: "robot travel during its reaction time: v_r T_r"
      S_s: >-
        robot stopping distance during T_s (e.g. v_r T_s / 2 for constant deceleration, or
        the manufacturer's stopping-distance data)
      C: intrusion distance, how far a body part reaches before detection (ISO 13855)
      Z_d: position uncertainty of the sensing system
      Z_r: position uncertainty of the robot
    constants: []
    table: {}
    references: [ISO15066, ISO13855, MARVEL2017]
    source: ISO/TS 15066:2016 clause on speed and separation monitoring, from public summaries
    verified: false
  - id: ISO13855-HUMAN-SPEED
    title: Default human approach speed
    statement: Speed of the operator when it is not monitored.
    formula: null
    terms: {}
    constants:
      - {name: human_speed_mps, value: 1.6, unit: m/s, note: "v_h when not monitored"}
    table: {}
    references: [ISO13855, ISO15066]
    source: ISO 13855:2010, as cited for ISO/TS 15066 SSM in public summaries
    verified: false
  - id: ISO13855-MIN-DISTANCE
    title: Minimum distance of a protective device
    statement: >-
      Start with K = 2000 mm/s; if S > 500 mm, recompute with K = 1600 mm/s and keep that if
      it is still above 500 mm. C = 8 (d - 14) mm for a detection capability d <= 40 mm.
    formula: "S = K T + C"
    terms:
      S: minimum distance (mm)
      K: approach speed of the body (mm/s)
      T: overall stopping time of the system (s)
      C: intrusion distance (mm)
      d: detection capability of the protective device (mm)
    constants:
      - {name: approach_speed_first_mm_per_s, value: 2000, unit: mm/s, note: first try}
      - {name: approach_speed_second_mm_per_s, value: 1600, unit: mm/s, note: "when S > 500 mm"}
      - {name: switch_distance_mm, value: 500, unit: mm, note: "S above which K = 1600 mm/s is tried"}
      - {name: max_detection_capability_mm, value: 40, unit: mm, note: "limit of C = 8 (d - 14)"}
    table: {}
    references: [ISO13855]
    source: ISO 13855:2010, from public summaries
    verified: false
  - id: ISO13855-PARALLEL-APPROACH
    title: Minimum distance for a parallel approach
    statement: >-
      For a parallel approach K = 1600 mm/s and C = 1200 mm - 0.4 H, not below 850 mm,
      with H the height of the detection zone above the floor (mm).
    formula: "S = 1600 mm/s * T + (1200 mm - 0.4 H)"
    terms:
      H: height of the detection zone above the reference plane (mm)
    constants:
      - {name: approach_speed_mm_per_s, value: 1600, unit: mm/s, note: ""}
      - {name: min_intrusion_distance_mm, value: 850, unit: mm, note: "C is not below this"}
    table: {}
    references: [ISO13855]
    source: ISO 13855:2010, from public summaries
    verified: false
  - id: ISO10218-REDUCED-SPEED
    title: Reduced speed
    statement: >-
      Reduced speed limits the TCP speed; the paper uses it as V_min of the velocity
      indicator.
    formula: null
    terms: {}
    constants:
      - {name: reduced_speed_mps, value: 0.25, unit: m/s, note: "TCP at most 250 mm/s"}
    table: {}
    references: [ISO10218-1, ISO10218-2, KATRANIS2025]
    source: ISO 10218-1:2011; ISO 10218-2:2011 5.4.6.2; from public summaries
    verified: false
  - id: ISO10218-2025-ROBOT-CLASSES
    title: Robot classes of the 2025 revision
    statement: >-
      The 2025 revision merges the ISO/TS 15066 content into ISO 10218 and introduces robot
      classes: Class I robots have at most 10 kg payload, 50 N force and 250 mm/s speed;
      Class II robots are all others.
    formula: null
    terms: {}
    constants:
      - {name: class_i_max_payload_kg, value: 10, unit: kg, note: ""}
      - {name: class_i_max_force_n, value: 50, unit: N, note: ""}
      - {name: class_i_max_speed_mps, value: 0.25, unit: m/s, note: ""}
    table: {}
    references: [ISO10218-2025]
    source: public summaries of ISO 10218-1/-2:2025
    verified: false
  - id: ISO13849-1-RISK-GRAPH
    title: Risk graph for the required performance level PLr
    statement: >-
      S1 slight / S2 serious injury; F1 seldom / F2 frequent exposure; P1 avoidance possible
      / P2 scarcely possible. The table maps each path to PLr a..e.
    formula: null
    terms:
      S: severity of injury (S1 slight, S2 serious)
      F: frequency or duration of exposure (F1 seldom, F2 frequent)
      P: possibility of avoiding the hazard (P1 possible, P2 scarcely possible)
    constants: []
    table:
      S1F1P1: a
      S1F1P2: b
      S1F2P1: b
      S1F2P2: c
      S2F1P1: c
      S2F1P2: d
      S2F2P1: d
      S2F2P2: e
    references: [ISO13849-1]
    source: ISO 13849-1 risk graph, from public summaries
    verified: false
