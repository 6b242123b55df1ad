schema_version: 1
name: collaboration_non_dangerous
description: UR10 brings a part and places it slowly in a shared fixture in front of the operator, then
  parks behind the fixture (in the operator's line of sight) and comes back to fetch it. The operator
  waits a step back while the robot places, watching it, steps in to work on the part once the robot is
  parked, and steps back before it returns.
scenario: collaboration
condition: non_dangerous
origin: synthetic
skeleton: azure_kinect_32
frame: robot_base
time_offset_s:
  robot: 0.0
  human: 0.0
source: 'synthetic: examples/make_scenes.py (seed 20250517); UR10 at 125 Hz (RTDE rate), Azure Kinect
  32-joint body model at 30 Hz, tracking noise 3 mm per axis; floor at z = -0.85 m; head direction from
  the keypoints (nose minus the midpoint of the ears)'
