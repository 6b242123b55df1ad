"""The hazard report with a risk register: summary first, verdicts, sign-off, annexes."""

from __future__ import annotations

import copy
import dataclasses
import re
from html.parser import HTMLParser
from typing import Any

import numpy as np
import pytest
import yaml
from markupsafe import escape

from dra_report.assessment import assess
from dra_report.parameters import derive_parameters
from dra_report.register import parse_register
from dra_report.report import ReportMeta, build_context, render_html
from dra_report.report.context.annexes import exceedance_episodes, merged_gaps
from dra_report.risk import (
    MEASURES_REQUIRED,
    NOT_ASSESSABLE,
    PENDING_VALIDATION,
    assess_risk,
    evidence_of,
)
from tests.conftest import REPO
from tests.scenes import make_scene, standing
from tests.test_report import short_assessment

REGISTER = REPO / "examples" / "ur10_risk_register.yaml"


def register_for(scene_names: dict[str, list[str]]) -> Any:
    """The example register with each task's scenes replaced (tasks not named: no scene)."""
    data = yaml.safe_load(REGISTER.read_text())
    data = copy.deepcopy(data)
    for task in data["tasks"]:
        task["scenes"] = scene_names.get(task["id"], [])
    return parse_register(data)


@pytest.fixture(scope="module")
def short(example_cell):
    return short_assessment(example_cell)


@pytest.fixture(scope="module")
def risk(short):
    return assess_risk(register_for({"T-HANDOVER": ["short"]}), [short])


def test_the_cells_declared_collaboration_selects_the_deciding_analysis(short):
    """assess_risk takes the deciding analysis from the assessments' parameters (method 7, 8).

    The scene holds SSM violations on the lower arms and no PFL violation.
    """
    register = register_for({"T-HANDOVER": ["short"]})
    both = assess_risk(register, [short]).situation("T-HANDOVER", "HRC-IMPACT-ARM")
    params = dataclasses.replace(short.parameters, collaboration=("ssm",))
    ssm_only = dataclasses.replace(short, parameters=params)
    alone = assess_risk(register, [ssm_only]).situation("T-HANDOVER", "HRC-IMPACT-ARM")
    assert (both.decides, alone.decides) == ("pfl", "ssm")
    assert both.violations == ()
    # Each arm region's own closest pair is within S_p (per-region evidence, method 8).
    assert [v.split(" in short")[0] for v in both.informative] == [
        "SSM violation on upper arms and elbow joints",
        "SSM violation on lower arms and wrist joints",
    ]
    assert all(v.endswith("(informative: PFL decides)") for v in both.informative)
    assert alone.violations == tuple(
        v.removesuffix(" (informative: PFL decides)") for v in both.informative
    )
    assert alone.verdict == MEASURES_REQUIRED and alone.violations[0] in alone.reason


def test_evidence_of_two_persons_reads_each_persons_own_values(example_cell):
    """Regression: with two persons the evidence took the region from the distance person and
    the SSM condition from the SSM person; here person 2's chest within S_p was lost."""
    robot = example_cell.robot
    t = np.arange(0, 1.0, 1 / 125)
    q = np.zeros((len(t), 6))
    q[:, 0] = 0.6 * t
    qd = np.zeros_like(q)
    qd[:, 0] = 0.6
    tcp = robot.tcp_pose(np.zeros(6))[1][0]
    persons = {
        "1": standing(tcp[0] + 0.4, tcp[1] + 0.4, 0.0, z=-0.9),
        "2": standing(tcp[0] - 0.3, tcp[1] - 0.5, 1.0, z=-0.9),
    }
    a = assess(example_cell, make_scene(t, q, robot.joint_names, persons, qd_rad_s=qd, name="two"))
    assert a.per_person is not None
    ev = evidence_of(a)
    # Each region's own closest pair (Assessment.regions): a frame counts when it holds for
    # some person, never pairing one person's distance with another's S_p.
    reg = a.regions
    dt = np.diff(np.append(t, 2 * t[-1] - t[-2]))
    frame = {v: i for i, v in enumerate(t)}
    for r in ev.regions:
        rows = reg[(reg["region"] == r.region) & reg["within_sp"].astype(bool)]
        frames = sorted({frame[v] for v in rows["t"]})
        assert r.inside_sp_moving_s == pytest.approx(dt[frames].sum()), r.region
        per_person = {p: len(g) for p, g in rows.groupby("person", observed=True)}
        assert sum(per_person.values()) >= len(frames)
    assert ev.region("chest").ssm_violation_s > 0.2


def context_for(cell, assessments, risk=None):
    return build_context(
        cell,
        derive_parameters(cell),
        assessments,
        meta=ReportMeta(date="2026-01-02"),
        method_figures=[],
        scene_figures={},
        comparisons=[],
        risk=risk,
    )


class _Sections(HTMLParser):
    """The cover and every section heading, in document order."""

    def __init__(self) -> None:
        super().__init__()
        self.order: list[str] = []
        self._in_h2 = False
        self._text = ""

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        classes = (dict(attrs).get("class") or "").split()
        if tag == "section" and "cover" in classes:
            self.order.append("cover")
        if tag == "h2" and "section" in classes:
            self._in_h2, self._text = True, ""

    def handle_data(self, data: str) -> None:
        if self._in_h2:
            self._text += data

    def handle_endtag(self, tag: str) -> None:
        if tag == "h2" and self._in_h2:
            self.order.append(self._text.strip())
            self._in_h2 = False


def sections(html: str) -> list[str]:
    parser = _Sections()
    parser.feed(html)
    return parser.order


@pytest.mark.parametrize("with_register", [True, False])
def test_summary_is_the_first_section_after_the_cover(example_cell, short, risk, with_register):
    html = render_html(context_for(example_cell, [short], risk if with_register else None))
    order = sections(html)
    assert order[:2] == ["cover", "1 Summary"]
    assert order[2:8] == [
        "2 Limits of the machinery",
        "3 Method",
        "4 Hazard identification",
        "5 Risk estimation",
        "6 Risk evaluation",
        "7 Validation plan",
    ]
    assert order[8:] == [
        "Annex A Figures per scene",
        "Annex B Threshold exceedances",
        "Annex C Data quality and coverage",
        "Annex D Audit trail",
    ]


def test_without_a_register_the_summary_says_there_is_no_verdict(example_cell, short):
    html = render_html(context_for(example_cell, [short]))
    summary = html.split('id="summary"')[1].split('class="section"')[0]
    assert "No risk register was given, so no verdict." in summary
    assert "Worst recorded values" in summary
    assert 'class="matrix"' not in html and "Sign-off" not in html


def test_summary_matrix_marks_every_situation(example_cell, short, risk):
    html = render_html(context_for(example_cell, [short], risk))
    summary = html.split('id="summary"')[1].split('<h2 class="section"')[0]
    matrix = summary.split('<table class="matrix">')[1].split("</table>")[0]
    cells = re.findall(r'<td class="verdict (verdict-\w+)"><a href="#(sit-[^"]+)"', matrix)
    assert len(cells) == len(risk.situations)
    marks = {
        "verdict-ok": "A",
        "verdict-measures": "M",
        "verdict-pending": "V",
        "verdict-open": "N",
    }
    letters = {
        "adequately reduced": "A",
        "measures required": "M",
        "pending validation": "V",
        "not assessable": "N",
    }
    for s in risk.situations:
        anchor = f"sit-{s.task_id}-{s.hazard_id}".lower()
        css = next(c for c, a in cells if a == anchor)
        assert marks[css] == letters[s.verdict]
        assert f'id="{anchor}"' in html  # the link lands on the situation's estimate
    # readable without colour: the letter is printed in every cell
    assert matrix.count(" N") >= risk.verdict_counts()[NOT_ASSESSABLE]
    assert matrix.count(" M") >= risk.verdict_counts()[MEASURES_REQUIRED]
    assert matrix.count(" V") >= risk.verdict_counts()[PENDING_VALIDATION]


def test_summary_sign_off_prints_names_and_empty_lines(example_cell, short, risk):
    html = render_html(context_for(example_cell, [short], risk))
    sign = html.split('id="sign-off"')[1].split("</table>")[0]
    assert "A. Example" in sign and "2026-12-14" in sign
    assert "Head of safety engineering, Example Integrator GmbH" in sign
    assert sign.count('<td class="blank signature"></td>') == 3
    assert '<div class="status status-draft">DRAFT</div>' in sign


def test_register_sections_carry_limits_situations_estimates_verdicts_plan(
    example_cell, short, risk
):
    html = render_html(context_for(example_cell, [short], risk))
    limits = html.split('id="limits"')[1].split('id="method"')[0]
    assert "Reasonably foreseeable misuse" in limits and "passer_by" in limits
    ident = html.split('id="identification"')[1].split('id="estimation"')[0]
    assert "Hazardous situations per task" in ident and "T-DECOMMISSION" in ident
    estimation = html.split('id="estimation"')[1].split('id="evaluation"')[0]
    handover = risk.situation("T-HANDOVER", "HRC-IMPACT-HAND")
    for e in handover.estimates:
        assert str(escape(e.evidence)) in estimation
    moved = risk.situation("T-TRANSPORT", "HRC-CLAMP-HAND")
    assert moved.avoidance.source == "hand" and "estimated by hand" in estimation
    assert str(escape(moved.avoidance.evidence)) in estimation
    evaluation = html.split('id="evaluation"')[1].split('id="validation-plan"')[0]
    assert "Required and achieved performance level per safety function" in evaluation
    assert "Information for use from the residual risks" in evaluation
    plan = html.split('id="validation-plan"')[1].split('id="annex-figures"')[0]
    assert "stopping time and distance" in plan and "task without recording" in plan
    # The summary's open items name the plan items without a result once, linked to section 7.
    summary = html.split('id="open-items"')[1].split('id="sign-off"')[0]
    waiting = [v.id for v in risk.validation_plan if v.status == "open"]
    assert f"{len(waiting)} validation items" in summary
    for i in waiting:
        assert f'href="#vp-{i.lower()}"' in summary and f'id="vp-{i.lower()}"' in plan
        assert summary.count(f'href="#vp-{i.lower()}"') == 1


# --------------------------------------------------------------------------- annexes


def _row(level: str, start: float, end: float, peak: float, indicator: str = "total") -> dict:
    return {
        "scene": "s",
        "indicator": indicator,
        "level": level,
        "threshold": 0.5,
        "start_s": start,
        "end_s": end,
        "duration_s": end - start,
        "peak": peak,
        "peak_t": (start + end) / 2,
        "person": "1",
        "body_part": "hand",
        "region": "hands and fingers",
        "link": f"link_{level}",
        "hazards": [f"H-{level}"],
    }


def test_exceedance_episode_groups_the_critical_runs_inside_a_warning_run():
    rows = [
        _row("warning", 1.0, 4.0, 0.6),
        _row("critical", 1.5, 2.0, 0.9),
        _row("critical", 3.0, 3.2, 0.8),
        _row("warning", 6.0, 7.0, 0.55),
        _row("critical", 8.0, 8.5, 1.0, indicator="ssm"),  # no warning level
    ]
    episodes = exceedance_episodes(rows)
    assert len(episodes) == 3
    first, second, ssm = episodes
    assert first["level"] == "critical" and first["critical_runs"] == 2
    assert first["warning_s"] == pytest.approx(3.0) and first["critical_s"] == pytest.approx(0.7)
    assert first["peak"] == 0.9 and first["link"] == "link_critical"
    assert first["hazards"] == ["H-warning", "H-critical"]
    assert second["level"] == "warning" and second["critical_s"] == 0
    assert ssm["warning_s"] is None and ssm["critical_s"] == pytest.approx(0.5)


def test_exceedance_annex_has_one_row_per_episode(example_cell, short):
    html = render_html(context_for(example_cell, [short]))
    annex = html.split('id="annex-exceedances"')[1].split('id="annex-quality"')[0]
    ex = short.exceedances
    assert (ex.level == "critical").any()  # the test needs a critical run inside a warning run
    n_rows = annex.count("<tr><td>")
    assert n_rows == len(exceedance_episodes(context_for(example_cell, [short])["exceedances"]))
    assert n_rows < len(ex)
    assert n_rows == int((ex.level == "warning").sum()) + int(
        ex.indicator.isin(["ssm", "pfl"]).sum()
    )


def test_coverage_gaps_shared_by_keypoints_are_one_line():
    gaps = [{"person": "1", "keypoint": f"kp{i}", "start_s": 7.87, "end_s": 8.5} for i in range(33)]
    gaps += [{"person": "1", "keypoint": "head orientation", "start_s": 7.87, "end_s": 8.5}]
    gaps += [{"person": "1", "keypoint": "kp0", "start_s": 1.0, "end_s": 1.2}]
    rows = merged_gaps(gaps)
    assert [r["text"] for r in rows] == ["kp0", "33 keypoints and the head orientation"]
    assert rows[1]["start_s"] == 7.87 and rows[1]["end_s"] == 8.5


def test_identification_counts_episodes_per_scene_and_level(example_cell, short):
    ctx = context_for(example_cell, [short])
    episodes = ctx["episodes"]
    for h in ctx["hazards"]:
        mine = [e for e in episodes if h["id"] in e["hazards"]]
        counts = {(c["scene"]): (c["warning"], c["critical"]) for c in h["by_scene"]}
        if not mine:
            assert counts == {}
            continue
        warning = sum(e["level"] == "warning" for e in mine)
        critical = sum(e["level"] == "critical" for e in mine)
        assert counts == {"short": (warning, critical)} and h["evidence"] == len(mine)


def test_no_peak_figure_when_the_total_never_leaves_zero(example_cell):
    from dra_report.report.figures import scene_figures

    robot = example_cell.robot
    t = np.arange(0, 0.5, 1 / 125)
    q = np.zeros((len(t), 6))
    person = standing(6.0, 6.0, 0.0, z=-0.9)  # far beyond the reach
    a = assess(example_cell, make_scene(t, q, robot.joint_names, {"1": person}, name="far"))
    assert float(np.nanmax(a.timeline.r_total)) == 0
    titles = [f.title for f in scene_figures(a)]
    assert len(titles) == 3 and not any("peak" in x.lower() and "3d" in x.lower() for x in titles)
    html = render_html(context_for(example_cell, [a]))
    assert "never left 0 in this scene" in html
