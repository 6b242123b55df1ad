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


def test_an_edited_capsule_cache_is_not_trusted(tmp_path, monkeypatch, capsys):
    """Shrunk radii in the cached fit: the run refits (and says so); verify fits afresh."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("DRA_REPORT_CACHE_DIR", str(cache))
    out = tmp_path / "out"
    argv = ["assess", str(EXAMPLE_CELL), str(EXAMPLE_SCENES / SCENE), "--no-report"]
    assert main([*argv, "--out", str(out)]) == 0
    capsys.readouterr()
    (cached,) = cache.glob("robot_capsules-*.json")
    honest = json.loads(cached.read_text())
    recorded = read_manifest(out)["cells"][0]["geometry"]["capsules_sha256"]
    assert recorded == honest["capsules_sha256"]

    shrunk = json.loads(cached.read_text())
    for c in shrunk["capsules"]["capsules"]:
        c["radius_m"] *= 0.5
    cached.write_text(json.dumps(shrunk))  # edited, its recorded SHA-256 left
    assert main([*argv, "--out", str(tmp_path / "again")]) == 0
    assert "does not match its recorded fit" in capsys.readouterr().err
    assert json.loads(cached.read_text())["capsules"] == honest["capsules"]  # rewritten

    # an edit that also rewrites the cache's own SHA-256 is used by the run ...
    from dra_report.geometry.capsules import CapsuleSet
    from dra_report.geometry.robot_fit import capsules_sha256

    shrunk["capsules_sha256"] = capsules_sha256(CapsuleSet.from_json(shrunk["capsules"]))
    cached.write_text(json.dumps(shrunk))
    tampered = tmp_path / "tampered"
    assert main([*argv, "--out", str(tampered)]) == 0
    capsys.readouterr()
    assert read_manifest(tampered)["cells"][0]["geometry"]["capsules_sha256"] != recorded
    # ... but verify fits afresh and finds the capsules and the tables differ
    result = verify(tampered)
    kinds = {(d.kind, d.file.rsplit("/", 1)[-1]) for d in result.differences}
    assert ("rerun differs", "ur10_cell.yaml") in kinds
    assert any("capsule cache" in d.detail for d in result.differences)
    assert ("rerun differs", "timeline.csv") in kinds
    assert verify(out).ok  # the honest run verifies
