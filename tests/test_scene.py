"""The canonical scene folder: reading, checking, writing, and aligning the human streams."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from dra_report.errors import SceneError, SkeletonError
from dra_report.scene import (
    RobotStream,
    Scene,
    SceneMeta,
    TimeOffsets,
    align_humans,
    check_joint_names,
    human_tracks,
    iter_aligned,
    load_scene,
    load_scene_skeleton,
    merge_gaps,
    save_scene,
    validate_scene,
)
from dra_report.skeletons import load_skeleton

SKELETON = load_skeleton("generic_15")
KEYPOINTS = SKELETON.keypoints

# ----------------------------------------------------------------------------- fixtures


def meta_dict(**changes) -> dict:
    meta = {
        "schema_version": 1,
        "name": "tiny",
        "description": "a test scene",
        "scenario": "handover",
        "condition": "dangerous",
        "skeleton": "generic_15",
        "frame": "robot_base",
        "time_offset_s": {"robot": 0.0, "human": 0.0},
        "source": "synthetic",
    }
    meta.update(changes)
    return meta


def robot_lines(n: int = 11, dt: float = 0.1) -> list[str]:
    """Header + n rows; row i (line i + 2) is at t = i * dt."""
    return ["t,j1,j2"] + [f"{i * dt:.10g},{0.1 * i:.10g},{-0.2 * i:.10g}" for i in range(n)]


def human_x(t: float, k: int) -> tuple[float, float, float]:
    return (1.0 + t, 0.01 * k, 1.0 + 0.5 * t)


def human_lines(times=(0.0, 0.2, 0.4, 0.6, 0.8, 1.0), persons=("0",)) -> list[str]:
    lines = ["t,person,keypoint,x,y,z"]
    for t in times:
        for person in persons:
            for k, name in enumerate(KEYPOINTS):
                x, y, z = human_x(t, k)
                lines.append(f"{t:.10g},{person},{name},{x:.10g},{y:.10g},{z:.10g}")
    return lines


def write_scene(
    folder: Path,
    *,
    meta: dict | None = None,
    robot: list[str] | None = None,
    human: list[str] | None = None,
    head: list[str] | None = None,
) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "scene.yaml").write_text(yaml.safe_dump(meta or meta_dict(), sort_keys=False))
    (folder / "robot.csv").write_text("\n".join(robot or robot_lines()) + "\n")
    (folder / "human.csv").write_text("\n".join(human or human_lines()) + "\n")
    if head is not None:
        (folder / "head.csv").write_text("\n".join(head) + "\n")
    return folder


def quat_z(angle_rad: float) -> tuple[float, float, float, float]:
    return (math.cos(angle_rad / 2), 0.0, 0.0, math.sin(angle_rad / 2))


def head_lines(samples) -> list[str]:
    """samples: (t, person, (w, x, y, z))."""
    return ["t,person,qw,qx,qy,qz"] + [
        f"{t!r},{p},{q[0]!r},{q[1]!r},{q[2]!r},{q[3]!r}" for t, p, q in samples
    ]


def scene_error(folder: Path) -> str:
    with pytest.raises(SceneError) as info:
        load_scene(folder)
    return str(info.value)


def random_scene(rng: np.random.Generator, with_head: bool = True) -> Scene:
    n = 50
    t = np.cumsum(rng.uniform(0.001, 0.01, n)) + 1234.5
    q = rng.normal(size=(n, 3))
    robot = RobotStream(t, ("a", "b", "c"), q, rng.normal(size=(n, 3)))
    rows = []
    for ti in np.sort(rng.uniform(1234.5, 1235, 20)):
        for person in ("1", "10", "2"):
            for name in KEYPOINTS:
                rows.append((ti, person, name, *rng.normal(size=3), rng.uniform()))
    human = pd.DataFrame(rows, columns=["t", "person", "keypoint", "x", "y", "z", "confidence"])
    human.loc[3, ["x", "y", "z"]] = np.nan  # a missing keypoint survives the round trip
    head = None
    if with_head:
        qs = rng.normal(size=(10, 4))
        qs /= np.linalg.norm(qs, axis=1, keepdims=True)
        head = pd.DataFrame(qs, columns=["qw", "qx", "qy", "qz"])
        head.insert(0, "person", "1")
        head.insert(0, "t", np.sort(rng.uniform(1234.5, 1235, 10)))
    meta = SceneMeta(
        name="random",
        skeleton="generic_15",
        description="round trip",
        scenario="collaboration",
        condition="non_dangerous",
        time_offset_s=TimeOffsets(robot=0.25, human=0.1),
        source="test",
    )
    return Scene(meta=meta, robot=robot, human=human, head=head)


# ----------------------------------------------------------------------------- loading


def test_load_minimal_scene(tmp_path):
    scene = load_scene(write_scene(tmp_path / "s"))
    assert scene.meta.name == "tiny" and scene.meta.scenario == "handover"
    assert scene.meta.time_offset_s == TimeOffsets(0.0, 0.0)
    assert scene.robot.joint_names == ("j1", "j2")
    assert scene.robot.q_rad.shape == (11, 2) and scene.robot.qd_rad_s is None
    assert not scene.robot.q_rad.flags.writeable
    assert list(scene.human.columns) == ["t", "person", "keypoint", "x", "y", "z"]
    assert len(scene.human) == 6 * len(KEYPOINTS)
    assert scene.head is None
    assert scene.warnings == ()
    assert load_scene_skeleton(scene).name == "generic_15"


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_round_trip(tmp_path, fmt):
    scene = random_scene(np.random.default_rng(1))
    save_scene(scene, tmp_path / "a", format=fmt)
    back = load_scene(tmp_path / "a")
    assert back.meta == scene.meta
    np.testing.assert_allclose(back.robot.t_s, scene.robot.t_s, rtol=0, atol=1e-9)
    np.testing.assert_allclose(back.robot.q_rad, scene.robot.q_rad, rtol=0, atol=1e-9)
    np.testing.assert_allclose(back.robot.qd_rad_s, scene.robot.qd_rad_s, rtol=0, atol=1e-9)
    for column in ("t", "x", "y", "z", "confidence"):
        np.testing.assert_allclose(
            back.human[column].to_numpy(), scene.human[column].to_numpy(), rtol=0, atol=1e-9
        )
    assert list(back.human["person"].astype(str)) == list(scene.human["person"])
    assert list(back.human["keypoint"].astype(str)) == list(scene.human["keypoint"])
    assert back.head is not None and scene.head is not None
    np.testing.assert_allclose(
        back.head[["t", "qw", "qx", "qy", "qz"]].to_numpy(),
        scene.head[["t", "qw", "qx", "qy", "qz"]].to_numpy(),
        rtol=0,
        atol=1e-9,
    )
    # deterministic bytes: write the loaded scene again
    save_scene(back, tmp_path / "b", format=fmt)
    for name in ("scene.yaml", f"robot.{fmt}", f"human.{fmt}", f"head.{fmt}"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    # persons are sorted numerically for alignment
    aligned = align_humans(back, SKELETON)
    assert aligned.persons == ("1", "2", "10")


def test_save_refuses_non_empty_folder(tmp_path):
    scene = random_scene(np.random.default_rng(2), with_head=False)
    save_scene(scene, tmp_path / "s")
    with pytest.raises(SceneError, match="not empty"):
        save_scene(scene, tmp_path / "s")
    (tmp_path / "s" / "notes.txt").write_text("keep me")
    save_scene(scene, tmp_path / "s", format="parquet", overwrite=True)
    assert not (tmp_path / "s" / "robot.csv").exists()  # no csv/parquet ambiguity left
    assert (tmp_path / "s" / "notes.txt").read_text() == "keep me"
    load_scene(tmp_path / "s")


def test_save_rewrites_relative_skeleton_path(tmp_path):
    sk_text = (Path(SKELETON.path)).read_text() if SKELETON.path else ""
    (tmp_path / "skeletons").mkdir()
    (tmp_path / "skeletons" / "mine.yaml").write_text(sk_text)
    folder = write_scene(
        tmp_path / "scenes" / "s", meta=meta_dict(skeleton="../../skeletons/mine.yaml")
    )
    scene = load_scene(folder)
    save_scene(scene, tmp_path / "out")
    saved = yaml.safe_load((tmp_path / "out" / "scene.yaml").read_text())
    assert saved["skeleton"] == "../skeletons/mine.yaml"
    assert load_scene(tmp_path / "out").meta.skeleton == "../skeletons/mine.yaml"


def test_validate_scene_in_memory():
    scene = random_scene(np.random.default_rng(3))
    assert validate_scene(scene) == [] or all(w.message for w in validate_scene(scene))
    bad = Scene(scene.meta, scene.robot, scene.human.assign(keypoint="elbow"), scene.head, None)
    with pytest.raises(SceneError, match=r"row indices 0, 1.*unknown keypoint 'elbow'"):
        validate_scene(bad)


# ----------------------------------------------------------------------------- errors


def test_missing_files(tmp_path):
    folder = write_scene(tmp_path / "s")
    (folder / "robot.csv").unlink()
    assert "robot.csv (or robot.parquet) is missing" in scene_error(folder)
    with pytest.raises(SceneError, match="scene folder not found"):
        load_scene(tmp_path / "nowhere")
    (folder / "scene.yaml").unlink()
    assert "scene.yaml is missing" in scene_error(folder)


def test_both_csv_and_parquet(tmp_path):
    folder = write_scene(tmp_path / "s")
    pd.read_csv(folder / "robot.csv").to_parquet(folder / "robot.parquet")
    assert "both robot.csv and robot.parquet exist" in scene_error(folder)


def test_scene_yaml_problems_all_reported(tmp_path):
    meta = meta_dict(skeletn="generic_15", scenario="hand over")
    del meta["name"]
    meta["time_offset_s"] = {"robot": 0.0, "humans": 1.0}
    text = scene_error(write_scene(tmp_path / "s", meta=meta))
    assert "scene.yaml" in text
    assert "unknown key 'skeletn' (did you mean 'skeleton'?)" in text
    assert "time_offset_s.humans: unknown key 'humans' (did you mean 'human'?)" in text
    assert "name: required key is missing" in text


def test_scene_yaml_bad_values(tmp_path):
    text = scene_error(write_scene(tmp_path / "s", meta=meta_dict(scenario="hand over")))
    assert "scenario: unknown scenario 'hand over' (did you mean 'handover'?)" in text
    text = scene_error(write_scene(tmp_path / "t", meta=meta_dict(schema_version=2)))
    assert "schema_version" in text and "got 2" in text


def test_unknown_skeleton(tmp_path):
    text = scene_error(write_scene(tmp_path / "s", meta=meta_dict(skeleton="azure_kinect32")))
    assert "scene.yaml" in text and "skeleton: unknown skeleton 'azure_kinect32'" in text
    assert "did you mean 'azure_kinect_32'" in text
    text = scene_error(write_scene(tmp_path / "t", meta=meta_dict(skeleton="mine.yaml")))
    assert "skeleton file 'mine.yaml' not found" in text
    (tmp_path / "t" / "mine.yaml").write_text("schema_version: 1\nname: x\n")
    with pytest.raises(SkeletonError, match=r"mine\.yaml"):
        load_scene(tmp_path / "t")


def test_robot_non_numeric_names_row(tmp_path):
    lines = robot_lines()
    lines[3] = "0.2,abc,0.0"  # line 4 in an editor
    text = scene_error(write_scene(tmp_path / "s", robot=lines))
    assert "robot.csv" in text
    assert "column j1, row 4: not a number: 'abc'" in text


def test_robot_missing_value_and_columns(tmp_path):
    lines = robot_lines()
    lines[5] = "0.4,,0.1"
    text = scene_error(write_scene(tmp_path / "s", robot=lines))
    assert "column j1, row 6: empty or NaN" in text
    lines = [
        line.replace("t,", "time,", 1) if i == 0 else line for i, line in enumerate(robot_lines())
    ]
    assert "missing column t" in scene_error(write_scene(tmp_path / "t", robot=lines))


def test_robot_velocity_columns(tmp_path):
    lines = ["t,j1,j2,j1_velocity"] + [f"{0.1 * i},0,0,0" for i in range(3)]
    text = scene_error(write_scene(tmp_path / "s", robot=lines))
    assert "missing: j2_velocity" in text
    lines = ["t,j1,j1_velocity,j2,j2_velocity"] + [f"{0.1 * i},0,1,0,2" for i in range(3)]
    scene = load_scene(write_scene(tmp_path / "t", robot=lines))
    assert scene.robot.joint_names == ("j1", "j2")
    np.testing.assert_array_equal(scene.robot.qd_rad_s[0], [1, 2])


def test_robot_time_backwards_and_duplicated(tmp_path):
    lines = robot_lines()
    lines[5], lines[6] = lines[6], lines[5]  # rows 6 and 7 swapped: row 7 goes backwards
    lines[9] = lines[8]  # row 10 repeats row 9
    text = scene_error(write_scene(tmp_path / "s", robot=lines))
    assert "robot.csv" in text
    assert "row 7: t = 0.4 goes backwards (t = 0.5 at row 6)" in text
    assert "row 10: duplicated sample: t = 0.7 again (row 9 has the same t)" in text


def test_human_missing_column_and_unknown_column(tmp_path):
    lines = [",".join(line.split(",")[:5]) for line in human_lines()]  # no z
    text = scene_error(write_scene(tmp_path / "s", human=lines))
    assert "human.csv" in text and "missing column(s) z" in text
    lines = [line + ",1" for line in human_lines()]
    lines[0] = "t,person,keypoint,x,y,z,confidnce"
    text = scene_error(write_scene(tmp_path / "t", human=lines))
    assert "unknown column 'confidnce' (did you mean 'confidence'?)" in text


def test_human_non_numeric_and_confidence(tmp_path):
    lines = [line + ",0.5" for line in human_lines()]
    lines[0] = "t,person,keypoint,x,y,z,confidence"
    lines[4] = lines[4].replace(",0.5", ",1.5")
    parts = lines[8].split(",")
    parts[3] = "one"
    lines[8] = ",".join(parts)
    text = scene_error(write_scene(tmp_path / "s", human=lines))
    assert "human.csv" in text
    assert "column x, row 9: not a number: 'one'" in text
    assert "column confidence, row 5: confidence 1.5 is outside [0, 1]" in text


def test_human_decimal_comma_is_a_parse_error(tmp_path):
    lines = human_lines()
    lines[3] = lines[3] + ",9"
    text = scene_error(write_scene(tmp_path / "s", human=lines))
    assert "human.csv: row 4: more fields than the 6 column(s) of the header" in text
    assert "decimal comma" in text


def test_human_duplicate_samples(tmp_path):
    lines = human_lines()
    lines.insert(3, lines[1])  # line 4 repeats line 2 (t, person, keypoint)
    text = scene_error(write_scene(tmp_path / "s", human=lines))
    assert "human.csv" in text
    assert "rows 2, 4: duplicated sample (t = 0.0, person '0', keypoint 'head')" in text


def test_human_rows_in_any_order_are_sorted_stably(tmp_path):
    in_order = load_scene(write_scene(tmp_path / "a", human=human_lines()))
    lines = human_lines()
    header, rows = lines[0], lines[1:]
    # sorted by person and keypoint (what a spreadsheet's sort gives), then reversed
    shuffled = [header, *sorted(rows, key=lambda r: r.split(",")[2])[::-1]]
    scene = load_scene(write_scene(tmp_path / "b", human=shuffled))
    assert scene.warnings == ()
    t = scene.human["t"].to_numpy()
    assert np.all(np.diff(t) >= 0)
    # the same samples as the file in order; within one t the file's order is kept
    merged = scene.human.astype({"person": str, "keypoint": str})
    expected = in_order.human.astype({"person": str, "keypoint": str})
    pd.testing.assert_frame_equal(
        merged.sort_values(["t", "keypoint"]).reset_index(drop=True),
        expected.sort_values(["t", "keypoint"]).reset_index(drop=True),
    )
    first = [r.split(",")[2] for r in shuffled[1:] if r.startswith("0,")]
    assert list(scene.human["keypoint"].astype(str)[: len(KEYPOINTS)]) == first
    np.testing.assert_array_equal(
        align_humans(scene, SKELETON).keypoints_m, align_humans(in_order, SKELETON).keypoints_m
    )
    # a file in time order is kept exactly as it is
    assert list(in_order.human["keypoint"].astype(str)) == [r.split(",")[2] for r in rows]


def test_head_rows_in_any_order(tmp_path):
    samples = [(0.0, "0", quat_z(0.0)), (0.5, "0", quat_z(0.4)), (1.0, "0", quat_z(0.8))]
    scene = load_scene(write_scene(tmp_path / "s", head=head_lines(samples[::-1])))
    assert scene.head is not None
    np.testing.assert_allclose(scene.head["t"], [0.0, 0.5, 1.0])
    np.testing.assert_allclose(scene.head["qz"], [q[3] for _, _, q in samples])


def test_human_unknown_keypoints_suggest(tmp_path):
    lines = human_lines()
    lines[3] = lines[3].replace("left_shoulder", "left_shouldr")
    lines[19] = lines[19].replace(",head,", ",HEAD,")
    text = scene_error(write_scene(tmp_path / "s", human=lines))
    assert (
        "column keypoint, row 4: unknown keypoint 'left_shouldr' (did you mean 'left_shoulder'?)"
        in text
    )
    assert "row 20: unknown keypoint 'HEAD' (did you mean 'head'?)" in text
    assert "skeleton 'generic_15'" in text


def test_human_millimetres(tmp_path):
    lines = ["t,person,keypoint,x,y,z"]
    for t in (0.0, 0.1):
        for k, name in enumerate(KEYPOINTS):
            lines.append(f"{t},0,{name},{1200 + k},{300 + k},{1500}")
    text = scene_error(write_scene(tmp_path / "s", human=lines))
    assert "human.csv" in text and "looks like millimetres; positions must be metres" in text


def test_head_quaternion_far_from_unit(tmp_path):
    head = head_lines([(0.0, "0", (1.0, 0.0, 0.0, 0.0)), (0.5, "0", (2.0, 0.0, 0.0, 0.0))])
    text = scene_error(write_scene(tmp_path / "s", head=head))
    assert "head.csv" in text
    assert "columns qw, qx, qy, qz, row 3: quaternion norm 2 is far from 1" in text


def test_head_duplicates_and_columns(tmp_path):
    head = head_lines([(0.0, "0", (1.0, 0.0, 0.0, 0.0))] * 2)
    assert "rows 2, 3: duplicated sample" in scene_error(write_scene(tmp_path / "s", head=head))
    head = ["t,person,w,x,y,z", "0,0,1,0,0,0"]
    assert "missing column(s) qw, qx, qy, qz" in scene_error(write_scene(tmp_path / "t", head=head))


def test_warnings_are_collected(tmp_path):
    lines = human_lines()
    parts = lines[5].split(",")
    parts[5] = ""  # z missing only: treated as missing
    lines[5] = ",".join(parts)
    head = head_lines(
        [
            (0.0, "0", (1.01, 0.0, 0.0, 0.0)),
            (0.5, "0", (1.0, 0.0, 0.0, 0.0)),
            (0.2, "7", (1, 0, 0, 0)),
        ]
    )
    scene = load_scene(write_scene(tmp_path / "s", human=lines, head=head))
    text = "\n".join(str(w) for w in scene.warnings)
    assert "human.csv: columns x, y, z, row 6: position partly empty" in text
    assert "head.csv: columns qw, qx, qy, qz, row 2: quaternion norm differs" in text
    assert "person(s) 7 have no keypoints" in text
    # a keypoint-rule skeleton does not use head.csv, and says so
    scene = load_scene(
        write_scene(
            tmp_path / "t",
            meta=meta_dict(skeleton="azure_kinect_32"),
            human=["t,person,keypoint,x,y,z", "0,0,HEAD,1,0,1"],
            head=head,
        )
    )
    text = "\n".join(str(w) for w in scene.warnings)
    assert "head quaternions are not used" in text
    assert "keypoint(s) never present" in text


def test_streams_not_overlapping_are_refused(tmp_path):
    meta = meta_dict(time_offset_s={"robot": 0.0, "human": 100.0})
    text = scene_error(write_scene(tmp_path / "s", meta=meta))
    assert "scene.yaml: time_offset_s: human samples span [100, 101] s" in text
    assert "robot samples [0, 1] s" in text and "do not overlap" in text
    # a partial overlap is accepted
    meta = meta_dict(time_offset_s={"robot": 0.0, "human": 0.6})
    scene = load_scene(write_scene(tmp_path / "t", meta=meta))
    assert not any("overlap" in w.message for w in scene.warnings)
    coverage = np.isfinite(align_humans(scene, SKELETON).keypoints_m[0, :, 0, 0])
    assert 0 < coverage.mean() < 1
    # a scene built in memory (by an importer) gets a warning from validate_scene
    far = Scene(
        meta=SceneMeta(name="far", skeleton="generic_15", time_offset_s=TimeOffsets(0.0, 100.0)),
        robot=scene.robot,
        human=scene.human,
    )
    assert any("do not overlap" in w.message for w in validate_scene(far, SKELETON))


def test_check_joint_names(tmp_path):
    scene = load_scene(write_scene(tmp_path / "s"))
    np.testing.assert_array_equal(check_joint_names(scene, ["j2", "j1"]), [1, 0])
    with pytest.raises(SceneError) as info:
        check_joint_names(scene, ["j1", "j3", "j4"], urdf="ur10.urdf")
    text = str(info.value)
    assert "robot.csv" in text
    assert "column 'j2' is not a joint of the URDF 'ur10.urdf'" in text
    assert "joint(s) of the URDF 'ur10.urdf' without a column: j3, j4" in text
    assert "robot columns: j1, j2; URDF joints: j1, j3, j4" in text


# ----------------------------------------------------------------------------- alignment


def test_alignment_matches_hand_interpolation(tmp_path):
    scene = load_scene(write_scene(tmp_path / "s"))
    aligned = align_humans(scene, SKELETON, max_gap_s=0.25)
    assert aligned.keypoints_m.shape == (1, 11, len(KEYPOINTS), 3)
    assert aligned.persons == ("0",)
    for i, t in enumerate(np.arange(11) * 0.1):
        for k in range(len(KEYPOINTS)):
            np.testing.assert_allclose(aligned.keypoints_m[0, i, k], human_x(t, k), atol=1e-12)
    assert aligned.gaps == ()
    assert aligned.complete.all() and aligned.coverage[0] == 1.0
    assert not aligned.keypoints_m.flags.writeable


def test_gap_longer_than_tolerance_is_nan_and_reported(tmp_path):
    # person 0 has no samples at 0.4 and 0.6: the gap from 0.2 to 0.8 (0.6 s) exceeds 0.25 s
    lines = human_lines(times=(0.0, 0.2, 0.8, 1.0))
    # and the nose alone is also missing at 0.8
    lines = [line for line in lines if not line.startswith("0.8,0,nose,")]
    scene = load_scene(write_scene(tmp_path / "s", human=lines))
    aligned = align_humans(scene, SKELETON, max_gap_s=0.25)
    x = aligned.keypoints_m[0, :, 0, 0]
    assert np.isnan(x[3:8]).all()  # t = 0.3 .. 0.7
    np.testing.assert_allclose(x[[0, 1, 2, 8, 9, 10]], [1.0, 1.1, 1.2, 1.8, 1.9, 2.0])
    head_gap = [g for g in aligned.gaps if g.keypoint == "head"]
    assert len(head_gap) == 1
    g = head_gap[0]
    assert (g.start_frame, g.stop_frame, g.n_frames) == (3, 8, 5)
    assert g.start_s == pytest.approx(0.3) and g.end_s == pytest.approx(0.7)
    nose = [g for g in aligned.gaps if g.keypoint == "nose"]
    # nose: 0.2 -> 1.0 is 0.8 s: frames 3..9 missing (t = 1.0 is a sample)
    assert [(g.start_frame, g.stop_frame) for g in nose] == [(3, 10)]
    assert not aligned.complete[0, 3:10].any() and aligned.complete[0, [0, 1, 2, 10]].all()
    assert aligned.detected[0, 8] and not aligned.detected[0, 5]
    # a wider tolerance interpolates across
    wide = align_humans(scene, SKELETON, max_gap_s=0.6)
    np.testing.assert_allclose(wide.keypoints_m[0, 5, 0, 0], 1.5)
    assert all(g.keypoint == "nose" for g in wide.gaps)


def test_outside_human_span_is_nan(tmp_path):
    scene = load_scene(write_scene(tmp_path / "s", human=human_lines(times=(0.25, 0.45, 0.65))))
    aligned = align_humans(scene, SKELETON)
    x = aligned.keypoints_m[0, :, 0, 0]
    assert np.isnan(x[[0, 1, 2, 7, 8, 9, 10]]).all()
    np.testing.assert_allclose(x[3:7], [1.3, 1.4, 1.5, 1.6])
    starts = sorted({(g.start_frame, g.stop_frame) for g in aligned.gaps})
    assert starts == [(0, 3), (7, 11)]


def test_time_offsets_applied(tmp_path):
    # human clock is 10 s ahead; robot clock 0.05 s behind the analysis clock
    lines = ["t,person,keypoint,x,y,z"] + [
        f"{10 + t},0,{name},{1 + t},0,1" for t in (0.0, 0.5, 1.0, 1.5) for name in KEYPOINTS
    ]
    meta = meta_dict(time_offset_s={"robot": 0.05, "human": -10.0})
    scene = load_scene(write_scene(tmp_path / "s", meta=meta, human=lines))
    aligned = align_humans(scene, SKELETON, max_gap_s=0.5)
    np.testing.assert_allclose(aligned.t_s, np.arange(11) * 0.1 + 0.05)
    np.testing.assert_allclose(aligned.keypoints_m[0, :, 3, 0], 1.05 + np.arange(11) * 0.1)


def test_exact_sample_at_stream_end_is_used(tmp_path):
    scene = load_scene(write_scene(tmp_path / "s", human=human_lines(times=(0.0, 1.0))))
    aligned = align_humans(scene, SKELETON, max_gap_s=0.0)
    x = aligned.keypoints_m[0, :, 0, 0]
    assert x[0] == 1.0 and x[10] == 2.0 and np.isnan(x[1:10]).all()


def test_head_quaternions_interpolated(tmp_path):
    q0, q90 = quat_z(0.0), quat_z(math.pi / 2)
    neg = tuple(-c for c in q90)  # same rotation, other sign: must not flip the interpolation
    head = head_lines([(0.0, "0", q0), (0.2, "0", neg), (0.4, "0", q0), (1.0, "0", q0)])
    scene = load_scene(write_scene(tmp_path / "s", head=head))
    aligned = align_humans(scene, SKELETON, max_gap_s=0.25)
    q = aligned.head_wxyz
    assert q.shape == (1, 11, 4)
    np.testing.assert_allclose(q[0, 1], quat_z(math.pi / 4), atol=1e-12)  # nlerp midpoint
    np.testing.assert_allclose(np.abs(q[0, 2]), np.abs(np.asarray(q90)), atol=1e-12)
    assert np.isnan(q[0, 5:10]).all() and np.isfinite(q[0, 10]).all()
    head_gaps = [g for g in aligned.gaps if g.keypoint is None]
    assert [(g.start_frame, g.stop_frame) for g in head_gaps] == [(5, 10)]
    from dra_report.skeletons import head_forward

    forward = head_forward(SKELETON, aligned.keypoints_m[0], q[0])
    np.testing.assert_allclose(forward[1], [math.sqrt(0.5), math.sqrt(0.5), 0], atol=1e-12)
    # keypoint fallback where the quaternion is missing (nose - mid-ears along +x here)
    assert np.isfinite(forward[6]).all()


def test_chunked_alignment_equals_full(tmp_path):
    lines = human_lines(times=(0.0, 0.2, 0.8, 1.0), persons=("0", "1"))
    scene = load_scene(write_scene(tmp_path / "s", human=lines))
    full = align_humans(scene, SKELETON)
    tracks = human_tracks(scene, SKELETON)
    part = align_humans(scene, SKELETON, start=4, stop=9, tracks=tracks, dtype=np.float32)
    assert part.keypoints_m.dtype == np.float32 and part.frame_start == 4
    np.testing.assert_allclose(part.keypoints_m, full.keypoints_m[:, 4:9], atol=1e-6)
    chunks = list(iter_aligned(scene, SKELETON, chunk_frames=4))
    assert [c.frame_start for c in chunks] == [0, 4, 8]
    stacked = np.concatenate([c.keypoints_m for c in chunks], axis=1)
    np.testing.assert_array_equal(stacked, full.keypoints_m)
    merged = merge_gaps([g for c in chunks for g in c.gaps])
    key = sorted((g.person, g.keypoint, g.start_frame, g.stop_frame) for g in merged)
    assert key == sorted((g.person, g.keypoint, g.start_frame, g.stop_frame) for g in full.gaps)
    with pytest.raises(ValueError, match="start"):
        align_humans(scene, SKELETON, start=5, stop=3)


def test_alignment_vectorised_fast():
    """Many frames in well under a second (the 10^6-frame case is in the docs' benchmark)."""
    import time

    n, k = 200_000, SKELETON.n_keypoints
    robot = RobotStream(np.arange(n) / 500.0, ("j",), np.zeros((n, 1)))
    th = np.arange(0, n / 500.0, 1 / 30)
    human = pd.DataFrame(
        {
            "t": np.repeat(th, k),
            "person": "0",
            "keypoint": np.tile(np.asarray(KEYPOINTS), len(th)),
            "x": 1.0,
            "y": 0.0,
            "z": 1.0,
        }
    )
    scene = Scene(SceneMeta(name="big", skeleton="generic_15"), robot, human)
    start = time.perf_counter()
    aligned = align_humans(scene, SKELETON, dtype=np.float32)
    assert time.perf_counter() - start < 5.0
    assert aligned.keypoints_m.shape == (1, n, k, 3)
    assert aligned.coverage[0] > 0.99


# ----------------------------------------------------------------------------- hostile input


@pytest.mark.parametrize("name", ["robot.csv", "human.csv", "head.csv"])
def test_csv_not_utf8_names_file_row_and_byte(tmp_path, name):
    head = head_lines([(0.0, "0", (1.0, 0.0, 0.0, 0.0)), (0.5, "0", (1.0, 0.0, 0.0, 0.0))])
    folder = write_scene(tmp_path / "s", head=head)
    path = folder / name
    lines = path.read_bytes().split(b"\n")
    lines[2] = lines[2] + b"\xe9"  # a Latin-1 'é' at the end of row 3
    path.write_bytes(b"\n".join(lines))
    offset = len(lines[0]) + len(lines[1]) + 2 + len(lines[2]) - 1
    text = scene_error(folder)
    assert f"{name}: row 3: not UTF-8 text: byte 0xe9 at byte offset {offset}" in text
    # ... and in the header row, which is read apart from the rows
    path.write_bytes(b"\xff" + path.read_bytes())
    assert f"{name}: row 1: not UTF-8 text: byte 0xff at byte offset 0" in scene_error(folder)


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_byte_order_mark_and_crlf_accepted(tmp_path, fmt):
    plain = load_scene(write_scene(tmp_path / "plain"))
    folder = write_scene(tmp_path / "excel", head=head_lines([(0.0, "0", (1.0, 0.0, 0.0, 0.0))]))
    for name in ("robot.csv", "human.csv", "head.csv", "scene.yaml"):
        path = folder / name
        path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes().replace(b"\n", b"\r\n"))
    scene = load_scene(folder)
    assert scene.robot.joint_names == ("j1", "j2") and scene.warnings == ()
    np.testing.assert_array_equal(scene.robot.q_rad, plain.robot.q_rad)
    pd.testing.assert_frame_equal(scene.human, plain.human)
    assert scene.head is not None and list(scene.head.columns) == [
        "t",
        "person",
        "qw",
        "qx",
        "qy",
        "qz",
    ]
    # the Parquet path (Arrow) reads what save_scene writes from such a scene
    saved = save_scene(scene, tmp_path / "saved", format=fmt)
    pd.testing.assert_frame_equal(load_scene(saved).human, plain.human)


def test_rows_with_more_fields_than_the_header(tmp_path):
    # pandas took the surplus leading fields for a row index: _check_head got tuples as row
    # positions (TypeError) and robot.csv was read shifted by one column without a word
    head = ["t,person,qw,qx,qy,qz", "0,0,1,0,0,0,5,5", "0.5,0,1,0,0,0,5,5"]
    text = scene_error(write_scene(tmp_path / "h", head=head))
    assert "head.csv: rows 2, 3: more fields than the 6 column(s) of the header" in text
    robot = ["t,j1,j2"] + [line + ",7" for line in robot_lines()[1:]]
    text = scene_error(write_scene(tmp_path / "r", robot=robot))
    assert "robot.csv: rows 2, 3, 4, 5, 6 and 6 more: more fields than the 3" in text


@pytest.mark.parametrize("token", ["inf", "-inf", "1e400", "9" * 400])
def test_infinite_numbers_refused_in_every_stream(tmp_path, token):
    robot = robot_lines()
    robot[3] = robot[3].split(",")[0] + f",{token},0"
    assert "robot.csv: column j1, row 4: infinite value" in scene_error(
        write_scene(tmp_path / "r", robot=robot)
    )
    human = human_lines()
    human[5] = ",".join([*human[5].split(",")[:4], token, "1.0"])
    assert "human.csv: column y, row 6: infinite value" in scene_error(
        write_scene(tmp_path / "h", human=human)
    )
    head = head_lines([(0.0, "0", (1.0, 0.0, 0.0, 0.0))])
    head[1] = head[1].replace(",0.0,0.0,0.0", f",{token},0.0,0.0")
    assert "head.csv: column qx, row 2: infinite value" in scene_error(
        write_scene(tmp_path / "q", head=head)
    )


def test_nan_is_a_missing_keypoint_but_not_a_missing_robot_sample(tmp_path):
    human = human_lines()
    human[5] = ",".join([*human[5].split(",")[:3], "nan", "NaN", ""])
    scene = load_scene(write_scene(tmp_path / "h", human=human))
    assert scene.human[["x", "y", "z"]].iloc[4].isna().all() and scene.warnings == ()
    robot = robot_lines()
    robot[3] = robot[3].split(",")[0] + ",nan,0"
    assert "robot.csv: column j1, row 4: empty or NaN" in scene_error(
        write_scene(tmp_path / "r", robot=robot)
    )


def test_scene_yaml_duplicate_key_and_non_finite_offset(tmp_path):
    folder = write_scene(tmp_path / "s")
    path = folder / "scene.yaml"
    text = path.read_text()
    path.write_text(text.replace("name: tiny\n", "name: tiny\nname: other\n"))
    assert "scene.yaml: line 3: duplicate key 'name' (lines 2 and 3)" in scene_error(folder)
    path.write_text(text.replace("robot: 0.0", "robot: .inf"))
    assert "time_offset_s.robot: must be a finite number, got inf" in scene_error(folder)


def test_cli_assess_refuses_streams_without_overlap(tmp_path, capsys):
    from dra_report.cli import main
    from tests.conftest import EXAMPLE_CELL
    from tests.fuzz import tiny_scene_files, write_files

    files = tiny_scene_files()
    files["scene.yaml"] = files["scene.yaml"].replace("human: 0.0", "human: 30.0")
    scene = write_files(tmp_path / "late", dict(files))
    code = main(["assess", str(EXAMPLE_CELL), str(scene), "--out", str(tmp_path / "o")])
    _, err = capsys.readouterr()
    assert code == 2 and "Traceback" not in err
    assert "late/scene.yaml: time_offset_s: human samples span [30, 30.5] s" in err
    assert "robot samples [0, 0.5] s" in err and not (tmp_path / "o").exists()


def test_source_time_origin_round_trips_exactly_and_is_optional(tmp_path):
    import dataclasses

    scene = random_scene(np.random.default_rng(4), with_head=False)
    assert load_scene(save_scene(scene, tmp_path / "old")).meta.source_time_origin_ns is None
    assert "source_time_origin_ns" not in (tmp_path / "old" / "scene.yaml").read_text()
    origin_ns = 1_700_000_000_123_456_789  # a float of seconds would lose the last digits
    clocked = dataclasses.replace(
        scene, meta=dataclasses.replace(scene.meta, source_time_origin_ns=origin_ns)
    )
    folder = save_scene(clocked, tmp_path / "new")
    assert f"source_time_origin_ns: {origin_ns}\n" in (folder / "scene.yaml").read_text()
    assert yaml.safe_load((folder / "scene.yaml").read_text())["source_time_origin_ns"] == origin_ns
    assert load_scene(folder).meta == clocked.meta
    assert load_scene(write_scene(tmp_path / "zero", meta=meta_dict(source_time_origin_ns=0)))


@pytest.mark.parametrize("value", [-1, 1.5, 1.7e18, "1700000000", True, 2**63])
def test_source_time_origin_must_be_whole_nanoseconds(tmp_path, value):
    text = scene_error(write_scene(tmp_path / "s", meta=meta_dict(source_time_origin_ns=value)))
    assert "scene.yaml" in text
    assert "source_time_origin_ns: must be a whole number of nanoseconds from 0 to" in text
    assert f"got {value!r}" in text
