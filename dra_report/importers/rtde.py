"""UR RTDE CSV logs (the RTDE Python client's recorder and ur_rtde's ``startFileRecording``).

Vector fields are expanded to ``name_0 .. name_5``. The recorder writes space-delimited files,
ur_rtde comma-delimited ones; the delimiter is detected from the header line. Used columns:

- ``timestamp``: seconds since the controller started;
- ``actual_q_0 .. actual_q_5``: joint positions (rad), in the arm's order base, shoulder,
  elbow, wrist 1, wrist 2, wrist 3, written under the URDF's joint names (the cell's, in model
  order, else the UR defaults :data:`UR_JOINT_NAMES`);
- ``actual_qd_0 .. actual_qd_5``: joint velocities (rad/s), when present.

Every other column is reported as found and not used. By default ``t = timestamp - first
timestamp``; ``time_origin="keep"`` keeps controller time and a number subtracts that many
seconds.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from dra_report.errors import InputError, Problem
from dra_report.importers import result
from dra_report.importers.checks import check_joint_units, check_time_forwards, first_per_time
from dra_report.importers.registry import ROBOT, Importer, ImportRequest
from dra_report.scene import RobotStream
from dra_report.scene.checks import to_float

__all__ = ["IMPORTER", "UR_JOINT_NAMES", "read_rtde"]

#: The joint names of the UR ROS drivers, in the arm's order (base ... wrist 3).
UR_JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
_N_JOINTS = 6
_Q_COLUMNS = tuple(f"actual_q_{i}" for i in range(_N_JOINTS))
_QD_COLUMNS = tuple(f"actual_qd_{i}" for i in range(_N_JOINTS))


def _detect_delimiter(header: str) -> str:
    return "," if "," in header else " "


def read_rtde(
    path: str | Path,
    *,
    joint_names: Sequence[str] | None = None,
    time_origin: str | float = "first",
    base_frame: str = "base",
) -> result.ImportResult:
    """Read a UR RTDE CSV log.

    Args:
        path: the CSV file.
        joint_names: the URDF's six joints in the arm's order (base ... wrist 3); default the UR
            names.
        time_origin: ``first``, ``keep`` or seconds of controller time to subtract.
        base_frame: the robot base frame (recorded in the result).

    Returns:
        The robot stream and the import report.

    Raises:
        InputError: missing file, no header, missing ``timestamp`` or ``actual_q_*`` columns,
            a truncated or non-numeric row, time going backwards, positions not in radians,
            or a cell whose robot does not have six joints.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, [Problem("", "RTDE log not found")])
    names = tuple(joint_names) if joint_names is not None else UR_JOINT_NAMES
    if len(names) != _N_JOINTS:
        raise InputError(
            path,
            [
                Problem(
                    "actual_q_0..5",
                    f"an RTDE log has 6 joint positions but the cell's robot has {len(names)} "
                    f"joints ({', '.join(names)}); is this the right cell?",
                )
            ],
        )
    header, delimiter, frame = _parse(path)
    values = _numbers(
        path, frame, [c for c in ("timestamp", *_Q_COLUMNS, *_QD_COLUMNS) if c in header]
    )
    return _build(path, header, delimiter, len(frame), values, names, time_origin, base_frame)


def _parse(path: Path) -> tuple[list[str], str, pd.DataFrame]:
    """Parse: the header, the delimiter and the rows as text.

    Raises:
        InputError: not text, no header, missing columns, no rows or a row with fewer fields.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(path, [Problem("", f"not a text file ({exc}); corrupted?")]) from None
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise InputError(path, [Problem("row 1", "empty file; expected a header line")])
    delimiter = _detect_delimiter(lines[0])
    header = [
        h.strip() for h in next(csv.reader([lines[0]], delimiter=delimiter, skipinitialspace=True))
    ]
    header = [h for h in header if h]
    missing = [c for c in ["timestamp", *_Q_COLUMNS] if c not in header]
    if missing:
        raise InputError(
            path,
            [
                Problem(
                    "header (row 1)",
                    f"missing column(s) {', '.join(missing)}; found: {', '.join(header[:40])}"
                    + (" ..." if len(header) > 40 else "")
                    + " (record the RTDE outputs timestamp and actual_q, optionally actual_qd)",
                )
            ],
        )
    body = lines[1:]
    while body and not body[-1].strip():
        body.pop()
    if not body:
        raise InputError(path, [Problem("", "no samples after the header")])
    try:
        frame = pd.read_csv(
            io.StringIO("\n".join(body)),
            sep="," if delimiter == "," else r"\s+",
            header=None,
            names=header,
            engine="c",
            dtype=str,
            keep_default_na=False,
            skip_blank_lines=False,
        )
    except pd.errors.ParserError as exc:
        raise InputError(path, [Problem("", f"cannot parse: {exc} (corrupted row?)")]) from None
    short = np.flatnonzero((frame.isna() | (frame == "")).to_numpy().any(axis=1))
    if len(short):
        i = int(short[0])
        n_fields = int((frame.iloc[i].notna() & (frame.iloc[i] != "")).sum())
        hint = (
            "the last row is incomplete: truncated file? remove that row"
            if i == len(frame) - 1
            else "corrupted row?"
        )
        raise InputError(
            path,
            [Problem(f"row {i + 2}", f"{n_fields} fields; the header has {len(header)} ({hint})")],
        )
    return header, delimiter, frame


def _numbers(path: Path, frame: pd.DataFrame, used: list[str]) -> dict[str, np.ndarray]:
    """Check: the used columns as finite numbers, ``timestamp`` never going backwards.

    Raises:
        InputError: names the first bad row of each column (at most ten problems).
    """
    problems: list[Problem] = []
    values: dict[str, np.ndarray] = {}
    for column in used:
        raw = frame[column]
        number = to_float(raw).to_numpy(dtype=np.float64)
        bad = np.flatnonzero(~np.isfinite(number))
        if len(bad):
            found = raw.iloc[bad[0]]
            what = "missing" if not isinstance(found, str) or not found else f"'{found}'"
            last = bad[0] == len(frame) - 1
            hint = " (the last row is incomplete: truncated file? remove that row)" if last else ""
            problems.append(
                Problem(
                    f"row {int(bad[0]) + 2}, column {column}",
                    f"{what} is not a number{hint}"
                    + (f"; {len(bad) - 1} more such rows" if len(bad) > 1 else ""),
                )
            )
        values[column] = number
    if problems:
        raise InputError(path, problems[:10])
    check_time_forwards(str(path), "timestamp", values["timestamp"])
    return values


def _build(
    path: Path,
    header: list[str],
    delimiter: str,
    n_rows: int,
    values: dict[str, np.ndarray],
    names: tuple[str, ...],
    time_origin: str | float,
    base_frame: str,
) -> result.ImportResult:
    """Build: the robot stream (repeated timestamps dropped) and the import report."""
    source = str(path)
    dropped: list[result.Dropped] = []
    t_raw = values["timestamp"]
    keep = first_per_time(t_raw, "timestamp", dropped, "rows")
    q = np.column_stack([values[c] for c in _Q_COLUMNS])[keep]
    check_joint_units(source, "columns actual_q_0..5", q, names)
    has_qd = all(c in values for c in _QD_COLUMNS)
    qd = np.column_stack([values[c] for c in _QD_COLUMNS])[keep] if has_qd else None
    origin_s, origin_note = result.resolve_time_origin(source, time_origin, float(t_raw[0]))
    t_s = t_raw[keep] - origin_s
    rate = result.median_rate_hz(t_s)
    topics = [
        result.TopicSummary("timestamp", "controller time (s)", n_rows, rate, "robot t"),
        result.TopicSummary("actual_q_0..5", "joint positions (rad)", n_rows, rate, "robot q"),
    ]
    if has_qd:
        topics.append(
            result.TopicSummary(
                "actual_qd_0..5", "joint velocities (rad/s)", n_rows, rate, "robot qd"
            )
        )
    groups: dict[str, int] = {}
    for c in header:
        if c not in values:
            stem = c.rsplit("_", 1)[0] if c.rsplit("_", 1)[-1].isdigit() else c
            groups[stem] = groups.get(stem, 0) + 1
    topics += [
        result.TopicSummary(f"{stem}_0..{n - 1}" if n > 1 else stem, "not used", n_rows, rate)
        for stem, n in groups.items()
    ]
    mapping = ", ".join(f"actual_q_{i} -> {n}" for i, n in enumerate(names))
    report = result.ImportReport(
        source=source,
        format=f"rtde: {'comma' if delimiter == ',' else 'space'}-delimited CSV",
        topics=tuple(topics),
        streams=(
            result.StreamSummary(
                "robot",
                "actual_q_0..5",
                len(t_s),
                rate,
                float(t_s[0]),
                float(t_s[-1]),
                "timestamp column",
                names,
                "velocities: " + ("actual_qd_0..5" if has_qd else "none"),
            ),
        ),
        dropped=tuple(dropped),
        notes=(f"clock: UR controller time; {origin_note}", f"joints: {mapping}"),
    )
    return result.ImportResult(
        base_frame, result.CLOCK_RTDE, origin_s, report, robot=RobotStream(t_s, names, q, qd)
    )


# --------------------------------------------------------------------------- registry entry


def _read(paths: Sequence[Path], request: ImportRequest) -> result.ImportResult:
    return read_rtde(
        paths[0],
        joint_names=request.joint_names,
        time_origin=request.time_origin,
        base_frame=request.base_frame,
    )


def _recognise(path: Path) -> bool:
    """An RTDE log: a text file whose header names ``timestamp`` and ``actual_q_0``."""
    if not path.is_file():
        return False
    try:
        with path.open(encoding="utf-8", errors="replace") as handle:
            first = handle.readline(100_000)
    except OSError:
        return False
    fields = first.replace(",", " ").split()
    return "timestamp" in fields and "actual_q_0" in fields


IMPORTER = Importer(
    name="rtde",
    summary="UR RTDE CSV log (RTDE client recorder or ur_rtde)",
    produces=frozenset({ROBOT}),
    files="RTDE .csv log",
    read=_read,
    recognise=_recognise,
)
