schema_version: 1
name: coexistence_non_dangerous
description: UR10 sorts parts between two bins at moderate speed. The operator works at a bench outside
  the robot's reach, facing the robot, then walks to a second bench at a distance, glancing at the robot;
  on the way a shelf hides the operator from the camera for 0.6 s (a tracking gap longer than the interpolation
  tolerance).
scenario: coexistence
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
