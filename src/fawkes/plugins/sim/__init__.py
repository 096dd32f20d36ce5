"""``sim``: a simulated robot in a 2-D world (SPEC §21).

A round differential-drive base with a 360° laser in the world of a map file (``/demo/map``,
default the bundled ``office`` map), commanded through ``MotorInterface::Motor`` messages,
publishing odometry, laser scans, the ground-truth pose and a bumper, and providing the
simulation clock (``TimeSourceAspect``). See ``docs/demo.md``.

Threads: :class:`SimClockThread` (PRE_LOOP: the clock), :class:`SimThread`
(SENSOR_ACQUIRE: physics, motor messages, sensors) and, with the ``web`` extra installed,
:class:`~fawkes.plugins.sim.web.SimMapWebThread` (serves the map to the web view's robot view
at ``GET /api/demo/map``).
"""

from __future__ import annotations

import importlib.util

from fawkes.core import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.sim.base import BaseParams, DiffDriveBase
from fawkes.plugins.sim.clock import SimClock, SimClockThread, stepped_mode
from fawkes.plugins.sim.thread import SimThread

__all__ = [
    "BaseParams",
    "DiffDriveBase",
    "SimClock",
    "SimClockThread",
    "SimPlugin",
    "SimThread",
    "stepped_mode",
]


class SimPlugin(Plugin):
    """The simulated world, base, laser and clock."""

    description = "Simulated differential-drive robot with a 360° laser in a 2-D world"

    def threads(self) -> list[Thread]:
        clock = SimClockThread()
        threads: list[Thread] = [clock, SimThread(clock.sim_clock)]
        if importlib.util.find_spec("starlette") is not None:  # the web extra
            from fawkes.plugins.sim.web import SimMapWebThread

            threads.append(SimMapWebThread())
        return threads
