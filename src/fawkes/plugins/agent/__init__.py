"""``agent``: patrols waypoints through the navigator (SPEC §21).

Sends the waypoints of ``/demo/agent/waypoints`` one after the other to
``NavigatorInterface::Navigator`` at the THINK hook, goes on to the next one when the
navigator reports ``final`` (reached or failed), and logs each arrival. ``SwitchInterface::Agent``
turns patrolling on and off. See :mod:`fawkes.plugins.agent.thread` and ``docs/demo.md``.
"""

from __future__ import annotations

from fawkes.core import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.agent.thread import AgentThread, Waypoint, parse_waypoints

__all__ = ["AgentPlugin", "AgentThread", "Waypoint", "parse_waypoints"]


class AgentPlugin(Plugin):
    """A patrol agent."""

    description = "Agent: patrols the waypoints of /demo/agent/waypoints via the navigator"

    def threads(self) -> list[Thread]:
        return [AgentThread()]
