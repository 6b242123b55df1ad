"""Figures of the hazard report, drawn with matplotlib and returned as PNG images.

Presentation only: every number drawn comes from :mod:`dra_report.indicators` (the method
curves), an :class:`~dra_report.assessment.Assessment` (timelines, exceedances) or
:mod:`dra_report.snapshot` (geometry at chosen frames); nothing is re-derived here.

The figures are :class:`matplotlib.figure.Figure` objects rendered by Agg, never pyplot: they
neither touch nor depend on pyplot's global state or the user's backend, and they are freed as
soon as the function that drew them returns (nothing else refers to them). The style is fixed
(:data:`STYLE`, applied with ``rc_context`` while a figure is built) for an A4 report: 16 cm
wide at 150 dpi, the Okabe-Ito colour-blind-safe palette, a sequential light-to-dark scale for
hazard values (:data:`HAZARD_CMAP`, readable in grey print), every axis labelled with its
quantity and unit (hazard values are dimensionless, ``(–)``), the thresholds named as in the
cell. Margins are fixed per figure rather than computed by a layout engine, which halves the
drawing time. PNG files carry no date or software version: the same input gives the same bytes.

Figure names (unique within one report, usable as HTML ids and file names):

============================  =============================================================
``method-distance``           r_D over d_H for several alpha (paper Fig. 1 and this cell)
``method-velocity``           heat map of r_V over speed and theta (paper Fig. 2)
``method-phh``                r_PHH over PHH for several c (paper Fig. 3)
``<scene>-indicators``        the four indicators over time, thresholds and exceedances
``<scene>-closest``           separation distance, closest body part and robot link
``<scene>-top-view``          top view: reach, robot at the peak, paths, closest points
``<scene>-peak-3d``           robot and people in 3D at the peak of the total hazard
``comparison-<scenario>``     dangerous vs non-dangerous run, the paper's four case-study
                              plots as four panels of one figure
============================  =============================================================

Long timelines are drawn from at most :data:`MAX_LINE_POINTS` points per line by a min/max
envelope (:func:`downsample_minmax`), which keeps every peak; the categorical strips are drawn
from run lengths and lose nothing.
"""

from __future__ import annotations

import base64
import io
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import matplotlib as mpl
import numpy as np
from cycler import cycler
from matplotlib.collections import PolyCollection
from matplotlib.colors import LinearSegmentedColormap
from matplotlib.figure import Figure as MplFigure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch
from matplotlib.ticker import MaxNLocator
from numpy.typing import ArrayLike, NDArray

from dra_report import indicators as ind
from dra_report.exceedances import frame_end_times

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from dra_report.assessment import Assessment
    from dra_report.parameters import Parameters
    from dra_report.snapshot import Capsules, Snapshot

__all__ = [
    "DPI",
    "HAZARD_CMAP",
    "MAX_LINE_POINTS",
    "STYLE",
    "WIDTH_CM",
    "Figure",
    "comparison_figures",
    "downsample_minmax",
    "method_figures",
    "scene_figures",
]

FloatArray = NDArray[np.float64]

#: Figure width (cm): the text width of an A4 page with 2.5 cm margins.
WIDTH_CM = 16.0
#: Resolution of the PNG images (dots per inch).
DPI = 150
#: Most points drawn per line of a time series (min/max envelope beyond).
MAX_LINE_POINTS = 4000
#: Most frames whose geometry the top view recomputes (evenly spaced, plus the peak).
TOP_VIEW_FRAMES = 2000

#: Okabe & Ito (2008) colour-blind-safe palette.
OKABE_ITO = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "purple": "#CC79A7",
}
_GREY = "#8C8C8C"
_DARK = "#333333"
_ROBOT_FILL = "#A6A6A6"
_PERSON_FILL = "#B9DDF3"
#: Background bands of the threshold levels, and the exceedance bars and threshold lines.
_BAND = {"warning": "#FCEBC7", "critical": "#F8D3C0"}
_LEVEL = {"warning": OKABE_ITO["orange"], "critical": OKABE_ITO["vermillion"]}
_LEVEL_TEXT = {"warning": "#7A5600", "critical": "#8A2C00"}
#: Dash patterns of a family of curves (the cell's own curve is solid and bold).
_DASHES = [(0, (1, 1.2)), (0, (3, 1.5)), (0, (6, 2)), (0, (6, 1.5, 1, 1.5)), (0, (2, 2))]

#: Indicator -> (symbol in mathtext, name, line colour).
INDICATOR_STYLE = {
    "distance": (r"$r_\mathrm{D}$", "distance hazard", OKABE_ITO["blue"]),
    "velocity": (r"$r_\mathrm{V}$", "velocity hazard", OKABE_ITO["green"]),
    "phh": (r"$r_\mathrm{PHH}$", "head-orientation hazard", OKABE_ITO["purple"]),
    "total": (r"$R_\mathrm{total}$", "total hazard", OKABE_ITO["black"]),
}
_PANEL_LABEL = {"distance": "distance", "velocity": "velocity", "phh": "head", "total": "total"}
#: Hazard colour scale: sequential, lightness falling as the hazard rises (prints in grey).
HAZARD_CMAP = LinearSegmentedColormap.from_list(
    "dra_hazard", ["#FFF3B0", "#FDB24C", "#F0652A", "#BD0026", "#5C0015"]
)

#: The rcParams of every figure.
STYLE: dict[Any, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 8.0,
    "axes.titlesize": 8.0,
    "axes.titlelocation": "left",
    "axes.titlepad": 4.0,
    "axes.labelsize": 8.0,
    "xtick.labelsize": 7.0,
    "ytick.labelsize": 7.0,
    "legend.fontsize": 7.0,
    "legend.frameon": False,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.linewidth": 0.6,
    "axes.grid": True,
    "grid.color": "#E6E6E6",
    "grid.linewidth": 0.5,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "xtick.major.size": 3.0,
    "ytick.major.size": 3.0,
    "lines.linewidth": 1.2,
    "axes.prop_cycle": cycler(color=list(OKABE_ITO.values())),
    "mathtext.default": "regular",
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "svg.hashsalt": "dra_report",
    "path.simplify": True,
    "image.interpolation": "nearest",
}


@dataclass(frozen=True)
class Figure:
    """One rendered figure of the report.

    Attributes:
        name: unique id within a report (``method-distance``, ``<scene>-indicators``).
        title: one-line title (plain text).
        caption: what the figure shows and its key numbers (plain text).
        png: the PNG image (150 dpi, 16 cm wide).
    """

    name: str
    title: str
    caption: str
    png: bytes

    def data_uri(self) -> str:
        """The PNG as a ``data:image/png;base64,...`` URI, for ``<img src=...>``."""
        return "data:image/png;base64," + base64.b64encode(self.png).decode("ascii")


# --------------------------------------------------------------------------- helpers


@contextmanager
def _figure(height_cm: float) -> Iterator[MplFigure]:
    """A styled figure of the report's width (cm-based margins are set by the caller)."""
    with mpl.rc_context(STYLE):
        yield MplFigure(figsize=(WIDTH_CM / 2.54, height_cm / 2.54))


def _margins(
    fig: MplFigure,
    *,
    left: float,
    right: float,
    top: float,
    bottom: float,
    hspace: float = 0.2,
    wspace: float = 0.2,
) -> None:
    """Place the subplot grid with margins given in cm."""
    width_cm, height_cm = fig.get_figwidth() * 2.54, fig.get_figheight() * 2.54
    fig.subplots_adjust(
        left=left / width_cm,
        right=1.0 - right / width_cm,
        top=1.0 - top / height_cm,
        bottom=bottom / height_cm,
        hspace=hspace,
        wspace=wspace,
    )


def _render(fig: MplFigure, name: str, title: str, caption: str) -> Figure:
    buffer = io.BytesIO()
    # Called inside _figure's style context. No "Software" entry (and Agg writes no date):
    # the bytes depend on the figure only.
    fig.savefig(buffer, format="png", dpi=DPI, metadata={"Software": None})
    return Figure(name=name, title=title, caption=caption, png=buffer.getvalue())


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-") or "scene"


def _fmt(x: float | None, digits: int = 2) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def _levels(thresholds: Any, name: str) -> tuple[float, float] | None:
    """(warning, critical) of one indicator from a ThresholdsSpec or a mapping; None if absent."""
    if thresholds is None:
        return None
    if isinstance(thresholds, Mapping):
        level = thresholds.get(name)
    else:
        level = getattr(thresholds, name, None)
    if level is None:
        return None
    if isinstance(level, Mapping):
        return float(level["warning"]), float(level["critical"])
    return float(level.warning), float(level.critical)


def downsample_minmax(
    x: ArrayLike, y: ArrayLike, max_points: int = MAX_LINE_POINTS
) -> tuple[FloatArray, FloatArray]:
    """At most ``max_points`` points of a line, keeping each bucket's minimum and maximum.

    The samples are cut into about ``max_points / 2`` consecutive buckets of equal size; each
    contributes its smallest and its largest value in time order, so no peak or dip is lost.
    NaN values are ignored; an all-NaN bucket gives NaN points (a break in the line).

    Args:
        x: abscissae (increasing), shape (N,).
        y: values, shape (N,).
        max_points: most points returned (>= 2).

    Returns:
        ``(x, y)`` unchanged when ``N <= max_points``, else the envelope points.
    """
    xs = np.asarray(x, dtype=np.float64)
    ys = np.asarray(y, dtype=np.float64)
    n = ys.shape[0]
    if n <= max_points:
        return xs, ys
    size = -(-n // max(1, int(max_points) // 2))
    rows = -(-n // size)
    padded = np.full(rows * size, np.nan)
    padded[:n] = ys
    block = padded.reshape(rows, size)
    nan = np.isnan(block)
    hi = np.argmax(np.where(nan, -np.inf, block), axis=1)
    lo = np.argmin(np.where(nan, np.inf, block), axis=1)
    base = np.arange(rows) * size
    pairs = np.column_stack([base + np.minimum(lo, hi), base + np.maximum(lo, hi)])
    idx = np.minimum(pairs.reshape(-1), n - 1)
    return xs[idx], ys[idx]


def _runs(codes: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Start indices and lengths of the runs of equal codes."""
    if codes.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    starts = np.concatenate(([0], np.flatnonzero(np.diff(codes)) + 1)).astype(np.int64)
    lengths = np.diff(np.concatenate((starts, [codes.size]))).astype(np.int64)
    return starts, lengths


def _threshold_bands(ax: Axes, levels: tuple[float, float] | None) -> None:
    """Warning and critical bands behind a hazard curve, named on the right."""
    if levels is None:
        return
    warning, critical = levels
    ax.axhspan(warning, critical, color=_BAND["warning"], lw=0, zorder=0)
    ax.axhspan(critical, 1.0, color=_BAND["critical"], lw=0, zorder=0)
    trans = ax.get_yaxis_transform()
    for value, level in ((warning, "warning"), (critical, "critical")):
        ax.text(
            1.006,
            value,
            f"{level} {value:g}",
            transform=trans,
            fontsize=6,
            va="center",
            ha="left",
            color=_LEVEL_TEXT[level],
            clip_on=False,
        )


def _level_lines(ax: Axes, levels: tuple[float, float] | None) -> None:
    """Warning and critical levels as dashed horizontal lines (method figures)."""
    if levels is None:
        return
    trans = ax.get_yaxis_transform()
    for value, level in ((levels[0], "warning"), (levels[1], "critical")):
        ax.axhline(value, color=_LEVEL[level], lw=0.8, ls=(0, (4, 2)), zorder=1)
        ax.text(
            0.995,
            value + 0.012,
            f"{level} {value:g}",
            transform=trans,
            ha="right",
            va="bottom",
            fontsize=6,
            color=_LEVEL_TEXT[level],
        )


def _hazard_axis(ax: Axes) -> None:
    ax.set_ylim(-0.03, 1.13)
    ax.set_yticks([0.0, 0.25, 0.5, 0.75, 1.0])


def _exceedance_bars(ax: Axes, exceedances: Any, indicator: str) -> None:
    """The exceedance intervals of one indicator as bars above the curve (y 1.04 to 1.11)."""
    if exceedances is None or len(exceedances) == 0:
        return
    rows = exceedances[exceedances["indicator"] == indicator]
    for level, (y0, height) in (("warning", (1.04, 0.07)), ("critical", (1.0575, 0.035))):
        sel = rows[rows["level"] == level]
        if len(sel):
            starts = sel["start_s"].to_numpy(dtype=np.float64)
            durations = sel["duration_s"].to_numpy(dtype=np.float64)
            spans = list(zip(starts, durations, strict=True))
            ax.broken_barh(spans, (y0, height), facecolors=_LEVEL[level], lw=0, zorder=3)


def _line(ax: Axes, t: FloatArray, y: FloatArray, **kwargs: Any) -> list[Line2D]:
    tx, yx = downsample_minmax(t, y)
    return ax.plot(tx, yx, **kwargs)


def _time_limits(ax: Axes, t: FloatArray) -> None:
    if t.size:
        end = float(frame_end_times(t)[-1])
        ax.set_xlim(float(t[0]), end if end > t[0] else float(t[0]) + 1.0)


def _nan_max(values: FloatArray) -> float:
    return float(np.nanmax(values)) if values.size and not np.isnan(values).all() else math.nan


def _nan_min(values: FloatArray) -> float:
    return float(np.nanmin(values)) if values.size and not np.isnan(values).all() else math.nan


# --------------------------------------------------------------------------- method figures


def _family(base: Sequence[float], value: float) -> list[tuple[float, Any]]:
    """(parameter, dash) of a family of curves plus the cell's value (dash None).

    The dash follows the family member, so the same alpha looks the same in every panel; a
    member within 8 % of the cell's value is left out.
    """
    kept = [(f, _DASHES[k % len(_DASHES)]) for k, f in enumerate(base)]
    kept = [(f, d) for f, d in kept if abs(f - value) > 0.08 * abs(value)]
    return sorted([*kept, (value, None)], key=lambda fd: fd[0])


def _with_break(x: FloatArray, at: float) -> FloatArray:
    """Sample points ``x`` plus the points just below and at ``at`` (a discontinuity)."""
    return np.unique(np.concatenate([x, [np.nextafter(at, -np.inf), at]]))


def _nan_at(x: FloatArray, y: FloatArray, at: float) -> tuple[FloatArray, FloatArray]:
    """Insert a NaN between the two sides of the jump at ``at``, so it is drawn as a break."""
    k = int(np.searchsorted(x, at))
    return np.insert(x, k, np.nan), np.insert(y, k, np.nan)


def _crossing(x: FloatArray, y: FloatArray, level: float) -> float:
    """First ``x`` (in the given order) at which the sampled curve ``y`` reaches ``level``."""
    hit = np.flatnonzero(y >= level)
    return float(x[hit[0]]) if hit.size else math.nan


def _mark_x(ax: Axes, x: float, label: str) -> None:
    """A vertical reference line named above the axes."""
    ax.axvline(x, color=_GREY, lw=0.8, ls=":", zorder=1)
    ax.text(
        x,
        1.01,
        label,
        transform=ax.get_xaxis_transform(),
        ha="center",
        va="bottom",
        fontsize=6.5,
        color=_DARK,
    )


def _distance_panel(
    ax: Axes, params: Parameters, d_min_m: float, family: Sequence[tuple[float, Any]]
) -> FloatArray:
    d_reach = params.d_reach_m
    d = _with_break(np.linspace(0.0, 1.15 * d_reach, 600), d_reach)
    d = np.unique(np.concatenate([d, [d_min_m]]))
    for alpha, dash in family:
        r = ind.distance_hazard(d, d_min=d_min_m, d_reach=d_reach, alpha=alpha)
        xs, ys = _nan_at(d, r, d_reach)
        if dash is None:
            ax.plot(
                xs,
                ys,
                color=OKABE_ITO["black"],
                lw=2.0,
                zorder=4,
                label=rf"$\alpha$ = {alpha:.3g} 1/m (this cell)",
            )
        else:
            ax.plot(
                xs, ys, color=OKABE_ITO["blue"], lw=1.0, ls=dash, label=rf"$\alpha$ = {alpha:g} 1/m"
            )
    if d_min_m > 0:
        _mark_x(ax, d_min_m, rf"$d_\mathrm{{min}}$ = {d_min_m:.2f} m")
    _mark_x(ax, d_reach, rf"$d_\mathrm{{reach}}$ = {d_reach:.2f} m")
    ax.set_xlim(0.0, float(d[-1]))
    ax.set_ylim(-0.03, 1.05)
    ax.set_xlabel(r"separation distance $d_\mathrm{H}$ (m)")
    return d


def _method_distance(params: Parameters, thresholds: Any) -> Figure:
    base = [1.0, 2.0, 5.0, 10.0]
    levels = _levels(thresholds, "distance")
    cell_family = _family(base, params.alpha_per_m)
    with _figure(7.4) as fig:
        _margins(fig, left=1.4, right=0.4, top=1.0, bottom=2.1, wspace=0.12)
        left, right = fig.subplots(1, 2, sharey=True)
        _distance_panel(left, params, 0.0, [(a, _DASHES[k]) for k, a in enumerate(base)])
        left.set_ylabel(r"distance hazard $r_\mathrm{D}$ (–)")
        left.set_title(r"as in the paper (Fig. 1): $d_\mathrm{min}$ = 0", pad=12)
        d = _distance_panel(right, params, params.d_min_m, cell_family)
        right.set_title("this cell", pad=12)
        _level_lines(right, levels)
        handles, labels = right.get_legend_handles_labels()
        fig.legend(
            handles,
            labels,
            loc="lower center",
            ncols=len(labels),
            handlelength=2.8,
            bbox_to_anchor=(0.5, 0.0),
        )
        edge = float(
            ind.distance_hazard(
                np.nextafter(params.d_reach_m, 0.0),
                d_min=params.d_min_m,
                d_reach=params.d_reach_m,
                alpha=params.alpha_per_m,
            )
        )
        caption = (
            "Distance hazard r_D over the separation distance d_H (paper Eq. 3). Left: the "
            "paper's Fig. 1 form with d_min = 0 for several alpha (steeper with larger alpha). "
            f"Right: this cell, d_min = {params.d_min_m:.3f} m (r_D = 1 at and below), "
            f"d_reach = {params.d_reach_m:.3f} m (r_D = 0 at and beyond, {edge:.3g} just "
            f"below), alpha = {params.alpha_per_m:.3f} 1/m (bold)."
        )
        if levels is not None:
            r = ind.distance_hazard(
                d, d_min=params.d_min_m, d_reach=params.d_reach_m, alpha=params.alpha_per_m
            )
            far_first = slice(None, None, -1)
            x_w = _crossing(d[far_first], r[far_first], levels[0])
            x_c = _crossing(d[far_first], r[far_first], levels[1])
            caption += (
                f" With this cell's thresholds r_D is at or above warning ({levels[0]:g}) for "
                f"d_H <= {_fmt(x_w)} m and at or above critical ({levels[1]:g}) for d_H <= "
                f"{_fmt(x_c)} m."
            )
        return _render(fig, "method-distance", "Distance hazard r_D (paper Eq. 3, Fig. 1)", caption)


def _method_velocity(params: Parameters, thresholds: Any) -> Figure:
    v_max, v_min, beta = params.v_max_mps, params.v_min_mps, params.beta
    speed = np.linspace(0.0, 1.2 * v_max, 481)
    theta_deg = np.linspace(0.0, 180.0, 181)
    vv, tt = np.meshgrid(speed, theta_deg)
    r = ind.velocity_hazard(vv, np.cos(np.radians(tt)), v_min=v_min, v_max=v_max, beta=beta)
    levels = _levels(thresholds, "velocity")
    with _figure(7.0) as fig:
        _margins(fig, left=1.4, right=2.3, top=0.7, bottom=1.0)
        ax = fig.subplots()
        ax.grid(False)
        dv = float(speed[1] - speed[0])
        image = ax.imshow(
            r,
            origin="lower",
            aspect="auto",
            cmap=HAZARD_CMAP,
            vmin=0.0,
            vmax=1.0,
            extent=(-dv / 2, float(speed[-1]) + dv / 2, -0.5, 180.5),
        )
        box = ax.get_position()
        cax = fig.add_axes((box.x1 + 0.015, box.y0, 0.018, box.height))
        bar = fig.colorbar(image, cax=cax)
        bar.set_label(r"velocity hazard $r_\mathrm{V}$ (–)")
        if levels is not None:
            moving = np.where(vv >= v_min, r, np.nan)  # the jump at V_min is not a contour
            cs = ax.contour(
                speed,
                theta_deg,
                moving,
                levels=sorted(set(levels)),
                colors=[_DARK, "white"][: len(set(levels))],  # white on the dark high end
                linewidths=0.9,
                linestyles=["--", "-"][: len(set(levels))],
            )
            names = {levels[0]: "warning", levels[1]: "critical"}
            ax.clabel(cs, fmt=lambda v: f"{names.get(v, '')} {v:g}", fontsize=6, inline=True)
            for value, level in zip(levels, ("warning", "critical"), strict=True):
                warn = level == "warning"
                bar.ax.axhline(
                    value, color=_DARK if warn else "white", lw=0.9, ls="--" if warn else "-"
                )
        _mark_x(ax, v_min, rf"$V_\mathrm{{min}}$ = {v_min:g} m/s")
        _mark_x(ax, v_max, rf"$V_\mathrm{{max}}$ = {v_max:g} m/s")
        jump = float(ind.velocity_hazard(v_min, 1.0, v_min=v_min, v_max=v_max, beta=beta))
        ax.annotate(
            f"jump at $V_\\mathrm{{min}}$: 0 → up to {jump:.2f}\n(direction term)",
            xy=(v_min, 20.0),
            xytext=(v_min + 0.1 * v_max, 30.0),
            fontsize=6.5,
            arrowprops={"arrowstyle": "->", "lw": 0.7},
            ha="left",
            va="center",
            bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "none", "alpha": 0.85},
        )
        ax.set_xlabel(r"speed $v$ of the robot point closest to the person (m/s)")
        ax.set_ylabel(r"angle $\theta$ to the person (deg)")
        ax.set_yticks([0, 30, 60, 90, 120, 150, 180])
        away = float(ind.velocity_hazard(v_max, -1.0, v_min=v_min, v_max=v_max, beta=beta))
        caption = (
            "Velocity hazard r_V over the speed v of the robot point closest to the person and "
            "the angle theta between its velocity and the direction to the person (paper Eq. 8, "
            f"Fig. 2; theta = 0: moving straight at the person), for this cell: V_min = "
            f"{v_min:g} m/s, V_max = {v_max:g} m/s, beta = {beta:g}. r_V = 0 below V_min and "
            f"jumps at V_min to (1 - beta)(1 + cos theta)/2 (at most {jump:.2f}) by design; at "
            f"V_max it is 1 moving towards the person and {away:.2f} moving away."
        )
        if levels is not None:
            head_on = ind.velocity_hazard(speed, 1.0, v_min=v_min, v_max=v_max, beta=beta)
            caption += (
                " Contours: this cell's thresholds; moving straight at the person r_V reaches "
                f"warning ({levels[0]:g}) from v = {_fmt(_crossing(speed, head_on, levels[0]))} "
                f"m/s and critical ({levels[1]:g}) from v = "
                f"{_fmt(_crossing(speed, head_on, levels[1]))} m/s."
            )
        return _render(fig, "method-velocity", "Velocity hazard r_V (paper Eq. 8, Fig. 2)", caption)


def _method_phh(params: Parameters, thresholds: Any) -> Figure:
    sat = params.saturation_deg
    angle = _with_break(np.linspace(0.0, 180.0, 721), sat)
    levels = _levels(thresholds, "phh")
    with _figure(6.6) as fig:
        _margins(fig, left=1.4, right=0.4, top=0.7, bottom=1.0)
        ax = fig.subplots()
        for c, dash in _family([15.0, 30.0, 60.0, 90.0], params.c_deg):
            xs, ys = _nan_at(angle, ind.phh_hazard(angle, c_deg=c, saturation_deg=sat), sat)
            if dash is None:
                ax.plot(
                    xs,
                    ys,
                    color=OKABE_ITO["black"],
                    lw=2.0,
                    zorder=4,
                    label=f"c = {c:.3g} deg (this cell)",
                )
            else:
                ax.plot(xs, ys, color=OKABE_ITO["purple"], lw=1.0, ls=dash, label=f"c = {c:g} deg")
        _mark_x(ax, sat, rf"$PHH_\mathrm{{sat}}$ = {sat:g} deg ($r_\mathrm{{PHH}}$ = 1 from here)")
        _level_lines(ax, levels)
        ax.set_xlim(0.0, 180.0)
        ax.set_xticks(np.arange(0, 181, 30))
        ax.set_ylim(-0.03, 1.05)
        ax.set_xlabel("head yaw deviation PHH from the direction to the TCP (deg)")
        ax.set_ylabel(r"head-orientation hazard $r_\mathrm{PHH}$ (–)")
        ax.legend(loc="lower right", handlelength=2.8)
        caption = (
            "Head-orientation hazard r_PHH over the yaw deviation PHH between the head's "
            "forward direction and the direction from the head to the TCP (paper Eq. 9, Fig. 3) "
            f"for several c; this cell's c = {params.c_deg:.2f} deg in bold. r_PHH = 1 from "
            f"PHH_sat = {sat:g} deg (the operator cannot see the robot)."
        )
        if levels is not None:
            r = ind.phh_hazard(angle, c_deg=params.c_deg, saturation_deg=sat)
            caption += (
                f" With this cell's thresholds r_PHH reaches warning ({levels[0]:g}) from PHH = "
                f"{_fmt(_crossing(angle, r, levels[0]), 1)} deg and critical ({levels[1]:g}) "
                f"from PHH = {_fmt(_crossing(angle, r, levels[1]), 1)} deg."
            )
        return _render(
            fig, "method-phh", "Head-orientation hazard r_PHH (paper Eq. 9, Fig. 3)", caption
        )


def method_figures(params: Parameters, thresholds: Any = None) -> list[Figure]:
    """The paper's three method figures, drawn for one cell's parameters.

    Args:
        params: the cell's derived parameters (:func:`dra_report.derive_parameters`).
        thresholds: the cell's thresholds (``cell.spec.thresholds``, or a mapping
            ``{indicator: {"warning": w, "critical": c}}``) to draw into the curves and name
            in the captions; None draws none.

    Returns:
        ``method-distance``, ``method-velocity`` and ``method-phh``.
    """
    return [
        _method_distance(params, thresholds),
        _method_velocity(params, thresholds),
        _method_phh(params, thresholds),
    ]


# --------------------------------------------------------------------------- scene figures


def _indicator_panels(
    fig: MplFigure,
    runs: Sequence[tuple[Assessment, str, Mapping[str, Any]]],
    order: Sequence[str],
    *,
    exceedances: bool,
) -> list[Axes]:
    """Stacked hazard panels sharing t; ``runs`` are (assessment, label, line style)."""
    axes = fig.subplots(len(order), 1, sharex=True)
    thresholds = runs[0][0].cell.spec.thresholds
    for ax, name in zip(axes, order, strict=True):
        symbol, _, colour = INDICATOR_STYLE[name]
        _threshold_bands(ax, _levels(thresholds, name))
        for assessment, label, style in runs:
            tl = assessment.timeline
            t = tl["t"].to_numpy(dtype=np.float64)
            kwargs = {"color": colour, "lw": 1.0, **style}
            _line(ax, t, tl[f"r_{name}"].to_numpy(dtype=np.float64), label=label, **kwargs)
            if exceedances:
                _exceedance_bars(ax, assessment.exceedances, name)
        _hazard_axis(ax)
        ax.set_ylabel(f"{_PANEL_LABEL[name]}\n{symbol} (–)")
    return list(axes)


def _fig_indicators(a: Assessment, peak: int) -> Figure:
    tl = a.timeline
    t = tl["t"].to_numpy(dtype=np.float64)
    name = a.scene.meta.name
    with _figure(13.5) as fig:
        _margins(fig, left=1.6, right=1.6, top=0.9, bottom=1.0, hspace=0.22)
        order = ("distance", "velocity", "phh", "total")
        axes = _indicator_panels(fig, [(a, "", {})], order, exceedances=True)
        total = tl["r_total"].to_numpy(dtype=np.float64)
        ax = axes[-1]
        if t.size and not np.isnan(total[peak]):
            ax.plot([t[peak]], [total[peak]], "o", ms=4, mfc="white", mec="black", zorder=5)
            ax.annotate(
                f"peak {total[peak]:.2f} at t = {t[peak]:.2f} s",
                xy=(t[peak], total[peak]),
                xytext=(6, -12),
                textcoords="offset points",
                fontsize=6.5,
            )
        _time_limits(ax, t)
        ax.set_xlabel("time t (s)")
        handles = [
            Patch(fc=_BAND["warning"], label="warning band"),
            Patch(fc=_BAND["critical"], label="critical band"),
            Patch(fc=_LEVEL["warning"], label="exceedance interval: warning"),
            Patch(fc=_LEVEL["critical"], label="exceedance interval: critical"),
        ]
        fig.legend(
            handles=handles, loc="upper center", ncols=4, fontsize=6.5, bbox_to_anchor=(0.5, 1.0)
        )
        summary = a.summary().set_index("indicator")
        parts = [
            f"{INDICATOR_STYLE[n][1]} max {_fmt(float(summary.loc[n, 'max']))}, "
            f"{summary.loc[n, 'time_warning_s']:.2f} s at or above warning, "
            f"{summary.loc[n, 'time_critical_s']:.2f} s at or above critical"
            for n in order
        ]
        span = f"{t[0]:.2f} s to {t[-1]:.2f} s" if t.size else "no frames"
        caption = (
            f"Scene {name}: the hazard indicators per frame (maximum over persons), {span}. The "
            "shaded bands are the cell's warning and critical levels; the bars above each curve "
            f"are its exceedance intervals ({len(a.exceedances)} in all, runs closer than "
            f"{a.cell.spec.assessment.merge_gap_s:g} s merged). " + "; ".join(parts) + "."
        )
        return _render(
            fig, f"{_slug(name)}-indicators", f"{name}: hazard indicators over time", caption
        )


def _strip(ax: Axes, t: FloatArray, ends: FloatArray, values: Any, colour: str) -> list[str]:
    """Categorical strip: one row per category that occurs, bars where it is the value."""
    cat = values.astype("category")
    codes = cat.cat.codes.to_numpy().astype(np.int64)
    names = [str(c) for c in cat.cat.categories]
    present = [k for k in range(len(names)) if (codes == k).any()]
    starts, lengths = _runs(codes)
    for row, k in enumerate(present):
        sel = codes[starts] == k
        s, last = starts[sel], starts[sel] + lengths[sel] - 1
        spans = list(zip(t[s], ends[last] - t[s], strict=True))
        ax.broken_barh(spans, (row - 0.35, 0.7), facecolors=colour, lw=0)
    ax.set_yticks(range(len(present)))
    ax.set_yticklabels([names[k] for k in present])
    ax.set_ylim(-0.6, max(len(present), 1) - 0.4)
    ax.grid(axis="y", visible=False)
    return [names[k] for k in present]


def _n_present(values: Any) -> int:
    return max(1, int((values.astype("category").value_counts() > 0).sum()))


def _fig_closest(a: Assessment) -> Figure:
    tl = a.timeline
    t = tl["t"].to_numpy(dtype=np.float64)
    ends = frame_end_times(t)
    p = a.parameters
    name = a.scene.meta.name
    quality = tl["data_quality"].astype(str)
    flagged = bool((quality != "ok").any())
    strips = [
        ("closest_body_part", "body part", "closest body part (limb or head)", OKABE_ITO["purple"]),
        ("closest_link", "robot link", "closest robot link", OKABE_ITO["green"]),
    ]
    if flagged:
        strips.append(("data_quality", "data quality", "data-quality flag of the frame", _GREY))
    rows_cm = [0.42 * _n_present(tl[col]) + 0.4 for col, *_ in strips]
    dist_cm, gap_cm = 3.6, 0.85
    height = 0.6 + dist_cm + sum(rows_cm) + gap_cm * len(strips) + 1.0
    with _figure(height) as fig:
        ratios = [dist_cm, *rows_cm]
        _margins(
            fig,
            left=2.8,
            right=1.6,
            top=0.6,
            bottom=1.0,
            hspace=gap_cm / (sum(ratios) / len(ratios)),
        )
        axes = fig.subplots(len(ratios), 1, sharex=True, height_ratios=ratios)
        ax = axes[0]
        distance = tl["distance_m"].to_numpy(dtype=np.float64)
        ax.axhspan(0.0, p.d_min_m, color=_BAND["critical"], lw=0, zorder=0)
        _line(ax, t, distance, color=OKABE_ITO["blue"], lw=1.0)
        trans = ax.get_yaxis_transform()
        for y, text in ((p.d_min_m, r"$d_\mathrm{min}$"), (p.d_reach_m, r"$d_\mathrm{reach}$")):
            ax.axhline(y, color=_GREY, lw=0.8, ls=":")
            ax.text(1.006, y, f"{text} {y:.2f} m", transform=trans, fontsize=6, va="center")
        top = _nan_max(distance)
        ax.set_ylim(0.0, max(top if math.isfinite(top) else 0.0, p.d_reach_m) * 1.08)
        ax.set_ylabel(r"$d_\mathrm{H}$ (m)")
        ax.set_title(
            r"separation distance $d_\mathrm{H}$ of the closest pair "
            "(robot surface to human surface)"
        )
        for axk, (col, ylabel, title, colour) in zip(axes[1:], strips, strict=True):
            values = quality if col == "data_quality" else tl[col]
            _strip(axk, t, ends, values, colour)
            axk.set_ylabel(ylabel)
            axk.set_title(title)
        _time_limits(axes[-1], t)
        axes[-1].set_xlabel("time t (s)")
        n = max(len(tl), 1)
        shares = {}
        for col in ("closest_body_part", "closest_link"):
            counts = tl[col].value_counts()
            counts = counts[counts > 0]
            shares[col] = ", ".join(f"{k} ({100 * v / n:.0f} %)" for k, v in counts.head(3).items())
        below = float(np.mean(distance <= p.d_min_m)) if len(tl) else 0.0
        caption = (
            f"Scene {name}: separation distance d_H between the robot's surface and the closest "
            "human body part (of the person behind r_D), and which body part and robot link "
            f"form that pair. d_H <= d_min = {p.d_min_m:.2f} m (shaded, r_D = 1) in "
            f"{100 * below:.0f} % of the frames; smallest d_H {_fmt(_nan_min(distance), 3)} m. "
            f"Most often closest: {shares['closest_body_part'] or 'none'}; robot links "
            f"{shares['closest_link'] or 'none'}."
        )
        if flagged:
            caption += " The bottom strip marks the frames with a data-quality flag."
        return _render(
            fig,
            f"{_slug(name)}-closest",
            f"{name}: separation distance, closest body part and robot link",
            caption,
        )


def _stadium(a: FloatArray, b: FloatArray, radius: float, n: int = 10) -> FloatArray:
    """Outline, shape (2 n, 2), of the points within ``radius`` of the 2D segment [a, b]."""
    d = b - a
    heading = math.atan2(d[1], d[0]) if float(np.hypot(d[0], d[1])) > 1e-12 else 0.0
    half = np.linspace(-math.pi / 2, math.pi / 2, n)
    around_b = b + radius * np.column_stack([np.cos(heading + half), np.sin(heading + half)])
    back = heading + math.pi + half
    around_a = a + radius * np.column_stack([np.cos(back), np.sin(back)])
    return np.vstack([around_b, around_a])


def _outlines(caps: Capsules, grow_m: float = 0.0) -> list[FloatArray]:
    """Top-view outlines of capsules (grown by ``grow_m``); unknown ones are left out."""
    out = []
    for k in range(len(caps)):
        a, b = caps.a_m[k, :2], caps.b_m[k, :2]
        if not (np.isnan(a).any() or np.isnan(b).any()):
            out.append(_stadium(a, b, float(caps.radius_m[k]) + grow_m))
    return out


def _fig_top_view(a: Assessment, snap: Snapshot) -> Figure:
    from dra_report.snapshot import trajectory

    p = a.parameters
    name = a.scene.meta.name
    tr = trajectory(a, max_frames=TOP_VIEW_FRAMES, include=[snap.frame_index])
    centre = snap.reach_centre_m[:2]
    with _figure(13.0) as fig:
        _margins(fig, left=1.4, right=2.4, top=0.3, bottom=3.0)
        ax = fig.subplots()
        # The zone within d_min of the robot at the peak: the top view of the Minkowski sum of
        # its capsules and a ball of radius d_min (exact: a ball projects to a disc).
        ax.add_collection(
            PolyCollection(
                _outlines(snap.robot, p.d_min_m), fc=_BAND["critical"], ec="none", zorder=1
            )
        )
        ax.add_collection(
            PolyCollection(_outlines(snap.robot), fc=_ROBOT_FILL, ec="none", zorder=2)
        )
        people = [o for pose in snap.persons for o in _outlines(pose.capsules)]
        ax.add_collection(PolyCollection(people, fc=_PERSON_FILL, ec="none", zorder=2))
        ax.add_patch(
            Circle(
                (float(centre[0]), float(centre[1])),
                p.reach_m,
                fill=False,
                ec=_DARK,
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
            ax.plot(c[:, 0], c[:, 1], color=OKABE_ITO["blue"], lw=0.8, ls=(0, (1, 1.5)), zorder=3)
            known = np.flatnonzero(~np.isnan(c[:, 0]))
            if known.size:
                start = (float(c[known[0], 0]), float(c[known[0], 1]))
                ax.plot(*start, marker="o", ms=3.5, mfc="white", mec=OKABE_ITO["blue"], zorder=4)
                ax.annotate(
                    f"person {person} start",
                    xy=start,
                    xytext=(4, 4),
                    textcoords="offset points",
                    fontsize=6,
                    color=OKABE_ITO["blue"],
                )
        order = np.argsort(np.nan_to_num(tr.r_total, nan=-1.0), kind="stable")  # high on top
        pts = tr.human_point_m[order]
        dots = ax.scatter(
            pts[:, 0],
            pts[:, 1],
            c=tr.r_total[order],
            cmap=HAZARD_CMAP,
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
                    arrowprops={"arrowstyle": "-|>", "lw": 0.9, "color": OKABE_ITO["purple"]},
                )
        cp = snap.closest
        if cp is not None:
            ax.plot(
                [cp.human_point_m[0], cp.robot_point_m[0]],
                [cp.human_point_m[1], cp.robot_point_m[1]],
                color=OKABE_ITO["vermillion"],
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
            Line2D([], [], color="#4D4D4D", lw=0.8, label="TCP path"),
            Line2D(
                [],
                [],
                color=OKABE_ITO["blue"],
                lw=0.8,
                ls=(0, (1, 1.5)),
                label="body-centre path of each person",
            ),
            Line2D(
                [],
                [],
                color=_DARK,
                lw=0.9,
                ls=(0, (5, 3)),
                label=f"TCP reach R = {p.reach_m:.2f} m",
            ),
            Line2D(
                [],
                [],
                ls="none",
                marker="o",
                ms=4,
                mfc=HAZARD_CMAP(0.8),
                mec="none",
                label="closest human point, coloured by R_total",
            ),
            Patch(fc=_ROBOT_FILL, label=f"robot at the peak, t = {snap.t_s:.2f} s"),
            Patch(
                fc=_BAND["critical"],
                label=rf"within $d_\mathrm{{min}}$ = {p.d_min_m:.2f} m of the robot at the peak",
            ),
            Patch(fc=_PERSON_FILL, label="person at the peak"),
            Line2D(
                [],
                [],
                color=OKABE_ITO["vermillion"],
                lw=1.4,
                marker="o",
                ms=3,
                label="closest pair at the peak",
            ),
            Line2D(
                [],
                [],
                color=OKABE_ITO["purple"],
                lw=0.9,
                marker=">",
                ms=3,
                label="head forward direction at the peak",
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
            f"TCP can reach, R = {p.reach_m:.2f} m around the first joint. The separation "
            "distance and r_D are measured to the robot's surface, so the zone within d_min = "
            f"{p.d_min_m:.2f} m is drawn around the robot as posed at the peak of the total "
            f"hazard (t = {snap.t_s:.2f} s), not as a ring around the base. Dots: the human point "
            f"closest to the robot in {len(tr.frames)} evenly spaced frames, coloured by R_total."
        )
        return _render(
            fig, f"{_slug(name)}-top-view", f"{name}: top view of the workspace", caption
        )


def _eye(elev_deg: float, azim_deg: float) -> FloatArray:
    """Unit vector from the scene towards the viewer of a 3D axes."""
    e, a = math.radians(elev_deg), math.radians(azim_deg)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def _draw_3d(
    ax: Any, snap: Snapshot, lo: FloatArray, hi: FloatArray, eye: FloatArray, pt_per_m: float
) -> None:
    """Capsules as round-capped thick segments, far ones first (one collection)."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    bodies: list[tuple[Capsules, str]] = [(snap.robot, "#8C8C8C")]
    bodies += [(pose.capsules, OKABE_ITO["sky_blue"]) for pose in snap.persons]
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
            c=OKABE_ITO["sky_blue"],
            depthshade=False,
            alpha=0.9,
            lw=0,
        )
    for pose in snap.persons:
        f, h = pose.head_forward, pose.head_m
        if not (np.isnan(f).any() or np.isnan(h).any()):
            tip = h + 0.4 * f
            ax.plot(*np.column_stack([h, tip]), color=OKABE_ITO["purple"], lw=1.3)
            ax.plot(*tip[:, None], marker="o", ms=2.5, color=OKABE_ITO["purple"])
        if len(snap.persons) > 1 and not np.isnan(h).any():
            ax.text(h[0], h[1], h[2] + 0.3, f"person {pose.person}", fontsize=6, ha="center")
    ax.plot(*snap.tcp_m[:, None], marker="*", ms=7, color="black", ls="none")
    cp = snap.closest
    if cp is not None:
        seg = np.column_stack([cp.human_point_m, cp.robot_point_m])
        ax.plot(*seg, color=OKABE_ITO["vermillion"], lw=2.0, marker="o", ms=3.5)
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


def _fig_peak_3d(a: Assessment, snap: Snapshot) -> Figure:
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
        f"person {cp.person}: {cp.body_part} – {cp.link}, d_H = {cp.distance_m:.3f} m"
        if cp is not None
        else "nobody detected"
    )
    values = (
        f"R_total = {_fmt(float(v['r_total']))}   (r_D = {_fmt(float(v['r_distance']))}, "
        f"r_V = {_fmt(float(v['r_velocity']))}, r_PHH = {_fmt(float(v['r_phh']))})"
    )
    with _figure(9.0) as fig:
        fig.text(
            0.5,
            0.985,
            f"t = {snap.t_s:.2f} s (frame {snap.frame_index}):  {values}",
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
            Line2D([], [], color="#8C8C8C", lw=4, label="robot capsules"),
            Line2D([], [], color=OKABE_ITO["sky_blue"], lw=4, label="human capsules"),
            Line2D(
                [], [], color=OKABE_ITO["vermillion"], lw=2, marker="o", ms=3, label="closest pair"
            ),
            Line2D([], [], color=OKABE_ITO["purple"], lw=1.3, label="head forward"),
            Line2D([], [], color="black", marker="*", ms=6, ls="none", label="TCP"),
        ]
        fig.legend(
            handles=handles, loc="lower center", ncols=5, fontsize=6.5, bbox_to_anchor=(0.5, 0.0)
        )
        caption = (
            f"Scene {name} at the frame of the highest total hazard, t = {snap.t_s:.2f} s: "
            f"R_total = {_fmt(float(v['r_total']))}; r_D = {_fmt(float(v['r_distance']))} "
            f"(d_H = {_fmt(float(v['distance_m']), 3)} m), r_V = {_fmt(float(v['r_velocity']))} "
            f"(v = {_fmt(float(v['speed_mps']))} m/s), r_PHH = {_fmt(float(v['r_phh']))} "
            f"(PHH = {_fmt(float(v['phh_deg']), 0)} deg). The robot and human capsules used "
            f"for the separation distance, the closest pair ({pair}) in red, the head's "
            f"forward direction in purple, the TCP as a star. Left: {views[0][2]}; right: "
            f"{views[1][2]}; equal scale on all axes (robot base frame, m)."
        )
        return _render(
            fig,
            f"{_slug(name)}-peak-3d",
            f"{name}: robot and person at the peak of the total hazard",
            caption,
        )


def scene_figures(assessment: Assessment) -> list[Figure]:
    """The figures of one assessed scene.

    Args:
        assessment: the assessment (:func:`dra_report.assess`).

    Returns:
        ``<scene>-indicators`` (the four indicators over time with threshold bands and
        exceedance intervals), ``<scene>-closest`` (separation distance, closest body part and
        robot link over time, data-quality flags if any), ``<scene>-top-view`` (workspace from
        above: reach, robot and its d_min zone at the peak, paths, closest points coloured by
        R_total) and ``<scene>-peak-3d`` (robot and people in 3D at the peak of R_total); an
        empty list for a timeline without frames.
    """
    from dra_report.snapshot import peak_frame, snapshot

    if len(assessment.timeline) == 0:
        return []
    peak = peak_frame(assessment)
    snap = snapshot(assessment, peak)
    return [
        _fig_indicators(assessment, peak),
        _fig_closest(assessment),
        _fig_top_view(assessment, snap),
        _fig_peak_3d(assessment, snap),
    ]


# --------------------------------------------------------------------------- comparison


def comparison_figures(dangerous: Assessment, safe: Assessment) -> list[Figure]:
    """The paper's case-study comparison of one scenario in both conditions.

    One figure with four panels sharing t, in the paper's order (total, velocity, distance
    and PHH hazard), rather than the paper's four figures: the reader compares the indicators
    at the same instant. The dangerous run is dashed red, the non-dangerous one solid blue (as
    in the paper), on the threshold bands of ``dangerous``'s cell.

    Args:
        dangerous: the assessment of the dangerous condition.
        safe: the assessment of the non-dangerous condition.

    Returns:
        ``comparison-<scenario>`` (one figure).
    """
    scenario = dangerous.scene.meta.scenario
    if safe.scene.meta.scenario != scenario:
        scenario = f"{scenario}-vs-{safe.scene.meta.scenario}"
    runs = [
        (
            dangerous,
            f"dangerous ({dangerous.scene.meta.name})",
            {"color": OKABE_ITO["vermillion"], "ls": (0, (4, 2)), "lw": 1.1},
        ),
        (
            safe,
            f"non-dangerous ({safe.scene.meta.name})",
            {"color": OKABE_ITO["blue"], "ls": "-", "lw": 1.1},
        ),
    ]
    order = ("total", "velocity", "distance", "phh")
    title = scenario.replace("-", " ").capitalize()
    with _figure(13.5) as fig:
        _margins(fig, left=1.6, right=1.6, top=0.8, bottom=1.0, hspace=0.22)
        axes = _indicator_panels(fig, runs, order, exceedances=False)
        t_all = np.concatenate([r[0].timeline["t"].to_numpy(dtype=np.float64) for r in runs])
        if t_all.size:
            axes[-1].set_xlim(float(np.nanmin(t_all)), float(np.nanmax(t_all)))
        axes[-1].set_xlabel("time t (s)")
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(
            handles,
            labels,
            loc="upper center",
            ncols=2,
            fontsize=7,
            bbox_to_anchor=(0.5, 1.0),
            handlelength=3.0,
        )
        sd = dangerous.summary().set_index("indicator")
        ss = safe.summary().set_index("indicator")
        parts = [
            f"{INDICATOR_STYLE[n][1]} max {_fmt(float(sd.loc[n, 'max']))} vs "
            f"{_fmt(float(ss.loc[n, 'max']))}, at or above warning "
            f"{sd.loc[n, 'time_warning_s']:.1f} s vs {ss.loc[n, 'time_warning_s']:.1f} s"
            for n in order
        ]
        caption = (
            f"{title} scenario: dangerous (dashed red) against non-dangerous (solid blue) "
            "condition, as in the paper's case study; " + "; ".join(parts) + ". The bands are "
            "the cell's warning and critical levels."
        )
        return [
            _render(
                fig,
                f"comparison-{_slug(scenario)}",
                f"{title}: dangerous vs non-dangerous condition",
                caption,
            )
        ]


# --------------------------------------------------------------------------- configurations

_CONFIG_COLOURS = ("blue", "vermillion", "green", "orange", "purple", "sky_blue", "black")


def configuration_overlay(runs: Sequence[tuple[str, Assessment]]) -> Figure:
    """One scene assessed in several cells: every indicator over time, one line per cell.

    Args:
        runs: (cell label, assessment of the scene in that cell); the first is the reference.

    Returns:
        ``configurations-<scene>`` (one figure with four panels sharing t).
    """
    scene = runs[0][1].scene.meta.name
    palette = [OKABE_ITO[c] for c in _CONFIG_COLOURS if c in OKABE_ITO] or [_DARK]
    styled = [
        (
            a,
            label,
            {
                "color": palette[i % len(palette)],
                "ls": _DASHES[i % len(_DASHES)] if i else "-",
                "lw": 1.1,
            },
        )
        for i, (label, a) in enumerate(runs)
    ]
    order = ("total", "distance", "velocity", "phh")
    with _figure(13.5) as fig:
        _margins(fig, left=1.6, right=1.6, top=0.9, bottom=1.0, hspace=0.22)
        axes = _indicator_panels(fig, styled, order, exceedances=False)
        axes[-1].set_xlabel("time t (s)")
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(
            handles,
            labels,
            loc="upper center",
            ncols=min(4, len(runs)),
            fontsize=7,
            bbox_to_anchor=(0.5, 1.0),
            handlelength=3.0,
        )
        parts = [
            f"{label}: total max {_fmt(_nan_max(a.timeline['r_total'].to_numpy(dtype=np.float64)))}"
            for label, a in runs
        ]
        caption = (
            f"Scene {scene} assessed in each cell configuration: total, distance, velocity and "
            f"head-orientation hazard over time, one line per cell (bands: the first cell's "
            f"warning and critical levels); " + "; ".join(parts) + "."
        )
        return _render(
            fig, f"configurations-{_slug(scene)}", f"{scene}: cell configurations", caption
        )


def sweep_figures(table: Any, keys: Sequence[str]) -> list[Figure]:
    """Key figures of a parameter sweep against the swept value(s).

    Args:
        table: :func:`dra_report.comparison.sweep_table` (one row per variant, scene, indicator).
        keys: the swept cell keys (one or two); with two, one line per value of the second.

    Returns:
        ``sweep-<scene>`` per scene: maximum of every indicator and time at or above the
        critical level of the total, against the first swept key.
    """
    figures = []
    x_key = keys[0]
    group_key = keys[1] if len(keys) > 1 else None
    for scene in dict.fromkeys(table["scene"]):
        sub = table[table["scene"] == scene]
        with _figure(9.0) as fig:
            _margins(fig, left=1.5, right=0.5, top=0.9, bottom=1.2, wspace=0.3)
            ax_max, ax_time = fig.subplots(1, 2)
            groups = [(None, sub)] if group_key is None else list(sub.groupby(group_key, sort=True))
            for gi, (gval, gsub) in enumerate(groups):
                ls = _DASHES[gi % len(_DASHES)] if gi else "-"
                suffix = "" if gval is None else f", {str(group_key).split('.')[-1]} = {gval:g}"
                for name in INDICATOR_STYLE:
                    rows = gsub[gsub["indicator"] == name].sort_values(x_key)
                    symbol, _, colour = INDICATOR_STYLE[name]
                    ax_max.plot(
                        rows[x_key],
                        rows["max"],
                        marker="o",
                        ms=3,
                        color=colour,
                        ls=ls,
                        label=f"{symbol}{suffix}",
                    )
                rows = gsub[gsub["indicator"] == "total"].sort_values(x_key)
                ax_time.plot(
                    rows[x_key],
                    rows["time_critical_s"],
                    marker="o",
                    ms=3,
                    ls=ls,
                    color=_LEVEL["critical"],
                    label=f"critical{suffix}",
                )
                ax_time.plot(
                    rows[x_key],
                    rows["time_warning_s"],
                    marker="s",
                    ms=3,
                    ls=ls,
                    color=_LEVEL["warning"],
                    label=f"warning{suffix}",
                )
            ax_max.set_ylim(-0.02, 1.05)
            ax_max.set_ylabel("maximum of the indicator (–)")
            ax_time.set_ylabel("time of R_total at or above level (s)")
            for ax in (ax_max, ax_time):
                ax.set_xlabel(x_key)
                ax.legend(fontsize=6)
            fig.suptitle(f"{scene}: sweep of {', '.join(keys)}", fontsize=8)
            caption = (
                f"Scene {scene}: the maximum of every indicator (left) and the time the total "
                f"hazard spends at or above the warning and critical levels (right), against "
                f"{x_key}"
                + (f", one line style per value of {group_key}" if group_key else "")
                + "."
            )
            figures.append(_render(fig, f"sweep-{_slug(scene)}", f"{scene}: sweep", caption))
    return figures
