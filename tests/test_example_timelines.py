"""The six example timelines, column by column, against the values recorded before a change.

``tests/data/example_timelines.parquet`` holds every example scene's timeline (a ``scene``
column first). A change must leave every recorded column equal: text, category and boolean
columns exactly, numbers to ``ATOL`` (the project's "equal to 1e-9", docs/architecture.md).
An issue that changes a number on purpose writes the file again in the same commit
(``python -m tests.test_example_timelines``), so the change is visible in review. New
columns do not disturb the old ones.

Why values and not hashes of ``timeline.csv``: the numbers are bit for bit the same on a
machine of the same kind, but not across processors. The robot's capsule fit (computed once
per URDF, then cached) uses LAPACK, whose OpenBLAS kernels are chosen per processor; on an
AMD machine the fit differed in the last bits from the Intel machine the hashes were
recorded on (with ``OPENBLAS_CORETYPE=SkylakeX`` the AMD machine gave the recorded hashes
back, bit for bit), so the distances differed by up to 4.4e-16 m.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.conftest import EXAMPLE_SCENES, REPO

GOLDEN = REPO / "tests" / "data" / "example_timelines.parquet"
#: Largest difference of a number from its recorded value (absolute; plus 1e-12 relative).
ATOL = 1e-9
RTOL = 1e-12


def current() -> dict[str, pd.DataFrame]:
    """Each example scene's timeline, assessed now."""
    from dra_report.assessment import assess
    from dra_report.cell import load_cell
    from dra_report.scene import load_scene

    cell = load_cell(REPO / "examples" / "ur10_cell.yaml")
    names = sorted(p.name for p in EXAMPLE_SCENES.iterdir() if (p / "scene.yaml").is_file())
    return {name: assess(cell, load_scene(EXAMPLE_SCENES / name)).timeline for name in names}


def recorded() -> dict[str, pd.DataFrame]:
    table = pd.read_parquet(GOLDEN)
    return {
        str(name): rows.drop(columns="scene").reset_index(drop=True)
        for name, rows in table.groupby("scene", sort=True, observed=True)
    }


def column_changes(now: pd.DataFrame, before: pd.DataFrame) -> list[str]:
    """The recorded columns that are missing or differ, each with what differs."""
    changes = []
    for name in before.columns:
        if name not in now.columns:
            changes.append(f"{name}: missing")
            continue
        old, new = before[name], now[name]
        if pd.api.types.is_float_dtype(old.dtype):
            a = old.to_numpy(dtype=np.float64)
            b = pd.to_numeric(new, errors="coerce").to_numpy(dtype=np.float64)
            close = np.isclose(b, a, rtol=RTOL, atol=ATOL, equal_nan=True)
            if not close.all():
                i = int(np.flatnonzero(~close)[0])
                changes.append(f"{name}: row {i} {b[i]!r}, recorded {a[i]!r}")
        else:
            a_text = old.astype(object).where(old.notna(), None).to_numpy()
            b_text = new.astype(object).where(new.notna(), None).to_numpy()
            differ = [i for i, (x, y) in enumerate(zip(a_text, b_text, strict=True)) if x != y]
            if differ:
                i = differ[0]
                changes.append(f"{name}: row {i} {b_text[i]!r}, recorded {a_text[i]!r}")
    return changes


@pytest.fixture(scope="module")
def now() -> dict[str, pd.DataFrame]:
    return current()


@pytest.fixture(scope="module")
def before() -> dict[str, pd.DataFrame]:
    return recorded()


def test_every_example_scene_is_recorded(now, before):
    assert sorted(now) == sorted(before)


@pytest.mark.parametrize("scene", sorted(p.name for p in EXAMPLE_SCENES.iterdir()))
def test_recorded_columns_are_unchanged(now, before, scene):
    assert len(now[scene]) == len(before[scene])
    changes = column_changes(now[scene], before[scene])
    assert not changes, f"{scene}: columns changed or missing: {changes}"


def test_a_change_beyond_the_tolerance_is_found(before):
    scene = sorted(before)[0]
    changed = before[scene].copy()
    changed.loc[7, "distance_m"] += 2 * ATOL
    changed.loc[3, "closest_link"] = (
        "base_link" if changed.loc[3, "closest_link"] != "base_link" else "shoulder_link"
    )
    found = column_changes(changed, before[scene])
    assert [c.split(":")[0] for c in found] == ["distance_m", "closest_link"]
    assert column_changes(before[scene].drop(columns="r_total"), before[scene]) == [
        "r_total: missing"
    ]


def write_golden(path: Path = GOLDEN) -> Path:
    """Record every example scene's timeline as it is assessed now."""
    frames = [t.assign(scene=name)[["scene", *t.columns]] for name, t in current().items()]
    table = pd.concat(frames, ignore_index=True)
    floats = [c for c in table.columns if pd.api.types.is_float_dtype(table[c].dtype)]
    table.to_parquet(
        path,
        index=False,
        compression="zstd",
        compression_level=19,
        use_byte_stream_split=floats,
        use_dictionary=[c for c in table.columns if c not in floats],
    )
    return path


if __name__ == "__main__":
    print(write_golden())
