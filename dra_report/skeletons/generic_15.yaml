# A minimal generic skeleton: 15 body keypoints (head, neck, shoulders, elbows, wrists, pelvis,
# hips, knees, ankles) plus the nose and the ears for the head forward rule. It has no hand and
# no foot keypoints, so hands and feet are not modelled: the forearm and shin capsules end at the
# wrist and the ankle. Use it for tests and for sources without hand keypoints; prefer a richer
# skeleton when contact with the hands matters.
#
# Capsule radii as in azure_kinect_32.yaml: rounded body dimensions of adults (circumference /
# (2 pi) or half a breadth, 95th percentile male where conservative), dimension definitions of
# ISO 7250-1, values from published summaries of DIN 33402-2; verified false.
schema_version: 1
name: generic_15
description: Generic 15-keypoint body skeleton with nose and ears (positions in metres)
source: >-
  Radii rounded from DIN 33402-2 / ISO 7250-1 body dimensions (circumferences and breadths,
  95th percentile male where that is conservative); verified: false
keypoints:
  - head
  - neck
  - left_shoulder
  - right_shoulder
  - left_elbow
  - right_elbow
  - left_wrist
  - right_wrist
  - pelvis
  - left_hip
  - right_hip
  - left_knee
  - right_knee
  - left_ankle
  - right_ankle
  - nose
  - left_ear
  - right_ear
limbs:
  - {name: torso, from: pelvis, to: neck, radius_m: 0.15, region: chest}
  - {name: pelvis_left, from: pelvis, to: left_hip, radius_m: 0.12, region: pelvis}
  - {name: pelvis_right, from: pelvis, to: right_hip, radius_m: 0.12, region: pelvis}
  - {name: neck, from: neck, to: head, radius_m: 0.06, region: neck}
  - {name: shoulder_left, from: neck, to: left_shoulder, radius_m: 0.07, region: back and shoulders}
  - {name: shoulder_right, from: neck, to: right_shoulder, radius_m: 0.07, region: back and shoulders}
  - {name: upper_arm_left, from: left_shoulder, to: left_elbow, radius_m: 0.05, region: upper arms and elbow joints}
  - {name: upper_arm_right, from: right_shoulder, to: right_elbow, radius_m: 0.05, region: upper arms and elbow joints}
  - {name: forearm_left, from: left_elbow, to: left_wrist, radius_m: 0.04, region: lower arms and wrist joints}
  - {name: forearm_right, from: right_elbow, to: right_wrist, radius_m: 0.04, region: lower arms and wrist joints}
  - {name: thigh_left, from: left_hip, to: left_knee, radius_m: 0.08, region: thighs and knees}
  - {name: thigh_right, from: right_hip, to: right_knee, radius_m: 0.08, region: thighs and knees}
  - {name: shin_left, from: left_knee, to: left_ankle, radius_m: 0.055, region: lower legs}
  - {name: shin_right, from: right_knee, to: right_ankle, radius_m: 0.055, region: lower legs}
  - {name: face, from: head, to: nose, radius_m: 0.05, region: face}
head:
  centre: head
  radius_m: 0.11
  region: skull and forehead
  # head.csv, when present, gives the head frame; this skeleton declares the REP 103 convention
  # (x forward, y left, z up). Without a quaternion the nose and ears give the direction.
  forward:
    rule: quaternion
    forward_axis: [1.0, 0.0, 0.0]
    fallback: {rule: keypoints, nose: nose, ears: [left_ear, right_ear]}
# What a floor-level safety laser scanner sees of a person (docs/method.md section 10): this
# skeleton has no foot keypoints, so the ankles, projected on the floor, stand for the feet.
floor_keypoints: [left_ankle, right_ankle]
