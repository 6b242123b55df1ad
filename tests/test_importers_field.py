"""Recordings as people make them (issue 27): RTDE logs from the field, arm-only robots.

Every file here is small and written by the test itself: a header that repeats a column,
``record.py``'s ``\\r\\r\\n`` on Windows, a recipe without ``timestamp``, Unix-time timestamps,
a bag with one joint state.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from dra_report.cli import main
from dra_report.errors import InputError
from dra_report.importers import read_rosbag, read_rtde
from dra_report.importers.rtde import RECORD_PY_RATE_HZ
from dra_report.scene import load_scene
from tests.test_importers import (
    EXAMPLE_CELL,
    UR,
    Bag,
    motion,
    write_bag,
    write_kinect,
)

CAMERA_YAML = "translation: [1.5, -0.2, 0.9]\nquaternion: [0.5, -0.5, -0.5, 0.5]\n"


def rtde_log(
    path,
    *,
    n=20,
    t0=1234.5,
    rate=125.0,
    extra=("target_current",),
    timestamp=True,
    velocities=True,
    delimiter=" ",
    newline="\n",
    scale=1.0,
):
    """A small RTDE log: ``timestamp``, ``actual_q``, ``actual_qd`` and the ``extra`` vectors
    (a name listed twice in ``extra`` is a repeated column). Returns (t, q, qd)."""
    t, q, qd = motion(n, rate)
    q = q * scale
    vectors = [*(["actual_q"]), *(["actual_qd"] if velocities else []), *extra]
    cols = (["timestamp"] if timestamp else []) + [f"{v}_{i}" for v in vectors for i in range(6)]
    lines = [delimiter.join(cols)]
    for k in range(n):
        row = []
        for c in cols:
            if c == "timestamp":
                row.append(repr(t0 + float(t[k])))
            elif c.startswith("actual_q_"):
                row.append(repr(float(q[k, int(c[-1])])))
            elif c.startswith("actual_qd_"):
                row.append(repr(float(qd[k, int(c[-1])])))
            else:
                row.append("0.5")
        lines.append(delimiter.join(row))
    path.write_bytes((newline.join(lines) + newline).encode())
    return t0 + t, q, qd


def run(*argv):
    return main([str(a) for a in argv])


def import_rtde(tmp_path, robot, *extra):
    body = tmp_path / "body.json"
    write_kinect(body, n=10)
    camera = tmp_path / "camera.yaml"
    camera.write_text(CAMERA_YAML)
    out = tmp_path / "scene"
    code = run(
        "import",
        "rtde",
        robot,
        "--people",
        body,
        "--transform",
        camera,
        "--cell",
        EXAMPLE_CELL,
        "--out",
        out,
        "--force",
        *extra,
    )
    return code, out


# --------------------------------------------------------------------------- repeated columns


def test_repeated_unused_column_is_a_warning_naming_it(tmp_path, capsys):
    path = tmp_path / "robot.csv"
    _, q, _ = rtde_log(path, extra=("target_current", "target_moment", "target_current"))
    result = read_rtde(path)
    np.testing.assert_array_equal(result.robot.q_rad, q)
    warnings = " ".join(result.report.warnings)
    assert "column target_current_0 appears 2 times" in warnings
    assert "target_current_5" in warnings and "target_moment" not in warnings
    code, _ = import_rtde(tmp_path, path)
    captured = capsys.readouterr()
    assert code == 0
    assert "warning:" in captured.out and "target_current_3 appears 2 times" in captured.out


def test_repeated_used_column_is_refused_naming_it(tmp_path, capsys):
    path = tmp_path / "robot.csv"
    rtde_log(path, extra=("actual_qd",))
    with pytest.raises(InputError) as info:
        read_rtde(path)
    message = str(info.value)
    assert str(path) in message and "column actual_qd_0 appears 2 times" in message
    assert "Duplicate" not in message
    code, _ = import_rtde(tmp_path, path)
    err = capsys.readouterr().err
    assert code == 2 and "actual_qd_0 appears 2 times" in err and "Traceback" not in err


# --------------------------------------------------------------------------- line endings


def test_windows_record_py_line_endings_read_fine(tmp_path):
    path = tmp_path / "robot.csv"
    t, q, qd = rtde_log(path, newline="\r\r\n", delimiter=",")
    result = read_rtde(path)
    assert result.robot.n_samples == len(t)
    np.testing.assert_array_equal(result.robot.q_rad, q)
    np.testing.assert_array_equal(result.robot.qd_rad_s, qd)
    # a broken row is named by its line as an editor shows it (the blank lines counted):
    # the third sample is on line 7
    text = path.read_bytes().decode().split("\r\r\n")
    text[3] = text[3].replace(",", ",x", 1)
    path.write_bytes("\r\r\n".join(text).encode())
    with pytest.raises(InputError) as info:
        read_rtde(path)
    assert "row 7, column actual_q_0" in str(info.value)


# --------------------------------------------------------------------------- no timestamp


def test_no_timestamp_offers_rate_and_rate_gives_the_times(tmp_path, capsys):
    path = tmp_path / "robot.csv"
    _, q, _ = rtde_log(path, timestamp=False, rate=125.0)
    with pytest.raises(InputError) as info:
        read_rtde(path)
    message = str(info.value)
    assert "no timestamp column" in message and "--rate HZ" in message
    assert f"{RECORD_PY_RATE_HZ:g} Hz" in message and "record.py" in message
    result = read_rtde(path, rate_hz=125.0)
    np.testing.assert_allclose(result.robot.t_s, np.arange(len(q)) / 125.0, atol=1e-12)
    np.testing.assert_array_equal(result.robot.q_rad, q)
    assert "--rate 125" in result.report.format_text()
    code, out = import_rtde(tmp_path, path)
    assert code == 2 and "--rate" in capsys.readouterr().err
    code, out = import_rtde(tmp_path, path, "--rate", "125")
    assert code == 0
    np.testing.assert_allclose(load_scene(out).robot.t_s[-1], (len(q) - 1) / 125.0)
    for bad in ("0", "-5", "nan", "fast"):
        with pytest.raises(InputError, match="--rate"):
            read_rtde(path, rate_hz=bad)  # type: ignore[arg-type]


def test_rate_with_a_timestamp_column_is_a_warning(tmp_path):
    path = tmp_path / "robot.csv"
    t, _, _ = rtde_log(path, rate=500.0)
    result = read_rtde(path, rate_hz=125.0)
    np.testing.assert_allclose(result.robot.t_s, t - t[0], atol=1e-9)
    assert any("--rate 125 ignored" in w for w in result.report.warnings)


# --------------------------------------------------------------------------- Unix time


def test_unix_time_starts_at_zero_and_keeps_the_origin(tmp_path, capsys):
    path = tmp_path / "robot.csv"
    t0 = 1_700_000_000.125
    t, _, _ = rtde_log(path, t0=t0)
    result = read_rtde(path)
    assert result.clock == "unix"
    np.testing.assert_allclose(result.robot.t_s, t - t0, atol=1e-6)
    assert result.robot.t_s[0] == 0.0
    assert result.time_origin_ns == 1_700_000_000_125_000_000
    assert "Unix time" in result.report.format_text()
    assert "controller" not in result.report.format_text()
    code, out = import_rtde(tmp_path, path)
    assert code == 0
    meta = yaml.safe_load((out / "scene.yaml").read_text())
    assert meta["source_time_origin_ns"] == 1_700_000_000_125_000_000
    # controller time stays controller time, without an absolute origin
    rtde_log(path, t0=1234.5)
    controller = read_rtde(path)
    assert controller.clock == "rtde_controller" and controller.time_origin_ns is None


# --------------------------------------------------------------------------- frame


def test_scene_frame_is_the_cells_base_frame(tmp_path):
    path = tmp_path / "robot.csv"
    rtde_log(path)
    code, out = import_rtde(tmp_path, path)
    assert code == 0
    assert load_scene(out).meta.frame == "base"
    assert yaml.safe_load((out / "scene.yaml").read_text())["frame"] == "base"
    code, out = import_rtde(tmp_path, path, "--base-frame", "base_link")
    assert code == 0 and load_scene(out).meta.frame == "base_link"


# --------------------------------------------------------------------------- one sample


def test_bag_with_one_joint_state_names_the_file(tmp_path):
    path, _ = write_bag(tmp_path / "rec", "sqlite3", Bag(n_joint=1))
    with pytest.raises(InputError) as info:
        read_rosbag(path, joint_names=UR)
    message = str(info.value)
    assert str(path) in message and "topic /joint_states" in message
    assert "only one usable joint state" in message and "at least two" in message


def test_rtde_log_with_one_row_names_the_file_and_row(tmp_path):
    path = tmp_path / "robot.csv"
    rtde_log(path, n=1)
    with pytest.raises(InputError) as info:
        read_rtde(path)
    message = str(info.value)
    assert str(path) in message and "row 2" in message and "at least two" in message
