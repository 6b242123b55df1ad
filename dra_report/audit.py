"""Audit trail: every input file that influenced a result, with size and SHA-256.

Paths are shown the way a reviewer can find the file on another machine: a
``package://NAME/...`` URI for files of a ROS package (the robot description), a
``dra_report:...`` name for files shipped with dra_report, and otherwise the path as given,
relative to the working folder where possible.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import platform
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from dra_report._version import __version__
from dra_report.resources import PACKAGE_DIR, data_dir, package_dirs

if TYPE_CHECKING:
    from dra_report.assessment import Assessment
    from dra_report.cell import Cell


@dataclass(frozen=True)
class FileRecord:
    """One input file.

    Attributes:
        role: what the file is for (``cell``, ``URDF``, ``mesh``, ``skeleton``, ``scene``,
            ``catalog``, ``template``).
        name: the file as a reviewer finds it (see the module docstring).
        size_bytes: its size.
        sha256: SHA-256 of its bytes, hex.
    """

    role: str
    name: str
    size_bytes: int
    sha256: str


def sha256_file(path: Path) -> str:
    """SHA-256 of a file's bytes (hex)."""
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def display_name(path: Path) -> str:
    """How a file is named in reports and manifests (never an absolute path of a package)."""
    path = path.resolve()
    for root in package_dirs():
        if path.is_relative_to(root.resolve()):
            return "package://" + path.relative_to(root.resolve()).as_posix()
    roots: list[tuple[str, Path]] = []
    for name in ("templates", "hazard_catalog", "examples"):
        with contextlib.suppress(FileNotFoundError):
            roots.append((f"{name}/", data_dir(name).resolve()))
    roots.append(("", PACKAGE_DIR.resolve()))  # after the data folders, which may lie inside it
    for prefix, root in roots:
        if path.is_relative_to(root):
            return f"dra_report:{prefix}{path.relative_to(root).as_posix()}"
    try:
        return path.relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return path.as_posix()


def file_records(role: str, paths: Iterable[Path]) -> list[FileRecord]:
    """Records of existing files, sorted by name, each file once."""
    seen: dict[Path, FileRecord] = {}
    for p in paths:
        path = Path(p)
        if path.is_file() and path.resolve() not in seen:
            seen[path.resolve()] = FileRecord(
                role, display_name(path), path.stat().st_size, sha256_file(path)
            )
    return sorted(seen.values(), key=lambda r: r.name)


def input_paths(cell: Cell, assessments: Sequence[Assessment]) -> list[tuple[str, Path]]:
    """(role, file) of every input of one cell's runs.

    The cell, URDF, collision meshes, skeletons, scene files, catalog and templates: the one
    list that the report's audit trail and the manifest both use.
    """
    found: list[tuple[str, Path]] = [("cell", cell.path), ("URDF", cell.urdf_path)]
    for geometry in cell.robot.collision_model().geometryObjects:
        mesh = Path(str(geometry.meshPath))
        if mesh.is_file():
            found.append(("mesh", mesh))
    found += [("skeleton", a.skeleton.path) for a in assessments if a.skeleton.path is not None]
    for a in assessments:
        if a.scene.path is not None:
            found += [("scene", p) for p in sorted(Path(a.scene.path).iterdir())]
    found += [("catalog", p) for p in sorted(data_dir("hazard_catalog").glob("*.yaml"))]
    found += [("template", p) for p in sorted(data_dir("templates").glob("*"))]
    return found


def input_files(cell: Cell, assessments: Sequence[Assessment]) -> list[FileRecord]:
    """Every input file of a run (:func:`input_paths`) with size and SHA-256."""
    records: list[FileRecord] = []
    by_role: dict[str, list[Path]] = {}
    for role, path in input_paths(cell, assessments):
        by_role.setdefault(role, []).append(path)
    for role, paths in by_role.items():
        records += file_records(role, paths)
    return records


def software_versions() -> dict[str, str]:
    """Versions of dra_report, Python and the libraries behind the numbers and the report."""
    versions = {"dra_report": __version__, "Python": platform.python_version()}
    for dist in (
        "numpy",
        "pandas",
        "pin",
        "coal",
        "example-robot-data",
        "pydantic",
        "PyYAML",
        "Jinja2",
        "matplotlib",
        "weasyprint",
        "pyarrow",
    ):
        try:
            versions[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            versions[dist] = "not installed"
    return versions
