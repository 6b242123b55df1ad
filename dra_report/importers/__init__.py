"""Importers for real recordings: one module per outside format, one common result type.

- :mod:`~dra_report.importers.rosbag`: ROS 1 bags, ROS 2 bags (sqlite3, MCAP) and ``.mcap``
  files: ``sensor_msgs/JointState`` and Azure Kinect ``visualization_msgs/MarkerArray``
  skeletons, camera transform from ``/tf_static``;
- :mod:`~dra_report.importers.rtde`: UR RTDE CSV logs;
- :mod:`~dra_report.importers.azure_kinect`: Azure Kinect Body Tracking offline JSON.

Each reader returns an :class:`ImportResult` (streams in the robot base frame plus an
:class:`ImportReport` of what was found and dropped); :func:`build_scene` combines a robot
stream and people from different sources into a :class:`~dra_report.scene.Scene`, and
:func:`register_cli` adds ``dra-report import``.
"""

from dra_report.importers.azure_kinect import read_azure_kinect
from dra_report.importers.cli import cmd_import, register_cli
from dra_report.importers.result import (
    Dropped,
    ImportReport,
    ImportResult,
    StreamSummary,
    TopicSummary,
)
from dra_report.importers.rosbag import read_rosbag
from dra_report.importers.rtde import read_rtde
from dra_report.importers.scene import build_scene
from dra_report.importers.transform import RigidTransform, load_transform

__all__ = [
    "Dropped",
    "ImportReport",
    "ImportResult",
    "RigidTransform",
    "StreamSummary",
    "TopicSummary",
    "build_scene",
    "cmd_import",
    "load_transform",
    "read_azure_kinect",
    "read_rosbag",
    "read_rtde",
    "register_cli",
]
