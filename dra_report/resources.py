"""Where dra_report's own data and the robot descriptions are found.

Paths here are computed, never written into files: an installed wheel keeps the top-level
``templates/``, ``hazard_catalog/``, ``examples/`` and ``docs/`` under ``dra_report/_data/``; a
source checkout (editable install, tests) uses the folders at the top of the repository.
"""

from __future__ import annotations

import importlib.metadata
from functools import cache
from pathlib import Path

from dra_report.errors import InputError, Problem

PACKAGE_DIR = Path(__file__).resolve().parent


def data_dir(name: str) -> Path:
    """Folder of shipped data (``templates``, ``hazard_catalog``, ``examples``, ``docs``).

    The installed copy is used when there is one, else the folder of the source checkout.
    """
    for candidate in (PACKAGE_DIR / "_data" / name, PACKAGE_DIR.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"dra_report data folder '{name}' is missing from the installation")


def doc_file(name: str) -> Path:
    """A document of ``docs/`` (``method.md``, ``formats.md``, ``architecture.md``).

    Raises:
        FileNotFoundError: no such document in the installation.
    """
    path = data_dir("docs") / name
    if not path.is_file():
        raise FileNotFoundError(f"dra_report document '{name}' is missing from the installation")
    return path


def example_cell() -> Path:
    """The shipped example cell file (UR10 of example-robot-data)."""
    return data_dir("examples") / "ur10_cell.yaml"


def example_register() -> Path:
    """The shipped example risk register of the example cell (docs/formats.md section 4)."""
    return data_dir("examples") / "ur10_risk_register.yaml"


def example_scenes() -> list[Path]:
    """The shipped example scene folders, sorted by name."""
    root = data_dir("examples") / "scenes"
    if not root.is_dir():
        return []
    return sorted(p for p in root.iterdir() if (p / "scene.yaml").is_file())


def skeletons_dir() -> Path:
    """Folder of the skeleton definitions shipped with the package."""
    return PACKAGE_DIR / "skeletons"


@cache
def package_dirs() -> tuple[Path, ...]:
    """Folders that hold ROS-style packages, for resolving ``package://NAME/...`` URIs.

    The ``example-robot-data`` wheel ships its robots under ``cmeel.prefix/share``.
    """
    dirs: list[Path] = []
    try:
        dist = importlib.metadata.distribution("example-robot-data")
        share = Path(str(dist.locate_file("cmeel.prefix/share")))
        if share.is_dir():
            dirs.append(share)
    except importlib.metadata.PackageNotFoundError:
        pass
    return tuple(dirs)


def _nearest_files(folder: Path, missing: str, limit: int = 3) -> list[str]:
    """Files of ``folder`` named like ``missing`` (same suffix, closest paths), relative to it."""
    import difflib

    suffix = Path(missing).suffix
    found = sorted(str(p.relative_to(folder)) for p in folder.rglob(f"*{suffix}") if p.is_file())
    return difflib.get_close_matches(missing, found, n=limit, cutoff=0.3)


def _package_problem(uri: str) -> str:
    """Why a ``package://`` URI is not found: the package missing, or its file."""
    rest = uri[len("package://") :]
    pkg, _, inner = rest.partition("/")
    dirs = package_dirs()
    installed = [d / pkg for d in dirs if (d / pkg).is_dir()]
    if installed:
        near = _nearest_files(installed[0], inner) if inner else []
        hint = f" (did you mean '{near[0]}'?)" if near else ""
        return (
            f"file '{uri}' not found: the package '{pkg}' is installed "
            f"({', '.join(str(d) for d in installed)}) but holds no file '{inner}'{hint}; "
            "correct the path inside the package or give a path relative to the cell file"
        )
    where = ", ".join(str(d) for d in dirs) or "no package folders found"
    return (
        f"file '{uri}' not found: no package '{pkg}' in the ROS package folders ({where}); "
        f"install the package '{pkg}' or give a path relative to the cell file"
    )


def resolve_uri(uri: str, base_dir: Path, *, source: str | Path | None, location: str) -> Path:
    """Resolve a ``package://`` URI or a path relative to ``base_dir`` to an existing file.

    Raises:
        InputError: the file does not exist. The message names the path as written and the
            file looked at (absolute); for a ``package://`` URI whether the package is missing
            or only the file in it (with the package's nearest file names).
    """
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        for path in (d / rest for d in package_dirs()):
            if path.is_file():
                return path
        raise InputError(source, [Problem(location, _package_problem(uri))])
    path = Path(uri).expanduser()
    relative = not path.is_absolute()
    if relative:
        path = base_dir / path
    if not path.is_file():
        text = f"file not found: '{uri}', looked at {path.absolute()}"
        if relative:
            folder = base_dir.absolute()
            text += f" (the path is relative to the folder of the file that names it, {folder})"
        raise InputError(source, [Problem(location, text)])
    return path.resolve()
