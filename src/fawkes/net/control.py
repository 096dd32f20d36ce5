"""Remote control over Zenoh: the ``fawkes`` tools against an instance on another machine.

The requests and responses are those of the control endpoint (:mod:`fawkes.control.protocol`,
answered by :class:`fawkes.control.ControlHandlers`); Zenoh only carries them:

- a request is a query on ``fawkes/<instance>/ctl`` whose payload is the request object; the
  reply is the response object;
- a streaming request (``bb.watch``, ``config.watch``, ``log.follow``) adds ``"stream": SID``
  (32 hex digits). The client first subscribes to ``fawkes/<instance>/ctl/stream/SID`` and
  declares the liveliness token of the same key; the instance answers the query with the first
  response, then publishes ``{"event": ...}`` objects there, and ``{"end": true, "reason": ...}``
  last. When the token goes (the client closed the stream or died) the instance closes it.

:class:`ZenohControlClient` has the interface of :class:`fawkes.control.UnixControlClient`
(``call``, ``stream``, ``ping``), so the CLI uses either.
"""

from __future__ import annotations

import functools
import logging
import os
import queue
import re
import stat
import threading
import time
import uuid
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import zenoh

from fawkes._service import Service
from fawkes.control.protocol import result_of
from fawkes.errors import ControlError, NetworkError
from fawkes.net._worker import Worker
from fawkes.net.frames import decode_json, encode_json
from fawkes.net.keys import Keys
from fawkes.net.session import (
    close_session,
    open_session,
    undeclare,
    zenoh_config,
    zenoh_message,
)

if TYPE_CHECKING:
    from fawkes.control.handlers import ControlHandlers
    from fawkes.control.streams import Stream

__all__ = [
    "CONFIG_ENV",
    "DEFAULT_PORT",
    "ControlService",
    "ZenohControlClient",
    "list_instances",
    "local_endpoints",
    "parse_remote",
]

_log = logging.getLogger("fawkes.net")
_SID_RE = re.compile(r"[0-9a-f]{32}")

#: The Zenoh port of the shipped default configuration.
DEFAULT_PORT = 7447
#: How long a stream waits for its client's liveliness token before giving up (seconds).
STREAM_GRACE = 3.0
#: Most streams served at once.
MAX_STREAMS = 32
#: How long a stream's pump waits for the next event before it looks again at the client's
#: token and the stop flag (seconds): short enough that a vanished client or a stopping
#: instance ends the pump promptly, long enough not to spin.
STREAM_POLL = 0.2


def local_endpoints() -> dict[str, str]:
    """The local Zenoh sockets of this user's instances (by name): ``{name: endpoint}``.

    Sockets of instances that died may be included; connecting to one fails.
    """
    from fawkes.control import paths
    from fawkes.net.hub import LOCAL_SUFFIX, local_endpoint

    try:
        d = paths.runtime_dir()
        entries = sorted(d.iterdir())
    except (OSError, NetworkError):
        return {}
    found: dict[str, str] = {}
    for p in entries:
        if p.suffix != LOCAL_SUFFIX:
            continue
        try:
            if not stat.S_ISSOCK(os.lstat(p).st_mode):
                continue
            found[p.stem] = local_endpoint(p.stem, d)
        except (OSError, ValueError, NetworkError):
            continue
    return found


def _parse_local(spec: str, instance: str | None) -> tuple[str, str | None]:
    from fawkes.net.hub import local_endpoint

    if spec.startswith("unixsock-stream/"):  # an explicit socket, optionally /INSTANCE
        path, sep, name = spec.partition(".zenoh/")
        endpoint = path + ".zenoh" if sep else spec
        return endpoint, (Keys(name).instance if name else instance)
    name = spec[len("local/") :] if spec.startswith("local/") else ""
    name = name or instance or ""
    if not name:
        found = local_endpoints()
        if len(found) != 1:
            raise ValueError(
                f"{len(found)} local fawkes instances ({', '.join(found) or 'none'}); "
                "name one with -r local/NAME"
            )
        name = next(iter(found))
    try:
        return local_endpoint(name), name
    except NetworkError as e:
        raise ValueError(str(e)) from None


def parse_remote(spec: str, instance: str | None = None) -> tuple[str, str | None]:
    """``(endpoint, instance)`` of a ``-r`` argument.

    Accepted: ``HOST``, ``HOST:PORT`` (TCP, default port 7447), a Zenoh endpoint
    (``tcp/HOST:PORT``, ``tls/...``, ...), each optionally followed by ``/INSTANCE``;
    ``local/INSTANCE`` (or ``local``: the only one) for the owner-only local socket of an
    instance on this machine, or ``unixsock-stream/PATH``. ``instance`` (``--name``) is used
    when the spec names none.

    Raises:
        ValueError: For an empty or malformed spec.
    """
    spec = spec.strip()
    if not spec:
        raise ValueError("empty remote: use HOST[:PORT][/INSTANCE] or a Zenoh endpoint")
    if spec == "local" or spec.startswith(("local/", "unixsock-stream/")):
        return _parse_local(spec, instance)
    proto = "tcp"
    rest = spec
    m = re.match(r"([a-z][a-z0-9]*)/(.*)", spec)
    if m and ":" in m.group(2).split("/")[0]:
        proto, rest = m.group(1), m.group(2)
    addr, _, inst = rest.partition("/")
    if not addr:
        raise ValueError(f"remote {spec!r} names no host")
    if addr.startswith("["):  # [IPv6]:port
        host_end = addr.find("]")
        if host_end < 0:
            raise ValueError(f"remote {spec!r}: unterminated IPv6 address")
        port = addr[host_end + 2 :] if addr[host_end + 1 : host_end + 2] == ":" else ""
        host = addr[: host_end + 1]
    else:
        host, _, port = addr.partition(":")
    if not host or (port and not port.isdigit()) or (port and not 0 < int(port) < 65536):
        raise ValueError(f"remote {spec!r}: expected HOST[:PORT] with a port of 1-65535")
    endpoint = f"{proto}/{host}:{port or DEFAULT_PORT}"
    name = inst or instance
    if name:
        Keys(name)  # checks the name
    return endpoint, name


#: Environment variable naming a Zenoh JSON5 file the ``fawkes`` tools use for ``-r``
#: (credentials: ``transport/auth/usrpwd/...`` or TLS certificates, see
#: ``docs/security.md``).
CONFIG_ENV = "FAWKES_ZENOH_CONFIG"


def _client_session(
    endpoint: str,
    timeout: float,
    zenoh_options: Mapping[str, Any] | None = None,
    zenoh_config_file: str | Path | None = None,
) -> zenoh.Session:
    cfg = zenoh_config(
        mode="client",
        connect=[endpoint],
        multicast_scouting=False,
        connect_timeout_ms=max(1, int(timeout * 1000)),
        retry_ms=(100, 500),
        config_file=zenoh_config_file or os.environ.get(CONFIG_ENV) or None,
        extra=zenoh_options,
    )
    return open_session(cfg, f"connection to {endpoint}")


def _instances_on(session: zenoh.Session, timeout: float) -> list[str]:
    names: set[str] = set()
    for reply in session.liveliness().get("fawkes/*/alive", timeout=timeout):
        ok = reply.ok
        if ok is not None:
            try:
                names.add(Keys.instance_of(str(ok.key_expr)))
            except ValueError:
                continue
    return sorted(names)


def list_instances(
    endpoint: str,
    timeout: float = 2.0,
    *,
    zenoh_options: Mapping[str, Any] | None = None,
    zenoh_config_file: str | Path | None = None,
) -> list[str]:
    """The names of the fawkes instances reachable through ``endpoint``.

    ``zenoh_options``/``zenoh_config_file`` (default: the file named by
    ``$FAWKES_ZENOH_CONFIG``) carry credentials for an authenticated endpoint.

    Raises:
        NetworkError: If the endpoint cannot be reached.
    """
    session = _client_session(endpoint, timeout, zenoh_options, zenoh_config_file)
    try:
        return _instances_on(session, timeout)
    finally:
        close_session(session)


class ZenohControlClient:
    """A control client of a remote instance (the interface of ``UnixControlClient``).

    Args:
        endpoint: The Zenoh endpoint to connect to.
        instance: The instance name; None takes the only instance reachable there.
        timeout: Seconds for connecting and for each response.
        zenoh_options: Extra Zenoh configuration keys (credentials:
            ``transport/auth/usrpwd/user``, TLS certificates, ...).
        zenoh_config_file: A Zenoh JSON5 file to start from (default: the file named by
            ``$FAWKES_ZENOH_CONFIG``, which is how ``fawkes ... -r`` gets credentials).

    Raises:
        NetworkError: If the endpoint or the instance is not reachable, or ``instance`` is
            None and not exactly one instance is.
    """

    def __init__(
        self,
        endpoint: str,
        instance: str | None = None,
        timeout: float = 30.0,
        *,
        zenoh_options: Mapping[str, Any] | None = None,
        zenoh_config_file: str | Path | None = None,
    ):
        self.endpoint = endpoint
        self.timeout = timeout
        self._session = _client_session(
            endpoint, min(timeout, 5.0), zenoh_options, zenoh_config_file
        )
        try:
            found = _instances_on(self._session, min(timeout, 2.0))
            if instance is None:
                if len(found) != 1:
                    raise NetworkError(
                        f"{len(found)} fawkes instances at {endpoint} "
                        f"({', '.join(found) or 'none'}); name one with ENDPOINT/INSTANCE"
                    )
                instance = found[0]
            elif instance not in found:
                raise NetworkError(
                    f"no fawkes instance named {instance!r} at {endpoint} "
                    f"(reachable: {', '.join(found) or 'none'})"
                )
        except BaseException:
            close_session(self._session)
            raise
        self.instance = instance
        self.keys = Keys(instance)

    def close(self) -> None:
        """Disconnect."""
        close_session(self._session)

    def __enter__(self) -> ZenohControlClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _query(self, request: dict[str, Any], timeout: float | None = None) -> dict[str, Any]:
        t = self.timeout if timeout is None else timeout
        what = repr(request.get("op"))
        try:
            for reply in self._session.get(self.keys.ctl, payload=encode_json(request), timeout=t):
                ok = reply.ok
                if ok is not None:
                    return decode_json(ok.payload.to_bytes(), "response")
        except zenoh.ZError as e:
            raise NetworkError(
                f"request {what} to {self.instance!r} failed: {zenoh_message(e)}"
            ) from None
        raise NetworkError(f"the instance {self.instance!r} did not answer {what} in time")

    def call(self, op: str, **args: Any) -> Any:
        """Run one operation and return its result.

        Raises:
            ControlError: If the operation failed in the instance.
            NetworkError: If the instance cannot be reached or answers garbage.
        """
        return result_of(self._query({"op": op, "args": args}))

    def stream(self, op: str, **args: Any) -> Iterator[dict[str, Any]]:
        """Open a streaming operation; yields ``{"result": ...}``, then each event.

        Events come as ``{"event": ...}``; after ``{"end": true, "reason": ...}`` (yielded
        too) the generator returns. Closing the generator ends the stream in the instance.
        """
        sid = uuid.uuid4().hex
        key = f"{self.keys.ctl}/stream/{sid}"
        events: queue.SimpleQueue[dict[str, Any]] = queue.SimpleQueue()

        def on_event(sample: zenoh.Sample) -> None:
            try:
                events.put(decode_json(sample.payload.to_bytes(), "stream event"))
            except NetworkError as e:
                _log.error("network: rejected stream event: %s", str(e))

        alive = threading.Event()
        alive.set()

        def on_alive(sample: zenoh.Sample) -> None:
            if sample.kind == zenoh.SampleKind.DELETE:
                alive.clear()
                events.put({"end": True, "reason": f"instance {self.instance} went away"})

        sub = self._session.declare_subscriber(key, on_event)
        token = self._session.liveliness().declare_token(key)
        watch = self._session.liveliness().declare_subscriber(self.keys.alive, on_alive)
        try:
            first = result_of(self._query({"op": op, "args": args, "stream": sid}))
            yield {"result": first}
            while True:
                try:
                    obj = events.get(timeout=1.0)
                except queue.Empty:
                    continue
                yield obj
                if obj.get("end"):
                    return
        finally:
            undeclare(watch, token, sub)

    def ping(self, timeout: float = 2.0) -> dict[str, Any] | None:
        """The ``ping`` result, or None if the instance does not answer within ``timeout``."""
        try:
            result = result_of(self._query({"op": "ping", "args": {}}, timeout))
        except (NetworkError, ControlError):
            return None
        return result if isinstance(result, dict) else None


def _redacted(obj: Any) -> Any:
    """``obj`` (JSON data) with secrets in every string redacted (see ``hub.redact``)."""
    from fawkes.net.hub import redact

    if isinstance(obj, str):
        return redact(obj)
    if isinstance(obj, list):
        return [_redacted(v) for v in obj]
    if isinstance(obj, dict):
        return {k: _redacted(v) for k, v in obj.items()}
    return obj


#: Operations whose answers carry log text (secrets in it are redacted on the network).
_LOG_OPERATIONS = frozenset({"log", "log.follow"})


class ControlService:
    """Serves control requests of one instance on its hub's session.

    Args:
        session: The hub's session.
        keys: The instance's keys.
        handlers: The control handlers of the application.
        refuse: Operations refused here (an ``AccessDeniedError`` response with ``reason``):
            on a network endpoint without authentication, the ones that change the instance.
        reason: Why they are refused (the response's message names the operation first).
    """

    def __init__(
        self,
        session: zenoh.Session,
        keys: Keys,
        handlers: ControlHandlers,
        *,
        refuse: frozenset[str] = frozenset(),
        reason: str = "",
    ) -> None:
        self.session = session
        self.keys = keys
        self.handlers = handlers
        self.refuse = refuse
        self.reason = reason or "not allowed on this endpoint"
        #: Requests refused (``refuse``) so far.
        self.refused = 0
        self._worker = Worker(f"fawkes-net-ctl-{keys.instance}")
        self._lock = threading.Lock()
        self._streams: dict[str, tuple[Stream, Service]] = {}
        self._tokens: set[str] = set()
        self._stopping = threading.Event()
        self._decls: list[Any] = []

    def start(self) -> None:
        """Declare the queryable and the stream token watch."""
        self._decls = [
            self.session.declare_queryable(self.keys.ctl, self._on_query),
            self.session.liveliness().declare_subscriber(
                f"{self.keys.ctl}/stream/*", self._on_token, history=True
            ),
        ]

    def stop(self) -> None:
        """Stop answering; end every stream and join its thread."""
        self._stopping.set()
        undeclare(*self._decls)
        self._decls = []
        self._worker.stop()
        with self._lock:
            streams = list(self._streams.values())
        for _, service in streams:
            service.join()

    def _on_token(self, sample: zenoh.Sample) -> None:
        sid = str(sample.key_expr).rsplit("/", 1)[-1]
        with self._lock:
            if sample.kind == zenoh.SampleKind.DELETE:
                self._tokens.discard(sid)
            else:
                self._tokens.add(sid)

    def _on_query(self, query: zenoh.Query) -> None:
        payload = query.payload.to_bytes() if query.payload is not None else None
        self._worker.submit(lambda: self._answer(query, payload))

    def _answer(self, query: zenoh.Query, payload: bytes | None) -> None:
        from fawkes.control.protocol import BAD_REQUEST, error_response, jsonable

        req: Any = None
        try:
            try:
                req = decode_json(payload)
            except NetworkError as e:
                _log.error("network: rejected control request: %s", str(e))
                resp = error_response(BAD_REQUEST, str(e))
            else:
                op = req.get("op")
                sid = req.pop("stream", None)
                if isinstance(op, str) and op in self.refuse:
                    self.refused += 1
                    resp = error_response("AccessDeniedError", f"{op} refused: {self.reason}")
                elif sid is None:
                    resp = self.handlers.handle(req)
                elif not isinstance(sid, str) or not _SID_RE.fullmatch(sid):
                    resp = error_response(BAD_REQUEST, f"bad stream id {sid!r}")
                else:
                    resp = self._open_stream(req, sid)
            if isinstance(req, dict) and req.get("op") in _LOG_OPERATIONS:
                resp = _redacted(resp)
            query.reply(query.key_expr, encode_json(jsonable(resp)))
        except zenoh.ZError as e:
            _log.warning("network: answering a control request failed: %s", str(e))
        finally:
            q: Any = query  # the stubs leave drop() untyped
            q.drop()

    def _open_stream(self, req: dict[str, Any], sid: str) -> dict[str, Any]:
        from fawkes.control.protocol import error_response

        with self._lock:
            if len(self._streams) >= MAX_STREAMS:
                return error_response("ControlError", f"too many streams (at most {MAX_STREAMS})")
        resp, stream = self.handlers.open_stream(req)
        if stream is not None:
            redact = req.get("op") in _LOG_OPERATIONS
            service = Service(
                f"fawkes-net-stream-{sid[:8]}", functools.partial(self._pump, sid, stream, redact)
            )
            with self._lock:
                self._streams[sid] = (stream, service)
            service.start()
        return resp

    def _pump(self, sid: str, stream: Stream, redact: bool = False) -> None:
        from fawkes.control.protocol import jsonable
        from fawkes.control.streams import StreamEnd

        key = f"{self.keys.ctl}/stream/{sid}"
        opened = time.monotonic()
        seen = False
        try:
            while not self._stopping.is_set():
                with self._lock:
                    present = sid in self._tokens
                seen = seen or present
                late = time.monotonic() - opened > STREAM_GRACE
                if (seen and not present) or (not seen and late):
                    return
                event = stream.next_event(STREAM_POLL)
                if event is None:
                    continue
                if isinstance(event, StreamEnd):
                    self.session.put(key, encode_json({"end": True, "reason": event.reason}))
                    return
                doc = jsonable({"event": event})
                self.session.put(key, encode_json(_redacted(doc) if redact else doc))
            self.session.put(key, encode_json({"end": True, "reason": "the instance stops"}))
        except Exception:  # noqa: BLE001 - stream boundary: logged, the stream ends
            _log.exception("network: control stream %s failed", sid)
        finally:
            try:
                stream.close()
            except Exception:  # noqa: BLE001 - cleanup: logged, the stream is still forgotten
                _log.exception("network: closing control stream %s failed", sid)
            with self._lock:
                self._streams.pop(sid, None)
