"""``navigator``: A* path planning and laser-based path following (SPEC §21).

Accepts goals through ``NavigatorInterface::Navigator`` (CartesianGoto and its variants,
PolarGoto, PlaceGoto, Turn, Stop, the Set*Message parameters), plans on the map
(:class:`GlobalPlanner`), publishes the path in ``NavPathInterface::NavPath`` and drives the
base through ``MotorInterface::Motor`` at the ACT hook. The A* searches run in a continuous
thread of the plugin (:class:`PlanningThread`), not at the hook. See ``docs/demo.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fawkes.core import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.navigator.follower import DriveLimits, PathFollower, drive_command, safe_command
from fawkes.plugins.navigator.planner import GlobalPlanner, PlanResult
from fawkes.plugins.navigator.planning import PlanningThread
from fawkes.plugins.navigator.thread import NavigatorThread, warm_up

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = [
    "DriveLimits",
    "GlobalPlanner",
    "NavigatorPlugin",
    "NavigatorThread",
    "PathFollower",
    "PlanResult",
    "PlanningThread",
    "drive_command",
    "safe_command",
]


class NavigatorPlugin(Plugin):
    """Global A* planning and local laser-based obstacle avoidance."""

    description = "Navigator: A* on the map, path following with laser obstacle avoidance"

    def threads(self) -> list[Thread]:
        """The ACT thread and the continuous thread that runs its A* searches."""
        planning = PlanningThread()
        return [planning, NavigatorThread(planning)]

    @staticmethod
    def _warm_up(config: ConfigReader) -> None:
        """Compute the planner's distance grid ahead (an isolated worker's warm-up,
        :mod:`fawkes.isolation.worker`); ``init()`` finds it in the map's cache."""
        warm_up(config)
