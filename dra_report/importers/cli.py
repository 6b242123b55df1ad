"""The ``dra-report import`` subcommand (registered by :func:`register_cli`).

``dra-report import FORMAT SRC... --out SCENE_DIR [options]`` reads a recording (FORMAT
``rosbag``, ``rtde`` or ``azure-kinect``), optionally combines it with a robot stream
(``--robot SRC``) or people (``--people SRC``) from another file, checks the result like
``load_scene`` does and writes a canonical scene folder. It prints each source's import
report. An existing non-empty folder is never overwritten without ``--force``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from dra_report.errors import InputError, Problem

__all__ = ["FORMATS", "cmd_import", "register_cli"]

FORMATS: tuple[str, ...] = ("rosbag", "rtde", "azure-kinect")


def register_cli(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``import`` subcommand to the ``dra-report`` subparsers.

    Args:
        subparsers: the object returned by ``parser.add_subparsers()``.

    Returns:
        The ``import`` subparser.
    """
    from dra_report.importers.rosbag import (
        DEFAULT_JOINT_TOPIC,
        DEFAULT_SKELETON_TOPIC,
        DEFAULT_TF_TOPIC,
        ROS_DISTROS,
    )
    from dra_report.scene import CONDITIONS, SCENARIOS

    p = subparsers.add_parser(
        "import",
        help="convert a recording (ROS bag, RTDE log, Azure Kinect JSON) into a scene folder",
        description="Convert a recording into a canonical scene folder: a ROS 1/ROS 2 bag "
        "(JointState and Azure Kinect MarkerArray skeletons), a UR RTDE CSV log or an Azure "
        "Kinect Body Tracking JSON file. Combine a robot stream and people from different "
        "files with --robot or --people. Prints what was found and what was dropped.",
    )
    p.add_argument("format", choices=FORMATS, metavar="FORMAT", help="rosbag | rtde | azure-kinect")
    p.add_argument(
        "sources",
        type=Path,
        nargs="+",
        metavar="SRC",
        help="bag folder, .bag/.mcap/.db3 file(s), RTDE .csv or body-tracking .json",
    )
    p.add_argument(
        "--out", type=Path, required=True, metavar="SCENE_DIR", help="scene folder to write"
    )
    p.add_argument(
        "--force", action="store_true", help="replace the scene files in an existing folder"
    )
    p.add_argument(
        "--cell",
        type=Path,
        metavar="CELL",
        help="cell file: joint names are checked against its URDF and people are "
        "mapped to its robot base frame",
    )
    p.add_argument(
        "--base-frame",
        metavar="FRAME",
        help="robot base frame (default: the cell's robot.base_frame, else 'base')",
    )
    p.add_argument(
        "--robot",
        type=Path,
        metavar="SRC",
        help="take the robot stream from this bag or RTDE log instead",
    )
    p.add_argument(
        "--people",
        type=Path,
        metavar="SRC",
        help="take the people from this body-tracking JSON or bag instead",
    )
    p.add_argument(
        "--transform",
        type=Path,
        metavar="FILE",
        help="camera-to-robot-base transform (YAML: translation + quaternion w,x,y,z, "
        "or a 4x4 matrix); overrides /tf_static",
    )
    p.add_argument(
        "--joint-topic",
        default=DEFAULT_JOINT_TOPIC,
        metavar="TOPIC",
        help="sensor_msgs/JointState topic (default: %(default)s)",
    )
    p.add_argument(
        "--skeleton-topic",
        default=DEFAULT_SKELETON_TOPIC,
        metavar="TOPIC",
        help="visualization_msgs/MarkerArray topic (default: %(default)s)",
    )
    p.add_argument(
        "--tf-topic",
        default=DEFAULT_TF_TOPIC,
        metavar="TOPIC",
        help="static transforms topic (default: %(default)s)",
    )
    p.add_argument(
        "--ros-distro",
        default="humble",
        choices=ROS_DISTROS,
        help="message definitions for bags without embedded ones (default: %(default)s)",
    )
    p.add_argument(
        "--time-origin",
        default="first",
        metavar="first|keep|SECONDS",
        help="t = 0 at the first sample (first, default), source times kept (keep), "
        "or this many source-clock seconds subtracted",
    )
    p.add_argument(
        "--robot-offset-s",
        type=float,
        default=0.0,
        metavar="S",
        help="written to scene.yaml time_offset_s.robot (default: 0)",
    )
    p.add_argument(
        "--human-offset-s",
        type=float,
        default=0.0,
        metavar="S",
        help="written to scene.yaml time_offset_s.human (default: 0)",
    )
    p.add_argument(
        "--head-orientation",
        action="store_true",
        help="also write head.csv from the Azure Kinect HEAD joint orientation",
    )
    p.add_argument("--name", help="scene name (default: the output folder's name)")
    p.add_argument("--scenario", default="other", choices=SCENARIOS, help="default: %(default)s")
    p.add_argument(
        "--condition", default="unknown", choices=CONDITIONS, help="default: %(default)s"
    )
    p.add_argument("--description", default="", help="free text for scene.yaml")
    p.add_argument(
        "--stream-format",
        default="csv",
        choices=("csv", "parquet"),
        help="format of the stream files (default: %(default)s)",
    )
    p.set_defaults(handler=cmd_import)
    return p


def _time_origin(value: str) -> str | float:
    if value in ("first", "keep"):
        return value
    try:
        return float(value)
    except ValueError:
        raise InputError(
            None,
            [Problem("--time-origin", f"'{value}'; allowed: first, keep or a number of seconds")],
        ) from None


def _kind(path: Path) -> str:
    """Guess the format of a --robot/--people source from its name."""
    suffix = path.suffix.lower()
    if path.is_dir() or suffix in (".bag", ".mcap", ".db3"):
        return "rosbag"
    if suffix == ".json":
        return "azure-kinect"
    return "rtde"


def cmd_import(args: argparse.Namespace) -> int:
    """``dra-report import FORMAT SRC... --out SCENE_DIR``."""
    from dra_report.importers.azure_kinect import read_azure_kinect
    from dra_report.importers.rosbag import read_rosbag
    from dra_report.importers.rtde import read_rtde
    from dra_report.importers.scene import build_scene
    from dra_report.importers.transform import load_transform
    from dra_report.scene import check_joint_names, save_scene, validate_scene
    from dra_report.skeletons import load_skeleton

    out: Path = args.out
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not args.force:
        raise InputError(
            out,
            [Problem("--out", "exists and is not empty; choose another folder or give --force")],
        )
    fmt: str = args.format
    sources: list[Path] = list(args.sources)
    if fmt != "rosbag" and len(sources) != 1:
        raise InputError(None, [Problem("SRC", f"{fmt} reads one file; got {len(sources)}")])
    if fmt == "rtde" and args.robot is not None:
        raise InputError(None, [Problem("--robot", "an RTDE log is already the robot stream")])
    if fmt == "azure-kinect" and args.people is not None:
        raise InputError(None, [Problem("--people", "an Azure Kinect file is already the people")])

    joint_names = None
    urdf_name = ""
    base_frame = args.base_frame or "base"
    cell = None
    if args.cell is not None:
        from dra_report.cell import load_cell

        cell = load_cell(args.cell)
        joint_names = cell.robot.joint_names
        urdf_name = cell.urdf_path.name
        base_frame = args.base_frame or cell.robot.base_frame
    transform = load_transform(args.transform) if args.transform is not None else None
    origin = _time_origin(args.time_origin)
    ros = {
        "joint_topic": args.joint_topic,
        "skeleton_topic": args.skeleton_topic,
        "tf_topic": args.tf_topic,
        "ros_distro": args.ros_distro,
    }

    def read(kind: str, paths: list[Path], *, robot: bool, people: bool) -> Any:
        if kind == "rosbag":
            return read_rosbag(
                paths,
                robot=robot,
                people=people,
                joint_names=joint_names,
                urdf_name=urdf_name,
                base_frame=base_frame,
                transform=transform,
                time_origin=origin,
                head_orientation=args.head_orientation,
                **ros,
            )
        if kind == "rtde":
            return read_rtde(
                paths[0], joint_names=joint_names, time_origin=origin, base_frame=base_frame
            )
        return read_azure_kinect(
            paths[0],
            transform=transform,
            base_frame=base_frame,
            time_origin=origin,
            head_orientation=args.head_orientation,
        )

    if fmt in ("rtde", "azure-kinect"):
        missing = "--people" if fmt == "rtde" else "--robot"
        other = args.people if fmt == "rtde" else args.robot
        if other is None:
            what = "people" if fmt == "rtde" else "robot stream"
            raise InputError(
                sources[0],
                [Problem(missing, f"a {fmt} file has no {what}; give it with {missing} SRC")],
            )
    main = read(
        fmt,
        sources,
        robot=fmt != "azure-kinect" and args.robot is None,
        people=fmt != "rtde" and args.people is None,
    )
    robot_result = main
    people_result = main
    if args.robot is not None:
        robot_result = read(_kind(args.robot), [args.robot], robot=True, people=False)
    if args.people is not None:
        people_result = read(_kind(args.people), [args.people], robot=False, people=True)

    scene, notes = build_scene(
        robot_result,
        people_result,
        name=args.name or out.resolve().name,
        scenario=args.scenario,
        condition=args.condition,
        description=args.description,
        robot_offset_s=args.robot_offset_s,
        human_offset_s=args.human_offset_s,
        source_names=[p.name for p in [*sources, *(x for x in (args.robot, args.people) if x)]],
    )
    skeleton = load_skeleton(scene.meta.skeleton)
    warnings = validate_scene(scene, skeleton)
    if cell is not None:
        check_joint_names(scene, cell.robot.joint_names, urdf=cell.urdf_path.name)
    for result in dict.fromkeys([main, robot_result, people_result]):
        print(result.report.format_text())
    for note in notes:
        print(f"note: {note}")
    for warning in warnings:
        print(f"dra-report: warning: {warning}", file=sys.stderr)
    folder = save_scene(scene, out, format=args.stream_format, overwrite=args.force)
    print(f"scene '{scene.meta.name}' written to {folder}")
    return 0
