"""``RemoteBlackBoard``: the blackboard of another fawkes instance, over Zenoh.

It connects as a Zenoh *client* (scouting off) to an endpoint where the instance's hub (or a
router it is connected to) listens, and offers the whole :class:`~fawkes.blackboard.BlackBoard`
API. The instances it opens are ordinary instances of the ordinary interface classes whose
mediator is a local mirror of the served block, so plugin code cannot tell them from local
ones::

    with RemoteBlackBoard(local_endpoint("robot1"), "robot1") as bb:  # or "tcp/HOST:7447"
        pose = bb.open_for_reading(Position3DInterface, "Pose")
        pose.read()

Every remote instance has a twin on the serving blackboard (see :mod:`fawkes.net._server`),
so the one-writer rule, hash checks and listener events hold across processes. When the
serving instance goes away (its liveliness token disappears) every instance becomes invalid
(``read()``/``write()`` raise :class:`~fawkes.errors.InterfaceInvalidError`,
:meth:`RemoteBlackBoard.is_alive` is False); when it comes back the instances are opened
again automatically, each with a new ``serial()``.

Callbacks of listeners and observers registered here run in Zenoh's threads: keep them short
and do not open or close remote instances from inside them.

Only the serving hub's frames are taken: its data frames, events and messages carry its Zenoh
session id (``SourceInfo``), learnt from its replies; a frame from any other session (a forged
``fawkes/<instance>/bb/data/...`` sample) is dropped and counted (attribute ``forged``).
A ``RemoteBlackBoard`` left open at interpreter exit is closed then (its threads are daemon
threads: it never keeps a script from ending).

On the serving hub's own machine (and user) the data frames come over the hub's local link, a
Unix socket, instead of Zenoh (:mod:`fawkes.net._local_link`; about five times faster);
everything else stays on Zenoh. :attr:`RemoteBlackBoard.data_path` says which path the data
takes; ``local_link=False`` keeps a connection on Zenoh. If the link ends while the hub stays
(it disconnected a reader that did not keep up), the data goes on over Zenoh.
"""

from __future__ import annotations

import base64
import builtins
import logging
import threading
import time
import uuid
import weakref
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import zenoh

from fawkes.blackboard.core import BlackBoardCore, EventList, resolve_type
from fawkes.blackboard.interface_info import BlackBoardStatistics, InterfaceInfo
from fawkes.blackboard.notifier import call_safely
from fawkes.clock.clock import Clock
from fawkes.clock.time import Time
from fawkes.errors import (
    FawkesError,
    InterfaceInvalidError,
    InterfaceVersionMismatchError,
    NetworkError,
    WriterActiveError,
)
from fawkes.interface.binding import InstanceBinding, mediator_of
from fawkes.interface.interface import Interface
from fawkes.interface.layout import TIMESTAMP
from fawkes.net._errors import remote_error
from fawkes.net._local_link import LinkRoutes, LocalLinkClient, host_identity, route_key
from fawkes.net._mirror import HubIdentity, RemoteShared
from fawkes.net._worker import Worker
from fawkes.net.frames import decode_data, decode_json, decode_message, encode_json
from fawkes.net.keys import Keys
from fawkes.net.session import (
    close_session,
    open_session,
    source_of,
    undeclare,
    zenoh_config,
    zenoh_message,
)

if TYPE_CHECKING:
    from collections.abc import Callable

    from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver

__all__ = ["CLIENT_LEASE_MS", "RemoteBlackBoard"]

_log = logging.getLogger("fawkes.net")
_TS = TIMESTAMP

#: Lease of a remote blackboard's link: a silent connection is given up after this long.
CLIENT_LEASE_MS = 1000


class RemoteBlackBoard(BlackBoardCore):
    """The blackboard of the fawkes instance ``instance``, reached at ``endpoint``.

    Args:
        endpoint: A Zenoh endpoint, e.g. ``"tcp/127.0.0.1:7447"``.
        instance: The instance name (``/fawkes/instance_name`` of the serving side).
        timeout: Seconds to wait for the connection and for each request's answer.
        clock: The clock that stamps this side's writes and messages (default: system time).
        zenoh_options: Extra Zenoh configuration keys (TLS certificates, ...).
        zenoh_config_file: A Zenoh JSON5 configuration file to start from.
        local_link: Take the data over the hub's local link when the hub runs on this
            machine (False: always over Zenoh).

    Raises:
        NetworkError: If the instance is not reachable within ``timeout``.
    """

    def __init__(
        self,
        endpoint: str,
        instance: str,
        timeout: float = 5.0,
        *,
        clock: Clock | None = None,
        zenoh_options: Mapping[str, Any] | None = None,
        zenoh_config_file: str | Path | None = None,
        local_link: bool = True,
    ) -> None:
        if timeout <= 0:
            raise ValueError(f"timeout must be > 0 seconds, got {timeout!r}")
        self.endpoint = endpoint
        self.instance = instance
        self.timeout = float(timeout)
        self.keys = Keys(instance)
        self.client_id = uuid.uuid4().hex
        super().__init__(clock)
        self._ops = threading.RLock()
        self._mirrors: dict[str, RemoteShared] = {}
        self._writer_tokens: dict[str, zenoh.LivelinessToken] = {}
        self._alive = threading.Event()
        self._seen = False
        self._present = False
        self._closed = False
        self._reconnects = 0
        self.errors = 0
        #: Frames dropped because they did not come from the serving hub's session.
        self.forged = 0
        self._hub_zid: str | None = None
        # The hub's Zenoh id as Zenoh hands it over (a ZenohId, compared by value), learnt from
        # the first frame that passed the full check: the hot path compares ids, not strings.
        self._hub = HubIdentity()
        self._use_link = bool(local_link)
        self._link: LocalLinkClient | None = None
        self._link_frames = 0  # frames of links that ended
        self._routes = LinkRoutes()  # link frames -> mirror
        self._data_subs: dict[str, object] = {}  # uid -> Zenoh data subscriber (no link)
        deadline = time.monotonic() + self.timeout
        cfg = zenoh_config(
            mode="client",
            connect=[endpoint],
            multicast_scouting=False,
            lease_ms=CLIENT_LEASE_MS,
            connect_timeout_ms=max(1, int(self.timeout * 1000)),
            retry_ms=(100, 500),
            config_file=zenoh_config_file,
            extra=zenoh_options,
        )
        self._session = open_session(cfg, f"connection to {endpoint} (instance {instance!r})")
        self.zid = str(self._session.zid())
        self._decls: list[object] = []
        self._obs_sub: Any = None
        self._worker = Worker(f"fawkes-net-{instance}")
        try:
            live = self._session.liveliness()
            self._decls.append(
                live.declare_subscriber(self.keys.alive, self._guard(self._on_alive), history=True)
            )
            if not self._alive.wait(max(0.0, deadline - time.monotonic())):
                raise NetworkError(
                    f"fawkes instance {instance!r} is not reachable at {endpoint}: no hub of "
                    f"that name answered within {self.timeout:g} s"
                )
            self._connect_link()  # learns the hub's Zenoh id (and gets a local link)
            self._decls.append(
                self._session.declare_subscriber(
                    self.keys.client_msg(self.client_id), self._hub_guard(self._on_deliver)
                )
            )
            self._token = live.declare_token(self.keys.client(self.client_id))
        except BaseException:
            self._worker.stop()
            close_session(self._session)
            raise
        # Closed at exit if the user forgot (never keeps the interpreter from ending).
        self._finalizer = weakref.finalize(self, RemoteBlackBoard._close_ref, weakref.ref(self))

    @staticmethod
    def _close_ref(ref: weakref.ReferenceType[RemoteBlackBoard]) -> None:
        bb = ref()
        if bb is not None:
            bb.close()

    # ================================================================== connection

    @property
    def session(self) -> zenoh.Session:
        """The Zenoh session of this connection."""
        return self._session

    def is_alive(self) -> bool:
        """True while the serving instance is reachable."""
        return self._alive.is_set() and not self._closed

    def reconnections(self) -> int:
        """How often the connection came back after being lost."""
        return self._reconnects

    @property
    def data_path(self) -> str:
        """``"local"`` while data frames come over the hub's local link, else ``"zenoh"``."""
        link = self._link
        return "local" if link is not None and link.is_alive() else "zenoh"

    @property
    def local_frames(self) -> int:
        """How many data frames came over local links so far."""
        link = self._link
        return self._link_frames + (link.frames if link is not None else 0)

    def wait_alive(self, timeout: float) -> bool:
        """Wait until the serving instance is reachable (and re-opening is done)."""
        deadline = time.monotonic() + timeout
        while not self.is_alive():
            if self._closed or time.monotonic() >= deadline:
                return False
            self._alive.wait(min(0.05, max(0.0, deadline - time.monotonic())))
        return True

    def close(self, iface: Interface | None = None) -> None:
        """Close ``iface``, or with no argument: close every instance and disconnect.

        Closing an instance works also while the connection is down (it is then not opened
        again on reconnection).
        """
        if iface is not None:
            self._close_instance(iface)
            return
        with self._ops:
            if self._closed:
                return
            self._closed = True
        if self._alive.is_set():
            try:
                self._request("close", {"client": self.client_id, "all": True, "zid": self.zid})
            except FawkesError as e:
                _log.debug("network: closing remote instances failed: %s", str(e))
        with self._lock:
            mirrors = list(self._mirrors.values())
            self._mirrors.clear()
        for m in mirrors:
            for i in m.instances():
                self._drop(m, i)
            m.undeclare()
        self._close_link()
        undeclare(*self._decls, self._obs_sub, *self._writer_tokens.values(), self._token)
        undeclare(*self._data_subs.values())
        self._data_subs.clear()
        self._writer_tokens.clear()
        self._alive.clear()
        self._worker.stop()
        close_session(self._session)
        self._finalizer.detach()

    def shutdown(self) -> None:
        """Close every instance and disconnect (``close()`` with no argument)."""
        self.close()

    def close_all(self) -> None:
        """Close every instance opened here (the connection stays)."""
        with self._lock:
            instances = [i for m in self._mirrors.values() for i in m.instances()]
        for iface in instances:
            self._close_instance(iface)

    def __enter__(self) -> RemoteBlackBoard:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _guard(self, fn: Callable[[zenoh.Sample], None]) -> Callable[[zenoh.Sample], None]:
        def cb(sample: zenoh.Sample) -> None:
            try:
                fn(sample)
            except NetworkError as e:
                self.errors += 1
                _log.error("network: rejected frame on %s: %s", sample.key_expr, str(e))
            except Exception:  # noqa: BLE001 - network callback boundary: logged and counted
                self.errors += 1
                _log.exception("network: handling a sample on %s failed", sample.key_expr)

        return cb

    def _hub_guard(self, fn: Callable[[zenoh.Sample], None]) -> Callable[[zenoh.Sample], None]:
        """``_guard`` for frames only the hub sends: others are dropped and counted."""
        guarded = self._guard(fn)

        def cb(sample: zenoh.Sample) -> None:
            hub = self._hub_zid
            if hub is None:
                return  # between a restart of the hub and the first reply of the new one
            info = sample.source_info
            zid = info.source_id.zid if info is not None else None
            if zid is None or str(zid) != hub:
                self.forged += 1
                level = logging.WARNING if self.forged == 1 else logging.DEBUG
                _log.log(
                    level,
                    "network: dropped a frame on %s from Zenoh session %s, not the hub of %s; "
                    "%d dropped so far",
                    sample.key_expr,
                    source_of(sample) or "<unnamed>",
                    self.instance,
                    self.forged,
                )
                return
            self._hub.id = zid
            guarded(sample)

        return cb

    def _on_alive(self, sample: zenoh.Sample) -> None:
        if self._closed:
            return
        if sample.kind == zenoh.SampleKind.DELETE:
            self._present = False
            self._hub_zid = None
            self._hub.id = None
            if self._alive.is_set():
                _log.warning("network: instance %s went away; instances invalid", self.instance)
            self._alive.clear()
            with self._lock:
                for m in self._mirrors.values():
                    for i in m.instances():
                        InstanceBinding.of(i).lose()
            return
        self._present = True
        if self._seen and not self._alive.is_set():
            self._worker.submit(self._reconnect)
        else:
            self._seen = True
            self._alive.set()

    def _reconnect(self) -> None:
        """Open every instance again after the serving instance came back."""
        with self._ops:
            if self._closed or not self._present or self._alive.is_set():
                return
            if self._use_link and self._link is None:
                try:
                    self._connect_link()
                except FawkesError as e:
                    _log.debug("network: no local link after reconnecting: %s", str(e))
            with self._lock:
                mirrors = list(self._mirrors.values())
            for m in mirrors:
                m.seq = 0
                for iface in m.instances():
                    if iface.is_valid() or not self._present:
                        continue
                    try:
                        self._reopen(m, iface)
                    except FawkesError as e:
                        _log.error("network: re-opening %s failed: %s", iface.uid(), str(e))
            if not self._present:
                return
            self._reconnects += 1
            self._alive.set()
        _log.info("network: instance %s is back; instances re-opened", self.instance)

    def _reopen(self, m: RemoteShared, iface: Interface) -> None:
        data = None
        writer = iface.is_writer()
        if writer:
            with m.lock:
                data = base64.b64encode(bytes(m.data)).decode("ascii")
        reply = self._open_request(m, iface.id(), iface.owner(), writer, data)
        with self._lock:
            old = iface.serial()
            serial = uuid.UUID(hex=reply["serial"])
            if iface is m.writer:
                m.writer_serial = serial.bytes
            m.mem_serial = int(reply["mem_serial"])
            if not writer:  # the next read() reports what changed meanwhile
                self._take_data(m, reply, force=True)
            m.set_state(int(reply["seq"]), reply["state"])
            InstanceBinding.of(iface).restore(serial, m.mem_serial)
        _log.debug("network: re-opened %s (serial %s -> %s)", iface.uid(), old, serial)

    # ================================================================== local link

    def _connect_link(self) -> None:
        """Ask the hub (``list``) for a local link and use it if offered; else stay on Zenoh.

        The reply also tells the hub's Zenoh session id. With a link, the Zenoh data
        subscriptions of the mirrors are undeclared (after a reconnection: the hub was away,
        nothing is in flight).
        """
        doc: dict[str, Any] = {"type": "", "id": ""}
        if self._use_link:
            doc["link"] = {"host": host_identity(), "client": self.client_id, "zid": self.zid}
        offer = self._request("list", doc).get("link")
        if not isinstance(offer, dict):
            return
        try:
            link = LocalLinkClient(
                offer,
                f"fawkes-net-link-{self.instance}",
                self._routes,
                self._on_link_frame,
                self._on_link_lost,
                timeout=min(self.timeout, 2.0),
            )
        except NetworkError as e:
            _log.debug("network: no local link to %s (data over Zenoh): %s", self.instance, e)
            return
        with self._lock:
            self._link = link
            subs = list(self._data_subs.items())
            self._data_subs.clear()
            for uid, sub in subs:
                m = self._mirrors.get(uid)
                if m is not None:
                    m.subs = [x for x in m.subs if x is not sub]
        undeclare(*(sub for _, sub in subs))
        _log.debug("network: data of %s over the local link %s", self.instance, link.path)

    def _close_link(self) -> None:
        link, self._link = self._link, None
        if link is not None:
            link.close()
            self._link_frames += link.frames

    def _on_link_lost(self) -> None:
        """The link ended under us (link thread): declare the Zenoh data subscriptions."""
        with self._lock:
            link, self._link = self._link, None
            if link is None:
                return
            self._link_frames += link.frames
            if self._closed:
                return
            try:
                for m in self._mirrors.values():
                    self._subscribe_data(m)
            except zenoh.ZError as e:  # the session is going away too
                _log.debug("network: no Zenoh data subscription: %s", zenoh_message(e))

    def _subscribe_data(self, m: RemoteShared) -> None:
        """The Zenoh data subscription of ``m`` (caller holds the lock)."""
        if m.uid in self._data_subs:
            return
        sub = self._session.declare_subscriber(
            self.keys.iface("data", m.type_name, m.id), self._data_cb(m)
        )
        self._data_subs[m.uid] = sub
        m.subs.append(sub)

    def _on_link_frame(self, frame: bytes, error: Exception | None) -> None:
        """A link frame for no open interface, or one its mirror rejected (``error``)."""
        try:
            if error is not None:
                raise error
            f = decode_data(frame)  # a malformed frame raises with a precise message
            _log.debug("network: local link frame for %s::%s, not open here", f.type_name, f.id)
        except NetworkError as e:
            self.errors += 1
            _log.error("network: rejected a local link frame from %s: %s", self.instance, str(e))
        except Exception:  # noqa: BLE001 - link thread boundary: logged and counted
            self.errors += 1
            _log.exception("network: handling a local link frame from %s failed", self.instance)

    # ================================================================== requests

    def _request(self, op: str, doc: dict[str, Any]) -> dict[str, Any]:
        what = f"{op} on instance {self.instance!r}"
        try:
            replies = self._session.get(
                self.keys.bb(op), payload=encode_json(doc), timeout=self.timeout
            )
            for r in replies:
                ok = r.ok
                if ok is not None:
                    reply = decode_json(ok.payload.to_bytes(), "reply")
                    break
            else:
                raise NetworkError(f"{what}: no answer within {self.timeout:g} s")
        except zenoh.ZError as e:
            raise NetworkError(f"{what} failed: {zenoh_message(e)}") from None
        if reply.get("ok") is not True:
            raise remote_error(reply, what)
        zid = reply.get("zid")
        if isinstance(zid, str) and zid != self._hub_zid:
            self._hub_zid = zid
            self._hub.id = None
        return reply

    def _open_request(
        self, m: RemoteShared, ident: str, owner: str, writer: bool, data: str | None = None
    ) -> dict[str, Any]:
        doc = {
            "client": self.client_id,
            "type": m.type_name,
            "id": ident,
            "hash": m.hash.hex(),
            "writer": writer,
            "owner": owner,
            "data": data,
            "zid": self.zid,
        }
        reply = self._request("open", doc)
        try:
            uuid.UUID(hex=reply["serial"])
            int(reply["mem_serial"])
            int(reply["seq"])
            block = base64.b64decode(reply["data"], validate=True)
        except (KeyError, TypeError, ValueError) as e:
            raise NetworkError(f"malformed open reply from {self.instance!r}: {e}") from None
        if len(block) != len(m.data):
            raise NetworkError(f"open reply for {m.uid} has a block of {len(block)} bytes")
        reply["block"] = block
        return reply

    @staticmethod
    def _take_data(m: RemoteShared, reply: dict[str, Any], force: bool = False) -> None:
        block: bytes = reply["block"]
        with m.lock:
            if force or _TS.unpack_from(block, 0) >= _TS.unpack_from(m.data, 0):
                m.store(block)

    # ================================================================== opening

    def _check_usable(self) -> None:
        if self._closed:
            raise NetworkError(f"remote blackboard of {self.instance!r} is closed")
        if not self._alive.is_set():
            raise NetworkError(f"instance {self.instance!r} is not reachable now")

    def _mirror(self, cls: type[Interface], ident: str) -> tuple[RemoteShared, bool]:
        uid = f"{cls.type_name()}::{ident}"
        with self._lock:
            m = self._mirrors.get(uid)
            if m is not None:
                if m.hash != cls.hash():
                    raise InterfaceVersionMismatchError(
                        f"interface {uid} is open here with hash {m.hash.hex().upper()}, not "
                        f"{cls.hash_printable()}",
                        uid=uid,
                    )
                return m, False
            m = RemoteShared(cls, ident, self.clock, self._session, self._close_instance)
            s, k = self._session, self.keys
            m.subs = [
                s.declare_subscriber(
                    k.iface("event", m.type_name, ident), self._hub_guard(self._event_cb(m))
                ),
            ]
            self._routes.add(route_key(m.type_name, ident), m)
            if self._link is None:
                self._subscribe_data(m)
            # Not express: a message goes out as fast (the queue is sent at once when the
            # link is idle), for about a third of the sending thread's CPU time per put.
            m.msg_pub = s.declare_publisher(
                k.iface("msg", m.type_name, ident),
                congestion_control=zenoh.CongestionControl.BLOCK,
                express=False,
            )
            m.msg_source = zenoh.SourceInfo(m.msg_pub.id, 0)
            self._mirrors[uid] = m
            return m, True

    def _open(
        self, cls: type[Interface], ident: str, owner_name: str, writer: bool, events: EventList
    ) -> Interface:
        """Open ``cls::ident`` on the serving instance (listeners hear of it from there).

        Raises:
            WriterActiveError: If the interface has a writer there (local or remote).
            InterfaceVersionMismatchError: If the serving side has another definition.
            InterfaceNotFoundError: If the type is unknown on the serving side.
            NetworkError: If the serving instance is not reachable.
        """
        with self._ops:
            self._check_usable()
            m, new = self._mirror(cls, ident)
            try:
                if writer and m.writer is not None:
                    w = m.writer.owner()
                    raise WriterActiveError(
                        f"interface {m.uid} already has a writer (owner '{w}')",
                        uid=m.uid,
                        writer=w,
                    )
                reply = self._open_request(m, ident, owner_name, writer)
            except BaseException:
                if new:
                    self._forget(m)
                raise
            with self._lock:
                m.mem_serial = int(reply["mem_serial"])
                # Over the link a frame may overtake the reply: keep the newer block then.
                self._take_data(m, reply, force=new and self._link is None)
                m.set_state(int(reply["seq"]), reply["state"])
                iface = cls()
                InstanceBinding.open(
                    iface, m, ident, writer, owner_name, uuid.UUID(hex=reply["serial"])
                )
                if writer:
                    with m.lock:  # the data subscription checks the writer under the lock
                        m.writer = iface
                        m.writable()
                    m.writer_serial = iface.serial().bytes
                    m.write_pub = self._session.declare_publisher(
                        self.keys.iface("write", m.type_name, ident),
                        congestion_control=zenoh.CongestionControl.BLOCK,
                        express=False,
                    )
                    m.write_source = zenoh.SourceInfo(m.write_pub.id, 0)
                    self._writer_tokens[m.uid] = self._session.liveliness().declare_token(
                        self.keys.writer(m.type_name, ident, self.client_id)
                    )
                else:
                    m.readers.append(iface)
            return iface

    def _open_targets(
        self, type_pattern: str, id_pattern: str
    ) -> builtins.list[tuple[type[Interface], str]]:
        """Every served interface matching the patterns; types unknown here raise."""
        return [
            (resolve_type(i.type, self.interface_types), i.id)
            for i in self.list(type_pattern, id_pattern)
        ]

    # ================================================================== closing

    def _drop(self, m: RemoteShared, iface: Interface) -> None:
        """Forget ``iface`` locally (caller holds no lock)."""
        with self._lock:
            m.drop_instance(iface)
            binding = InstanceBinding.of(iface)
            if iface is m.writer:
                with m.lock:
                    m.writer = None
                    m.writer_serial = b""
                    binding.close()
                undeclare(self._writer_tokens.pop(m.uid, None), m.write_pub)
                m.write_pub = None
            else:
                m.readers = [r for r in m.readers if r is not iface]
                binding.close()

    def _forget(self, m: RemoteShared) -> None:
        with self._lock:
            if self._mirrors.get(m.uid) is m and not m.instances():
                del self._mirrors[m.uid]
                self._routes.remove(route_key(m.type_name, m.id))
                self._data_subs.pop(m.uid, None)
                m.undeclare()

    def _close_instance(self, iface: Interface) -> None:
        m = mediator_of(iface)
        if not isinstance(m, RemoteShared) or self._mirrors.get(m.uid) is not m:
            if iface.is_valid():
                raise InterfaceInvalidError(
                    f"{iface.uid()} is not an instance of this remote blackboard", uid=iface.uid()
                )
            return
        with self._ops:
            if all(i is not iface for i in m.instances()):
                return
            serial = iface.serial()
            was_valid = iface.is_valid()
            self._drop(m, iface)
            if was_valid and self._alive.is_set():
                try:
                    self._request(
                        "close", {"client": self.client_id, "serial": serial.hex, "zid": self.zid}
                    )
                except FawkesError as e:
                    _log.warning("network: closing %s remotely failed: %s", iface.uid(), str(e))
            self._forget(m)

    # ================================================================== listing

    def _infos(self, type_pattern: str, id_pattern: str) -> list[InterfaceInfo]:
        self._check_usable()
        reply = self._request("list", {"type": type_pattern, "id": id_pattern})
        out: list[InterfaceInfo] = []
        try:
            for d in reply["interfaces"]:
                sec, usec = d["timestamp"]
                out.append(
                    InterfaceInfo(
                        type=str(d["type"]),
                        id=str(d["id"]),
                        uid=str(d["uid"]),
                        hash=bytes.fromhex(d["hash"]),
                        hash_printable=str(d["hash"]).upper(),
                        mem_serial=int(d["mem_serial"]),
                        has_writer=bool(d["has_writer"]),
                        num_readers=int(d["num_readers"]),
                        writer=str(d["writer"]),
                        readers=tuple(str(r) for r in d["readers"]),
                        timestamp=Time(int(sec), int(usec)),
                    )
                )
        except (KeyError, TypeError, ValueError) as e:
            raise NetworkError(f"malformed list reply from {self.instance!r}: {e}") from None
        return sorted(out, key=lambda i: i.uid)

    def list_all(self) -> list[InterfaceInfo]:
        """Every interface of the serving instance, sorted by uid."""
        return self._infos("*", "*")

    def list(self, type_pattern: str = "*", id_pattern: str = "*") -> list[InterfaceInfo]:
        """The served interfaces matching the glob patterns, sorted by uid."""
        return self._infos(type_pattern, id_pattern)

    def statistics(self) -> BlackBoardStatistics:
        """Counts of this side's mirrored interfaces, instances, listeners and observers."""
        with self._lock:
            return self._statistics_of(self._mirrors.values())

    # ================================================================== incoming samples

    def _data_cb(self, m: RemoteShared) -> Callable[[zenoh.Sample], None]:
        """The data subscription's callback: the mirror's :meth:`~RemoteShared.on_sample`.

        The hot path of every remote update: Zenoh calls the mirror's bound method directly.
        A frame whose source is the hub's Zenoh id as learnt (:attr:`_hub`) goes straight to
        the mirror; any other (the first one, a forged one, one while no hub is known) takes
        :meth:`_hub_guard`'s full check, which learns the id or drops the frame.
        """
        on_payload = m.on_payload

        def take(sample: zenoh.Sample) -> None:
            on_payload(sample.payload.to_bytes())

        m.hub = self._hub
        m.checked = self._hub_guard(take)
        m.on_error = self._rejected
        return m.on_sample

    def _rejected(self, sample: zenoh.Sample, e: Exception) -> None:
        """Count and log a frame the mirror's fast path rejected (as :meth:`_guard` does)."""
        self.errors += 1
        if isinstance(e, NetworkError):
            _log.error("network: rejected frame on %s: %s", sample.key_expr, str(e))
        else:
            _log.error("network: handling a sample on %s failed", sample.key_expr, exc_info=e)

    def _event_cb(self, m: RemoteShared) -> Callable[[zenoh.Sample], None]:
        def cb(sample: zenoh.Sample) -> None:
            m.on_event(decode_json(sample.payload.to_bytes(), "event"))

        return cb

    def _on_deliver(self, sample: zenoh.Sample) -> None:
        frame = decode_message(sample.payload.to_bytes())
        m = self._mirrors.get(f"{frame.type_name}::{frame.id}")
        if m is None:
            raise NetworkError(f"message for {frame.type_name}::{frame.id}, not open here")
        m.on_message(frame)

    def _on_obs(self, sample: zenoh.Sample) -> None:
        doc = decode_json(sample.payload.to_bytes(), "observer event")
        kind, type_name, ident = doc.get("kind"), doc.get("type"), doc.get("id")
        if kind not in ("created", "destroyed"):
            raise NetworkError(f"unknown observer event {kind!r}")
        if not isinstance(type_name, str) or not isinstance(ident, str):
            raise NetworkError("malformed observer event: type and id must be strings")
        created = kind == "created"
        for obs in list(self._observers):
            if obs._bbio_matches(created, type_name, ident):
                fn = obs.bb_interface_created if created else obs.bb_interface_destroyed
                call_safely(f"bb_interface_{kind}", obs, fn, type_name, ident)

    # ================================================================== listeners

    def _entries_of(self, iface: Interface) -> RemoteShared | None:
        m = self._mirrors.get(iface.uid())
        if m is None or mediator_of(iface) is not m or all(i is not iface for i in m.instances()):
            return None
        return m

    def _all_entries(self) -> Iterable[RemoteShared]:
        return list(self._mirrors.values())

    def register_observer(self, observer: BlackBoardInterfaceObserver) -> None:
        """Register ``observer`` for the serving instance's created/destroyed events."""
        with self._lock:
            super().register_observer(observer)
            if self._obs_sub is None and not self._closed:
                self._obs_sub = self._session.declare_subscriber(
                    self.keys.iface_all("obs"), self._hub_guard(self._on_obs)
                )

    def __repr__(self) -> str:
        state = "alive" if self.is_alive() else ("closed" if self._closed else "down")
        return f"<RemoteBlackBoard {self.instance}@{self.endpoint} {state}>"
