"""The cell file: the shipped example loads; every kind of bad file gives its clear error."""

import pytest

from dra_report.cell import load_cell
from dra_report.errors import CellError


def problems_of(path):
    with pytest.raises(CellError) as info:
        load_cell(path)
    return info.value, [str(p) for p in info.value.problems]


def test_example_cell_loads(example_cell):
    assert example_cell.id == "CELL-UR10-A"
    assert example_cell.robot.tcp_frame == "tool0"
    assert example_cell.urdf_path.name == "ur10_robot.urdf"
    assert example_cell.user_set("robot.stopping_time_s")
    assert not example_cell.user_set("robot.reach_m")


def test_negative_stopping_time(write_cell):
    err, probs = problems_of(write_cell({"robot": {"stopping_time_s": -0.1}}))
    assert "robot.stopping_time_s: must be > 0, got -0.1" in probs
    assert "cell.yaml" in str(err)


def test_wrong_type(write_cell):
    _, probs = problems_of(write_cell({"limits": {"v_max_mps": "fast"}}))
    assert probs == ["limits.v_max_mps: must be a number, got 'fast'"]


def test_v_max_not_above_v_min(write_cell):
    _, probs = problems_of(write_cell({"limits": {"v_min_mps": 0.5, "v_max_mps": 0.5}}))
    assert any(p.startswith("limits.v_max_mps: must be > V_min") for p in probs)


def test_v_max_below_default_v_min(write_cell):
    _, probs = problems_of(write_cell({"limits": {"v_min_mps": "DELETE", "v_max_mps": 0.2}}))
    assert any("ISO 10218" in p for p in probs)


def test_d_min_not_below_d_reach(write_cell):
    _, probs = problems_of(
        write_cell({"indicators": {"distance": {"d_min_m": 1.5, "d_reach_m": 1.2}}})
    )
    assert "indicators.distance.d_min_m: must be < d_reach (1.2 m), got 1.5" in probs


def test_unknown_key_suggests_nearest(write_cell):
    _, probs = problems_of(write_cell({"robot": {"stoping_time_s": 0.3}}))
    assert any(
        p.startswith(
            "robot.stoping_time_s: unknown key 'stoping_time_s' (did you mean 'stopping_time_s'?)"
        )
        for p in probs
    )


def test_unknown_top_level_key(write_cell):
    _, probs = problems_of(write_cell({"thresold": {}}))
    assert any("did you mean 'thresholds'" in p for p in probs)


def test_every_problem_collected(write_cell):
    _, probs = problems_of(
        write_cell(
            {
                "robot": {"stopping_time_s": 0, "tcp_frame": "tool9"},
                "limits": {"v_max_mps": -1},
                "indicators": {"gate": "sometimes", "distance": {"epsilon": 2}},
            }
        )
    )
    joined = "\n".join(probs)
    for fragment in (
        "robot.stopping_time_s: must be > 0, got 0",
        "limits.v_max_mps: must be > 0, got -1",
        "indicators.gate: must be one of 'paper' or 'none', got 'sometimes'",
        "indicators.distance.epsilon: must be < 1, got 2",
        "robot.tcp_frame: unknown frame 'tool9'",
    ):
        assert fragment in joined, joined


def test_missing_urdf(write_cell):
    _, probs = problems_of(write_cell({"robot": {"urdf": "robots/missing.urdf"}}))
    assert len(probs) == 1 and probs[0].startswith(
        "robot.urdf: file not found: 'robots/missing.urdf'"
    )


def test_missing_package(write_cell):
    _, probs = problems_of(write_cell({"robot": {"urdf": "package://no_such_pkg/robot.urdf"}}))
    assert "install the package 'no_such_pkg'" in probs[0]


def test_unknown_frame_lists_valid_frames(write_cell):
    _, probs = problems_of(write_cell({"robot": {"base_frame": "bsae"}}))
    assert len(probs) == 1
    assert "robot.base_frame: unknown frame 'bsae' (did you mean 'base'?)" in probs[0]
    assert "tool0" in probs[0] and "base_link" in probs[0]


def test_missing_required_key(write_cell):
    _, probs = problems_of(write_cell({"robot": {"stopping_time_s": "DELETE"}}))
    assert probs == ["robot.stopping_time_s: required key is missing"]


def test_thresholds_ordered(write_cell):
    _, probs = problems_of(write_cell({"thresholds": {"total": {"warning": 0.9, "critical": 0.8}}}))
    assert probs == [
        "thresholds.total: warning must be <= critical, got warning 0.9 > critical 0.8"
    ]


def test_not_yaml(write_cell):
    _, probs = problems_of(write_cell(raw="robot: [1, 2\n"))
    assert probs[0].startswith("line ") and "not valid YAML" in probs[0]


def test_not_a_mapping(write_cell):
    _, probs = problems_of(write_cell(raw="- 1\n- 2\n"))
    assert probs == ["must be a YAML mapping, got list"]


def test_unsafe_yaml_tag_refused(write_cell):
    _, probs = problems_of(write_cell(raw="!!python/object/apply:os.system ['true']\n"))
    assert "not valid YAML" in probs[0]


def test_missing_file(tmp_path):
    err, probs = problems_of(tmp_path / "nope.yaml")
    assert probs == ["file not found"] and "nope.yaml" in str(err)


def test_wrong_schema_version(write_cell):
    _, probs = problems_of(write_cell({"schema_version": 2}))
    assert probs[0].startswith("schema_version: unsupported version 2")


def test_protective_separation_needs_reaction_time(write_cell):
    _, probs = problems_of(
        write_cell({"indicators": {"distance": {"d_min_rule": "protective_separation"}}})
    )
    assert probs[0].startswith("robot.reaction_time_s: required when")


def test_relative_urdf_path(tmp_path, write_cell, example_cell):
    import shutil

    (tmp_path / "robots").mkdir()
    shutil.copy(example_cell.urdf_path, tmp_path / "robots" / "ur10.urdf")
    cell = load_cell(write_cell({"robot": {"urdf": "robots/ur10.urdf"}}))
    assert cell.urdf_path == (tmp_path / "robots" / "ur10.urdf").resolve()
