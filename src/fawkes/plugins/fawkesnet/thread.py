"""``FawkesNetThread``: runs the Fawkes network server with the four component handlers.

The thread itself only owns the server: :meth:`init` binds the address and starts the
server's network thread, :meth:`finalize` stops and joins it (closing every instance remote
clients had open). It never runs in a main-loop hook.
"""

from __future__ import annotations

from typing import Any

from fawkes.aspect import BlackBoardAspect, ConfigurableAspect, LoggingAspect, PluginDirectorAspect
from fawkes.core import OpMode, Thread
from fawkes.netcomm.handlers import (
    BlackBoardNetworkHandler,
    ConfigNetworkHandler,
    NetworkLoggerHandler,
    PluginNetworkHandler,
)
from fawkes.netcomm.server import FawkesNetworkServer, parse_address

__all__ = ["DEFAULT_LISTEN", "LISTEN_KEY", "FawkesNetThread"]

#: Config key of the listen address.
LISTEN_KEY = "/fawkes/fawkesnet/listen"
#: Default listen address (loopback, the C++ Fawkes port).
DEFAULT_LISTEN = "127.0.0.1:1910"


class FawkesNetThread(
    Thread, BlackBoardAspect, ConfigurableAspect, LoggingAspect, PluginDirectorAspect
):
    """The ``fawkesnet`` plugin's thread.

    Args:
        plugin_name: The name the plugin is loaded as; it cannot be unloaded over its own
            connection.

    Attributes:
        server: The running server (after ``init()``); ``server.port`` is the bound port.
    """

    def __init__(self, plugin_name: str = "fawkesnet") -> None:
        super().__init__("FawkesNetworkThread", OpMode.WAIT_FOR_WAKEUP)
        self.plugin_name = plugin_name
        self.server: FawkesNetworkServer | None = None

    def init(self) -> None:
        """Bind the configured address and start serving.

        ``/fawkes/fawkesnet/listen`` is ``"host:port"`` (or a bare port number, meaning
        loopback).

        Raises:
            NetworkError: If the address cannot be bound.
            ValueError: If the configured address is malformed.
        """
        listen = self.config.get_value(LISTEN_KEY, DEFAULT_LISTEN)
        if isinstance(listen, int) and not isinstance(listen, bool):
            listen = f"127.0.0.1:{listen}"  # a bare port number: loopback
        if not isinstance(listen, str):
            raise ValueError(f"{LISTEN_KEY} must be 'host:port', got {listen!r}")
        host, port = parse_address(listen)
        server = FawkesNetworkServer(host, port)
        logger: Any = self.logger
        root_logger = getattr(logger, "logger", logger)
        handlers = [
            PluginNetworkHandler(
                self.plugin_manager, server, logger, protected=(self.plugin_name,)
            ),
            BlackBoardNetworkHandler(self.blackboard, server),
            ConfigNetworkHandler(self.config, server),
        ]
        if hasattr(root_logger, "add_listener"):
            handlers.append(NetworkLoggerHandler(root_logger, server))
        for h in handlers:
            server.add_handler(h)
        try:
            server.start()
        except BaseException:
            for h in handlers:
                h.shutdown()
            raise
        self.server = server
        self.logger.log_info(
            self.name, "Fawkes network protocol on %s:%d", server.host, server.port
        )

    def finalize(self) -> None:
        """Stop the server (joins its threads, closes the remote clients' instances)."""
        server, self.server = self.server, None
        if server is not None:
            server.stop()
