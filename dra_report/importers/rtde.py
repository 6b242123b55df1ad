"""UR RTDE CSV logs (the RTDE Python client's recorder and ur_rtde's ``startFileRecording``).

Vector fields are expanded to ``name_0 .. name_5``. The recorder writes space-delimited files,
ur_rtde comma-delimited ones; the delimiter is detected from the header line. Used columns:

- ``timestamp``: seconds since the controller started;
- ``actual_q_0 .. actual_q_5``: joint positions (rad), in the arm's order base, shoulder,
  elbow, wrist 1, wrist 2, wrist 3, written under the URDF's joint names (the cell's, in model
  order, else the UR defaults :data:`~dra_report.importers.rosbag.UR_JOINT_NAMES`);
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
from dra_report.importers.result import (
    CLOCK_RTDE,
    Dropped,
    ImportReport,
    ImportResult,
    StreamSummary,
    TopicSummary,
    check_joint_units,
    median_rate_hz,
    resolve_time_origin,
)
from dra_report.importers.rosbag import UR_JOINT_NAMES
from dra_report.scene import RobotStream

__all__ = ["read_rtde"]

_N_JOINTS = 6


def _detect_delimiter(header: str) -> str:
    return "," if "," in header else " "


def read_rtde(
    path: str | Path,
    *,
    joint_names: Sequence[str] | None = None,
    time_origin: str | float = "first",
    base_frame: str = "base",
) -> ImportResult:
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
    source = str(path)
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
    q_cols = [f"actual_q_{i}" for i in range(_N_JOINTS)]
    qd_cols = [f"actual_qd_{i}" for i in range(_N_JOINTS)]
    missing = [c for c in ["timestamp", *q_cols] if c not in header]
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
        last = i == len(frame) - 1
        hint = (
            "the last row is incomplete: truncated file? remove that row"
            if last
            else "corrupted row?"
        )
        raise InputError(
            path,
            [Problem(f"row {i + 2}", f"{n_fields} fields; the header has {len(header)} ({hint})")],
        )
    used = ["timestamp", *q_cols, *(c for c in qd_cols if c in header)]
    problems: list[Problem] = []
    values: dict[str, np.ndarray] = {}
    for column in used:
        raw = frame[column]
        number = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=np.float64)
        bad = np.flatnonzero(~np.isfinite(number))
        if len(bad):
            row = int(bad[0]) + 2
            found = raw.iloc[bad[0]]
            last = bad[0] == len(frame) - 1
            what = "missing" if not isinstance(found, str) or not found else f"'{found}'"
            hint = " (the last row is incomplete: truncated file? remove that row)" if last else ""
            problems.append(
                Problem(
                    f"row {row}, column {column}",
                    f"{what} is not a number{hint}"
                    + (f"; {len(bad) - 1} more such rows" if len(bad) > 1 else ""),
                )
            )
        values[column] = number
    if problems:
        raise InputError(path, problems[:10])
    t_raw = values["timestamp"]
    dt = np.diff(t_raw)
    back = np.flatnonzero(dt < 0)
    if len(back):
        i = int(back[0])
        raise InputError(
            path,
            [
                Problem(
                    f"row {i + 3}, column timestamp",
                    f"timestamp {t_raw[i + 1]!r} goes backwards (row {i + 2} has {t_raw[i]!r}); "
                    "two recordings concatenated? split the file",
                )
            ],
        )
    dropped: list[Dropped] = []
    keep = np.ones(len(t_raw), dtype=bool)
    keep[1:] = dt > 0
    if not keep.all():
        dropped.append(
            Dropped(
                "timestamp",
                int((~keep).sum()),
                "rows",
                "same timestamp as the previous row (the first one is kept)",
            )
        )
    q = np.column_stack([values[c] for c in q_cols])[keep]
    check_joint_units(source, "columns actual_q_0..5", q, names)
    has_qd = all(c in header for c in qd_cols)
    qd = np.column_stack([values[c] for c in qd_cols])[keep] if has_qd else None
    try:
        origin_s, origin_note = resolve_time_origin(time_origin, float(t_raw[0]))
    except ValueError as exc:
        raise InputError(path, [Problem("--time-origin", str(exc))]) from None
    t_s = t_raw[keep] - origin_s
    robot = RobotStream(t_s, names, q, qd)
    unused = [c for c in header if c not in used]
    groups: dict[str, int] = {}
    for c in unused:
        stem = c.rsplit("_", 1)[0] if c.rsplit("_", 1)[-1].isdigit() else c
        groups[stem] = groups.get(stem, 0) + 1
    rate = median_rate_hz(t_s)
    topics = [
        TopicSummary("timestamp", "controller time (s)", len(frame), rate, "robot t"),
        TopicSummary("actual_q_0..5", "joint positions (rad)", len(frame), rate, "robot q"),
    ]
    if has_qd:
        topics.append(
            TopicSummary("actual_qd_0..5", "joint velocities (rad/s)", len(frame), rate, "robot qd")
        )
    topics += [
        TopicSummary(f"{stem}_0..{n - 1}" if n > 1 else stem, "not used", len(frame), rate)
        for stem, n in groups.items()
    ]
    mapping = ", ".join(f"actual_q_{i} -> {n}" for i, n in enumerate(names))
    report = ImportReport(
        source=source,
        format=f"rtde: {'comma' if delimiter == ',' else 'space'}-delimited CSV",
        topics=tuple(topics),
        streams=(
            StreamSummary(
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
    return ImportResult(
        robot=robot,
        human=None,
        head=None,
        frame=base_frame,
        clock=CLOCK_RTDE,
        time_origin_s=origin_s,
        report=report,
    )
