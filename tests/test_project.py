"""The project itself: README and CI agree, the wheel carries its data, no machine paths."""

import re
import subprocess
import sys
import zipfile

import pytest

from tests.conftest import REPO


def readme_commands():
    text = (REPO / "README.md").read_text()
    block = re.search(r"```bash\n(.*?)```", text, re.S).group(1)
    return [line for line in block.splitlines() if line and not line.startswith("#")]


def test_readme_opens_with_two_setup_commands():
    commands = readme_commands()
    assert len(commands) == 2
    assert "dra-report" in commands[0]
    assert "pytest" in commands[1]


def test_ci_runs_the_readme_test_command():
    ci = (REPO / ".ci" / "run").read_text()
    assert readme_commands()[1] in ci


def test_changelog_has_unreleased_section():
    assert "## [Unreleased]" in (REPO / "CHANGELOG.md").read_text()


@pytest.mark.slow
def test_wheel_contains_templates_catalog_and_skeletons(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(REPO)],
        check=True,
    )
    wheel = next(tmp_path.glob("dra_report-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert any(n.startswith("dra_report/_data/hazard_catalog/") for n in names)
    assert any(n.startswith("dra_report/_data/templates/") for n in names)
    assert "dra_report/skeletons/azure_kinect_32.yaml" in names


@pytest.mark.slow
def test_demo_runs_from_installed_wheel(tmp_path):
    """The wheel (not the source tree) carries everything the demo needs."""
    wheels = tmp_path / "wheels"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(REPO)],
        check=True,
    )
    target = tmp_path / "site"
    wheel = next(wheels.glob("dra_report-*.whl"))
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "-q",
            "--target",
            str(target),
            str(wheel),
        ],
        check=True,
    )
    run_dir = tmp_path / "elsewhere"
    run_dir.mkdir()
    env = {**__import__("os").environ, "PYTHONPATH": str(target)}
    where = subprocess.run(
        [sys.executable, "-c", "import dra_report; print(dra_report.__file__)"],
        cwd=run_dir,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert where.startswith(str(target))
    proc = subprocess.run(
        [sys.executable, "-m", "dra_report.cli", "demo", "--out", "demo"],
        cwd=run_dir,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    out = run_dir / "demo"
    assert (out / "report.html").stat().st_size > 100_000
    assert (out / "report.pdf").read_bytes()[:4] == b"%PDF"
    assert len([p for p in out.iterdir() if p.is_dir()]) == 6
