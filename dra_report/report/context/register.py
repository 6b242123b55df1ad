"""The risk register in the hazard report: summary, situations, verdicts, validation plan.

Plain data from a :class:`dra_report.risk.RiskAssessment` (docs/method.md section 8) for the
partials ``report/summary.html.j2`` (section 1: verdict matrix, worst recorded values, open
items, sign-off), ``report/register_limits.html.j2`` (the register's limits of the machinery
in section 2), ``report/situations.html.j2`` (hazardous situations in section 4, S, F, P and
PLr in section 5), ``report/verdicts.html.j2`` (section 6) and
``report/validation_plan.html.j2`` (section 7). Without a register :func:`register_context`
gives ``risk = None`` and the templates say that no verdict can be given.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from dra_report.catalog import BODY_REGIONS
from dra_report.register import MEASURE_KIND_TITLES, PHASE_TITLES
from dra_report.risk import (
    ADEQUATELY_REDUCED,
    MEASURES_REQUIRED,
    NOT_ASSESSABLE,
    PENDING_VALIDATION,
    VERDICTS,
)

if TYPE_CHECKING:
    from dra_report.risk import RiskAssessment, Situation

#: Per verdict: the letter and symbol printed in the matrix cell (readable without colour)
#: and the CSS class that colours it.
VERDICT_MARKS: dict[str, dict[str, str]] = {
    ADEQUATELY_REDUCED: {"letter": "A", "symbol": "\u2713", "css": "verdict-ok"},
    MEASURES_REQUIRED: {"letter": "M", "symbol": "\u2717", "css": "verdict-measures"},
    PENDING_VALIDATION: {"letter": "V", "symbol": "\u25cb", "css": "verdict-pending"},
    NOT_ASSESSABLE: {"letter": "N", "symbol": "?", "css": "verdict-open"},
}

#: How the sign-off lines are titled, in signing order.
SIGN_OFF_LINES = (
    ("prepared_by", "Prepared by"),
    ("reviewed_by", "Reviewed by"),
    ("approved_by", "Approved by"),
)

SOURCE_TITLES = {
    "body model": "body model (ISO/TS 15066) at v_u",
    "catalog": "hazard catalog",
    "register": "risk register",
    "recordings": "from the recordings",
    "unrestricted speed": "unrestricted speed v_u",
    "hand": "estimated by hand",
    "none": "not given",
}

#: How a validation item's status is printed, with the CSS class that colours it.
STATUS_CSS = {"passed": "verdict-ok", "failed": "verdict-measures", "open": "verdict-pending"}


def slug(text: str) -> str:
    """An HTML id fragment: letters, digits and ``-`` only."""
    return re.sub(r"[^A-Za-z0-9]+", "-", text).strip("-").lower()


def situation_anchor(task_id: str, hazard_id: str) -> str:
    """The anchor of a situation's entry in the risk estimation (``sit-<task>-<hazard>``)."""
    return f"sit-{slug(task_id)}-{slug(hazard_id)}"


def register_context(risk: RiskAssessment | None, scene_anchors: dict[str, str]) -> dict[str, Any]:
    """``risk``: the register's part of the report, or ``None`` without a register.

    Args:
        risk: the assessed register (:func:`dra_report.risk.assess_register`), or ``None``.
        scene_anchors: the anchor of each scene's section, by scene name.
    """
    if risk is None:
        return {"risk": None}
    register = risk.register
    spec = register.spec
    statuses = {v.id: v.status for v in risk.validation_plan}
    situations = [_situation(s, scene_anchors, statuses) for s in risk.situations]
    by_label = {s.label: s for s in risk.situations}

    def link_of(label: str) -> dict[str, str]:
        s = by_label[label]
        return {"label": label, "anchor": situation_anchor(s.task_id, s.hazard_id)}

    return {
        "risk": {
            "info": {
                "id": spec.info.id,
                "title": spec.info.title,
                "cell": spec.info.cell,
                "machinery": spec.info.machinery,
                "revision": spec.info.revision,
                "file": register.path.name if register.path is not None else "",
            },
            "limits": spec.limits,
            "misuse": [
                {
                    "number": i + 1,
                    "description": m.description,
                    "situations": [
                        {
                            "label": f"{r.task} / {r.hazard}",
                            "anchor": situation_anchor(r.task, r.hazard),
                        }
                        for r in m.situations
                    ],
                }
                for i, m in enumerate(spec.limits.foreseeable_misuse)
            ],
            "not_applicable_phases": [
                {"phase": PHASE_TITLES[n.phase], "reason": n.reason}
                for n in spec.not_applicable_phases
            ],
            "hazard_groups": [
                {
                    "id": g.group_id,
                    "number": g.number,
                    "name": g.name,
                    "disposition": g.disposition,
                    "open": g.disposition == "no disposition",
                    "situations": len(g.situations),
                    "hazards": list(
                        dict.fromkeys(by_label[label].hazard_id for label in g.situations)
                    ),
                    "covered_by": g.covered_by,
                    "not_relevant": g.not_relevant,
                }
                for g in risk.hazard_groups
            ],
            "persons": list(spec.persons),
            "tasks": _tasks(risk, situations, scene_anchors),
            "matrix": verdict_matrix(risk),
            "marks": [{"verdict": v, **VERDICT_MARKS[v]} for v in VERDICTS],
            "counts": risk.verdict_counts(),
            "conclusion": conclusion_context(risk),
            "situations": situations,
            "checks": [_check(risk, c) for c in risk.safety_function_checks],
            "open_items": open_items_context(risk),
            "information_for_use": list(risk.information_for_use),
            "validation_plan": [_plan_item(v) for v in risk.validation_plan],
            "accepted_risks": list(spec.accepted_risks),
            "robot_standard_pl": risk.robot_standard_pl,
            "evidence_basis": risk.evidence_basis,
            "sign_off": sign_off_context(risk),
        }
    }


def verdict_matrix(risk: RiskAssessment) -> dict[str, Any]:
    """Tasks (rows, register order) by hazards (columns, first-mention order), one verdict each.

    A cell is ``None`` where the task does not list the hazard.
    """
    hazards: dict[str, str] = {}
    for situation in risk.situations:
        hazards.setdefault(situation.hazard_id, situation.hazard_title)
    by = {(x.task_id, x.hazard_id): x for x in risk.situations}
    rows = []
    for task in risk.register.spec.tasks:
        cells: list[dict[str, str] | None] = []
        for hazard_id in hazards:
            s = by.get((task.id, hazard_id))
            cells.append(
                None
                if s is None
                else {
                    "verdict": s.verdict,
                    "anchor": situation_anchor(s.task_id, s.hazard_id),
                    "plr": s.plr or "",
                    **VERDICT_MARKS[s.verdict],
                }
            )
        phase = PHASE_TITLES[task.phase]
        rows.append({"task_id": task.id, "name": task.name, "phase": phase, "cells": cells})
    columns = [
        {"key": f"H{i}", "id": h, "title": t} for i, (h, t) in enumerate(hazards.items(), start=1)
    ]
    return {"hazards": columns, "rows": rows}


#: What to do about the situations of each verdict that blocks approval.
_ACTIONS = {
    NOT_ASSESSABLE: "record the task on the cell and assess it, or estimate S, F and P by hand "
    "in the register with a justification (validation plan, section 7)",
    MEASURES_REQUIRED: "reduce the risk further or complete the evidence; the reason for each "
    "is given in section 6",
    PENDING_VALIDATION: "carry out the validation items of section 7 that close them and "
    "record the results in the register's validation_results",
}


def conclusion_context(risk: RiskAssessment) -> dict[str, Any]:
    """The conclusion for the cell: statement, blocking situations, design changes.

    ``blocking`` groups the situations that block approval by verdict (worst first), each
    group with what to do and the situations linked (their reasons are in section 6; a
    link's title repeats it); ``design_changes`` groups the situations that need one by
    hazard, with the catalog's inherently-safe-design options once per hazard.
    """
    c = risk.conclusion
    by = {s.label: s for s in risk.situations}

    def link(label: str) -> dict[str, str]:
        s = by[label]
        return {"label": label, "anchor": situation_anchor(s.task_id, s.hazard_id)}

    reasons = {label: (verdict, reason) for label, verdict, reason in c.blocking}
    blocking = []
    for verdict in (NOT_ASSESSABLE, MEASURES_REQUIRED, PENDING_VALIDATION):
        labels = [label for label, (v, _) in reasons.items() if v == verdict]
        if labels:
            blocking.append(
                {
                    "verdict": verdict,
                    "count": len(labels),
                    "action": _ACTIONS[verdict],
                    "situations": [
                        {**link(label), "reason": reasons[label][1]} for label in labels
                    ],
                    **VERDICT_MARKS[verdict],
                }
            )
    changes: dict[str, dict[str, Any]] = {}
    for label, options in c.design_changes:
        hazard = by[label].hazard_id
        group = changes.setdefault(
            hazard,
            {"hazard": hazard, "title": by[label].hazard_title, "options": list(options),
             "situations": []},
        )  # fmt: skip
        group["situations"].append(link(label))
    return {
        "statement": c.statement,
        "ready": c.ready_for_approval,
        "blocking": blocking,
        "design_changes": list(changes.values()),
        "accepted": [link(label) for label in c.accepted],
        "synthetic_only": [link(label) for label in c.synthetic_only],
    }


def open_items_context(risk: RiskAssessment) -> list[dict[str, Any]]:
    """The open items for the summary besides the situations (the conclusion lists those).

    The validation-plan items without a result are one row, their ids linked to section 7
    (the protocol states each test there); every other item (a safety function below PLr,
    an S_p term left at its default, the sign-off) in full.
    """
    rows: list[dict[str, Any]] = []
    waiting = [o.topic for o in risk.open_items if o.kind == "validation"]
    if waiting:
        rows.append(
            {
                "topic": f"{len(waiting)} validation item{'s' if len(waiting) != 1 else ''}",
                "text": "no result recorded yet: carry out the tests of section 7 and record "
                "each result in the register's validation_results",
                "links": [{"label": i, "anchor": f"vp-{i.lower()}"} for i in waiting],
                "css": "verdict-pending",
                "symbol": VERDICT_MARKS[PENDING_VALIDATION]["symbol"],
                "letter": VERDICT_MARKS[PENDING_VALIDATION]["letter"],
            }
        )
    rows += [
        {"topic": o.topic, "text": o.text, "links": [], "css": "", "symbol": ""}
        for o in risk.open_items
        if o.kind not in ("situation", "validation")
    ]
    return rows


def sign_off_context(risk: RiskAssessment) -> dict[str, Any]:
    """The sign-off block: status and one line per signature (empty fields stay empty)."""
    sign = risk.register.spec.sign_off
    lines = []
    for key, title in SIGN_OFF_LINES:
        line = getattr(sign, key)
        lines.append(
            {
                "title": title,
                "name": line.name,
                "role": line.role,
                "date": line.date.isoformat() if line.date is not None else "",
            }
        )
    return {"status": sign.status, "lines": lines}


def _regions_text(regions: Sequence[str]) -> str:
    return "any body region" if tuple(regions) == BODY_REGIONS else ", ".join(regions)


def _situation(
    s: Situation, scene_anchors: dict[str, str], statuses: Mapping[str, str]
) -> dict[str, Any]:
    return {
        "label": s.label,
        "anchor": situation_anchor(s.task_id, s.hazard_id),
        "task_id": s.task_id,
        "task_name": s.task_name,
        "phase": s.phase_title,
        "hazard_id": s.hazard_id,
        "hazard_title": s.hazard_title,
        "regions": _regions_text(s.regions),
        "hazardous_event": s.hazardous_event,
        "scenes": [{"name": n, "anchor": scene_anchors.get(n, "")} for n in s.scenes],
        "estimates": [
            {
                "parameter": e.parameter,
                "value": e.value or "-",
                "source": e.source,
                "source_title": SOURCE_TITLES[e.source],
                "evidence": e.evidence,
            }
            for e in s.estimates
        ],
        "plr": s.plr,
        "contact": s.contact.replace("_", "-"),
        "unrestricted": s.unrestricted.text,
        "limits": [
            {
                "region": lim.region,
                "v_pfl": lim.transient.speed_mps,
                "v_qs": lim.quasi_static.speed_mps,
            }
            for lim in s.limits
        ],
        "exposure_s": s.exposure_s,
        "exposure_share_pct": None if s.exposure_share is None else 100 * s.exposure_share,
        "reduced_by": s.reduced_by,
        "verdict": s.verdict,
        **VERDICT_MARKS[s.verdict],
        "reason": s.reason,
        "residual_risk": s.residual_risk,
        "informative": list(s.informative),
        "conformance": list(s.conformance),
        "design_change_required": s.design_change_required,
        "design_measures": list(s.design_measures),
        "accepted": s.accepted,
        "validation": [
            {"id": i, "status": statuses[i], "css": STATUS_CSS[statuses[i]]}
            for i in s.validation_ids
        ],
        "synthetic_only": s.synthetic_only,
        "measures_by_kind": [
            {"kind": MEASURE_KIND_TITLES[k], "measures": list(ms)}
            for k, ms in s.measures_by_kind.items()
        ],
        "functions": list(s.safety_functions),
        "violations": list(s.violations),
        "residual_risks": list(s.residual_risks),
    }


def _tasks(
    risk: RiskAssessment, situations: list[dict[str, Any]], scene_anchors: dict[str, str]
) -> list[dict[str, Any]]:
    """The tasks in life-cycle order of the register, each with its situations."""
    persons = {p.id: p for p in risk.register.spec.persons}
    rows = []
    for task in risk.register.spec.tasks:
        rows.append(
            {
                "id": task.id,
                "name": task.name,
                "phase": PHASE_TITLES[task.phase],
                "description": task.description,
                "persons": [
                    f"{p} ({persons[p].role})" if p in persons else p for p in task.persons
                ],
                "frequency_per_hour": task.frequency_per_hour,
                "scenes": [{"name": n, "anchor": scene_anchors.get(n, "")} for n in task.scenes],
                "situations": [s for s in situations if s["task_id"] == task.id],
            }
        )
    return rows


def _plan_item(v: Any) -> dict[str, Any]:
    return {**v.row(), "situations": list(v.situations), "css": STATUS_CSS[v.status]}


def _check(risk: RiskAssessment, c: Any) -> dict[str, Any]:
    f = c.function
    result = risk.register.result_for(f.id)
    status = result.result if result is not None else "open"
    return {
        "id": f.id,
        "name": f.name,
        "kind": f.kind.replace("_", " "),
        "achieved": f.pl_achieved,
        "category": f.category,
        "required": c.required,
        "met": c.met,
        "validation": status,
        "validation_css": STATUS_CSS[status],
        "evidence": result.evidence if result is not None else f.evidence,
        "situations": list(c.situations),
    }


def verdict_comparison(
    labels: Sequence[str], risks: Mapping[str, RiskAssessment]
) -> dict[str, Any] | None:
    """The register's verdicts of several configurations side by side (comparison report).

    Args:
        labels: the configurations' labels, in the comparison's order.
        risks: the register evaluated in each configuration, by label.

    Returns:
        ``None`` without a register; else ``labels``, ``marks``, ``counts`` (per label, per
        verdict) and ``rows``: per situation its task, hazard and per label the verdict mark
        and PLr, with ``differs`` set where the configurations disagree.
    """
    if not risks:
        return None
    first = risks[labels[0]]
    rows = []
    for s in first.situations:
        per = []
        for label in labels:
            other = risks[label].situation(s.task_id, s.hazard_id)
            per.append(
                {"verdict": other.verdict, "plr": other.plr or "", **VERDICT_MARKS[other.verdict]}
            )
        rows.append(
            {
                "task_id": s.task_id,
                "hazard_id": s.hazard_id,
                "hazard_title": s.hazard_title,
                "per_label": per,
                "differs": len({(c["verdict"], c["plr"]) for c in per}) > 1,
            }
        )
    return {
        "register_id": first.register.spec.info.id,
        "labels": list(labels),
        "marks": [{"verdict": v, **VERDICT_MARKS[v]} for v in VERDICTS],
        "counts": {label: risks[label].verdict_counts() for label in labels},
        "rows": rows,
    }
