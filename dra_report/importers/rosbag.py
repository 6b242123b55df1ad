"""ROS bags: ROS 1 ``.bag``, ROS 2 bag folders (sqlite3 or MCAP) and bare ``.mcap``/``.db3`` files.

Read with the pure-Python ``rosbags`` package (no ROS install). Bags without embedded message
definitions (ROS 2 sqlite3 bags before Iron) are decoded with a default typestore
(``ros_distro``, Humble unless told otherwise).

Robot:
    ``sensor_msgs/msg/JointState`` on ``joint_topic`` (default ``/joint_states``). Joints are
    matched by ``name``, never by position in the arrays (the UR driver publishes them
    alphabetically, ``elbow_joint`` first). Time is the header stamp; when any stamp of the
    stream is zero the bag (receive) time is used for the whole stream, and the report says
    which. Velocities are kept when every message has one per joint.

People:
    ``visualization_msgs/msg/MarkerArray`` on ``skeleton_topic`` (default
    ``/body_tracking_data``) in the Azure Kinect ROS driver convention: one marker per joint,
    ``id = body_id * 100 + joint_index`` (joint index in the Azure Kinect Body Tracking order,
    :data:`AZURE_KINECT_JOINTS`), position in metres in the marker's ``header.frame_id`` (the
    depth camera frame), marker stamp as time (bag time when stamps are zero). DELETE and
    DELETEALL markers carry no position and are dropped. Positions are mapped into the robot
    base frame with ``transform`` when given, else with the chain of ``/tf_static`` transforms
    from the marker frame to ``base_frame``.

Times:
    Both streams of one bag share the bag's clock (ROS time, seconds since the Unix epoch):
    ``t = 0`` is the first sample of either stream unless ``time_origin`` says otherwise.

Speed:
    Messages are not deserialized one by one: :mod:`dra_report.importers._cdr` reads every
    field of all messages that share a layout as numpy columns.
"""

from __future__ import annotations

import math
import sqlite3
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from dra_report.errors import InputError, Problem, unknown_name_message
from dra_report.importers import _cdr
from dra_report.importers.result import (
    CLOCK_ROS,
    Dropped,
    ImportReport,
    ImportResult,
    StreamSummary,
    TopicSummary,
    check_joint_units,
    check_metres,
    median_rate_hz,
    resolve_time_origin,
)
from dra_report.importers.transform import RigidTransform, compose_chain
from dra_report.scene import RobotStream
from dra_report.skeletons import load_skeleton

__all__ = [
    "AZURE_KINECT_JOINTS",
    "DEFAULT_JOINT_TOPIC",
    "DEFAULT_SKELETON_TOPIC",
    "DEFAULT_TF_TOPIC",
    "ROS_DISTROS",
    "UR_JOINT_NAMES",
    "read_rosbag",
]

DEFAULT_JOINT_TOPIC = "/joint_states"
DEFAULT_SKELETON_TOPIC = "/body_tracking_data"
DEFAULT_TF_TOPIC = "/tf_static"
#: The joint names of the UR ROS drivers, in the arm's order (base ... wrist 3).
UR_JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
#: Azure Kinect Body Tracking joints, in joint-index order (the marker id's last two digits).
AZURE_KINECT_JOINTS: tuple[str, ...] = load_skeleton("azure_kinect_32").keypoints
#: ROS distributions whose message definitions can decode bags without embedded ones.
ROS_DISTROS: tuple[str, ...] = ("foxy", "galactic", "humble", "iron", "jazzy", "kilted")

_JOINT_STATE = "sensor_msgs/msg/JointState"
_MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
_TF_MESSAGE = "tf2_msgs/msg/TFMessage"
_ACTION_NAMES = {0: "ADD/MODIFY", 2: "DELETE", 3: "DELETEALL"}
_HEAD_INDEX = AZURE_KINECT_JOINTS.index("HEAD")


@dataclass
class _Raw:
    """The serialized messages of one topic, in bag order."""

    topic: str
    msgtype: str
    bag_time_ns: list[int]
    data: list[bytes]


def _format_kind(paths: Sequence[Path]) -> str:
    first = paths[0]
    if first.suffix == ".bag":
        return "ROS 1 bag" + (f", {len(paths)} files" if len(paths) > 1 else "")
    if first.is_dir():
        storage = "MCAP" if any(first.glob("*.mcap")) else "sqlite3"
        return f"ROS 2 bag folder, {storage}"
    return "MCAP file" if first.suffix == ".mcap" else "ROS 2 sqlite3 file"


def _read_errors() -> tuple[type[BaseException], ...]:
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error
    from rosbags.serde import SerdeError

    # Truncated or corrupted files surface from rosbags as its own errors or as whatever the
    # byte parsing hits first (struct, zstd/lz4, sqlite3, index errors).
    return (
        AnyReaderError,
        Reader1Error,
        Reader2Error,
        SerdeError,
        sqlite3.Error,
        struct.error,
        EOFError,
        IndexError,
        KeyError,
        ValueError,
        AssertionError,
        UnicodeDecodeError,
    )


def _corrupt(source: str, location: str, exc: BaseException) -> InputError:
    detail = str(exc) or type(exc).__name__
    return InputError(
        source,
        [
            Problem(
                location,
                f"cannot read the bag: {detail} (truncated or corrupted file? a bag whose "
                "recording was interrupted may need 'ros2 bag reindex' or 'rosbag reindex')",
            )
        ],
    )


def _typestore(ros_distro: str) -> Any:
    from rosbags.typesys import Stores, get_typestore

    if ros_distro not in ROS_DISTROS:
        raise InputError(
            None,
            [
                Problem(
                    "--ros-distro",
                    unknown_name_message("ROS distribution", ros_distro, ROS_DISTROS),
                )
            ],
        )
    return get_typestore(Stores[f"ROS2_{ros_distro.upper()}"])


def _topic_problem(
    topic: str, option: str, wanted: str, topics: dict[str, Any], hint: str = ""
) -> Problem:
    listing = ", ".join(f"{name} ({info.msgtype})" for name, info in sorted(topics.items()))
    same = [name for name, info in sorted(topics.items()) if info.msgtype == wanted]
    suggestion = f"; {wanted} topics: {', '.join(same)} (choose one with {option})" if same else ""
    return Problem(
        f"topic {topic}",
        f"not in the bag{suggestion}; topics in the bag: {listing or 'none'}{hint}",
    )


def read_rosbag(
    paths: str | Path | Sequence[str | Path],
    *,
    robot: bool = True,
    people: bool = True,
    joint_topic: str = DEFAULT_JOINT_TOPIC,
    skeleton_topic: str = DEFAULT_SKELETON_TOPIC,
    tf_topic: str = DEFAULT_TF_TOPIC,
    joint_names: Sequence[str] | None = None,
    urdf_name: str = "",
    base_frame: str = "base",
    transform: RigidTransform | None = None,
    time_origin: str | float = "first",
    head_orientation: bool = False,
    ros_distro: str = "humble",
) -> ImportResult:
    """Read a robot stream and/or people from a ROS bag.

    Args:
        paths: a ROS 2 bag folder, a ``.mcap`` or ``.db3`` file, or one or more ROS 1
            ``.bag`` files (split bags).
        robot: read the joint states.
        people: read the skeleton markers.
        joint_topic: the ``sensor_msgs/msg/JointState`` topic.
        skeleton_topic: the ``visualization_msgs/msg/MarkerArray`` topic.
        tf_topic: the ``tf2_msgs/msg/TFMessage`` topic with the static transforms.
        joint_names: the URDF's joints, in model order (from the cell); None takes the bag's
            (the UR arm order when they are the UR names).
        urdf_name: the URDF file name, named in errors.
        base_frame: the robot base frame the people are mapped to (the cell's
            ``robot.base_frame``).
        transform: marker frame to ``base_frame``; overrides ``/tf_static``.
        time_origin: ``first`` (t = 0 at the first sample of either stream), ``keep`` (ROS
            time in seconds since the epoch) or seconds of ROS time to subtract.
        head_orientation: also return the HEAD marker orientations as head quaternions (see
            :func:`dra_report.importers.azure_kinect.read_azure_kinect` on the axis question).
        ros_distro: message definitions for bags that do not embed theirs.

    Returns:
        The streams in the robot base frame and the import report.

    Raises:
        InputError: the bag is missing, truncated or corrupted; a topic is missing or of
            another type (lists the topics that exist); joint names do not match the URDF;
            positions look like millimetres or joint positions are not radians; no transform
            from the marker frame to ``base_frame``.
    """
    from rosbags.highlevel import AnyReader

    path_list = [Path(p) for p in ([paths] if isinstance(paths, str | Path) else paths)]
    if not path_list:
        raise InputError(None, [Problem("", "no bag given")])
    source = ", ".join(str(p) for p in path_list)
    for p in path_list:
        if not p.exists():
            raise InputError(p, [Problem("", "bag not found")])
        if p.is_file() and p.suffix not in (".bag", ".mcap", ".db3"):
            raise InputError(
                p,
                [
                    Problem(
                        "",
                        f"unknown bag file type '{p.suffix}'; expected .bag (ROS 1), .mcap, "
                        ".db3 or a ROS 2 bag folder",
                    )
                ],
            )
    if not robot and not people:
        raise InputError(source, [Problem("", "nothing to read: neither robot nor people")])
    errors = _read_errors()
    typestore = _typestore(ros_distro)
    kind = _format_kind(path_list)
    wanted: dict[str, str] = {}
    if robot:
        wanted[joint_topic] = _JOINT_STATE
    if people:
        wanted[skeleton_topic] = _MARKER_ARRAY
        wanted.setdefault(tf_topic, _TF_MESSAGE)
    try:
        with AnyReader(path_list, default_typestore=typestore) as reader:
            topics = reader.topics
            problems = []
            for topic, msgtype in wanted.items():
                option = {_JOINT_STATE: "--joint-topic", _MARKER_ARRAY: "--skeleton-topic"}
                if topic not in topics:
                    if msgtype == _TF_MESSAGE:
                        continue  # optional
                    hint = (
                        "; or take the people from another file with --people"
                        if msgtype == _MARKER_ARRAY
                        else ""
                    )
                    problems.append(_topic_problem(topic, option[msgtype], msgtype, topics, hint))
                elif topics[topic].msgtype != msgtype:
                    problems.append(
                        Problem(
                            f"topic {topic}",
                            f"has messages of type {topics[topic].msgtype}; expected {msgtype}",
                        )
                    )
            if problems:
                raise InputError(source, problems)
            raws = {
                topic: _Raw(topic, msgtype, [], [])
                for topic, msgtype in wanted.items()
                if topic in topics
            }
            connections = [c for c in reader.connections if c.topic in raws]
            count = 0
            last_topic = ""
            try:
                for connection, bag_time_ns, data in reader.messages(connections=connections):
                    raw = raws[connection.topic]
                    last_topic = connection.topic
                    raw.bag_time_ns.append(bag_time_ns)
                    raw.data.append(data)
                    count += 1
            except errors as exc:
                where = f"topic {last_topic}, after message {count}" if last_topic else ""
                raise _corrupt(source, where, exc) from None
            fielddefs = reader.typestore.fielddefs
            cdr = bool(reader.is2)
            bag_start_ns, bag_end_ns = int(reader.start_time), int(reader.end_time)
    except InputError:
        raise
    except FileNotFoundError as exc:
        raise InputError(source, [Problem("", f"bag incomplete: {exc}")]) from None
    except errors as exc:
        raise _corrupt(source, "", exc) from None

    duration_s = max(bag_end_ns - bag_start_ns, 0) / 1e9
    dropped: list[Dropped] = []
    notes: list[str] = []
    streams: list[StreamSummary] = []

    joints = None
    if robot:
        joints = _joint_states(
            source, raws[joint_topic], fielddefs, cdr, joint_names, urdf_name, dropped, notes
        )
    markers = None
    if people:
        edges: list[RigidTransform] = []
        if tf_topic in raws:
            edges = _tf_edges(source, raws[tf_topic], fielddefs, cdr)
        for edge in edges:
            object.__setattr__(edge, "description", tf_topic)
        markers = _markers(
            source,
            raws[skeleton_topic],
            fielddefs,
            cdr,
            base_frame,
            transform,
            edges,
            dropped,
            notes,
        )

    firsts = [int(s.t_ns[0]) for s in (joints, markers) if s is not None and len(s.t_ns)]
    first_ns = min(firsts) if firsts else bag_start_ns
    try:
        origin_s, origin_note = resolve_time_origin(time_origin, first_ns / 1e9)
    except ValueError as exc:
        raise InputError(source, [Problem("--time-origin", str(exc))]) from None
    origin_ns = first_ns if time_origin == "first" else round(origin_s * 1e9)
    notes.append(f"clock: ROS time; {origin_note}")

    robot_stream = None
    if joints is not None:
        t_s = (joints.t_ns - origin_ns) / 1e9
        robot_stream = RobotStream(t_s, joints.names, joints.q_rad, joints.qd_rad_s)
        streams.append(
            StreamSummary(
                "robot",
                joint_topic,
                len(t_s),
                median_rate_hz(t_s),
                float(t_s[0]),
                float(t_s[-1]),
                joints.time_source,
                joints.names,
                "velocities: " + ("from the messages" if joints.qd_rad_s is not None else "none"),
            )
        )
    human = head = None
    if markers is not None:
        human, head = markers.frames(origin_ns, head_orientation)
        times = np.unique(human["t"].to_numpy()) if len(human) else np.zeros(0)
        persons = tuple(str(p) for p in pd.unique(human["person"])) if len(human) else ()
        streams.append(
            StreamSummary(
                "human",
                skeleton_topic,
                len(times),
                median_rate_hz(times),
                float(times[0]) if len(times) else math.nan,
                float(times[-1]) if len(times) else math.nan,
                markers.time_source,
                persons,
                f"{human['keypoint'].nunique() if len(human) else 0} keypoints; "
                f"camera to base: {markers.transform_text}",
            )
        )
        if head is not None:
            notes.append(
                "head.csv from the HEAD marker orientations (Azure Kinect joint frame); the "
                "shipped azure_kinect_32 skeleton uses the keypoint rule and ignores them"
            )

    used = {joint_topic: "robot", skeleton_topic: "human", tf_topic: "transform"}
    summaries = []
    for name, info in sorted(topics.items()):
        rate: float | None
        if name in raws and len(raws[name].bag_time_ns) > 1:
            times_ns = raws[name].bag_time_ns
            span = (max(times_ns) - min(times_ns)) / 1e9
            rate = (len(times_ns) - 1) / span if span > 0 else None
        else:
            rate = info.msgcount / duration_s if duration_s > 0 and info.msgcount > 1 else None
        summaries.append(
            TopicSummary(
                name,
                info.msgtype or "?",
                info.msgcount,
                rate,
                used.get(name, "") if name in raws else "",
            )
        )
    report = ImportReport(
        source=source,
        format=f"rosbag: {kind}",
        topics=tuple(summaries),
        streams=tuple(streams),
        dropped=tuple(dropped),
        notes=tuple(notes),
    )
    return ImportResult(
        robot=robot_stream,
        human=human,
        head=head,
        frame=base_frame,
        clock=CLOCK_ROS,
        time_origin_s=origin_ns / 1e9,
        report=report,
    )


# --------------------------------------------------------------------------- joint states


@dataclass
class _Joints:
    t_ns: np.ndarray
    names: tuple[str, ...]
    q_rad: np.ndarray
    qd_rad_s: np.ndarray | None
    time_source: str


def _decode(source: str, raw: _Raw, fielddefs: Any, cdr: bool) -> list[_cdr.Block]:
    try:
        return list(_cdr.blocks(raw.data, fielddefs, raw.msgtype, cdr=cdr))
    except _cdr.CdrError as exc:
        raise InputError(
            source,
            [
                Problem(
                    f"topic {raw.topic}, message {exc.index}",
                    f"cannot decode a {raw.msgtype}: {exc} (corrupted message?)",
                )
            ],
        ) from None


def _stamps_ns(block: _cdr.Block, prefix: str) -> np.ndarray:
    sec = block.scalar(f"{prefix}stamp.sec").astype(np.int64)
    nsec = block.scalar(f"{prefix}stamp.nanosec").astype(np.int64)
    return sec * 1_000_000_000 + nsec


def _joint_states(
    source: str,
    raw: _Raw,
    fielddefs: Any,
    cdr: bool,
    joint_names: Sequence[str] | None,
    urdf_name: str,
    dropped: list[Dropped],
    notes: list[str],
) -> _Joints:
    topic = raw.topic
    n = len(raw.data)
    if n == 0:
        raise InputError(source, [Problem(f"topic {topic}", "has no messages")])
    parts: list[tuple[np.ndarray, tuple[str, ...], np.ndarray, np.ndarray | None, np.ndarray]] = []
    for block in _decode(source, raw, fielddefs, cdr):
        n_names = block.layout.lengths["name"]
        for sub in block.split_by_strings([f"name[{i}]" for i in range(n_names)]):
            names = tuple(sub.string(f"name[{i}]") for i in range(n_names))
            q = sub.array("position")
            qd = sub.array("velocity")
            parts.append(
                (
                    sub.index,
                    names,
                    q,
                    qd if qd.shape[1] == len(names) else None,
                    _stamps_ns(sub, "header."),
                )
            )
    # The most common name set decides the joints when no URDF is given.
    counts: dict[tuple[str, ...], int] = {}
    for index, names, *_ in parts:
        counts[names] = counts.get(names, 0) + len(index)
    seen = sorted(counts, key=lambda k: -counts[k])
    if joint_names is not None:
        target = tuple(joint_names)
    elif set(seen[0]) >= set(UR_JOINT_NAMES) and len(set(seen[0])) == len(UR_JOINT_NAMES):
        target = UR_JOINT_NAMES
    else:
        target = tuple(dict.fromkeys(seen[0]))

    kept_index: list[np.ndarray] = []
    kept_q: list[np.ndarray] = []
    kept_qd: list[np.ndarray] = []
    kept_stamp: list[np.ndarray] = []
    velocity_missing = 0
    extra: dict[str, int] = {}
    for index, names, q, qd_or_none, stamp in parts:
        if q.shape[1] != len(names):
            dropped.append(
                Dropped(
                    topic,
                    len(index),
                    "messages",
                    f"{q.shape[1]} positions for {len(names)} names ({', '.join(names)})",
                )
            )
            continue
        if len(set(names)) != len(names):
            dropped.append(
                Dropped(topic, len(index), "messages", f"repeated joint names: {', '.join(names)}")
            )
            continue
        lacking = [j for j in target if j not in names]
        if lacking:
            dropped.append(
                Dropped(
                    topic,
                    len(index),
                    "messages",
                    f"lack joint(s) {', '.join(lacking)} (names: {', '.join(names) or 'none'})",
                )
            )
            continue
        for name in names:
            if name not in target:
                extra[name] = extra.get(name, 0) + len(index)
        columns = [names.index(j) for j in target]
        kept_index.append(index)
        kept_q.append(q[:, columns])
        kept_stamp.append(stamp)
        if qd_or_none is None:
            velocity_missing += len(index)
            kept_qd.append(np.full((len(index), len(target)), np.nan))
        else:
            kept_qd.append(qd_or_none[:, columns])
    if not kept_index:
        names_found = sorted({name for _, names, *_ in parts for name in names})
        model = f"the URDF {urdf_name}" if urdf_name else ("the URDF" if joint_names else "the bag")
        problems = [
            Problem(
                f"topic {topic}",
                f"joint '{j}' of {model} is in no message: "
                + unknown_name_message("joint", j, names_found).replace(
                    "unknown joint", "joint", 1
                ),
            )
            for j in target
            if all(j not in names for _, names, *_ in parts)
        ]
        problems.append(
            Problem(
                f"topic {topic}",
                f"joint names in the bag: {', '.join(names_found) or 'none'}; joints of {model}: "
                f"{', '.join(target)} (joints are matched by name; is this the right robot or "
                "cell?)",
            )
        )
        raise InputError(source, problems)
    for name, k in extra.items():
        dropped.append(
            Dropped(
                topic,
                k,
                "values",
                f"joint '{name}' is not a joint of {'the URDF' if joint_names else 'the arm'}",
            )
        )

    index = np.concatenate(kept_index)
    order = np.argsort(index, kind="stable")
    index = index[order]
    q_all = np.concatenate(kept_q)[order]
    qd_all: np.ndarray | None = np.concatenate(kept_qd)[order]
    stamp = np.concatenate(kept_stamp)[order]
    bag = np.asarray(raw.bag_time_ns, dtype=np.int64)[index]
    if velocity_missing:
        if velocity_missing < len(index):
            dropped.append(
                Dropped(
                    topic,
                    velocity_missing,
                    "messages' velocities",
                    "missing in some messages; all velocities dropped (the assessment "
                    "differentiates the positions)",
                )
            )
        qd_all = None
    zero = int(np.count_nonzero(stamp == 0))
    if zero:
        t_ns = bag
        time_source = "bag receive time"
        notes.append(
            f"{topic}: header stamp is zero in {zero} of {len(stamp)} messages; the bag "
            "receive time is used for the whole stream"
        )
    else:
        t_ns = stamp
        time_source = "header stamps"
    t_ns, keep = _increasing(t_ns, topic, dropped, "messages")
    q_all = q_all[keep]
    if qd_all is not None:
        qd_all = qd_all[keep]
    bad = ~np.isfinite(q_all).all(axis=1)
    if bad.any():
        dropped.append(Dropped(topic, int(bad.sum()), "messages", "position NaN or infinite"))
        t_ns, q_all = t_ns[~bad], q_all[~bad]
        qd_all = qd_all[~bad] if qd_all is not None else None
    if qd_all is not None and not np.isfinite(qd_all).all():
        dropped.append(
            Dropped(topic, len(qd_all), "messages' velocities", "NaN or infinite velocities")
        )
        qd_all = None
    if len(t_ns) == 0:
        raise InputError(source, [Problem(f"topic {topic}", "no usable joint state left")])
    check_joint_units(source, f"topic {topic}", q_all, target)
    return _Joints(t_ns, target, q_all, qd_all, time_source)


def _increasing(
    t_ns: np.ndarray, topic: str, dropped: list[Dropped], what: str
) -> tuple[np.ndarray, np.ndarray]:
    """Sort by time and keep the first sample of each time; returns (times, kept indices)."""
    order = np.argsort(t_ns, kind="stable")
    moved = int(np.count_nonzero(order != np.arange(len(order))))
    if moved:
        dropped.append(
            Dropped(
                topic, 0, what, f"{moved} were out of time order and were sorted (nothing dropped)"
            )
        )
    t_sorted = t_ns[order]
    first = np.ones(len(t_sorted), dtype=bool)
    first[1:] = t_sorted[1:] != t_sorted[:-1]
    if not first.all():
        dropped.append(
            Dropped(
                topic,
                int((~first).sum()),
                what,
                "same time as the previous sample (the first one is kept)",
            )
        )
    return t_sorted[first], order[first]


# --------------------------------------------------------------------------- transforms


def _tf_edges(source: str, raw: _Raw, fielddefs: Any, cdr: bool) -> list[RigidTransform]:
    edges: dict[tuple[str, str], RigidTransform] = {}
    for block in _decode(source, raw, fielddefs, cdr):
        n = block.layout.lengths["transforms"]
        paths = [f"transforms[{i}]." for i in range(n)]
        frames = [p + "header.frame_id" for p in paths] + [p + "child_frame_id" for p in paths]
        for sub in block.split_by_strings(frames):
            for p in paths:
                parent = sub.string(p + "header.frame_id").lstrip("/")
                child = sub.string(p + "child_frame_id").lstrip("/")
                t = sub.scalars([p + f"transform.translation.{c}" for c in "xyz"])[-1]
                q = sub.scalars([p + f"transform.rotation.{c}" for c in "wxyz"])[-1]
                if not np.isfinite(q).all() or np.linalg.norm(q) < 1e-9:
                    continue
                edges[(child, parent)] = RigidTransform.from_quaternion(
                    t, q, child, parent, raw.topic
                )
    return list(edges.values())


# --------------------------------------------------------------------------- markers


@dataclass
class _Markers:
    t_ns: np.ndarray  # (M,) per kept marker, sorted by (t, person, joint)
    person: np.ndarray  # (M,) int
    joint: np.ndarray  # (M,) int joint index
    xyz_m: np.ndarray  # (M, 3) in the base frame
    q_wxyz: np.ndarray  # (M, 4) in the base frame
    time_source: str
    transform_text: str

    def frames(self, origin_ns: int, head: bool) -> tuple[pd.DataFrame, pd.DataFrame | None]:
        t_s = (self.t_ns - origin_ns) / 1e9
        person = self.person.astype(str)
        human = pd.DataFrame(
            {
                "t": t_s,
                "person": pd.Categorical(person),
                "keypoint": pd.Categorical.from_codes(
                    self.joint, categories=list(AZURE_KINECT_JOINTS)
                ),
                "x": self.xyz_m[:, 0],
                "y": self.xyz_m[:, 1],
                "z": self.xyz_m[:, 2],
            }
        )
        if not head:
            return human, None
        rows = self.joint == _HEAD_INDEX
        q = self.q_wxyz[rows]
        q = np.where((q[:, :1] < 0), -q, q)
        head_frame = pd.DataFrame(
            {
                "t": t_s[rows],
                "person": person[rows],
                "qw": q[:, 0],
                "qx": q[:, 1],
                "qy": q[:, 2],
                "qz": q[:, 3],
            }
        )
        return human, head_frame


def _markers(
    source: str,
    raw: _Raw,
    fielddefs: Any,
    cdr: bool,
    base_frame: str,
    transform: RigidTransform | None,
    edges: list[RigidTransform],
    dropped: list[Dropped],
    notes: list[str],
) -> _Markers:
    topic = raw.topic
    if not raw.data:
        raise InputError(source, [Problem(f"topic {topic}", "has no messages")])
    bag = np.asarray(raw.bag_time_ns, dtype=np.int64)
    frame_names: list[str] = []
    pieces: list[dict[str, np.ndarray]] = []
    empty = 0
    for block in _decode(source, raw, fielddefs, cdr):
        m = block.layout.lengths["markers"]
        if m == 0:
            empty += len(block.index)
            continue
        paths = [f"markers[{i}]." for i in range(m)]
        for sub in block.split_by_strings([p + "header.frame_id" for p in paths]):
            codes = []
            for p in paths:
                name = sub.string(p + "header.frame_id").lstrip("/")
                if name not in frame_names:
                    frame_names.append(name)
                codes.append(frame_names.index(name))
            n = len(sub.index)
            xyz = sub.scalars([p + f"pose.position.{c}" for p in paths for c in "xyz"])
            q = sub.scalars([p + f"pose.orientation.{c}" for p in paths for c in "wxyz"])
            sec = sub.scalars([p + "header.stamp.sec" for p in paths]).astype(np.int64)
            nsec = sub.scalars([p + "header.stamp.nanosec" for p in paths]).astype(np.int64)
            pieces.append(
                {
                    "message": np.repeat(sub.index, m),
                    "id": sub.scalars([p + "id" for p in paths]).reshape(-1).astype(np.int64),
                    "action": sub.scalars([p + "action" for p in paths]).reshape(-1),
                    "stamp": (sec * 1_000_000_000 + nsec).reshape(-1),
                    "frame": np.tile(np.asarray(codes, dtype=np.int64), n),
                    "xyz": xyz.reshape(n * m, 3),
                    "q": q.reshape(n * m, 4),
                }
            )
    if empty:
        notes.append(f"{topic}: {empty} messages without markers (no body in view)")
    if not pieces:
        raise InputError(source, [Problem(f"topic {topic}", "has no markers in any message")])
    data = {k: np.concatenate([p[k] for p in pieces]) for k in pieces[0]}
    order = np.argsort(data["message"], kind="stable")
    data = {k: v[order] for k, v in data.items()}

    action = data["action"]
    keep = action == 0
    for value in np.unique(action[~keep]):
        dropped.append(
            Dropped(
                topic,
                int((action == value).sum()),
                "markers",
                f"action {_ACTION_NAMES.get(int(value), int(value))} carries no joint position",
            )
        )
    marker_id = data["id"]
    joint = marker_id % 100
    person = marker_id // 100
    bad_id = keep & ((marker_id < 0) | (joint >= len(AZURE_KINECT_JOINTS)))
    if bad_id.any():
        dropped.append(
            Dropped(
                topic,
                int(bad_id.sum()),
                "markers",
                f"id (e.g. {int(marker_id[bad_id][0])}) is not body_id * 100 + joint index "
                f"with joint index 0..{len(AZURE_KINECT_JOINTS) - 1}",
            )
        )
    keep &= ~bad_id
    finite = np.isfinite(data["xyz"]).all(axis=1)
    if (keep & ~finite).any():
        dropped.append(
            Dropped(topic, int((keep & ~finite).sum()), "markers", "position NaN or infinite")
        )
    keep &= finite
    if not keep.any():
        raise InputError(source, [Problem(f"topic {topic}", "no usable joint marker")])
    data = {k: v[keep] for k, v in data.items()}
    joint, person = joint[keep], person[keep]

    check_metres(
        source,
        f"topic {topic}",
        data["xyz"],
        native="the Azure Kinect ROS driver publishes metres; divide by 1000",
    )

    stamp = data["stamp"]
    zero = int(np.count_nonzero(stamp == 0))
    if zero:
        t_ns = bag[data["message"]]
        time_source = "bag receive time"
        notes.append(
            f"{topic}: marker stamp is zero in {zero} of {len(stamp)} markers; the bag receive "
            "time is used for the whole stream"
        )
    else:
        t_ns = stamp
        time_source = "marker header stamps"

    xyz = np.empty_like(data["xyz"])
    q = np.empty_like(data["q"])
    texts = []
    for code in np.unique(data["frame"]):
        frame = frame_names[int(code)]
        rows = data["frame"] == code
        chosen = _camera_transform(source, topic, frame, base_frame, transform, edges)
        texts.append(chosen.describe())
        xyz[rows] = chosen.apply(data["xyz"][rows])
        q[rows] = chosen.rotate_quaternions(data["q"][rows])

    # One sample per (time, person, joint): repeated markers keep the first.
    order = np.lexsort((joint, person, t_ns))
    t_ns, person, joint, xyz, q = t_ns[order], person[order], joint[order], xyz[order], q[order]
    same = np.zeros(len(t_ns), dtype=bool)
    same[1:] = (t_ns[1:] == t_ns[:-1]) & (person[1:] == person[:-1]) & (joint[1:] == joint[:-1])
    if same.any():
        dropped.append(
            Dropped(
                topic,
                int(same.sum()),
                "markers",
                "same time, body and joint as another marker (the first one is kept)",
            )
        )
        t_ns, person, joint, xyz, q = t_ns[~same], person[~same], joint[~same], xyz[~same], q[~same]
    return _Markers(t_ns, person, joint, xyz, q, time_source, "; ".join(texts))


def _camera_transform(
    source: str,
    topic: str,
    frame: str,
    base_frame: str,
    transform: RigidTransform | None,
    edges: list[RigidTransform],
) -> RigidTransform:
    if transform is not None:
        problems = []
        if transform.from_frame and transform.from_frame.lstrip("/") != frame:
            problems.append(
                Problem(
                    "from_frame",
                    f"is '{transform.from_frame}' but the markers on {topic} are in '{frame}'",
                )
            )
        if transform.to_frame and transform.to_frame.lstrip("/") != base_frame:
            problems.append(
                Problem(
                    "to_frame",
                    f"is '{transform.to_frame}' but the robot base frame is '{base_frame}'",
                )
            )
        if problems:
            raise InputError(transform.description or "transform", problems)
        return RigidTransform(
            transform.rotation, transform.translation_m, frame, base_frame, transform.description
        )
    chain = compose_chain(edges, frame, base_frame)
    if chain is None:
        frames = sorted({e.from_frame for e in edges} | {e.to_frame for e in edges})
        raise InputError(
            source,
            [
                Problem(
                    f"topic {topic}",
                    f"no transform from the marker frame '{frame}' to the robot base frame "
                    f"'{base_frame}' in the static transforms (frames there: "
                    f"{', '.join(frames) or 'none'}); give one with --transform FILE, or the "
                    "right base frame with --base-frame or --cell",
                )
            ],
        )
    chain = RigidTransform(
        chain.rotation,
        chain.translation_m,
        frame,
        base_frame,
        f"static transforms: {chain.description}",
    )
    return chain
