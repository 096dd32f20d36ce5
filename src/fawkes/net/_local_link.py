"""The same-machine link: interface data from a serving hub to remote blackboards on its machine.

Between two processes on one machine a data frame through Zenoh costs two Zenoh sessions and
a TCP or Unix-socket transport (about 150-200 us one-way here); a plain Unix socket between
two Python processes costs a fifth of that. So a hub offers each remote blackboard on its
machine a **local link**: one owner-only Unix stream socket per hub
(``<runtime dir>/<instance>.<random>.link``, mode 0600 in the 0700 runtime dir of the
control sockets) that carries the very data frames the Zenoh data subscription would
deliver. Everything else (open/close, listing, events, messages, liveliness) stays on Zenoh.

How a connection gets its link:

1. The remote blackboard's first request (``list``) carries ``{"link": {"host": H}}`` where
   ``H`` is :func:`host_identity` (a hash of the kernel's boot id and the user id: the same on
   both ends only on one machine, for one user).
2. A hub whose own identity is ``H`` answers with the socket's path and a one-time token
   (:meth:`LocalLinkServer.offer`), bound to that client id and its Zenoh session id. The
   reply travels to the querier only.
3. The remote blackboard checks that the socket is a ``.link`` socket in a directory only its
   user can enter, connects, checks that the peer runs as its own user (``SO_PEERCRED``),
   sends the token, and waits for the hub's acknowledgement. From then on the hub sends
   every data frame of every interface that client has open (as reader or writer, through
   the Zenoh session that owns the token) over the link, and the remote blackboard declares
   no Zenoh data subscription: nothing is delivered twice. Anything that fails on the way
   (no offer, an old hub, another machine, a refused or missing socket) leaves the
   connection on Zenoh, silently (debug log).

Record format on the socket (both ways): a little-endian ``uint32`` length, then the record.
The hello and the acknowledgement are compact JSON; every later record is a data frame of
:mod:`fawkes._wire`, checked by the receiver exactly like one from Zenoh.

What one local client may cost the hub (see ``docs/network.md``): at most ``max_clients``
links (more are refused: those clients stay on Zenoh); sending never blocks a writer (one
non-blocking ``send`` in the writing thread). When a reader does not keep up, its socket
buffer fills and its frames wait in a **backlog that keeps only the newest frame per
interface** (older updates are dropped and counted, ``local_coalesced``; the changed flag of
a dropped update is kept), flushed in order by the link's thread once the socket drains. A
backlog over ``max_backlog`` bytes disconnects that client (``local_disconnected``); its
remote blackboard then goes on over Zenoh.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import logging
import os
import secrets
import selectors
import socket
import stat
import struct
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Final, Protocol

from fawkes._service import Service
from fawkes._wire import FLAG_CHANGED, MAX_FRAME_SIZE, data_header
from fawkes.errors import NetworkError

__all__ = [
    "DEFAULT_MAX_CLIENTS",
    "LINK_STATS",
    "LINK_SUFFIX",
    "MAX_BACKLOG",
    "LinkOwner",
    "LinkRoutes",
    "LocalLinkClient",
    "LocalLinkServer",
    "PayloadReceiver",
    "frame_route",
    "host_identity",
    "route_key",
]

_log = logging.getLogger("fawkes.net")

#: File name suffix of the hubs' local link sockets in the runtime dir.
LINK_SUFFIX: Final = ".link"
#: The counters of :meth:`LocalLinkServer.stats` (a hub's ``statistics()`` has them all).
LINK_STATS: Final = (
    "local_clients",
    "local_frames",
    "local_coalesced",
    "local_disconnected",
    "local_refused",
)
#: Default most local links one hub serves at a time.
DEFAULT_MAX_CLIENTS: Final = 32
#: Default most bytes waiting for one local client before it is disconnected.
MAX_BACKLOG: Final = 8 << 20
#: Largest hello or acknowledgement record.
_MAX_HELLO: Final = 4096
#: How long a new connection may take to say hello (hub) or to be acknowledged (client).
_HELLO_TIMEOUT: Final = 2.0
#: How long an offered token stays valid, and how many may be outstanding.
_OFFER_TTL: Final = 30.0
_MAX_OFFERS: Final = 64
_LEN = struct.Struct("<I")
_PEERCRED = struct.Struct("3i")  # struct ucred: pid, uid, gid
#: Size of a data frame's fixed header (the names follow it).
_HEAD: Final = len(data_header("T", "I", bytes(16), bytes(16), 0)) - 2
_PROTOCOL: Final = "fawkes-local-link/1"
#: Where a data frame's header has the writer's serial (flags at 4, name lengths at 5-6).
_SERIAL: Final = slice(_HEAD - 20, _HEAD - 4)
#: Checked headers kept per route (one per writer serial and changed flag, some to spare).
_KNOWN_PER_ROUTE: Final = 4


@functools.cache
def host_identity() -> str:
    """This machine and user, as a hash: equal on both ends only on one machine, for one user.

    The kernel's boot id changes with every boot and differs between machines (containers
    share their host's); the host name stands in where there is none. Only a hash travels, so
    the boot id itself is not published.
    """
    try:
        boot = Path("/proc/sys/kernel/random/boot_id").read_text(encoding="ascii").strip()
    except OSError:
        boot = socket.gethostname()
    raw = f"{_PROTOCOL}/{boot}/{os.getuid()}".encode()
    return hashlib.sha256(raw).hexdigest()[:32]


def route_key(type_name: str, ident: str) -> bytes:
    """The key :func:`frame_route` gives for the data frames of ``type_name::ident``."""
    t = type_name.encode("ascii")
    i = ident.encode("ascii")
    return bytes((len(t), len(i))) + t + i


def frame_route(frame: bytes) -> bytes | None:
    """The interface a data frame is for (name lengths + names), or None if it is too short."""
    if len(frame) < _HEAD:
        return None
    return frame[5:7] + frame[_HEAD : _HEAD + frame[5] + frame[6]]


def _record(doc: Mapping[str, object]) -> bytes:
    body = json.dumps(doc, separators=(",", ":")).encode()
    return _LEN.pack(len(body)) + body


def _peer_uid(sock: socket.socket) -> int | None:
    """The user id of the process at the other end (None where the kernel does not say)."""
    opt = getattr(socket, "SO_PEERCRED", None)
    if opt is None:  # pragma: no cover - Linux has it; elsewhere the 0700 directory guards
        return None
    _, uid, _ = _PEERCRED.unpack(sock.getsockopt(socket.SOL_SOCKET, opt, _PEERCRED.size))
    return int(uid)


def _check_socket_path(path: str) -> None:
    """Refuse an offered path that is not a ``.link`` socket in a directory of this user only.

    So a hub's answer can only point a client at a link socket of its own user, never at
    some other socket of the machine.
    """
    p = Path(path)
    if not p.is_absolute() or not p.name.endswith(LINK_SUFFIX):
        raise NetworkError(f"the offered local link {path!r} is not a link socket")
    try:
        st = os.lstat(p.parent)
    except OSError as e:
        raise NetworkError(f"cannot use the local link {path}: {e.strerror}") from None
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o077:
        raise NetworkError(f"the local link {path} is not in a directory of this user only")


class PayloadReceiver(Protocol):
    """What a :class:`LocalLinkClient` hands a routed data frame to (a remote mirror)."""

    def on_payload(self, buf: bytes) -> None:
        """Check and apply one data frame (raises NetworkError for a bad one)."""

    def apply(self, changed: bool, serial: bytes, block: memoryview) -> None:
        """Take the block of a frame whose header :meth:`on_payload` accepted before."""


#: One checked header: (frame size, the receiver's ``apply``, changed flag, writer serial).
_Known = tuple[int, Callable[[bool, bytes, memoryview], None], bool, bytes]


class LinkRoutes:
    """The receivers of a :class:`LocalLinkClient` by :func:`route_key`, and the headers
    they accepted.

    The owner adds and removes receivers while the link's thread reads. A frame whose
    header (everything before the block) a receiver accepted once is handed to its
    :meth:`~PayloadReceiver.apply` straight away, with one dictionary lookup instead of a
    route, a full check and a copy of the frame. Any change of the receivers forgets every
    header, so a frame never reaches a receiver that was removed or replaced.
    """

    __slots__ = ("_lock", "_routes", "known")

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._routes: dict[bytes, PayloadReceiver] = {}
        #: header -> what it was accepted for (cleared in place: the link thread holds it)
        self.known: dict[bytes, _Known] = {}

    def __len__(self) -> int:
        return len(self._routes)

    def get(self, route: bytes) -> PayloadReceiver | None:
        """The receiver of ``route``, or None."""
        return self._routes.get(route)

    def add(self, route: bytes, receiver: PayloadReceiver) -> None:
        """Route the frames of ``route`` to ``receiver`` (replacing any earlier one)."""
        with self._lock:
            self._routes[route] = receiver
            self.known.clear()

    def remove(self, route: bytes) -> None:
        """Stop routing ``route`` (no-op if it is not routed)."""
        with self._lock:
            if self._routes.pop(route, None) is not None:
                self.known.clear()

    def learn(self, route: bytes, frame: bytes, receiver: PayloadReceiver) -> None:
        """``receiver`` accepted ``frame`` (of ``route``): remember its header, if it is
        still the receiver of that route."""
        names = _HEAD + frame[5] + frame[6]
        with self._lock:
            if self._routes.get(route) is not receiver:
                return
            if len(self.known) >= _KNOWN_PER_ROUTE * len(self._routes) + _KNOWN_PER_ROUTE:
                self.known.clear()  # bounded: writers that come and go leave old serials
            self.known[frame[:names]] = (
                len(frame),
                receiver.apply,
                bool(frame[4] & FLAG_CHANGED),
                frame[_SERIAL],
            )


class LinkOwner(Protocol):
    """What a :class:`LocalLinkServer` tells the blackboard server a link belongs to."""

    def link_attached(self, conn: LinkConnection) -> None:
        """``conn`` is up: send it the frames of its client's interfaces from now on."""

    def link_detached(self, conn: LinkConnection) -> None:
        """``conn`` is gone: stop sending to it."""


# ====================================================================== hub side


class LinkConnection:
    """One local client's link on the hub: the socket, its backlog and its counters.

    :meth:`send` runs in the writing thread and never blocks: one non-blocking ``send``;
    what the socket does not take waits in the backlog (newest frame per interface) that
    the link server's thread flushes.
    """

    __slots__ = (
        "backlog",
        "backlog_bytes",
        "client",
        "closed",
        "coalesced",
        "frames",
        "head",
        "lock",
        "owner",
        "server",
        "sock",
        "zid",
    )

    def __init__(
        self, server: LocalLinkServer, sock: socket.socket, owner: LinkOwner, client: str, zid: str
    ) -> None:
        self.server = server
        self.sock = sock
        self.owner = owner
        self.client = client
        self.zid = zid
        self.lock = threading.Lock()
        self.head: memoryview | None = None  # the unsent rest of a record already started
        self.backlog: dict[bytes, bytes] = {}  # route -> its newest frame, oldest route first
        self.backlog_bytes = 0
        self.closed = False
        self.frames = 0
        self.coalesced = 0

    def send(self, route: bytes, frame: bytes) -> None:
        """Send one data frame of the interface ``route`` (writer's thread; never blocks)."""
        with self.lock:
            if self.closed:
                return
            if self.head is not None or self.backlog:
                self._queue(route, frame)
                return
            record = _LEN.pack(len(frame)) + frame
            try:
                n = self.sock.send(record)
            except BlockingIOError:
                n = 0
            except OSError:
                self.closed = True
                self.server._lost(self, "the client went away")
                return
            self.frames += 1
            if n < len(record):
                self.head = memoryview(record)[n:]
                self.server._want_write(self)

    def _queue(self, route: bytes, frame: bytes) -> None:
        old = self.backlog.pop(route, None)
        if old is not None:
            self.coalesced += 1
            self.backlog_bytes -= len(old)
            if len(old) > 4 < len(frame) and old[4] & FLAG_CHANGED and not frame[4] & FLAG_CHANGED:
                b = bytearray(frame)
                b[4] |= FLAG_CHANGED  # the dropped update changed the values: say so
                frame = bytes(b)
        self.backlog[route] = frame
        self.backlog_bytes += len(frame)
        if self.backlog_bytes > self.server.max_backlog:
            self.closed = True
            self.server._lost(
                self,
                f"it did not read for too long ({self.backlog_bytes} bytes waiting, at most "
                f"{self.server.max_backlog})",
                lagging=True,
            )

    def flush(self) -> bool:
        """Send what waits, as far as the socket takes it; True when nothing waits."""
        with self.lock:
            if self.closed:
                return True
            try:
                while True:
                    if self.head is None:
                        if not self.backlog:
                            return True
                        route = next(iter(self.backlog))
                        frame = self.backlog.pop(route)
                        self.backlog_bytes -= len(frame)
                        self.head = memoryview(_LEN.pack(len(frame)) + frame)
                        self.frames += 1
                    n = self.sock.send(self.head)
                    self.head = self.head[n:] if n < len(self.head) else None
                    if self.head is not None:
                        return False
            except BlockingIOError:
                return False
            except OSError:
                self.closed = True
                self.server._lost(self, "the client went away")
                return True


class _Hello:
    """A connection that has not said hello yet."""

    __slots__ = ("buf", "deadline", "sock")

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.buf = bytearray()
        self.deadline = time.monotonic() + _HELLO_TIMEOUT


class LocalLinkServer:
    """The hub's end of the local links: the socket, the offers, the connections.

    Args:
        instance: The instance name (the socket file's name starts with it).
        directory: The owner-only runtime directory the socket goes into.
        max_clients: Most links at a time; more are refused (those clients stay on Zenoh).
        max_backlog: Most bytes waiting for one client before it is disconnected.
    """

    def __init__(
        self,
        instance: str,
        directory: Path,
        *,
        max_clients: int = DEFAULT_MAX_CLIENTS,
        max_backlog: int = MAX_BACKLOG,
    ) -> None:
        if max_clients < 1:
            raise ValueError(f"max_clients must be at least 1, got {max_clients!r}")
        if max_backlog < MAX_FRAME_SIZE:
            raise ValueError(f"max_backlog must be at least {MAX_FRAME_SIZE} bytes")
        self.instance = instance
        self.path = directory / f"{instance}.{secrets.token_hex(4)}{LINK_SUFFIX}"
        self.host = host_identity()
        self.max_clients = max_clients
        self.max_backlog = max_backlog
        self._lock = threading.Lock()
        self._offers: dict[str, tuple[LinkOwner, str, str, float]] = {}
        self._conns: set[LinkConnection] = set()
        self._writable: set[LinkConnection] = set()
        self._dead: list[tuple[LinkConnection, str, bool]] = []
        self._listener: socket.socket | None = None
        self._sel: selectors.DefaultSelector | None = None
        self._wake_r: socket.socket | None = None
        self._wake_w: socket.socket | None = None
        self._service: Service | None = None
        self.refused = 0
        self.disconnected = 0
        self._frames_closed = 0
        self._coalesced_closed = 0

    # ------------------------------------------------------------------ life cycle

    def start(self) -> None:
        """Bind the socket (0600) and start the link thread.

        Raises:
            NetworkError: If the socket cannot be created (the path too long, no permission).
        """
        path = os.fsencode(self.path)
        if len(path) > 107:
            raise NetworkError(f"local link socket path {str(self.path)!r} is too long")
        self._remove_stale()
        listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            old = os.umask(0o177)
            try:
                listener.bind(path)
            finally:
                os.umask(old)
            os.chmod(path, 0o600)
            listener.listen(16)
            listener.setblocking(False)
        except OSError as e:
            listener.close()
            with contextlib.suppress(OSError):
                os.unlink(path)
            raise NetworkError(
                f"cannot create the local link socket {self.path}: {e.strerror}"
            ) from None
        self._listener = listener
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        self._sel = selectors.DefaultSelector()
        self._sel.register(listener, selectors.EVENT_READ, listener)
        self._sel.register(self._wake_r, selectors.EVENT_READ, self._wake_r)
        self._service = Service(f"fawkes-net-link-{self.instance}", self._run, wake=self._wake)
        self._service.start()

    def _remove_stale(self) -> None:
        """Remove link sockets of this instance name that nobody serves (a killed hub's)."""
        for p in self.path.parent.glob(f"{self.instance}.*{LINK_SUFFIX}"):
            probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            try:
                probe.settimeout(0.2)
                probe.connect(os.fsencode(p))
            except (ConnectionRefusedError, FileNotFoundError):
                with contextlib.suppress(OSError):
                    os.unlink(p)
                    _log.debug("network: removed the stale local link socket %s", p)
            except OSError:
                pass  # served (or not ours to judge): left alone
            finally:
                probe.close()

    def stop(self) -> None:
        """Close every link, stop the thread, remove the socket file; idempotent."""
        service, self._service = self._service, None
        if service is not None:
            service.stop()
        with self._lock:
            conns = list(self._conns)
            self._conns.clear()
            self._offers.clear()
        for c in conns:
            with c.lock:
                c.closed = True
            self._close_conn(c)
        if self._sel is not None:
            for key in list(self._sel.get_map().values()):
                obj = key.fileobj
                if isinstance(obj, socket.socket):
                    obj.close()
            self._sel.close()
            self._sel = None
        for s in (self._listener, self._wake_r, self._wake_w):
            if s is not None:
                s.close()
        self._listener = self._wake_r = self._wake_w = None
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.path)

    def stats(self) -> dict[str, int]:
        """``local_clients`` (links up), ``local_frames`` (frames sent over links),
        ``local_coalesced`` (updates dropped for a newer one of the same interface while a
        client lagged), ``local_disconnected`` (clients disconnected for lagging),
        ``local_refused`` (link requests refused: too many clients, bad token or user)."""
        with self._lock:
            conns = list(self._conns)
            frames = self._frames_closed + sum(c.frames for c in conns)
            coalesced = self._coalesced_closed + sum(c.coalesced for c in conns)
            return {
                "local_clients": len(conns),
                "local_frames": frames,
                "local_coalesced": coalesced,
                "local_disconnected": self.disconnected,
                "local_refused": self.refused,
            }

    # ------------------------------------------------------------------ offers

    def offer(self, owner: LinkOwner, client: str, zid: str, host: object) -> dict[str, str] | None:
        """A link offer for ``client`` of Zenoh session ``zid``, if it runs on this machine.

        Returns the reply's ``link`` entry (path, one-time token, host identity), or None
        when ``host`` is not this machine's identity or the link is not running.
        """
        if host != self.host or self._service is None:
            return None
        token = secrets.token_hex(16)
        now = time.monotonic()
        with self._lock:
            for t in [t for t, o in self._offers.items() if o[3] < now]:
                del self._offers[t]
            while len(self._offers) >= _MAX_OFFERS:
                del self._offers[next(iter(self._offers))]
            self._offers[token] = (owner, client, zid, now + _OFFER_TTL)
        return {"path": str(self.path), "token": token, "host": self.host}

    # ------------------------------------------------------------------ called by connections

    def _want_write(self, conn: LinkConnection) -> None:
        with self._lock:
            self._writable.add(conn)
        self._wake()

    def _lost(self, conn: LinkConnection, why: str, lagging: bool = False) -> None:
        """``conn`` failed in some thread (its lock held): the link thread closes it."""
        with self._lock:
            self._dead.append((conn, why, lagging))
        self._wake()

    def _wake(self) -> None:
        w = self._wake_w
        if w is not None:
            with contextlib.suppress(OSError):
                w.send(b"\0")

    # ------------------------------------------------------------------ the link thread

    def _run(self) -> None:
        sel = self._sel
        service = self._service
        assert sel is not None and service is not None
        hellos: dict[socket.socket, _Hello] = {}
        while not service.stopping:
            # Idle: sleep until a connection, a wake-up or stop (hello deadlines need a tick).
            for key, mask in sel.select(0.25 if hellos else None):
                obj = key.data
                if obj is self._listener:
                    self._accept(sel, hellos)
                elif obj is self._wake_r:
                    with contextlib.suppress(OSError):
                        while self._wake_r is not None and self._wake_r.recv(4096):
                            pass
                elif isinstance(obj, _Hello):
                    self._read_hello(sel, hellos, obj)
                elif isinstance(obj, LinkConnection):
                    if mask & selectors.EVENT_READ:
                        self._read_conn(obj)
                    if mask & selectors.EVENT_WRITE and obj.flush():
                        self._interest(sel, obj, selectors.EVENT_READ)
            with self._lock:
                writable, self._writable = self._writable, set()
                dead, self._dead = self._dead, []
            for conn in writable:
                if not conn.closed:
                    self._interest(sel, conn, selectors.EVENT_READ | selectors.EVENT_WRITE)
            for conn, why, lagging in dead:
                self._drop(sel, conn, why, lagging)
            now = time.monotonic()
            for h in [h for h in hellos.values() if h.deadline < now]:
                self._refuse(sel, hellos, h, "no hello in time")
        for h in list(hellos.values()):
            with contextlib.suppress(KeyError, ValueError):
                sel.unregister(h.sock)
            h.sock.close()

    @staticmethod
    def _interest(sel: selectors.BaseSelector, conn: LinkConnection, events: int) -> None:
        with contextlib.suppress(KeyError, ValueError, OSError):
            sel.modify(conn.sock, events, conn)

    def _accept(self, sel: selectors.BaseSelector, hellos: dict[socket.socket, _Hello]) -> None:
        listener = self._listener
        if listener is None:
            return
        try:
            sock, _ = listener.accept()
        except (BlockingIOError, InterruptedError):
            return
        except OSError as e:
            _log.debug("network: accepting a local link failed: %s", e.strerror)
            return
        sock.setblocking(False)
        h = _Hello(sock)
        if len(hellos) >= self.max_clients:
            self._refuse(sel, hellos, h, "too many connections saying hello", registered=False)
            return
        hellos[sock] = h
        sel.register(sock, selectors.EVENT_READ, h)

    def _refuse(
        self,
        sel: selectors.BaseSelector,
        hellos: dict[socket.socket, _Hello],
        h: _Hello,
        why: str,
        registered: bool = True,
    ) -> None:
        self.refused += 1
        _log.debug("network: refused a local link to %s: %s", self.instance, why)
        if registered:
            hellos.pop(h.sock, None)
            with contextlib.suppress(KeyError, ValueError):
                sel.unregister(h.sock)
        with contextlib.suppress(OSError):
            h.sock.send(_record({"ok": False, "message": why}))
        h.sock.close()

    def _read_hello(
        self, sel: selectors.BaseSelector, hellos: dict[socket.socket, _Hello], h: _Hello
    ) -> None:
        try:
            chunk = h.sock.recv(_MAX_HELLO)
        except BlockingIOError:
            return
        except OSError:
            chunk = b""
        if not chunk:
            hellos.pop(h.sock, None)
            with contextlib.suppress(KeyError, ValueError):
                sel.unregister(h.sock)
            h.sock.close()
            return
        h.buf += chunk
        if len(h.buf) < _LEN.size:
            return
        size = _LEN.unpack_from(h.buf, 0)[0]
        if size > _MAX_HELLO or len(h.buf) > _LEN.size + size:
            self._refuse(sel, hellos, h, "malformed hello")
            return
        if len(h.buf) < _LEN.size + size:
            return
        try:
            doc = json.loads(bytes(h.buf[_LEN.size :]))
        except ValueError:
            doc = None
        token = doc.get("token") if isinstance(doc, dict) else None
        now = time.monotonic()
        with self._lock:
            offer = self._offers.pop(token, None) if isinstance(token, str) else None
            full = len(self._conns) >= self.max_clients
        if offer is None or offer[3] < now:
            self._refuse(sel, hellos, h, "unknown or expired token")
            return
        try:
            uid = _peer_uid(h.sock)
        except OSError:
            uid = -1
        if uid is not None and uid != os.getuid():
            self._refuse(sel, hellos, h, f"the peer runs as user {uid}")
            return
        if full:
            self._refuse(sel, hellos, h, f"{self.max_clients} local clients already")
            return
        owner, client, zid, _ = offer
        hellos.pop(h.sock, None)
        conn = LinkConnection(self, h.sock, owner, client, zid)
        conn.head = memoryview(_record({"ok": True, "protocol": _PROTOCOL}))  # goes first
        with self._lock:
            self._conns.add(conn)
        sel.modify(h.sock, selectors.EVENT_READ | selectors.EVENT_WRITE, conn)
        try:
            owner.link_attached(conn)
        except Exception:  # noqa: BLE001 - a failing owner refuses the link, the thread goes on
            _log.exception("network: attaching a local link failed")
            self._drop(sel, conn, "attaching failed", False)
            return
        if conn.flush():
            self._interest(sel, conn, selectors.EVENT_READ)

    def _read_conn(self, conn: LinkConnection) -> None:
        try:
            chunk = conn.sock.recv(64)
        except BlockingIOError:
            return
        except OSError:
            chunk = b""
        with self._lock:
            self._dead.append(
                (conn, "the client closed it" if not chunk else "it sent data", False)
            )

    def _drop(
        self, sel: selectors.BaseSelector, conn: LinkConnection, why: str, lagging: bool
    ) -> None:
        with self._lock:
            if conn not in self._conns:
                return
            self._conns.discard(conn)
            self._frames_closed += conn.frames
            self._coalesced_closed += conn.coalesced
            if lagging:
                self.disconnected += 1
        with conn.lock:
            conn.closed = True
            conn.backlog.clear()
            conn.head = None
        level = logging.WARNING if lagging else logging.DEBUG
        _log.log(level, "network: closed the local link of client %s: %s", conn.client, why)
        with contextlib.suppress(KeyError, ValueError):
            sel.unregister(conn.sock)
        self._close_conn(conn)

    @staticmethod
    def _close_conn(conn: LinkConnection) -> None:
        try:
            conn.owner.link_detached(conn)
        except Exception:  # noqa: BLE001 - cleanup: logged, the link still closes
            _log.exception("network: detaching a local link failed")
        with contextlib.suppress(OSError):
            conn.sock.shutdown(socket.SHUT_RDWR)
        conn.sock.close()


# ====================================================================== client side


class LocalLinkClient:
    """A remote blackboard's end of a local link: connects, then receives data frames.

    Args:
        offer: The ``link`` entry of the hub's reply (path, token, host).
        name: The reader thread's name.
        routes: The receivers by :func:`route_key` (read live: the owner adds and removes
            entries); a frame with a route there goes to its ``on_payload``, and once its
            header was accepted, frames with that header go to its ``apply``.
        on_frame: Called, in the reader thread, with every other frame (no route) and with
            a frame whose ``on_payload`` raised (and the exception).
        on_lost: Called once if the link ends while not being closed (the hub went away,
            or disconnected this client), in the reader thread.
        timeout: Bound of connecting and of waiting for the acknowledgement, seconds.

    Raises:
        NetworkError: If the offer is unusable, the socket missing or refused, the peer runs
            as another user or the hub refuses the token.
    """

    def __init__(
        self,
        offer: Mapping[str, object],
        name: str,
        routes: LinkRoutes,
        on_frame: Callable[[bytes, Exception | None], None],
        on_lost: Callable[[], None],
        timeout: float = _HELLO_TIMEOUT,
    ) -> None:
        path, token, host = offer.get("path"), offer.get("token"), offer.get("host")
        if not isinstance(path, str) or not isinstance(token, str) or host != host_identity():
            raise NetworkError("the hub's local link offer is not for this machine")
        _check_socket_path(path)
        self.path = path
        self.frames = 0
        self._routes = routes
        self._on_frame = on_frame
        self._on_lost = on_lost
        self._closing = False
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            sock.settimeout(timeout)
            sock.connect(path)
            uid = _peer_uid(sock)
            if uid is not None and uid != os.getuid():
                raise NetworkError(f"the local link {path} is served by user {uid}")
            sock.sendall(_record({"token": token}))
            buf = bytearray()
            deadline = time.monotonic() + timeout
            while len(buf) < _LEN.size or len(buf) < _LEN.size + _LEN.unpack_from(buf, 0)[0]:
                if len(buf) >= _LEN.size and _LEN.unpack_from(buf, 0)[0] > _MAX_HELLO:
                    raise NetworkError(f"the local link {path} answered with a malformed record")
                sock.settimeout(max(0.001, deadline - time.monotonic()))
                chunk = sock.recv(65536)
                if not chunk:
                    raise NetworkError(f"the local link {path} closed during the hello")
                buf += chunk
            size = _LEN.unpack_from(buf, 0)[0]
            try:
                ack = json.loads(bytes(buf[_LEN.size : _LEN.size + size]))
            except ValueError:
                ack = None
            if not isinstance(ack, dict) or ack.get("ok") is not True:
                why = ack.get("message") if isinstance(ack, dict) else "a malformed answer"
                raise NetworkError(f"the local link {path} refused this client: {why}")
            sock.settimeout(None)
        except OSError as e:
            sock.close()
            raise NetworkError(
                f"cannot use the local link {path}: {e.strerror or 'timed out'}"
            ) from None
        except BaseException:
            sock.close()
            raise
        self._sock = sock
        self._rest = bytes(buf[_LEN.size + size :])  # frames that came with the ack
        self._service = Service(name, self._run, wake=self._shutdown)
        self._service.start()

    def close(self) -> None:
        """End the link and join the reader thread (idempotent)."""
        self._closing = True
        self._service.stop()
        self._sock.close()

    def is_alive(self) -> bool:
        """True while the reader thread runs (the link is up)."""
        return self._service.is_alive()

    def _shutdown(self) -> None:
        with contextlib.suppress(OSError):
            self._sock.shutdown(socket.SHUT_RDWR)

    def _run(self) -> None:
        sock = self._sock
        buf = bytearray(max(65536, len(self._rest)))
        end = len(self._rest)
        buf[:end] = self._rest
        view = memoryview(buf)
        start = 0
        unpack = _LEN.unpack_from
        on_frame = self._on_frame
        routes = self._routes
        route = routes.get
        known = routes.known.get  # the dict is cleared in place, never replaced
        head = _LEN.size
        try:
            while True:
                if end == len(buf):  # full: move the partial record to the front, or grow
                    need = unpack(buf, start)[0] + head if end - start >= head else 0
                    new = bytearray(max(len(buf), need * 2))
                    new[: end - start] = view[start:end]
                    view.release()
                    buf, end, start = new, end - start, 0
                    view = memoryview(buf)
                try:
                    n = sock.recv_into(view[end:])
                except OSError:
                    n = 0
                if n == 0:
                    break
                end += n
                while end - start >= head:
                    size = unpack(buf, start)[0]
                    if size > MAX_FRAME_SIZE:
                        raise NetworkError(f"a record of {size} bytes")
                    at = start + head
                    stop = at + size
                    if stop > end:
                        break
                    start = stop
                    self.frames += 1
                    if size >= _HEAD:  # the hot path: a header accepted before
                        names = at + _HEAD + buf[at + 5] + buf[at + 6]
                        hit = known(bytes(view[at:names]))
                        if hit is not None and hit[0] == size:
                            try:
                                hit[1](hit[2], hit[3], view[names:stop])
                            except Exception as e:  # noqa: BLE001 - handed to the owner
                                on_frame(bytes(view[at:stop]), e)
                            continue
                    frame = bytes(view[at:stop])
                    key = frame_route(frame)
                    r = route(key) if key is not None else None
                    if r is None or key is None:
                        on_frame(frame, None)
                        continue
                    try:
                        r.on_payload(frame)
                    except Exception as e:  # noqa: BLE001 - handed to the owner: logged, counted
                        on_frame(frame, e)
                    else:
                        routes.learn(key, frame, r)
                if start == end:
                    start = end = 0
        except NetworkError as e:
            _log.error("network: the local link %s sent %s; closed", self.path, str(e))
        finally:
            view.release()
            sock.close()
        if not self._closing:
            _log.debug("network: the local link %s ended; data goes over Zenoh", self.path)
            self._on_lost()
