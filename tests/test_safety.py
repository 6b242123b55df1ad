"""The cell's safety configuration: its keys, the zones' geometry, the skeletons' floor keypoints.

docs/method.md section 10, docs/formats.md (``safety:``).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from dra_report.cell import load_cell
from dra_report.errors import CellError, SkeletonError
from dra_report.safety import limits_of, polygon_problem, zones_of
from dra_report.skeletons import load_skeleton

OUTER = {
    "id": "outer_field",
    "circle": {"center_m": [0.0, 0.0], "radius_m": 1.6},
    "detection_height_m": 0.15,
    "response_time_s": 0.1,
    "action": "reduced",
    "speed_mps": 0.25,
    "switch_time_s": 0.5,
}
INNER = {
    "id": "protective_field",
    "polygon_m": [[-0.2, 1.3], [-1.5, 1.3], [-1.5, -1.3], [-0.2, -1.3]],
    "detection_height_m": 0.15,
    "response_time_s": 0.1,
    "action": "stop",
}
LIMITS = {"id": "tcp_speed", "normal_mps": 1.0, "reduced_mps": 0.25, "tolerance_mps": 0.05}


def safety(zones=(OUTER, INNER), limits=LIMITS) -> dict:
    out: dict = {"zones": [dict(z) for z in zones]}
    if limits is not None:
        out["limits"] = dict(limits)
    return {"safety": out}


def problems_of(path) -> list[str]:
    with pytest.raises(CellError) as info:
        load_cell(path)
    assert path.name in str(info.value)
    return [str(p) for p in info.value.problems]


def zone(**changes) -> dict:
    return {**OUTER, **changes}


# --------------------------------------------------------------------------- cell keys


def test_safety_section_loads_with_defaults(write_cell):
    cell = load_cell(write_cell(safety()))
    outer, inner = zones_of(cell)
    assert outer.id == "outer_field" and outer.shape == "circle" and outer.delay_s == 0.5
    assert inner.shape == "polygon" and inner.polygon_m.shape == (4, 2)
    # the stop zone's stopping time is the robot's when it gives none
    assert inner.stopping_time_s == cell.spec.robot.stopping_time_s
    assert inner.stopping_time_source == "robot.stopping_time_s"
    assert inner.delay_s == pytest.approx(0.1 + cell.spec.robot.stopping_time_s)
    assert outer.tolerance_m == 0.0
    limits = limits_of(cell)
    assert limits is not None and limits.tolerance_mps == 0.05
    assert [x.id for x in cell.spec.safety.limit_items] == ["tcp_speed"]
    assert cell.spec.safety.ids == ("outer_field", "protective_field", "tcp_speed")


def test_cell_without_safety_has_no_zones(example_cell_data, write_cell):
    data = {k: v for k, v in example_cell_data.items() if k != "safety"}
    path = write_cell(raw=yaml.safe_dump(data))
    cell = load_cell(path)
    assert cell.spec.safety is None and zones_of(cell) == () and limits_of(cell) is None


def test_own_stopping_time_of_a_stop_zone(write_cell):
    cell = load_cell(write_cell(safety(zones=[{**INNER, "stopping_time_s": 0.3}])))
    (inner,) = zones_of(cell)
    assert inner.stopping_time_s == 0.3
    assert inner.stopping_time_source == "safety.zones[0].stopping_time_s"


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        (
            {"circle": "DROP", "polygon_m": [[0, 0], [1, 0]]},
            "safety.zones[0].polygon_m: a polygon needs at least 3 corners [x, y], got 2",
        ),
        (
            {"circle": "DROP", "polygon_m": [[0, 0], [1, 1], [1, 0], [0, 1]]},
            "safety.zones[0].polygon_m: the polygon crosses itself: edge 0",
        ),
        (
            {"circle": "DROP", "polygon_m": [[0, 0], [1, 1], [2, 2]]},
            "safety.zones[0].polygon_m: the polygon has no area",
        ),
        (
            {"circle": "DROP", "polygon_m": [[0, 0], [1, 0], [0, 0], [0, 1]]},
            "safety.zones[0].polygon_m: point 2 [0.0, 0.0] repeats point 0",
        ),
        ({"response_time_s": -0.1}, "safety.zones[0].response_time_s: must be >= 0, got -0.1"),
        ({"switch_time_s": -0.5}, "safety.zones[0].switch_time_s: must be >= 0, got -0.5"),
        (
            {"action": "slow"},
            "safety.zones[0].action: must be one of 'reduced' or 'stop', got 'slow'",
        ),
        ({"speed_mps": "DROP"}, "safety.zones[0]: action reduced needs speed_mps, got none"),
        (
            {"action": "stop"},
            "safety.zones[0]: speed_mps and switch_time_s belong to action reduced, not stop",
        ),
        (
            {"polygon_m": [[0, 0], [1, 0], [0, 1]]},
            "safety.zones[0]: give exactly one shape, circle or polygon_m, got both",
        ),
        (
            {"circle": "DROP"},
            "safety.zones[0]: give exactly one shape, circle or polygon_m, got none",
        ),
        (
            {"circle": {"center_m": [0, 0], "radius_m": 0}},
            "safety.zones[0].circle.radius_m: must be > 0, got 0",
        ),
        ({"detection_height_m": 1.2}, "safety.zones[0].detection_height_m: must be <= 1, got 1.2"),
        ({"id": "1zone"}, "safety.zones[0].id: "),
    ],
)
def test_bad_zone_is_refused_naming_key_and_value(write_cell, changes, expected):
    z = {k: v for k, v in zone(**changes).items() if v != "DROP"}
    probs = problems_of(write_cell(safety(zones=[z])))
    assert any(p.startswith(expected) for p in probs), probs


def test_bad_zone_exits_2_in_validate(write_cell, capsys):
    from dra_report.cli import main

    z = zone(action="slow")
    code = main(["validate", str(write_cell(safety(zones=[z])))])
    assert code == 2
    err = capsys.readouterr().err
    assert "safety.zones[0].action" in err and "'slow'" in err and "Traceback" not in err


def test_ids_unique_among_zones_and_limits(write_cell):
    probs = problems_of(write_cell(safety(limits={**LIMITS, "id": "outer_field"})))
    assert probs == [
        "safety.limits.id: id 'outer_field' is also safety.zones[0].id; zone and limit ids "
        "must be unique"
    ]


def test_limits_keys(write_cell):
    probs = problems_of(write_cell(safety(limits={**LIMITS, "normal_mps": 0, "tolerance_mps": -1})))
    assert "safety.limits.normal_mps: must be > 0, got 0" in probs
    assert "safety.limits.tolerance_mps: must be >= 0, got -1" in probs


def test_replay_zones_needs_zones(write_cell):
    probs = problems_of(write_cell({"replay": {"zones": "enforce"}}))
    assert any(p.startswith("replay.zones: enforce needs zones") for p in probs), probs
    cell = load_cell(write_cell({**safety(), "replay": {"zones": "enforce"}}))
    assert cell.spec.replay is not None and cell.spec.replay.active


# --------------------------------------------------------------------------- zone geometry


def test_polygon_problem_accepts_simple_polygons():
    assert polygon_problem(((0, 0), (2, 0), (2, 1), (1, 0.5), (0, 1))) is None  # concave
    assert polygon_problem(((0, 0), (1, 1), (1, 0), (0, 1))) is not None  # bow tie


def test_contains_circle_and_polygon(write_cell):
    square = {**INNER, "polygon_m": [[0, 0], [2, 0], [2, 1], [1, 0.5], [0, 1]]}
    cell = load_cell(write_cell(safety(zones=[OUTER, square])))
    outer, concave = zones_of(cell)
    points = np.array([[1.6, 0.0], [1.61, 0.0], [np.nan, 0.0], [0.5, 0.5], [1.0, 0.8]])
    assert outer.contains(points).tolist() == [True, False, False, True, True]
    # the notch of the concave polygon at (1, 0.8) is outside it
    assert concave.contains(points).tolist() == [True, True, False, True, False]
    # every border point is inside (the right and the top edges too)
    border = np.array([[2.0, 0.5], [1.5, 0.75], [0.0, 0.3], [2.0 + 1e-6, 0.5]])
    assert concave.contains(border).tolist() == [True, True, True, False]
    assert outer.contains(points.reshape(5, 1, 2)).shape == (5, 1)


def test_border_distance_from_the_base(write_cell):
    off = {**OUTER, "circle": {"center_m": [0.3, 0.4], "radius_m": 2.0}}
    rect = {**INNER, "polygon_m": [[-0.2, 1.3], [-1.5, 1.3], [-1.5, -1.3], [-0.2, -1.3]]}
    outer, inner = zones_of(load_cell(write_cell(safety(zones=[off, rect]))))
    assert outer.border_distance_m() == pytest.approx(1.5)  # 2.0 - |(0.3, 0.4)|
    assert inner.border_distance_m() == pytest.approx(0.2)  # the edge x = -0.2
    assert np.hypot(*outer.border_m().T).min() == pytest.approx(1.5, abs=1e-3)


# --------------------------------------------------------------------------- skeletons


def test_shipped_skeletons_name_their_floor_keypoints():
    azure = load_skeleton("azure_kinect_32")
    assert [azure.keypoints[i] for i in azure.floor_index] == [
        "ANKLE_LEFT",
        "FOOT_LEFT",
        "ANKLE_RIGHT",
        "FOOT_RIGHT",
    ]
    assert azure.floor_declared
    generic = load_skeleton("generic_15")
    assert [generic.keypoints[i] for i in generic.floor_index] == ["left_ankle", "right_ankle"]


def _tiny(floor=None) -> dict:
    data = {
        "schema_version": 1,
        "name": "tiny",
        "keypoints": ["head", "neck", "nose", "ear_l", "ear_r", "foot"],
        "limbs": [
            {"name": "neck", "from": "neck", "to": "head", "radius_m": 0.06, "region": "neck"},
            {"name": "leg", "from": "neck", "to": "foot", "radius_m": 0.06, "region": "lower legs"},
        ],
        "head": {
            "centre": "head",
            "radius_m": 0.11,
            "forward": {"rule": "keypoints", "nose": "nose", "ears": ["ear_l", "ear_r"]},
        },
    }
    if floor is not None:
        data["floor_keypoints"] = floor
    return data


def test_floor_keypoints_default_to_every_keypoint(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(_tiny()))
    sk = load_skeleton(path)
    assert not sk.floor_declared and sk.floor_index.tolist() == list(range(6))


def test_bad_floor_keypoints_refused(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(_tiny(["foot", "foot", "toe"])))
    with pytest.raises(SkeletonError) as info:
        load_skeleton(path)
    text = str(info.value)
    assert "tiny.yaml" in text
    assert "floor_keypoints[2]: unknown keypoint 'toe'" in text
    assert "floor_keypoints: entries must not repeat, got ['foot', 'foot', 'toe']" in text
