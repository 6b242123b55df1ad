# Azure Kinect Body Tracking SDK skeleton: the 32 joints in the SDK's order (k4abt_joint_id_t).
#
# Capsule radii: rounded body dimensions of adults, radius = circumference / (2 pi) or half a
# breadth, leaning to the larger (95th percentile male) figures so that the capsule encloses the
# body part (the separation distance is then never overestimated). Dimension definitions follow
# ISO 7250-1; values are from published summaries of DIN 33402-2 (German adults 18-65), not from
# a licensed copy of the standard: verified false.
#
# Head forward direction: the SDK gives every joint an orientation quaternion, but docs/formats.md
# does not document which axis of the HEAD joint points forward, so the geometric rule (nose minus the
# midpoint of the ears) is the one used. Switch to `rule: quaternion` once the axis is verified.
schema_version: 1
name: azure_kinect_32
description: Azure Kinect Body Tracking SDK, 32 joints (positions converted to metres)
source: >-
  Radii rounded from DIN 33402-2 / ISO 7250-1 body dimensions (circumferences and breadths,
  95th percentile male where that is conservative); verified: false
keypoints:
  - PELVIS
  - SPINE_NAVEL
  - SPINE_CHEST
  - NECK
  - CLAVICLE_LEFT
  - SHOULDER_LEFT
  - ELBOW_LEFT
  - WRIST_LEFT
  - HAND_LEFT
  - HANDTIP_LEFT
  - THUMB_LEFT
  - CLAVICLE_RIGHT
  - SHOULDER_RIGHT
  - ELBOW_RIGHT
  - WRIST_RIGHT
  - HAND_RIGHT
  - HANDTIP_RIGHT
  - THUMB_RIGHT
  - HIP_LEFT
  - KNEE_LEFT
  - ANKLE_LEFT
  - FOOT_LEFT
  - HIP_RIGHT
  - KNEE_RIGHT
  - ANKLE_RIGHT
  - FOOT_RIGHT
  - HEAD
  - NOSE
  - EYE_LEFT
  - EAR_LEFT
  - EYE_RIGHT
  - EAR_RIGHT
limbs:
  # Torso: chest depth about 0.25 m, chest breadth about 0.33 m -> 0.15 m.
  - {name: lower_spine, from: PELVIS, to: SPINE_NAVEL, radius_m: 0.15, region: abdomen}
  - {name: middle_spine, from: SPINE_NAVEL, to: SPINE_CHEST, radius_m: 0.15, region: chest}
  - {name: upper_spine, from: SPINE_CHEST, to: NECK, radius_m: 0.14, region: chest}
  # Pelvis: hip breadth about 0.38 m; the hip joints lie about 0.09 m either side of the pelvis.
  - {name: pelvis_left, from: PELVIS, to: HIP_LEFT, radius_m: 0.12, region: pelvis}
  - {name: pelvis_right, from: PELVIS, to: HIP_RIGHT, radius_m: 0.12, region: pelvis}
  # Neck circumference about 0.40 m -> 0.06 m.
  - {name: neck, from: NECK, to: HEAD, radius_m: 0.06, region: neck}
  # Shoulder girdle: the SDK's clavicle joints hang off SPINE_CHEST.
  - {name: clavicle_left, from: SPINE_CHEST, to: CLAVICLE_LEFT, radius_m: 0.07, region: back and shoulders}
  - {name: shoulder_left, from: CLAVICLE_LEFT, to: SHOULDER_LEFT, radius_m: 0.07, region: back and shoulders}
  - {name: clavicle_right, from: SPINE_CHEST, to: CLAVICLE_RIGHT, radius_m: 0.07, region: back and shoulders}
  - {name: shoulder_right, from: CLAVICLE_RIGHT, to: SHOULDER_RIGHT, radius_m: 0.07, region: back and shoulders}
  # Upper arm circumference about 0.32 m -> 0.05 m.
  - {name: upper_arm_left, from: SHOULDER_LEFT, to: ELBOW_LEFT, radius_m: 0.05, region: upper arms and elbow joints}
  - {name: upper_arm_right, from: SHOULDER_RIGHT, to: ELBOW_RIGHT, radius_m: 0.05, region: upper arms and elbow joints}
  # Forearm circumference 0.29 m (largest) to 0.18 m (wrist) -> 0.04 m.
  - {name: forearm_left, from: ELBOW_LEFT, to: WRIST_LEFT, radius_m: 0.04, region: lower arms and wrist joints}
  - {name: forearm_right, from: ELBOW_RIGHT, to: WRIST_RIGHT, radius_m: 0.04, region: lower arms and wrist joints}
  # Hand breadth at the metacarpals about 0.09 m -> 0.045 m; fingers and thumb a little thinner.
  - {name: hand_left, from: WRIST_LEFT, to: HAND_LEFT, radius_m: 0.045, region: hands and fingers}
  - {name: fingers_left, from: HAND_LEFT, to: HANDTIP_LEFT, radius_m: 0.04, region: hands and fingers}
  - {name: thumb_left, from: WRIST_LEFT, to: THUMB_LEFT, radius_m: 0.025, region: hands and fingers}
  - {name: hand_right, from: WRIST_RIGHT, to: HAND_RIGHT, radius_m: 0.045, region: hands and fingers}
  - {name: fingers_right, from: HAND_RIGHT, to: HANDTIP_RIGHT, radius_m: 0.04, region: hands and fingers}
  - {name: thumb_right, from: WRIST_RIGHT, to: THUMB_RIGHT, radius_m: 0.025, region: hands and fingers}
  # Thigh circumference about 0.60 m (top) to 0.40 m (knee) -> 0.08 m.
  - {name: thigh_left, from: HIP_LEFT, to: KNEE_LEFT, radius_m: 0.08, region: thighs and knees}
  - {name: thigh_right, from: HIP_RIGHT, to: KNEE_RIGHT, radius_m: 0.08, region: thighs and knees}
  # Calf circumference about 0.39 m, ankle about 0.25 m -> 0.055 m.
  - {name: shin_left, from: KNEE_LEFT, to: ANKLE_LEFT, radius_m: 0.055, region: lower legs}
  - {name: shin_right, from: KNEE_RIGHT, to: ANKLE_RIGHT, radius_m: 0.055, region: lower legs}
  # Foot breadth about 0.10 m -> 0.05 m. ISO/TS 15066 Annex A has no foot region; the nearest
  # one, lower legs, stands for it.
  - {name: foot_left, from: ANKLE_LEFT, to: FOOT_LEFT, radius_m: 0.05, region: lower legs}
  - {name: foot_right, from: ANKLE_RIGHT, to: FOOT_RIGHT, radius_m: 0.05, region: lower legs}
  # Face: from the head centre to the nose tip, in front of the skull sphere.
  - {name: face, from: HEAD, to: NOSE, radius_m: 0.05, region: face}
head:
  # Head length about 0.20 m, breadth about 0.16 m: a 0.11 m sphere around the HEAD joint.
  centre: HEAD
  radius_m: 0.11
  region: skull and forehead
  forward: {rule: keypoints, nose: NOSE, ears: [EAR_LEFT, EAR_RIGHT]}
# What a floor-level safety laser scanner sees of a person (docs/method.md section 10): the
# ankles and feet, projected on the floor. A person leaning over a zone with the feet outside
# it is not in the zone.
floor_keypoints: [ANKLE_LEFT, FOOT_LEFT, ANKLE_RIGHT, FOOT_RIGHT]
