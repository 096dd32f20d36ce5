"""What a ``FawkesRemoteBlackBoard`` does with each frame the server sends.

Runs in the client's network thread: replies are matched to the waiting calls (the server
answers one connection's requests in order, so the oldest pending open gets the next
``OPEN_SUCCESS``/``OPEN_FAILURE``, the oldest pending list the next ``INTERFACE_LIST``), mirror
blocks and counts are updated at once, and listener/observer callbacks are handed to the
blackboard's event thread.
"""

from __future__ import annotations

import logging
import threading
import time as _time
import uuid
from typing import TYPE_CHECKING, Any

from fawkes.blackboard.interface_listener import BlackBoardInterfaceListener
from fawkes.errors import (
    BlackBoardError,
    FawkesError,
    InterfaceNotFoundError,
    InterfaceVersionMismatchError,
    NetworkError,
    UnknownTypeError,
    WriterActiveError,
)
from fawkes.netcomm._remote_instance import RemoteInstance
from fawkes.netcomm.bb_messages import (
    DataMessage,
    EventSerialMessage,
    InterfaceEventMessage,
    InterfaceInfoEntry,
    InterfaceListMessage,
    InterfaceMessageMessage,
    OpenFailureMessage,
    OpenSuccessMessage,
    SerialMessage,
)
from fawkes.netcomm.handler import FawkesNetworkClientHandler
from fawkes.netcomm.ids import BBError, BBMsg, ComponentId

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message
    from fawkes.netcomm.frame import Frame
    from fawkes.netcomm.remote_blackboard import FawkesRemoteBlackBoard

__all__ = ["PendingList", "PendingOpen", "RemoteInbound", "open_error"]

_log = logging.getLogger("fawkes.netcomm")
_CID = ComponentId.BLACKBOARD


class PendingOpen:
    """An open request waiting for its reply."""

    __slots__ = ("abandoned", "cls", "done", "error", "ident", "iface", "owner", "writer")

    def __init__(self, cls: type[Interface], ident: str, writer: bool, owner: str) -> None:
        self.cls = cls
        self.ident = ident
        self.writer = writer
        self.owner = owner
        self.done = threading.Event()
        self.iface: Interface | None = None
        self.error: BaseException | None = None
        self.abandoned = False


class PendingList:
    """A list request waiting for its ``INTERFACE_LIST``."""

    __slots__ = ("abandoned", "done", "entries", "error")

    def __init__(self) -> None:
        self.done = threading.Event()
        self.entries: tuple[InterfaceInfoEntry, ...] = ()
        self.error: BaseException | None = None
        self.abandoned = False


def open_error(code: int, uid: str, writer: bool) -> FawkesError:
    """The exception for an ``OPEN_FAILURE`` error code."""
    what = "for writing" if writer else "for reading"
    if code == BBError.WRITER_EXISTS:
        return WriterActiveError(f"interface {uid} already has a writer (remote)", uid=uid)
    if code == BBError.HASH_MISMATCH:
        return InterfaceVersionMismatchError(
            f"opening {uid} {what}: the server's definition of the type has another hash "
            "(load the same XML file on both sides)",
            uid=uid,
        )
    if code == BBError.UNKNOWN_TYPE:
        return InterfaceNotFoundError(
            f"opening {uid} {what}: the server does not know the type",
            type_name=uid.split("::", 1)[0],
        )
    return BlackBoardError(f"opening {uid} {what} failed on the server (code {code})", uid=uid)


def _call(what: str, listener: object, fn: Any, *args: object) -> object:
    try:
        return fn(*args)
    except Exception:
        name = getattr(listener, "bbil_name", type(listener).__name__)
        _log.exception("%s of %s raised an exception (ignored)", what, name)
        return None


class RemoteInbound(FawkesNetworkClientHandler):
    """The blackboard component handler of a :class:`FawkesRemoteBlackBoard`."""

    def __init__(self, bb: FawkesRemoteBlackBoard) -> None:
        self._bb = bb

    # ------------------------------------------------------------------ connection

    def connection_died(self) -> None:
        """Invalidate every instance and fail every waiting call."""
        bb = self._bb
        with bb._lock:
            instances = list(bb._instances.values())
            bb._instances.clear()
            for m in instances:
                m.drop_all()
                bb._invalidate(m)
        with bb._req_lock:
            pending: list[PendingOpen | PendingList] = [*bb._pending_open, *bb._pending_list]
            bb._pending_open.clear()
            bb._pending_list.clear()
        for p in pending:
            p.error = NetworkError("the connection to the Fawkes server died")
            p.done.set()
        if instances and not bb._closed:
            _log.warning(
                "connection to %s:%d lost: %d remote instances are invalid now",
                bb.client.host,
                bb.client.port,
                len(instances),
            )

    # ------------------------------------------------------------------ frames

    def inbound_received(self, frame: Frame) -> None:
        """Handle one blackboard frame from the server."""
        m = frame.msgid
        if m == BBMsg.DATA_REFRESHED or m == BBMsg.DATA_CHANGED:
            self._data(frame.payload, m == BBMsg.DATA_CHANGED)
        elif m == BBMsg.OPEN_SUCCESS:
            self._open_success(OpenSuccessMessage.decode(frame.payload))
        elif m == BBMsg.OPEN_FAILURE:
            self._open_failure(OpenFailureMessage.decode(frame.payload))
        elif m == BBMsg.INTERFACE_LIST:
            self._list(InterfaceListMessage.decode(frame.payload))
        elif m == BBMsg.INTERFACE_MESSAGE:
            self._message(InterfaceMessageMessage.decode(frame.payload))
        elif BBMsg.READER_ADDED <= m <= BBMsg.WRITER_REMOVED:
            self._rw_event(m, EventSerialMessage.decode(frame.payload))
        elif m == BBMsg.INTERFACE_CREATED or m == BBMsg.INTERFACE_DESTROYED:
            self._iface_event(
                m == BBMsg.INTERFACE_CREATED, InterfaceEventMessage.decode(frame.payload)
            )
        else:
            _log.debug("remote blackboard: ignoring message %d", m)

    def _open_success(self, msg: OpenSuccessMessage) -> None:
        bb = self._bb
        with bb._req_lock:
            pend = bb._pending_open.popleft() if bb._pending_open else None
        if pend is None:
            _log.warning("unrequested OPEN_SUCCESS for %s: closing it", msg.serial)
            self._close_serial(msg.serial)
            return
        cls = pend.cls
        uid = f"{cls.type_name()}::{pend.ident}"
        if len(msg.data) != cls.data_size():
            pend.error = InterfaceVersionMismatchError(
                f"opening {uid}: the server sent {len(msg.data)} data bytes, "
                f"{cls.type_name()} has {cls.data_size()}",
                uid=uid,
            )
            self._close_serial(msg.serial)
            pend.done.set()
            return
        m = RemoteInstance(
            bb,
            cls,
            pend.ident,
            msg.serial,
            pend.writer,
            msg.has_writer,
            msg.num_readers,
            msg.data,
            bb.mem_serial_of(uid),
            bb.clock,
        )
        iface = cls()
        iface._bind(m, pend.ident, pend.writer, pend.owner)
        iface._serial = msg.serial
        m.iface = iface
        with bb._req_lock:
            abandoned = pend.abandoned
            if not abandoned:
                with bb._lock:
                    bb._instances[m.key] = m
                pend.iface = iface
        if abandoned:
            self._close_serial(msg.serial)
        pend.done.set()

    def _close_serial(self, serial: uuid.UUID) -> None:
        try:
            self._bb.client.enqueue(_CID, BBMsg.CLOSE, SerialMessage(serial).encode())
        except NetworkError:
            pass

    def _open_failure(self, msg: OpenFailureMessage) -> None:
        bb = self._bb
        with bb._req_lock:
            pend = bb._pending_open.popleft() if bb._pending_open else None
        if pend is None:
            _log.warning("unrequested OPEN_FAILURE (code %d) ignored", msg.error)
            return
        uid = f"{pend.cls.type_name()}::{pend.ident}"
        pend.error = open_error(msg.error, uid, pend.writer)
        pend.done.set()

    def _list(self, msg: InterfaceListMessage) -> None:
        bb = self._bb
        with bb._req_lock:
            pend = bb._pending_list.popleft() if bb._pending_list else None
        if pend is None:
            _log.debug("unrequested INTERFACE_LIST ignored")
            return
        pend.entries = msg.entries
        pend.done.set()

    def _instance(self, serial: uuid.UUID) -> RemoteInstance | None:
        return self._bb._instances.get(serial.bytes)

    def _data(self, payload: bytes, changed: bool) -> None:
        # The hot path of a remote reader: decoded in place (DataMessage's layout).
        if len(payload) < 20 or int.from_bytes(payload[16:20], "big") != len(payload) - 20:
            DataMessage.decode(payload)  # raises the ValueError that names the problem
        m = self._bb._instances.get(payload[:16])
        if m is None:
            return
        data = payload[20:]
        if len(data) != len(m.data):
            _log.warning(
                "%s: %d data bytes from the server, expected %d", m.uid, len(data), len(m.data)
            )
            return
        if not m.writer:  # a writer's mirror holds what it wrote itself, not the echo
            with m.lock:
                m.data[:] = data
        entries = m.data_listeners
        if entries:
            what = "bb_interface_data_changed" if changed else "bb_interface_data_refreshed"
            self._bb._events.put(lambda: self._fire(what, entries, ()))

    @staticmethod
    def _fire(
        what: str,
        entries: tuple[tuple[BlackBoardInterfaceListener, Interface], ...],
        args: tuple[object, ...],
    ) -> None:
        for listener, own in entries:
            if own._valid:
                _call(what, listener, getattr(listener, what), own, *args)

    def _rw_event(self, msgid: int, msg: EventSerialMessage) -> None:
        m = self._instance(msg.serial)
        if m is None:
            return
        if msgid == BBMsg.READER_ADDED:
            m.n_readers += 1
            what, entries = "bb_interface_reader_added", m.reader_listeners
        elif msgid == BBMsg.READER_REMOVED:
            m.n_readers = max(0, m.n_readers - 1)
            what, entries = "bb_interface_reader_removed", m.reader_listeners
        elif msgid == BBMsg.WRITER_ADDED:
            m.has_w = True
            what, entries = "bb_interface_writer_added", m.writer_listeners
        else:
            m.has_w = False
            what, entries = "bb_interface_writer_removed", m.writer_listeners
        if entries:
            serial = msg.event_serial
            self._bb._events.put(lambda: self._fire(what, entries, (serial,)))

    def _message(self, mm: InterfaceMessageMessage) -> None:
        m = self._instance(mm.serial)
        if m is None:
            return
        if not m.writer:
            _log.warning("%s: a message arrived for a reading instance; ignored", m.uid)
            return
        try:
            msg: Message = m.cls.create_message(mm.msg_type)
            msg.from_bytes(mm.data)
        except (UnknownTypeError, ValueError) as e:
            _log.warning("%s: message %s ignored: %s", m.uid, mm.msg_type, e)
            return
        sec = int.from_bytes(mm.data[0:8], "little", signed=True) if len(mm.data) >= 16 else 0
        usec = int.from_bytes(mm.data[8:16], "little", signed=True) if len(mm.data) >= 16 else 0
        if sec == 0 and usec == 0:  # C++ remote readers send no enqueue time: stamp arrival
            ns = _time.time_ns()
            sec, usec = ns // 1_000_000_000, (ns // 1000) % 1_000_000
        msg._mark_enqueued(mm.msgid, mm.source, sec, usec, source=mm.source)
        msg._hops = mm.hops
        entries = m.msg_listeners
        if entries:
            self._bb._events.put(lambda: self._deliver(m, msg, entries))
        else:
            self._enqueue(m, msg)

    @staticmethod
    def _enqueue(m: RemoteInstance, msg: Message) -> None:
        iface = m.iface
        q = iface._msgq if iface is not None and iface._valid else None
        if q is not None:
            q.append(msg)

    def _deliver(
        self,
        m: RemoteInstance,
        msg: Message,
        entries: tuple[tuple[BlackBoardInterfaceListener, Interface], ...],
    ) -> None:
        for listener, own in entries:
            ok = _call(
                "bb_interface_message_received",
                listener,
                listener.bb_interface_message_received,
                own,
                msg,
            )
            if ok is False:
                return
        self._enqueue(m, msg)

    def _iface_event(self, created: bool, msg: InterfaceEventMessage) -> None:
        observers = self._bb._observers_of(created, msg.type, msg.id)
        if not observers:
            return
        what = "bb_interface_created" if created else "bb_interface_destroyed"

        def fire() -> None:
            for o in observers:
                _call(what, o, getattr(o, what), msg.type, msg.id)

        self._bb._events.put(fire)
