"""One scene's assessment as an MCAP file for Foxglove: ``hazard.mcap`` (docs/formats.md section 6).

Three channels, every message JSON (``message_encoding`` ``json``, schemas ``jsonschema``):

=====================  ==========================  ==========================================
topic                  schema                      messages
=====================  ==========================  ==========================================
``/dra/indicators``    ``dra_report.Indicators``   one per frame: every timeline column
``/dra/exceedances``   ``dra_report.Exceedance``   one per exceedance, at its ``start_s``
``/dra/scene``         ``foxglove.SceneUpdate``    the robot and human capsules and the
                                                   closest pair, at most :data:`SCENE_RATE_HZ`
=====================  ==========================  ==========================================

Times are the recording's own clock: ``log_time`` = ``publish_time`` = origin + ``t``, in
integer nanoseconds, where the origin is ``scene.yaml`` ``source_time_origin_ns`` (the source
clock's time of ``t = 0``; an imported bag's ROS time, so the file plays in Foxglove beside the
original bag) and ``t`` the analysis time rounded to the nanosecond on its own
(``round(t * 1e9)``, so that the origin's nanoseconds are kept however long the recording). A
scene without that key has origin 0: its messages are at ``t``. A negative first time (a
negative robot time offset) shifts every message by the same amount so that the first one is
at 0; the metadata record ``dra_report`` holds the origin and the shift. The messages keep the
relative ``t`` (the indicators' ``t``, the exceedances' ``start_s``).

The file holds no wall-clock time: the same assessment always gives the same bytes (with the
same ``mcap`` and ``zstandard`` versions), which ``dra-report verify`` checks by writing it
again. :func:`indicator_messages`, :func:`exceedance_messages` and :func:`scene_updates`
compute the messages; :func:`write_hazard_mcap` writes them.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

if TYPE_CHECKING:
    from dra_report.assessment import Assessment

__all__ = [
    "EXCEEDANCES_TOPIC",
    "HAZARD_MCAP",
    "INDICATORS_TOPIC",
    "SCENE_RATE_HZ",
    "SCENE_TOPIC",
    "Message",
    "exceedance_messages",
    "indicator_messages",
    "scene_frames",
    "scene_updates",
    "write_hazard_mcap",
]

#: File name of the MCAP file in a scene's output folder.
HAZARD_MCAP = "hazard.mcap"
INDICATORS_TOPIC = "/dra/indicators"
EXCEEDANCES_TOPIC = "/dra/exceedances"
SCENE_TOPIC = "/dra/scene"
#: At most this many scene updates per second of recording (the indicators keep every frame).
SCENE_RATE_HZ = 30.0
#: Decimals of positions and sizes in the scene updates (10 micrometres).
_DECIMALS = 5
#: Thickness of the line of the closest pair, m.
_PAIR_THICKNESS_M = 0.01

_ROBOT_RGBA = (0.55, 0.6, 0.7, 0.9)
_HUMAN_RGBA = (0.95, 0.7, 0.45, 0.9)
_GREEN = (0.1, 0.75, 0.2, 1.0)
_YELLOW = (1.0, 0.85, 0.0, 1.0)
_RED = (0.9, 0.1, 0.1, 1.0)
_GREY = (0.5, 0.5, 0.5, 1.0)


@dataclass(frozen=True)
class Message:
    """One message of a channel.

    Attributes:
        t_s: its analysis time (the timeline's ``t``), s.
        data: the JSON message.
    """

    t_s: float
    data: dict[str, Any]


# --------------------------------------------------------------------------- JSON values


def _json_value(value: Any) -> Any:
    """A JSON value: NaN and None as null, infinities as ``"inf"``/``"-inf"``."""
    if value is None or value is pd.NA:
        return None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            return None
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return x
    return str(value)


def _column_values(column: pd.Series) -> list[Any]:
    return [_json_value(v) for v in column.astype(object).tolist()]


def _json_type(column: pd.Series) -> list[str]:
    if pd.api.types.is_bool_dtype(column):
        return ["boolean"]
    if pd.api.types.is_numeric_dtype(column):
        return ["number", "string", "null"]  # "inf" for an infinite value
    return ["string", "null"]


def _table_schema(title: str, description: str, table: pd.DataFrame) -> dict[str, Any]:
    return {
        "title": title,
        "description": description,
        "type": "object",
        "properties": {c: {"type": _json_type(table[c])} for c in table.columns},
    }


def _records(table: pd.DataFrame) -> list[dict[str, Any]]:
    columns = {c: _column_values(table[c]) for c in table.columns}
    return [dict(zip(columns, row, strict=True)) for row in zip(*columns.values(), strict=True)]


def indicator_messages(assessment: Assessment) -> list[Message]:
    """One message per frame: every column of the timeline (docs/formats.md section 6)."""
    tl = assessment.timeline
    t = tl["t"].to_numpy(dtype=np.float64)
    return [Message(float(ti), rec) for ti, rec in zip(t, _records(tl), strict=True)]


def exceedance_messages(assessment: Assessment) -> list[Message]:
    """One message per exceedance, at its start: every column of the exceedance table."""
    table = assessment.exceedances
    start = table["start_s"].to_numpy(dtype=np.float64)
    return [Message(float(s), rec) for s, rec in zip(start, _records(table), strict=True)]


# --------------------------------------------------------------------------- scene updates


def scene_frames(t_s: NDArray[np.float64], max_rate_hz: float = SCENE_RATE_HZ) -> NDArray[np.int64]:
    """Frames of the scene updates: the first, then each first frame 1/rate after the last kept.

    Args:
        t_s: the frames' times, increasing, s.
        max_rate_hz: at most this many frames per second.

    Returns:
        The kept frame indices, increasing (every frame of a recording slower than the rate).
    """
    period_s = 1.0 / max_rate_hz
    kept: list[int] = []
    next_s = -math.inf
    for i, t in enumerate(np.asarray(t_s, dtype=np.float64).tolist()):
        if t >= next_s - 1e-9:
            kept.append(i)
            next_s = t + period_s
    return np.asarray(kept, dtype=np.int64)


def _r(x: float) -> float:
    return round(float(x), _DECIMALS) + 0.0  # + 0.0: no "-0.0"


def _vec(p: Any) -> dict[str, float]:
    return {"x": _r(p[0]), "y": _r(p[1]), "z": _r(p[2])}


def _color(rgba: tuple[float, float, float, float]) -> dict[str, float]:
    return dict(zip("rgba", rgba, strict=True))


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}


def _rounded(x: NDArray[np.float64]) -> list[Any]:
    return (np.round(x, _DECIMALS) + 0.0).tolist()  # + 0.0: no "-0.0"


def _z_to(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit quaternions (x, y, z, w) turning +z onto the unit vectors ``d``, shape (K, 4)."""
    q = np.stack([-d[:, 1], d[:, 0], np.zeros(len(d)), 1.0 + d[:, 2]], axis=1)
    q[d[:, 2] < -1.0 + 1e-12] = (1.0, 0.0, 0.0, 0.0)  # +z onto -z: a half turn about x
    return np.asarray(q / np.linalg.norm(q, axis=1, keepdims=True), dtype=np.float64)


def _capsules(
    a_m: NDArray[np.float64],
    b_m: NDArray[np.float64],
    radius_m: NDArray[np.float64],
    rgba: tuple[float, float, float, float],
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Spheres (both ends) and cylinders (the axes) of capsules; unknown ends skipped."""
    with np.errstate(invalid="ignore"):
        known = np.isfinite(a_m).all(axis=1) & np.isfinite(b_m).all(axis=1)
    a, b, r = a_m[known], b_m[known], np.asarray(radius_m, dtype=np.float64)[known]
    axis = b - a
    length = np.linalg.norm(axis, axis=1)
    long = length > 1e-9  # a capsule with a == b is a sphere
    unit = axis[long] / length[long][:, None]
    color = _color(rgba)
    diameters = _rounded(2.0 * r)
    spheres = []
    for ends, k in ((_rounded(a), range(len(r))), (_rounded(b), np.flatnonzero(long).tolist())):
        for i in k:
            x, y, z = ends[i]
            d = diameters[i]
            spheres.append(
                {
                    "pose": {"position": {"x": x, "y": y, "z": z}, "orientation": _IDENTITY},
                    "size": {"x": d, "y": d, "z": d},
                    "color": color,
                }
            )
    cylinders = []
    centres, quats = _rounded((a[long] + b[long]) / 2.0), _rounded(_z_to(unit))
    heights = _rounded(length[long])
    for i, c, q, h in zip(np.flatnonzero(long).tolist(), centres, quats, heights, strict=True):
        d = diameters[i]
        cylinders.append(
            {
                "pose": {
                    "position": dict(zip("xyz", c, strict=True)),
                    "orientation": dict(zip("xyzw", q, strict=True)),
                },
                "size": {"x": d, "y": d, "z": h},
                "bottom_scale": 1.0,
                "top_scale": 1.0,
                "color": color,
            }
        )
    return spheres, cylinders


def _level_color(
    r_total: float, warning: float, critical: float
) -> tuple[float, float, float, float]:
    """Green below the warning threshold, yellow below critical, red at or above; grey NaN."""
    if math.isnan(r_total):
        return _GREY
    if r_total >= critical:
        return _RED
    return _YELLOW if r_total >= warning else _GREEN


def _entity(
    stamp: dict[str, int], frame_id: str, entity_id: str, **primitives: Any
) -> dict[str, Any]:
    return {
        "timestamp": stamp,
        "frame_id": frame_id,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": primitives.pop("metadata", []),
        **primitives,
    }


def scene_updates(
    assessment: Assessment,
    frames: NDArray[np.int64] | None = None,
    *,
    stamps_ns: NDArray[np.int64] | None = None,
) -> list[Message]:
    """``foxglove.SceneUpdate`` messages: robot and human capsules and the closest pair.

    Each update first deletes every entity of the topic, then adds ``robot`` (the robot
    capsules posed by forward kinematics, as in the pipeline's capsule mode),
    ``person/<id>`` per detected person (limbs and head sphere) and ``closest`` (a line from the
    closest human point to the closest robot point over persons, green below the cell's warning
    threshold of R_total, yellow below critical, red at or above), all in the cell's base
    frame. A capsule is a cylinder and a sphere at each end.

    Args:
        assessment: the assessment.
        frames: the frames (default: :func:`scene_frames` of the timeline).
        stamps_ns: the message time of every frame of the timeline, ns (default: ``t`` in ns).

    Returns:
        One message per frame.
    """
    from dra_report.assessment import HEAD_PART
    from dra_report.report.snapshot import _geometry

    tl = assessment.timeline
    t = tl["t"].to_numpy(dtype=np.float64)
    idx = scene_frames(t) if frames is None else np.asarray(frames, dtype=np.int64)
    if stamps_ns is None:
        stamps_ns = np.asarray([round(x * 1e9) for x in t.tolist()], dtype=np.int64)
    if len(idx) == 0:
        return []
    g = _geometry(assessment, idx)
    skeleton = assessment.skeleton  # the human capsules: the limbs, then the head sphere
    body_radius_m = np.append(skeleton.radius_m, skeleton.head_radius_m)
    body_parts = (*skeleton.limb_names, HEAD_PART)
    frame_id = assessment.cell.robot.base_frame
    level = assessment.cell.spec.thresholds.total
    r_total = tl["r_total"].to_numpy(dtype=np.float64)
    link_of = [g.robot.owner_names[int(o)] for o in g.robot.owner]
    messages = []
    for j, i in enumerate(idx.tolist()):
        stamp = _stamp(int(stamps_ns[i]))
        spheres, cylinders = _capsules(g.robot_a[j], g.robot_b[j], g.robot.radius_m, _ROBOT_RGBA)
        entities = [_entity(stamp, frame_id, "robot", spheres=spheres, cylinders=cylinders)]
        for p, person in enumerate(g.persons):
            if not g.detected[p, j]:
                continue
            spheres, cylinders = _capsules(
                g.human_a[p, j], g.human_b[p, j], body_radius_m, _HUMAN_RGBA
            )
            entities.append(
                _entity(stamp, frame_id, f"person/{person}", spheres=spheres, cylinders=cylinders)
            )
        distances = g.distance_m[:, j] if g.persons else np.zeros(0)
        if distances.size and not np.isnan(distances).all():
            p = int(np.argmin(np.where(np.isnan(distances), np.inf, distances)))
            color = _level_color(float(r_total[i]), level.warning, level.critical)
            metadata = {
                "person": g.persons[p],
                "distance_m": repr(_r(distances[p])),
                "body_part": body_parts[int(g.human_index[p, j])],
                "link": link_of[int(g.robot_index[p, j])],
                "r_total": "" if math.isnan(r_total[i]) else repr(float(r_total[i])),
            }
            line = {
                "type": 0,
                "pose": {"position": _vec((0.0, 0.0, 0.0)), "orientation": _IDENTITY},
                "thickness": _PAIR_THICKNESS_M,
                "scale_invariant": False,
                "points": [_vec(g.human_point_m[p, j]), _vec(g.robot_point_m[p, j])],
                "color": _color(color),
                "colors": [],
                "indices": [],
            }
            entities.append(
                _entity(
                    stamp,
                    frame_id,
                    "closest",
                    lines=[line],
                    metadata=[{"key": k, "value": v} for k, v in metadata.items()],
                )
            )
        data = {"deletions": [{"timestamp": stamp, "type": 1, "id": ""}], "entities": entities}
        messages.append(Message(float(t[i]), data))
    return messages


# --------------------------------------------------------------------------- schemas


def _object(title: str, **properties: Any) -> dict[str, Any]:
    return {"title": title, "type": "object", "properties": properties}


def _number() -> dict[str, str]:
    return {"type": "number"}


def _array(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


def scene_update_schema() -> dict[str, Any]:
    """The JSON schema of ``foxglove.SceneUpdate``: the fields these files use."""
    time = _object("time", sec={"type": "integer", "minimum": 0}, nsec={"type": "integer"})
    vec3 = _object("foxglove.Vector3", x=_number(), y=_number(), z=_number())
    point = _object("foxglove.Point3", x=_number(), y=_number(), z=_number())
    quat = _object("foxglove.Quaternion", x=_number(), y=_number(), z=_number(), w=_number())
    pose = _object("foxglove.Pose", position=vec3, orientation=quat)
    color = _object("foxglove.Color", r=_number(), g=_number(), b=_number(), a=_number())
    sphere = _object("foxglove.SpherePrimitive", pose=pose, size=vec3, color=color)
    cylinder = _object(
        "foxglove.CylinderPrimitive",
        pose=pose,
        size=vec3,
        bottom_scale=_number(),
        top_scale=_number(),
        color=color,
    )
    line = _object(
        "foxglove.LinePrimitive",
        type={"type": "integer", "description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"},
        pose=pose,
        thickness=_number(),
        scale_invariant={"type": "boolean"},
        points=_array(point),
        color=color,
        colors=_array(color),
        indices=_array({"type": "integer", "minimum": 0}),
    )
    pair = _object("foxglove.KeyValuePair", key={"type": "string"}, value={"type": "string"})
    entity = _object(
        "foxglove.SceneEntity",
        timestamp=time,
        frame_id={"type": "string"},
        id={"type": "string"},
        lifetime=_object("duration", sec={"type": "integer"}, nsec={"type": "integer"}),
        frame_locked={"type": "boolean"},
        metadata=_array(pair),
        spheres=_array(sphere),
        cylinders=_array(cylinder),
        lines=_array(line),
    )
    deletion = _object(
        "foxglove.SceneEntityDeletion",
        timestamp=time,
        type={"type": "integer", "description": "0 MATCHING_ID, 1 ALL"},
        id={"type": "string"},
    )
    schema = _object("foxglove.SceneUpdate", deletions=_array(deletion), entities=_array(entity))
    schema["description"] = "An update to the entities displayed in a 3D scene"
    return schema


# --------------------------------------------------------------------------- writing


def _encode(data: Any) -> bytes:
    return json.dumps(data, separators=(",", ":"), allow_nan=False).encode("utf-8")


def write_hazard_mcap(
    assessment: Assessment,
    path: Path,
    *,
    time_origin_ns: int | None = None,
    scene_rate_hz: float = SCENE_RATE_HZ,
) -> Path:
    """Write one scene's indicators, exceedances and scene updates as MCAP.

    Args:
        assessment: the assessment.
        path: the file to write (``<scene folder>/hazard.mcap``).
        time_origin_ns: the recording-clock time of ``t = 0``, ns (default: the scene's
            ``source_time_origin_ns``, 0 when it has none; module docstring).
        scene_rate_hz: at most this many scene updates per second.

    Returns:
        ``path``.
    """
    from mcap.writer import CompressionType, Writer

    from dra_report._version import __version__

    t = assessment.timeline["t"].to_numpy(dtype=np.float64)
    if time_origin_ns is None:
        time_origin_ns = assessment.scene.meta.source_time_origin_ns
    origin_ns = int(time_origin_ns or 0)

    def ns(t_s: float) -> int:
        return origin_ns + round(t_s * 1e9)

    first_ns = min([ns(float(t[0]))] if len(t) else [0])
    shift_ns = -first_ns if first_ns < 0 else 0
    stamps = np.asarray([ns(x) + shift_ns for x in t.tolist()], dtype=np.int64)
    channels = [
        (
            INDICATORS_TOPIC,
            _table_schema(
                "dra_report.Indicators",
                "One frame of the hazard timeline (docs/formats.md section 6)",
                assessment.timeline,
            ),
            indicator_messages(assessment),
        ),
        (
            EXCEEDANCES_TOPIC,
            _table_schema(
                "dra_report.Exceedance",
                "One threshold exceedance (docs/formats.md section 6), at its start",
                assessment.exceedances,
            ),
            exceedance_messages(assessment),
        ),
        (
            SCENE_TOPIC,
            scene_update_schema(),
            scene_updates(assessment, scene_frames(t, scene_rate_hz), stamps_ns=stamps),
        ),
    ]
    queue: list[tuple[int, int, int, bytes]] = []
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(profile="", library=f"dra_report {__version__}")
        for topic, schema, messages in channels:
            schema_id = writer.register_schema(
                name=schema["title"], encoding="jsonschema", data=_encode(schema)
            )
            channel_id = writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_id
            )
            for seq, m in enumerate(messages):
                queue.append((ns(m.t_s) + shift_ns, channel_id, seq, _encode(m.data)))
        queue.sort(key=lambda item: item[:3])  # by time, then channel, then sequence
        for log_time, channel_id, seq, data in queue:
            writer.add_message(
                channel_id, log_time=log_time, data=data, publish_time=log_time, sequence=seq
            )
        writer.add_metadata(
            "dra_report",
            {
                "scene": assessment.scene.meta.name,
                "cell": assessment.cell.id,
                "frame_id": assessment.cell.robot.base_frame,
                "time_origin_ns": str(origin_ns),
                "time_shift_ns": str(shift_ns),
                "scene_rate_hz": repr(float(scene_rate_hz)),
            },
        )
        writer.finish()
    return path
