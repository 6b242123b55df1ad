"""The audit trail proves something: a re-sealed folder fails verify (issue 28)."""

import json
import re
import shutil

import pytest

from dra_report.cli import main
from dra_report.provenance import append_log_entry, read_manifest, verify, verify_log
from dra_report.provenance.files import sha256_file
from tests.conftest import EXAMPLE_CELL, EXAMPLE_SCENES

SCENE = "collaboration_non_dangerous"


def reseal(out, log):
    """What anyone who can write the folder can do: rehash every output, log a new entry."""
    data = json.loads((out / "manifest.json").read_text())
    for entry in data["outputs"]:
        path = out / entry["path"]
        entry["sha256"], entry["size_bytes"] = sha256_file(path), path.stat().st_size
    (out / "manifest.json").write_text(json.dumps(data, sort_keys=True, indent=2) + "\n")
    append_log_entry(
        log,
        kind=data["command"]["kind"],
        cells=[(c["id"], c["revision"]) for c in data["cells"]],
        output_dir=out,
        manifest_sha256=sha256_file(out / "manifest.json"),
    )


@pytest.fixture(scope="module")
def reported(tmp_path_factory):
    """One assess run with its report (no PDF), logged beside the folder."""
    root = tmp_path_factory.mktemp("trail")
    shutil.copy(EXAMPLE_CELL, root / "cell.yaml")
    shutil.copytree(EXAMPLE_SCENES / SCENE, root / "scene")
    out = root / "out"
    argv = ["assess", str(root / "cell.yaml"), str(root / "scene"), "--out", str(out), "--no-pdf"]
    assert main([*argv, "--date", "2026-01-02"]) == 0
    return root


@pytest.fixture
def copy(reported, tmp_path):
    shutil.copytree(reported, tmp_path / "t")
    return tmp_path / "t"


def test_the_report_is_rendered_again_and_matches(copy):
    result = verify(copy / "out")
    assert result.ok, result.differences
    assert read_manifest(copy / "out")["report_meta"]["date"] == "2026-01-02"


def test_a_falsified_number_in_a_resealed_report_is_found(copy, capsys):
    out = copy / "out"
    html = (out / "report.html").read_text()
    numbers = re.findall(r">(\d\.\d{3})<", html)
    assert numbers
    old = numbers[0]
    new = "0.119" if old != "0.119" else "0.118"
    (out / "report.html").write_text(html.replace(f">{old}<", f">{new}<", 1))
    reseal(out, copy / "audit.jsonl")
    assert verify_log(copy / "audit.jsonl") == []  # the plain chain is recomputed by anyone
    code = main(["verify", str(out)])
    printed = capsys.readouterr().out
    assert code == 3
    assert "rerun differs: report.html" in printed and new in printed and old in printed
