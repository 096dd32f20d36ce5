"""What a ``FawkesRemoteBlackBoard`` does with each frame the server sends.

Runs in the client's network thread: replies are matched to the waiting calls (the server
answers one connection's requests in order, so the oldest pending open gets the next
``OPEN_SUCCESS``/``OPEN_FAILURE``, the oldest pending list the next ``INTERFACE_LIST``), mirror
blocks and counts are updated at once, and listener/observer callbacks are handed to the
blackboard's event thread.

Frames arrive in the server's dialect. With ``dialect="auto"`` it is detected at connection
time by a probe — the 1.3.0 ``LIST`` (id 16) for every interface, the newer ``LIST`` (id 17) for
none, then ``LIST_ALL``: each server answers only its own ``LIST`` (an unknown id gets no
reply, C++ logs a warning), so the first of the two ``INTERFACE_LIST`` replies is full from a
1.3.0 server and empty from a newer one (undecided if the blackboard is empty) — and else from
the first ``OPEN_SUCCESS`` (payload 12 + data size: 1.3.0, 24 + data size: newer) or interface event
(``INTERFACE_CREATED`` is 14 in 1.3.0, ``INTERFACE_DESTROYED`` 16 in the newer dialect); an
event with id 15 (created in one, destroyed in the other) waits until the dialect is known.
"""

from __future__ import annotations

import logging
import struct
import threading
import time as _time
import uuid
from collections import deque
from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING, TypeVar

from fawkes.blackboard.core import MessageManager
from fawkes.blackboard.interface_listener import BlackBoardInterfaceListener
from fawkes.blackboard.notifier import call_safely
from fawkes.clock.time import sec_usec
from fawkes.errors import (
    BlackBoardError,
    FawkesError,
    InterfaceNotFoundError,
    InterfaceVersionMismatchError,
    NetworkError,
    UnknownTypeError,
    WriterActiveError,
)
from fawkes.interface.binding import InstanceBinding, mark_enqueued, mark_relayed, mediator_of
from fawkes.netcomm._remote_instance import DataCall, InstanceTable, RemoteInstance
from fawkes.netcomm.bb_messages import (
    DataMessage,
    EventSerialMessage,
    InterfaceEventMessage,
    InterfaceInfoEntry,
    InterfaceListMessage,
    InterfaceMessageMessage,
    ListRequestMessage,
    OpenFailureMessage,
    OpenSuccessMessage,
    SerialMessage,
)
from fawkes.netcomm.dialect import Dialect, bb_msgid_from_wire, serial_from_u32
from fawkes.netcomm.frame import Frame
from fawkes.netcomm.handler import FawkesNetworkClientHandler
from fawkes.netcomm.ids import BBError, BBMsg, ComponentId

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message
    from fawkes.netcomm.remote_blackboard import FawkesRemoteBlackBoard

__all__ = ["PendingCalls", "PendingList", "PendingOpen", "RemoteInbound", "open_error"]

_log = logging.getLogger("fawkes.netcomm")
_CID = ComponentId.BLACKBOARD
_MASTER = Dialect.MASTER
_DATA_CHANGED = int(BBMsg.DATA_CHANGED)
_DATA_REFRESHED = int(BBMsg.DATA_REFRESHED)
_KIND_CHANGED = int(_CID) << 16 | _DATA_CHANGED
_KIND_REFRESHED = int(_CID) << 16 | _DATA_REFRESHED
# A data frame's header and payload head in one read: kind, payload size, serial, data size.
_DATA_HEAD = struct.Struct(">II16sI").unpack_from
_DATA_HEAD_SIZE = 28
_U32 = struct.Struct(">I")  # the data size field of a data frame
_CHANGED = "bb_interface_data_changed"
_REFRESHED = "bb_interface_data_refreshed"


class _Pending:
    """A request waiting for its reply: set ``done`` once answered (or failed: ``error``)."""

    __slots__ = ("abandoned", "done", "error")

    def __init__(self) -> None:
        self.done = threading.Event()
        self.error: BaseException | None = None
        self.abandoned = False  # the caller gave up waiting: a late reply is undone


class PendingOpen(_Pending):
    """An open request waiting for its reply."""

    __slots__ = ("cls", "ident", "iface", "owner", "reuse", "writer")

    def __init__(
        self,
        cls: type[Interface],
        ident: str,
        writer: bool,
        owner: str,
        reuse: Interface | None = None,
    ) -> None:
        super().__init__()
        self.cls = cls
        self.reuse = reuse  # re-opening this (invalid) instance after a reconnection
        self.ident = ident
        self.writer = writer
        self.owner = owner
        self.iface: Interface | None = None


class PendingList(_Pending):
    """A list request waiting for its ``INTERFACE_LIST``."""

    __slots__ = ("entries",)

    def __init__(self) -> None:
        super().__init__()
        self.entries: tuple[InterfaceInfoEntry, ...] = ()


P_ = TypeVar("P_", bound=_Pending)


class PendingCalls:
    """The requests of one remote blackboard waiting for the server's replies, in order.

    The server answers one connection's requests in order, so the oldest pending open gets
    the next ``OPEN_SUCCESS``/``OPEN_FAILURE`` and the oldest pending list the next
    ``INTERFACE_LIST``. The blackboard's calls wait in :meth:`call`; the network thread
    takes the replies with :meth:`next_open` / :meth:`next_list`.
    """

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.opens: deque[PendingOpen] = deque()
        self.lists: deque[PendingList] = deque()

    def call(
        self,
        queue: deque[P_],
        pend: P_,
        send: Callable[[], None],
        timeout: float,
        late: str,
    ) -> P_:
        """Queue ``pend``, ``send()`` the request, wait for the reply (``late``: the timeout text).

        Raises:
            NetworkError: If sending fails or no reply comes within ``timeout``.
            Exception: The error the reply carried (``pend.error``).
        """
        with self.lock:
            queue.append(pend)
            try:
                send()
            except NetworkError:
                queue.remove(pend)
                raise
        if not pend.done.wait(timeout):
            with self.lock:
                if not pend.done.is_set():
                    pend.abandoned = True
                    raise NetworkError(late)
        if pend.error is not None:
            raise pend.error
        return pend

    def first_open(self) -> PendingOpen | None:
        """The oldest pending open (kept queued), or None."""
        with self.lock:
            return self.opens[0] if self.opens else None

    def next_open(self) -> PendingOpen | None:
        """The oldest pending open (taken off the queue), or None."""
        with self.lock:
            return self.opens.popleft() if self.opens else None

    def next_list(self) -> PendingList | None:
        """The oldest pending list (taken off the queue), or None."""
        with self.lock:
            return self.lists.popleft() if self.lists else None

    def finish_open(self, pend: PendingOpen, iface: Interface, keep: Callable[[], None]) -> bool:
        """Hand ``iface`` to a waiting open and ``keep()`` it; False if the caller gave up."""
        with self.lock:
            if pend.abandoned:
                return False
            keep()
            pend.iface = iface
            return True

    def fail_all(self, error: str) -> None:
        """Fail every waiting call with a ``NetworkError(error)`` (the connection died)."""
        with self.lock:
            pending: list[_Pending] = [*self.opens, *self.lists]
            self.opens.clear()
            self.lists.clear()
        for p in pending:
            p.error = NetworkError(error)
            p.done.set()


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


def _fire_data(what: str, calls: tuple[DataCall, ...]) -> None:
    """Run the data callbacks ``calls`` (named ``what``) of instances still valid (event thread)."""
    for fn, own, listener in calls:
        if own.is_valid():
            call_safely(what, listener, fn, own)


def _fire_both(refreshed: tuple[DataCall, ...], changed: tuple[DataCall, ...]) -> None:
    """A 1.3.0 write: *data refreshed*, then *data changed* (empty if the bytes are the same)."""
    _fire_data(_REFRESHED, refreshed)
    _fire_data(_CHANGED, changed)


class RemoteInbound(FawkesNetworkClientHandler):
    """The blackboard component handler of a :class:`FawkesRemoteBlackBoard`."""

    #: Ambiguous interface events kept at most while the dialect is unknown.
    MAX_UNDECIDED = 1000

    #: The type pattern of the probe's newer ``LIST``: no type name matches it.
    NO_TYPE = "!dialect-probe!"

    def __init__(
        self, bb: FawkesRemoteBlackBoard, pending: PendingCalls, table: InstanceTable
    ) -> None:
        self._bb = bb
        self._pending = pending
        self._table = table
        self._undecided: list[Frame] = []
        self._probe: list[InterfaceListMessage] | None = None
        # Callbacks for the event thread collected while the frames of one read are handled,
        # handed over together at the end of the read (inbound_batch_done).
        self._held: list[Callable[[], object]] = []
        self._emit = self._held.append

    def inbound_batch_done(self) -> None:
        """Hand the callbacks of this read's frames to the event thread in one go."""
        held = self._held
        if held:
            self._held = []
            self._emit = self._held.append
            self._bb._events.put_all(held)

    # ------------------------------------------------------------------ connection

    def connection_established(self) -> None:
        """Re-open the instances lost with the previous connection (in the event thread)."""
        bb = self._bb
        if bb._dialect is None:
            self._probe = []
            try:
                bb.client.enqueue(_CID, 16, ListRequestMessage("*", "*").encode())
                bb.client.enqueue(_CID, 17, ListRequestMessage(self.NO_TYPE, "*").encode())
                bb.client.enqueue(_CID, BBMsg.LIST_ALL)
            except NetworkError:
                self._probe = None
        if self._table.lost and bb.client.auto_reconnect and not bb._closed:
            bb._events.put(bb._reopen)

    def _probed(self, msg: InterfaceListMessage) -> bool:
        """Take ``msg`` as a probe reply if one is due; True if it was."""
        probe = self._probe
        if probe is None:
            return False
        probe.append(msg)
        if len(probe) == 2:
            self._probe = None
            bb = self._bb
            if bb._dialect is None and (probe[0].entries or probe[1].entries):
                self._decided(Dialect.V1_3 if probe[0].entries else Dialect.MASTER)
        return True

    def _decided(self, dialect: Dialect) -> None:
        self._bb._dialect = dialect
        _log.debug("remote blackboard: the server speaks dialect %s", dialect.value)
        held, self._undecided = self._undecided, []
        for f in held:
            self._handle(f, dialect)

    def connection_died(self) -> None:
        """Invalidate every instance (kept for re-opening) and fail every waiting call."""
        bb = self._bb
        with self._table.lock:
            instances = self._table.lose_all()
            if bb._fixed_dialect is None:
                bb._dialect = None  # the server may come back as another version
            self._undecided.clear()
            self._probe = None
        self._pending.fail_all("the connection to the Fawkes server died")
        if instances and not bb._closed:
            _log.warning(
                "connection to %s:%d lost: %d remote instances are invalid now",
                bb.client.host,
                bb.client.port,
                len(instances),
            )

    # ------------------------------------------------------------------ frames

    def _detect(self, frame: Frame) -> Dialect | None:
        """The dialect ``frame`` proves, or None (auto detection, PROTOCOL-NOTES §8)."""
        m, size = frame.msgid, len(frame.payload)
        if m == BBMsg.OPEN_SUCCESS:
            pend = self._pending.first_open()
            if pend is not None:
                ds = pend.cls.data_size()
                if size == 12 + ds:
                    return Dialect.V1_3
                if size == 24 + ds:
                    return Dialect.MASTER
            if size >= 12 and int.from_bytes(frame.payload[8:12]) == size - 12:
                return Dialect.V1_3
            return Dialect.MASTER
        if m == 14 and size == 112:  # 1.3.0 INTERFACE_CREATED (newer 14: a 32-byte event)
            return Dialect.V1_3
        if m == 16 and size == 112:  # newer INTERFACE_DESTROYED (1.3.0 16: LIST, never sent)
            return Dialect.MASTER
        return None

    #: The stream of a writer: taken straight from the received bytes (inbound_frames).
    fast_msgids = frozenset((_DATA_CHANGED, _DATA_REFRESHED))

    def inbound_frames(self, chunk: bytes, pos: int, end: int, limit: int) -> tuple[int, int]:
        """A run of data frames of the newer dialect, straight from the received bytes.

        Each payload (serial, size, data) goes into the mirror block of its instance, and the
        listeners overriding the frame's callback get it in the event thread. The run ends at
        the first frame that is not such a frame or is unusual (another dialect, a size that
        does not match): that one goes to :meth:`inbound_received`, which reports it.
        """
        n = 0
        if self._bb._dialect is not _MASTER:
            return pos, n
        by_serial = self._table.by_serial
        emit = self._emit
        while end - pos >= _DATA_HEAD_SIZE:
            kind, size, key, data_size = _DATA_HEAD(chunk, pos)
            if kind == _KIND_CHANGED:
                changed = True
            elif kind == _KIND_REFRESHED:
                changed = False
            else:
                break
            stop = pos + 8 + size
            if stop > end or size > limit or data_size != size - 20:
                break
            m = by_serial.get(key)
            if m is not None:  # else: not (or no longer) open here: ignored
                if data_size != m.size:
                    break
                if not m.writer:  # a writer's mirror holds what it wrote, not the echo
                    with m.lock:
                        m.view[:] = chunk[pos + _DATA_HEAD_SIZE : stop]
                calls = m.changed_calls if changed else m.refreshed_calls
                if calls:
                    emit(partial(_fire_data, _CHANGED if changed else _REFRESHED, calls))
            pos = stop
            n += 1
        return pos, n

    def inbound_received(self, frame: Frame) -> None:
        """Handle one blackboard frame from the server."""
        bb = self._bb
        dialect = bb._dialect
        if dialect is _MASTER:
            msgid = frame.msgid
            if msgid == _DATA_CHANGED or msgid == _DATA_REFRESHED:
                self._data(frame.payload, msgid == _DATA_CHANGED)
                return
        elif dialect is None:
            dialect = self._detect(frame)
            if dialect is None:
                if frame.msgid == 15 and len(self._undecided) < self.MAX_UNDECIDED:
                    self._undecided.append(frame)  # created (newer) or destroyed (1.3.0)
                    return
                dialect = Dialect.MASTER  # ids 0-8 are the same in both
            else:
                self._decided(dialect)
        self._handle(frame, dialect)

    def _handle(self, frame: Frame, d: Dialect) -> None:
        m = bb_msgid_from_wire(frame.msgid, d)
        if m == BBMsg.DATA_REFRESHED or m == BBMsg.DATA_CHANGED:
            self._data(frame.payload, m == BBMsg.DATA_CHANGED, d)
        elif m == BBMsg.OPEN_SUCCESS:
            self._open_success(OpenSuccessMessage.decode(frame.payload, d))
        elif m == BBMsg.OPEN_FAILURE:
            self._open_failure(OpenFailureMessage.decode(frame.payload))
        elif m == BBMsg.INTERFACE_LIST:
            self._list(InterfaceListMessage.decode(frame.payload))
        elif m == BBMsg.INTERFACE_MESSAGE:
            self._message(InterfaceMessageMessage.decode(frame.payload, d))
        elif BBMsg.READER_ADDED <= m <= BBMsg.WRITER_REMOVED:
            self._rw_event(m, EventSerialMessage.decode(frame.payload, d))
        elif m == BBMsg.INTERFACE_CREATED or m == BBMsg.INTERFACE_DESTROYED:
            self._iface_event(
                m == BBMsg.INTERFACE_CREATED, InterfaceEventMessage.decode(frame.payload)
            )
        else:
            _log.debug("remote blackboard: ignoring message %d", frame.msgid)

    def _open_success(self, msg: OpenSuccessMessage) -> None:
        bb = self._bb
        pend = self._pending.next_open()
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
            bb._dialect or Dialect.MASTER,
        )
        reused = pend.reuse
        binding = InstanceBinding.find(reused) if reused is not None else None
        if reused is not None and binding is not None:
            iface = reused  # a re-opened writer keeps what it holds: write() publishes it
            before = mediator_of(reused)
            binding.rebind(m, msg.serial)
            m.iface = iface
            # Its listeners are back before the table routes the new record's first frame.
            bb._attach_instance(iface, m, replaces=before)
        else:
            iface = cls()
            InstanceBinding.open(iface, m, pend.ident, pend.writer, pend.owner, msg.serial)
            m.iface = iface
        if not self._pending.finish_open(pend, iface, lambda: self._table.add(m)):
            self._close_serial(msg.serial)
        pend.done.set()

    def _close_serial(self, serial: uuid.UUID) -> None:
        bb = self._bb
        try:
            payload = SerialMessage(serial).encode(bb._dialect or Dialect.MASTER)
            bb.client.enqueue(_CID, bb._wire(BBMsg.CLOSE), payload)
        except NetworkError:
            pass

    def _open_failure(self, msg: OpenFailureMessage) -> None:
        pend = self._pending.next_open()
        if pend is None:
            _log.warning("unrequested OPEN_FAILURE (code %d) ignored", msg.error)
            return
        uid = f"{pend.cls.type_name()}::{pend.ident}"
        pend.error = open_error(msg.error, uid, pend.writer)
        pend.done.set()

    def _list(self, msg: InterfaceListMessage) -> None:
        if self._probed(msg):
            return
        pend = self._pending.next_list()
        if pend is None:
            _log.debug("unrequested INTERFACE_LIST ignored")
            return
        pend.entries = msg.entries
        pend.done.set()

    def _instance(self, serial: uuid.UUID) -> RemoteInstance | None:
        return self._table.get(serial.bytes)

    def _data(self, payload: bytes, changed: bool, d: Dialect = Dialect.MASTER) -> None:
        # The hot path of a remote reader: decoded in place (DataMessage's layout).
        if d is Dialect.MASTER:
            hs = 20
            if len(payload) < hs or _U32.unpack_from(payload, 16)[0] != len(payload) - hs:
                DataMessage.decode(payload)  # raises the ValueError that names the problem
            key = payload[:16]
        else:
            hs = 8
            if len(payload) < hs or int.from_bytes(payload[4:8], "big") != len(payload) - hs:
                DataMessage.decode(payload, d)
            key = serial_from_u32(int.from_bytes(payload[:4], "big")).bytes
        m = self._table.by_serial.get(key)
        if m is None:
            return
        size = len(payload) - hs
        if size != len(m.data):
            _log.warning("%s: %d data bytes from the server, expected %d", m.uid, size, len(m.data))
            return
        if d is Dialect.MASTER:
            if not m.writer:  # a writer's mirror holds what it wrote itself, not the echo
                with m.lock:
                    m.data[:] = memoryview(payload)[hs:]
            calls = m.changed_calls if changed else m.refreshed_calls
            if calls:
                self._emit(partial(_fire_data, _CHANGED if changed else _REFRESHED, calls))
            return
        data = payload[hs:]
        if not m.writer:
            with m.lock:
                m.data[:] = data
        # 1.3.0 sends one DATA_CHANGED per write, changed or not (it renews the time stamp
        # only on a change): refreshed always, changed if the bytes differ.
        changed = data != m.last_wire
        m.last_wire = data
        refreshed_calls = m.refreshed_calls
        changed_calls = m.changed_calls if changed else ()
        if refreshed_calls or changed_calls:
            self._emit(partial(_fire_both, refreshed_calls, changed_calls))

    @staticmethod
    def _fire(
        what: str,
        entries: tuple[tuple[BlackBoardInterfaceListener, Interface], ...],
        args: tuple[object, ...],
    ) -> None:
        for listener, own in entries:
            if own.is_valid():
                call_safely(what, listener, getattr(listener, what), own, *args)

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
            self._emit(lambda: self._fire(what, entries, (serial,)))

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
            sec, usec = sec_usec(_time.time_ns())
        mark_enqueued(msg, mm.msgid, mm.source, sec, usec, mm.source)
        mark_relayed(msg, mm.hops + 1)  # one more hop: through this proxy, as C++ counts
        entries = m.msg_listeners
        if entries:
            self._emit(lambda: self._deliver(m, msg, entries))
        else:
            self._enqueue(m, msg)

    @staticmethod
    def _enqueue(m: RemoteInstance, msg: Message) -> None:
        iface = m.iface
        binding = InstanceBinding.find(iface) if iface is not None else None
        if binding is not None:
            binding.deliver(msg)

    def _deliver(
        self,
        m: RemoteInstance,
        msg: Message,
        entries: tuple[tuple[BlackBoardInterfaceListener, Interface], ...],
    ) -> None:
        if MessageManager.dispatch(entries, msg):
            self._enqueue(m, msg)

    def _iface_event(self, created: bool, msg: InterfaceEventMessage) -> None:
        observers = self._bb._observers_of(created, msg.type, msg.id)
        if not observers:
            return
        what = "bb_interface_created" if created else "bb_interface_destroyed"

        def fire() -> None:
            for o in observers:
                call_safely(what, o, getattr(o, what), msg.type, msg.id)

        self._emit(fire)
