"""``agent``: patrols waypoints through the skiller (SPEC §19, §21).

A state machine at the THINK hook (:class:`Patrol`) that takes control of
``SkillerInterface::Skiller`` and sends ``goto`` skill strings for the waypoints of
``/demo/agent/waypoints`` one after the other, reacting to FINAL and FAILED (retry, skip a
waypoint, say something). ``SwitchInterface::Agent`` turns patrolling on and off. Depends on
the ``skiller`` plugin. See :mod:`fawkes.plugins.agent.thread` and ``docs/skiller.md``.
"""

from __future__ import annotations

from fawkes.core import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.agent.thread import AgentThread, Patrol, Waypoint, parse_waypoints

__all__ = ["AgentPlugin", "AgentThread", "Patrol", "Waypoint", "parse_waypoints"]


class AgentPlugin(Plugin):
    """A patrol agent."""

    description = "Agent: patrols the waypoints of /demo/agent/waypoints with skills (skiller)"
    depends = ("skiller",)

    def threads(self) -> list[Thread]:
        return [AgentThread()]
