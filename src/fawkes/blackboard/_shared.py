"""The per-uid record of the local blackboard (its ``InterfaceMediator``).

One ``SharedInterface`` exists per uid while any instance of it is open. It holds the shared
block (from the blackboard's :class:`~fawkes.blackboard.core.BlockStorage`) and its lock,
knows the writer and the readers, and keeps the listeners registered on its instances as
immutable tuples, so ``write()`` reads them without taking another lock.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import fawkes.interface.interface as _ifmod
from fawkes.blackboard.notifier import ListenerEntries
from fawkes.interface.binding import InstanceBinding
from fawkes.interface.layout import TIMESTAMP

if TYPE_CHECKING:
    from fawkes.blackboard.core import Block, MessageManager
    from fawkes.blackboard.interface_info import InterfaceInfo
    from fawkes.clock.clock import Clock
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message

__all__ = ["SharedInterface"]

_time_ns = time.time_ns
_next_second = _ifmod._next_second
_pack_ts = TIMESTAMP.pack_into


class SharedInterface(ListenerEntries):
    """Shared state of one uid: the block, its lock, writer, readers and listeners."""

    __slots__ = (
        "block",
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
        "messages",
        "readers",
        "type_name",
        "uid",
        "writer",
        "writer_binding",
    )

    def __init__(
        self,
        messages: MessageManager,
        closer: Callable[[Interface], None],
        cls: type[Interface],
        ident: str,
        mem_serial: int,
        block: Block,
    ) -> None:
        super().__init__()
        self.closer = closer
        self.cls = cls
        self.type_name = cls.type_name()
        self.id = ident
        self.uid = f"{self.type_name}::{ident}"
        self.hash = cls.hash()
        self.block = block
        self.data = block.data
        self.lock = block.lock
        self.mem_serial = mem_serial
        self.messages = messages
        self.clock: Clock = messages.clock
        self.writer: Interface | None = None
        self.writer_binding: InstanceBinding | None = None  # the writer's, for transmit()
        self.readers: list[Interface] = []
        # list_all() bookkeeping: the InterfaceInfo of the last listing and the raw timestamp
        # bytes it was built for, and the instance-dependent InterfaceInfo fields (all reset
        # when an instance opens or closes).
        self.info: InterfaceInfo | None = None
        self.info_ts: tuple[int, int] | None = None
        self.info_static: list[object] | None = None

    # ------------------------------------------------------------------ mediator protocol

    def notify_write(self, iface: Interface, changed: bool) -> None:
        """Data listeners: each gets *refreshed*, then *changed* if values changed."""
        self.fire_data(changed)

    def transmit(self, iface: Interface, msg: Message) -> int:
        """Enqueue ``msg`` from the reader ``iface``: checks, id, listeners (veto), queue.

        ``MessageManager.stamp``, ``mark_enqueued`` and ``InstanceBinding.deliver`` inlined
        (the hot path of ``msgq_enqueue``, SPEC §23 P3); the writer's queue lock is the only
        lock taken: a writer closing meanwhile has closed its queue, which refuses the
        message.
        """
        if type(msg)._interface_cls is not self.cls or msg._enqueued:
            self.messages.check(self.cls, self.uid, msg)  # raises: wrong type or queued already
        wb = self.writer_binding
        if wb is None:
            raise self.messages.no_writer(self.uid, msg)
        b = iface._binding
        if b is None:
            b = InstanceBinding.of(iface)  # raises: not open
        msgid = b.msgid = b.msgid + 1
        source = self.clock.source
        if source is None:  # the second cached by Interface.write(): one small division
            ns = _time_ns()
            base, sec = _ifmod._second
            ns -= base
            if 0 <= ns < 1_000_000_000:
                usec = ns // 1000
            else:
                sec, usec = _next_second(ns + base)
        else:
            t = source.get_time()
            sec = t.sec
            usec = t.usec
        serial = iface._serial
        msg._id = msgid
        msg._enqueued = True
        msg._sender_id = serial
        msg._source_id = serial
        _pack_ts(msg._data, 0, sec, usec)
        listeners = self.msg_listeners
        if listeners and not self.messages.dispatch(listeners, msg):
            return msgid
        # InstanceBinding.deliver(), inlined: a local writer is OPEN until its close, which
        # closes its queue (under the queue's lock) before the binding lets go of it.
        w = wb.iface
        q = w._msgq if w is not None else None
        if q is not None:
            # acquire()/release() rather than `with`: half the cost of the context manager
            # protocol on a lock in CPython 3.11 (two C method calls, no bound __exit__).
            lock = q._lock
            lock.acquire()
            try:
                if not q._closed:
                    q._q.append(msg)
                    return msgid
            finally:
                lock.release()
        raise self.messages.no_writer(self.uid, msg, closed=True)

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
        return w.owner() if w is not None else ""

    def reader_names(self) -> list[str]:
        """The readers' owners."""
        return [r.owner() for r in self.readers]

    # ------------------------------------------------------------------ listener bookkeeping

    def instances(self) -> list[Interface]:
        """Every open instance (writer first)."""
        w = self.writer
        return ([w] if w is not None else []) + list(self.readers)
