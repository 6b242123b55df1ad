"""Risk estimation: S, F and P of a situation from its scenes' evidence, and PLr (method 8).

The rules of docs/method.md section 8 for severity, frequency and duration of exposure and
possibility of avoidance, each returning the value with the sentence of numbers behind it, and
the ISO 13849-1 risk graph as the hazard catalog holds it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from dra_report.catalog import ANY_REGION, BODY_REGIONS, Catalog, Hazard, load_catalog
from dra_report.register import PL_LETTERS
from dra_report.risk._text import listed, secs, val
from dra_report.risk.evidence import SceneEvidence

__all__ = [
    "EXPOSURE_FRACTION",
    "RECURRENCE_PER_HOUR",
    "RISK_GRAPH_FACT",
    "Parameter",
    "ParameterEstimate",
    "Source",
    "avoidance_from_recordings",
    "frequency_from_recordings",
    "hazard_regions",
    "pl_at_least",
    "required_pl",
    "severity_from_recordings",
]

#: F2 above this recurrence (ISO 13849-1:2023: F1 at most once per 15 min).
RECURRENCE_PER_HOUR = 4.0
#: F2 above this share of the task's recorded time within d_reach of the moving robot
#: (ISO 13849-1:2023: F1 at most 1/20 of the operating time).
EXPOSURE_FRACTION = 1.0 / 20.0

#: The risk graph's fact in the hazard catalog (the one source of the PLr table).
RISK_GRAPH_FACT = "ISO13849-1-RISK-GRAPH"

Parameter = Literal["S", "F", "P"]
Source = Literal["recordings", "hand", "none"]


@dataclass(frozen=True)
class ParameterEstimate:
    """One of S, F, P of a situation, with where it comes from.

    Attributes:
        parameter: ``S``, ``F`` or ``P``.
        value: ``S1``/``S2``, ``F1``/``F2``, ``P1``/``P2``; ``None`` when neither the
            recordings nor the register give it.
        source: ``recordings``, ``hand`` (the register's estimate) or ``none``.
        evidence: a sentence with the numbers behind the value, or the hand justification.
    """

    parameter: Parameter
    value: str | None
    source: Source
    evidence: str


def hazard_regions(hazard: Hazard) -> tuple[str, ...]:
    """The body regions a hazard concerns (every region for ``any``)."""
    if ANY_REGION in hazard.body_regions:
        return BODY_REGIONS
    return tuple(hazard.body_regions)


def _regions_text(regions: Sequence[str]) -> str:
    return "any body region" if tuple(regions) == BODY_REGIONS else listed(regions)


def _observed_text(evidence: Sequence[SceneEvidence]) -> str:
    """How long a person was in view in the scenes: what the recordings' evidence covers."""
    return f"a person observed in {secs(sum(s.observed_s for s in evidence))}"


def severity_from_recordings(
    regions: Sequence[str], evidence: Sequence[SceneEvidence], catalog: Catalog
) -> ParameterEstimate:
    """S from the task's scenes: S2 on a PFL violation or a no-transient region within S_p.

    Args:
        regions: the hazard's body regions (:func:`hazard_regions`).
        evidence: the evidence of the task's scenes (at least one).
        catalog: the catalog (which regions permit transient contact).
    """
    no_transient = {r for r in regions if not catalog.body_region(r).transient_allowed}
    found: list[str] = []
    for scene in evidence:
        for r in regions:
            ev = scene.region(r)
            if ev.pfl_violation_frames:
                found.append(
                    f"PFL violation on {r} in {scene.name} for {secs(ev.pfl_violation_s)} "
                    f"(rho up to {val(ev.pfl_ratio_max)})"
                )
            if r in no_transient and ev.inside_sp_moving_s > 0:
                found.append(
                    f"{r} (no transient contact permitted) within S_p of the moving robot in "
                    f"{scene.name} for {secs(ev.inside_sp_moving_s)}"
                )
    if found:
        return ParameterEstimate("S", "S2", "recordings", "; ".join(found))
    total = sum(s.duration_s for s in evidence)
    text = f"no PFL violation on {_regions_text(regions)}"
    if no_transient:
        text += (
            f" and {listed(r for r in regions if r in no_transient)} never within S_p of the "
            "moving robot"
        )
    text += (
        f" in {listed(s.name for s in evidence)} ({secs(total)} recorded, "
        f"{_observed_text(evidence)})"
    )
    return ParameterEstimate("S", "S1", "recordings", text)


def frequency_from_recordings(
    frequency_per_hour: float, evidence: Sequence[SceneEvidence]
) -> ParameterEstimate:
    """F from the task's recurrence and the exposure its scenes show.

    Args:
        frequency_per_hour: how often the task recurs per hour.
        evidence: the evidence of the task's scenes (at least one).
    """
    total_s = sum(s.duration_s for s in evidence)
    within_s = sum(s.within_reach_moving_s for s in evidence)
    share = within_s / total_s if total_s > 0 else 0.0
    frequent = frequency_per_hour > RECURRENCE_PER_HOUR
    exposed = share > EXPOSURE_FRACTION
    recur = (
        f"the task recurs {frequency_per_hour:g} times per hour "
        f"({'more than' if frequent else 'at most'} {RECURRENCE_PER_HOUR:g})"
    )
    exposure = (
        f"a person within d_reach of the moving robot for {secs(within_s)} of {secs(total_s)} "
        f"recorded in {listed(s.name for s in evidence)} ({100 * share:.1f} %, "
        f"{'more than' if exposed else 'at most'} 1/20; {_observed_text(evidence)})"
    )
    value = "F2" if frequent or exposed else "F1"
    return ParameterEstimate("F", value, "recordings", f"{recur}; {exposure}")


def avoidance_from_recordings(evidence: Sequence[SceneEvidence]) -> ParameterEstimate:
    """P from the frames with ``d_H < S_p``: P1 only if the robot was slow and watched in all.

    Args:
        evidence: the evidence of the task's scenes (at least one).
    """
    failing = [s for s in evidence if not s.avoidance_possible]
    if failing:
        texts = []
        for s in failing:
            worst = []
            if s.max_speed_inside_sp_mps is not None:
                worst.append(f"robot point speed up to {s.max_speed_inside_sp_mps:.2f} m/s")
            if s.max_r_phh_inside_sp is not None:
                worst.append(f"r_PHH up to {val(s.max_r_phh_inside_sp)}")
            texts.append(
                f"{s.name}: {secs(s.avoidance_failed_s)} of {secs(s.inside_sp_s)} with d_H < S_p "
                f"had a robot point at {s.avoidance_speed_mps:g} m/s or faster or r_PHH at or "
                f"above the warning threshold {s.phh_warning:g}, or either unknown"
                + (f" ({', '.join(worst)})" if worst else "")
            )
        return ParameterEstimate("P", "P2", "recordings", "; ".join(texts))
    scenes = listed(s.name for s in evidence)
    inside = [s for s in evidence if s.inside_sp_frames]
    if not inside:
        total = sum(s.duration_s for s in evidence)
        return ParameterEstimate(
            "P",
            "P1",
            "recordings",
            f"no frame with d_H < S_p in {scenes} ({secs(total)} recorded, "
            f"{_observed_text(evidence)})",
        )
    speed = max(s.max_speed_inside_sp_mps or 0.0 for s in inside)
    phh = max(s.max_r_phh_inside_sp or 0.0 for s in inside)
    v_avoid = min(s.avoidance_speed_mps for s in inside)
    warning = min(s.phh_warning for s in inside)
    return ParameterEstimate(
        "P",
        "P1",
        "recordings",
        f"in all {secs(sum(s.inside_sp_s for s in inside))} with d_H < S_p in {scenes} the robot "
        f"point moved slower than {v_avoid:g} m/s (at most {speed:.2f} m/s) and r_PHH stayed "
        f"below the warning threshold {warning:g} (at most {val(phh)})",
    )


def required_pl(
    severity: str, frequency: str, avoidance: str, catalog: Catalog | None = None
) -> str:
    """PLr from the ISO 13849-1 risk graph, as the hazard catalog holds it.

    Args:
        severity: ``S1`` or ``S2``.
        frequency: ``F1`` or ``F2``.
        avoidance: ``P1`` or ``P2``.
        catalog: the catalog with the risk graph; the shipped one when ``None``.

    Returns:
        The required performance level, ``a`` to ``e``.

    Raises:
        ValueError: a parameter is not one of its two values, or the catalog's table lacks
            the path or gives no PL letter.
    """
    for value, allowed in ((severity, "S"), (frequency, "F"), (avoidance, "P")):
        if value not in (f"{allowed}1", f"{allowed}2"):
            raise ValueError(f"{allowed} must be {allowed}1 or {allowed}2, got {value!r}")
    table = (catalog or load_catalog()).fact(RISK_GRAPH_FACT).table
    path = f"{severity}{frequency}{avoidance}"
    pl = table.get(path)
    if pl not in PL_LETTERS:
        raise ValueError(
            f"the catalog's risk graph {RISK_GRAPH_FACT} gives {pl!r} for {path}, "
            f"expected one of {', '.join(PL_LETTERS)}"
        )
    return str(pl)


def pl_at_least(achieved: str, required: str) -> bool:
    """Whether performance level ``achieved`` is at least ``required`` (``a`` < ... < ``e``)."""
    return PL_LETTERS.index(achieved) >= PL_LETTERS.index(required)
