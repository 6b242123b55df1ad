"""Workspace views of one scene: from above, and in 3D at the peak of the total hazard.

``<scene>-top-view`` (reach, the robot at the peak, paths, closest points) and
``<scene>-peak-3d`` (robot and people in 3D). The geometry comes from
:mod:`dra_report.report.snapshot`, recomputed at the frames drawn.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from matplotlib.ticker import MaxNLocator

from dra_report.numbers import fixed, in_text
from dra_report.report.figures import style

if TYPE_CHECKING:
    from dra_report.assessment import Assessment
    from dra_report.report.snapshot import Capsules, Snapshot


def _stadium(
    a: style.FloatArray, b: style.FloatArray, radius: float, n: int = 10
) -> style.FloatArray:
    """Outline, shape (2 n, 2), of the points within ``radius`` of the 2D segment [a, b]."""
    d = b - a
    heading = math.atan2(d[1], d[0]) if float(np.hypot(d[0], d[1])) > 1e-12 else 0.0
    half = np.linspace(-math.pi / 2, math.pi / 2, n)
    around_b = b + radius * np.column_stack([np.cos(heading + half), np.sin(heading + half)])
    back = heading + math.pi + half
    around_a = a + radius * np.column_stack([np.cos(back), np.sin(back)])
    return np.vstack([around_b, around_a])


def _outlines(caps: Capsules, grow_m: float = 0.0) -> list[style.FloatArray]:
    """Top-view outlines of capsules (grown by ``grow_m``); unknown ones are left out."""
    out = []
    for k in range(len(caps)):
        a, b = caps.a_m[k, :2], caps.b_m[k, :2]
        if not (np.isnan(a).any() or np.isnan(b).any()):
            out.append(_stadium(a, b, float(caps.radius_m[k]) + grow_m))
    return out


def _legend_line(label: str, **line: Any) -> Line2D:
    """A legend entry drawn as a line (``color``, ``lw``, ``ls``, ``marker`` in ``line``)."""
    return Line2D([], [], label=label, **line)


def fig_top_view(a: Assessment, snap: Snapshot) -> style.Figure:
    """``<scene>-top-view``: the workspace from above, the robot posed at frame ``snap``."""
    from dra_report.report.snapshot import trajectory

    p = a.parameters
    name = a.scene.meta.name
    tr = trajectory(a, max_frames=style.TOP_VIEW_FRAMES, include=[snap.frame_index])
    centre = snap.reach_centre_m[:2]
    with style.new_figure(13.0) as fig:
        style.set_margins(fig, left=1.4, right=2.4, top=0.3, bottom=3.0)
        ax = fig.subplots()
        # The zone within d_min of the robot at the peak: the top view of the Minkowski sum of
        # its capsules and a ball of radius d_min (exact: a ball projects to a disc).
        ax.add_collection(
            PolyCollection(
                _outlines(snap.robot, p.d_min_m), fc=style.BAND["critical"], ec="none", zorder=1
            )
        )
        ax.add_collection(
            PolyCollection(_outlines(snap.robot), fc=style.ROBOT_FILL, ec="none", zorder=2)
        )
        people = [o for pose in snap.persons for o in _outlines(pose.capsules)]
        ax.add_collection(PolyCollection(people, fc=style.PERSON_FILL, ec="none", zorder=2))
        ax.add_patch(
            Circle(
                (float(centre[0]), float(centre[1])),
                p.reach_m,
                fill=False,
                ec=style.DARK,
                lw=0.9,
                ls=(0, (5, 3)),
                zorder=1,
            )
        )
        ax.plot(*centre, marker="s", ms=4, color="black", ls="none", zorder=6)
        ax.annotate(
            "robot base",
            xy=(float(centre[0]), float(centre[1])),
            xytext=(5, -9),
            textcoords="offset points",
            fontsize=6.5,
        )
        ax.plot(tr.tcp_m[:, 0], tr.tcp_m[:, 1], color="#4D4D4D", lw=0.8, zorder=3)
        for k, person in enumerate(tr.persons):
            c = tr.centre_m[k]
            ax.plot(
                c[:, 0], c[:, 1], color=style.OKABE_ITO["blue"], lw=0.8, ls=(0, (1, 1.5)), zorder=3
            )
            known = np.flatnonzero(~np.isnan(c[:, 0]))
            if known.size:
                start = (float(c[known[0], 0]), float(c[known[0], 1]))
                ax.plot(
                    *start, marker="o", ms=3.5, mfc="white", mec=style.OKABE_ITO["blue"], zorder=4
                )
                ax.annotate(
                    f"person {person} start",
                    xy=start,
                    xytext=(4, 4),
                    textcoords="offset points",
                    fontsize=6,
                    color=style.OKABE_ITO["blue"],
                )
        order = np.argsort(np.nan_to_num(tr.r_total, nan=-1.0), kind="stable")  # high on top
        pts = tr.human_point_m[order]
        dots = ax.scatter(
            pts[:, 0],
            pts[:, 1],
            c=tr.r_total[order],
            cmap=style.HAZARD_CMAP,
            vmin=0.0,
            vmax=1.0,
            s=4,
            lw=0,
            zorder=5,
            plotnonfinite=False,
        )
        for pose in snap.persons:
            f, h = pose.head_forward, pose.head_m
            if not (np.isnan(f).any() or np.isnan(h).any()):
                ax.annotate(
                    "",
                    xy=(float(h[0] + 0.35 * f[0]), float(h[1] + 0.35 * f[1])),
                    xytext=(float(h[0]), float(h[1])),
                    zorder=6,
                    arrowprops={"arrowstyle": "-|>", "lw": 0.9, "color": style.OKABE_ITO["purple"]},
                )
        cp = snap.closest
        if cp is not None:
            ax.plot(
                [cp.human_point_m[0], cp.robot_point_m[0]],
                [cp.human_point_m[1], cp.robot_point_m[1]],
                color=style.OKABE_ITO["vermillion"],
                lw=1.4,
                marker="o",
                ms=3,
                zorder=7,
            )
        # Extent: the reach circle, the people's paths, the closest points, the capsules.
        outline = np.vstack([*_outlines(snap.robot, p.d_min_m), *people]) if people else None
        xy = [
            centre - p.reach_m,
            centre + p.reach_m,
            tr.centre_m.reshape(-1, 3)[:, :2],
            tr.human_point_m[:, :2],
        ] + ([outline] if outline is not None else [])
        allxy = np.vstack([np.atleast_2d(v) for v in xy])
        lo, hi = np.nanmin(allxy, axis=0) - 0.1, np.nanmax(allxy, axis=0) + 0.1
        # Widen the shorter side so that the data fill the box at equal scale.
        box = ax.get_position()
        box_ratio = (box.width * fig.get_figwidth()) / (box.height * fig.get_figheight())
        mid, size = (lo + hi) / 2, hi - lo
        size = np.maximum(size, [size[1] * box_ratio, size[0] / box_ratio])
        ax.set_xlim(mid[0] - size[0] / 2, mid[0] + size[0] / 2)
        ax.set_ylim(mid[1] - size[1] / 2, mid[1] + size[1] / 2)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x in the robot base frame (m)")
        ax.set_ylabel("y in the robot base frame (m)")
        box = ax.get_position()
        cax = fig.add_axes((box.x1 + 0.02, box.y0 + 0.1 * box.height, 0.018, 0.8 * box.height))
        bar = fig.colorbar(dots, cax=cax)
        bar.set_label(r"$R_\mathrm{total}$ (–) at the closest human point")
        handles = [
            _legend_line("TCP path", color="#4D4D4D", lw=0.8),
            _legend_line(
                "body-centre path of each person",
                color=style.OKABE_ITO["blue"],
                lw=0.8,
                ls=(0, (1, 1.5)),
            ),
            _legend_line(
                f"TCP reach R = {fixed(p.reach_m, 2)} m", color=style.DARK, lw=0.9, ls=(0, (5, 3))
            ),
            _legend_line(
                "closest human point, coloured by R_total",
                ls="none",
                marker="o",
                ms=4,
                mfc=style.HAZARD_CMAP(0.8),
                mec="none",
            ),
            Patch(fc=style.ROBOT_FILL, label=f"robot at the peak, t = {fixed(snap.t_s, 2)} s"),
            Patch(
                fc=style.BAND["critical"],
                label=rf"within $d_\mathrm{{min}}$ = {fixed(p.d_min_m, 2)} m of the robot at the "
                r"peak",
            ),
            Patch(fc=style.PERSON_FILL, label="person at the peak"),
            *(
                _legend_line(label, color=style.OKABE_ITO[colour], lw=lw, marker=marker, ms=3)
                for label, colour, lw, marker in (
                    ("closest pair at the peak", "vermillion", 1.4, "o"),
                    ("head forward direction at the peak", "purple", 0.9, ">"),
                )
            ),
        ]
        fig.legend(
            handles=handles,
            loc="lower center",
            ncols=3,
            fontsize=6.5,
            bbox_to_anchor=(0.5, 0.0),
            columnspacing=1.2,
        )
        caption = (
            f"Scene {name} seen from above (robot base frame, z up). Dashed circle: how far the "
            f"TCP can reach, R = {fixed(p.reach_m, 2)} m around the first joint. The separation "
            "distance and r_D are measured to the robot's surface, so the zone within d_min = "
            f"{fixed(p.d_min_m, 2)} m is drawn around the robot as posed at the peak of the total "
            f"hazard (t = {fixed(snap.t_s, 2)} s), not as a ring around the base. Dots: the human "
            "point "
            f"closest to the robot in {len(tr.frames)} evenly spaced frames, coloured by R_total."
        )
        return style.render_png(
            fig, f"{style.slug(name)}-top-view", f"{name}: top view of the workspace", caption
        )


def _eye(elev_deg: float, azim_deg: float) -> style.FloatArray:
    """Unit vector from the scene towards the viewer of a 3D axes."""
    e, a = math.radians(elev_deg), math.radians(azim_deg)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def _draw_3d(
    ax: Any,
    snap: Snapshot,
    lo: style.FloatArray,
    hi: style.FloatArray,
    eye: style.FloatArray,
    pt_per_m: float,
) -> None:
    """Capsules as round-capped thick segments, far ones first (one collection)."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    bodies: list[tuple[Capsules, str]] = [(snap.robot, "#8C8C8C")]
    bodies += [(pose.capsules, style.OKABE_ITO["sky_blue"]) for pose in snap.persons]
    segments, widths, colours, depth = [], [], [], []
    spheres, sphere_size, sphere_depth = [], [], []
    for caps, colour in bodies:
        for k in range(len(caps)):
            a, b = caps.a_m[k], caps.b_m[k]
            if np.isnan(a).any() or np.isnan(b).any():
                continue
            diameter_pt = max(1.0, 2.0 * float(caps.radius_m[k]) * pt_per_m)
            if np.allclose(a, b):
                spheres.append(a)
                sphere_size.append(diameter_pt**2)
                sphere_depth.append(float(a @ eye))
                continue
            segments.append(np.vstack([a, b]))
            widths.append(diameter_pt)
            colours.append(colour)
            depth.append(float((a + b) @ eye) / 2)
    order = np.argsort(depth, kind="stable")
    ax.add_collection3d(
        Line3DCollection(
            [segments[i] for i in order],
            linewidths=[widths[i] for i in order],
            colors=[colours[i] for i in order],
            capstyle="round",
            alpha=0.9,
        )
    )
    if spheres:
        s = np.asarray(spheres)
        ax.scatter(
            s[:, 0],
            s[:, 1],
            s[:, 2],
            s=sphere_size,
            c=style.OKABE_ITO["sky_blue"],
            depthshade=False,
            alpha=0.9,
            lw=0,
        )
    for pose in snap.persons:
        f, h = pose.head_forward, pose.head_m
        if not (np.isnan(f).any() or np.isnan(h).any()):
            tip = h + 0.4 * f
            ax.plot(*np.column_stack([h, tip]), color=style.OKABE_ITO["purple"], lw=1.3)
            ax.plot(*tip[:, None], marker="o", ms=2.5, color=style.OKABE_ITO["purple"])
        if len(snap.persons) > 1 and not np.isnan(h).any():
            ax.text(h[0], h[1], h[2] + 0.3, f"person {pose.person}", fontsize=6, ha="center")
    ax.plot(*snap.tcp_m[:, None], marker="*", ms=7, color="black", ls="none")
    cp = snap.closest
    if cp is not None:
        seg = np.column_stack([cp.human_point_m, cp.robot_point_m])
        ax.plot(*seg, color=style.OKABE_ITO["vermillion"], lw=2.0, marker="o", ms=3.5)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect((1.0, 1.0, 1.0))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))
        axis.pane.set_facecolor("#F7F7F7")
    ax.set_xlabel("x (m)", labelpad=-7)
    ax.set_ylabel("y (m)", labelpad=-7)
    ax.set_zlabel("z (m)", labelpad=-7)
    ax.tick_params(labelsize=6, pad=-3)


def fig_peak_3d(a: Assessment, snap: Snapshot) -> style.Figure:
    """``<scene>-peak-3d``: robot and people in 3D at frame ``snap`` (the peak), two views."""
    name = a.scene.meta.name
    pts = [snap.robot.a_m, snap.robot.b_m, snap.tcp_m[None], snap.reach_centre_m[None]]
    pts += [arr for pose in snap.persons for arr in (pose.capsules.a_m, pose.capsules.b_m)]
    allp = np.vstack(pts)
    centre = (np.nanmin(allp, axis=0) + np.nanmax(allp, axis=0)) / 2
    half = float(np.nanmax(np.nanmax(allp, axis=0) - np.nanmin(allp, axis=0))) / 2 + 0.15
    lo, hi = centre - half, centre + half  # a cube: equal scale on every axis
    v = snap.values
    cp = snap.closest
    target = cp.human_point_m if cp is not None else centre
    base = snap.reach_centre_m
    heading = math.degrees(math.atan2(target[1] - base[1], target[0] - base[0]))
    views = (
        (10.0, heading - 90.0, "side view, across the line robot - person"),
        (30.0, heading + 180.0 - 35.0, "oblique view from behind the robot"),
    )
    pair = (
        f"person {cp.person}: {cp.body_part} – {cp.link}, d_H = {fixed(cp.distance_m, 3)} m"
        if cp is not None
        else "nobody detected"
    )
    values = (
        f"R_total = {in_text(float(v['r_total']))}   (r_D = {in_text(float(v['r_distance']))}, "
        f"r_V = {in_text(float(v['r_velocity']))}, r_PHH = {in_text(float(v['r_phh']))})"
    )
    with style.new_figure(9.0) as fig:
        fig.text(
            0.5,
            0.985,
            f"t = {fixed(snap.t_s, 2)} s (frame {snap.frame_index}):  {values}",
            ha="center",
            va="top",
            fontsize=7.5,
        )
        fig.text(0.5, 0.935, f"closest pair: {pair}", ha="center", va="top", fontsize=7)
        width_in = fig.get_figwidth() * 0.46
        # Diameters in points: the cube's edge spans about 60 % of the axes width.
        pt_per_m = 0.6 * width_in * 72.0 / (2 * half)
        for k, (elev, azim, _) in enumerate(views):
            ax: Any = fig.add_axes(
                (0.02 + 0.5 * k, 0.1, 0.46, 0.78), projection="3d", computed_zorder=False
            )
            ax.view_init(elev=elev, azim=azim)
            _draw_3d(ax, snap, lo, hi, _eye(elev, azim), pt_per_m)
        handles = [
            _legend_line("robot capsules", color="#8C8C8C", lw=4),
            _legend_line("human capsules", color=style.OKABE_ITO["sky_blue"], lw=4),
            _legend_line(
                "closest pair", color=style.OKABE_ITO["vermillion"], lw=2, marker="o", ms=3
            ),
            _legend_line("head forward", color=style.OKABE_ITO["purple"], lw=1.3),
            _legend_line("TCP", color="black", marker="*", ms=6, ls="none"),
        ]
        fig.legend(
            handles=handles, loc="lower center", ncols=5, fontsize=6.5, bbox_to_anchor=(0.5, 0.0)
        )
        caption = (
            f"Scene {name} at the frame of the highest total hazard, t = {fixed(snap.t_s, 2)} s: "
            f"R_total = {in_text(float(v['r_total']))}; r_D = {in_text(float(v['r_distance']))} "
            f"(d_H = {in_text(float(v['distance_m']), 3)} m), r_V = "
            f"{in_text(float(v['r_velocity']))} "
            f"(v = {in_text(float(v['speed_mps']))} m/s), r_PHH = {in_text(float(v['r_phh']))} "
            f"(PHH = {in_text(float(v['phh_deg']), 0)} deg). The robot and human capsules used "
            f"for the separation distance, the closest pair ({pair}) in red, the head's "
            f"forward direction in purple, the TCP as a star. Left: {views[0][2]}; right: "
            f"{views[1][2]}; equal scale on all axes (robot base frame, m)."
        )
        return style.render_png(
            fig,
            f"{style.slug(name)}-peak-3d",
            f"{name}: robot and person at the peak of the total hazard",
            caption,
        )
