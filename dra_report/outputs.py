"""Writing assessment results: timelines and exceedances as CSV and Parquet.

I/O only: everything written here was computed by :mod:`dra_report.assessment`. An existing
output folder is never overwritten unless the caller says so.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from dra_report.errors import InputError, Problem

if TYPE_CHECKING:
    from dra_report.assessment import Assessment


def prepare_output_dir(path: Path, *, force: bool) -> Path:
    """Create ``path`` for new outputs; refuse an existing non-empty folder unless ``force``.

    With ``force`` the folder's previous content is removed first, so that no stale file of an
    earlier run is mistaken for a result of this one.

    Raises:
        InputError: the folder exists and is not empty, or is a file.
    """
    if path.exists() and not path.is_dir():
        raise InputError(path, [Problem("--out", "exists and is not a folder")])
    if path.is_dir() and any(path.iterdir()):
        if not force:
            raise InputError(
                path,
                [
                    Problem(
                        "--out",
                        "folder exists and is not empty; choose another folder or "
                        "pass --force to replace its content",
                    )
                ],
            )
        shutil.rmtree(path)
    path.mkdir(parents=True, exist_ok=True)
    return path


def write_table(table: pd.DataFrame, stem: Path) -> list[Path]:
    """Write ``table`` as ``<stem>.csv`` and ``<stem>.parquet``; returns both paths."""
    return _write_table(table, stem)


def _write_table(table: pd.DataFrame, stem: Path) -> list[Path]:
    csv, parquet = stem.with_suffix(".csv"), stem.with_suffix(".parquet")
    table.to_csv(csv, index=False, lineterminator="\n")
    table.to_parquet(parquet, index=False)
    return [csv, parquet]


#: The per-region evidence of a scene (docs/formats.md section 6, ``regions``).
REGIONS_FILE = "regions.parquet"


def write_assessment(assessment: Assessment, folder: Path) -> list[Path]:
    """Write one scene's tables into ``folder``.

    The timeline, the exceedances, the summary and (several persons) the per-person
    timeline as CSV and Parquet; the per-region evidence (:attr:`Assessment.regions
    <dra_report.assessment.Assessment.regions>`) as :data:`REGIONS_FILE` (Parquet only: one
    row per frame, person and body region).

    Returns:
        The files written.
    """
    folder.mkdir(parents=True, exist_ok=True)
    written = _write_table(assessment.timeline, folder / "timeline")
    written += _write_table(assessment.exceedances, folder / "exceedances")
    written += _write_table(assessment.summary(), folder / "summary")
    if assessment.per_person is not None:
        written += _write_table(assessment.per_person, folder / "timeline_per_person")
    if assessment.has_regions:  # one row per (frame, person, region): Parquet only
        regions = folder / REGIONS_FILE
        assessment.regions.to_parquet(regions, index=False)
        written.append(regions)
    return written


def scene_output_names(names: list[str]) -> list[str]:
    """Folder name per scene: the scene's name, made unique with a suffix where repeated."""
    seen: dict[str, int] = {}
    out = []
    for name in names:
        safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in name) or "scene"
        seen[safe] = seen.get(safe, 0) + 1
        out.append(safe if seen[safe] == 1 else f"{safe}_{seen[safe]}")
    return out
