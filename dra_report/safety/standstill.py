"""The speed of the robot's fastest point, for the standstill a ``stop`` zone asks for.

A ``stop`` zone (docs/method.md section 10) asks that every robot point stand still, not only
the TCP or the point closest to a person: the fastest point of the robot's surface model is
what has to be below the standstill speed. The surface is the capsules fitted to the robot's
collision meshes (docs/method.md section 1); a capsule axis moves rigidly with its link, so
the speed along it, ``|v_link + w x (p - o_link)|``, is a convex function of the position
along the axis and is largest at one of its two end points. The speed checked is therefore
the largest over every capsule's end points (a point of the capsule's surface, up to its
radius ``r`` away, moves at most ``r |w|`` faster).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from dra_report.geometry import CapsuleSet
    from dra_report.robot import RobotModel

__all__ = ["fastest_point_speed_mps"]


def fastest_point_speed_mps(
    robot: RobotModel,
    capsules: CapsuleSet,
    capsule_link: np.ndarray,
    q_rad: np.ndarray,
    qd_rad_s: np.ndarray,
) -> np.ndarray:
    """The speed of the fastest capsule end point of the robot per frame (m/s).

    Args:
        robot: the robot model.
        capsules: the robot's capsules (owner frames the robot's links).
        capsule_link: ``(C,)`` index into ``robot.link_names`` of each capsule's link.
        q_rad: ``(M, J)`` joint positions of the frames to evaluate (rad).
        qd_rad_s: ``(M, J)`` joint velocities (rad/s).

    Returns:
        ``(M,)`` the largest end point speed of any capsule (m/s); 0 for no frames.
    """
    m = len(q_rad)
    if m == 0 or len(capsule_link) == 0:
        return np.zeros(m)
    kin = robot.kinematics(q_rad, qd_rad_s)
    rotation, position = kin.link_poses()
    ends_a, ends_b = capsules.posed(rotation, position, robot.link_names)
    fastest = np.zeros(m)
    for c, link in enumerate(np.asarray(capsule_link).tolist()):
        links = np.full(m, link, dtype=np.intp)
        for ends in (ends_a, ends_b):
            speed = np.linalg.norm(kin.point_velocities(links, ends[:, c]), axis=1)
            np.maximum(fastest, speed, out=fastest)
    return fastest
