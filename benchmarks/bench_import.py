"""Benchmark: import a 10-minute ROS 2 bag (JointState at 500 Hz, 30 Hz MarkerArray skeleton).

Writes the bag (sqlite3 by default, or MCAP with --storage mcap) into a temporary folder with
rosbags' own writer, then times ``read_rosbag`` (bag -> streams in memory, the figure the target
of <= 10 s is about) and, separately, the scene checks and the writing of the CSV folder.

    python benchmarks/bench_import.py [--minutes 10] [--storage sqlite3|mcap] [--keep DIR]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from dra_report.importers import _cdr, build_scene, read_rosbag
from dra_report.scene import save_scene, validate_scene
from dra_report.skeletons import load_skeleton

T0_NS = 1_700_000_000_000_000_000
ALPHABETICAL = [
    "elbow_joint",
    "shoulder_lift_joint",
    "shoulder_pan_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
]
JS = "sensor_msgs/msg/JointState"
MA = "visualization_msgs/msg/MarkerArray"
TF = "tf2_msgs/msg/TFMessage"


def _patched(
    template: bytes, layout: _cdr.Layout, n: int, values: dict[str, np.ndarray]
) -> np.ndarray:
    """n copies of a serialized message with fields replaced (vectorised, like the reader)."""
    rows = np.tile(np.frombuffer(template, np.uint8), (n, 1))
    for path, value in values.items():
        if path in layout.arrays:
            offset, count, dtype = layout.arrays[path]
        else:
            offset, dtype = layout.scalars[path]
            count = 1
        data = np.ascontiguousarray(np.asarray(value, dtype=dtype).reshape(n, count))
        rows[:, offset : offset + data.itemsize * count] = data.view(np.uint8).reshape(n, -1)
    return rows


def write_bag(path: Path, minutes: float, storage: str) -> tuple[int, int]:
    ts = get_typestore(Stores.ROS2_HUMBLE)
    types = ts.types
    time_t = types["builtin_interfaces/msg/Time"]
    header = types["std_msgs/msg/Header"]
    n_js = int(minutes * 60 * 500)
    n_ma = int(minutes * 60 * 30)

    js = types[JS](
        header=header(stamp=time_t(sec=0, nanosec=0), frame_id=""),
        name=ALPHABETICAL,
        position=np.zeros(6),
        velocity=np.zeros(6),
        effort=np.zeros(6),
    )
    js_raw = bytes(ts.serialize_cdr(js, JS))
    js_layout = _cdr.walk(js_raw, ts.fielddefs, JS, cdr=True)
    t_js = T0_NS + np.arange(n_js, dtype=np.int64) * 2_000_000
    tt = (t_js - T0_NS) / 1e9
    q = np.stack([0.5 * np.sin(0.2 * tt + k) for k in range(6)], axis=1)
    js_rows = _patched(
        js_raw,
        js_layout,
        n_js,
        {
            "header.stamp.sec": t_js // 10**9,
            "header.stamp.nanosec": t_js % 10**9,
            "position": q,
            "velocity": np.gradient(q, tt, axis=0),
        },
    )

    def marker(j: int) -> object:
        point = types["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0)
        quat = types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
        return types["visualization_msgs/msg/Marker"](
            header=header(stamp=time_t(sec=0, nanosec=0), frame_id="depth_camera_link"),
            ns="",
            id=100 + j,
            type=2,
            action=0,
            pose=types["geometry_msgs/msg/Pose"](position=point, orientation=quat),
            scale=types["geometry_msgs/msg/Vector3"](x=0.05, y=0.05, z=0.05),
            color=types["std_msgs/msg/ColorRGBA"](r=1.0, g=0.0, b=0.0, a=1.0),
            lifetime=types["builtin_interfaces/msg/Duration"](sec=0, nanosec=250_000_000),
            frame_locked=False,
            points=[],
            colors=[],
            texture_resource="",
            texture=types["sensor_msgs/msg/CompressedImage"](
                header=header(stamp=time_t(sec=0, nanosec=0), frame_id=""),
                format="",
                data=np.zeros(0, np.uint8),
            ),
            uv_coordinates=[],
            text="",
            mesh_resource="",
            mesh_file=types["visualization_msgs/msg/MeshFile"](
                filename="", data=np.zeros(0, np.uint8)
            ),
            mesh_use_embedded_materials=False,
        )

    ma_raw = bytes(ts.serialize_cdr(types[MA](markers=[marker(j) for j in range(32)]), MA))
    ma_layout = _cdr.walk(ma_raw, ts.fielddefs, MA, cdr=True)
    t_ma = T0_NS + np.round(np.arange(n_ma) / 30 * 1e9).astype(np.int64)
    rng = np.random.default_rng(0)
    offsets = rng.uniform(-0.3, 0.3, (32, 3))
    values: dict[str, np.ndarray] = {}
    for j in range(32):
        p = f"markers[{j}]."
        values[p + "header.stamp.sec"] = t_ma // 10**9
        values[p + "header.stamp.nanosec"] = t_ma % 10**9
        for k, c in enumerate("xyz"):
            values[p + f"pose.position.{c}"] = (
                offsets[j, k] + (2.0 if c == "z" else 0.0) + 0.001 * rng.normal(size=n_ma)
            )
    ma_rows = _patched(ma_raw, ma_layout, n_ma, values)

    tf_msg = types[TF](
        transforms=[
            types["geometry_msgs/msg/TransformStamped"](
                header=header(stamp=time_t(sec=T0_NS // 10**9, nanosec=0), frame_id="base"),
                child_frame_id="depth_camera_link",
                transform=types["geometry_msgs/msg/Transform"](
                    translation=types["geometry_msgs/msg/Vector3"](x=1.5, y=0.0, z=1.0),
                    rotation=types["geometry_msgs/msg/Quaternion"](x=-0.5, y=0.5, z=-0.5, w=0.5),
                ),
            )
        ]
    )
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        ctf = writer.add_connection("/tf_static", TF, typestore=ts)
        cjs = writer.add_connection("/joint_states", JS, typestore=ts)
        cma = writer.add_connection("/body_tracking_data", MA, typestore=ts)
        writer.write(ctf, T0_NS, bytes(ts.serialize_cdr(tf_msg, TF)))
        # Interleave by time as a recorder would.
        times = np.concatenate([t_js + 100_000, t_ma + 200_000])
        kinds = np.concatenate([np.zeros(n_js, np.int8), np.ones(n_ma, np.int8)])
        rows_index = np.concatenate([np.arange(n_js), np.arange(n_ma)])
        for k in np.argsort(times, kind="stable").tolist():
            if kinds[k] == 0:
                writer.write(cjs, int(times[k]), js_rows[rows_index[k]].tobytes())
            else:
                writer.write(cma, int(times[k]), ma_rows[rows_index[k]].tobytes())
    return n_js, n_ma


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--storage", choices=("sqlite3", "mcap"), default="sqlite3")
    parser.add_argument("--keep", type=Path, help="write the bag here and keep it")
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_import_"))
    try:
        bag = (args.keep or tmp) / "bench_bag"
        if bag.exists():
            shutil.rmtree(bag)
        t = time.perf_counter()
        n_js, n_ma = write_bag(bag, args.minutes, args.storage)
        print(
            f"wrote {args.minutes:g} min ROS 2 {args.storage} bag: {n_js} JointState (500 Hz), "
            f"{n_ma} MarkerArray x 32 markers (30 Hz) in {time.perf_counter() - t:.1f} s"
        )

        t = time.perf_counter()
        result = read_rosbag(bag, base_frame="base")
        read_s = time.perf_counter() - t
        print(result.report.format_text())
        print(
            f"IMPORT (read_rosbag: bag -> robot + human streams): {read_s:.2f} s (target <= 10 s)"
        )

        t = time.perf_counter()
        scene, _ = build_scene(result, name="bench")
        validate_scene(scene, load_skeleton("azure_kinect_32"))
        check_s = time.perf_counter() - t
        t = time.perf_counter()
        save_scene(scene, tmp / "scene")
        write_s = time.perf_counter() - t
        print(
            f"scene checks (validate_scene): {check_s:.2f} s; "
            f"writing the CSV scene folder: {write_s:.2f} s"
        )
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
