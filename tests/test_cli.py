"""The dra-report command: exit codes, messages without tracebacks, derive output."""

import json
import subprocess
import sys

import pytest

from dra_report.cli import main
from tests.conftest import EXAMPLE_CELL


def run(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_validate_ok(capsys):
    code, out, _ = run(capsys, "validate", EXAMPLE_CELL)
    assert code == 0 and "valid cell 'CELL-UR10-A'" in out


def test_validate_lists_every_problem(capsys, write_cell):
    path = write_cell(
        {"robot": {"stopping_time_s": -0.1, "tcp_frame": "tool1"}, "limits": {"v_max_mps": 0}}
    )
    code, _, err = run(capsys, "validate", path)
    assert code == 2
    assert "3 problems" in err
    assert "robot.stopping_time_s: must be > 0, got -0.1" in err
    assert "robot.tcp_frame: unknown frame 'tool1' (did you mean 'tool0'?)" in err
    assert "Traceback" not in err


def test_derive_table(capsys):
    code, out, _ = run(capsys, "derive", EXAMPLE_CELL)
    assert code == 0
    assert "d_min = 0.45 m" in out
    assert "c = 41.94 deg" in out  # 4 significant digits, as the report's derivation table
    assert "alpha = ln(1/epsilon) / (d_reach - d_min)" in out
    assert "R = 1.34" in out


def test_derive_prints_each_value_as_the_report_does(capsys, example_cell):
    from dra_report.parameters import derive_parameters
    from dra_report.report import template_environment

    code, out, _ = run(capsys, "derive", EXAMPLE_CELL)
    assert code == 0
    cell_filter = template_environment().filters["num"]
    for d in derive_parameters(example_cell).trace:
        assert f"{d.symbol} = {cell_filter(d.value, 4)} {d.unit}".rstrip() in out.splitlines()


def test_derive_json(capsys):
    code, out, _ = run(capsys, "derive", EXAMPLE_CELL, "--json")
    data = json.loads(out)
    assert code == 0 and data["parameters"]["d_min_m"] == pytest.approx(0.45)
    assert {t["name"] for t in data["trace"]} >= {"reach_m", "alpha_per_m", "c_deg", "k_v"}


def test_derive_impossible_is_exit_2(capsys, write_cell):
    code, _, err = run(capsys, "derive", write_cell({"robot": {"stopping_time_s": 3}}))
    assert code == 2 and "must be < d_reach" in err


def test_missing_cell_file(capsys, tmp_path):
    code, _, err = run(capsys, "validate", tmp_path / "none.yaml")
    assert code == 2 and "none.yaml: file not found" in err


def test_console_script_help_and_version():
    for args in (["--help"], ["--version"], ["validate", "--help"], ["derive", "--help"]):
        proc = subprocess.run(
            [sys.executable, "-m", "dra_report.cli", *args],
            capture_output=True,
            text=True,
            check=False,
        )
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.strip()


def _subcommands(parser, prefix=()):
    """(command words, help line, parser) of every subcommand that runs a handler."""
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            lines = {a.dest: a.help for a in action._choices_actions}
            for name, sub in action.choices.items():
                if sub.get_default("handler") is not None:
                    yield (*prefix, name), lines[name], sub
                yield from _subcommands(sub, (*prefix, name))


def test_every_subcommand_is_described_by_its_handler_docstring():
    """help: the docstring's first line as an option help; description: the rest, one line."""
    from dra_report.cli import build_parser

    commands = {words: (line, sub) for words, line, sub in _subcommands(build_parser())}
    assert ("log", "verify") in commands
    assert "import" in {words[0] for words in commands}
    for words, (line, sub) in commands.items():
        if words == ("import",):  # its help and description list the formats
            continue
        doc = sub.get_default("handler").__doc__
        assert line and line[0].islower() and not line.endswith("."), words
        assert line[0].upper() + line[1:] + "." in doc, words
        assert sub.description and "\n" not in sub.description, words
        assert sub.description.split()[:3] == doc.split("\n\n", 1)[1].split()[:3], words
    line, sub = commands[("validate",)]
    assert line == "check a cell file and report every problem in it"
    assert sub.description == (
        "Check a cell file (schema, URDF, frame names). Exit code 0 when valid, 2 with every "
        "problem listed."
    )


def example_scene(name="handover_non_dangerous"):
    from tests.conftest import EXAMPLE_SCENES

    return EXAMPLE_SCENES / name


def test_assess_writes_tables_and_refuses_to_overwrite(capsys, tmp_path):
    out = tmp_path / "out"
    code, stdout, err = run(
        capsys, "assess", EXAMPLE_CELL, example_scene(), "--out", out, "--no-report"
    )
    assert code == 0, err
    folder = out / "handover_non_dangerous"
    for stem in ("timeline", "exceedances", "summary"):
        assert (folder / f"{stem}.csv").is_file() and (folder / f"{stem}.parquet").is_file()
    assert "total" in stdout and "coverage" in stdout
    marker = out / "mine.txt"
    marker.write_text("user data")
    code, _, err = run(capsys, "assess", EXAMPLE_CELL, example_scene(), "--out", out, "--no-report")
    assert code == 2 and "--force" in err and marker.read_text() == "user data"
    # --force replaces only what dra-report wrote there (the manifest's outputs)
    code, _, err = run(
        capsys, "assess", EXAMPLE_CELL, example_scene(), "--out", out, "--no-report", "--force"
    )
    assert code == 2 and "mine.txt" in err and marker.read_text() == "user data"
    marker.unlink()
    code, _, _ = run(
        capsys, "assess", EXAMPLE_CELL, example_scene(), "--out", out, "--no-report", "--force"
    )
    assert code == 0


def test_assess_bad_scene_is_exit_2_and_writes_nothing(capsys, tmp_path):
    bad = tmp_path / "bad_scene"
    bad.mkdir()
    out = tmp_path / "out"
    code, _, err = run(capsys, "assess", EXAMPLE_CELL, bad, "--out", out)
    assert code == 2 and "scene.yaml" in err and "Traceback" not in err
    assert not out.exists()


def test_assess_bad_date(capsys, tmp_path):
    code, _, err = run(
        capsys,
        "assess",
        EXAMPLE_CELL,
        example_scene(),
        "--out",
        tmp_path / "o",
        "--date",
        "13/12/2026",
    )
    assert code == 2 and "--date" in err


def test_timeline_files_are_deterministic(capsys, tmp_path):
    for name in ("a", "b"):
        assert (
            run(
                capsys,
                "assess",
                EXAMPLE_CELL,
                example_scene(),
                "--out",
                tmp_path / name,
                "--no-report",
            )[0]
            == 0
        )
    for stem in ("timeline.csv", "exceedances.csv", "timeline.parquet"):
        a = (tmp_path / "a" / "handover_non_dangerous" / stem).read_bytes()
        b = (tmp_path / "b" / "handover_non_dangerous" / stem).read_bytes()
        assert a == b, stem
