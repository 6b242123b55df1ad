"""Scripted scenes with known answers, built in memory (generic_15 skeleton)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from dra_report.scene import RobotStream, Scene, SceneMeta

# Standing pose of the generic_15 skeleton facing +x, feet at the origin (m): (forward, left, up)
_STANDING = {
    "head": (0.0, 0.0, 1.65),
    "nose": (0.10, 0.0, 1.65),
    "left_ear": (0.0, 0.08, 1.65),
    "right_ear": (0.0, -0.08, 1.65),
    "neck": (0.0, 0.0, 1.50),
    "left_shoulder": (0.0, 0.20, 1.45),
    "right_shoulder": (0.0, -0.20, 1.45),
    "left_elbow": (0.0, 0.25, 1.15),
    "right_elbow": (0.0, -0.25, 1.15),
    "left_wrist": (0.10, 0.25, 0.90),
    "right_wrist": (0.10, -0.25, 0.90),
    "pelvis": (0.0, 0.0, 1.00),
    "left_hip": (0.0, 0.10, 0.95),
    "right_hip": (0.0, -0.10, 0.95),
    "left_knee": (0.0, 0.10, 0.50),
    "right_knee": (0.0, -0.10, 0.50),
    "left_ankle": (0.0, 0.10, 0.08),
    "right_ankle": (0.0, -0.10, 0.08),
}


def standing(x: float, y: float, yaw_rad: float, z: float = 0.0) -> dict[str, np.ndarray]:
    """Keypoints of a person standing at (x, y, z) whose body and head face ``yaw_rad``."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    return {
        k: np.array([x + c * f - s * left, y + s * f + c * left, z + up])
        for k, (f, left, up) in _STANDING.items()
    }


def yaw_towards(src_xy, dst_xy) -> float:
    return float(np.arctan2(dst_xy[1] - src_xy[1], dst_xy[0] - src_xy[0]))


def make_scene(
    t_s: np.ndarray,
    q_rad: np.ndarray,
    joint_names,
    persons: dict[str, dict[str, np.ndarray]],
    *,
    qd_rad_s: np.ndarray | None = None,
    human_rate_hz: float = 30.0,
    name: str = "scripted",
) -> Scene:
    """A scene whose persons stand still with the given keypoints for the whole recording."""
    th = np.arange(t_s[0], t_s[-1] + 1.0 / human_rate_hz, 1.0 / human_rate_hz)  # spans the robot
    rows = []
    for person, kps in persons.items():
        for k, p in kps.items():
            for tt in th:
                rows.append((tt, person, k, *p))
    human = pd.DataFrame(rows, columns=["t", "person", "keypoint", "x", "y", "z"])
    human = human.sort_values(["t", "person", "keypoint"], kind="stable").reset_index(drop=True)
    robot = RobotStream(t_s=t_s, joint_names=tuple(joint_names), q_rad=q_rad, qd_rad_s=qd_rad_s)
    return Scene(meta=SceneMeta(name=name, skeleton="generic_15"), robot=robot, human=human)
