"""``localization``: the robot's pose from odometry, corrected by laser scan matching (SPEC §21).

Publishes ``Position3DInterface::Pose`` (frame ``map``) at SENSOR_PROCESS from
``MotorInterface::Motor`` odometry (with configurable noise) and ``Laser360Interface::Laser``
matched against the map. See :mod:`fawkes.plugins.localization.thread` and ``docs/demo.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fawkes.core import Thread
from fawkes.plugin import Plugin
from fawkes.plugins._demo.settings import resolve_types
from fawkes.plugins.localization.matcher import MatchResult, ScanMatcher
from fawkes.plugins.localization.thread import LocalizationThread, matching_grid

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = ["LocalizationPlugin", "LocalizationThread", "MatchResult", "ScanMatcher"]


class LocalizationPlugin(Plugin):
    """Odometry plus scan matching against the map."""

    description = "Pose from odometry (with noise) corrected by laser scan matching on the map"

    def threads(self) -> list[Thread]:
        return [LocalizationThread()]

    @staticmethod
    def _warm_up(config: ConfigReader) -> None:
        """Compute the scan matcher's distance grid and resolve the interface types ahead
        (an isolated worker's warm-up, :mod:`fawkes.isolation.worker`); ``init()`` finds the
        grid in the map's cache and the types built."""
        resolve_types(
            "MotorInterface", "Laser360Interface", "Position3DInterface", "LocalizationInterface"
        )
        matching_grid(config)
