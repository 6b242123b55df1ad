"""The common result of every importer: the streams read and an import report.

Every importer returns an :class:`ImportResult`: the robot stream and/or the human keypoints
(long format of ``human.csv``) and head quaternions, all in the robot base frame, with times in
seconds relative to :attr:`ImportResult.time_origin_s` on the source's clock, plus an
:class:`ImportReport` saying what was found (topics or columns, counts, rates, joints, persons,
time span) and what was dropped and why. :func:`dra_report.importers.scene.build_scene` turns
one or two results into a :class:`~dra_report.scene.Scene`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from dra_report.errors import InputError, Problem
from dra_report.scene import RobotStream

__all__ = [
    "CLOCK_AZURE_KINECT",
    "CLOCK_ROS",
    "CLOCK_RTDE",
    "MAX_JOINT_POSITION_RAD",
    "Dropped",
    "ImportReport",
    "ImportResult",
    "StreamSummary",
    "TopicSummary",
    "check_joint_units",
    "check_metres",
    "median_rate_hz",
    "resolve_time_origin",
]

#: ROS time (bag receive time or header stamps): seconds since the Unix epoch.
CLOCK_ROS = "ros"
#: UR controller time: seconds since the controller started.
CLOCK_RTDE = "rtde_controller"
#: Azure Kinect device time: seconds since the camera started streaming.
CLOCK_AZURE_KINECT = "azure_kinect_device"

#: Joint positions beyond this magnitude cannot be radians (10 turns; UR joints allow 2).
MAX_JOINT_POSITION_RAD = 2 * math.pi * 10
#: Median |x|, |y|, |z| above which positions are taken for millimetres (a cell is a few m).
MILLIMETRE_MEDIAN_LIMIT_M = 20.0


@dataclass(frozen=True)
class TopicSummary:
    """A topic (bag) or column group (CSV, JSON) found in a source.

    Attributes:
        name: topic name or column group.
        msgtype: message type (``sensor_msgs/msg/JointState``) or a description of the content.
        count: number of messages (rows, frames).
        rate_hz: mean message rate over the topic's span, Hz (None for fewer than 2 messages).
        used_for: what the import took from it (``robot``, ``human``, ``transform``) or empty.
    """

    name: str
    msgtype: str
    count: int
    rate_hz: float | None = None
    used_for: str = ""


@dataclass(frozen=True)
class StreamSummary:
    """A stream the import produced.

    Attributes:
        stream: ``robot``, ``human`` or ``head``.
        origin: topic or columns it was read from.
        n_samples: robot samples, or human/head frames (distinct times).
        rate_hz: median sample rate, Hz (None for fewer than 2 samples).
        t_start_s: first sample time relative to the time origin, s.
        t_end_s: last sample time relative to the time origin, s.
        time_source: where the times come from (``header stamps``, ``bag receive time``...).
        names: joint names (robot) or person ids (human, head).
        detail: anything else worth saying (velocities, keypoint count).
    """

    stream: str
    origin: str
    n_samples: int
    rate_hz: float | None
    t_start_s: float
    t_end_s: float
    time_source: str
    names: tuple[str, ...] = ()
    detail: str = ""


@dataclass(frozen=True)
class Dropped:
    """Data the import left out.

    Attributes:
        origin: topic or columns concerned.
        count: how many messages, markers, rows or values.
        what: what they are (``messages``, ``markers``, ``rows``).
        reason: why they were left out.
    """

    origin: str
    count: int
    what: str
    reason: str


@dataclass(frozen=True)
class ImportReport:
    """What an importer found in its source and what it dropped.

    Attributes:
        source: the file or folder read (as given).
        format: ``rosbag``, ``rtde`` or ``azure-kinect`` (with detail, e.g. ``ROS 2 sqlite3``).
        topics: topics or column groups found.
        streams: streams produced.
        dropped: data left out, with reasons.
        notes: other facts (transform used, time origin, clock).
    """

    source: str
    format: str
    topics: tuple[TopicSummary, ...] = ()
    streams: tuple[StreamSummary, ...] = ()
    dropped: tuple[Dropped, ...] = ()
    notes: tuple[str, ...] = ()

    def format_text(self) -> str:
        """The report as indented plain text (printed by ``dra-report import``)."""
        lines = [f"{self.source} ({self.format})"]
        if self.topics:
            lines.append("  found:")
            width = max(len(t.name) for t in self.topics)
            for t in self.topics:
                rate = f"{t.rate_hz:8.2f} Hz" if t.rate_hz is not None else " " * 11
                used = f"  -> {t.used_for}" if t.used_for else ""
                lines.append(f"    {t.name:<{width}}  {t.count:>8}  {rate}  {t.msgtype}{used}")
        for s in self.streams:
            rate = f"{s.rate_hz:.2f} Hz" if s.rate_hz is not None else "rate n/a"
            names = f"; {', '.join(s.names)}" if s.names else ""
            detail = f"; {s.detail}" if s.detail else ""
            lines.append(
                f"  {s.stream}: {s.n_samples} samples from {s.origin} at {rate}, "
                f"t {s.t_start_s:.3f} .. {s.t_end_s:.3f} s ({s.time_source}){names}{detail}"
            )
        for d in self.dropped:
            lines.append(f"  dropped: {d.count} {d.what} of {d.origin}: {d.reason}")
        for n in self.notes:
            lines.append(f"  note: {n}")
        if not self.dropped:
            lines.append("  dropped: nothing")
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class ImportResult:
    """Streams read from one source, in the robot base frame.

    Attributes:
        robot: the robot stream, or None when the source has none.
        human: long-format keypoints (``t, person, keypoint, x, y, z``; metres in the robot
            base frame), or None when the source has none.
        head: head quaternions (``t, person, qw, qx, qy, qz``; head frame to robot base), or
            None.
        frame: the robot base frame the positions are in.
        clock: the source clock (:data:`CLOCK_ROS`, :data:`CLOCK_RTDE`,
            :data:`CLOCK_AZURE_KINECT`).
        time_origin_s: the source-clock time that ``t = 0`` stands for, s (the streams' ``t``
            are source-clock times minus this).
        skeleton: the skeleton the keypoint names belong to.
        report: what was found and dropped.
    """

    robot: RobotStream | None
    human: pd.DataFrame | None
    head: pd.DataFrame | None
    frame: str
    clock: str
    time_origin_s: float
    report: ImportReport
    skeleton: str = "azure_kinect_32"


def median_rate_hz(t_s: np.ndarray) -> float | None:
    """Median sample rate of strictly increasing times, Hz (None for fewer than 2 samples)."""
    if len(t_s) < 2:
        return None
    dt = float(np.median(np.diff(t_s)))
    return 1.0 / dt if dt > 0 else None


def resolve_time_origin(time_origin: str | float, first_s: float) -> tuple[float, str]:
    """The source-clock time to subtract, and how it was chosen.

    Args:
        time_origin: ``first`` (subtract the first time), ``keep`` (subtract nothing) or a
            number of seconds to subtract.
        first_s: the first time in the source, s.

    Returns:
        (origin_s, description).

    Raises:
        ValueError: ``time_origin`` is none of these.
    """
    if time_origin == "first":
        return first_s, f"t = 0 at the first sample (source time {first_s!r} s)"
    if time_origin == "keep":
        return 0.0, "source times kept as they are"
    try:
        value = float(time_origin)
    except (TypeError, ValueError):
        raise ValueError(
            f"time origin must be 'first', 'keep' or a number of seconds; got {time_origin!r}"
        ) from None
    if not math.isfinite(value):
        raise ValueError(f"time origin must be finite; got {time_origin!r}")
    return value, f"t = source time - {value!r} s"


def check_joint_units(
    source: str, location: str, q_rad: np.ndarray, names: tuple[str, ...]
) -> None:
    """Raise when joint positions cannot be radians (|q| > :data:`MAX_JOINT_POSITION_RAD`).

    Raises:
        InputError: names the joint, the largest value and the limit.
    """
    if q_rad.size == 0:
        return
    peak = np.nanmax(np.abs(q_rad), axis=0)
    bad = [(n, float(p)) for n, p in zip(names, peak, strict=True) if p > MAX_JOINT_POSITION_RAD]
    if bad:
        raise InputError(
            source,
            [
                Problem(
                    location,
                    f"joint '{n}' reaches |q| = {p:.6g}: more than 2*pi*10 = "
                    f"{MAX_JOINT_POSITION_RAD:.4g}, so these are not radians (degrees? encoder "
                    "ticks?); joint positions must be radians",
                )
                for n, p in bad
            ],
        )


def check_metres(source: str, location: str, xyz_m: np.ndarray, *, native: str = "") -> None:
    """Raise when positions look like millimetres (median |x|, |y|, |z| above 20).

    Args:
        source: the file, named in the error.
        location: the topic or key, named in the error.
        xyz_m: (N, 3) positions that should be metres.
        native: what the source's unit should be (added to the message).

    Raises:
        InputError: the positions look like millimetres.
    """
    xyz_m = np.asarray(xyz_m).reshape(-1, 3)
    finite = xyz_m[np.isfinite(xyz_m).all(axis=1)]
    if len(finite) == 0:
        return
    median = float(np.median(np.abs(finite)))
    if median > MILLIMETRE_MEDIAN_LIMIT_M:
        hint = f" ({native})" if native else ""
        raise InputError(
            source,
            [
                Problem(
                    location,
                    f"median |x|, |y|, |z| is {median:.4g}: these look like millimetres; "
                    f"positions must be metres{hint}",
                )
            ],
        )
