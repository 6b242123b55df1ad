"""Section 1 of the hazard report, summary: the worst values the recordings hold.

Rendered by ``templates/report/summary.html.j2`` together with the register's verdict
matrix, open items and sign-off (:mod:`dra_report.report.context.register`). Each value
names the scene and time it comes from and links to the scene's section.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from dra_report.numbers import fixed, significant
from dra_report.saturation import scene_saturations

if TYPE_CHECKING:
    from dra_report.assessment import Assessment


def _extreme(
    assessments: Sequence[Assessment],
    column: str,
    *,
    largest: bool,
    where: str | None = None,
) -> tuple[float, Assessment, float] | None:
    """The largest (or smallest) finite value of a timeline column over every scene.

    ``where`` names a boolean column that selects the frames considered. Returns the value,
    the assessment and the time, or ``None`` when no frame has a value.
    """
    best: tuple[float, Assessment, float] | None = None
    for a in assessments:
        tl = a.timeline
        if column not in tl.columns or len(tl) == 0:
            continue
        values = pd.to_numeric(tl[column], errors="coerce").to_numpy(dtype=np.float64)
        keep = ~np.isnan(values)
        if where is not None and where in tl.columns:
            keep &= tl[where].astype("boolean").fillna(False).to_numpy(dtype=bool)
        if not keep.any():
            continue
        masked = np.where(keep, values, -np.inf if largest else np.inf)
        i = int(np.argmax(masked) if largest else np.argmin(masked))
        value = float(values[i])
        if best is None or (value > best[0] if largest else value < best[0]):
            best = (value, a, float(tl["t"].iloc[i]))
    return best


def worst_values(assessments: Sequence[Assessment]) -> list[dict[str, Any]]:
    """The worst recorded values over every scene, each with its scene, time and anchor.

    Rows: highest total hazard, every indicator saturated in a scene (at 1 or 0 in more than
    half of its moving frames, :mod:`dra_report.saturation`: R_total there reflects only the
    other two), smallest separation distance, largest approach speed of the
    closest robot point and smallest SSM margin, each while the robot moved (``robot_moving``:
    a hand resting on the standing gripper is no hazard and would otherwise be the smallest
    d_H), largest PFL ratio in a PFL violation, and the longest time at or above the critical
    total.
    """
    rows: list[dict[str, Any]] = []

    def add(what: str, found: tuple[float, Assessment, float] | None, text: str) -> None:
        if found is None:
            rows.append({"what": what, "value": "none", "scene": "", "anchor": "", "t": ""})
            return
        value, a, t = found
        rows.append(
            {
                "what": what,
                "value": text.format(v=value),
                "scene": a.scene.meta.name,
                "anchor": f"scene-{a.scene.meta.name}",
                "t": f"{fixed(t, 2)} s",
            }
        )

    total = _extreme(assessments, "r_total", largest=True)
    add("Highest total hazard R_total", total, "{v:.3f}")
    for a in assessments:  # what R_total says nothing about (dra_report.saturation)
        for sat in scene_saturations(a):
            rows.append(
                {
                    "what": f"Saturated indicator: {sat.headline()}",
                    "value": f"{fixed(100 * sat.share, 1)} %",
                    "scene": a.scene.meta.name,
                    "anchor": f"scene-{a.scene.meta.name}",
                    "t": "",
                }
            )
    add(
        "Smallest separation distance d_H while the robot moved",
        _extreme(assessments, "distance_m", largest=False, where="robot_moving"),
        "{v:.3f} m",
    )
    add(
        "Largest approach speed v_app of the closest robot point while the robot moved",
        _extreme(assessments, "approach_speed_mps", largest=True, where="robot_moving"),
        "{v:.3f} m/s",
    )
    add(
        "Smallest SSM margin d_H - S_p while the robot moved",
        _extreme(assessments, "ssm_margin_m", largest=False, where="robot_moving"),
        "{v:.3f} m",
    )
    pfl = _extreme(assessments, "pfl_ratio", largest=True, where="pfl_violation")
    unbounded = pfl is not None and bool(np.isinf(pfl[0]))
    text = "unbounded (no transient contact permitted)" if unbounded else "{v:.2f}"
    add("Largest PFL ratio rho in a PFL violation", pfl, text)
    longest: tuple[float, Assessment, float] | None = None
    for a in assessments:
        s = a.summary()
        crit = float(s.loc[s.indicator == "total", "time_critical_s"].iloc[0]) if len(s) else 0.0
        if crit > 0 and (longest is None or crit > longest[0]):
            longest = (crit, a, 0.0)
    if longest is None:
        rows.append(
            {
                "what": "Longest time with R_total at or above the critical threshold",
                "value": "0 s in every scene",
                "scene": "",
                "anchor": "",
                "t": "",
            }
        )
    else:
        rows.append(
            {
                "what": "Longest time with R_total at or above the critical threshold",
                "value": f"{significant(longest[0])} s",
                "scene": longest[1].scene.meta.name,
                "anchor": f"scene-{longest[1].scene.meta.name}",
                "t": "",
            }
        )
    return rows
