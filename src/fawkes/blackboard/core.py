"""The blackboard core every backend is built on (Fawkes' ``BlackBoard`` + its managers).

As in C++ Fawkes, a blackboard is the :class:`~fawkes.blackboard.BlackBoard` API plus parts it
composes: a message manager (:class:`MessageManager`: numbers, stamps and dispatches the
messages readers send), a notifier (:class:`~fawkes.blackboard.notifier.ListenerRegistry`:
listeners and observers) and, for blackboards that hold the shared blocks themselves, an
interface manager (:class:`InterfaceManager`: the per-uid records and the storage their data
blocks live in). :class:`BlackBoardCore` ties them together and owns what every backend
shares: resolving a type argument, the typed ``open_for_*`` methods, ``open_multiple`` with
its all-or-nothing rollback, ``close_all``/``shutdown``, and listener dispatch.

Writing a backend
-----------------
Subclass :class:`BlackBoardCore`, call ``super().__init__(clock)``, and implement

* ``_open(cls, ident, owner, writer)`` — open one instance of the resolved class ``cls``
  (owner already defaulted): find or create the per-uid record (your
  :class:`~fawkes.interface.InterfaceMediator`), make ``cls()`` and bind it with
  :meth:`InstanceBinding.open <fawkes.interface.binding.InstanceBinding.open>`;
* ``_open_targets(type_pattern, id_pattern)`` — the ``(class, id)`` pairs
  ``open_multiple_for_reading`` opens;
* ``close(iface)`` — close an instance (end with ``InstanceBinding.close()``);
* ``list_all``, ``list``, ``statistics``, and the registry's ``_entries_of`` /
  ``_all_entries`` (where an instance's listener entries live);
* optionally ``close_all`` (default: nothing is open), ``shutdown`` (end a connection;
  default: nothing),
  ``is_alive``, and ``_batch``/``_discard`` (how ``open_multiple_for_reading`` is made atomic
  and undone).

The record's ``transmit`` starts with :meth:`MessageManager.stamp` (checks, id, time, mark)
and hands the message on with :meth:`MessageManager.dispatch` (message listeners, veto) —
then only the transport is the backend's. A backend whose blocks live elsewhere than the
Python heap (a shared-memory segment) passes its own :class:`BlockStorage` to the
:class:`InterfaceManager`; nothing else changes.
"""

from __future__ import annotations

import abc
import contextlib
import itertools
import threading
import time as _time
from collections.abc import Callable, Iterable, Sized
from contextlib import AbstractContextManager
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar, overload

import fawkes.interface.interface as _ifmod
from fawkes._context import current_owner_name
from fawkes.blackboard.blackboard import BlackBoard, check_names
from fawkes.blackboard.interface_info import BlackBoardStatistics
from fawkes.blackboard.notifier import Entry, ListenerRegistry, call_safely
from fawkes.clock.clock import Clock
from fawkes.errors import BlackBoardOutOfMemoryError, NoWritingInstanceError
from fawkes.interface import registry
from fawkes.interface.binding import InstanceBinding, mark_enqueued
from fawkes.interface.interface import Interface
from fawkes.interface.registry import InterfaceRegistry

if TYPE_CHECKING:
    from fawkes.interface.message import Message

__all__ = [
    "BlackBoardCore",
    "Block",
    "BlockStorage",
    "Event",
    "EventList",
    "HeapStorage",
    "InterfaceManager",
    "MessageManager",
    "resolve_type",
]

I = TypeVar("I", bound=Interface)  # noqa: E741
R = TypeVar("R")

_time_ns = _time.time_ns
_next_second = _ifmod._next_second

#: A listener or observer callback due: (what, function, whose, arguments).
Event = tuple[str, Callable[..., object], object, tuple[Any, ...]]
EventList = list[Event]


def resolve_type(
    type_: type[Interface] | str, types: InterfaceRegistry | None = None
) -> type[Interface]:
    """The interface class a type argument names (a class, or a name in ``types``).

    ``types`` is the blackboard's ``interface_types`` (None: the process-wide registry).

    Raises:
        InterfaceNotFoundError: If ``type_`` is a type name the registry does not know.
        TypeError: If ``type_`` is neither a complete interface class nor a string.
    """
    if isinstance(type_, str):
        return (types if types is not None else registry.default()).get(type_)
    if isinstance(type_, type) and issubclass(type_, Interface) and type_._hash:
        return type_
    raise TypeError(f"expected an interface class or type name, got {type_!r}")


# ====================================================================== storage


class Block(Protocol):
    """One shared data block: the bytes and what guards them.

    Attributes:
        data: The block (``bytearray``, or a writable ``memoryview`` of shared memory), of
            the interface's ``data_size()``.
        lock: Held around every copy in or out of ``data`` (``acquire``/``release`` and a
            context manager: a ``threading.Lock``, or a cross-process lock).
    """

    data: bytearray
    lock: threading.Lock


class HeapBlock:
    """A block on the Python heap (the local blackboard's)."""

    __slots__ = ("data", "lock")

    def __init__(self, size: int) -> None:
        self.data = bytearray(size)
        self.lock = threading.Lock()


class BlockStorage(Protocol):
    """Where a blackboard's data blocks live (the replaceable part of the shared state)."""

    def allocate(self, uid: str, size: int) -> Block:
        """A zeroed block of ``size`` bytes for ``uid``.

        Raises:
            BlackBoardOutOfMemoryError: If the storage has no room for it.
        """
        ...

    def free(self, uid: str, block: Block) -> None:
        """Give the block of a destroyed interface back."""
        ...


class HeapStorage:
    """Blocks on the Python heap, optionally capped (as C++ ``LocalBlackBoard(memsize)``).

    Args:
        capacity: Bytes all blocks together may take; None: no limit (then ``used`` stays 0:
            nothing is counted).
    """

    def __init__(self, capacity: int | None = None) -> None:
        if capacity is not None and capacity < 0:
            raise ValueError(f"capacity must be >= 0 bytes or None, got {capacity!r}")
        self.capacity = capacity
        self.used = 0
        self._lock = threading.Lock()

    def allocate(self, uid: str, size: int) -> Block:
        """A zeroed heap block (counted in ``used`` against the capacity, if there is one)."""
        cap = self.capacity
        if cap is None:
            return HeapBlock(size)
        with self._lock:
            if self.used + size > cap:
                raise BlackBoardOutOfMemoryError(
                    f"no room for {uid} ({size} bytes): {self.used} of {cap} bytes are in use",
                    uid=uid,
                )
            self.used += size
        return HeapBlock(size)

    def free(self, uid: str, block: Block) -> None:
        """Forget the block (its bytes no longer count)."""
        if self.capacity is None:
            return
        with self._lock:
            self.used = max(0, self.used - len(block.data))


# ====================================================================== managers


class InterfaceManager(Generic[R]):
    """The per-uid records of a blackboard that holds the shared blocks itself.

    Records are made by ``factory(cls, ident, mem_serial, block)`` with a block from the
    storage, and kept by uid until :meth:`destroy`.

    Args:
        factory: Makes the record (the backend's mediator class).
        storage: Where the data blocks live (default: the Python heap, no limit).
    """

    def __init__(
        self,
        factory: Callable[[type[Interface], str, int, Block], R],
        storage: BlockStorage | None = None,
    ) -> None:
        self.storage: BlockStorage = storage if storage is not None else HeapStorage()
        self._factory = factory
        self._mem_serials = itertools.count(1)

    def create(self, cls: type[Interface], ident: str, uid: str | None = None) -> R:
        """A new record for ``cls::ident`` (whose uid the caller may know) with a zeroed block.

        Raises:
            BlackBoardOutOfMemoryError: If the storage has no room.
        """
        if uid is None:
            uid = f"{cls.type_name()}::{ident}"
        block = self.storage.allocate(uid, cls.data_size())
        return self._factory(cls, ident, next(self._mem_serials), block)

    def destroy(self, uid: str, block: Block) -> None:
        """Give the block of the destroyed record of ``uid`` back to the storage."""
        self.storage.free(uid, block)


class MessageManager:
    """Numbers, stamps and dispatches the messages a blackboard's readers send.

    Args:
        clock: The clock that stamps the time a message was enqueued.
    """

    __slots__ = ("clock",)

    def __init__(self, clock: Clock) -> None:
        self.clock = clock

    @staticmethod
    def check(cls: type[Interface], uid: str, msg: Message) -> None:
        """Check that ``msg`` may be sent on ``uid`` (an interface of ``cls``).

        Raises:
            InvalidMessageError: If ``msg`` is not a message of ``cls``.
            MessageAlreadyQueuedError: If ``msg`` was enqueued already.
        """
        if type(msg)._interface_cls is not cls or msg._enqueued:
            cls._check_sendable(msg, uid)  # raises: wrong type or queued already

    def stamp(self, iface: Interface, msg: Message) -> int:
        """The transmit prologue after :meth:`check`: number ``msg``, stamp and mark it."""
        b = iface._binding
        if b is None:
            b = InstanceBinding.of(iface)  # raises: not open
        msgid = b.msgid = b.msgid + 1  # next_msgid(), inlined: the hot path of msgq_enqueue
        source = self.clock.source
        if source is None:  # sec_usec(), inlined, with the second cached by write()
            ns = _time_ns()
            base, sec = _ifmod._second
            ns -= base
            if 0 <= ns < 1_000_000_000:
                mark_enqueued(msg, msgid, iface._serial, sec, ns // 1000)
            else:
                mark_enqueued(msg, msgid, iface._serial, *_next_second(ns + base))
        else:
            t = source.get_time()
            mark_enqueued(msg, msgid, iface._serial, t.sec, t.usec)
        return msgid

    @staticmethod
    def dispatch(entries: tuple[Entry, ...], msg: Message) -> bool:
        """Run the message listeners in order; False if one vetoed (returned False)."""
        for listener, own in entries:
            ok = call_safely(
                "bb_interface_message_received",
                listener,
                listener.bb_interface_message_received,
                own,
                msg,
            )
            if ok is False:
                return False
        return True

    @staticmethod
    def no_writer(uid: str, msg: Message, closed: bool = False) -> NoWritingInstanceError:
        """The error for a message that has no writer to go to (or whose writer closed)."""
        name = type(msg).__name__
        what = f"the writer of {uid} closed" if closed else f"{uid} has no writer"
        return NoWritingInstanceError(f"cannot enqueue {name}: {what}", uid=uid)


# ====================================================================== the base


class _Counted(Protocol):
    """What :meth:`BlackBoardCore._statistics_of` reads of a per-uid record."""

    @property
    def writer(self) -> object: ...

    @property
    def readers(self) -> Sized: ...


class BlackBoardCore(ListenerRegistry, BlackBoard):
    """The base of every blackboard backend (how to write one: the module docstring).

    Args:
        clock: The clock that time-stamps writes and messages (default: system time).
    """

    def __init__(self, clock: Clock | None = None) -> None:
        self.clock = clock or Clock()
        self._lock = threading.RLock()
        self._init_registry()
        self.messages = MessageManager(self.clock)

    # ------------------------------------------------------------------ for backends

    @abc.abstractmethod
    def _open(
        self, cls: type[Interface], ident: str, owner: str, writer: bool, events: EventList
    ) -> Interface:
        """Open one instance of the resolved class ``cls`` (names checked, owner given).

        Listener/observer callbacks due go into ``events`` (run after the open is done,
        outside the backend's locks) — or the backend delivers them its own way.
        """

    @abc.abstractmethod
    def _open_targets(
        self, type_pattern: str, id_pattern: str
    ) -> list[tuple[type[Interface], str]]:
        """The interfaces ``open_multiple_for_reading`` opens, as ``(class, id)``."""

    def _batch(self) -> AbstractContextManager[object]:
        """Held around all the opens of one ``open_multiple_for_reading`` (default: none)."""
        return contextlib.nullcontext()

    def _discard(self, iface: Interface) -> None:
        """Undo one open of a failed ``open_multiple_for_reading`` (default: ``close``)."""
        self.close(iface)

    def _statistics_of(self, records: Iterable[_Counted]) -> BlackBoardStatistics:
        """The counts of :meth:`statistics` over a backend's per-uid records (under its lock)."""
        recs = list(records)
        return BlackBoardStatistics(
            interfaces=len(recs),
            writers=sum(1 for r in recs if r.writer is not None),
            readers=sum(len(r.readers) for r in recs),
            listeners=len(self._listeners),
            observers=len(self._observers),
        )

    def _resolve(self, type_: type[Interface] | str, ident: str) -> type[Interface]:
        """The class to open ``type_::ident`` with (names checked)."""
        if isinstance(type_, str):
            check_names(type_, ident)
        cls = resolve_type(type_, self.interface_types)
        check_names(cls.type_name(), ident)
        return cls

    def _open_one(
        self, type_: type[Interface] | str, ident: str, owner: str | None, writer: bool
    ) -> Interface:
        cls = self._resolve(type_, ident)
        events: EventList = []
        iface = self._open(
            cls, ident, owner if owner is not None else current_owner_name(), writer, events
        )
        if events:
            self._fire(events)
        return iface

    # ------------------------------------------------------------------ the API

    @overload
    def open_for_writing(self, type: type[I], id: str, owner: str | None = None) -> I: ...
    @overload
    def open_for_writing(self, type: str, id: str, owner: str | None = None) -> Interface: ...
    def open_for_writing(
        self, type: type[Interface] | str, id: str, owner: str | None = None
    ) -> Interface:
        """Open the writing instance of ``type::id``, creating the interface if needed.

        Creates the interface (zeroed, observers get *created*) if it does not exist; else
        the private copy starts as a copy of the shared data. Listeners get *writer added*.

        Raises:
            WriterActiveError: If the interface has a writer already.
            InterfaceVersionMismatchError: If it exists with another definition hash.
            InterfaceNotFoundError: If ``type`` is an unknown type name.
            ValueError: If the type name or id breaks the naming rules.
        """
        return self._open_one(type, id, owner, True)

    @overload
    def open_for_reading(self, type: type[I], id: str, owner: str | None = None) -> I: ...
    @overload
    def open_for_reading(self, type: str, id: str, owner: str | None = None) -> Interface: ...
    def open_for_reading(
        self, type: type[Interface] | str, id: str, owner: str | None = None
    ) -> Interface:
        """Open a reading instance of ``type::id`` (created if missing, zeroed, no writer).

        Raises:
            InterfaceVersionMismatchError: If it exists with another definition hash.
            InterfaceNotFoundError: If ``type`` is an unknown type name.
            ValueError: If the type name or id breaks the naming rules.
        """
        return self._open_one(type, id, owner, False)

    def open_multiple_for_reading(
        self, type_pattern: str, id_pattern: str = "*", owner: str | None = None
    ) -> list[Interface]:
        """Open a reader for each existing interface matching both patterns (all or none).

        If one open fails, the ones done are undone (listeners hear nothing of them where
        the backend batches, as the local blackboard does) and the error is raised.
        """
        owner_name = owner if owner is not None else current_owner_name()
        events: EventList = []
        with self._batch():
            opened: list[Interface] = []
            try:
                for cls, ident in self._open_targets(type_pattern, id_pattern):
                    opened.append(self._open(cls, ident, owner_name, False, events))
            except BaseException:
                for iface in opened:
                    self._discard(iface)
                raise
        self._fire(events)
        return opened

    @staticmethod
    def _fire(events: EventList) -> None:
        """Run queued listener/observer callbacks, each isolated by ``call_safely``."""
        for what, fn, who, args in events:
            call_safely(what, who, fn, *args)
