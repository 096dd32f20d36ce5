"""``fawkesnet``: serve the C++ Fawkes network protocol (SPEC §15.1).

Loading this plugin lets the C++ tools work against fawkes-py: ``ffplugin`` (plugin manager),
``ffconfig`` (configuration), ``fflogview`` (log) and any C++ ``RemoteBlackBoard`` (a C++
``bbsync`` peer, your own tools). It listens on ``/fawkes/fawkesnet/listen``
(``"host:port"``, default ``127.0.0.1:1910``: loopback only unless configured otherwise; a
list of entries listens on each, ``"host:port/1.3"`` speaking release 1.3.0's blackboard
dialect there) and limits what clients can hold (``max_connections``, ``max_buffered_bytes``,
``max_interfaces_per_client``).
See ``docs/interop.md``.
"""

from fawkes.core import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.fawkesnet.thread import (
    DEFAULT_LISTEN,
    LISTEN_KEY,
    MAX_BUFFERED_KEY,
    MAX_CONNECTIONS_KEY,
    MAX_INTERFACES_KEY,
    FawkesNetThread,
    listen_endpoints,
)

__all__ = [
    "DEFAULT_LISTEN",
    "LISTEN_KEY",
    "MAX_BUFFERED_KEY",
    "MAX_CONNECTIONS_KEY",
    "MAX_INTERFACES_KEY",
    "FawkesNetPlugin",
    "FawkesNetThread",
    "listen_endpoints",
]


class FawkesNetPlugin(Plugin):
    """Serves plugin manager, blackboard, configuration and log over the Fawkes protocol."""

    description = "Fawkes network protocol server (C++ tools and RemoteBlackBoard)"

    def threads(self) -> list[Thread]:
        """The one thread that runs the server."""
        return [FawkesNetThread(self.name or "fawkesnet")]


PLUGIN = FawkesNetPlugin
