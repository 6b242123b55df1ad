schema_version: 1
name: handover_dangerous
description: UR10 picks a part on the left of the table, brings it to the operator in front of the robot,
  waits, retracts and picks the next part (identical robot motion in both handover scenes). The operator
  stands inside the robot's reach from the start, talks to a colleague behind them (head turned away from
  the robot), takes the part without looking and puts it down beside the robot's pick position, keeping
  a hand on it.
scenario: handover
condition: dangerous
origin: synthetic
skeleton: azure_kinect_32
frame: robot_base
time_offset_s:
  robot: 0.0
  human: 0.0
source: 'synthetic: examples/make_scenes.py (seed 20250517); UR10 at 125 Hz (RTDE rate), Azure Kinect
  32-joint body model at 30 Hz, tracking noise 3 mm per axis; floor at z = -0.85 m; head direction from
  the keypoints (nose minus the midpoint of the ears)'
