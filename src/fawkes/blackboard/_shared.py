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

from fawkes.clock.clock import Clock
from fawkes.errors import InvalidMessageError, MessageAlreadyQueuedError, NoWritingInstanceError

if TYPE_CHECKING:
    from fawkes.blackboard.interface_listener import BlackBoardInterfaceListener
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message

__all__ = ["SharedInterface"]

_log = logging.getLogger("fawkes.blackboard")
_time_ns = _time.time_ns

Entry = tuple["BlackBoardInterfaceListener", "Interface"]


def call_safely(what: str, listener: object, fn: Callable[..., object], *args: object) -> object:
    """Run a listener callback ``fn(*args)``; log (with traceback) and swallow what it raises."""
    try:
        return fn(*args)
    except Exception:
        name = getattr(listener, "bbil_name", type(listener).__name__)
        _log.exception("%s of %s raised an exception (ignored)", what, name)
        return None


class SharedInterface:
    """Shared state of one uid: the block, its lock, writer, readers and listeners."""

    __slots__ = (
        "clock",
        "closer",
        "cls",
        "data",
        "data_listeners",
        "hash",
        "id",
        "info_cache",
        "info_static",
        "lock",
        "mem_serial",
        "msg_listeners",
        "notify_writes",
        "reader_listeners",
        "readers",
        "type_name",
        "uid",
        "writer",
        "writer_listeners",
    )

    def __init__(
        self,
        cls: type[Interface],
        ident: str,
        mem_serial: int,
        clock: Clock,
        closer: Callable[[Interface], None],
    ) -> None:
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
        self.data_listeners: tuple[Entry, ...] = ()
        self.msg_listeners: tuple[Entry, ...] = ()
        self.reader_listeners: tuple[Entry, ...] = ()
        self.writer_listeners: tuple[Entry, ...] = ()
        self.notify_writes = False
        self.info_cache: tuple[bytearray, object] | None = None
        self.info_static: dict[str, object] | None = None

    # ------------------------------------------------------------------ mediator protocol

    def notify_write(self, iface: Interface, changed: bool) -> None:
        """Data listeners: each gets *refreshed*, then *changed* if values changed."""
        for listener, own in self.data_listeners:
            call_safely(
                "bb_interface_data_refreshed", listener, listener.bb_interface_data_refreshed, own
            )
            if changed:
                call_safely(
                    "bb_interface_data_changed", listener, listener.bb_interface_data_changed, own
                )

    def transmit(self, iface: Interface, msg: Message) -> int:
        """Enqueue ``msg`` from the reader ``iface``: checks, id, listeners (veto), queue."""
        mcls = type(msg)
        owner_cls = getattr(mcls, "_interface_cls", None)
        if owner_cls is not self.cls and (
            owner_cls is None
            or owner_cls.type_name() != self.type_name
            or owner_cls._hash != self.hash
        ):
            other = owner_cls.type_name() if owner_cls is not None else "no interface"
            raise InvalidMessageError(
                f"{mcls.__name__} (of {other}) is not a message of {self.uid}", uid=self.uid
            )
        if msg._enqueued:
            raise MessageAlreadyQueuedError(
                f"{mcls.__name__} #{msg._id} is enqueued already; use msgq_enqueue_copy()",
                uid=self.uid,
            )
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

    def refresh_flags(self) -> None:
        """Recompute ``notify_writes`` after listener changes."""
        self.notify_writes = bool(self.data_listeners)

    def drop_listener(self, listener: BlackBoardInterfaceListener) -> None:
        """Remove every entry of ``listener``."""
        self.data_listeners = tuple(e for e in self.data_listeners if e[0] is not listener)
        self.msg_listeners = tuple(e for e in self.msg_listeners if e[0] is not listener)
        self.reader_listeners = tuple(e for e in self.reader_listeners if e[0] is not listener)
        self.writer_listeners = tuple(e for e in self.writer_listeners if e[0] is not listener)
        self.refresh_flags()

    def drop_instance(self, iface: Interface) -> None:
        """Remove every listener entry registered on the (closing) instance ``iface``."""
        self.data_listeners = tuple(e for e in self.data_listeners if e[1] is not iface)
        self.msg_listeners = tuple(e for e in self.msg_listeners if e[1] is not iface)
        self.reader_listeners = tuple(e for e in self.reader_listeners if e[1] is not iface)
        self.writer_listeners = tuple(e for e in self.writer_listeners if e[1] is not iface)
        self.refresh_flags()
