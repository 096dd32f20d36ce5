"""Opening Zenoh sessions for fawkes: configuration from settings, and a clean exit.

:func:`zenoh_config` turns the fawkes network settings (mode, endpoints, multicast scouting,
lease, TLS and any other Zenoh key) into a ``zenoh.Config``; :func:`open_session` opens it and
raises :class:`~fawkes.errors.NetworkError` instead of ``zenoh.ZError``. Every session opened
here is closed at interpreter exit if its owner forgot to: Zenoh runs Python callbacks in
non-daemon threads of its own, which would keep ``threading._shutdown`` waiting for ever, so
the sessions (and the clients registered with :func:`close_at_exit`) are closed when
``threading`` starts shutting down, before it joins those threads.

TLS and access control are plain Zenoh configuration: pass the keys through ``extra`` (for a
hub: config ``/fawkes/network/zenoh/...`` or a Zenoh JSON5 file in
``/fawkes/network/zenoh_config_file``), e.g. ``{"transport/link/tls/root_ca_certificate":
"/etc/fawkes/ca.pem"}`` with ``tls/...`` endpoints.
"""

from __future__ import annotations

import atexit
import json
import logging
import re
import threading
import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import zenoh

from fawkes.errors import NetworkError

__all__ = [
    "MODES",
    "close_at_exit",
    "close_session",
    "open_session",
    "source_of",
    "undeclare",
    "zenoh_config",
    "zenoh_message",
]

_log = logging.getLogger("fawkes.net")

#: The Zenoh session modes a fawkes hub can run in.
MODES = ("peer", "client", "router")

#: `` at /path/to/src/file.rs:61`` (Zenoh's error texts name their Rust source location).
_RUST_LOCATION = re.compile(r"\s*\bat\s+\S+?\.rs:\d+(?::\d+)?\.?")

_open: set[zenoh.Session] = set()
_open_lock = threading.Lock()
_closers: weakref.WeakSet[Any] = weakref.WeakSet()


def zenoh_config(
    *,
    mode: str = "peer",
    listen: Sequence[str] = (),
    connect: Sequence[str] = (),
    multicast_scouting: bool = False,
    lease_ms: int | None = None,
    connect_timeout_ms: int | None = None,
    retry_ms: tuple[int, int] | None = None,
    config_file: str | Path | None = None,
    extra: Mapping[str, object] | None = None,
) -> zenoh.Config:
    """A Zenoh configuration from fawkes settings.

    Args:
        mode: ``peer``, ``client`` or ``router``.
        listen: Endpoints to listen on (``tcp/127.0.0.1:7447``).
        connect: Endpoints to connect to.
        multicast_scouting: Find peers by UDP multicast (off: only the endpoints given).
        lease_ms: Transport lease: a silent link is dropped after this long.
        connect_timeout_ms: How long opening may try to reach ``connect`` endpoints; opening
            fails if none is reached by then.
        retry_ms: ``(first, max)`` period of reconnection attempts after a link is lost.
        config_file: A Zenoh JSON5 configuration to start from (TLS, access control, ...).
        extra: More Zenoh keys (``"transport/link/tls/root_ca_certificate": "ca.pem"``),
            inserted last.

    Raises:
        NetworkError: If a value is rejected by Zenoh.
        ValueError: If ``mode`` is not one of :data:`MODES`.
    """
    if mode not in MODES:
        raise ValueError(f"network mode must be one of {', '.join(MODES)}, got {mode!r}")
    try:
        if config_file:
            cfg = zenoh.Config.from_file(str(config_file))
        else:
            cfg = zenoh.Config()
            # Zenoh's own shared memory (on by default for payloads of 3 KiB and more) leaves
            # its segments in /dev/shm when a process ends without closing its session
            # (kill -9, os._exit). Same-machine data takes the hub's local link instead; a
            # config file may still turn it on.
            cfg.insert_json5("transport/shared_memory/enabled", "false")
        cfg.insert_json5("mode", json.dumps(mode))
        cfg.insert_json5("scouting/multicast/enabled", json.dumps(bool(multicast_scouting)))
        cfg.insert_json5("listen/endpoints", json.dumps(list(listen)))
        cfg.insert_json5("connect/endpoints", json.dumps(list(connect)))
        if lease_ms is not None:
            cfg.insert_json5("transport/link/tx/lease", json.dumps(int(lease_ms)))
        if connect_timeout_ms is not None:
            cfg.insert_json5("connect/timeout_ms", json.dumps(int(connect_timeout_ms)))
            cfg.insert_json5("connect/exit_on_failure", "true")
        if retry_ms is not None:
            first, most = retry_ms
            cfg.insert_json5(
                "connect/retry",
                json.dumps(
                    {"period_init_ms": first, "period_max_ms": most, "period_increase_factor": 2}
                ),
            )
        for key, value in (extra or {}).items():
            cfg.insert_json5(key, json.dumps(value))
    except zenoh.ZError as e:
        raise NetworkError(f"bad Zenoh configuration: {zenoh_message(e)}") from None
    return cfg


def zenoh_message(error: BaseException) -> str:
    """The text of a Zenoh error without the Rust source locations it carries.

    ``Address already in use (os error 98) at /root/.cargo/.../tcp.rs:61.`` becomes
    ``Address already in use (os error 98)``: a user-facing message never shows internals.
    """
    text = _RUST_LOCATION.sub("", str(error)).strip()
    return text.rstrip(".") or type(error).__name__


def source_of(sample: object) -> str | None:
    """The Zenoh id (hex) of the session that declared itself the source of ``sample``.

    Frames of the fawkes network layer carry their publisher's ``SourceInfo``; a sample
    without one has no claimed source (None).
    """
    info = getattr(sample, "source_info", None)
    if info is None:
        return None
    return str(info.source_id.zid)


def open_session(cfg: zenoh.Config, what: str = "Zenoh session") -> zenoh.Session:
    """Open a Zenoh session (closed at interpreter exit unless closed before).

    Raises:
        NetworkError: If Zenoh cannot open it (endpoint unreachable, port taken, ...).
    """
    try:
        session = zenoh.open(cfg)
    except zenoh.ZError as e:
        raise NetworkError(f"cannot open {what}: {zenoh_message(e)}") from None
    with _open_lock:
        _open.add(session)
    return session


def close_session(session: zenoh.Session) -> None:
    """Close a session opened with :func:`open_session` (idempotent)."""
    with _open_lock:
        _open.discard(session)
    s: Any = session  # the stubs leave close() untyped
    try:
        if not s.is_closed():
            s.close()
    except zenoh.ZError:
        pass


def undeclare(*objs: Any) -> None:
    """Undeclare Zenoh entities (publishers, subscribers, tokens, ...); None and errors skip.

    An entity in use by another thread right now (``RuntimeError: Already borrowed``) is left
    to be undeclared when its last reference goes, which the caller then drops.
    """
    for obj in objs:
        if obj is None:
            continue
        try:
            obj.undeclare()
        except (zenoh.ZError, RuntimeError):
            pass


def close_at_exit(client: object) -> None:
    """Have ``client.close()`` called at interpreter exit unless it is gone by then.

    For the network clients (``RemoteBlackBoard``, ``ZenohControlClient``): a script that
    never closes one still ends (held weakly: registering keeps nothing alive).
    """
    with _open_lock:
        _closers.add(client)


def _close_all() -> None:
    with _open_lock:
        clients = list(_closers)
        _closers.clear()
    for c in clients:
        try:
            c.close()
        except Exception:  # noqa: BLE001 - exiting: a failing close must not stop the rest
            _log.debug("network: closing %r at exit failed", c, exc_info=True)
    with _open_lock:
        sessions = list(_open)
    for s in sessions:
        close_session(s)


def _register() -> None:
    # threading's own exit hook runs before it joins the non-daemon threads (Zenoh's callback
    # threads among them); the plain atexit hook would run only after that join.
    hook = getattr(threading, "_register_atexit", None)
    if callable(hook):
        try:
            hook(_close_all)
        except RuntimeError:  # interpreter already shutting down
            pass
    atexit.register(_close_all)


_register()
