"""The validation plan: what the recordings cannot show and must be measured on the real cell.

Generated from the assessed situations (docs/method.md section 8): force and pressure at each
contact point the recordings found, the stopping time and distance, the tests of the
separation monitoring and of the other safety functions, and the tasks without a recording.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from dra_report.catalog import BODY_REGIONS, Catalog
from dra_report.register import PHASE_TITLES, Register
from dra_report.risk._text import listed, secs, val
from dra_report.risk.evidence import SceneEvidence
from dra_report.risk.verdict import Situation

__all__ = ["ValidationItem", "validation_plan"]


@dataclass(frozen=True)
class ValidationItem:
    """What the recordings cannot show and must be measured or tested on the real cell.

    Attributes:
        topic: the kind of test (``force and pressure``, ``stopping time and distance``,
            ``separation monitoring``, ``safety function``, ``task without recording``).
        subject: what is tested (a body region, a safety function, a task).
        what: what to measure or test, with the numbers the recordings give.
        situations: labels of the situations whose evaluation depends on it.
    """

    topic: str
    subject: str
    what: str
    situations: tuple[str, ...]


_STOPPING_KINDS = ("separation_monitoring", "protective_stop", "safety_rated_monitored_stop")


def validation_plan(
    register: Register,
    situations: Sequence[Situation],
    evidence_by_scene: Mapping[str, SceneEvidence],
    catalog: Catalog,
    *,
    stopping_time_s: float | None = None,
) -> tuple[ValidationItem, ...]:
    """What the recordings cannot show and must be measured or tested on the real cell.

    - **force and pressure**: per body region where the recordings bring the moving robot
      within ``S_s + Z_d + Z_r`` (contact possible): measure force and pressure at those
      contact points (robot links) against the ISO/TS 15066 limits;
    - **stopping time and distance**: the protective separation distance and the PFL contact
      condition rest on the stopping time used for the recordings;
    - **separation monitoring**: per SSM safety function, the sensor tests;
    - **safety function**: per other safety function that situations rely on, its test and
      the verification of its PL;
    - **task without recording**: per task without scenes, or whose scenes show no person in
      any frame, record or observe it.

    Args:
        register: the register.
        situations: the assessed situations (:func:`assess_register`).
        evidence_by_scene: the scenes' evidence, by scene name.
        catalog: the catalog (body model limits).
        stopping_time_s: the stopping time the recordings were assessed with (s), printed.

    Returns:
        The items, each naming the situations that depend on it.
    """
    items: list[ValidationItem] = []
    recorded = [s for s in situations if s.scenes]
    for region in BODY_REGIONS:
        labels: list[str] = []
        scenes: list[str] = []
        links: set[str] = set()
        duration_s, ratio = 0.0, 0.0
        for s in recorded:
            if region not in s.regions:
                continue
            hit = False
            for name in s.scenes:
                ev = evidence_by_scene[name].region(region)
                if ev.contact_possible_s > 0 or ev.pfl_violation_frames:
                    hit = True
                    if name not in scenes:
                        scenes.append(name)
                        duration_s += ev.contact_possible_s
                        ratio = max(ratio, ev.contact_ratio_max, ev.pfl_ratio_max)
                        links.update(ev.contact_links)
            if hit:
                labels.append(s.label)
        if not labels:
            continue
        body = catalog.body_region(region)
        if body.transient_allowed:
            limit = (
                f"limits quasi-static {body.max_force_n:g} N and {body.max_pressure_n_per_cm2:g} "
                f"N/cm^2, transient {body.transient_max_force_n:g} N (ISO/TS 15066 Annex A)"
            )
        else:
            limit = (
                "transient contact is not permitted (ISO/TS 15066 Annex A): show that the "
                f"design prevents it; quasi-static limit {body.max_force_n:g} N"
            )
        at = f" against {listed(sorted(links))}" if links else ""
        items.append(
            ValidationItem(
                topic="force and pressure",
                subject=region,
                what=(
                    f"measure the contact force and pressure on {region}{at} with a "
                    f"force-pressure measurement device at the speeds, payload and poses of "
                    f"{listed(scenes)}; {limit}. The recordings show {secs(duration_s)} where "
                    f"contact could not be avoided by stopping (rho up to {val(ratio)})"
                ),
                situations=tuple(labels),
            )
        )
    if recorded:
        used = f" ({stopping_time_s:g} s used)" if stopping_time_s is not None else ""
        items.append(
            ValidationItem(
                topic="stopping time and distance",
                subject="robot",
                what=(
                    "measure the stopping time and distance of the robot for the stop the "
                    "protective devices trigger, at the speeds, payload and poses of the "
                    f"recordings: S_p and the PFL contact condition rest on the stopping "
                    f"time{used}; a longer measured time invalidates the results from the "
                    "recordings"
                ),
                situations=tuple(s.label for s in recorded),
            )
        )
    for f in register.spec.safety_functions:
        relying = tuple(
            s.label for s in situations if any(g.id == f.id for g in s.safety_functions)
        )
        if not relying:
            continue
        pl = f"PL {f.pl_achieved}, category {f.category}"
        if f.kind == "separation_monitoring":
            what = (
                f"test {f.name}: detection of a test piece at the boundary of the protective "
                "field in every approach direction of the recordings, response time and "
                "resulting protective separation distance against the S_p used for the "
                f"recordings, behaviour when the sensor is blinded or faulty; verify {pl}"
            )
            topic = "separation monitoring"
        else:
            stop = " and the stopping time it gives" if f.kind in _STOPPING_KINDS else ""
            what = f"functional test of {f.name}{stop} on the cell; verify {pl}"
            if f.evidence:
                what += f" (evidence: {f.evidence})"
            topic = "safety function"
        items.append(ValidationItem(topic=topic, subject=f.id, what=what, situations=relying))
    for task in register.spec.tasks:
        if any(evidence_by_scene[name].observed_s > 0 for name in task.scenes):
            continue
        concerned = tuple(s.label for s in situations if s.task_id == task.id)
        if not concerned:
            continue
        record = f"record '{task.name}' ({PHASE_TITLES[task.phase]}) on the cell"
        if task.scenes:
            record = (
                f"no person is observed in any frame of {listed(task.scenes)}: check the "
                f"sensor's field of view and the scenes' time offsets, {record} again"
            )
        items.append(
            ValidationItem(
                topic="task without recording",
                subject=task.id,
                what=(
                    f"{record} and assess it, or estimate S, F and P by hand in the register "
                    "and confirm the estimates by observing the task"
                ),
                situations=concerned,
            )
        )
    return tuple(items)
