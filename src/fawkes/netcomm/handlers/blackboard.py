"""``BlackBoardNetworkHandler``: the blackboard over the network (component 2).

What a C++ ``RemoteBlackBoard`` (or a :class:`~fawkes.netcomm.FawkesRemoteBlackBoard`) needs,
as recorded from Fawkes 1.3 (PROTOCOL-NOTES §7):

- ``LIST_ALL`` / ``LIST`` (glob patterns) → ``INTERFACE_LIST``.
- ``OPEN_FOR_READING`` / ``OPEN_FOR_WRITING`` → ``OPEN_SUCCESS`` (the instance serial, writer
  and reader counts including the new instance, the current data) or ``OPEN_FAILURE`` with
  ``UNKNOWN_TYPE``, ``HASH_MISMATCH``, ``WRITER_EXISTS`` or ``UNKNOWN_ERR``. Each remote
  instance is a real instance on the local blackboard, owned by ``remote@host:port``.
- ``DATA_CHANGED`` / ``DATA_REFRESHED`` from a remote writer → ``write()``; every write then
  sends ``DATA_REFRESHED`` (and ``DATA_CHANGED`` if values changed) to the connection of every
  instance of the interface, the writer's own included, each with that instance's serial.
- ``INTERFACE_MESSAGE`` from a remote reader → enqueued through its instance (message id and
  hops kept); a message for a remote writer is forwarded to its connection with the serial
  rewritten to the writer's instance (and kept out of the local queue).
- ``READER_ADDED``/``_REMOVED`` and ``WRITER_ADDED``/``_REMOVED`` to the connections holding
  other instances; ``INTERFACE_CREATED``/``_DESTROYED`` broadcast to every client.
- ``CLOSE``; a disconnect closes every instance of that client.

**Dialects:** each client speaks the blackboard dialect of the endpoint it connected to
(:meth:`FawkesNetworkServer.client_dialect`). To a release 1.3.0 client (PROTOCOL-NOTES §8)
instance serials are ``u32`` numbers the handler assigns (one per instance, from 1, stable
while the instance lives; event serials of instances it does not hold get numbers too), every
write goes out as one ``DATA_CHANGED`` (1.3.0 has no ``DATA_REFRESHED``), messages carry no
source (a 1.3 reader's messages get its instance serial as source) and the ids from
``DATA_CHANGED`` on are one lower.

**Fixed upstream behaviour:** Fawkes 1.3 opens the interface *before* comparing hashes and
never closes it on a mismatch (the leaked instance outlives the client, and a leaked writer
blocks the uid for good); fawkes-py compares first and opens nothing. Unknown serials, data of
the wrong size and unknown message types are ignored with a log message, as in C++.
"""

from __future__ import annotations

import logging
import struct
import threading
import uuid
from typing import TYPE_CHECKING, Any

from fawkes.blackboard.interface_listener import BBIL_FLAG_ALL, BlackBoardInterfaceListener
from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
from fawkes.errors import (
    FawkesError,
    InterfaceNotFoundError,
    InterfaceVersionMismatchError,
    NoWritingInstanceError,
    UnknownTypeError,
    WriterActiveError,
)
from fawkes.interface.binding import forward_message, mark_relayed, mediator_of
from fawkes.netcomm.bb_messages import (
    DataMessage,
    EventSerialMessage,
    InterfaceEventMessage,
    InterfaceInfoEntry,
    InterfaceListMessage,
    InterfaceMessageMessage,
    ListRequestMessage,
    OpenFailureMessage,
    OpenMessage,
    OpenSuccessMessage,
    SerialMessage,
    data_frame_prefix,
    serial_size,
)
from fawkes.netcomm.dialect import (
    Dialect,
    bb_msgid_from_wire,
    bb_msgid_to_wire,
    serial_from_u32,
)
from fawkes.netcomm.frame import Frame
from fawkes.netcomm.handler import FawkesNetworkHandler
from fawkes.netcomm.ids import BBError, BBMsg, ComponentId

if TYPE_CHECKING:
    from fawkes.blackboard.blackboard import BlackBoard
    from fawkes.blackboard.interface_info import InterfaceInfo
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message
    from fawkes.netcomm.server import FawkesNetworkServer

__all__ = ["DEFAULT_MAX_INTERFACES_PER_CLIENT", "BlackBoardNetworkHandler"]

#: How many instances one client may hold open at a time (``OPEN_FAILURE`` beyond).
DEFAULT_MAX_INTERFACES_PER_CLIENT = 1000

_log = logging.getLogger("fawkes.netcomm")
_CID = ComponentId.BLACKBOARD
_MASTER = Dialect.MASTER
_DATA_CHANGED = int(BBMsg.DATA_CHANGED)
_DATA_REFRESHED = int(BBMsg.DATA_REFRESHED)
_U32 = struct.Struct(">I")  # the data size field of a data frame
_KIND_CHANGED = int(_CID) << 16 | _DATA_CHANGED
_KIND_REFRESHED = int(_CID) << 16 | _DATA_REFRESHED
# A data frame's header and payload head in one read: kind, payload size, serial, data size.
_DATA_HEAD = struct.Struct(">II16sI").unpack_from
_DATA_HEAD_SIZE = 28


#: Numbers for instances a 1.3 client only hears of (event serials) kept at most.
_MAX_FOREIGN_NUMBERS = 65536


class _SerialNumbers:
    """The ``u32`` serials 1.3 clients see for this blackboard's UUID instance serials.

    One number per instance, counted from 1 and never reused, the same for every 1.3
    client. Served instances keep theirs while open; numbers of other instances (seen only in
    reader/writer events) are kept for the newest :data:`_MAX_FOREIGN_NUMBERS`.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._by_uuid: dict[uuid.UUID, int] = {}
        self._pinned: set[uuid.UUID] = set()
        self._next = 1

    def wire(self, serial: uuid.UUID, pin: bool = False) -> uuid.UUID:
        """The UUID standing for ``serial``'s number (:func:`serial_from_u32`)."""
        with self._lock:
            n = self._by_uuid.get(serial)
            if n is None:
                n = self._next
                self._next = self._next + 1 if self._next < 0xFFFFFFFF else 1
                self._by_uuid[serial] = n
                if len(self._by_uuid) > _MAX_FOREIGN_NUMBERS + len(self._pinned):
                    self._forget_oldest()
            if pin:
                self._pinned.add(serial)
            return serial_from_u32(n)

    def _forget_oldest(self) -> None:
        for old in list(self._by_uuid):
            if old not in self._pinned:
                del self._by_uuid[old]
                return

    def release(self, serial: uuid.UUID) -> None:
        """``serial``'s instance closed: its number is not needed any more."""
        with self._lock:
            self._pinned.discard(serial)
            self._by_uuid.pop(serial, None)


class _Served:
    """One instance opened for a client, with its listener."""

    __slots__ = (
        "announced",
        "changed_prefix",
        "client",
        "dialect",
        "iface",
        "key",
        "listener",
        "lock",
        "refreshed_prefix",
        "serial",
        "shared",
        "size",
        "wire_serial",
        "writer",
    )

    def __init__(
        self, client: int, iface: Interface, dialect: Dialect, wire_serial: uuid.UUID
    ) -> None:
        self.client = client
        self.iface = iface
        self.dialect = dialect
        self.serial = iface.serial()
        # What the client calls the instance: its UUID, or for 1.3 the number's UUID.
        self.wire_serial = wire_serial
        self.key = wire_serial.bytes
        self.lock = threading.Lock()
        self.announced = False
        self.listener: _ServedListener | None = None
        self.writer = iface.is_writer()
        self.size = size = iface.data_size()
        if dialect is Dialect.MASTER:
            self.refreshed_prefix: bytes | None = data_frame_prefix(
                BBMsg.DATA_REFRESHED, wire_serial, size
            )
            self.changed_prefix: bytes | None = data_frame_prefix(
                BBMsg.DATA_CHANGED, wire_serial, size
            )
        else:  # 1.3: one DATA_CHANGED per write, changed or not
            self.refreshed_prefix = data_frame_prefix(
                BBMsg.DATA_CHANGED, wire_serial, size, dialect
            )
            self.changed_prefix = None
        # The blackboard's shared block of the uid (the InterfaceMediator's ``data`` and
        # ``lock``): data frames carry a snapshot of it, taken once per frame.
        self.shared: Any = mediator_of(iface)


class _ServedListener(BlackBoardInterfaceListener):
    """Sends the events of one served instance to its client."""

    def __init__(
        self,
        server: FawkesNetworkServer,
        served: _Served,
        numbers: _SerialNumbers,
        handler: BlackBoardNetworkHandler,
    ) -> None:
        super().__init__(f"NetIL/{served.iface.uid()}")
        self._server = server
        self._served = served
        self._numbers = numbers
        self._handler = handler
        self._snap: bytes | None = None  # the held DATA_REFRESHED's block (see data_refreshed)
        self._send_frame = server.sender(served.client)  # this client's Connection.send
        iface = served.iface
        self.bbil_add_data_interface(iface)
        self.bbil_add_reader_interface(iface)
        self.bbil_add_writer_interface(iface)
        if iface.is_writer():
            self.bbil_add_message_interface(iface)

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        """Send ``DATA_REFRESHED`` with a snapshot of the shared block (every write).

        While the handler writes a remote writer's data (``handle_frames``), the frame is held
        instead: ``DATA_CHANGED`` for the same write, if it follows, goes out with it in one
        send, and the handler sends what is still held once the write is done.
        """
        served = self._served
        prefix = served.refreshed_prefix
        if prefix is None or not (served.announced or self._announced()):
            return
        shared = served.shared
        handler = self._handler
        if shared is handler.writing:
            with shared.lock:
                self._snap = bytes(shared.data)
            handler.held.append(self)
            return
        with shared.lock:  # the snapshot: header and block in one copy
            frame = prefix + shared.data
        self._send_frame(frame)

    def bb_interface_data_changed(self, iface: Interface) -> None:
        """Send ``DATA_CHANGED`` with a snapshot of the shared block (every change)."""
        served = self._served
        prefix = served.changed_prefix
        if prefix is None or not (served.announced or self._announced()):
            return
        snap = self._snap
        if snap is not None:  # this write's DATA_REFRESHED is held: both in one send
            self._snap = None
            self._send_frame(b"".join((served.refreshed_prefix or b"", snap, prefix, snap)), 2)
            return
        shared = served.shared
        with shared.lock:
            frame = prefix + shared.data
        self._send_frame(frame)

    def release(self) -> None:
        """Send the ``DATA_REFRESHED`` still held (the write changed nothing)."""
        snap = self._snap
        if snap is not None:
            self._snap = None
            self._send_frame((self._served.refreshed_prefix or b"") + snap)

    def _announced(self) -> bool:
        """Whether ``OPEN_SUCCESS`` went out; if it is on its way, wait for it (it goes first).

        False: the data goes out with ``OPEN_SUCCESS``.
        """
        served = self._served
        with served.lock:
            return served.announced

    def bb_interface_message_received(self, iface: Interface, msg: Message) -> bool:
        """Forward the message to the remote writer; keep it out of the local queue."""
        served = self._served
        source = msg.source_id() or msg.sender_id() or uuid.UUID(int=0)
        payload = InterfaceMessageMessage(
            served.wire_serial, source, msg.type_name(), msg.id(), msg.hops(), msg.to_bytes()
        ).encode(served.dialect)
        self._server.send(
            served.client,
            _CID,
            bb_msgid_to_wire(BBMsg.INTERFACE_MESSAGE, served.dialect),
            payload,
        )
        return False

    def _event(self, msgid: int, serial: uuid.UUID) -> None:
        served = self._served
        if served.announced:
            d = served.dialect
            other = serial if d is Dialect.MASTER else self._numbers.wire(serial)
            payload = EventSerialMessage(served.wire_serial, other).encode(d)
            self._server.send(served.client, _CID, bb_msgid_to_wire(msgid, d), payload)

    def bb_interface_reader_added(self, iface: Interface, serial: uuid.UUID) -> None:
        """Send ``READER_ADDED``."""
        self._event(BBMsg.READER_ADDED, serial)

    def bb_interface_reader_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        """Send ``READER_REMOVED``."""
        self._event(BBMsg.READER_REMOVED, serial)

    def bb_interface_writer_added(self, iface: Interface, serial: uuid.UUID) -> None:
        """Send ``WRITER_ADDED``."""
        self._event(BBMsg.WRITER_ADDED, serial)

    def bb_interface_writer_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        """Send ``WRITER_REMOVED``."""
        self._event(BBMsg.WRITER_REMOVED, serial)


class _Observer(BlackBoardInterfaceObserver):
    """Broadcasts interface creation and destruction to every client."""

    def __init__(self, server: FawkesNetworkServer) -> None:
        super().__init__()
        self._server = server
        self.bbio_add_observed_create("*", "*")
        self.bbio_add_observed_destroy("*", "*")

    def _broadcast(self, msgid: int, type_name: str, ident: str) -> None:
        try:
            payload = InterfaceEventMessage(type_name, ident).encode()
        except ValueError:
            return
        for d in Dialect:
            self._server.broadcast(_CID, bb_msgid_to_wire(msgid, d), payload, dialect=d)

    def bb_interface_created(self, type: str, id: str) -> None:
        """Broadcast ``INTERFACE_CREATED``."""
        self._broadcast(BBMsg.INTERFACE_CREATED, type, id)

    def bb_interface_destroyed(self, type: str, id: str) -> None:
        """Broadcast ``INTERFACE_DESTROYED``."""
        self._broadcast(BBMsg.INTERFACE_DESTROYED, type, id)


def info_entry(info: InterfaceInfo) -> InterfaceInfoEntry:
    """The ``INTERFACE_LIST`` element of an :class:`~fawkes.blackboard.InterfaceInfo`."""
    return InterfaceInfoEntry(
        info.type,
        info.id,
        info.hash,
        info.mem_serial,
        info.has_writer,
        info.num_readers,
        info.timestamp.sec,
        info.timestamp.usec,
    )


class BlackBoardNetworkHandler(FawkesNetworkHandler):
    """Serves a blackboard to network clients (C++ ``BlackBoardNetworkHandler``).

    Args:
        blackboard: The blackboard (usually the ``fawkesnet`` thread's view of it).
        server: The server to send through.
        max_interfaces_per_client: Instances one client may hold open at a time; one more
            open request is answered with ``OPEN_FAILURE`` (``UNKNOWN_ERR``, the protocol's
            generic error) and opens nothing.

    Raises:
        ValueError: If ``max_interfaces_per_client`` is not positive.
    """

    component_id = _CID
    #: A remote writer's stream (newer dialect): taken straight from the received bytes.
    fast_msgids = frozenset((_DATA_CHANGED, _DATA_REFRESHED))

    def __init__(
        self,
        blackboard: BlackBoard,
        server: FawkesNetworkServer,
        *,
        max_interfaces_per_client: int = DEFAULT_MAX_INTERFACES_PER_CLIENT,
    ) -> None:
        if max_interfaces_per_client < 1:
            raise ValueError(
                f"max_interfaces_per_client must be at least 1, got {max_interfaces_per_client}"
            )
        self._bb = blackboard
        self._server = server
        self._max_per_client = max_interfaces_per_client
        self._lock = threading.Lock()
        self._served: dict[bytes, _Served] = {}
        # The same instances by client: a disconnect closes them in one pass.
        self._by_client: dict[int, dict[bytes, _Served]] = {}
        self._cap_logged: set[int] = set()
        self._numbers = _SerialNumbers()
        # While handle_frames writes a remote writer's data (network thread): the shared block
        # written, and the listeners holding that write's DATA_REFRESHED (sent after it).
        self.writing: Any = None
        self.held: list[_ServedListener] = []
        self._observer = _Observer(server)
        blackboard.register_observer(self._observer)

    def served_instances(self) -> list[Interface]:
        """The instances currently open for clients."""
        with self._lock:
            return [s.iface for s in self._served.values()]

    # ------------------------------------------------------------------ frames

    def handle_frame(self, client_id: int, frame: Frame) -> None:
        """Serve one blackboard request (in the dialect of the client's endpoint)."""
        d = self._server.client_dialect(client_id)
        m = frame.msgid if d is _MASTER else bb_msgid_from_wire(frame.msgid, d)
        if m == _DATA_CHANGED or m == _DATA_REFRESHED:  # the stream of a remote writer
            self._data(client_id, frame.payload, d)
        elif m == BBMsg.LIST_ALL:
            self._send_list(client_id, self._bb.list_all())
        elif m == BBMsg.LIST:
            req = ListRequestMessage.decode(frame.payload)
            self._send_list(client_id, self._bb.list(req.type_pattern, req.id_pattern))
        elif m in (BBMsg.OPEN_FOR_READING, BBMsg.OPEN_FOR_WRITING):
            req_open = OpenMessage.decode(frame.payload)
            self._open(client_id, req_open, m == BBMsg.OPEN_FOR_WRITING, d)
        elif m == BBMsg.CLOSE:
            self._close(client_id, SerialMessage.decode(frame.payload, d).serial.bytes)
        elif m == BBMsg.INTERFACE_MESSAGE:
            self._message(client_id, InterfaceMessageMessage.decode(frame.payload, d))
        else:
            _log.debug(
                "blackboard handler: ignoring message %d from client %d", frame.msgid, client_id
            )

    def handle_frames(
        self, client_id: int, chunk: bytes, pos: int, end: int, limit: int
    ) -> tuple[int, int]:
        """A remote writer's data frames, straight from the received bytes: ``write()`` each.

        Only the common case — data frames of the newer dialect for a writing instance the
        client holds, of the right size —; the first other frame goes to
        :meth:`handle_frame`, which ignores or reports it.
        """
        n = 0
        served_by_key = self._served
        while end - pos >= _DATA_HEAD_SIZE:
            kind, size, key, data_size = _DATA_HEAD(chunk, pos)
            if kind != _KIND_CHANGED and kind != _KIND_REFRESHED:
                break
            stop = pos + 8 + size
            if stop > end or size > limit or data_size != size - 20:
                break
            served = served_by_key.get(key)
            if (
                served is None
                or served.client != client_id
                or served.dialect is not _MASTER
                or not served.writer
                or served.size != data_size
            ):
                break
            iface = served.iface
            iface.from_bytes(chunk[pos + _DATA_HEAD_SIZE : stop])
            self.writing = served.shared
            try:
                iface.write()
            except FawkesError as e:  # the instance closed meanwhile: as C++, logged
                _log.warning("client %d: writing %s failed: %s", client_id, iface.uid(), e)
            finally:
                self.writing = None
                held = self.held
                if held:
                    self.held = []
                    for listener in held:
                        listener.release()
            pos = stop
            n += 1
        return pos, n

    def _send(self, client_id: int, msgid: int, payload: bytes) -> None:
        wire = bb_msgid_to_wire(msgid, self._server.client_dialect(client_id))
        self._server.send(client_id, _CID, wire, payload)

    def _send_list(self, client_id: int, infos: list[InterfaceInfo]) -> None:
        payload = InterfaceListMessage(tuple(info_entry(i) for i in infos)).encode()
        self._send(client_id, BBMsg.INTERFACE_LIST, payload)

    def _fail(self, client_id: int, code: BBError) -> None:
        self._send(client_id, BBMsg.OPEN_FAILURE, OpenFailureMessage(code).encode())

    def _open(self, client_id: int, req: OpenMessage, writer: bool, dialect: Dialect) -> None:
        uid = f"{req.type}::{req.id}"
        if len(self._by_client.get(client_id, ())) >= self._max_per_client:
            if client_id not in self._cap_logged:  # once per client: an attack is not news
                self._cap_logged.add(client_id)
                _log.warning(
                    "client %d (%s) holds %d instances, the limit "
                    "(/fawkes/fawkesnet/max_interfaces_per_client): further opens fail",
                    client_id,
                    self._server.client_address(client_id),
                    self._max_per_client,
                )
            self._fail(client_id, BBError.UNKNOWN_ERR)
            return
        cls = self._bb.interface_types.resolve(req.type) if req.type.isalnum() else None
        if cls is None:
            _log.warning("remote open of %s failed: interface type unknown", uid)
            self._fail(client_id, BBError.UNKNOWN_TYPE)
            return
        if cls.hash() != req.hash:
            _log.warning(
                "remote open of %s failed: hash mismatch (remote %s, local %s)",
                uid,
                req.hash.hex().upper(),
                cls.hash_printable(),
            )
            self._fail(client_id, BBError.HASH_MISMATCH)
            return
        owner = f"remote@{self._server.client_address(client_id) or client_id}"
        try:
            if writer:
                iface = self._bb.open_for_writing(cls, req.id, owner)
            else:
                iface = self._bb.open_for_reading(cls, req.id, owner)
        except WriterActiveError:
            _log.warning("remote open of %s for writing failed: it has a writer", uid)
            self._fail(client_id, BBError.WRITER_EXISTS)
            return
        except InterfaceVersionMismatchError:
            _log.warning("remote open of %s failed: it exists with another hash", uid)
            self._fail(client_id, BBError.HASH_MISMATCH)
            return
        except InterfaceNotFoundError:
            self._fail(client_id, BBError.UNKNOWN_TYPE)
            return
        except (ValueError, FawkesError) as e:
            _log.warning("remote open of %s failed: %s", uid, e)
            self._fail(client_id, BBError.UNKNOWN_ERR)
            return
        serial = iface.serial()
        wire = serial if dialect is Dialect.MASTER else self._numbers.wire(serial, pin=True)
        served = _Served(client_id, iface, dialect, wire)
        listener = _ServedListener(self._server, served, self._numbers, self)
        served.listener = listener
        self._bb.register_listener(listener, BBIL_FLAG_ALL)
        with self._lock:
            self._served[served.key] = served
            self._by_client.setdefault(client_id, {})[served.key] = served
        with served.lock:
            if not writer:
                iface.read()
            payload = OpenSuccessMessage(
                served.wire_serial, iface.has_writer(), iface.num_readers(), iface.to_bytes()
            ).encode(dialect)
            self._send(client_id, BBMsg.OPEN_SUCCESS, payload)
            served.announced = True
        if not self._server.client_address(client_id):
            self._close(client_id, served.key)  # the client left meanwhile

    def _own(self, client_id: int, key: bytes, what: str) -> _Served | None:
        served = self._served.get(key)
        if served is None or served.client != client_id:
            _log.debug(
                "blackboard handler: %s from client %d for unknown serial %s ignored",
                what,
                client_id,
                key.hex(),
            )
            return None
        return served

    def _close(self, client_id: int, key: bytes) -> None:
        served = self._own(client_id, key, "CLOSE")
        if served is None:
            return
        with self._lock:
            self._served.pop(key, None)
            mine = self._by_client.get(client_id)
            if mine is not None:
                mine.pop(key, None)
        self._release(served)

    def _release(self, served: _Served) -> None:
        if served.listener is not None:
            self._bb.unregister_listener(served.listener)
        try:
            self._bb.close(served.iface)
        except Exception:  # noqa: BLE001 - cleanup for a client: logged, the rest still closes
            _log.exception("closing %s for a remote client failed", served.iface.uid())
        if served.dialect is not Dialect.MASTER:
            self._numbers.release(served.serial)

    def _data(self, client_id: int, payload: bytes, dialect: Dialect = Dialect.MASTER) -> None:
        # The hot path of a remote writer: decoded in place (DataMessage's layout).
        if dialect is Dialect.MASTER:
            hs = 20
            if len(payload) < hs or _U32.unpack_from(payload, 16)[0] != len(payload) - hs:
                DataMessage.decode(payload, dialect)  # raises the ValueError naming the problem
            key = payload[:16]
        else:
            hs = serial_size(dialect) + 4
            if len(payload) < hs or int.from_bytes(payload[hs - 4 : hs]) != len(payload) - hs:
                DataMessage.decode(payload, dialect)
            key = serial_from_u32(int.from_bytes(payload[:4])).bytes
        served = self._served.get(key)
        if served is None or served.client != client_id:
            self._own(client_id, key, "interface data")  # logs why it is ignored
            return
        iface = served.iface
        if not served.writer:
            _log.warning("client %d sent data for the reading instance %s", client_id, iface.uid())
            return
        if len(payload) - hs != served.size:
            _log.warning(
                "client %d sent %d data bytes for %s, which has %d; ignored",
                client_id,
                len(payload) - hs,
                iface.uid(),
                served.size,
            )
            return
        iface.from_bytes(payload[hs:])
        iface.write()

    def _message(self, client_id: int, mm: InterfaceMessageMessage) -> None:
        served = self._own(client_id, mm.serial.bytes, "interface message")
        if served is None:
            return
        iface: Any = served.iface
        if iface.is_writer():
            _log.warning(
                "client %d sent a message to the writing instance %s", client_id, iface.uid()
            )
            return
        try:
            msg = type(iface).create_message(mm.msg_type)
            msg.from_bytes(mm.data)
        except (UnknownTypeError, ValueError) as e:
            _log.warning("message from client %d for %s ignored: %s", client_id, iface.uid(), e)
            return
        mark_relayed(msg, mm.hops)
        try:
            if mm.msgid > 0:  # the id the remote reader gave it is kept
                forward_message(iface, msg, mm.msgid)
            else:
                iface.msgq_enqueue(msg)
        except NoWritingInstanceError:
            _log.info("message %s for %s dropped: no writer", mm.msg_type, iface.uid())
        except FawkesError as e:
            _log.warning("message %s for %s dropped: %s", mm.msg_type, iface.uid(), e)

    # ------------------------------------------------------------------ clients

    def client_disconnected(self, client_id: int) -> None:
        """Close every instance the client had open."""
        with self._lock:
            mine = list(self._by_client.pop(client_id, {}).values())
            for s in mine:
                self._served.pop(s.key, None)
            self._cap_logged.discard(client_id)
        for s in mine:
            self._release(s)

    def shutdown(self) -> None:
        """Close every served instance and stop observing."""
        with self._lock:
            everything = list(self._served.values())
            self._served.clear()
            self._by_client.clear()
        for s in everything:
            self._release(s)
        self._bb.unregister_observer(self._observer)
