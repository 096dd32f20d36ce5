"""The per-uid record of the local blackboard (its ``InterfaceMediator``).

One ``SharedInterface`` exists per uid while any instance of it is open. It owns the shared
block and its lock, knows the writer and the readers, and keeps the listeners registered on
its instances as immutable tuples, so ``write()`` reads them without taking another lock.
"""

from __future__ import annotations

import logging
import threading
import time as _time
from collections.abc import Callable
from typing import TYPE_CHECKING

from fawkes.blackboard.notifier import ListenerEntries, call_safely
from fawkes.clock.clock import Clock
from fawkes.errors import NoWritingInstanceError

if TYPE_CHECKING:
    from fawkes.blackboard.interface_info import InterfaceInfo
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message

__all__ = ["SharedInterface"]

_log = logging.getLogger("fawkes.blackboard")
_time_ns = _time.time_ns


class SharedInterface(ListenerEntries):
    """Shared state of one uid: the block, its lock, writer, readers and listeners."""

    __slots__ = (
        "clock",
        "closer",
        "cls",
        "data",
        "hash",
        "id",
        "info",
        "info_static",
        "info_ts",
        "lock",
        "mem_serial",
        "readers",
        "type_name",
        "uid",
        "writer",
    )

    def __init__(
        self,
        cls: type[Interface],
        ident: str,
        mem_serial: int,
        clock: Clock,
        closer: Callable[[Interface], None],
    ) -> None:
        super().__init__()
        self.closer = closer
        self.cls = cls
        self.type_name = cls.type_name()
        self.id = ident
        self.uid = f"{self.type_name}::{ident}"
        self.hash = cls.hash()
        self.data = bytearray(cls.data_size())
        self.lock = threading.Lock()
        self.mem_serial = mem_serial
        self.clock = clock
        self.writer: Interface | None = None
        self.readers: list[Interface] = []
        # list_all() bookkeeping: the InterfaceInfo of the last listing and the raw timestamp
        # bytes it was built for, and the instance-dependent InterfaceInfo fields (all reset
        # when an instance opens or closes).
        self.info: InterfaceInfo | None = None
        self.info_ts: bytes | bytearray = b""
        self.info_static: tuple[object, ...] | None = None

    # ------------------------------------------------------------------ mediator protocol

    def notify_write(self, iface: Interface, changed: bool) -> None:
        """Data listeners: each gets *refreshed*, then *changed* if values changed."""
        self.fire_data(changed)

    def transmit(self, iface: Interface, msg: Message) -> int:
        """Enqueue ``msg`` from the reader ``iface``: checks, id, listeners (veto), queue."""
        mcls = type(msg)
        if getattr(mcls, "_interface_cls", None) is not self.cls or msg._enqueued:
            self.cls._check_sendable(msg, self.uid)  # raises: wrong type or queued already
        writer = self.writer
        queue = writer._msgq if writer is not None else None
        if writer is None or queue is None:
            raise NoWritingInstanceError(
                f"cannot enqueue {mcls.__name__}: {self.uid} has no writer", uid=self.uid
            )
        iface._msgid += 1
        msgid = iface._msgid
        source = self.clock.source
        if source is None:
            ns = _time_ns()
            msg._mark_enqueued(msgid, iface._serial, ns // 1_000_000_000, (ns // 1000) % 1_000_000)
        else:
            t = source.get_time()
            msg._mark_enqueued(msgid, iface._serial, t.sec, t.usec)
        for listener, own in self.msg_listeners:
            ok = call_safely(
                "bb_interface_message_received",
                listener,
                listener.bb_interface_message_received,
                own,
                msg,
            )
            if ok is False:
                return msgid
        with self.lock:  # close() clears the writer under this lock: no message is lost
            if self.writer is not writer or writer._msgq is not queue:
                raise NoWritingInstanceError(
                    f"cannot enqueue {mcls.__name__}: the writer of {self.uid} closed",
                    uid=self.uid,
                )
            queue.append(msg)
        return msgid

    def close_instance(self, iface: Interface) -> None:
        """Close ``iface`` through the blackboard that owns this record."""
        self.closer(iface)

    def has_writer(self) -> bool:
        """True if a writer is open."""
        return self.writer is not None

    def num_readers(self) -> int:
        """Number of open readers."""
        return len(self.readers)

    def writer_name(self) -> str:
        """The writer's owner, or ``""``."""
        w = self.writer
        return w._owner if w is not None else ""

    def reader_names(self) -> list[str]:
        """The readers' owners."""
        return [r._owner for r in self.readers]

    # ------------------------------------------------------------------ listener bookkeeping

    def instances(self) -> list[Interface]:
        """Every open instance (writer first)."""
        w = self.writer
        return ([w] if w is not None else []) + list(self.readers)
