"""``FawkesNetThread``: runs the Fawkes network server with the four component handlers.

The thread itself only owns the server: :meth:`init` binds the address and starts the
server's network thread, :meth:`finalize` stops and joins it (closing every instance remote
clients had open). It never runs in a main-loop hook.
"""

from __future__ import annotations

from fawkes.aspect import BlackBoardAspect, ConfigurableAspect, LoggingAspect, PluginDirectorAspect
from fawkes.core import OpMode, Thread
from fawkes.netcomm.handler import FawkesNetworkHandler
from fawkes.netcomm.handlers import (
    BlackBoardNetworkHandler,
    ConfigNetworkHandler,
    NetworkLoggerHandler,
    PluginNetworkHandler,
)
from fawkes.netcomm.handlers.blackboard import DEFAULT_MAX_INTERFACES_PER_CLIENT
from fawkes.netcomm.server import (
    DEFAULT_MAX_BUFFERED,
    DEFAULT_MAX_CONNECTIONS,
    Endpoint,
    FawkesNetworkServer,
    parse_endpoint,
)

__all__ = [
    "DEFAULT_LISTEN",
    "LISTEN_KEY",
    "MAX_BUFFERED_KEY",
    "MAX_CONNECTIONS_KEY",
    "MAX_INTERFACES_KEY",
    "FawkesNetThread",
    "listen_endpoints",
]

#: Config key of the listen address(es).
LISTEN_KEY = "/fawkes/fawkesnet/listen"
#: Default listen address (loopback, the C++ Fawkes port).
DEFAULT_LISTEN = "127.0.0.1:1910"
#: Config key: clients served at a time.
MAX_CONNECTIONS_KEY = "/fawkes/fawkesnet/max_connections"
#: Config key: bytes of unfinished incoming frames all clients together may hold.
MAX_BUFFERED_KEY = "/fawkes/fawkesnet/max_buffered_bytes"
#: Config key: instances one client may hold open.
MAX_INTERFACES_KEY = "/fawkes/fawkesnet/max_interfaces_per_client"


def listen_endpoints(value: object) -> list[Endpoint]:
    """The endpoints of a ``/fawkes/fawkesnet/listen`` value.

    One entry or a list of them; an entry is ``"host:port"`` (the newer ``master``
    blackboard dialect), ``"host:port/1.3"`` (release 1.3.0 clients) or ``"host:port/master"``,
    or a bare port number (loopback).

    Raises:
        ValueError: If the value or an entry is malformed (naming the key).
    """
    entries = value if isinstance(value, list) else [value]
    if not entries:
        raise ValueError(f"{LISTEN_KEY} is an empty list: give at least one 'host:port'")
    out: list[Endpoint] = []
    for entry in entries:
        if isinstance(entry, int) and not isinstance(entry, bool):
            entry = f"127.0.0.1:{entry}"  # a bare port number: loopback
        if not isinstance(entry, str):
            raise ValueError(f"{LISTEN_KEY} entries are 'host:port[/dialect]', got {entry!r}")
        try:
            out.append(parse_endpoint(entry))
        except ValueError as e:
            raise ValueError(f"{LISTEN_KEY}: {e}") from None
    return out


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

        ``/fawkes/fawkesnet/listen`` is one endpoint or a list (see
        :func:`listen_endpoints`); the limits come from ``max_connections``,
        ``max_buffered_bytes`` and ``max_interfaces_per_client`` under ``/fawkes/fawkesnet``.

        Raises:
            NetworkError: If an address cannot be bound.
            ValueError: If a configured address or limit is malformed.
        """
        endpoints = listen_endpoints(self.config.get_value(LISTEN_KEY, DEFAULT_LISTEN))
        first, *more = endpoints
        server = FawkesNetworkServer(
            first.host,
            first.port,
            dialect=first.dialect,
            max_connections=self._limit(MAX_CONNECTIONS_KEY, DEFAULT_MAX_CONNECTIONS),
            max_buffered=self._limit(MAX_BUFFERED_KEY, DEFAULT_MAX_BUFFERED),
        )
        for ep in more:
            server.add_endpoint(ep.host, ep.port, ep.dialect)
        # Every limit is read before the first handler exists: the plugin handler starts its
        # worker thread at once, and a bad value read after it would leave that thread behind.
        per_client = self._limit(MAX_INTERFACES_KEY, DEFAULT_MAX_INTERFACES_PER_CLIENT)
        logger = self.logger
        root_logger = logger.logger
        handlers: list[FawkesNetworkHandler] = []
        try:
            handlers.append(
                PluginNetworkHandler(
                    self.plugin_manager, server, logger, protected=(self.plugin_name,)
                )
            )
            handlers.append(
                BlackBoardNetworkHandler(
                    self.blackboard, server, max_interfaces_per_client=per_client
                )
            )
            handlers.append(ConfigNetworkHandler(self.config, server))
            if hasattr(root_logger, "add_listener"):
                handlers.append(NetworkLoggerHandler(root_logger, server))
            for h in handlers:
                server.add_handler(h)
            server.start()
        except BaseException:
            for h in handlers:
                h.shutdown()
            raise
        self.server = server
        for ep in server.endpoints():
            self.logger.log_info(
                self.name,
                "Fawkes network protocol on %s:%d (blackboard dialect %s)",
                ep.host,
                ep.port,
                ep.dialect.value,
            )

    def _limit(self, key: str, default: int) -> int:
        value = self.config.get_value(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{key} must be a positive whole number, got {value!r}")
        return value

    def finalize(self) -> None:
        """Stop the server (joins its threads, closes the remote clients' instances)."""
        server, self.server = self.server, None
        if server is not None:
            server.stop()
