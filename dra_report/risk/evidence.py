"""Per-scene evidence for the risk rules, from a scene's hazard timeline (docs/method.md 7, 8).

:func:`scene_evidence` reads the ISO/TS 15066 columns of a timeline (``docs/formats.md``
section 6) and sums, per body region of the closest limb, the time of PFL and SSM violations,
of possible contact and of presence within ``S_p`` of the moving robot, and per scene the
exposure within ``d_reach`` and the frames that decide the possibility of avoidance. With
several persons it reads each person's own values (the per-person table) and combines them
over persons, so that one person's values are never paired with another's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from dra_report.catalog import BODY_REGIONS
from dra_report.exceedances import frame_end_times
from dra_report.indicators import V_MIN_ISO10218_MPS

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["TIMELINE_COLUMNS", "RegionEvidence", "SceneEvidence", "scene_evidence"]

#: Timeline columns :func:`scene_evidence` needs; ``pfl_violation`` and ``ssm_violation`` are
#: used when present and computed from these otherwise.
TIMELINE_COLUMNS: tuple[str, ...] = (
    "t",
    "distance_m",
    "speed_mps",
    "r_phh",
    "closest_region",
    "robot_moving",
    "protective_distance_m",
    "ssm_margin_m",
    "stopping_distance_m",
    "pfl_ratio",
)


@dataclass(frozen=True)
class RegionEvidence:
    """What one scene shows for one ISO/TS 15066 body region (the closest limb's region).

    Attributes:
        region: the body region.
        pfl_violation_s: time of PFL violations (``rho > 1`` with contact no longer avoidable
            by stopping: ``d_H <= S_s + Z_d + Z_r``) (s).
        pfl_violation_frames: number of those frames.
        pfl_ratio_max: largest ``rho`` in those frames (0 when none; infinite where transient
            contact is not permitted).
        contact_possible_s: time the region was within ``S_s + Z_d + Z_r`` of the moving
            robot, i.e. where contact could not be avoided by stopping (s).
        contact_ratio_max: largest ``rho`` in those frames (0 when none).
        contact_links: robot links of those frames (the contact points to measure).
        inside_sp_moving_s: time the region was within ``S_p`` of the moving robot (s).
        ssm_violation_s: time of SSM violations (``d_H - S_p < 0`` while the robot moves) (s).
        ssm_violation_frames: number of those frames.
        ssm_margin_min_m: smallest SSM margin in those frames (m); ``None`` when none.
    """

    region: str
    pfl_violation_s: float = 0.0
    pfl_violation_frames: int = 0
    pfl_ratio_max: float = 0.0
    contact_possible_s: float = 0.0
    contact_ratio_max: float = 0.0
    contact_links: tuple[str, ...] = ()
    inside_sp_moving_s: float = 0.0
    ssm_violation_s: float = 0.0
    ssm_violation_frames: int = 0
    ssm_margin_min_m: float | None = None


@dataclass(frozen=True)
class SceneEvidence:
    """The evidence of one scene that the risk rules use.

    Attributes:
        name: the scene's name.
        duration_s: recorded time (sum of the frame durations) (s).
        observed_s: time of the frames in which at least one person was observed (finite
            ``d_H``) (s). Frames without a person are no evidence of safety: a task whose
            scenes have ``observed_s == 0`` is not assessable from its recordings.
        d_reach_m: the reach used for the exposure (m).
        within_reach_moving_s: time a person was within ``d_reach`` of the moving robot (s).
        inside_sp_s: time with ``d_H < S_p`` (robot moving or not) (s).
        inside_sp_frames: number of those frames.
        avoidance_failed_s: time of those frames in which the robot point moved at 0.25 m/s
            or faster, or ``r_PHH`` was at or above its warning threshold, or either was
            unknown (s).
        avoidance_failed_frames: number of those frames.
        max_speed_inside_sp_mps: largest robot point speed with ``d_H < S_p`` (``None`` when
            no such frame).
        max_r_phh_inside_sp: largest ``r_PHH`` with ``d_H < S_p`` (``None`` when none).
        phh_warning: the warning threshold of ``r_PHH`` used.
        avoidance_speed_mps: the speed below which avoidance counts as possible (m/s).
        regions: one entry per body region, in the order of the body model.
    """

    name: str
    duration_s: float
    observed_s: float
    d_reach_m: float
    within_reach_moving_s: float
    inside_sp_s: float
    inside_sp_frames: int
    avoidance_failed_s: float
    avoidance_failed_frames: int
    max_speed_inside_sp_mps: float | None
    max_r_phh_inside_sp: float | None
    phh_warning: float
    avoidance_speed_mps: float = V_MIN_ISO10218_MPS
    regions: tuple[RegionEvidence, ...] = field(
        default_factory=lambda: tuple(RegionEvidence(r) for r in BODY_REGIONS)
    )

    @property
    def avoidance_possible(self) -> bool:
        """Whether every frame with ``d_H < S_p`` had a slow robot point and an attentive person."""
        return self.avoidance_failed_frames == 0

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data (non-finite numbers as ``"inf"``), read back by :meth:`from_dict`."""
        return _plain(asdict(self))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SceneEvidence:
        """The evidence written by :meth:`to_dict` (e.g. into a batch item's manifest)."""
        regions = tuple(_evidence_of(RegionEvidence, r) for r in data["regions"])
        return _evidence_of(cls, {**data, "regions": regions})

    def region(self, name: str) -> RegionEvidence:
        """The evidence of body region ``name`` (``KeyError`` for an unknown region)."""
        for r in self.regions:
            if r.region == name:
                return r
        raise KeyError(f"unknown body region '{name}'; valid: {', '.join(BODY_REGIONS)}")


def _plain(value: Any) -> Any:
    """JSON-ready copy: tuples as lists, non-finite floats as their text (``"inf"``)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    return value


def _evidence_of(kind: Any, data: Mapping[str, Any]) -> Any:
    """``kind(**data)`` with the text of non-finite floats and JSON lists turned back."""
    values: dict[str, Any] = {}
    for f in fields(kind):
        v = data[f.name]
        if isinstance(v, str) and v in ("inf", "-inf", "nan"):
            v = float(v)
        elif isinstance(v, list):
            v = tuple(v)
        values[f.name] = v
    return kind(**values)


def _bool_column(timeline: pd.DataFrame, name: str) -> NDArray[np.bool_]:
    """A boolean column with missing values as False."""
    return timeline[name].astype("boolean").fillna(False).to_numpy(dtype=bool)


def _float_column(timeline: pd.DataFrame, name: str) -> NDArray[np.float64]:
    return pd.to_numeric(timeline[name], errors="coerce").to_numpy(dtype=np.float64)


def _max(values: NDArray[np.float64]) -> float | None:
    """Largest value (NaN counts as missing), ``None`` when there is none."""
    finite = values[~np.isnan(values)]
    return float(finite.max()) if finite.size else None


def _person_tables(
    timeline: pd.DataFrame, per_person: pd.DataFrame | None, name: str
) -> list[pd.DataFrame]:
    """One table per person, each with one row per frame of ``timeline`` in its order."""
    if per_person is None:
        return [timeline]
    missing = [c for c in (*TIMELINE_COLUMNS, "person") if c not in per_person.columns]
    if missing:
        raise ValueError(f"per-person table of scene '{name}' lacks the column(s) {missing}")
    n = len(timeline)
    tables = []
    for person, rows in per_person.groupby("person", observed=True, sort=False):
        if len(rows) != n or not np.array_equal(
            _float_column(rows, "t"), _float_column(timeline, "t"), equal_nan=True
        ):
            raise ValueError(
                f"per-person table of scene '{name}': the rows of person '{person}' are not "
                f"the timeline's {n} frames in order"
            )
        tables.append(rows)
    return tables or [timeline]


def scene_evidence(
    timeline: pd.DataFrame,
    *,
    name: str,
    d_reach_m: float,
    phh_warning: float,
    uncertainty_m: float = 0.0,
    avoidance_speed_mps: float = V_MIN_ISO10218_MPS,
    per_person: pd.DataFrame | None = None,
) -> SceneEvidence:
    """The evidence of one scene, from its hazard timeline (docs/method.md sections 7 and 8).

    A frame lasts until the next frame (the last one a median sample interval), as for the
    exceedances. A PFL violation is a frame with ``pfl_ratio > 1`` and
    ``distance_m <= stopping_distance_m + uncertainty_m``; an SSM violation a frame with
    ``ssm_margin_m < 0`` while ``robot_moving``. Columns ``pfl_violation``,
    ``ssm_violation`` and ``contact_unavoidable`` are used instead when present. Frames
    without a person (NaN distance) count only in ``duration_s`` (``observed_s`` counts the
    others); a frame with ``d_H < S_p`` whose speed or ``r_PHH`` is unknown counts against
    avoidance.

    With several persons (docs/method.md section 6) the timeline's columns may come from
    different persons (``closest_region`` from the distance person, the SSM and PFL columns
    from their own), so every condition is evaluated on each person's own values of
    ``per_person`` and combined over persons: a frame counts for body region ``r`` when some
    person's own closest region is ``r`` and that person's own condition holds there, and a
    scene-wide time counts the frames in which the condition holds for some person. The
    largest and smallest values are taken over those persons and frames.

    Args:
        timeline: the scene's timeline with the columns of :data:`TIMELINE_COLUMNS` (only
            ``t`` is read from it when ``per_person`` is given).
        name: the scene's name.
        d_reach_m: reach of the robot ``d_reach`` (m).
        phh_warning: warning threshold of ``r_PHH``.
        uncertainty_m: ``Z_d + Z_r``, the position uncertainties of the sensing system and
            the robot (m).
        avoidance_speed_mps: robot point speed below which a person can avoid the contact
            (m/s; ISO 10218 reduced speed).
        per_person: with several persons, one row per (frame, person) with a ``person``
            column and every person's own values of :data:`TIMELINE_COLUMNS`
            (:attr:`dra_report.assessment.Assessment.per_person`); ``None`` for a timeline of
            one person.

    Returns:
        The scene's evidence.

    Raises:
        ValueError: a column is missing, or a person's rows of ``per_person`` are not the
            timeline's frames.
    """
    needed = ("t",) if per_person is not None else TIMELINE_COLUMNS
    missing = [c for c in needed if c not in timeline.columns]
    if missing:
        raise ValueError(f"timeline of scene '{name}' lacks the column(s) {missing}")
    t = _float_column(timeline, "t")
    dt = frame_end_times(t) - t
    tables = _person_tables(timeline, per_person, name)

    def floats(column: str) -> NDArray[np.float64]:
        return np.vstack([_float_column(tb, column) for tb in tables])

    def flags(column: str) -> NDArray[np.bool_] | None:
        if not all(column in tb.columns for tb in tables):
            return None
        return np.vstack([_bool_column(tb, column) for tb in tables])

    # (persons, frames) arrays of each person's own values
    distance = floats("distance_m")
    speed = floats("speed_mps")
    r_phh = floats("r_phh")
    s_p = floats("protective_distance_m")
    margin = floats("ssm_margin_m")
    stopping = floats("stopping_distance_m")
    ratio = floats("pfl_ratio")
    moving = np.vstack([_bool_column(tb, "robot_moving") for tb in tables])
    region_of = np.vstack([tb["closest_region"].astype(object).to_numpy() for tb in tables])
    links = (
        np.vstack([tb["closest_link"].astype(object).to_numpy() for tb in tables])
        if all("closest_link" in tb.columns for tb in tables)
        else None
    )

    with np.errstate(invalid="ignore"):
        unavoidable = flags("contact_unavoidable")
        if unavoidable is None:
            unavoidable = distance <= stopping + uncertainty_m
        pfl = flags("pfl_violation")
        if pfl is None:
            pfl = (ratio > 1.0) & unavoidable
        ssm = flags("ssm_violation")
        if ssm is None:
            ssm = (margin < 0.0) & moving
        contact = unavoidable & moving
        inside = distance < s_p
        observed = ~np.isnan(distance)
        within_reach = (distance < d_reach_m) & moving
        attentive = (speed < avoidance_speed_mps) & (r_phh < phh_warning)
    failed = inside & ~attentive

    def time_s(mask: NDArray[np.bool_]) -> float:
        """Duration of the frames in which ``mask`` holds for some person (s)."""
        return float(dt[mask.any(axis=0)].sum())

    def frames(mask: NDArray[np.bool_]) -> int:
        return int(mask.any(axis=0).sum())

    regions = []
    for region in BODY_REGIONS:
        here = region_of == region
        pfl_here, contact_here, ssm_here = pfl & here, contact & here, ssm & here
        contact_links: tuple[str, ...] = ()
        if links is not None:
            contact_links = tuple(
                sorted({str(x) for x in links[contact_here] if isinstance(x, str) and x})
            )
        regions.append(
            RegionEvidence(
                region=region,
                pfl_violation_s=time_s(pfl_here),
                pfl_violation_frames=frames(pfl_here),
                pfl_ratio_max=_max(ratio[pfl_here]) or 0.0,
                contact_possible_s=time_s(contact_here),
                contact_ratio_max=_max(ratio[contact_here]) or 0.0,
                contact_links=contact_links,
                inside_sp_moving_s=time_s(inside & moving & here),
                ssm_violation_s=time_s(ssm_here),
                ssm_violation_frames=frames(ssm_here),
                ssm_margin_min_m=(
                    float(np.nanmin(margin[ssm_here]))
                    if ssm_here.any() and not np.isnan(margin[ssm_here]).all()
                    else None
                ),
            )
        )
    return SceneEvidence(
        name=name,
        duration_s=float(dt.sum()),
        observed_s=time_s(observed),
        d_reach_m=float(d_reach_m),
        within_reach_moving_s=time_s(within_reach),
        inside_sp_s=time_s(inside),
        inside_sp_frames=frames(inside),
        avoidance_failed_s=time_s(failed),
        avoidance_failed_frames=frames(failed),
        max_speed_inside_sp_mps=_max(speed[inside]),
        max_r_phh_inside_sp=_max(r_phh[inside]),
        phh_warning=float(phh_warning),
        avoidance_speed_mps=float(avoidance_speed_mps),
        regions=tuple(regions),
    )
