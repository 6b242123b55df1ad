"""The speed of the robot's fastest point, for the standstill a ``stop`` zone asks for.

A ``stop`` zone (docs/method.md section 10) asks that every robot point stand still, not only
the TCP or the point closest to a person: the fastest point of the robot's surface model is
what has to be below the standstill speed. The surface is the capsules fitted to the robot's
collision meshes (docs/method.md section 1). A capsule moves rigidly with its link: a point
``p = x + r n`` of its surface (``x`` on the axis, ``|n| <= 1``) moves at
``|v(x) + w x r n| <= |v(x)| + r |w|``, and ``|v(x)|`` is a convex function of the position
along the axis, largest at one of the two end points. The speed checked is therefore
``max(|v(a)|, |v(b)|) + r |w|`` per capsule, the largest over the capsules: an upper bound of
the fastest surface point (exact for a sphere's centre, at most ``r |w|`` above the truth),
so a robot it calls standing does stand.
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
    """An upper bound of the speed of the robot's fastest surface point per frame (m/s).

    Args:
        robot: the robot model.
        capsules: the robot's capsules (owner frames the robot's links).
        capsule_link: ``(C,)`` index into ``robot.link_names`` of each capsule's link.
        q_rad: ``(M, J)`` joint positions of the frames to evaluate (rad).
        qd_rad_s: ``(M, J)`` joint velocities (rad/s).

    Returns:
        ``(M,)`` the largest ``max(|v(a)|, |v(b)|) + r |w|`` of any capsule (m/s).
    """
    m = len(q_rad)
    if m == 0 or len(capsule_link) == 0:
        return np.zeros(m)
    kin = robot.kinematics(q_rad, qd_rad_s)
    rotation, position = kin.link_poses()
    ends_a, ends_b = capsules.posed(rotation, position, robot.link_names)
    fastest = np.zeros(m)
    unit = np.eye(3)
    for c, link in enumerate(np.asarray(capsule_link).tolist()):
        links = np.full(m, link, dtype=np.intp)
        v_a = kin.point_velocities(links, ends_a[:, c])
        v_b = kin.point_velocities(links, ends_b[:, c])
        # |w|^2 = (|w x e_x|^2 + |w x e_y|^2 + |w x e_z|^2) / 2, from v(a + e) - v(a) = w x e
        w2 = np.zeros(m)
        for e in unit:
            diff = kin.point_velocities(links, ends_a[:, c] + e) - v_a
            w2 += np.einsum("ij,ij->i", diff, diff)
        bound = np.maximum(np.linalg.norm(v_a, axis=1), np.linalg.norm(v_b, axis=1))
        bound += float(capsules.radius_m[c]) * np.sqrt(0.5 * w2)
        np.maximum(fastest, bound, out=fastest)
    return fastest
