"""The serving side of the remote blackboard: one hub-side instance per remote instance.

For every instance a :class:`~fawkes.net.RemoteBlackBoard` opens, the server opens a real
instance (a *proxy*) of the same kind on the application's blackboard, owned by the remote
owner's name. So the serving blackboard stays the one authority: the one-writer rule, hash
checks, ``num_readers()`` and the listener events all come from it, for local and remote
instances alike. The remote instance takes the proxy's ``serial()``, so serials in events and
in messages' ``sender_id()`` are the same on both sides.

Per uid with remote instances, an :class:`_Export` listener (attached to one proxy, the
*anchor*) publishes every write as a data frame and every reader/writer change as an event.
Remote writers' frames are written through their proxy writer (keeping their timestamps);
remote readers' message frames are enqueued through their proxy reader (``hops() + 1``);
messages for a remote writer are taken from its proxy by a message listener and sent to the
writer's client. A client that vanishes (its liveliness token goes) has its proxies closed, so
a dead remote writer never blocks the interface.

Frames are accepted only from their owner: every frame the hub sends carries the hub
session's Zenoh id as its ``SourceInfo`` (remote blackboards drop others), and a remote
writer's data frame or a remote reader's message frame is taken only if its ``SourceInfo``
names the Zenoh session that opened that writer or reader (the owner of its liveliness
token). Frames of anybody else are dropped and counted (``stats()["forged"]``). On a
read-only server (a network endpoint with ``/fawkes/network/read_only``) remote writers are
refused (:class:`~fawkes.errors.AccessDeniedError`) and remote messages dropped and counted
(``stats()["refused"]``).

Clients on this machine get their data frames over the hub's local link instead
(:mod:`fawkes.net._local_link`): ``list`` requests may ask for a link offer, and each export
sends every frame to the links of its proxies' clients before publishing it on Zenoh.
"""

from __future__ import annotations

import base64
import logging
import re
import threading
import uuid
from typing import TYPE_CHECKING, Any, NamedTuple

import zenoh

from fawkes.blackboard.blackboard import BlackBoard, check_names
from fawkes.blackboard.interface_listener import (
    BBIL_FLAG_DATA,
    BBIL_FLAG_MESSAGES,
    BBIL_FLAG_READER,
    BBIL_FLAG_WRITER,
    BlackBoardInterfaceListener,
)
from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
from fawkes.errors import (
    AccessDeniedError,
    FawkesError,
    InterfaceNotFoundError,
    InterfaceVersionMismatchError,
    NetworkError,
    WriterActiveError,
)
from fawkes.interface.binding import (
    InstanceBinding,
    forward_message,
    mark_relayed,
    mediator_of,
    shared_block,
)
from fawkes.interface.interface import Interface
from fawkes.interface.layout import HEADER_SIZE
from fawkes.interface.mediator import InterfaceMediator
from fawkes.net._local_link import LinkConnection, LocalLinkServer, route_key
from fawkes.net.frames import (
    MESSAGE_ID,
    MESSAGE_ID_OFFSET,
    ZERO_SERIAL,
    data_header,
    decode_data,
    decode_json,
    decode_message,
    encode_json,
    encode_message_of,
    message_from_frame,
)
from fawkes.net.keys import Keys
from fawkes.net.session import source_of, undeclare

if TYPE_CHECKING:
    from fawkes.interface.message import Message

__all__ = ["BlackBoardServer", "error_reply", "info_to_json"]

_log = logging.getLogger("fawkes.net")
_CLIENT_RE = re.compile(r"[0-9a-f]{32}")
_HASH_RE = re.compile(r"[0-9A-Fa-f]{32}")
_ZID_RE = re.compile(r"[0-9a-f]{1,32}")
# Message frames (see fawkes.net.frames): the message id sits between the fixed fields
# (kind, hops, name lengths, hash, serials) and the thread length, block size and names;
# everything else of a reader's frames repeats from message to message.
_MSG_ID = MESSAGE_ID
_MSG_ID_AT = MESSAGE_ID_OFFSET
_MSG_NAMES_AT = MESSAGE_ID_OFFSET + MESSAGE_ID.size
#: Most message routes remembered (cleared when full, and whenever a proxy closes).
_ROUTES_MAX = 1024


def error_reply(e: BaseException) -> dict[str, object]:
    """The JSON reply for a failed request: error class name, message and details."""
    reply: dict[str, object] = {"ok": False, "error": type(e).__name__, "message": str(e)}
    for attr in ("uid", "writer", "type_name", "plugin", "path"):
        value = getattr(e, attr, None)
        if isinstance(value, str):
            reply[attr] = value
    return reply


def info_to_json(info: Any) -> dict[str, object]:
    """An ``InterfaceInfo`` as JSON-ready data."""
    return {
        "type": info.type,
        "id": info.id,
        "uid": info.uid,
        "hash": info.hash_printable,
        "mem_serial": info.mem_serial,
        "has_writer": info.has_writer,
        "num_readers": info.num_readers,
        "writer": info.writer,
        "readers": list(info.readers),
        "timestamp": [info.timestamp.sec, info.timestamp.usec],
    }


def _state(iface: Interface) -> dict[str, object]:
    return {"has_writer": iface.has_writer(), "writer": iface.writer(), "readers": iface.readers()}


def _shared_block(iface: Interface) -> tuple[bytes, uuid.UUID]:
    """The shared block of ``iface``'s uid and the serial of its writer (zeros if none)."""
    block, serial = shared_block(iface)
    return block, serial if serial is not None else ZERO_SERIAL


def _matching(status: object) -> bool:
    """Whether a Zenoh matching status says subscribers match (a status object or a bool)."""
    return bool(getattr(status, "matching", status))


class _Proxy:
    """A hub-side instance opened for a remote instance."""

    __slots__ = ("binding", "client", "export", "forward", "iface", "lock", "zid", "zid_id")

    def __init__(self, iface: Interface, client: str, zid: str, export: _Export) -> None:
        self.iface = iface
        # Its binding (an open local instance keeps one until closed): messages of remote
        # readers go through it with their sender's id (forward_message, see _on_msg).
        self.binding = InstanceBinding.of(iface)
        self.client = client
        self.zid = zid  # the Zenoh session that opened it: only its frames are taken
        # The same id as Zenoh hands it over (a ZenohId, compared by value), learnt from the
        # first frame that passed the string check: later frames compare ids, not strings.
        self.zid_id: object = None
        self.export = export
        self.forward: _Forward | None = None
        self.lock = threading.Lock()


class _MsgRoute(NamedTuple):
    """A message frame layout that passed the full check once (see ``_on_msg``).

    A later frame with the same bytes before the message id (the key of the route) and the
    same thread length, block size and names (``tail``) at the same total size differs only
    in its message id and block: it is the same message type through the same proxy reader,
    from the same sender, with the same hops and sender thread. ``proto`` is a message of
    that type with those hops and that thread (and no id, sender or block yet): each such
    frame's message is a ``clone()`` of it with the frame's block.
    """

    proxy: _Proxy
    mcls: type[Message]
    tail: bytes
    size: int
    total: int
    hops: int
    thread: str
    proto: Message


class _Export(BlackBoardInterfaceListener):
    """Publishes the data and reader/writer events of one uid to its remote instances."""

    def __init__(self, server: BlackBoardServer, cls: type[Interface], ident: str) -> None:
        super().__init__(f"net-export {cls.type_name()}::{ident}")
        self.server = server
        self.cls = cls
        self.type_name = cls.type_name()
        self.ident = ident
        self.hash = cls.hash()
        self.proxies: list[_Proxy] = []
        self.anchor: Interface | None = None
        self.shared: InterfaceMediator | None = None  # the anchor's record (see attach)
        # The values (the block after its timestamp) of the last published block: a write is
        # "changed" unless the new frame ends with them.
        self.last = b""
        # (writer, header of an unchanged write, header of a changed write): a frame is one
        # of them and the block; they name the writer's serial, so they change with it.
        self.heads: tuple[object, bytes, bytes] = (self, b"", b"")
        # Where the block starts in a frame (after the header and the names).
        self.off = len(data_header(self.type_name, ident, self.hash, bytes(16), 0))
        self.seq = 0
        self.seq_lock = threading.Lock()
        # Local links of this uid's clients on this machine (see fawkes.net._local_link).
        self.links: tuple[LinkConnection, ...] = ()
        self.route = route_key(self.type_name, ident)
        keys = server.keys
        self.data_pub: zenoh.Publisher | None = server.session.declare_publisher(
            keys.iface("data", self.type_name, ident),
            congestion_control=server.congestion,
            express=server.express,
        )
        self.source = zenoh.SourceInfo(self.data_pub.id, 0)
        self.event_key = keys.iface("event", self.type_name, ident)
        # Whether a data frame goes on Zenoh too (``zput``): unless every proxy's client
        # takes its frames over a local link (``linked_only``, set by the server's _relink)
        # and no other Zenoh subscriber matches the key (``subscribed``, kept by Zenoh's
        # matching listener). A put nobody receives costs the writer ~1.3 us, and on a link
        # the reader's wake-up mostly waits for the writer's thread to block.
        self.linked_only = False
        self.subscribed = True
        self.zput = True
        self._put_lock = threading.Lock()
        self._matched = False  # a matching callback came (newer than the first status)
        self.matching: zenoh.MatchingListener[None] | None = (
            self.data_pub.declare_matching_listener(self._on_matching)
        )
        first = _matching(self.data_pub.matching_status)
        with self._put_lock:
            if not self._matched:
                self.subscribed = first
                self._update_put()

    def _on_matching(self, status: zenoh.MatchingStatus) -> None:
        # Zenoh's thread: a subscriber of the data key appeared, or the last one went away.
        with self._put_lock:
            self._matched = True
            self.subscribed = _matching(status)
            self._update_put()

    def set_linked_only(self, linked_only: bool) -> None:
        """Whether every proxy's client takes its frames over a local link."""
        with self._put_lock:
            self.linked_only = linked_only
            self._update_put()

    def _update_put(self) -> None:
        self.zput = self.subscribed or not self.linked_only

    def next_seq(self) -> int:
        with self.seq_lock:
            self.seq += 1
            return self.seq

    # ------------------------------------------------------------------ anchoring

    def attach(self, bb: BlackBoard, iface: Interface) -> None:
        """Listen through ``iface`` (replacing the previous anchor atomically)."""
        old = self.anchor
        self.bbil_add_data_interface(iface)
        self.bbil_add_reader_interface(iface)
        self.bbil_add_writer_interface(iface)
        if old is not None:
            self.bbil_remove_data_interface(old)
            self.bbil_remove_reader_interface(old)
            self.bbil_remove_writer_interface(old)
        flags = BBIL_FLAG_DATA | BBIL_FLAG_READER | BBIL_FLAG_WRITER
        self.shared = mediator_of(iface)
        if old is None:
            self.last = _shared_block(iface)[0][HEADER_SIZE:]
            bb.register_listener(self, flags)
        else:
            bb.update_listener(self, flags)
        self.anchor = iface

    def detach(self, bb: BlackBoard) -> None:
        """Stop listening and publishing (the last proxy of the uid closed)."""
        bb.unregister_listener(self)
        self.anchor = None
        self.shared = None
        pub, self.data_pub = self.data_pub, None
        matching, self.matching = self.matching, None
        undeclare(matching, pub)

    # ------------------------------------------------------------------ listener callbacks

    def _heads(self, writer: object) -> tuple[object, bytes, bytes]:
        """The cached frame headers for ``writer`` (its serial is in the header)."""
        heads = self.heads
        if heads[0] is not writer:
            serial = writer.serial() if isinstance(writer, Interface) else None
            sb = serial.bytes if isinstance(serial, uuid.UUID) else ZERO_SERIAL.bytes
            size = self.cls.data_size()
            heads = self.heads = (
                writer,
                data_header(self.type_name, self.ident, self.hash, sb, size, False),
                data_header(self.type_name, self.ident, self.hash, sb, size, True),
            )
        return heads

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        # The hot path of every served write (SPEC §23 P7, P9), in the writer's thread: the
        # frame is the cached header and the block, concatenated under the lock (the only
        # copy); its values are compared with the last ones published; one put. The record
        # is the anchor's (cached by attach: every instance of the uid shares it).
        m = self.shared
        if m is None:
            return
        heads = self.heads
        writer = getattr(m, "writer", None)
        if heads[0] is not writer:
            heads = self._heads(writer)
        lock = m.lock
        lock.acquire()
        try:
            frame = heads[2] + m.data
        finally:
            lock.release()
        if frame.endswith(self.last):  # same size: the values are the same
            frame = heads[1] + frame[self.off :]
        else:
            self.last = frame[self.off + HEADER_SIZE :]
        for link in self.links:  # same-machine clients first: they are the fast ones
            link.send(self.route, frame)
        if self.zput:
            pub = self.data_pub
            if pub is None:
                return
            try:
                pub.put(frame, source_info=self.source)
            except zenoh.ZError as e:
                _log.debug("network: publishing %s failed: %s", iface.uid(), str(e))

    def _event(self, iface: Interface, kind: str, serial: uuid.UUID) -> None:
        doc = {"kind": kind, "serial": serial.hex, "seq": self.next_seq(), "state": _state(iface)}
        self.server.session.put(self.event_key, encode_json(doc), source_info=self.server.source)

    def bb_interface_reader_added(self, iface: Interface, serial: uuid.UUID) -> None:
        self._event(iface, "reader_added", serial)

    def bb_interface_reader_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        self._event(iface, "reader_removed", serial)

    def bb_interface_writer_added(self, iface: Interface, serial: uuid.UUID) -> None:
        self._event(iface, "writer_added", serial)

    def bb_interface_writer_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        self._event(iface, "writer_removed", serial)


class _Forward(BlackBoardInterfaceListener):
    """Takes the messages of a proxy writer and sends them to the remote writer's client."""

    def __init__(self, server: BlackBoardServer, proxy: _Proxy) -> None:
        super().__init__(f"net-forward {proxy.iface.uid()}")
        self.server = server
        self.proxy = proxy
        self.key = server.keys.client_msg(proxy.client)

    def bb_interface_message_received(self, iface: Interface, msg: Message) -> bool:
        frame = encode_message_of(iface, msg)
        self.server.session.put(
            self.key,
            frame,
            congestion_control=zenoh.CongestionControl.BLOCK,
            express=True,
            source_info=self.server.source,
        )
        return False  # delivered remotely: keep it out of the proxy's own queue


class _Observer(BlackBoardInterfaceObserver):
    """Publishes interface creation and destruction."""

    def __init__(self, server: BlackBoardServer) -> None:
        super().__init__()
        self.server = server
        self.bbio_add_observed_create("*", "*")
        self.bbio_add_observed_destroy("*", "*")

    def _publish(self, kind: str, type_name: str, ident: str) -> None:
        key = self.server.keys.iface("obs", type_name, ident)
        doc = {"kind": kind, "type": type_name, "id": ident}
        self.server.session.put(key, encode_json(doc), source_info=self.server.source)

    def bb_interface_created(self, type: str, id: str) -> None:
        self._publish("created", type, id)

    def bb_interface_destroyed(self, type: str, id: str) -> None:
        self._publish("destroyed", type, id)


class BlackBoardServer:
    """Serves ``blackboard`` to remote clients on ``session`` below ``keys``.

    Args:
        session: The hub's Zenoh session.
        keys: The instance's key expressions.
        blackboard: The blackboard to serve.
        congestion: Congestion control of data publications (``DROP``: a slow network never
            blocks a writer's thread; ``BLOCK``: no update is ever dropped).
        read_only: Refuse remote writers and drop remote messages (serve reading only).
        link: The hub's local link server: clients on this machine get their data frames
            over it instead of Zenoh (None: Zenoh only).
    """

    def __init__(
        self,
        session: zenoh.Session,
        keys: Keys,
        blackboard: BlackBoard,
        congestion: zenoh.CongestionControl = zenoh.CongestionControl.DROP,
        read_only: bool = False,
        link: LocalLinkServer | None = None,
    ) -> None:
        self.session = session
        self.link = link
        self._links: dict[tuple[str, str], LinkConnection] = {}
        self.zid = str(session.zid())
        self.read_only = read_only
        self.keys = keys
        self.bb = blackboard
        self.congestion = congestion
        self.express = False  # batch data when busy: same latency, ~10x cheaper puts
        self._lock = threading.RLock()
        self._exports: dict[str, _Export] = {}
        self._proxies: dict[uuid.UUID, _Proxy] = {}
        self._classes: dict[tuple[str, bytes], type[Interface]] = {}
        # Message frame layouts that passed the full check, by their bytes before the
        # message id (see _on_msg); emptied whenever a proxy closes.
        self._routes: dict[bytes, _MsgRoute] = {}
        self._decls: list[object] = []
        self._observer = _Observer(self)
        # Identity of the hub's own frames (events, observer events, forwarded messages).
        self._ident_pub: zenoh.Publisher | None = session.declare_publisher(keys.bb("hub"))
        self.source = zenoh.SourceInfo(self._ident_pub.id, 0)
        self.errors = 0
        self.forged = 0
        self.refused = 0

    # ================================================================== life cycle

    def start(self) -> None:
        """Declare the queryables and subscribers and observe the blackboard."""
        s, k = self.session, self.keys
        self.bb.register_observer(self._observer)
        self._decls = [
            s.declare_queryable(k.bb("list"), self._guard_query(self._on_list)),
            s.declare_queryable(k.bb("open"), self._guard_query(self._on_open)),
            s.declare_queryable(k.bb("close"), self._guard_query(self._on_close)),
            s.declare_subscriber(k.iface_all("write"), self._guard(self._on_write)),
            s.declare_subscriber(k.iface_all("msg"), self._on_msg),  # guards itself
            s.liveliness().declare_subscriber(k.client_all(), self._guard(self._on_client)),
            s.liveliness().declare_subscriber(k.writer_all(), self._guard(self._on_writer_token)),
        ]

    def stop(self) -> None:
        """Undeclare everything and close every proxy."""
        undeclare(*self._decls)
        self._decls = []
        self.bb.unregister_observer(self._observer)
        pub, self._ident_pub = self._ident_pub, None
        undeclare(pub)
        with self._lock:
            proxies = list(self._proxies.values())
            self._links.clear()
        for p in proxies:
            self._close_proxy(p)

    def stats(self) -> dict[str, int]:
        """Counts of exported uids and proxies, and of dropped inputs.

        ``errors``: malformed requests and frames; ``forged``: frames for a remote writer or
        reader that did not come from the Zenoh session owning it; ``refused``: messages
        dropped because the server is read-only.
        """
        with self._lock:
            return {
                "exports": len(self._exports),
                "proxies": len(self._proxies),
                "errors": self.errors,
                "forged": self.forged,
                "refused": self.refused,
            }

    # ================================================================== guards

    def _bad(self, what: str, e: BaseException) -> None:
        self.errors += 1
        _log.error("network: rejected %s: %s", what, str(e))

    def _drop_forged(self, what: str, sample: zenoh.Sample, owner: str) -> None:
        """Count a frame from someone who does not own its writer/reader (first one: WARN)."""
        self.forged += 1
        level = logging.WARNING if self.forged == 1 else logging.DEBUG
        _log.log(
            level,
            "network: dropped a %s on %s from Zenoh session %s (the owner is %s); "
            "%d dropped so far",
            what,
            sample.key_expr,
            source_of(sample) or "<unnamed>",
            owner,
            self.forged,
        )

    def _guard(self, fn: Any) -> Any:
        def cb(sample: zenoh.Sample) -> None:
            try:
                fn(sample)
            except NetworkError as e:
                self._bad(f"frame on {sample.key_expr}", e)
            except Exception:  # noqa: BLE001 - network callback boundary: logged and counted
                self.errors += 1
                _log.exception("network: handling a sample on %s failed", sample.key_expr)

        return cb

    def _guard_query(self, fn: Any) -> Any:
        def cb(query: zenoh.Query) -> None:
            try:
                try:
                    req = decode_json(query.payload.to_bytes() if query.payload else None)
                    reply = fn(req)
                except (FawkesError, ValueError, TypeError, KeyError) as e:
                    if isinstance(e, NetworkError):
                        self._bad(f"request on {query.key_expr}", e)
                    reply = error_reply(e)
                query.reply(query.key_expr, encode_json(reply))
            except Exception:  # noqa: BLE001 - network callback boundary: logged and counted
                self.errors += 1
                _log.exception("network: answering a query on %s failed", query.key_expr)
            finally:
                # Finalise the query now: a reference kept elsewhere (a traceback in a log
                # record) would otherwise keep the querier waiting until its timeout.
                q: Any = query
                q.drop()

        return cb

    # ================================================================== requests

    def _on_list(self, req: dict[str, object]) -> dict[str, object]:
        tp = req.get("type", "*")
        ip = req.get("id", "*")
        if not isinstance(tp, str) or not isinstance(ip, str):
            raise ValueError("list: type and id patterns must be strings")
        infos = [info_to_json(i) for i in self.bb.list(tp, ip)]
        reply: dict[str, object] = {"ok": True, "zid": self.zid, "interfaces": infos}
        want = req.get("link")
        if self.link is not None and isinstance(want, dict):
            client, zid = want.get("client"), want.get("zid")
            if (
                isinstance(client, str)
                and _CLIENT_RE.fullmatch(client)
                and isinstance(zid, str)
                and _ZID_RE.fullmatch(zid)
            ):
                offer = self.link.offer(self, client, zid, want.get("host"))
                if offer is not None:
                    reply["link"] = offer
        return reply

    # ================================================================== local links

    def link_attached(self, conn: LinkConnection) -> None:
        """A client's local link is up: its interfaces' data frames go over it from now on."""
        with self._lock:
            self._links[(conn.client, conn.zid)] = conn
            for export in self._exports.values():
                if any(p.client == conn.client and p.zid == conn.zid for p in export.proxies):
                    self._relink(export)

    def link_detached(self, conn: LinkConnection) -> None:
        """A client's local link is gone: stop sending to it."""
        with self._lock:
            if self._links.get((conn.client, conn.zid)) is conn:
                del self._links[(conn.client, conn.zid)]
            for export in self._exports.values():
                if conn in export.links:
                    self._relink(export)

    def _relink(self, export: _Export) -> None:
        """Recompute the links ``export`` sends to (caller holds the lock)."""
        links = self._links
        found: dict[int, LinkConnection] = {}
        unlinked = not export.proxies
        for p in export.proxies:
            c = links.get((p.client, p.zid))
            if c is not None:
                found[id(c)] = c
            else:
                unlinked = True
        export.links = tuple(found.values())
        export.set_linked_only(not unlinked)

    def _class_for(self, type_name: str, ident: str, hash_: bytes) -> type[Interface]:
        """The class to open ``type_name::ident`` with, checking the client's hash."""
        uid = f"{type_name}::{ident}"
        existing = self.bb.list(type_name, ident)
        known = self._classes.get((type_name, hash_))
        if existing:
            have = existing[0].hash
            if have != hash_:
                raise InterfaceVersionMismatchError(
                    f"interface {uid} exists with hash {have.hex().upper()}, the remote "
                    f"definition has hash {hash_.hex().upper()}",
                    uid=uid,
                )
            if known is not None:
                return known
            try:
                cls = self.bb.interface_types.get(type_name)
            except InterfaceNotFoundError:
                cls = None
            if cls is not None and cls.hash() == hash_:
                return cls
            opened = self.bb.open_multiple_for_reading(type_name, ident, owner="fawkes-net")
            try:
                return type(opened[0])
            finally:
                for i in opened:
                    self.bb.close(i)
        if known is not None:
            return known
        cls = self.bb.interface_types.get(type_name)
        if cls.hash() != hash_:
            raise InterfaceVersionMismatchError(
                f"{type_name} here has hash {cls.hash_printable()}, the remote definition "
                f"has hash {hash_.hex().upper()} (load the same definition on both sides)",
                uid=uid,
            )
        return cls

    def _on_open(self, req: dict[str, object]) -> dict[str, object]:
        client = req.get("client")
        type_name = req.get("type")
        ident = req.get("id")
        hash_hex = req.get("hash")
        owner = req.get("owner")
        writer = req.get("writer")
        zid = req.get("zid")
        if not isinstance(client, str) or not _CLIENT_RE.fullmatch(client):
            raise ValueError(f"open: bad client id {client!r}")
        if not isinstance(zid, str) or not _ZID_RE.fullmatch(zid):
            raise ValueError(f"open: bad Zenoh session id {zid!r}")
        if not isinstance(type_name, str) or not isinstance(ident, str):
            raise ValueError("open: type and id must be strings")
        check_names(type_name, ident)
        if not isinstance(hash_hex, str) or not _HASH_RE.fullmatch(hash_hex):
            raise ValueError(f"open: bad hash {hash_hex!r}")
        if not isinstance(owner, str) or len(owner) > 256 or not isinstance(writer, bool):
            raise ValueError("open: owner must be a string and writer a bool")
        if writer and self.read_only:
            raise AccessDeniedError(
                f"cannot open {type_name}::{ident} for writing: this network endpoint of "
                f"{self.keys.instance!r} is read-only (/fawkes/network/read_only)",
                what="open for writing",
            )
        data = req.get("data")
        block = base64.b64decode(data, validate=True) if isinstance(data, str) else None
        with self._lock:
            cls = self._class_for(type_name, ident, bytes.fromhex(hash_hex))
            if block is not None and len(block) != cls.data_size():
                raise ValueError(
                    f"open: data of {len(block)} bytes for {cls.type_name()} "
                    f"({cls.data_size()} bytes)"
                )
            iface = self._open_instance(cls, ident, owner, writer, client)
            self._classes[(type_name, cls.hash())] = cls
            uid = iface.uid()
            export = self._exports.get(uid)
            if export is None:
                export = _Export(self, cls, ident)
                self._exports[uid] = export
            proxy = _Proxy(iface, client, zid, export)
            export.proxies.append(proxy)
            self._proxies[iface.serial()] = proxy
            if self._links:
                self._relink(export)
            if export.anchor is None:
                export.attach(self.bb, iface)
            if writer:
                fwd = _Forward(self, proxy)
                fwd.bbil_add_message_interface(iface)
                self.bb.register_listener(fwd, BBIL_FLAG_MESSAGES)
                proxy.forward = fwd
                if block is not None:
                    iface.from_bytes(block)
                    iface.write()
            return {
                "ok": True,
                "zid": self.zid,
                "serial": iface.serial().hex,
                "mem_serial": iface.mem_serial(),
                "data": base64.b64encode(iface.to_bytes()).decode("ascii"),
                "seq": export.next_seq(),
                "state": _state(iface),
            }

    def _open_instance(
        self, cls: type[Interface], ident: str, owner: str, writer: bool, client: str
    ) -> Interface:
        if not writer:
            return self.bb.open_for_reading(cls, ident, owner)
        try:
            return self.bb.open_for_writing(cls, ident, owner)
        except WriterActiveError:
            uid = f"{cls.type_name()}::{ident}"
            stale = [
                p
                for p in self._proxies.values()
                if p.client == client and p.iface.is_writer() and p.iface.uid() == uid
            ]
            if not stale:
                raise
            # The same client lost its link and comes back before its old writer was closed.
            for p in stale:
                self._close_proxy(p)
            return self.bb.open_for_writing(cls, ident, owner)

    def _on_close(self, req: dict[str, object]) -> dict[str, object]:
        # Only the session that opened an instance closes it: the request names that
        # session's Zenoh id, which only the hub learns (client ids are visible to all).
        client = req.get("client")
        serial = req.get("serial")
        zid = req.get("zid")
        if not isinstance(zid, str):
            raise ValueError("close: the Zenoh session id is missing")
        if isinstance(client, str) and req.get("all") is True:
            return {"ok": True, "closed": self._close_client(client, zid=zid)}
        if not isinstance(client, str) or not isinstance(serial, str):
            raise ValueError("close: client and serial must be strings")
        key = uuid.UUID(hex=serial)
        with self._lock:
            proxy = self._proxies.get(key)
            if proxy is None or proxy.client != client or proxy.zid != zid:
                return {"ok": True, "closed": False}
            self._close_proxy(proxy)
        return {"ok": True, "closed": True}

    def _close_proxy(self, proxy: _Proxy) -> None:
        with self._lock:
            if self._proxies.pop(proxy.iface.serial(), None) is None:
                return
            self._routes = {}  # none of them may lead to a closed proxy
            export = proxy.export
            export.proxies = [p for p in export.proxies if p is not proxy]
            if export.links:
                self._relink(export)
            if proxy.forward is not None:
                self.bb.unregister_listener(proxy.forward)
                proxy.forward = None
            if export.anchor is proxy.iface and export.proxies:
                export.attach(self.bb, export.proxies[0].iface)
            try:
                self.bb.close(proxy.iface)
            except FawkesError:
                _log.exception("network: closing %s failed", proxy.iface.uid())
            if not export.proxies:
                export.detach(self.bb)
                self._exports.pop(proxy.iface.uid(), None)

    def _close_client(
        self,
        client: str,
        uid: str | None = None,
        writer_only: bool = False,
        zid: str | None = None,
    ) -> int:
        with self._lock:
            victims = [
                p
                for p in self._proxies.values()
                if p.client == client
                and (zid is None or p.zid == zid)
                and (uid is None or p.iface.uid() == uid)
                and (not writer_only or p.iface.is_writer())
            ]
            for p in victims:
                self._close_proxy(p)
        return len(victims)

    # ================================================================== samples

    def _on_client(self, sample: zenoh.Sample) -> None:
        if sample.kind != zenoh.SampleKind.DELETE:
            return
        client = str(sample.key_expr).rsplit("/", 1)[-1]
        n = self._close_client(client)
        if n:
            _log.info("network: client %s left; closed its %d instance(s)", client, n)

    def _on_writer_token(self, sample: zenoh.Sample) -> None:
        if sample.kind != zenoh.SampleKind.DELETE:
            return
        parts = str(sample.key_expr).split("/")
        type_name, ident = self.keys.parse_iface("/".join(parts[:-1]), "writer")
        self._close_client(parts[-1], f"{type_name}::{ident}", writer_only=True)

    @staticmethod
    def _from_owner(sample: zenoh.Sample, proxy: _Proxy) -> bool:
        """True if ``sample`` names the Zenoh session that opened ``proxy`` as its source."""
        info = sample.source_info
        if info is None:
            return False
        zid = info.source_id.zid
        if zid != proxy.zid_id:
            if str(zid) != proxy.zid:
                return False
            proxy.zid_id = zid
        return True

    def _on_write(self, sample: zenoh.Sample) -> None:
        frame = decode_data(sample.payload.to_bytes())
        proxy = self._proxies.get(frame.serial)
        if proxy is None or not proxy.iface.is_writer():
            raise NetworkError(f"data frame for unknown remote writer {frame.serial}")
        if not self._from_owner(sample, proxy):
            self._drop_forged("data frame", sample, proxy.zid)
            return
        iface = proxy.iface
        if frame.type_name != iface.type_name() or frame.id != iface.id():
            raise NetworkError(
                f"data frame names {frame.type_name}::{frame.id}, the writer is {iface.uid()}"
            )
        if frame.hash != iface.hash():
            raise NetworkError(f"data frame for {iface.uid()} has a wrong hash")
        if len(frame.block) != iface.data_size():
            raise NetworkError(
                f"data frame for {iface.uid()} has {len(frame.block)} bytes, "
                f"expected {iface.data_size()}"
            )
        with proxy.lock:
            if iface.is_valid():
                iface.from_bytes(frame.block)
                iface.write()

    def _on_msg(self, sample: zenoh.Sample) -> None:
        """A remote reader's message frame: enqueue it through its proxy reader.

        The hot path of remote messages (SPEC §23 P8), Zenoh's callback itself (with the
        error handling of :meth:`_guard`): a frame whose layout passed the full check before
        (a :class:`_MsgRoute`: the same bytes but for the message id and the block) skips
        decoding, and its message is a clone of the route's prototype; the owner check (the
        sample's source is the session that opened the proxy reader) and the enqueueing are
        the same either way.
        """
        try:
            buf = sample.payload.to_bytes()
            route = self._routes.get(buf[:_MSG_ID_AT])
            if route is None or self.read_only:
                self._on_msg_frame(sample, buf)
                return
            proxy, _, tail, size, total, _, _, proto = route
            if len(buf) != total or not buf.startswith(tail, _MSG_NAMES_AT):
                self._on_msg_frame(sample, buf)
                return
            info = sample.source_info
            # `==`: Zenoh's id compares equal cheaper than unequal (the string check learns it)
            if (info is None or not info.source_id.zid == proxy.zid_id) and not (
                self._from_owner(sample, proxy)
            ):
                self._drop_forged("message frame", sample, proxy.zid)
                return
            msg = proto.clone()
            msg.from_bytes(memoryview(buf)[total - size :])
            msgid = _MSG_ID.unpack_from(buf, _MSG_ID_AT)[0]
            iface = proxy.iface
            with proxy.lock:  # _deliver and forward_message, inlined
                if not iface.is_valid():
                    return
                proxy.binding.msgid = msgid - 1  # the writer sees the id the sender saw
                try:
                    iface.msgq_enqueue(msg)
                except FawkesError as e:
                    _log.warning(
                        "network: remote message %s not delivered: %s",
                        type(msg).__name__,
                        str(e),
                    )
        except NetworkError as e:
            self._bad(f"frame on {sample.key_expr}", e)
        except Exception:  # noqa: BLE001 - network callback boundary: logged and counted
            self.errors += 1
            _log.exception("network: handling a sample on %s failed", sample.key_expr)

    def _on_msg_frame(self, sample: zenoh.Sample, buf: bytes) -> None:
        """``_on_msg`` with the full decode and checks; learns the frame's route."""
        frame = decode_message(buf)
        proxy = self._proxies.get(frame.target)
        if proxy is None or proxy.iface.is_writer():
            raise NetworkError(f"message frame through unknown remote reader {frame.target}")
        if not self._from_owner(sample, proxy):
            self._drop_forged("message frame", sample, proxy.zid)
            return
        iface = proxy.iface
        if self.read_only:
            self.refused += 1
            _log.debug("network: read-only: dropped %s for %s", frame.message_type, iface.uid())
            return
        if frame.type_name != iface.type_name() or frame.id != iface.id():
            raise NetworkError(
                f"message frame names {frame.type_name}::{frame.id}, the reader is {iface.uid()}"
            )
        msg = message_from_frame(type(iface), iface.uid(), frame)
        size = len(frame.block)
        # No lock: a route learnt just as its proxy closes leads to an invalid proxy, whose
        # messages _deliver drops (as it does here).
        routes = self._routes
        if len(routes) >= _ROUTES_MAX:
            routes = self._routes = {}
        mcls = type(msg)
        proto = mcls()
        mark_relayed(proto, msg.hops(), msg.sender_thread_name())
        routes[buf[:_MSG_ID_AT]] = _MsgRoute(
            proxy,
            mcls,
            buf[_MSG_NAMES_AT : len(buf) - size],
            size,
            len(buf),
            msg.hops(),
            msg.sender_thread_name(),
            proto,
        )
        self._deliver(proxy, msg, frame.msgid)

    def _deliver(self, proxy: _Proxy, msg: Message, msgid: int) -> None:
        """Enqueue ``msg`` through the proxy reader with the remote sender's message id."""
        iface = proxy.iface
        with proxy.lock:
            if not iface.is_valid():
                return
            try:
                forward_message(iface, msg, msgid)
            except FawkesError as e:
                _log.warning(
                    "network: remote message %s not delivered: %s", type(msg).__name__, str(e)
                )
