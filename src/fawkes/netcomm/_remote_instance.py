"""The ``InterfaceMediator`` of one proxy instance of a ``FawkesRemoteBlackBoard``.

A C++ ``RemoteBlackBoard`` keeps one proxy per opened instance; so does fawkes-py. The
mediator's ``data`` is the local mirror of the remote shared block: for a reader the network
thread copies every ``DATA_REFRESHED``/``DATA_CHANGED`` into it (``read()`` then copies it to
the private copy as on a local blackboard); for a writer it holds what the last ``write()``
published, and :meth:`RemoteInstance.notify_write` sends it to the server.
"""

from __future__ import annotations

import threading
import uuid
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from fawkes.blackboard.core import MessageManager
from fawkes.blackboard.interface_listener import BlackBoardInterfaceListener
from fawkes.blackboard.notifier import Entry, ListenerEntries
from fawkes.clock.clock import Clock
from fawkes.errors import (
    InterfaceInvalidError,
    NetworkError,
)
from fawkes.interface.binding import InstanceBinding, mark_enqueued
from fawkes.netcomm.bb_messages import data_frame_prefix
from fawkes.netcomm.dialect import Dialect, serial_to_u32
from fawkes.netcomm.ids import BBMsg

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message
    from fawkes.netcomm.remote_blackboard import FawkesRemoteBlackBoard

__all__ = ["REMOTE_OWNER", "DataCall", "InstanceTable", "RemoteInstance"]

#: What a proxy reports as owner name of instances held elsewhere (the protocol has no names).
REMOTE_OWNER = "remote"


class RemoteInstance(ListenerEntries):
    """Mirror block, counts and listener entries of one remote instance (``InterfaceMediator``).

    Args:
        bb: The remote blackboard the instance belongs to.
        cls: The interface class.
        ident: The interface id.
        serial: The instance serial the server gave.
        writer: True for a writing instance.
        has_writer: Whether the interface has a writer (from ``OPEN_SUCCESS``).
        num_readers: Its reader count (from ``OPEN_SUCCESS``).
        data: The current data (from ``OPEN_SUCCESS``).
        mem_serial: The local number of the uid.
        clock: The clock that time-stamps writes and messages.
        dialect: The server's blackboard dialect.
    """

    def __init__(
        self,
        bb: FawkesRemoteBlackBoard,
        cls: type[Interface],
        ident: str,
        serial: uuid.UUID,
        writer: bool,
        has_writer: bool,
        num_readers: int,
        data: bytes,
        mem_serial: int,
        clock: Clock,
        dialect: Dialect = Dialect.MASTER,
    ) -> None:
        super().__init__()
        self.dialect = dialect
        # The last data the server sent (a 1.3 server sends every write as DATA_CHANGED:
        # comparing tells refreshed from changed).
        self.last_wire = bytes(data)
        self.bb = bb
        self._send_raw = bb.client.send_raw  # the client of a remote blackboard never changes
        self.cls = cls
        self.uid = f"{cls.type_name()}::{ident}"
        self.serial = serial
        self.writer = writer
        self.has_w = has_writer
        self.n_readers = num_readers
        self.data = bytearray(data)
        self.size = len(self.data)
        # A view of ``data``: copying a frame's payload into it is cheaper than slice
        # assignment to the bytearray (the block never changes size).
        self.view = memoryview(self.data)
        self.lock = threading.Lock()
        self.mem_serial = mem_serial
        self.notify_writes = True
        # The data listeners' refreshed / changed callbacks that do something.
        self.refreshed_calls: tuple[DataCall, ...] = ()
        self.changed_calls: tuple[DataCall, ...] = ()
        self.clock = clock
        self.messages = MessageManager(clock)
        self.iface: Any = None
        self.key = serial.bytes
        size = cls.data_size()
        if dialect is Dialect.MASTER:
            self.prefixes = (
                data_frame_prefix(BBMsg.DATA_REFRESHED, serial, size),
                data_frame_prefix(BBMsg.DATA_CHANGED, serial, size),
            )
        else:  # 1.3.0: every write is a DATA_CHANGED
            changed = data_frame_prefix(BBMsg.DATA_CHANGED, serial, size, dialect)
            self.prefixes = (changed, changed)

    # ------------------------------------------------------------------ mediator protocol

    def notify_write(self, iface: Interface, changed: bool) -> None:
        """Send the written block to the server (``DATA_CHANGED`` or ``DATA_REFRESHED``).

        Raises:
            InterfaceInvalidError: If the connection is gone.
        """
        prefix = self.prefixes[changed]
        with self.lock:
            frame = prefix + self.data  # header and snapshot in one copy
        try:
            self._send_raw(frame)
        except NetworkError as e:
            raise InterfaceInvalidError(f"{self.uid}: {e}", uid=self.uid) from e

    def transmit(self, iface: Interface, msg: Message) -> int:
        """Send ``msg`` from the reader ``iface`` to the remote writer; return its id.

        Raises:
            InvalidMessageError: If ``msg`` is not a message of this interface type.
            MessageAlreadyQueuedError: If ``msg`` was enqueued already.
            NoWritingInstanceError: If the interface has no writer.
            InterfaceInvalidError: If the connection is gone.
        """
        mm = self.messages
        mm.check(self.cls, self.uid, msg)
        if not self.has_w:
            raise mm.no_writer(self.uid, msg)
        msgid = mm.stamp(iface, msg)
        if self.dialect is Dialect.V1_3:  # as a 1.3.0 reader proxy numbers: serial << 16 | n
            msgid = (((serial_to_u32(self.serial) or 0) << 16) | (msgid & 0xFFFF)) & 0xFFFFFFFF
            t = msg.time_enqueued()
            mark_enqueued(msg, msgid, iface.serial(), t.sec, t.usec)
        try:
            self.bb._send_message(self.serial, msg)
        except NetworkError as e:
            raise InterfaceInvalidError(f"{self.uid}: {e}", uid=self.uid) from e
        return msgid

    def close_instance(self, iface: Interface) -> None:
        """Close ``iface`` on its remote blackboard."""
        self.bb.close(iface)

    def has_writer(self) -> bool:
        """True if the interface has a writer (as the server last told)."""
        return self.has_w

    def num_readers(self) -> int:
        """Number of readers of the interface (as the server last told)."""
        return self.n_readers

    def writer_name(self) -> str:
        """This instance's owner if it is the writer, ``"remote"`` for another, else ``""``."""
        if self.writer:
            return str(self.iface.owner()) if self.iface is not None else ""
        return REMOTE_OWNER if self.has_w else ""

    def reader_names(self) -> list[str]:
        """Owner names of the readers (``"remote"`` for each; the protocol carries none)."""
        return [REMOTE_OWNER] * self.n_readers

    # ------------------------------------------------------------------ listener entries

    def refresh_flags(self) -> None:
        """Every write goes to the server, listeners or not: ``notify_writes`` stays True.

        Also resolves the data listeners' callbacks, keeping only those that override the
        base class's no-op: a listener keeping it for *data refreshed* (or *changed*) is not
        in ``refreshed_calls`` (``changed_calls``), so a frame of that kind hands the event
        thread nothing to do for it.
        """
        self.notify_writes = True
        entries = self.data_listeners
        self.refreshed_calls = _calls(entries, "bb_interface_data_refreshed")
        self.changed_calls = _calls(entries, "bb_interface_data_changed")


#: A data callback resolved: (bound callback, the instance it is for, the listener).
DataCall = tuple[Callable[["Interface"], object], "Interface", BlackBoardInterfaceListener]


def _calls(entries: tuple[Entry, ...], what: str) -> tuple[DataCall, ...]:
    """The callbacks ``what`` of ``entries`` that are not the base class's no-op."""
    noop = getattr(BlackBoardInterfaceListener, what)
    calls: list[DataCall] = []
    for listener, own in entries:
        fn = getattr(listener, what)
        if getattr(fn, "__func__", None) is not noop:
            calls.append((fn, own, listener))
    return tuple(calls)


class InstanceTable:
    """The open proxies of one remote blackboard by serial, and the instances lost with the
    connection (invalid, to be re-opened when it is back).

    Lookups by serial (the network thread's hot path) take no lock; changes take ``lock``
    (the blackboard's).
    """

    def __init__(self, lock: threading.RLock) -> None:
        self.lock = lock
        self.by_serial: dict[bytes, RemoteInstance] = {}  # by the serial's 16 bytes
        self.lost: list[Interface] = []

    def get(self, key: bytes) -> RemoteInstance | None:
        """The proxy of the serial ``key``, or None."""
        return self.by_serial.get(key)

    def add(self, m: RemoteInstance) -> None:
        """Keep an opened proxy."""
        with self.lock:
            self.by_serial[m.key] = m

    def remove(self, key: bytes) -> RemoteInstance | None:
        """Forget the proxy of the serial ``key`` (closed)."""
        with self.lock:
            return self.by_serial.pop(key, None)

    def all(self) -> list[RemoteInstance]:
        """Every open proxy."""
        with self.lock:
            return list(self.by_serial.values())

    def lose_all(self) -> list[RemoteInstance]:
        """The connection died: every proxy is dropped, its instance invalid and kept as lost."""
        with self.lock:
            instances = list(self.by_serial.values())
            self.by_serial.clear()
            for m in instances:
                m.drop_all()
                iface = m.iface
                binding = InstanceBinding.find(iface) if iface is not None else None
                if binding is not None:
                    binding.lose(drop_queue=True)
                if iface is not None:
                    self.lost.append(iface)
            return instances

    def forget_lost(self, iface: Interface) -> None:
        """Do not re-open ``iface`` (it was closed while lost)."""
        with self.lock:
            self.lost = [i for i in self.lost if i is not iface]

    def take_lost(self) -> list[Interface]:
        """The lost instances (the list is emptied: :meth:`put_back` what failed)."""
        with self.lock:
            lost, self.lost = self.lost, []
            return lost

    def put_back(self, failed: list[Interface]) -> None:
        """Keep instances that could not be re-opened for the next try."""
        with self.lock:
            self.lost[:0] = failed
