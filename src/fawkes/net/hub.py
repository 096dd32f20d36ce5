"""``NetworkHub``: one application's presence on the Zenoh network.

The hub opens the application's Zenoh session and serves, below ``fawkes/<instance>``:
the blackboard (:mod:`fawkes.net._server`), remote control requests of the ``fawkes`` tools
(:mod:`fawkes.net.control`) and the log (every record as JSON on ``fawkes/<instance>/log``).
Its liveliness token ``fawkes/<instance>/alive`` tells remote sides that it is up; it is
declared last on start and undeclared first on stop.

Configuration (all optional; an empty configuration gives a peer on ``tcp/127.0.0.1:7447``):

================================== ======== =============================================
key                                default  meaning
================================== ======== =============================================
``/fawkes/instance_name``          host     the instance name
``/fawkes/network/enable``         false    start the hub with the application
``/fawkes/network/mode``           peer     ``peer``, ``client`` or ``router``
``/fawkes/network/listen``         [tcp/127.0.0.1:7447] endpoints to listen on
``/fawkes/network/connect``        []       endpoints to connect to
``/fawkes/network/multicast_scouting`` false find peers by multicast
``/fawkes/network/lease_ms``       Zenoh's  lease of the hub's links (ms)
``/fawkes/network/data_congestion`` drop    ``drop`` or ``block`` for data publications
``/fawkes/network/zenoh_config_file`` —     a Zenoh JSON5 file to start from (TLS, ACL)
``/fawkes/network/zenoh/<key>``    —        any Zenoh key, e.g.
                                            ``.../zenoh/transport/link/tls/root_ca_certificate``
================================== ======== =============================================
"""

from __future__ import annotations

import logging
import threading
from typing import TYPE_CHECKING, Any

import zenoh

from fawkes.errors import ConfigError, NetworkError
from fawkes.net._server import BlackBoardServer
from fawkes.net.frames import encode_json
from fawkes.net.keys import Keys, default_instance_name
from fawkes.net.session import MODES, close_session, open_session, undeclare, zenoh_config

if TYPE_CHECKING:
    from fawkes.app import Application
    from fawkes.logging.record import LogRecord
    from fawkes.net.control import ControlService

__all__ = ["DEFAULT_LISTEN", "NetworkHub", "NetworkSettings"]

_log = logging.getLogger("fawkes.net")

#: The default listen endpoint (loopback only).
DEFAULT_LISTEN = ("tcp/127.0.0.1:7447",)
_PREFIX = "/fawkes/network"
_ZENOH_PREFIX = f"{_PREFIX}/zenoh/"


def _strings(config: Any, path: str, default: tuple[str, ...]) -> list[str]:
    value = config.get_value(path, list(default))
    if isinstance(value, str):
        value = [v.strip() for v in value.split(",") if v.strip()]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"{path} must be a list of endpoint strings, got {value!r}", path=path)
    return list(value)


class NetworkSettings:
    """The hub's settings, read from a configuration (see the module documentation).

    Raises:
        ConfigError: If a value is unusable.
    """

    def __init__(self, config: Any) -> None:
        name = config.get_value("/fawkes/instance_name", "") or default_instance_name()
        try:
            self.instance = Keys(str(name)).instance
        except ValueError as e:
            raise ConfigError(f"/fawkes/instance_name: {e}", path="/fawkes/instance_name") from e
        self.enabled = bool(config.get_value(f"{_PREFIX}/enable", False))
        self.mode = str(config.get_value(f"{_PREFIX}/mode", "peer"))
        if self.mode not in MODES:
            raise ConfigError(
                f"{_PREFIX}/mode must be one of {', '.join(MODES)}, got {self.mode!r}",
                path=f"{_PREFIX}/mode",
            )
        self.listen = _strings(config, f"{_PREFIX}/listen", DEFAULT_LISTEN)
        self.connect = _strings(config, f"{_PREFIX}/connect", ())
        self.multicast = bool(config.get_value(f"{_PREFIX}/multicast_scouting", False))
        lease = config.get_value(f"{_PREFIX}/lease_ms", None)
        if lease is not None and (isinstance(lease, bool) or not isinstance(lease, int)):
            raise ConfigError(f"{_PREFIX}/lease_ms must be an integer", path=f"{_PREFIX}/lease_ms")
        self.lease_ms: int | None = lease
        congestion = str(config.get_value(f"{_PREFIX}/data_congestion", "drop")).lower()
        if congestion not in ("drop", "block"):
            raise ConfigError(
                f"{_PREFIX}/data_congestion must be drop or block, got {congestion!r}",
                path=f"{_PREFIX}/data_congestion",
            )
        self.congestion = (
            zenoh.CongestionControl.DROP if congestion == "drop" else zenoh.CongestionControl.BLOCK
        )
        file = config.get_value(f"{_PREFIX}/zenoh_config_file", "")
        self.config_file: str | None = str(file) if file else None
        self.extra: dict[str, Any] = {}
        search = getattr(config, "search", None)
        if callable(search):
            for entry in search(_ZENOH_PREFIX):
                self.extra[entry.path[len(_ZENOH_PREFIX) :]] = entry.value

    def zenoh_config(self) -> zenoh.Config:
        """The Zenoh configuration of the hub's session."""
        return zenoh_config(
            mode=self.mode,
            listen=self.listen if self.mode != "client" else (),
            connect=self.connect,
            multicast_scouting=self.multicast,
            lease_ms=self.lease_ms,
            config_file=self.config_file,
            extra=self.extra,
        )


class NetworkHub:
    """The Zenoh presence of one :class:`~fawkes.app.Application`.

    Args:
        app: The application whose blackboard, log and control it serves.
        settings: The settings (default: read from ``app.config``).

    Raises:
        ConfigError: If the network configuration is unusable.
    """

    def __init__(self, app: Application, settings: NetworkSettings | None = None) -> None:
        self.app = app
        self.settings = settings or NetworkSettings(app.config)
        self.keys = Keys(self.settings.instance)
        self._lock = threading.Lock()
        self._session: zenoh.Session | None = None
        self._server: BlackBoardServer | None = None
        self._control: ControlService | None = None
        self._token: zenoh.LivelinessToken | None = None
        self._log_pub: zenoh.Publisher | None = None
        self._in_log = threading.local()

    @property
    def instance_name(self) -> str:
        """The instance name (the second chunk of every key)."""
        return self.keys.instance

    @property
    def session(self) -> zenoh.Session:
        """The hub's Zenoh session (for ``NetworkAspect`` threads).

        Raises:
            NetworkError: If the hub is not running.
        """
        s = self._session
        if s is None:
            raise NetworkError(f"the network hub of {self.instance_name!r} is not running")
        return s

    def is_running(self) -> bool:
        """True between a successful ``start()`` and ``stop()``."""
        return self._session is not None

    def statistics(self) -> dict[str, int]:
        """Counts of served remote instances and of rejected bad inputs."""
        server = self._server
        return server.stats() if server is not None else {"exports": 0, "proxies": 0, "errors": 0}

    def start(self) -> None:
        """Open the session and serve; idempotent.

        Raises:
            NetworkError: If the session cannot be opened (e.g. the listen port is taken).
        """
        with self._lock:
            if self._session is not None:
                return
            s = self.settings
            session = open_session(
                s.zenoh_config(), f"the network hub of {s.instance!r} (listen {s.listen})"
            )
            try:
                server = BlackBoardServer(session, self.keys, self.app.blackboard, s.congestion)
                server.start()
                self._server = server
                self._control = self._make_control(session)
                self._log_pub = session.declare_publisher(self.keys.log)
                self.app.logger.add_listener(self._on_log)
                self._token = session.liveliness().declare_token(self.keys.alive)
            except BaseException:
                self._teardown(session)
                raise
            self._session = session
        _log.info("network: instance %s serving (listen %s)", s.instance, ", ".join(s.listen))

    def _make_control(self, session: zenoh.Session) -> ControlService | None:
        try:
            from fawkes.control.handlers import ControlHandlers
            from fawkes.net.control import ControlService
        except ImportError:  # pragma: no cover - control is part of the package
            return None
        service = ControlService(session, self.keys, ControlHandlers(self.app, self.instance_name))
        service.start()
        return service

    def stop(self) -> None:
        """Stop serving and close the session; idempotent."""
        with self._lock:
            session, self._session = self._session, None
            if session is not None:
                self._teardown(session)

    def _teardown(self, session: zenoh.Session) -> None:
        token, self._token = self._token, None
        undeclare(token)
        try:
            self.app.logger.remove_listener(self._on_log)
        except Exception:
            _log.exception("network: removing the log listener failed")
        control, self._control = self._control, None
        if control is not None:
            control.stop()
        server, self._server = self._server, None
        if server is not None:
            server.stop()
        pub, self._log_pub = self._log_pub, None
        undeclare(pub)
        close_session(session)

    def _on_log(self, record: LogRecord) -> None:
        pub = self._log_pub
        if pub is None or getattr(self._in_log, "active", False):
            return
        self._in_log.active = True
        try:
            pub.put(encode_json(record.to_dict()))
        except zenoh.ZError:
            pass
        finally:
            self._in_log.active = False

    def __repr__(self) -> str:
        state = "running" if self.is_running() else "stopped"
        return f"<NetworkHub {self.instance_name} {state}>"
