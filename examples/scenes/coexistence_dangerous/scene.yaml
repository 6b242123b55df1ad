schema_version: 1
name: coexistence_dangerous
description: UR10 sorts parts between two bins at full speed. The operator works at a bench beside the
  robot with their back to it, then walks past the robot along the table edge, inside its reach, looking
  at a phone, to a second bench.
scenario: coexistence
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
