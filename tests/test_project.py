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
