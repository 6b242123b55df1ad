schema_version: 1
name: collaboration_dangerous
description: UR10 brings a part at full speed and places it in a shared fixture in front of the operator,
  waits briefly close to it and comes back to fetch it. The operator stands at the fixture throughout,
  reaches in while the robot is still placing, looks at a tablet on the left while the robot approaches,
  and pulls the hands out only when the robot is back at the fixture.
scenario: collaboration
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
