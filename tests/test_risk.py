"""Risk estimation and evaluation: evidence from timelines, S/F/P, the risk graph, verdicts."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
import pytest

from dra_report.catalog import BODY_REGIONS, load_catalog
from dra_report.errors import RegisterError
from dra_report.register import PHASES, load_register, parse_register
from dra_report.risk import (
    ADEQUATELY_REDUCED,
    MEASURES_REQUIRED,
    NOT_ASSESSABLE,
    REGISTER_COLUMNS,
    SceneEvidence,
    assess_register,
    avoidance_from_recordings,
    frequency_from_recordings,
    hazard_regions,
    pl_at_least,
    required_pl,
    scene_evidence,
    severity_from_recordings,
)
from tests.conftest import REPO

DT_S = 0.02
HAND = "hands and fingers"
FACE = "face"

# ISO 13849-1 risk graph, as REFERENCE gives it (not read from the catalog under test).
RISK_GRAPH = {
    ("S1", "F1", "P1"): "a",
    ("S1", "F1", "P2"): "b",
    ("S1", "F2", "P1"): "b",
    ("S1", "F2", "P2"): "c",
    ("S2", "F1", "P1"): "c",
    ("S2", "F1", "P2"): "d",
    ("S2", "F2", "P1"): "d",
    ("S2", "F2", "P2"): "e",
}


def timeline(n: int = 100, **columns: Any) -> pd.DataFrame:
    """A synthetic timeline: by default a person far away from a slowly moving robot."""
    data: dict[str, Any] = {
        "t": np.arange(n) * DT_S,
        "distance_m": np.full(n, 2.0),
        "speed_mps": np.full(n, 0.1),
        "r_phh": np.full(n, 0.1),
        "closest_region": [HAND] * n,
        "robot_moving": np.ones(n, dtype=bool),
        "protective_distance_m": np.full(n, 0.5),
        "stopping_distance_m": np.full(n, 0.05),
        "pfl_ratio": np.full(n, 0.2),
        "closest_link": ["wrist_3_link"] * n,
    }
    for key, value in columns.items():
        data[key] = np.broadcast_to(value, (n,)).copy() if np.ndim(value) == 0 else value
    frame = pd.DataFrame(data)
    frame["closest_region"] = pd.Categorical(frame["closest_region"])
    if "ssm_margin_m" not in columns:
        frame["ssm_margin_m"] = frame["distance_m"] - frame["protective_distance_m"]
    return frame


def evidence(name: str = "scene", frame: pd.DataFrame | None = None, **kw: Any) -> SceneEvidence:
    args = {"d_reach_m": 1.3, "phh_warning": 0.5, **kw}
    return scene_evidence(timeline() if frame is None else frame, name=name, **args)


def with_pfl_violation(region: str = HAND, frames: slice = slice(40, 60)) -> pd.DataFrame:
    frame = timeline()
    frame.loc[frames, "distance_m"] = 0.02
    frame.loc[frames, "pfl_ratio"] = 1.8
    frame.loc[frames, "speed_mps"] = 0.6
    frame["closest_region"] = pd.Categorical([region] * len(frame), categories=BODY_REGIONS)
    frame["ssm_margin_m"] = frame["distance_m"] - frame["protective_distance_m"]
    return frame


# --------------------------------------------------------------------------- risk graph


@pytest.mark.parametrize(("path", "pl"), sorted(RISK_GRAPH.items()))
def test_risk_graph(path, pl):
    assert required_pl(*path) == pl


@pytest.mark.parametrize("bad", [("S3", "F1", "P1"), ("S1", "P1", "F1"), ("s1", "f1", "p1")])
def test_risk_graph_rejects_bad_parameters(bad):
    with pytest.raises(ValueError):
        required_pl(*bad)


def test_pl_order():
    assert pl_at_least("d", "c") and pl_at_least("d", "d") and not pl_at_least("d", "e")


# --------------------------------------------------------------------------- evidence


def test_frame_durations_follow_the_exceedances_rule():
    ev = evidence()
    assert ev.duration_s == pytest.approx(100 * DT_S)
    assert ev.within_reach_moving_s == 0 and ev.inside_sp_frames == 0
    assert ev.avoidance_possible


def test_pfl_violation_is_measured_per_region():
    ev = evidence(frame=with_pfl_violation())
    hand = ev.region(HAND)
    assert hand.pfl_violation_frames == 21
    assert hand.pfl_violation_s == pytest.approx(21 * DT_S)
    assert hand.pfl_ratio_max == pytest.approx(1.8)
    assert hand.contact_links == ("wrist_3_link",)
    assert ev.region(FACE).pfl_violation_frames == 0


def test_pfl_ratio_above_one_is_no_violation_while_stopping_can_avoid_contact():
    frame = timeline(pfl_ratio=1.8, distance_m=0.3)  # > S_s = 0.05 m
    assert evidence(frame=frame).region(HAND).pfl_violation_frames == 0
    # Z_d + Z_r widen the distance at which contact can no longer be avoided
    assert evidence(frame=frame, uncertainty_m=0.3).region(HAND).pfl_violation_frames == 100


def test_violation_columns_are_used_when_present():
    frame = timeline()
    frame["pfl_violation"] = [False] * 90 + [True] * 10
    frame["ssm_violation"] = [True] * 5 + [False] * 95
    hand = evidence(frame=frame).region(HAND)
    assert (hand.pfl_violation_frames, hand.ssm_violation_frames) == (10, 5)


def person_rows(person: str, region: str, link: str, **spans: Any) -> pd.DataFrame:
    """One person's own rows of a per-person table: ``timeline()`` defaults, then per-frame
    overrides given as ``column=[(slice, value), ...]``; the violation flags as assess sets them.
    """
    frame = timeline(closest_region=[region] * 100, closest_link=[link] * 100)
    frame["closest_region"] = frame["closest_region"].astype(object)
    for column, changes in spans.items():
        for where, value in changes:
            frame.loc[where, column] = value
    frame["ssm_margin_m"] = frame["distance_m"] - frame["protective_distance_m"]
    frame["contact_unavoidable"] = frame["distance_m"] <= frame["stopping_distance_m"]
    moving = frame["robot_moving"].astype(bool)
    frame["ssm_violation"] = (frame["ssm_margin_m"] < 0) & moving
    frame["pfl_violation"] = (frame["pfl_ratio"] > 1) & frame["contact_unavoidable"] & moving
    frame.insert(1, "person", person)
    return frame


def combined_timeline(per_person: pd.DataFrame) -> pd.DataFrame:
    """The timeline assess builds from a per-person table (docs/method.md 6 and 7): the
    ``closest_*`` columns and ``distance_m`` from the distance person, the SSM columns from the
    person with the smallest margin among those the robot moves for, the PFL columns from the
    person with the largest ratio among those in PFL violation."""
    people = [g.reset_index(drop=True) for _, g in per_person.groupby("person", sort=False)]
    rows = []
    for i in range(len(people[0])):
        at = [p.iloc[i] for p in people]
        near = min(at, key=lambda r: r["distance_m"])
        moving = [r for r in at if r["robot_moving"]] or at
        ssm = min(moving, key=lambda r: r["ssm_margin_m"])
        violating = [r for r in at if r["pfl_violation"]] or at
        pfl = max(violating, key=lambda r: r["pfl_ratio"])
        row = {k: near[k] for k in ("t", "distance_m", "speed_mps", "r_phh", "closest_region")}
        row["closest_link"] = near["closest_link"]
        for k in (
            "robot_moving",
            "protective_distance_m",
            "ssm_margin_m",
            "stopping_distance_m",
            "ssm_violation",
        ):
            row[k] = ssm[k]
        row["pfl_ratio"], row["pfl_violation"] = pfl["pfl_ratio"], pfl["pfl_violation"]
        rows.append(row)
    return pd.DataFrame(rows)


def two_persons() -> pd.DataFrame:
    """A: hand in PFL violation in frames 40-60 and within S_p in 70-80 (the robot moving for A).
    B: face closer than A in 40-60 but the robot moving away from it (rho 0); lower legs
    closest of all in 70-80, where B's own closest robot point stands still."""
    a = person_rows(
        "A",
        HAND,
        "wrist_3_link",
        distance_m=[(slice(40, 60), 0.02), (slice(70, 80), 0.4)],
        pfl_ratio=[(slice(40, 60), 1.8)],
        speed_mps=[(slice(40, 60), 0.6)],
    )
    b = person_rows(
        "B",
        FACE,
        "forearm_link",
        distance_m=[(slice(None), 3.0), (slice(40, 60), 0.01), (slice(70, 80), 0.3)],
        closest_region=[(slice(70, 80), "lower legs")],
        pfl_ratio=[(slice(40, 60), 0.0)],
        speed_mps=[(slice(70, 80), 0.0)],
        robot_moving=[(slice(70, 80), False)],
    )
    table = pd.concat([a, b], ignore_index=True)
    table["person"] = pd.Categorical(table["person"], categories=["A", "B"])
    table["closest_region"] = pd.Categorical(table["closest_region"], categories=BODY_REGIONS)
    return table


def test_several_persons_each_person_own_values_decide_the_region():
    """Regression: the evidence paired the distance person's region and distance with the
    PFL (SSM) person's violation and S_p, so A's hand violation was booked on B's face and A's
    SSM violation on B's lower legs."""
    per_person = two_persons()
    frame = combined_timeline(per_person)
    ev = evidence(frame=frame, per_person=per_person)
    hand, face, legs = ev.region(HAND), ev.region(FACE), ev.region("lower legs")
    assert (hand.pfl_violation_frames, face.pfl_violation_frames) == (21, 0)
    assert hand.pfl_violation_s == pytest.approx(21 * DT_S)
    assert hand.pfl_ratio_max == pytest.approx(1.8)
    assert hand.contact_links == ("wrist_3_link",) and face.contact_links == ("forearm_link",)
    assert face.contact_ratio_max == 0.0
    # A's own SSM violations: contact in 40-60, within S_p in 70-80; B's face (robot moving,
    # d_H < S_p) in 40-60; B's lower legs never: the robot stands still for B there.
    assert hand.ssm_violation_frames == 21 + 11
    assert face.ssm_violation_frames == 21 and face.inside_sp_moving_s == pytest.approx(21 * DT_S)
    assert legs.ssm_violation_frames == 0 and legs.inside_sp_moving_s == 0
    assert hand.ssm_margin_min_m == pytest.approx(0.02 - 0.5)
    # scene-wide times count a frame once, whichever persons it holds for
    assert ev.inside_sp_frames == 21 + 11
    assert ev.within_reach_moving_s == pytest.approx(32 * DT_S)
    assert ev.avoidance_failed_frames == 21  # A's robot point at 0.6 m/s in 40-60
    assert ev.max_speed_inside_sp_mps == pytest.approx(0.6)
    # the one-timeline reading of the same frames mixes the persons
    mixed = evidence(frame=frame)
    assert mixed.region(FACE).pfl_violation_frames == 21
    assert mixed.region("lower legs").ssm_violation_frames == 11


def test_per_person_table_must_hold_every_frame_of_each_person():
    per_person = two_persons()
    with pytest.raises(ValueError, match="person 'B'"):
        evidence(frame=timeline(), per_person=per_person.iloc[:-1])
    with pytest.raises(ValueError, match="pfl_ratio"):
        evidence(frame=timeline(), per_person=per_person.drop(columns="pfl_ratio"))


def test_ssm_violation_only_while_the_robot_moves():
    moving = evidence(frame=timeline(distance_m=0.3)).region(HAND)
    still = evidence(frame=timeline(distance_m=0.3, robot_moving=False)).region(HAND)
    assert moving.ssm_violation_frames == 100
    assert moving.ssm_margin_min_m == pytest.approx(-0.2)
    assert still.ssm_violation_frames == 0 and still.inside_sp_moving_s == 0


def test_missing_column_is_named():
    with pytest.raises(ValueError, match="pfl_ratio"):
        evidence(frame=timeline().drop(columns="pfl_ratio"))


def test_frames_without_a_person_count_nowhere():
    frame = timeline(distance_m=np.nan, r_phh=np.nan)
    frame["closest_region"] = pd.Categorical([None] * len(frame), categories=[HAND])
    ev = evidence(frame=frame)
    assert ev.inside_sp_frames == 0 and ev.within_reach_moving_s == 0
    assert all(r.pfl_violation_frames == 0 for r in ev.regions)
    assert ev.observed_s == 0 and ev.duration_s == pytest.approx(100 * DT_S)


def test_observed_time_counts_the_frames_with_a_person():
    distance = np.full(100, 2.0)
    distance[10:40] = np.nan  # 30 frames without a person
    ev = evidence(frame=timeline(distance_m=distance))
    assert ev.observed_s == pytest.approx(70 * DT_S)
    assert ev.duration_s == pytest.approx(100 * DT_S)


# --------------------------------------------------------------------------- S, F, P


def test_pfl_violation_in_the_hazards_region_makes_s2():
    catalog = load_catalog()
    ev = [evidence("handover_dangerous", with_pfl_violation())]
    hand = severity_from_recordings(hazard_regions(catalog.hazard("HRC-IMPACT-HAND")), ev, catalog)
    assert hand.value == "S2" and hand.source == "recordings"
    assert "PFL violation on hands and fingers in handover_dangerous for 0.42 s" in hand.evidence
    assert "rho up to 1.8" in hand.evidence
    leg = severity_from_recordings(hazard_regions(catalog.hazard("HRC-IMPACT-LEG")), ev, catalog)
    assert leg.value == "S1"
    anywhere = hazard_regions(catalog.hazard("HRC-SEPARATION"))
    assert anywhere == BODY_REGIONS
    assert severity_from_recordings(anywhere, ev, catalog).value == "S2"


def test_no_transient_region_within_sp_of_moving_robot_makes_s2():
    catalog = load_catalog()
    regions = hazard_regions(catalog.hazard("HRC-IMPACT-HEAD"))
    frame = timeline(distance_m=0.4, closest_region=[FACE] * 100)  # S_p = 0.5 m
    assert severity_from_recordings(regions, [evidence(frame=frame)], catalog).value == "S2"
    still = timeline(distance_m=0.4, closest_region=[FACE] * 100, robot_moving=False)
    assert severity_from_recordings(regions, [evidence(frame=still)], catalog).value == "S1"
    # the hand may come within S_p: transient contact is permitted there
    hand = timeline(distance_m=0.4)
    hand_regions = hazard_regions(catalog.hazard("HRC-IMPACT-HAND"))
    assert severity_from_recordings(hand_regions, [evidence(frame=hand)], catalog).value == "S1"


@pytest.mark.parametrize(
    ("per_hour", "inside_frames", "value"),
    [(4, 0, "F1"), (4.5, 0, "F2"), (1, 5, "F1"), (1, 6, "F2"), (30, 100, "F2")],
)
def test_frequency(per_hour, inside_frames, value):
    distance = np.full(100, 2.0)
    distance[:inside_frames] = 1.0  # within d_reach = 1.3 m; 5 of 100 frames = 1/20
    f = frequency_from_recordings(per_hour, [evidence(frame=timeline(distance_m=distance))])
    assert f.value == value
    assert f"the task recurs {per_hour:g} times per hour" in f.evidence
    assert f"{inside_frames * DT_S:.2f} s of 2.00 s recorded" in f.evidence


def test_exposure_counts_only_while_the_robot_moves():
    frame = timeline(distance_m=1.0, robot_moving=False)
    assert frequency_from_recordings(1, [evidence(frame=frame)]).value == "F1"


@pytest.mark.parametrize(
    ("speed", "r_phh", "value"),
    [
        (0.2, 0.3, "P1"),
        (0.25, 0.3, "P2"),
        (0.2, 0.5, "P2"),
        (0.2, np.nan, "P2"),
        (np.nan, 0.1, "P2"),
    ],
)
def test_avoidance(speed, r_phh, value):
    frame = timeline(distance_m=0.4, speed_mps=speed, r_phh=r_phh)
    p = avoidance_from_recordings([evidence("collab", frame)])
    assert p.value == value
    if value == "P2":
        assert p.evidence.startswith("collab: 2.00 s of 2.00 s with d_H < S_p")


def test_avoidance_is_possible_when_nobody_is_within_sp():
    p = avoidance_from_recordings([evidence(frame=timeline(speed_mps=1.0, r_phh=1.0))])
    assert p.value == "P1" and "no frame with d_H < S_p" in p.evidence


# --------------------------------------------------------------------------- registers


def base_register() -> dict[str, Any]:
    """A small valid register: one task per phase; T-OP recorded by scene 'op'."""
    tasks = [
        {
            "id": f"T-{phase.upper()}",
            "name": f"{phase} task",
            "phase": phase,
            "persons": ["operator"],
            "frequency_per_hour": 0,
            "scenes": [],
            "hazards": [],
        }
        for phase in PHASES
        if phase != "operation"
    ]
    tasks.append(
        {
            "id": "T-OP",
            "name": "Take the part",
            "phase": "operation",
            "persons": ["operator"],
            "frequency_per_hour": 1,
            "scenes": ["op"],
            "hazards": ["HRC-IMPACT-HAND"],
        }
    )
    return {
        "schema_version": 1,
        "register": {"id": "RA-TEST", "title": "Test"},
        "limits": {
            "intended_use": "Testing.",
            "foreseeable_misuse": ["reaching in"],
            "use": ["tests"],
            "space": ["the table"],
            "time": ["one test run"],
        },
        "persons": [{"id": "operator", "role": "operator", "description": "x", "training": "y"}],
        "tasks": tasks,
        "safety_functions": [
            {
                "id": "SF-PFL",
                "name": "Force limit",
                "kind": "power_and_force_limiting",
                "pl_achieved": "d",
                "category": 3,
                "evidence": "certificate",
                "verified": True,
            }
        ],
        "measures": [
            {
                "id": "M-1",
                "kind": "safeguarding",
                "description": "force limit",
                "hazards": ["HRC-IMPACT-HAND"],
                "safety_function": "SF-PFL",
                "verified": True,
            }
        ],
        "sign_off": {"status": "draft"},
    }


def assess(data: dict[str, Any], scenes: dict[str, SceneEvidence] | None = None, **kw: Any):
    register = parse_register(data)
    return assess_register(register, scenes if scenes is not None else {"op": evidence("op")}, **kw)


def test_safe_recording_with_verified_sufficient_function_is_adequately_reduced():
    s = assess(base_register()).situation("T-OP", "HRC-IMPACT-HAND")
    assert (s.severity.value, s.frequency.value, s.avoidance.value) == ("S1", "F1", "P1")
    assert s.plr == "a"
    assert s.verdict == ADEQUATELY_REDUCED, s.reason


def test_safety_function_below_plr_makes_measures_required():
    data = base_register()
    data["safety_functions"][0]["pl_achieved"] = "b"
    data["tasks"][-1]["frequency_per_hour"] = 30  # F2
    frame = timeline(distance_m=0.4, speed_mps=0.6)  # within S_p, fast: P2
    result = assess(data, {"op": evidence("op", frame)})
    s = result.situation("T-OP", "HRC-IMPACT-HAND")
    assert (s.severity.value, s.frequency.value, s.avoidance.value) == ("S1", "F2", "P2")
    assert s.plr == "c"
    assert s.verdict == MEASURES_REQUIRED
    assert "no listed safety function achieves PLr c (SF-PFL PL b)" in s.reason
    (check,) = result.safety_function_checks
    assert (check.required, check.met) == ("c", False)
    assert any(item.topic == "SF-PFL" for item in result.open_items)


def test_no_safety_function_makes_measures_required():
    data = base_register()
    data["measures"][0].pop("safety_function")
    s = assess(data).situation("T-OP", "HRC-IMPACT-HAND")
    assert s.verdict == MEASURES_REQUIRED and "no safety function is listed" in s.reason


def test_unverified_measure_or_function_makes_measures_required():
    data = base_register()
    data["measures"][0]["verified"] = False
    s = assess(data).situation("T-OP", "HRC-IMPACT-HAND")
    assert s.verdict == MEASURES_REQUIRED and "measure(s) not verified: M-1" in s.reason
    data = base_register()
    data["safety_functions"][0]["verified"] = False
    s = assess(data).situation("T-OP", "HRC-IMPACT-HAND")
    assert s.verdict == MEASURES_REQUIRED and "SF-PFL" in s.reason


def test_pfl_violation_makes_s2_and_measures_required():
    s = assess(base_register(), {"op": evidence("op", with_pfl_violation())}).situation(
        "T-OP", "HRC-IMPACT-HAND"
    )
    assert s.severity.value == "S2"
    assert s.verdict == MEASURES_REQUIRED
    assert "PFL violation on hands and fingers in op" in s.reason


def test_ssm_violation_in_another_region_does_not_count():
    frame = timeline(distance_m=0.4, closest_region=["lower legs"] * 100, speed_mps=0.1)
    s = assess(base_register(), {"op": evidence("op", frame)}, collaboration=("ssm",)).situation(
        "T-OP", "HRC-IMPACT-HAND"
    )
    assert s.violations == () and s.verdict == ADEQUATELY_REDUCED, s.reason
    frame = timeline(distance_m=0.4, speed_mps=0.1)
    s = assess(base_register(), {"op": evidence("op", frame)}, collaboration=("ssm",)).situation(
        "T-OP", "HRC-IMPACT-HAND"
    )
    assert s.verdict == MEASURES_REQUIRED and "SSM violation on hands and fingers" in s.reason


# An SSM violation without a PFL violation: inside S_p of the moving robot, never in contact.
SSM_ONLY = {"distance_m": 0.4, "speed_mps": 0.1}


@pytest.mark.parametrize("collaboration", [None, ("pfl", "ssm"), ("pfl",), ("pfl", "hand_guiding")])
def test_ssm_violation_is_informative_where_pfl_decides(collaboration):
    """docs/method.md 7 and 8: with PFL declared, SSM violations alone do not fail the verdict."""
    kw = {} if collaboration is None else {"collaboration": collaboration}
    scenes = {"op": evidence("op", timeline(**SSM_ONLY))}
    s = assess(base_register(), scenes, **kw).situation("T-OP", "HRC-IMPACT-HAND")
    assert s.decides == "pfl"
    assert s.verdict == ADEQUATELY_REDUCED, s.reason
    (violation,) = s.violations
    assert violation.startswith("SSM violation on hands and fingers in op (2.00 s")
    assert violation.endswith("(informative: PFL decides)")
    assert violation in s.reason and "no PFL violation (the deciding analysis)" in s.reason


def test_pfl_violation_decides_where_pfl_is_declared_and_ssm_is_informative():
    scenes = {"op": evidence("op", with_pfl_violation())}
    s = assess(base_register(), scenes).situation("T-OP", "HRC-IMPACT-HAND")
    assert s.verdict == MEASURES_REQUIRED
    pfl, ssm = s.violations
    assert pfl.startswith("PFL violation on hands and fingers") and "informative" not in pfl
    assert ssm.startswith("SSM violation") and ssm.endswith("(informative: PFL decides)")


def test_only_ssm_declared_makes_the_pfl_figures_informative():
    scenes = {"op": evidence("op", with_pfl_violation())}
    s = assess(base_register(), scenes, collaboration=("ssm",)).situation("T-OP", "HRC-IMPACT-HAND")
    assert s.decides == "ssm" and s.verdict == MEASURES_REQUIRED
    ssm = next(v for v in s.violations if v.startswith("SSM"))
    pfl = next(v for v in s.violations if v.startswith("PFL"))
    assert "informative" not in ssm and pfl.endswith("(informative: SSM decides)")
    assert s.severity.value == "S2"  # severity keeps its own rule (docs/method.md 8)


def test_neither_analysis_decides_under_monitored_stop_only():
    data = base_register()
    data["safety_functions"][0]["pl_achieved"] = "e"
    scenes = {"op": evidence("op", with_pfl_violation())}
    s = assess(data, scenes, collaboration=("monitored_stop",)).situation("T-OP", "HRC-IMPACT-HAND")
    assert s.decides is None
    assert len(s.violations) == 2
    assert all(v.endswith("(informative: neither analysis decides)") for v in s.violations)
    assert s.verdict == ADEQUATELY_REDUCED, s.reason
    assert "neither PFL nor SSM decides" in s.reason


def with_unrecorded_task(estimates: dict[str, Any] | None) -> dict[str, Any]:
    data = base_register()
    maint = next(t for t in data["tasks"] if t["phase"] == "maintenance")
    maint["hazards"] = ["HRC-IMPACT-HAND"]
    if estimates is not None:
        data["estimates"] = [{"task": maint["id"], "hazard": "HRC-IMPACT-HAND", **estimates}]
    return data


def hand(value: str) -> dict[str, str]:
    return {"value": value, "justification": f"because {value}"}


@pytest.mark.parametrize(
    "estimates",
    [
        None,
        {"severity": hand("S2")},
        {"severity": hand("S2"), "frequency": hand("F1")},
    ],
)
def test_task_without_scenes_is_not_assessable_unless_s_f_p_are_all_given(estimates):
    s = assess(with_unrecorded_task(estimates)).situation("T-MAINTENANCE", "HRC-IMPACT-HAND")
    assert s.verdict == NOT_ASSESSABLE
    assert s.plr is None
    assert "no scene records this task" in s.reason
    assert s.avoidance.source == "none"


def test_task_without_scenes_with_all_hand_estimates_is_evaluated():
    estimates = {"severity": hand("S2"), "frequency": hand("F1"), "avoidance": hand("P2")}
    s = assess(with_unrecorded_task(estimates)).situation("T-MAINTENANCE", "HRC-IMPACT-HAND")
    assert [e.source for e in s.estimates] == ["hand"] * 3
    assert s.severity.evidence == "because S2"
    assert s.plr == "d"
    assert s.verdict == ADEQUATELY_REDUCED, s.reason


def test_hand_estimate_overrides_the_recordings():
    data = base_register()
    data["estimates"] = [{"task": "T-OP", "hazard": "HRC-IMPACT-HAND", "severity": hand("S2")}]
    s = assess(data).situation("T-OP", "HRC-IMPACT-HAND")
    assert (s.severity.value, s.severity.source) == ("S2", "hand")
    assert s.frequency.source == "recordings"
    assert s.plr == "c"


def test_missing_scene_evidence_is_a_register_error():
    with pytest.raises(RegisterError, match=r"tasks\[7\]\.scenes\[0\]"):
        assess(base_register(), {"other": evidence("other")})


def test_to_frame_columns():
    frame = assess(with_unrecorded_task(None)).to_frame()
    assert tuple(frame.columns) == REGISTER_COLUMNS
    assert len(frame) == 2
    row = frame.set_index("task").loc["T-OP"]
    assert (row["S"], row["S_source"], row["PLr"], row["measures"], row["pl_achieved"]) == (
        "S1",
        "recordings",
        "a",
        "M-1",
        "d",
    )


def test_validation_plan_names_the_situations():
    result = assess(base_register(), {"op": evidence("op", with_pfl_violation())})
    topics = {item.topic: item for item in result.validation_plan}
    force = topics["force and pressure"]
    assert force.subject == HAND and force.situations == ("T-OP / HRC-IMPACT-HAND",)
    assert "wrist_3_link" in force.what and "280 N" in force.what
    assert topics["stopping time and distance"].situations == ("T-OP / HRC-IMPACT-HAND",)
    assert topics["safety function"].subject == "SF-PFL"


def test_validation_plan_lists_unrecorded_tasks():
    result = assess(with_unrecorded_task(None))
    items = [i for i in result.validation_plan if i.topic == "task without recording"]
    assert [i.subject for i in items] == ["T-MAINTENANCE"]


def nobody(name: str) -> SceneEvidence:
    """The evidence of a scene in which no person is observed in any frame."""
    frame = timeline(distance_m=np.nan, r_phh=np.nan, speed_mps=np.nan)
    frame["closest_region"] = pd.Categorical([None] * len(frame), categories=[HAND])
    return evidence(name, frame)


def test_task_whose_scenes_show_no_person_is_not_assessable():
    """Frames without a person are no evidence: such a task is as if it had no recording."""
    result = assess(base_register(), {"op": nobody("op")})
    s = result.situation("T-OP", "HRC-IMPACT-HAND")
    assert s.verdict == NOT_ASSESSABLE
    assert s.plr is None
    assert "no person is observed in any frame of the task's scenes (op)" in s.reason
    assert [e.source for e in s.estimates] == ["none"] * 3
    assert "no person is observed" in s.severity.evidence
    (item,) = [i for i in result.validation_plan if i.topic == "task without recording"]
    assert item.subject == "T-OP" and "no person is observed in any frame of op" in item.what


def test_task_whose_scenes_show_no_person_is_evaluated_from_hand_estimates():
    data = base_register()
    data["estimates"] = [
        {
            "task": "T-OP",
            "hazard": "HRC-IMPACT-HAND",
            "severity": hand("S1"),
            "frequency": hand("F1"),
            "avoidance": hand("P1"),
        }
    ]
    s = assess(data, {"op": nobody("op")}).situation("T-OP", "HRC-IMPACT-HAND")
    assert s.plr == "a" and s.verdict == ADEQUATELY_REDUCED, s.reason


def test_one_scene_with_a_person_is_enough_evidence_and_the_texts_say_how_long():
    distance = np.full(100, 2.0)
    distance[:50] = np.nan
    data = base_register()
    data["tasks"][-1]["scenes"] = ["op", "empty"]
    scenes = {"op": evidence("op", timeline(distance_m=distance)), "empty": nobody("empty")}
    s = assess(data, scenes).situation("T-OP", "HRC-IMPACT-HAND")
    assert s.verdict == ADEQUATELY_REDUCED, s.reason
    assert s.severity.evidence.endswith("(4.00 s recorded, a person observed in 1.00 s)")
    assert "a person observed in 1.00 s" in s.frequency.evidence
    assert s.avoidance.evidence.endswith("(4.00 s recorded, a person observed in 1.00 s)")


# --------------------------------------------------------------------------- the example


def test_example_register_assessed_from_synthetic_evidence():
    register = load_register(REPO / "examples" / "ur10_risk_register.yaml")
    scenes = {
        name: evidence(name, with_pfl_violation() if "_dangerous" in name else timeline())
        for name in register.scene_names
    }
    result = assess_register(register, scenes, stopping_time_s=0.45)
    assert len(result.situations) == len(register.situations())
    assert result.situation("T-TEACH", "HRC-CLAMP-HAND").verdict == ADEQUATELY_REDUCED
    assert result.situation("T-CLEAN", "HRC-CLAMP-HAND").verdict == NOT_ASSESSABLE
    maint = result.situation("T-MAINT", "HRC-UNEXPECTED-START")
    assert maint.plr == "d" and maint.verdict == MEASURES_REQUIRED
    handover = result.situation("T-HANDOVER", "HRC-IMPACT-HAND")
    assert handover.severity.value == "S2" and handover.verdict == MEASURES_REQUIRED
    assert {m.kind for m in handover.measures} == {
        "inherently_safe_design",
        "safeguarding",
        "information_for_use",
    }
    assert result.information_for_use[0].hazard_id == "HRC-IMPACT-HAND"
    assert sum(result.verdict_counts().values()) == len(result.situations)
    assert any(o.topic == "sign-off" for o in result.open_items)


def test_scene_evidence_survives_json_with_an_infinite_ratio():
    """Batch items store their evidence in JSON; the register reads it back unchanged."""
    import json

    from dra_report.risk import RegionEvidence, SceneEvidence

    regions = tuple(
        RegionEvidence(r, pfl_ratio_max=math.inf, contact_links=("wrist_3_link",))
        if r == "face"
        else RegionEvidence(r)
        for r in BODY_REGIONS
    )
    evidence = SceneEvidence(
        name="s",
        duration_s=2.0,
        observed_s=1.5,
        d_reach_m=1.3,
        within_reach_moving_s=0.5,
        inside_sp_s=0.2,
        inside_sp_frames=25,
        avoidance_failed_s=0.1,
        avoidance_failed_frames=12,
        max_speed_inside_sp_mps=0.4,
        max_r_phh_inside_sp=None,
        phh_warning=0.5,
        regions=regions,
    )
    text = json.dumps(evidence.to_dict(), allow_nan=False)
    assert SceneEvidence.from_dict(json.loads(text)) == evidence
