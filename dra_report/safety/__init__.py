"""The cell's safety configuration, checked against the recordings (docs/method.md section 10).

A cell's ``safety`` section declares the zones its floor scanners watch (:mod:`.zones`) and the
robot's TCP speed limits per mode (:mod:`.limits`). :mod:`.conformance` checks every frame of a
recording against them (who is in which zone since when, the speed then allowed, violations),
:mod:`.standstill` gives the speed of the robot's fastest point for the ``stop`` zones,
:mod:`.sizing` sizes every zone by ISO 13855, and :mod:`.checks` cross-checks the risk
register's ``implements`` against the cell.
"""

from __future__ import annotations

from dra_report.safety.limits import SpeedLimits, limits_of
from dra_report.safety.zones import ZONE_ACTIONS, Zone, polygon_problem, zones_of

__all__ = [
    "ZONE_ACTIONS",
    "SpeedLimits",
    "Zone",
    "limits_of",
    "polygon_problem",
    "zones_of",
]
