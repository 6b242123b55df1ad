"""Benchmark of the assessment pipeline: frames per second and peak memory.

Targets (issue: kinematics, geometry, scenes and the pipeline), on a 2-core machine, one
person with the 32-keypoint skeleton and the UR10:

- capsule mode: at least 100,000 frames/s end to end through ``assess`` (file reading excluded);
- one million frames in at most 1.5 GB peak memory;
- mesh mode: at least 2,000 frames/s.

It also times a straightforward per-frame reference (a pinocchio loop plus a Python loop over
every (limb, capsule) pair) and prints the speed-up against it.

Usage::

    python benchmarks/bench_assess.py              # all figures
    python benchmarks/bench_assess.py --frames 200000 --skip-memory
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parent.parent
SCENE = REPO / "examples" / "scenes" / "handover_dangerous"
CELL = REPO / "examples" / "ur10_cell.yaml"


def tiled_scene(frames: int):
    """The handover example scene repeated in time until it has ``frames`` robot samples."""
    from dra_report.scene import RobotStream, load_scene

    base = load_scene(SCENE)
    n0 = base.robot.n_samples
    reps = -(-frames // n0)
    t0 = base.robot.t_s
    period = float(t0[-1] - t0[0] + np.median(np.diff(t0)))
    t = (t0[None, :] + period * np.arange(reps)[:, None]).reshape(-1)[:frames]
    q = np.tile(base.robot.q_rad, (reps, 1))[:frames]
    qd = None
    if base.robot.qd_rad_s is not None:
        qd = np.tile(base.robot.qd_rad_s, (reps, 1))[:frames]
    robot = RobotStream(t_s=t, joint_names=base.robot.joint_names, q_rad=q, qd_rad_s=qd)

    def tile(df: pd.DataFrame | None) -> pd.DataFrame | None:
        if df is None:
            return None
        keep = df[df.t < period]
        parts = [keep.assign(t=keep.t + k * period) for k in range(reps)]
        out = pd.concat(parts, ignore_index=True)
        return out[out.t <= t[-1] + 1.0]

    return dataclasses.replace(base, robot=robot, human=tile(base.human), head=tile(base.head))


def time_assess(cell, scene, repeat: int = 2) -> float:
    from dra_report.assessment import assess

    assess(cell, scene)  # warm-up: capsule cache, imports
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        assess(cell, scene)
        best = min(best, time.perf_counter() - start)
    return best


def reference_fps(cell, scene, frames: int = 200) -> float:
    """Per-frame reference: pinocchio FK per frame, Python loop over capsule pairs."""
    import pinocchio as pin

    from dra_report.assessment import _HumanBody
    from dra_report.geometry import fit_robot_capsules, segment_distance
    from dra_report.scene import align_humans, load_scene_skeleton

    robot = cell.robot
    model = robot.pinocchio_model
    data = model.createData()
    caps = fit_robot_capsules(cell.urdf_path, robot.package_dirs).capsules
    skeleton = load_scene_skeleton(scene)
    body = _HumanBody.of(skeleton)
    aligned = align_humans(scene, skeleton, stop=frames)
    frame_ids = [model.getFrameId(name) for name in caps.owner_names]
    base_id = model.getFrameId(robot.base_frame)
    q_all, qd_all = scene.robot.q_rad[:frames], scene.robot.qd_rad_s[:frames]
    start = time.perf_counter()
    for i in range(frames):
        q, qd = q_all[i], qd_all[i]
        pin.forwardKinematics(model, data, q, qd)
        pin.updateFramePlacements(model, data)
        base_inv = data.oMf[base_id].inverse()
        best = (np.inf, -1, -1)
        kp = aligned.keypoints_m[0, i]
        for c in range(len(caps)):
            pose = base_inv * data.oMf[frame_ids[caps.owner[c]]]
            a = pose.rotation @ caps.a[c] + pose.translation
            b = pose.rotation @ caps.b[c] + pose.translation
            for h in range(len(body.names)):
                d = (
                    float(segment_distance(kp[body.from_index[h]], kp[body.to_index[h]], a, b)[0])
                    - body.radius_m[h]
                    - caps.radius_m[c]
                )
                if d < best[0]:
                    best = (d, h, c)
        fid = frame_ids[caps.owner[best[2]]]
        pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    return frames / (time.perf_counter() - start)


def memory_child(frames: int) -> None:
    """Run in a subprocess: assess ``frames`` frames and print the peak RSS in MB."""
    from dra_report.assessment import assess
    from dra_report.cell import load_cell

    cell = load_cell(CELL)
    scene = tiled_scene(frames)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    start = time.perf_counter()
    assess(cell, scene)
    elapsed = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{peak:.0f} {before:.0f} {elapsed:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=500_000)
    parser.add_argument("--mesh-frames", type=int, default=20_000)
    parser.add_argument("--memory-frames", type=int, default=1_000_000)
    parser.add_argument("--skip-memory", action="store_true")
    parser.add_argument("--skip-mesh", action="store_true")
    parser.add_argument("--memory-child", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.memory_child:
        memory_child(args.memory_child)
        return

    from dra_report.cell import load_cell

    cell = load_cell(CELL)
    scene = tiled_scene(args.frames)
    seconds = time_assess(cell, scene)
    fps = args.frames / seconds
    print(
        f"capsule mode: {args.frames} frames in {seconds:.2f} s = {fps:,.0f} frames/s "
        f"(target >= 100,000)"
    )
    ref = reference_fps(cell, scene)
    print(
        f"per-frame reference (pinocchio loop + per-pair distance): {ref:,.0f} frames/s; "
        f"speed-up {fps / ref:,.0f}x"
    )
    if not args.skip_mesh:
        geometry = cell.spec.geometry.model_copy(update={"robot": "mesh"})
        mesh_cell = dataclasses.replace(
            cell, spec=cell.spec.model_copy(update={"geometry": geometry})
        )
        mesh_scene = tiled_scene(args.mesh_frames)
        seconds = time_assess(mesh_cell, mesh_scene, repeat=1)
        print(
            f"mesh mode: {args.mesh_frames} frames in {seconds:.2f} s = "
            f"{args.mesh_frames / seconds:,.0f} frames/s (target >= 2,000)"
        )
    if not args.skip_memory:
        out = subprocess.run(
            [sys.executable, __file__, "--memory-child", str(args.memory_frames)],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split()
        peak, before, elapsed = float(out[0]), float(out[1]), float(out[2])
        print(
            f"memory: {args.memory_frames} frames: peak RSS {peak:,.0f} MB (scene in memory "
            f"before assess: {before:,.0f} MB; target <= 1,500 MB); assess took {elapsed:.1f} s"
        )


if __name__ == "__main__":
    main()
