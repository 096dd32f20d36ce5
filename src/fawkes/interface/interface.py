"""``Interface``: the base class of every blackboard interface type.

An interface type (``TestInterface``, ``Position3DInterface``) is a subclass of
:class:`Interface`, made from Fawkes XML by :func:`~fawkes.interface.load_xml` or written in the
declarative Python form (:mod:`fawkes.interface.declarative`). An *instance* is one opening of an
interface on a blackboard: a writer or a reader with its own **private copy** of the data
block. Setters change only the private copy; :meth:`Interface.write` publishes it to the shared
block, :meth:`Interface.read` copies the shared block in. A write holds the lock for one slice
copy, a read for one compare with the block it found last (and, when the block is new, two
slice copies of the data block).
"""

from __future__ import annotations

import ctypes
import os
import struct
import time as _time
import uuid
from collections.abc import Callable, Iterator
from enum import IntEnum
from types import TracebackType
from typing import TYPE_CHECKING, ClassVar

from fawkes.clock.time import Time
from fawkes.errors import (
    InterfaceError,
    InterfaceInvalidError,
    InterfaceWriteDeniedError,
    InvalidMessageError,
    MessageAlreadyQueuedError,
    MessageEnqueueError,
    UnknownTypeError,
)
from fawkes.interface._field_access import FieldAccess
from fawkes.interface.codec import FieldCodec, guarded_view
from fawkes.interface.declarative import DefinitionMeta
from fawkes.interface.field_info import FieldInfo
from fawkes.interface.layout import HEADER_SIZE, TIMESTAMP
from fawkes.interface.message import Message
from fawkes.interface.message_queue import MessageQueue
from fawkes.interface.state import CopyState, Lifecycle

if TYPE_CHECKING:
    from fawkes.interface.binding import InstanceBinding
    from fawkes.interface.definition import InterfaceDef
    from fawkes.interface.mediator import InterfaceMediator

__all__ = ["Interface"]

_TS = TIMESTAMP
_pack_ts = _TS.pack_into
_time_ns = _time.time_ns
_H = HEADER_SIZE  # the two int64 of the timestamp lead every data block
# Enum members as module constants: a class attribute lookup of a 3.11 Enum is slow.
_UNBOUND = Lifecycle.UNBOUND
_OPEN = Lifecycle.OPEN
_CLOCK = CopyState.CLOCK
_GIVEN = CopyState.GIVEN
_BUFFER = CopyState.BUFFER
_CURRENT = CopyState.CURRENT
_NEW = CopyState.NEW
# The second of the last system-clock stamp as (its start in ns since the epoch, seconds):
# a stamp within that second costs one subtraction and one small division instead of three
# divisions of the 64-bit time (write(), SPEC §23 P1). Rebound as one tuple (thread-safe).
_second: tuple[int, int] = (0, 0)


def _next_second(ns: int) -> tuple[int, int]:
    """``(sec, usec)`` of ``ns``; makes its second the cached one."""
    global _second
    sec = ns // 1_000_000_000
    base = sec * 1_000_000_000
    _second = (base, sec)
    return sec, (ns - base) // 1000


# ctypes' from_buffer called through the metaclass: a field may be named "from_buffer".
_view_of = type(ctypes.Structure).from_buffer

# Instance serials: random version-4 UUIDs, as uuid.uuid4() makes them, but drawn from a
# pool that one os.urandom() call fills with 64 (uuid4() makes one system call each and runs
# UUID's Python __init__: about 2.8 µs of the 11 µs of an open_for_reading() + close(),
# P10open, against about 1 µs). A forked child empties its copy of the pool, so it never
# repeats its parent's serials.
_SERIAL_POOL: list[int] = []
_SERIAL_BATCH = 64
_V4_CLEAR = ~((0xC000 << 48) | (0xF000 << 64))  # the variant and version bits
_V4_SET = (0x8000 << 48) | (4 << 76)  # RFC 4122 variant, version 4
_urandom = os.urandom
_unpack_u64 = struct.Struct(f">{2 * (_SERIAL_BATCH + 1)}Q").unpack
os.register_at_fork(after_in_child=_SERIAL_POOL.clear)


def _serial_int() -> int:
    """128 random bits with the version-4 UUID bits set (one pool entry)."""
    try:
        return _SERIAL_POOL.pop()  # atomic: threads never get the same entry
    except IndexError:
        return _refill_serials()


def _refill_serials() -> int:
    """Fill the serial pool with one ``os.urandom()`` call; return one more entry."""
    raw = _urandom(16 * (_SERIAL_BATCH + 1))
    pairs: tuple[int, ...] = _unpack_u64(raw)  # big-endian halves, as uuid4() reads them
    _SERIAL_POOL.extend(
        (pairs[i] << 64 | pairs[i + 1]) & _V4_CLEAR | _V4_SET for i in range(2, len(pairs), 2)
    )
    return (pairs[0] << 64 | pairs[1]) & _V4_CLEAR | _V4_SET


def _uuid_from_int_fast(n: int) -> uuid.UUID:
    """``uuid.UUID(int=n)`` without its Python ``__init__`` (``n`` is in range already)."""
    u = _new_object(uuid.UUID)
    _set_slot(u, "int", n)
    _set_slot(u, "is_safe", uuid.SafeUUID.unknown)
    return u


def _uuid_from_int_checked(n: int) -> uuid.UUID:
    """``uuid.UUID(int=n)``: the public constructor."""
    return uuid.UUID(int=n)


_new_object = object.__new__
_set_slot = object.__setattr__


def _pick_uuid_maker() -> Callable[[int], uuid.UUID]:
    """The fast maker if it gives what the public constructor gives here, else that one."""
    n = _serial_int()
    try:
        fast = _uuid_from_int_fast(n)
        same = uuid.UUID(int=n)
        if fast == same and hash(fast) == hash(same) and str(fast) == str(same):
            if fast.is_safe is same.is_safe and fast.version == 4:
                return _uuid_from_int_fast
    except (AttributeError, TypeError):  # a Python whose UUID keeps other slots
        pass
    return _uuid_from_int_checked


_uuid_from_int = _pick_uuid_maker()


def _new_serial() -> uuid.UUID:
    """A new random (version 4) instance serial, like ``uuid.uuid4()``."""
    try:
        n = _SERIAL_POOL.pop()
    except IndexError:
        n = _refill_serials()
    return _uuid_from_int(n)


class Interface(FieldAccess, metaclass=DefinitionMeta):
    """Base class of interface types; instances are opened through a blackboard.

    Class-level introspection: :meth:`type_name`, :meth:`hash`, :meth:`hash_printable`,
    :meth:`data_size`, :meth:`fields`, :meth:`message_types`, :meth:`create_message`,
    :meth:`enum_tostring`; constants and enums are class attributes, message classes are nested
    classes. Instance values are attributes (``iface.test_int``).

    An instance made by calling the class directly (``TestInterface()``) is *unbound*: it has a
    private copy to fill and encode (``to_bytes``) but no blackboard, so ``read()``/``write()``
    raise :class:`~fawkes.errors.InterfaceInvalidError`.

    Blackboard state (id, owner, serial, role, :class:`~fawkes.interface.state.Lifecycle`,
    message queue) is changed only through the instance's
    :class:`~fawkes.interface.binding.InstanceBinding`; the private copy's
    :class:`~fawkes.interface.state.CopyState` only by the instance's own methods.
    """

    # Set per interface class when it is created (see fawkes.interface.builder).
    _definition: ClassVar[InterfaceDef]
    _codecs: ClassVar[dict[str, FieldCodec]] = {}
    _field_infos: ClassVar[tuple[FieldInfo, ...]] = ()
    _messages: ClassVar[dict[str, type[Message]]] = {}
    _enums: ClassVar[dict[str, type[IntEnum]]] = {}
    _size: ClassVar[int] = HEADER_SIZE
    _hash: ClassVar[bytes] = b""
    #: The ctypes structure over a private copy that the scalar number fields read and
    #: write through (``fawkes.interface.codec.field_view_type``).
    _view: ClassVar[type[ctypes.Structure]]

    _data: bytearray
    _set_called: bool

    __slots__ = (
        "__weakref__",
        "_auto_ts",
        "_binding",
        "_buffers",
        "_copy",
        "_cv",
        "_data",
        "_ecv",
        "_edit",
        "_id",
        "_last",
        "_lcv",
        "_life",
        "_live",
        "_m",
        "_mem_serial",
        "_msgq",
        "_owner",
        "_prev",
        "_serial",
        "_set_called",
        "_uid",
        "_writer",
    )

    def __init_subclass__(cls, abstract: bool = False, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if abstract:
            return
        from fawkes.interface.builder import finish_interface_class

        finish_interface_class(cls)

    def __init__(self) -> None:
        cls = type(self)
        if not cls._hash:
            raise TypeError(f"{cls.__name__} is not a complete interface type")
        self._data = data = bytearray(cls._size)
        # The field view over the private copy. A writer's (and an unbound instance's)
        # `_data` and `_cv` are never replaced; a reader's move between its buffers (see
        # read()), so code reaches the private copy through these two slots every time.
        self._cv = cv = _view_of(cls._view, data)
        # A reader's own buffer for local edits and its plain view (see _unshare()), and the
        # guarded view of its last-read block (made at its first read()).
        self._edit = data
        self._ecv = cv
        self._lcv: ctypes.Structure | None = None
        self._id = ""
        self._uid = ""
        self._serial = _new_serial()
        self._mem_serial = 0
        self._owner = ""
        self._writer = False
        self._life = _UNBOUND
        self._binding: InstanceBinding | None = None
        self._m: InterfaceMediator | None = None
        # The mediator while OPEN, else None (kept by the binding with `_life`): the data
        # paths test one slot instead of two.
        self._live: InterfaceMediator | None = None
        self._msgq: MessageQueue | None = None
        self._set_called = False
        self._copy = _CURRENT
        self._last: bytearray | None = None
        self._prev: bytearray | None = None
        self._auto_ts = True
        self._buffers: list[bytearray] = []

    # ================================================================== class introspection

    @classmethod
    def type_name(cls) -> str:
        """The interface type name (``"TestInterface"``)."""
        return cls._definition.type_name

    @classmethod
    def hash(cls) -> bytes:
        """The 16-byte definition hash (MD5 of the XML bytes for XML definitions)."""
        return cls._hash

    @classmethod
    def hash_printable(cls) -> str:
        """The hash as 32 upper-case hex digits, as Fawkes prints it."""
        return cls._hash.hex().upper()

    @classmethod
    def data_size(cls) -> int:
        """Size of the C-layout data block in bytes (timestamps included)."""
        return cls._size

    @classmethod
    def fields(cls) -> list[FieldInfo]:
        """The data fields in definition order."""
        return list(cls._field_infos)

    @classmethod
    def message_types(cls) -> list[type[Message]]:
        """The message classes in definition order."""
        return list(cls._messages.values())

    @classmethod
    def create_message(cls, type_name: str, **values: object) -> Message:
        """A new message of the type ``type_name`` (with the ``Message`` suffix).

        Raises:
            UnknownTypeError: If the interface has no such message type.
        """
        mcls = cls._messages.get(type_name)
        if mcls is None:
            raise UnknownTypeError(
                f"interface type {cls.type_name()} has no message type '{type_name}' "
                f"(known: {', '.join(cls._messages) or 'none'})"
            )
        return mcls(**values)

    @classmethod
    def enum_tostring(cls, enum_name: str, value: int) -> str:
        """The item name of ``value`` in the enum ``enum_name``, or ``"UNKNOWN"``.

        Raises:
            UnknownTypeError: If the interface has no enum of that name.
        """
        enum = cls._enums.get(enum_name)
        if enum is None:
            raise UnknownTypeError(f"interface type {cls.type_name()} has no enum '{enum_name}'")
        try:
            return enum(int(value)).name
        except ValueError:
            return "UNKNOWN"

    @classmethod
    def _check_sendable(cls, msg: Message, uid: str) -> None:
        """Check that ``msg`` may be enqueued on ``uid`` (an instance of this class).

        Every blackboard's ``transmit`` runs this first.

        Raises:
            InvalidMessageError: If ``msg`` is a message of another interface type or version.
            MessageAlreadyQueuedError: If ``msg`` was enqueued already.
        """
        mcls = type(msg)
        owner_cls = getattr(mcls, "_interface_cls", None)
        if owner_cls is not cls and (
            owner_cls is None
            or owner_cls.type_name() != cls.type_name()
            or owner_cls._hash != cls._hash
        ):
            other = owner_cls.type_name() if owner_cls is not None else "no interface"
            raise InvalidMessageError(
                f"{mcls.__name__} (of {other}) is not a message of {uid}", uid=uid
            )
        if msg._enqueued:
            raise MessageAlreadyQueuedError(
                f"{mcls.__name__} #{msg._id} is enqueued already; use msgq_enqueue_copy()",
                uid=uid,
            )

    @classmethod
    def definition(cls) -> InterfaceDef:
        """The neutral definition this class was made from."""
        return cls._definition

    # ================================================================== identity

    def id(self) -> str:
        """The instance id (``"A"`` of ``TestInterface::A``)."""
        return self._id

    def uid(self) -> str:
        """The unique id ``"Type::id"``."""
        return self._uid

    def serial(self) -> uuid.UUID:
        """A UUID unique to this opened instance."""
        return self._serial

    def mem_serial(self) -> int:
        """Identifies the shared block; equal for all instances of one uid."""
        return self._mem_serial

    def owner(self) -> str:
        """The owner name given at open (usually the thread name)."""
        return self._owner

    def is_writer(self) -> bool:
        """True for the writing instance."""
        return self._writer

    def is_valid(self) -> bool:
        """False once closed, or (remote) when the connection died."""
        return self._life is _OPEN

    def _mediator(self) -> InterfaceMediator:
        m = self._m
        if m is None or self._life is not _OPEN:
            raise InterfaceInvalidError(
                f"interface {self._uid or type(self).type_name()} is not valid "
                "(closed, unbound, or its connection died)",
                uid=self._uid,
            )
        return m

    def _check_writer(self, what: str) -> None:
        if not self._writer:
            raise InterfaceWriteDeniedError(
                f"{what} on reading instance of {self._uid or type(self).type_name()} "
                "(only the writer may)",
                uid=self._uid,
            )

    # ================================================================== data flow

    def write(self) -> None:
        """Publish the private copy to the shared block (writer only).

        Stamps the time if a setter was called since the last write (unless auto
        time-stamping is off), then listeners get *data refreshed*, and *data changed* if
        some value differs from what the last write published.

        Raises:
            InterfaceWriteDeniedError: On a reading instance.
            InterfaceInvalidError: If the instance is closed or its connection died.
        """
        m = self._live
        state = self._copy
        # CLOCK is a writer's state only (CopyState): an open instance in it is a writer.
        # Whether values changed matters only to the listeners (the writer's own changed()
        # compares anew): without any, no compare (SPEC §23 P1).
        if m is not None and state is _CLOCK and not m.notify_writes:
            # The common case of a local writer without listeners: stamp the private copy
            # (no other thread reads it), then the copy is all the lock guards.
            if self._set_called and self._auto_ts:
                source = m.clock.source
                if source is None:  # sec_usec() inlined, with the cached second
                    ns = _time_ns()
                    base, sec = _second
                    ns -= base
                    cv = self._cv
                    if 0 <= ns < 1_000_000_000:
                        cv.ts_sec = sec
                        cv.ts_usec = ns // 1000
                    else:
                        cv.ts_sec, cv.ts_usec = _next_second(ns + base)
                else:
                    t = source.get_time()
                    _pack_ts(self._data, 0, t.sec, t.usec)
            lock = m.lock
            lock.acquire()
            try:
                m.data[:] = self._data
            finally:
                lock.release()
            self._set_called = False
            return
        if m is None or not self._writer:
            self._check_writer("write()")  # a reader is told so first, valid or not
            m = self._mediator()
        data = self._data
        notify = m.notify_writes
        lock = m.lock
        lock.acquire()
        try:
            sh = m.data
            if state is _GIVEN:
                changed = notify and data[_H:] != sh[_H:]
            else:
                if state is _BUFFER:
                    data[0:_H] = sh[0:_H]
                changed = notify and data != sh
                if self._set_called and self._auto_ts:
                    source = m.clock.source
                    if source is None:  # sec_usec() inlined: this is the hot path of write()
                        ns = _time_ns()
                        base, sec = _second
                        ns -= base
                        cv = self._cv
                        if 0 <= ns < 1_000_000_000:
                            cv.ts_sec = sec
                            cv.ts_usec = ns // 1000
                        else:
                            cv.ts_sec, cv.ts_usec = _next_second(ns + base)
                    else:
                        t = source.get_time()
                        _pack_ts(data, 0, t.sec, t.usec)
            sh[:] = data
        finally:
            lock.release()
        self._set_called = False
        if state is not _CLOCK:
            self._copy = _CLOCK
        if notify:
            m.notify_write(self, changed)

    def read(self) -> None:
        """Copy the shared block into the private copy (atomically).

        Afterwards, on a reader, :meth:`refreshed` tells whether the timestamp got newer and
        :meth:`changed` whether field values differ from those the previous read found.

        Raises:
            InterfaceInvalidError: If the instance is closed or its connection died.
        """
        m = self._live
        if m is None:
            m = self._mediator()  # raises: not open
        last = self._last
        if last is None:  # a writer reading back the shared block
            with m.lock:
                self._data[:] = m.data
            if self._copy is _BUFFER:
                self._copy = _CLOCK
            self._set_called = False
            return
        # A reader without local edits has its last-read block as its private copy (`_data
        # is _last`, behind a guarded view: the first edit makes a copy, see _unshare()).
        # So nothing new costs one compare, a new block the compare and two copies: the
        # last-read block into `_prev` (for the lazy compares of changed()/refreshed()),
        # the shared block into `_last`.
        lock = m.lock
        lock.acquire()
        try:
            sh = m.data
            if last == sh:
                self._copy = _CURRENT
                if self._data is not last:  # local edits: back to what was read
                    self._reshare()
                return
            self._prev[:] = last  # type: ignore[index]  # a reader has one
            last[:] = sh
        finally:
            lock.release()
        self._copy = _NEW
        if self._data is not last:  # local edits are gone
            self._reshare()

    def _reshare(self) -> None:
        """Make a reader's last-read block its private copy again (local edits are gone)."""
        last = self._last
        assert last is not None
        cv = self._lcv
        if cv is None:  # made once, at the first read
            cv = self._lcv = guarded_view(type(self)._view, last, self)
        self._data = last
        self._cv = cv

    def _unshare(self) -> bytearray:
        """The private copy, made the reader's own first if it is its last-read block.

        Every change of a private copy goes through here (the codecs, ``set``,
        ``from_bytes``, ``read_from_buffer``; a scalar setter through the guarded view),
        so the last-read block that read() and changed() compare with stays as read. A
        writer's or an unbound instance's private copy is always its own.
        """
        data = self._data
        if data is self._last:
            edit = self._edit
            edit[:] = data
            self._data = data = edit
            self._cv = self._ecv
        return data

    def changed(self) -> bool:
        """Writer: a setter stored a different value since the last ``write()``.

        Reader: the last ``read()`` found values different from the read before it.
        """
        if self._writer:
            m = self._m
            if m is None:
                return self._set_called
            return self._data[_H:] != m.data[_H:]
        if self._copy is not _NEW:
            return False
        last, prev = self._last, self._prev
        assert last is not None and prev is not None
        return last[_H:] != prev[_H:]

    def refreshed(self) -> bool:
        """Writer: a setter was called since the last ``write()``.

        Reader: the last ``read()`` saw a newer timestamp than the read before it.
        """
        if self._writer:
            return self._set_called
        if self._copy is not _NEW:
            return False
        last, prev = self._last, self._prev
        assert last is not None and prev is not None
        return _TS.unpack_from(last, 0) > _TS.unpack_from(prev, 0)

    # ================================================================== timestamps

    def timestamp(self) -> Time:
        """The timestamp of the private copy (zero time if never written)."""
        sec, usec = _TS.unpack_from(self._data, 0)
        return Time(sec, usec)

    def set_auto_timestamping(self, enabled: bool) -> None:
        """Turn automatic time stamping on ``write()`` on or off (writer only)."""
        self._check_writer("set_auto_timestamping()")
        self._auto_ts = bool(enabled)

    def set_timestamp(self, t: Time | None = None) -> None:
        """Set the timestamp the next ``write()`` publishes (auto time-stamping must be off).

        Args:
            t: The time; None takes the blackboard clock's current time.

        Raises:
            InterfaceWriteDeniedError: On a reading instance.
            InterfaceError: If auto time-stamping is on.
        """
        self._check_writer("set_timestamp()")
        if self._auto_ts:
            raise InterfaceError(
                f"set_timestamp() on {self._uid}: turn auto time-stamping off first "
                "(set_auto_timestamping(False))",
                uid=self._uid,
            )
        if t is None:
            t = self._m.clock.now() if self._m is not None else Time.now_system()
        if not isinstance(t, Time):
            raise TypeError(f"set_timestamp() expects a fawkes.clock.Time, got {t!r}")
        _TS.pack_into(self._data, 0, t.sec, t.usec)
        self._copy = _GIVEN

    # ================================================================== values

    def from_bytes(self, b: bytes | bytearray | memoryview) -> None:
        """Replace the private copy with a raw block (timestamps included).

        On a writer, the next ``write()`` publishes the block with its own timestamp.

        Raises:
            ValueError: If ``b`` does not have exactly ``data_size()`` bytes.
        """
        if len(b) != self._size:
            raise ValueError(
                f"{type(self).type_name()}.from_bytes: expected {self._size} bytes, got {len(b)}"
            )
        self._unshare()[:] = b
        self._set_called = True
        if self._writer:
            self._copy = _GIVEN

    # ================================================================== blackboard info

    def has_writer(self) -> bool:
        """True if the interface has a writer."""
        return self._mediator().has_writer()

    def num_readers(self) -> int:
        """Number of reading instances of the interface."""
        return self._mediator().num_readers()

    def writer(self) -> str:
        """Owner name of the writer, or ``""``."""
        return self._mediator().writer_name()

    def readers(self) -> list[str]:
        """Owner names of the readers."""
        return self._mediator().reader_names()

    def close(self) -> None:
        """Close this instance on its blackboard (a no-op if it is closed already).

        A remote instance made invalid by a lost connection is closed too, so it is not
        re-opened when the connection comes back.
        """
        m = self._m
        if m is not None:
            m.close_instance(self)  # also for an invalid (remote) one: it must not reopen

    def __enter__(self) -> Interface:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # ================================================================== buffers

    def resize_buffers(self, n: int) -> None:
        """Keep ``n`` extra buffers of the data block (for history or comparisons)."""
        if n < 0:
            raise ValueError(f"resize_buffers: n must be >= 0, got {n}")
        size = self._size
        bufs = self._buffers
        del bufs[n:]
        bufs.extend(bytearray(size) for _ in range(n - len(bufs)))

    def num_buffers(self) -> int:
        """Number of extra buffers."""
        return len(self._buffers)

    def _buffer(self, i: int) -> bytearray:
        if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < len(self._buffers):
            raise IndexError(f"buffer index {i!r} out of range (have {len(self._buffers)})")
        return self._buffers[i]

    def copy_shared_to_buffer(self, i: int) -> None:
        """Copy the shared block into buffer ``i``."""
        buf = self._buffer(i)
        m = self._mediator()
        with m.lock:
            buf[:] = m.data

    def copy_private_to_buffer(self, i: int) -> None:
        """Copy the private copy into buffer ``i``."""
        self._buffer(i)[:] = self._data

    def read_from_buffer(self, i: int) -> None:
        """Make buffer ``i`` the private copy.

        On a writer, the buffer's fields are published by the next ``write()``; its old
        timestamp is not (the timestamp rules of ``write()`` apply).
        """
        buf = self._buffer(i)
        self._unshare()[:] = buf
        if self._writer:
            if self._copy is not _GIVEN:  # a given timestamp stays given
                self._copy = _BUFFER
            self._set_called = True

    def compare_buffers(self, i: int) -> int:
        """Compare the private copy's fields with buffer ``i``: 0 if equal, else -1 or 1."""
        a = bytes(self._data[_H:])
        b = bytes(self._buffer(i)[_H:])
        return 0 if a == b else (-1 if a < b else 1)

    def buffer_timestamp(self, i: int) -> Time:
        """The timestamp stored in buffer ``i``."""
        sec, usec = _TS.unpack_from(self._buffer(i), 0)
        return Time(sec, usec)

    # ================================================================== messages

    def msgq_enqueue(self, msg: Message) -> int:
        """Send ``msg`` to the writer (readers only); returns the message id.

        Raises:
            MessageEnqueueError: On a writing instance.
            InvalidMessageError: If ``msg`` is not a message of this interface type.
            MessageAlreadyQueuedError: If ``msg`` was enqueued already.
            NoWritingInstanceError: If the interface has no writer (nothing is queued).
        """
        if self._writer:
            raise MessageEnqueueError(
                f"cannot enqueue {type(msg).__name__} on the writing instance of {self._uid} "
                "(only readers send messages)",
                uid=self._uid,
            )
        m = self._live
        if m is None:
            m = self._mediator()  # raises: not open
        return m.transmit(self, msg)

    def msgq_enqueue_copy(self, msg: Message) -> int:
        """Enqueue a clone of ``msg``; the id is written into ``msg``, which stays unqueued."""
        if self._writer:
            raise MessageEnqueueError(
                f"cannot enqueue {type(msg).__name__} on the writing instance of {self._uid}",
                uid=self._uid,
            )
        copy = msg.clone()
        msgid = self._mediator().transmit(self, copy)
        msg._id = msgid
        return msgid

    def _queue(self, what: str) -> MessageQueue:
        q = self._msgq
        if q is None:
            self._check_writer(what)
            raise InterfaceInvalidError(f"{what}: {self._uid} is not open", uid=self._uid)
        return q

    def msgq_size(self) -> int:
        """Number of queued messages (writer only)."""
        return len(self._queue("msgq_size()"))

    def msgq_empty(self) -> bool:
        """True if no message is queued (writer only)."""
        return not self._queue("msgq_empty()")

    def msgq_first(self) -> Message | None:
        """The first queued message, or None (writer only)."""
        return self._queue("msgq_first()").first()

    def msgq_first_is(self, cls: type[Message]) -> bool:
        """True if the first queued message is an instance of ``cls`` (writer only)."""
        first = self._queue("msgq_first_is()").first()
        return first is not None and isinstance(first, cls)

    def msgq_pop(self) -> Message | None:
        """Remove and return the first queued message, or None (writer only)."""
        q = self._msgq
        if q is None:
            q = self._queue("msgq_pop()")
        # MessageQueue.pop(), inlined: the writer's side of P3 (SPEC §23); acquire()/release()
        # cost half of `with` on a lock.
        lock = q._lock
        lock.acquire()
        try:
            d = q._q
            return d.popleft() if d else None
        finally:
            lock.release()

    def msgq_remove(self, msg_or_id: Message | int) -> bool:
        """Remove a message (object or id); True if it was queued (writer only)."""
        return self._queue("msgq_remove()").remove(msg_or_id)

    def msgq_flush(self) -> None:
        """Drop every queued message (writer only)."""
        self._queue("msgq_flush()").flush()

    def msgq_list(self) -> list[Message]:
        """A snapshot of the queued messages in FIFO order (writer only)."""
        return self._queue("msgq_list()").snapshot()

    def messages(self) -> Iterator[Message]:
        """Iterate over the queued messages, popping each (writer only)."""
        return self._queue("messages()").drain()

    # ================================================================== misc

    def __repr__(self) -> str:
        role = "writer" if self._writer else "reader"
        state = "" if self._life is _OPEN else ", invalid"
        return f"<{type(self).type_name()} {self._uid or '(unbound)'} {role}{state}>"
