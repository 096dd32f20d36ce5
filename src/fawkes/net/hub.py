"""``NetworkHub``: one application's presence on the Zenoh network.

The hub opens the application's Zenoh sessions and serves, below ``fawkes/<instance>``:
the blackboard (:mod:`fawkes.net._server`), remote control requests of the ``fawkes`` tools
(:mod:`fawkes.net.control`) and the log (every record as JSON on ``fawkes/<instance>/log``).
Its liveliness token ``fawkes/<instance>/alive`` tells remote sides that it is up; it is
declared last on start and undeclared first on stop.

Two trust domains, two sessions (see ``docs/security.md``):

- the **local** endpoint (``local`` in ``/fawkes/network/listen``, the default): a Unix socket
  ``unixsock-stream/<runtime dir>/<instance>.zenoh`` (mode 0600 in the 0700 runtime dir of the
  control sockets), one per instance, so instances run side by side and only this user can
  connect. Everything is served there, control included.
- the **network** endpoints (every other ``listen`` entry, ``connect``, multicast scouting):
  a second session serving the blackboard (read-only with ``/fawkes/network/read_only``) and
  the log. Control requests that change the instance (plugin load/unload/reload, config
  set/erase) are refused with an ``AccessDeniedError`` response unless every peer there is
  authenticated (``/fawkes/network/auth/dictionary_file`` or mutual TLS on ``tls/``
  endpoints only). A Zenoh access-control list on this session keeps remote sessions from
  publishing as the hub, answering for it, or listening to remote writers' frames.

Configuration (all optional; an empty configuration gives a peer on the local endpoint):

================================== ======== =============================================
key                                default  meaning
================================== ======== =============================================
``/fawkes/instance_name``          host     the instance name
``/fawkes/network/enable``         false    start the hub with the application
``/fawkes/network/mode``           peer     ``peer``, ``client`` or ``router`` (network)
``/fawkes/network/listen``         [local]  ``local`` and/or Zenoh endpoints to listen on
``/fawkes/network/connect``        []       endpoints to connect to
``/fawkes/network/multicast_scouting`` false find peers by multicast
``/fawkes/network/lease_ms``       Zenoh's  lease of the hub's links (ms)
``/fawkes/network/data_congestion`` drop    ``drop`` or ``block`` for data publications
``/fawkes/network/read_only``      false    network endpoints serve reading only
``/fawkes/network/local_link``     true     same-machine clients get data over a Unix socket
``/fawkes/network/local_link_max_clients`` 32 most same-machine links at a time
``/fawkes/network/auth/user``      —        this instance's user name (when it connects)
``/fawkes/network/auth/password``  —        this instance's password (when it connects)
``/fawkes/network/auth/dictionary_file`` —  ``user:password`` lines: peers must log in
``/fawkes/network/auth/tls/<key>`` —        ``root_ca_certificate``, ``listen_certificate``,
                                            ``listen_private_key``, ``connect_certificate``,
                                            ``connect_private_key``, ``enable_mtls``
``/fawkes/network/zenoh_config_file`` —     a Zenoh JSON5 file to start from (network)
``/fawkes/network/zenoh/<key>``    —        any Zenoh key (network session)
================================== ======== =============================================
"""

from __future__ import annotations

import logging
import os
import re
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import zenoh

from fawkes import _names
from fawkes.errors import ConfigError, NetworkError
from fawkes.net._local_link import DEFAULT_MAX_CLIENTS, LINK_STATS, LocalLinkServer
from fawkes.net._server import BlackBoardServer
from fawkes.net.frames import encode_json
from fawkes.net.keys import Keys, default_instance_name
from fawkes.net.session import (
    MODES,
    close_session,
    open_session,
    undeclare,
    zenoh_config,
    zenoh_message,
)

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader
    from fawkes.control.handlers import ControlTarget
    from fawkes.logging.record import LogRecord
    from fawkes.net.control import ControlService

__all__ = [
    "CONTROL_OPERATIONS",
    "DEFAULT_LISTEN",
    "LOCAL",
    "LOCAL_SUFFIX",
    "NetworkHub",
    "NetworkSettings",
    "local_endpoint",
    "redact",
]

_log = logging.getLogger("fawkes.net")

#: The ``listen`` entry that stands for the instance's owner-only Unix socket.
LOCAL = "local"
#: File name suffix of the local Zenoh sockets in the runtime dir.
LOCAL_SUFFIX = ".zenoh"
#: The default listen endpoints: the local socket only.
DEFAULT_LISTEN = (LOCAL,)
#: Control operations that change the instance: refused on unauthenticated network endpoints.
CONTROL_OPERATIONS = frozenset(
    {"plugin.load", "plugin.unload", "plugin.reload", "config.set", "config.erase"}
)
_PREFIX = "/fawkes/network"
_ZENOH_PREFIX = f"{_PREFIX}/zenoh/"
_AUTH = f"{_PREFIX}/auth"
_TLS_KEYS = (
    "root_ca_certificate",
    "listen_certificate",
    "listen_private_key",
    "connect_certificate",
    "connect_private_key",
)
# Secrets in log text: "token abc...", "token=abc...", "#token=...", "Bearer abc...".
_SECRET_RE = re.compile(r"(?i)(\btoken[\s=:]+|\bbearer\s+|\bpassword[\s=:]+)[^\s)&\"',;]{4,}")


def redact(text: str) -> str:
    """``text`` with access tokens and passwords replaced by ``<redacted>``.

    The log is published on the network (``fawkes/<instance>/log``); a secret that a plugin
    writes into a log line (the web view's token in its start-up URL) must not travel with it.
    """
    return _SECRET_RE.sub(lambda m: m.group(1) + "<redacted>", text)


def local_endpoint(instance: str, directory: Path | None = None) -> str:
    """The Zenoh endpoint of ``instance``'s owner-only local socket.

    Raises:
        ValueError: For an invalid instance name.
        NetworkError: If the path is too long for a Unix socket, or the runtime dir unsafe.
    """
    from fawkes.control import paths

    _names.check_instance_name(instance)
    d = directory if directory is not None else paths.runtime_dir()
    path = d / f"{instance}{LOCAL_SUFFIX}"
    if len(os.fsencode(path)) > paths.MAX_SOCKET_PATH:
        raise NetworkError(
            f"local Zenoh socket path {str(path)!r} is longer than {paths.MAX_SOCKET_PATH} "
            "bytes; set XDG_RUNTIME_DIR to a shorter directory"
        )
    return f"unixsock-stream/{path}"


def _strings(config: ConfigReader, path: str, default: tuple[str, ...]) -> list[str]:
    value: object = config.get_value(path, list(default))
    if isinstance(value, str):
        value = [v.strip() for v in value.split(",") if v.strip()]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"{path} must be a list of endpoint strings, got {value!r}", path=path)
    return [str(v) for v in value]


def _string(config: ConfigReader, path: str) -> str | None:
    value = config.get_value(path, None)
    if value is None or value == "":
        return None
    if not isinstance(value, str):
        raise ConfigError(f"{path} must be a string, got {value!r}", path=path)
    return value


def _bool(config: ConfigReader, path: str, default: bool) -> bool:
    value = config.get_value(path, default)
    if not isinstance(value, bool):
        raise ConfigError(f"{path} must be true or false, got {value!r}", path=path)
    return value


class NetworkSettings:
    """The hub's settings, read from a configuration (see the module documentation).

    Raises:
        ConfigError: If a value is unusable.
    """

    def __init__(self, config: ConfigReader) -> None:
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
        self.read_only = _bool(config, f"{_PREFIX}/read_only", False)
        self.local_link = _bool(config, f"{_PREFIX}/local_link", True)
        most = config.get_value(f"{_PREFIX}/local_link_max_clients", DEFAULT_MAX_CLIENTS)
        if isinstance(most, bool) or not isinstance(most, int) or most < 1:
            raise ConfigError(
                f"{_PREFIX}/local_link_max_clients must be a positive integer, got {most!r}",
                path=f"{_PREFIX}/local_link_max_clients",
            )
        self.local_link_max_clients = most
        file = config.get_value(f"{_PREFIX}/zenoh_config_file", "")
        self.config_file: str | None = str(file) if file else None
        self.extra: dict[str, object] = {}
        for entry in config.search(_ZENOH_PREFIX):
            self.extra[entry.path[len(_ZENOH_PREFIX) :]] = entry.value
        self.auth_user = _string(config, f"{_AUTH}/user")
        self.auth_password = _string(config, f"{_AUTH}/password")
        if (self.auth_user is None) != (self.auth_password is None):
            raise ConfigError(
                f"{_AUTH}/user and {_AUTH}/password go together (set both or neither)",
                path=f"{_AUTH}/user",
            )
        self.auth_dictionary = _string(config, f"{_AUTH}/dictionary_file")
        self.tls = {k: v for k in _TLS_KEYS if (v := _string(config, f"{_AUTH}/tls/{k}"))}
        self.mtls = _bool(config, f"{_AUTH}/tls/enable_mtls", bool(self.tls))
        for key in ("auth_dictionary", *self.tls):
            value = self.auth_dictionary if key == "auth_dictionary" else self.tls[key]
            where = f"{_AUTH}/dictionary_file" if key == "auth_dictionary" else f"{_AUTH}/tls/{key}"
            if value is not None and not Path(value).is_file():
                raise ConfigError(f"{where}: no such file {value!r}", path=where)

    @property
    def local(self) -> bool:
        """True if the owner-only local endpoint is served (``local`` in ``listen``)."""
        return LOCAL in self.listen

    @property
    def network_listen(self) -> list[str]:
        """The ``listen`` endpoints other than the local socket."""
        return [e for e in self.listen if e != LOCAL]

    @property
    def has_network(self) -> bool:
        """True if a network session is needed (network endpoints, connect or scouting)."""
        return bool(self.network_listen or self.connect or self.multicast)

    @property
    def authenticated(self) -> bool:
        """True if every peer of the network session has to authenticate.

        That is the case with a user/password dictionary (Zenoh refuses peers without valid
        credentials), or with mutual TLS when every network listen endpoint is ``tls/`` or
        ``quic/``. Only then are the control operations served on the network session.
        """
        if self.auth_dictionary:
            return True
        secure = all(e.startswith(("tls/", "quic/")) for e in self.network_listen)
        return bool(self.mtls and "root_ca_certificate" in self.tls and secure)

    def local_endpoint(self) -> str:
        """The local socket's endpoint (``unixsock-stream/<runtime dir>/<instance>.zenoh``)."""
        return local_endpoint(self.instance)

    def _auth_extra(self) -> dict[str, object]:
        extra: dict[str, object] = {}
        if self.auth_user is not None:
            extra["transport/auth/usrpwd/user"] = self.auth_user
            extra["transport/auth/usrpwd/password"] = self.auth_password
        if self.auth_dictionary is not None:
            extra["transport/auth/usrpwd/dictionary_file"] = self.auth_dictionary
        for k, v in self.tls.items():
            extra[f"transport/link/tls/{k}"] = v
        if self.tls:
            extra["transport/link/tls/enable_mtls"] = self.mtls
        return extra

    def access_control(self) -> dict[str, object]:
        """The Zenoh access-control list of the network session (ingress from remote peers).

        Remote sessions may not publish on the keys only the hub publishes (data frames,
        events, observer events, messages for clients, the log, stream events), may not
        subscribe to remote writers' and readers' frames (whose source ids they could copy),
        may not declare queryables or the ``alive`` token of this instance (answering or
        appearing as the hub), and may not query Zenoh's admin space (which lists sessions).
        """
        base = Keys(self.instance).base
        rules = [
            {
                "id": "fawkes-hub-publishes",
                "permission": "deny",
                "flows": ["ingress"],
                "messages": ["put", "delete"],
                "key_exprs": [
                    f"{base}/bb/data/**",
                    f"{base}/bb/event/**",
                    f"{base}/bb/obs/**",
                    f"{base}/bb/client/*/msg",
                    f"{base}/bb/hub",
                    f"{base}/log",
                    f"{base}/ctl/stream/**",
                ],
            },
            {
                "id": "fawkes-no-eavesdropping",
                "permission": "deny",
                "flows": ["ingress"],
                "messages": ["declare_subscriber"],
                "key_exprs": [f"{base}/bb/write/**", f"{base}/bb/msg/**"],
            },
            {
                "id": "fawkes-hub-answers",
                "permission": "deny",
                "flows": ["ingress"],
                "messages": ["declare_queryable"],
                "key_exprs": [f"{base}/**"],
            },
            {
                "id": "fawkes-hub-alive",
                "permission": "deny",
                "flows": ["ingress"],
                "messages": ["liveliness_token"],
                "key_exprs": [f"{base}/alive"],
            },
            {
                "id": "fawkes-no-admin-space",
                "permission": "deny",
                "flows": ["ingress"],
                "messages": ["query"],
                "key_exprs": ["@/**"],
            },
        ]
        return {
            "enabled": True,
            "default_permission": "allow",
            "rules": rules,
            "subjects": [{"id": "fawkes-everybody"}],
            "policies": [{"rules": [r["id"] for r in rules], "subjects": ["fawkes-everybody"]}],
        }

    def zenoh_config(self) -> zenoh.Config:
        """The Zenoh configuration of the hub's network session (with its access control)."""
        extra = {**self._auth_extra(), **self.extra}
        own = any(k == "access_control" or k.startswith("access_control/") for k in extra)
        if not own and self.config_file:
            try:  # a hand-written ACL in the JSON5 file replaces the hub's
                own = zenoh.Config.from_file(self.config_file).get_json(
                    "access_control/enabled"
                ) in ("true", True)
            except zenoh.ZError as e:
                raise NetworkError(
                    f"{_PREFIX}/zenoh_config_file {self.config_file!r}: {zenoh_message(e)}"
                ) from None
        if not own:
            extra["access_control"] = self.access_control()
        return zenoh_config(
            mode=self.mode,
            listen=self.network_listen if self.mode != "client" else (),
            connect=self.connect,
            multicast_scouting=self.multicast,
            lease_ms=self.lease_ms,
            config_file=self.config_file,
            extra=extra,
        )

    def local_config(self) -> zenoh.Config:
        """The Zenoh configuration of the hub's local session (a peer on the local socket)."""
        return zenoh_config(
            mode="peer",
            listen=[self.local_endpoint()],
            multicast_scouting=False,
            lease_ms=self.lease_ms,
        )


@dataclass
class _Serving:
    """What the hub runs on one session: blackboard server, control, log publisher, token."""

    session: zenoh.Session
    trusted: bool
    server: BlackBoardServer | None = None
    control: ControlService | None = None
    log_pub: zenoh.Publisher | None = None
    token: zenoh.LivelinessToken | None = None
    where: list[str] = field(default_factory=list)


class NetworkHub:
    """The Zenoh presence of one :class:`~fawkes.app.Application`.

    Args:
        app: The services it serves: blackboard, log and control (an Application; the
            network sits below the application and takes its services, see
            :class:`~fawkes.control.ControlTarget`).
        settings: The settings (default: read from ``app.config``).

    Raises:
        ConfigError: If the network configuration is unusable.
    """

    def __init__(self, app: ControlTarget, settings: NetworkSettings | None = None) -> None:
        self.app = app
        self.settings = settings or NetworkSettings(app.config)
        self.keys = Keys(self.settings.instance)
        self._lock = threading.Lock()
        self._serving: list[_Serving] = []
        self._running = False
        self._in_log = threading.local()
        self._socket: Path | None = None
        self._link: LocalLinkServer | None = None
        self._log_targets: list[_Serving] = []  # sessions the log is published on

    @property
    def instance_name(self) -> str:
        """The instance name (the second chunk of every key)."""
        return self.keys.instance

    @property
    def session(self) -> zenoh.Session:
        """The hub's Zenoh session for ``NetworkAspect`` threads.

        The network session if there is one (it reaches other machines), else the local one.

        Raises:
            NetworkError: If the hub is not running.
        """
        serving = self._serving
        if not self._running or not serving:
            raise NetworkError(f"the network hub of {self.instance_name!r} is not running")
        return serving[-1].session

    @property
    def endpoints(self) -> list[str]:
        """The endpoints the running hub listens on (the local socket first)."""
        return [e for sv in self._serving for e in sv.where]

    @property
    def local_link_path(self) -> Path | None:
        """The socket of the same-machine data link (None when off or not running)."""
        link = self._link
        return link.path if link is not None else None

    def is_running(self) -> bool:
        """True between a successful ``start()`` and ``stop()``."""
        return self._running

    def statistics(self) -> dict[str, int]:
        """Counts over all sessions: served remote instances and dropped inputs.

        ``exports``, ``proxies``; ``errors`` (malformed requests and frames), ``forged``
        (frames not from the owner of their writer or reader), ``refused`` (messages
        dropped by a read-only endpoint, control requests refused for lack of credentials);
        the same-machine link's ``local_clients``, ``local_frames``, ``local_coalesced``,
        ``local_disconnected`` and ``local_refused`` (see :mod:`fawkes.net._local_link`).
        """
        out = {"exports": 0, "proxies": 0, "errors": 0, "forged": 0, "refused": 0}
        link = self._link
        out.update(link.stats() if link is not None else dict.fromkeys(LINK_STATS, 0))
        for sv in list(self._serving):
            if sv.server is not None:
                for k, v in sv.server.stats().items():
                    out[k] = out.get(k, 0) + v
            if sv.control is not None:
                out["refused"] += sv.control.refused
        return out

    def start(self) -> None:
        """Open the sessions and serve; idempotent.

        Raises:
            NetworkError: If a session cannot be opened (e.g. the listen port is taken, or
                another instance of this name runs here).
        """
        with self._lock:
            if self._running:
                return
            s = self.settings
            serving: list[_Serving] = []
            try:
                # Open every session first: a taken endpoint fails before anything is served.
                if s.local:
                    serving.append(self._open_local())
                if s.has_network or not s.local:
                    where = s.network_listen if s.mode != "client" else []
                    session = open_session(
                        s.zenoh_config(),
                        f"the network hub of {s.instance!r} (listen {', '.join(where) or '-'})",
                    )
                    serving.append(_Serving(session, trusted=False, where=list(where)))
                self._start_link()
                for sv in serving:
                    self._serve(sv)
            except BaseException:
                for sv in reversed(serving):
                    self._teardown(sv)
                self._stop_link()
                self._remove_socket()
                raise
            self._serving = serving
            self._running = True
        _log.info(
            "network: instance %s serving (listen %s)",
            s.instance,
            ", ".join(self.endpoints) or "-",
        )

    def _start_link(self) -> None:
        """Start the same-machine data link (when on); without it everything goes on Zenoh."""
        from fawkes.control import paths

        s = self.settings
        if not s.local_link:
            return
        try:
            link = LocalLinkServer(
                s.instance,
                paths.runtime_dir(create=True),
                max_clients=s.local_link_max_clients,
            )
            link.start()
        except (NetworkError, OSError) as e:
            _log.info("network: no same-machine link for %s: %s", s.instance, str(e))
            return
        self._link = link

    def _stop_link(self) -> None:
        link, self._link = self._link, None
        if link is not None:
            link.stop()

    def _open_local(self) -> _Serving:
        from fawkes.control import paths

        s = self.settings
        paths.runtime_dir(create=True)  # 0700, owned by this user (or refused)
        endpoint = s.local_endpoint()
        sock = Path(endpoint.split("/", 1)[1])
        try:
            session = open_session(
                s.local_config(), f"the local network endpoint of {s.instance!r} ({sock})"
            )
        except NetworkError as e:
            if "lock" in str(e).lower() or "in use" in str(e).lower():
                raise NetworkError(
                    f"another fawkes instance named {s.instance!r} is running on this machine "
                    f"(its local endpoint {sock} is taken); choose another name with --name"
                ) from None
            raise
        sv = _Serving(session, trusted=True, where=[endpoint])
        self._socket = sock
        try:
            os.chmod(sock, 0o600)
        except OSError as e:
            self._teardown(sv)
            raise NetworkError(f"cannot make {sock} owner-only: {e.strerror}") from None
        return sv

    def _serve(self, sv: _Serving) -> None:
        s = self.settings
        read_only = s.read_only and not sv.trusted
        try:
            sv.server = BlackBoardServer(
                sv.session,
                self.keys,
                self.app.blackboard,
                s.congestion,
                read_only=read_only,
                link=self._link,
            )
            sv.server.start()
            sv.control = self._make_control(sv, read_only)
            sv.log_pub = sv.session.declare_publisher(self.keys.log)
            if not self._log_targets:
                self.app.logger.add_listener(self._on_log)
            self._log_targets.append(sv)
            sv.token = sv.session.liveliness().declare_token(self.keys.alive)
        except BaseException:
            self._teardown(sv)
            raise

    def _make_control(self, sv: _Serving, read_only: bool) -> ControlService | None:
        try:
            from fawkes.control.handlers import ControlHandlers
            from fawkes.net.control import ControlService
        except ImportError:  # pragma: no cover - control is part of the package
            return None
        refuse: frozenset[str] = frozenset()
        reason = ""
        if not sv.trusted and not self.settings.authenticated:
            refuse = CONTROL_OPERATIONS
            reason = (
                "remote control over the network needs credentials: configure "
                f"{_AUTH}/dictionary_file (Zenoh user/password) or mutual TLS "
                f"({_AUTH}/tls/...); on this machine use the local endpoint"
            )
        if not sv.trusted and read_only:
            refuse = refuse | {"bb.send"}
            reason = reason or (
                f"this network endpoint of {self.instance_name!r} is read-only "
                f"({_PREFIX}/read_only)"
            )
        service = ControlService(
            sv.session,
            self.keys,
            ControlHandlers(self.app, self.instance_name),
            refuse=refuse,
            reason=reason,
        )
        service.start()
        return service

    def stop(self) -> None:
        """Stop serving and close the sessions; idempotent."""
        with self._lock:
            serving, self._serving = self._serving, []
            self._running = False
            for sv in reversed(serving):
                self._teardown(sv)
            self._stop_link()
            self._remove_socket()

    def _remove_socket(self) -> None:
        sock, self._socket = self._socket, None
        if sock is not None:
            for p in (sock, sock.with_name(sock.name + ".lock")):
                try:
                    p.unlink()
                except FileNotFoundError:
                    pass
                except OSError as e:
                    _log.debug("network: removing %s failed: %s", p, e.strerror)

    def _teardown(self, sv: _Serving) -> None:
        token, sv.token = sv.token, None
        undeclare(token)
        targets = self._log_targets
        if sv in targets:
            targets.remove(sv)
            if not targets:
                try:
                    self.app.logger.remove_listener(self._on_log)
                except Exception:  # noqa: BLE001 - cleanup: logged, the hub still stops
                    _log.exception("network: removing the log listener failed")
        control, sv.control = sv.control, None
        if control is not None:
            control.stop()
        server, sv.server = sv.server, None
        if server is not None:
            server.stop()
        pub, sv.log_pub = sv.log_pub, None
        undeclare(pub)
        close_session(sv.session)

    def _on_log(self, record: LogRecord) -> None:
        targets = self._log_targets
        if not targets or getattr(self._in_log, "active", False):
            return
        self._in_log.active = True
        try:
            doc = record.to_dict()
            for k in ("message", "exception"):
                if isinstance(doc.get(k), str):
                    doc[k] = redact(doc[k])
            payload = encode_json(doc)
            for sv in list(targets):
                pub = sv.log_pub
                if pub is not None:
                    try:
                        pub.put(payload)
                    except zenoh.ZError:
                        pass
        finally:
            self._in_log.active = False

    def __repr__(self) -> str:
        state = "running" if self.is_running() else "stopped"
        return f"<NetworkHub {self.instance_name} {state}>"
