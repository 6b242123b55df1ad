"""Two versions of a table or a record compared value by value: equality across machines.

The same inputs on the same machine give the same bytes; on another processor or with other
numerical libraries the numbers may differ in their last bits (docs/architecture.md,
"Numbers across machines"). :func:`compare_tables` says whether two tables are equal in the
project's sense: the same columns and rows, text, category and boolean values exactly, numbers
to :data:`ATOL` absolute plus :data:`RTOL` relative (NaN equal to NaN, infinities equal only
to themselves). ``dra-report verify`` uses it when a rerun table's bytes differ from the
recorded file's, and the example-timeline test uses it against its recorded values.
:func:`value_changes` applies the same rule to JSON records (derived parameters, evidence,
key figures).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = [
    "ATOL",
    "RTOL",
    "TableComparison",
    "compare_tables",
    "read_table_file",
    "value_changes",
]

#: Largest absolute difference of a number from its recorded value.
ATOL = 1e-9
#: Relative part of the tolerance (for large values).
RTOL = 1e-12


@dataclass(frozen=True)
class TableComparison:
    """The outcome of :func:`compare_tables`.

    Attributes:
        changes: what differs, one sentence per column (with its first differing row), or the
            row count; empty when the tables are equal.
        max_deviation: the largest absolute difference between finite numbers of the two
            tables (0 when they are bit for bit equal).
    """

    changes: tuple[str, ...]
    max_deviation: float

    @property
    def equal(self) -> bool:
        """Whether the tables are equal to the tolerance."""
        return not self.changes


def _is_number(series: pd.Series) -> bool:
    return pd.api.types.is_float_dtype(series.dtype) or (
        pd.api.types.is_integer_dtype(series.dtype) and not pd.api.types.is_bool_dtype(series)
    )


def _values(series: pd.Series) -> np.ndarray:
    """Plain Python values, missing ones as None (so that NaN, None and NA compare equal)."""
    return series.astype(object).where(series.notna(), None).to_numpy()


def compare_tables(
    now: pd.DataFrame, recorded: pd.DataFrame, *, new_columns: bool = False
) -> TableComparison:
    """Compare a table with its recorded version, column by column.

    Args:
        now: the table as computed now.
        recorded: the recorded table.
        new_columns: accept columns of ``now`` that ``recorded`` lacks (the example
            timelines gain columns when an issue adds them); otherwise they are changes.

    Returns:
        The changes and the largest deviation of a number.
    """
    changes: list[str] = []
    deviation = 0.0
    if len(now) != len(recorded):
        return TableComparison((f"{len(now)} rows, recorded {len(recorded)}",), deviation)
    if not new_columns:
        changes += [f"{c}: not in the recorded table" for c in now.columns if c not in recorded]
    for name in recorded.columns:
        if name not in now.columns:
            changes.append(f"{name}: missing")
            continue
        old, new = recorded[name], now[name]
        if _is_number(old) and _is_number(new):
            a = old.to_numpy(dtype=np.float64, na_value=np.nan)
            b = new.to_numpy(dtype=np.float64, na_value=np.nan)
            close = np.isclose(b, a, rtol=RTOL, atol=ATOL, equal_nan=True)
            both = np.isfinite(a) & np.isfinite(b)
            if both.any():
                deviation = max(deviation, float(np.max(np.abs(a[both] - b[both]))))
            if not close.all():
                i = int(np.flatnonzero(~close)[0])
                changes.append(f"{name}: row {i} is {b[i]!r}, recorded {a[i]!r}")
            continue
        a_values, b_values = _values(old), _values(new)
        differ = np.flatnonzero(a_values != b_values)
        if differ.size:
            i = int(differ[0])
            changes.append(f"{name}: row {i} is {b_values[i]!r}, recorded {a_values[i]!r}")
    return TableComparison(tuple(changes), deviation)


def read_table_file(path: Path) -> pd.DataFrame:
    """A table file the project writes, ``.csv`` or ``.parquet``, read with pandas' defaults.

    Raises:
        ValueError: another suffix, or a file that is not a readable table.
    """
    if path.suffix == ".parquet":
        return pd.read_parquet(path)
    if path.suffix == ".csv":
        return pd.read_csv(path, keep_default_na=True)
    raise ValueError(f"{path.name}: not a table file (.csv or .parquet)")


def value_changes(now: object, recorded: object, where: str = "") -> list[str]:
    """Where two JSON records differ, numbers compared to the tolerance.

    Mappings are compared key by key, lists item by item, numbers to :data:`ATOL` and
    :data:`RTOL`, anything else exactly.

    Args:
        now: the record as computed now.
        recorded: the recorded one.
        where: the dotted path of the records (for the sentences).

    Returns:
        The dotted paths that differ (``where`` itself when the records are of other kinds).
    """
    if isinstance(now, dict) and isinstance(recorded, dict):
        changes = []
        for key in sorted(set(now) | set(recorded), key=str):
            here = f"{where}.{key}" if where else str(key)
            if key not in now or key not in recorded:
                changes.append(here)
            else:
                changes += value_changes(now[key], recorded[key], here)
        return changes
    if isinstance(now, list) and isinstance(recorded, list):
        if len(now) != len(recorded):
            return [where]
        return [
            c
            for i, (a, b) in enumerate(zip(now, recorded, strict=True))
            for c in value_changes(a, b, f"{where}[{i}]")
        ]
    numbers = (int, float)
    if (
        isinstance(now, numbers)
        and isinstance(recorded, numbers)
        and not isinstance(now, bool)
        and not isinstance(recorded, bool)
    ):
        equal = np.isclose(float(now), float(recorded), rtol=RTOL, atol=ATOL, equal_nan=True)
        return [] if bool(equal) else [where]
    return [] if now == recorded else [where]
