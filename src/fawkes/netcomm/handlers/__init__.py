"""Server-side handlers of the four Fawkes network components.

Each handler serves one component of a :class:`~fawkes.netcomm.FawkesNetworkServer` from a
fawkes-py subsystem, as the C++ handlers do from theirs:

- :class:`PluginNetworkHandler` (component 1) — a :class:`~fawkes.plugin.PluginManager`;
- :class:`BlackBoardNetworkHandler` (component 2) — a :class:`~fawkes.blackboard.BlackBoard`;
- :class:`ConfigNetworkHandler` (component 3) — a :class:`~fawkes.config.Configuration`;
- :class:`NetworkLoggerHandler` (component 4) — a :class:`~fawkes.logging.Logger`.

The ``fawkesnet`` plugin wires all four to the application's subsystems.
"""

from fawkes.netcomm.handlers.blackboard import BlackBoardNetworkHandler
from fawkes.netcomm.handlers.config import ConfigNetworkHandler
from fawkes.netcomm.handlers.logger import NetworkLoggerHandler
from fawkes.netcomm.handlers.plugin import PluginNetworkHandler

__all__ = [
    "BlackBoardNetworkHandler",
    "ConfigNetworkHandler",
    "NetworkLoggerHandler",
    "PluginNetworkHandler",
]
