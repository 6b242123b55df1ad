"""The monitor's compiled single-frame path (capsule mode): one call per frame.

:func:`dra_report.assessment.quantities._person_frames` evaluates a chunk of frames with numpy;
for one frame its hundred-odd array calls cost far more than the arithmetic. :class:`FrameKernel`
does the same computation for one frame and every person in one numba call (cached on
disk): the forward kinematics and velocities of the joint frames (as
:meth:`dra_report.robot.RobotModel.kinematics`), the robot capsules in the base frame, the
closest (limb, robot capsule) pair (the segment distance of
:mod:`dra_report.retiming.kernel`), the velocity of the closest robot point, the head yaw
deviation, the indicators (docs/method.md sections 1 and 2) and the ISO/TS 15066 quantities
(section 7). The numpy path stays the reference: the monitor's tests compare the two (and
the monitor's timeline with ``assess``'s) to 1e-9.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from dra_report.assessment.columns import ISO_FLAGS, ISO_QUANTITIES, PER_PERSON_QUANTITIES
from dra_report.retiming.kernel import _segment

if TYPE_CHECKING:
    from dra_report.assessment.quantities import _HumanBody, _RobotSurface
    from dra_report.parameters import Parameters
    from dra_report.robot import RobotModel
    from dra_report.skeletons import Skeleton

__all__ = ["OUT_COLUMNS", "FrameKernel"]

#: Columns of the kernel's float output, one row per person.
OUT_COLUMNS = (*PER_PERSON_QUANTITIES, *ISO_QUANTITIES)
#: Columns of the kernel's integer output: indices and flags (0/1), one row per person.
INT_COLUMNS = ("human_index", "link_index", "quality", "gated", *ISO_FLAGS)
#: Leading entries of :attr:`FrameKernel.packed_i`: J, L, C, H, R, F (the sizes of the arrays
#: packed after it), the TCP slot, the head, nose and ear indices and ``use_quaternion``.
_PACKED_HEADER = 12


@njit(cache=True)
def _matvec(r: Any, v0: float, v1: float, v2: float) -> tuple[float, float, float]:
    return (
        r[0, 0] * v0 + r[0, 1] * v1 + r[0, 2] * v2,
        r[1, 0] * v0 + r[1, 1] * v1 + r[1, 2] * v2,
        r[2, 0] * v0 + r[2, 1] * v1 + r[2, 2] * v2,
    )


@njit(cache=True)
def _kinematics(
    q: Any,
    qd: Any,
    joint_parent: Any,
    joint_prismatic: Any,
    joint_rotation: Any,
    joint_translation: Any,
    joint_axis: Any,
    root_rotation: Any,
    root_origin: Any,
    rot: Any,
    org: Any,
    omega: Any,
    lin: Any,
) -> None:
    """Slots 0..J of rotation, origin, angular and linear velocity (robot.py's recursion)."""
    rot[0] = root_rotation
    org[0] = root_origin
    omega[0] = 0.0
    lin[0] = 0.0
    placed = np.empty((3, 3))
    for k in range(q.shape[0]):
        p = joint_parent[k] + 1
        rp = rot[p]
        for i in range(3):
            for j in range(3):
                placed[i, j] = (
                    rp[i, 0] * joint_rotation[k, 0, j]
                    + rp[i, 1] * joint_rotation[k, 1, j]
                    + rp[i, 2] * joint_rotation[k, 2, j]
                )
        t = joint_translation[k]
        o = _matvec(rp, t[0], t[1], t[2])
        a = joint_axis[k]
        axis = _matvec(placed, a[0], a[1], a[2])
        value, rate = q[k], qd[k]
        s = k + 1
        if joint_prismatic[k]:
            for i in range(3):
                for j in range(3):
                    rot[s, i, j] = placed[i, j]
                org[s, i] = org[p, i] + o[i] + axis[i] * value
        else:
            c, sn = math.cos(value), math.sin(value)
            for i in range(3):
                # placed @ skew(a), row i
                pa0 = placed[i, 1] * a[2] - placed[i, 2] * a[1]
                pa1 = placed[i, 2] * a[0] - placed[i, 0] * a[2]
                pa2 = placed[i, 0] * a[1] - placed[i, 1] * a[0]
                rot[s, i, 0] = c * placed[i, 0] + sn * pa0 + (1.0 - c) * axis[i] * a[0]
                rot[s, i, 1] = c * placed[i, 1] + sn * pa1 + (1.0 - c) * axis[i] * a[1]
                rot[s, i, 2] = c * placed[i, 2] + sn * pa2 + (1.0 - c) * axis[i] * a[2]
                org[s, i] = org[p, i] + o[i]
        lx = org[s, 0] - org[p, 0]
        ly = org[s, 1] - org[p, 1]
        lz = org[s, 2] - org[p, 2]
        w = omega[p]
        cx = lin[p, 0] + w[1] * lz - w[2] * ly
        cy = lin[p, 1] + w[2] * lx - w[0] * lz
        cz = lin[p, 2] + w[0] * ly - w[1] * lx
        if joint_prismatic[k]:
            omega[s] = omega[p]
            lin[s, 0] = cx + axis[0] * rate
            lin[s, 1] = cy + axis[1] * rate
            lin[s, 2] = cz + axis[2] * rate
        else:
            for i in range(3):
                omega[s, i] = omega[p, i] + axis[i] * rate
            lin[s, 0], lin[s, 1], lin[s, 2] = cx, cy, cz


@njit(cache=True)
def _frame(
    rot: Any, org: Any, slot: int, rotation: Any, translation: Any, r_out: Any, p_out: Any
) -> None:
    rs = rot[slot]
    for i in range(3):
        for j in range(3):
            r_out[i, j] = (
                rs[i, 0] * rotation[0, j] + rs[i, 1] * rotation[1, j] + rs[i, 2] * rotation[2, j]
            )
    t = _matvec(rs, translation[0], translation[1], translation[2])
    for i in range(3):
        p_out[i] = org[slot, i] + t[i]


@njit(cache=True, error_model="numpy")
def _frame_kernel(
    q: Any,
    qd: Any,
    keypoints: Any,
    heads: Any,
    has_heads: bool,
    joint_parent: Any,
    joint_prismatic: Any,
    joint_rotation: Any,
    joint_translation: Any,
    joint_axis: Any,
    root_rotation: Any,
    root_origin: Any,
    link_slot: Any,
    link_rotation: Any,
    link_translation: Any,
    tcp_slot: int,
    tcp_rotation: Any,
    tcp_translation: Any,
    cap_link: Any,
    cap_a: Any,
    cap_b: Any,
    cap_radius: Any,
    hum_from: Any,
    hum_to: Any,
    hum_radius: Any,
    hum_region: Any,
    head_index: int,
    nose_index: int,
    ear_left: int,
    ear_right: int,
    quat_axis: Any,
    use_quaternion: bool,
    fp: Any,
    pfl_limits: Any,
    out: Any,
    out_int: Any,
) -> float:
    """Every person's values of one frame into ``out``/``out_int``; returns the TCP speed.

    ``fp`` holds the parameters: d_min, d_reach, alpha, v_min, v_max, beta, c_deg,
    saturation_deg, w_d, w_v, w_p, gate (1 paper), velocity point (1 tcp), phh missing
    (1 worst_case, 2 ignore), v_h, T_r, T_stop, C, Z_d, Z_r, S_s constant (NaN: none),
    standstill speed.
    """
    n_j = q.shape[0]
    rot = np.empty((n_j + 1, 3, 3))
    org = np.empty((n_j + 1, 3))
    omega = np.empty((n_j + 1, 3))
    lin = np.empty((n_j + 1, 3))
    _kinematics(
        q,
        qd,
        joint_parent,
        joint_prismatic,
        joint_rotation,
        joint_translation,
        joint_axis,
        root_rotation,
        root_origin,
        rot,
        org,
        omega,
        lin,
    )
    n_links = link_slot.shape[0]
    lrot = np.empty((n_links, 3, 3))
    lpos = np.empty((n_links, 3))
    for m in range(n_links):
        _frame(rot, org, link_slot[m], link_rotation[m], link_translation[m], lrot[m], lpos[m])
    tcp_r = np.empty((3, 3))
    tcp_p = np.empty(3)
    _frame(rot, org, tcp_slot, tcp_rotation, tcp_translation, tcp_r, tcp_p)
    ts = tcp_slot
    tlx, tly, tlz = tcp_p[0] - org[ts, 0], tcp_p[1] - org[ts, 1], tcp_p[2] - org[ts, 2]
    tw = omega[ts]
    tvx = lin[ts, 0] + tw[1] * tlz - tw[2] * tly
    tvy = lin[ts, 1] + tw[2] * tlx - tw[0] * tlz
    tvz = lin[ts, 2] + tw[0] * tly - tw[1] * tlx
    tcp_speed = math.sqrt(tvx * tvx + tvy * tvy + tvz * tvz)

    n_c = cap_radius.shape[0]
    ra = np.empty((n_c, 3))
    rd = np.empty((n_c, 3))
    r_centre = np.empty((n_c, 3))
    r_reach = np.empty(n_c)  # half length + radius: no point of the capsule is farther
    for c in range(n_c):
        lk = cap_link[c]
        a = _matvec(lrot[lk], cap_a[c, 0], cap_a[c, 1], cap_a[c, 2])
        b = _matvec(lrot[lk], cap_b[c, 0], cap_b[c, 1], cap_b[c, 2])
        for i in range(3):
            ra[c, i] = a[i] + lpos[lk, i]
            rd[c, i] = (b[i] + lpos[lk, i]) - ra[c, i]
            r_centre[c, i] = ra[c, i] + 0.5 * rd[c, i]
        half = 0.5 * math.sqrt(rd[c, 0] ** 2 + rd[c, 1] ** 2 + rd[c, 2] ** 2)
        r_reach[c] = half + cap_radius[c]

    d_min, d_reach, alpha = fp[0], fp[1], fp[2]
    v_min, v_max, beta = fp[3], fp[4], fp[5]
    c_deg, sat_deg = fp[6], fp[7]
    w_d, w_v, w_p = fp[8], fp[9], fp[10]
    gate_paper, point_tcp, phh_missing = fp[11] == 1.0, fp[12] == 1.0, fp[13]
    v_h, t_r, t_stop, c_in, z_d, z_r, s_const, still = (
        fp[14],
        fp[15],
        fp[16],
        fp[17],
        fp[18],
        fp[19],
        fp[20],
        fp[21],
    )
    nan = math.nan
    n_h = hum_radius.shape[0]
    for p in range(keypoints.shape[0]):
        kp = keypoints[p]
        n_known = 0
        for k in range(kp.shape[0]):
            if not (math.isnan(kp[k, 0]) or math.isnan(kp[k, 1]) or math.isnan(kp[k, 2])):
                n_known += 1
        detected = n_known > 0
        quality = 0
        if not detected:
            quality |= 1
        elif n_known < kp.shape[0]:
            quality |= 2
        # closest pair
        best, bh, bc, bs, bt, baxis = math.inf, -1, -1, 0.0, 0.0, 0.0
        for h in range(n_h):
            f, t = hum_from[h], hum_to[h]
            hx, hy, hz = kp[f, 0], kp[f, 1], kp[f, 2]
            d1 = (kp[t, 0] - hx, kp[t, 1] - hy, kp[t, 2] - hz)
            cx, cy, cz = hx + 0.5 * d1[0], hy + 0.5 * d1[1], hz + 0.5 * d1[2]
            h_reach = 0.5 * math.sqrt(d1[0] ** 2 + d1[1] ** 2 + d1[2] ** 2) + hum_radius[h]
            for c in range(n_c):
                # Bounding spheres: a pair whose spheres are farther apart than the best gap
                # (with room for rounding) cannot be closer; NaN bounds never skip. The test
                # |centre - centre| - reaches > best + 1e-9, squared (no root per pair).
                ex = cx - r_centre[c, 0]
                ey = cy - r_centre[c, 1]
                ez = cz - r_centre[c, 2]
                room = best + 1e-9 + h_reach + r_reach[c]
                if room < 0 or ex * ex + ey * ey + ez * ez > room * room:
                    continue
                r = (hx - ra[c, 0], hy - ra[c, 1], hz - ra[c, 2])
                d2 = (rd[c, 0], rd[c, 1], rd[c, 2])
                dist2, s, tt = _segment(r, d1, d2)
                axis_m = math.sqrt(dist2)
                gap = axis_m - hum_radius[h] - cap_radius[c]
                if gap <= best:  # a tie goes to the later pair, as in assess
                    best, bh, bc, bs, bt, baxis = gap, h, c, s, tt, axis_m
        if bh < 0:
            distance = nan
            link = -1
            ux = uy = uz = nan
            hpx = hpy = hpz = nan
            vpx = vpy = vpz = nan
        else:
            distance = max(best, 0.0)
            f, t = hum_from[bh], hum_to[bh]
            phx = kp[f, 0] + bs * (kp[t, 0] - kp[f, 0])
            phy = kp[f, 1] + bs * (kp[t, 1] - kp[f, 1])
            phz = kp[f, 2] + bs * (kp[t, 2] - kp[f, 2])
            prx = ra[bc, 0] + bt * rd[bc, 0]
            pry = ra[bc, 1] + bt * rd[bc, 1]
            prz = ra[bc, 2] + bt * rd[bc, 2]
            if baxis > 0:
                ux, uy, uz = (phx - prx) / baxis, (phy - pry) / baxis, (phz - prz) / baxis
                sx, sy, sz = ux, uy, uz
            else:
                ux = uy = uz = nan
                sx = sy = sz = 0.0
            hpx = phx - hum_radius[bh] * sx
            hpy = phy - hum_radius[bh] * sy
            hpz = phz - hum_radius[bh] * sz
            px = prx + cap_radius[bc] * sx
            py = pry + cap_radius[bc] * sy
            pz = prz + cap_radius[bc] * sz
            link = cap_link[bc]
            sl = link_slot[link]
            lx, ly, lz = px - org[sl, 0], py - org[sl, 1], pz - org[sl, 2]
            w = omega[sl]
            vpx = lin[sl, 0] + w[1] * lz - w[2] * ly
            vpy = lin[sl, 1] + w[2] * lx - w[0] * lz
            vpz = lin[sl, 2] + w[0] * ly - w[1] * lx
        if point_tcp:
            vx, vy, vz = tvx, tvy, tvz
            dx, dy, dz = hpx - tcp_p[0], hpy - tcp_p[1], hpz - tcp_p[2]
        else:
            vx, vy, vz = vpx, vpy, vpz
            dx, dy, dz = ux, uy, uz
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        nv = speed
        nd = math.sqrt(dx * dx + dy * dy + dz * dz)
        if nv > 0 and nd > 0:
            cos_theta = min(max((vx * dx + vy * dy + vz * dz) / (nv * nd), -1.0), 1.0)
        else:
            cos_theta = nan
        if detected and speed > 0 and math.isnan(cos_theta) and not math.isnan(speed):
            cos_theta = 1.0
            quality |= 8
        # head yaw deviation
        fx = fy = fz = nan
        if use_quaternion and has_heads:
            qw, qx, qy, qz = heads[p, 0], heads[p, 1], heads[p, 2], heads[p, 3]
            norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
            if norm > 1e-12:
                qw, qx, qy, qz = qw / norm, qx / norm, qy / norm, qz / norm
                ax, ay, az = quat_axis[0], quat_axis[1], quat_axis[2]
                cx1 = qy * az - qz * ay
                cy1 = qz * ax - qx * az
                cz1 = qx * ay - qy * ax
                fx = ax + 2.0 * qw * cx1 + 2.0 * (qy * cz1 - qz * cy1)
                fy = ay + 2.0 * qw * cy1 + 2.0 * (qz * cx1 - qx * cz1)
                fz = az + 2.0 * qw * cz1 + 2.0 * (qx * cy1 - qy * cx1)
        if nose_index >= 0 and (math.isnan(fx) or math.isnan(fy) or math.isnan(fz)):
            fx = kp[nose_index, 0] - 0.5 * (kp[ear_left, 0] + kp[ear_right, 0])
            fy = kp[nose_index, 1] - 0.5 * (kp[ear_left, 1] + kp[ear_right, 1])
            fz = kp[nose_index, 2] - 0.5 * (kp[ear_left, 2] + kp[ear_right, 2])
        fn = math.sqrt(fx * fx + fy * fy + fz * fz)
        if fn > 1e-9:
            fx, fy = fx / fn, fy / fn
        else:
            fx = fy = nan
        gx = tcp_p[0] - kp[head_index, 0]
        gy = tcp_p[1] - kp[head_index, 1]
        if math.hypot(fx, fy) < 1e-9 or math.hypot(gx, gy) < 1e-9:
            phh = nan
        else:
            phh = math.degrees(abs(math.atan2(fx * gy - fy * gx, fx * gx + fy * gy)))
        if not (math.hypot(fx, fy) >= 0):  # NaN forward
            phh = nan
        # indicators
        if math.isnan(distance):
            r_d = nan
        elif distance >= d_reach:
            r_d = 0.0
        elif distance <= d_min:
            r_d = 1.0
        else:
            r_d = math.exp(-alpha * (distance - d_min))
        if not detected or math.isnan(speed):
            r_v = nan
        elif speed < v_min:
            r_v = 0.0
        else:
            k_v = 1.0 / (v_max - v_min) ** 2
            mag = k_v * (speed - v_min) ** 2
            if mag > 1.0:
                mag = 1.0
            r_v = beta * mag + (1.0 - beta) * ((1.0 + cos_theta) / 2.0)  # NaN stays NaN
        a_phh = abs(phh)
        r_p = 1.0 if a_phh >= sat_deg else 1.0 - math.exp(-((a_phh / c_deg) ** 2))
        if detected and math.isnan(phh):
            quality |= 4
            if phh_missing == 1.0:
                r_p = 1.0
        if phh_missing == 2.0 and math.isnan(r_p):
            ungated = (w_d * r_d + w_v * r_v) / (w_d + w_v)
        else:
            ungated = (w_d * r_d + w_v * r_v + w_p * r_p) / (w_d + w_v + w_p)
        total, gated = ungated, 0
        if gate_paper:
            gate = speed >= v_min and distance < d_reach
            if not (gate or math.isnan(ungated)):
                total = 0.0
            gated = 1 if (not gate and ungated > 0) else 0
        # ISO/TS 15066
        d_h = distance if detected else nan
        v_speed = math.sqrt(vpx * vpx + vpy * vpy + vpz * vpz)
        u_len = math.sqrt(ux * ux + uy * uy + uz * uz)
        v_app = (vpx * ux + vpy * uy + vpz * uz) / u_len if u_len > 0 else v_speed
        v_r = max(v_app, 0.0) if not math.isnan(v_app) else nan
        s_s = v_r * (t_stop / 2.0)  # linear deceleration, or the cell's constant S_s
        if not math.isnan(s_const):
            s_s = nan if math.isnan(v_r) else s_const
        s_p = (v_h * (t_r + t_stop) + c_in + z_d + z_r) + v_r * t_r + s_s
        margin = d_h - s_p
        moving = v_speed >= still
        region = hum_region[bh] if bh >= 0 else -1
        limit = pfl_limits[region] if region >= 0 else nan
        if v_r == 0:
            rho = 0.0
        elif limit == 0 and v_r > 0:
            rho = math.inf
        else:
            rho = v_r / limit
        unavoidable = d_h <= s_s + (z_d + z_r)
        row = out[p]
        row[0], row[1], row[2], row[3] = distance, speed, cos_theta, phh
        row[4], row[5], row[6], row[7], row[8] = r_d, r_v, r_p, total, ungated
        row[9], row[10], row[11], row[12] = v_app, s_s, s_p, margin
        row[13], row[14] = limit, rho
        ri = out_int[p]
        ri[0], ri[1], ri[2], ri[3] = bh, link, quality, gated
        ri[4], ri[5] = 1 if moving else 0, 1 if unavoidable else 0
        ri[6] = 1 if (margin < 0 and moving) else 0
        ri[7] = 1 if (rho > 1 and unavoidable and moving) else 0
    return tcp_speed


@njit(cache=True)
def _all_finite(values: Any) -> bool:
    """Whether every value of a 1-d array is finite (for a few values, cheaper than numpy)."""
    return bool(np.isfinite(values).all())


@njit(cache=True, inline="always")
def _take(packed: Any, at: int, shape: Any) -> tuple[Any, int]:
    """The array of ``shape`` packed at ``packed[at:]`` (a view), and the offset after it."""
    size = 1
    for n in shape:
        size *= n
    return packed[at : at + size].reshape(shape), at + size


@njit(cache=True, error_model="numpy")
def _packed_frame_kernel(
    q: Any,
    qd: Any,
    keypoints: Any,
    heads: Any,
    has_heads: bool,
    packed_f: Any,
    packed_i: Any,
    out: Any,
    out_int: Any,
) -> float:
    """:func:`_frame_kernel` with the constants packed in two arrays (:class:`FrameKernel`).

    Each argument of a call from Python is typed and unboxed: nine arguments instead of 36
    take several microseconds less per frame. The layout is :meth:`FrameKernel._pack`'s.
    """
    n_j, n_l, n_c = packed_i[0], packed_i[1], packed_i[2]
    n_h, n_r, n_fp = packed_i[3], packed_i[4], packed_i[5]
    at = _PACKED_HEADER
    joint_parent, at = _take(packed_i, at, (n_j,))
    joint_kind, at = _take(packed_i, at, (n_j,))
    link_slot, at = _take(packed_i, at, (n_l,))
    cap_link, at = _take(packed_i, at, (n_c,))
    hum_from, at = _take(packed_i, at, (n_h,))
    hum_to, at = _take(packed_i, at, (n_h,))
    hum_region, at = _take(packed_i, at, (n_h,))
    joint_rotation, at = _take(packed_f, 0, (n_j, 3, 3))
    joint_translation, at = _take(packed_f, at, (n_j, 3))
    joint_axis, at = _take(packed_f, at, (n_j, 3))
    root_rotation, at = _take(packed_f, at, (3, 3))
    root_origin, at = _take(packed_f, at, (3,))
    link_rotation, at = _take(packed_f, at, (n_l, 3, 3))
    link_translation, at = _take(packed_f, at, (n_l, 3))
    tcp_rotation, at = _take(packed_f, at, (3, 3))
    tcp_translation, at = _take(packed_f, at, (3,))
    cap_a, at = _take(packed_f, at, (n_c, 3))
    cap_b, at = _take(packed_f, at, (n_c, 3))
    cap_radius, at = _take(packed_f, at, (n_c,))
    hum_radius, at = _take(packed_f, at, (n_h,))
    quat_axis, at = _take(packed_f, at, (3,))
    fp, at = _take(packed_f, at, (n_fp,))
    pfl_limits, at = _take(packed_f, at, (n_r,))
    return _frame_kernel(
        q,
        qd,
        keypoints,
        heads,
        has_heads,
        joint_parent,
        joint_kind != 0,
        joint_rotation,
        joint_translation,
        joint_axis,
        root_rotation,
        root_origin,
        link_slot,
        link_rotation,
        link_translation,
        packed_i[6],
        tcp_rotation,
        tcp_translation,
        cap_link,
        cap_a,
        cap_b,
        cap_radius,
        hum_from,
        hum_to,
        hum_radius,
        hum_region,
        packed_i[7],
        packed_i[8],
        packed_i[9],
        packed_i[10],
        quat_axis,
        packed_i[11] != 0,
        fp,
        pfl_limits,
        out,
        out_int,
    )


class FrameKernel:
    """The constants of one cell, skeleton and parameters, for :func:`_frame_kernel`."""

    def __init__(
        self,
        robot: RobotModel,
        surface: _RobotSurface,
        body: _HumanBody,
        skeleton: Skeleton,
        params: Parameters,
    ) -> None:
        joints = robot._joints
        self.joint_parent = np.asarray([j.parent for j in joints], dtype=np.int64)
        self.joint_prismatic = np.asarray([j.kind == "prismatic" for j in joints])
        self.joint_rotation = np.asarray([j.rotation_joint_to_parent for j in joints])
        self.joint_translation = np.asarray([j.translation_joint_in_parent_m for j in joints])
        self.joint_axis = np.asarray([j.axis_in_joint for j in joints], dtype=np.float64)
        self.root_rotation = np.ascontiguousarray(robot._rotation_world_to_base)
        self.root_origin = np.ascontiguousarray(robot._origin_world_in_base_m)
        links = robot._links
        self.link_slot = np.asarray([f.slot for f in links], dtype=np.int64)
        self.link_rotation = np.asarray([f.rotation_frame_to_joint for f in links])
        self.link_translation = np.asarray([f.translation_frame_in_joint_m for f in links])
        tcp = robot._tcp
        self.tcp = (
            tcp.slot,
            np.asarray(tcp.rotation_frame_to_joint),
            tcp.translation_frame_in_joint_m,
        )
        caps = surface.capsules
        self.cap_link = np.ascontiguousarray(surface.capsule_link, dtype=np.int64)
        self.cap_a, self.cap_b = np.ascontiguousarray(caps.a), np.ascontiguousarray(caps.b)
        self.cap_radius = np.ascontiguousarray(caps.radius_m)
        self.hum_from = np.ascontiguousarray(body.from_index, dtype=np.int64)
        self.hum_to = np.ascontiguousarray(body.to_index, dtype=np.int64)
        self.hum_radius = np.ascontiguousarray(body.radius_m, dtype=np.float64)
        self.hum_region = np.ascontiguousarray(body.region_index, dtype=np.int64)
        rule = skeleton.forward
        self.head_index = int(skeleton.head_index)
        self.nose, self.ears = -1, (0, 0)
        if rule.nose_index is not None and rule.ear_indices is not None:
            self.nose = int(rule.nose_index)
            self.ears = (int(rule.ear_indices[0]), int(rule.ear_indices[1]))
        self.use_quaternion = bool(rule.uses_quaternion)
        axis = rule.forward_axis if rule.forward_axis is not None else (1.0, 0.0, 0.0)
        self.quat_axis = np.asarray(axis, dtype=np.float64)
        terms = params.separation_terms()
        missing = {"worst_case": 1.0, "ignore": 2.0}.get(params.phh_missing, 0.0)
        self.fp = np.asarray(
            [
                params.d_min_m,
                params.d_reach_m,
                params.alpha_per_m,
                params.v_min_mps,
                params.v_max_mps,
                params.beta,
                params.c_deg,
                params.saturation_deg,
                *(float(w) for w in params.weights),
                1.0 if params.gate == "paper" else 0.0,
                1.0 if params.velocity_point == "tcp" else 0.0,
                missing,
                terms.human_speed_mps,
                terms.reaction_time_s,
                terms.stopping_time_s,
                terms.intrusion_distance_m,
                terms.sensor_uncertainty_m,
                terms.robot_uncertainty_m,
                math.nan if terms.stopping_distance_m is None else terms.stopping_distance_m,
                terms.standstill_speed_mps,
            ],
            dtype=np.float64,
        )
        self.pfl_limits = np.asarray(params.pfl_speed_limits_mps, dtype=np.float64)
        self._no_heads = np.zeros((1, 4))
        self.packed_f, self.packed_i = self._pack()

    def _pack(self) -> tuple[np.ndarray, np.ndarray]:
        """The constants as :func:`_packed_frame_kernel` reads them: floats, integers."""
        slot, tcp_rotation, tcp_translation = self.tcp
        ints = (
            self.joint_parent,
            self.joint_prismatic,
            self.link_slot,
            self.cap_link,
            self.hum_from,
            self.hum_to,
            self.hum_region,
        )
        floats = (
            self.joint_rotation,
            self.joint_translation,
            self.joint_axis,
            self.root_rotation,
            self.root_origin,
            self.link_rotation,
            self.link_translation,
            tcp_rotation,
            tcp_translation,
            self.cap_a,
            self.cap_b,
            self.cap_radius,
            self.hum_radius,
            self.quat_axis,
            self.fp,
            self.pfl_limits,
        )
        header = (
            len(self.joint_parent),
            len(self.link_slot),
            len(self.cap_link),
            len(self.hum_from),
            len(self.pfl_limits),
            len(self.fp),
            slot,
            self.head_index,
            self.nose,
            *self.ears,
            int(self.use_quaternion),
        )
        packed_i = np.concatenate([np.asarray(header), *ints]).astype(np.int64)
        packed_f = np.concatenate([np.ravel(a) for a in floats]).astype(np.float64)
        return packed_f, packed_i

    def __call__(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        keypoints: np.ndarray,
        heads: np.ndarray | None,
        out: np.ndarray,
        out_int: np.ndarray,
    ) -> float:
        """One frame: ``keypoints (P, K, 3)``, ``heads (P, 4)`` or None; returns TCP speed."""
        return float(
            _packed_frame_kernel(
                q,
                qd,
                keypoints,
                heads if heads is not None else self._no_heads,
                heads is not None,
                self.packed_f,
                self.packed_i,
                out,
                out_int,
            )
        )
