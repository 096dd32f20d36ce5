"""``navigator``: A* path planning and laser-based path following (SPEC §21).

Accepts goals through ``NavigatorInterface::Navigator`` (CartesianGoto and its variants,
PolarGoto, PlaceGoto, Turn, Stop, the Set*Message parameters), plans on the map
(:class:`GlobalPlanner`), publishes the path in ``NavPathInterface::NavPath`` and drives the
base through ``MotorInterface::Motor`` at the ACT hook. See ``docs/demo.md``.
"""

from __future__ import annotations

from fawkes.core import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.navigator.follower import DriveLimits, PathFollower, drive_command, safe_command
from fawkes.plugins.navigator.planner import GlobalPlanner, PlanResult
from fawkes.plugins.navigator.thread import NavigatorThread

__all__ = [
    "DriveLimits",
    "GlobalPlanner",
    "NavigatorPlugin",
    "NavigatorThread",
    "PathFollower",
    "PlanResult",
    "drive_command",
    "safe_command",
]


class NavigatorPlugin(Plugin):
    """Global A* planning and local laser-based obstacle avoidance."""

    description = "Navigator: A* on the map, path following with laser obstacle avoidance"

    def threads(self) -> list[Thread]:
        return [NavigatorThread()]
