# dra_report cell file, schema version 1: a UR10 (CB3) handing parts to an operator.
# Every value below is traced into the report; keys left out take the defaults the report names.
schema_version: 1
#
# The example cell with the what-if replay of docs/method.md section 9: the recorded robot path
# is re-timed with the speed limit enforced (V_max lowered to 0.75 m/s) and speed and separation
# monitoring, and the re-timed robot is assessed against the people as recorded. Compare it with
# the example cell:
#   dra-report compare examples/ur10_cell.yaml examples/ur10_cell_replay.yaml \
#     --scene examples/scenes/coexistence_dangerous --out out/replay
# The replay assumes that the people would not have reacted to the changed robot motion.

cell:
  id: CELL-UR10-A-REPLAY
  name: UR10 handover cell, what-if replay
  description: >-
    UR10 on a fixed pedestal hands machined parts to an operator standing at the
    front of the table; the operator also loads blanks into a fixture beside the robot.
  project: Example integration project
  assessor: Example Integrator GmbH
  revision: "1"
  status: draft
  # Collaborative operation (ISO/TS 15066): power and force limiting with speed and separation
  # monitoring; it decides which analysis fails a scene (PFL here, SSM informative).
  collaboration: [pfl, ssm]

robot:
  # The UR10 model shipped by the example-robot-data package; a path relative to this file
  # works too.
  urdf: package://example-robot-data/robots/ur_description/urdf/ur10_robot.urdf
  base_frame: base          # scene positions are given in this frame (z up)
  tcp_frame: tool0
  # Worst-case Stop Category 0 time at full extension, 10 kg, TCP speed limit 1.0 m/s
  # (UR10 CB3 manual, stopping time table).
  stopping_time_s: 0.45
  # reach_m: 1.30           # datasheet value; left out, the reach is derived from the URDF
  payload_kg: 10

limits:
  # V_min of the paper's Eq. 5: 250 mm/s at the TCP, the manual-mode (teaching) reduced
  # speed of ISO 10218-1:2011 (ISO 10218-2:2011 5.4.6.2; current editions
  # ISO 10218-1/-2:2025). The paper takes it as the speed below which the velocity hazard
  # is nil; it is not a collaborative speed limit.
  v_min_mps: 0.25
  v_max_mps: 0.75           # TCP speed limit of the configuration tried (1.0 recorded)

indicators:
  distance: {epsilon: 0.01}             # r_D(d_reach) = epsilon
  velocity: {beta: 0.75, point: closest}
  phh: {saturation_deg: 90}
  weights: {distance: 1, velocity: 1, phh: 2}
  gate: paper

thresholds:
  total: {warning: 0.5, critical: 0.8}
  distance: {warning: 0.5, critical: 0.8}
  velocity: {warning: 0.5, critical: 0.8}
  phh: {warning: 0.5, critical: 0.8}

geometry:
  robot: capsules

# The same safety configuration as examples/ur10_cell.yaml, with the TCP speed limit of this
# what-if (V_max 0.75 m/s) in normal mode: the replayed robot is checked against the zones too.
safety:
  zones:
    - id: outer_field               # a person within 1.6 m of the base: reduced mode
      circle: {center_m: [0.0, 0.0], radius_m: 1.6}
      detection_height_m: 0.15      # scan plane of the pedestal scanner
      response_time_s: 0.1          # scanner response time (data sheet)
      action: reduced
      speed_mps: 0.25               # the UR reduced-mode TCP speed limit
      switch_time_s: 0.5            # UR CB3: both limit sets accepted up to 0.5 s
    - id: protective_field          # side and rear of the robot: safeguard stop
      polygon_m: [[-0.3, 1.6], [1.6, 1.6], [1.6, -1.6], [-0.3, -1.6]]
      detection_height_m: 0.15
      response_time_s: 0.1
      action: stop                  # stopping time: robot.stopping_time_s
  limits:
    id: tcp_speed_limits            # UR safety system, normal and reduced mode
    normal_mps: 0.75
    reduced_mps: 0.25
    tolerance_mps: 0.05             # UR CB3 worst-case trueness of the TCP speed

replay:
  speed_limit: enforce      # slow the recorded path wherever its TCP speed exceeds V_max
  ssm:
    enabled: true           # stop and slow the robot by speed and separation monitoring
    ramp_m: 0.3             # full speed from S_p + 0.3 m on, linear down to 0 at S_p
    ramp_up_s: 0.5
    restart_delay_s: 0.5
