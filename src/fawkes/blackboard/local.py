"""``LocalBlackBoard``: the in-process blackboard (Fawkes' ``LocalBlackBoard``).

Interfaces live in one dictionary of :class:`~fawkes.blackboard._shared.SharedInterface`
records by uid. Structural changes (open, close, listener registration) take the
blackboard's lock; data flow (``read``/``write``) only takes the interface's own lock, and
listener callbacks run outside the blackboard's lock, so a callback may open or close
interfaces itself.
"""

from __future__ import annotations

import itertools
import logging
import re
import struct
import threading
from fnmatch import translate
from operator import attrgetter
from typing import TYPE_CHECKING, Any, TypeVar, overload

from fawkes._context import current_owner_name
from fawkes.blackboard._shared import SharedInterface
from fawkes.blackboard.blackboard import BlackBoard, check_names
from fawkes.blackboard.interface_info import BlackBoardStatistics, InterfaceInfo
from fawkes.blackboard.notifier import ListenerRegistry, call_safely
from fawkes.clock.clock import Clock
from fawkes.clock.time import Time
from fawkes.errors import (
    InterfaceInvalidError,
    InterfaceVersionMismatchError,
    WriterActiveError,
)
from fawkes.interface.interface import Interface

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

__all__ = ["LocalBlackBoard"]

I = TypeVar("I", bound=Interface)  # noqa: E741

_log = logging.getLogger("fawkes.blackboard")
_TS = struct.Struct("=qq")
_unpack_ts = _TS.unpack
_new = object.__new__
_tuple_new = tuple.__new__
# A Time built without its __init__ (two object.__setattr__ calls): the slot descriptors.
_set_sec: Callable[[Time, int], None] = vars(Time)["_sec"].__set__
_set_usec: Callable[[Time, int], None] = vars(Time)["_usec"].__set__
_GLOB_CHARS = re.compile(r"[*?\[]")
_by_uid = attrgetter("uid")


def _is_literal(pattern: str) -> bool:
    """True if the glob ``pattern`` has no wildcard (it matches only itself)."""
    return _GLOB_CHARS.search(pattern) is None


def _matcher(pattern: str) -> Callable[[str], bool] | None:
    """A predicate for the glob ``pattern`` (as ``fnmatchcase``), None for ``"*"``.

    The pattern is compiled once per listing instead of once per name.
    """
    if pattern == "*":
        return None
    if _is_literal(pattern):
        return pattern.__eq__
    match = re.compile(translate(pattern)).match
    return lambda name: match(name) is not None


_Event = tuple[str, "Callable[..., object]", object, tuple[Any, ...]]
_EventList = list[_Event]


class LocalBlackBoard(ListenerRegistry, BlackBoard):
    """The in-process blackboard.

    Args:
        clock: The clock that time-stamps writes and messages (default: system time). The
            Application passes its own clock, so a ``TimeSourceAspect`` changes interface
            timestamps too.
    """

    def __init__(self, clock: Clock | None = None) -> None:
        self.clock = clock or Clock()
        self._lock = threading.RLock()
        self._ifaces: dict[str, SharedInterface] = {}
        # Records sorted by uid as of the last listing, plus the records created since and a
        # count of those destroyed since: open and close stay O(1), and the next listing
        # merges (one sort of two sorted runs: linear) and drops the destroyed ones.
        self._order: list[SharedInterface] = []
        self._added: list[SharedInterface] = []
        self._removed = 0
        self._init_registry()
        self._mem_serials = itertools.count(1)

    # ================================================================== opening

    def _resolve(self, type_: type[Interface] | str) -> type[Interface]:
        if isinstance(type_, str):
            return self.interface_types.get(type_)
        if isinstance(type_, type) and issubclass(type_, Interface) and type_._hash:
            return type_
        raise TypeError(f"expected an interface class or type name, got {type_!r}")

    def _record(self, cls: type[Interface], ident: str, events: list[_Event]) -> SharedInterface:
        """The record of ``cls::ident``, created (with *created* events) if missing."""
        tname = cls.type_name()
        uid = f"{tname}::{ident}"
        rec = self._ifaces.get(uid)
        if rec is None:
            rec = SharedInterface(cls, ident, next(self._mem_serials), self.clock, self.close)
            self._ifaces[uid] = rec
            added = self._added
            added.append(rec)
            if len(added) > 2 * len(self._ifaces) + 64:  # open/close churn, nobody lists
                live = self._ifaces
                self._added = [r for r in added if live.get(r.uid) is r]
            for obs in self._observers:
                if obs._bbio_matches(True, tname, ident):
                    events.append(
                        ("bb_interface_created", obs.bb_interface_created, obs, (tname, ident))
                    )
        elif rec.hash != cls.hash():
            raise InterfaceVersionMismatchError(
                f"interface {uid} exists with hash {rec.hash.hex().upper()}, but "
                f"{tname} has hash {cls.hash_printable()} (another definition of the type)",
                uid=uid,
            )
        return rec

    def _open(
        self, type_: type[Interface] | str, ident: str, owner: str | None, writer: bool
    ) -> Interface:
        events: list[_Event] = []
        with self._lock:
            iface = self._open_locked(type_, ident, owner, writer, events)
        self._fire(events)
        return iface

    def _open_locked(
        self,
        type_: type[Interface] | str,
        ident: str,
        owner: str | None,
        writer: bool,
        events: _EventList,
    ) -> Interface:
        if isinstance(type_, str):
            check_names(type_, ident)
            known = self.interface_types.resolve(type_)
            existing_rec = self._ifaces.get(f"{type_}::{ident}")
            if known is None and existing_rec is not None:
                # an existing interface of a type the registry does not know (a plugin's
                # own class) can still be opened by name: with the class it was created with
                cls = existing_rec.cls
            else:
                cls = known if known is not None else self._resolve(type_)
        else:
            cls = self._resolve(type_)
        check_names(cls.type_name(), ident)
        owner_name = owner if owner is not None else current_owner_name()
        uid = f"{cls.type_name()}::{ident}"
        existing = self._ifaces.get(uid)
        if writer and existing is not None and existing.writer is not None:
            if existing.hash != cls.hash():
                self._record(cls, ident, events)  # raises the version mismatch
            raise WriterActiveError(
                f"interface {uid} already has a writer (owner '{existing.writer._owner}')",
                uid=uid,
                writer=existing.writer._owner,
            )
        rec = self._record(cls, ident, events)
        iface = cls()
        iface._bind(rec, ident, writer, owner_name)
        serial = iface._serial
        if writer:
            rec.writer = iface
            kind = "bb_interface_writer_added"
            entries = rec.writer_listeners
        else:
            rec.readers.append(iface)
            kind = "bb_interface_reader_added"
            entries = rec.reader_listeners
        rec.info = rec.info_static = None
        for listener, own in entries:
            events.append((kind, getattr(listener, kind), listener, (own, serial)))
        return iface

    @overload
    def open_for_writing(self, type: type[I], id: str, owner: str | None = None) -> I: ...
    @overload
    def open_for_writing(self, type: str, id: str, owner: str | None = None) -> Interface: ...
    def open_for_writing(
        self, type: type[Interface] | str, id: str, owner: str | None = None
    ) -> Interface:
        """Open the writing instance of ``type::id``.

        Creates the interface (zeroed, observers get *created*) if it does not exist; else
        the private copy starts as a copy of the shared data. Listeners get *writer added*.

        Raises:
            WriterActiveError: If the interface has a writer already.
            InterfaceVersionMismatchError: If it exists with another definition hash.
            InterfaceNotFoundError: If ``type`` is an unknown type name.
            ValueError: If the type name or id breaks the naming rules.
        """
        return self._open(type, id, owner, True)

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
        return self._open(type, id, owner, False)

    def open_multiple_for_reading(
        self, type_pattern: str, id_pattern: str = "*", owner: str | None = None
    ) -> list[Interface]:
        """Open a reader for each existing interface matching both patterns (all or none)."""
        events: list[_Event] = []
        with self._lock:
            targets = [(r.cls, r.id) for r in self._matching(type_pattern, id_pattern)]
            opened: list[Interface] = []
            try:
                for cls, ident in targets:
                    opened.append(self._open_locked(cls, ident, owner, False, events))
            except BaseException:
                for iface in opened:
                    self._close_locked(iface, [])
                raise
        self._fire(events)
        return opened

    # ================================================================== closing

    def close(self, iface: Interface) -> None:
        """Close ``iface``; the writer's pending messages are dropped.

        When the last instance of an interface closes, the interface is destroyed
        (observers get *destroyed*). Closing an instance twice is a no-op.

        Raises:
            InterfaceInvalidError: If ``iface`` belongs to another blackboard.
        """
        events: list[_Event] = []
        with self._lock:
            self._close_locked(iface, events)
        self._fire(events)

    def _close_locked(self, iface: Interface, events: _EventList) -> None:
        if not iface._valid:
            return
        rec = self._ifaces.get(iface._uid)
        if rec is None or iface._m is not rec:
            raise InterfaceInvalidError(
                f"{iface._uid} is not an instance of this blackboard", uid=iface._uid
            )
        serial = iface._serial
        rec.drop_instance(iface)
        if iface._writer:
            with rec.lock:
                rec.writer = None
                if iface._msgq is not None:
                    iface._msgq.flush()
            kind = "bb_interface_writer_removed"
            entries = rec.writer_listeners
        else:
            rec.readers = [r for r in rec.readers if r is not iface]
            kind = "bb_interface_reader_removed"
            entries = rec.reader_listeners
        iface._valid = False
        iface._msgq = None
        rec.info = rec.info_static = None
        for listener, own in entries:
            events.append((kind, getattr(listener, kind), listener, (own, serial)))
        if rec.writer is None and not rec.readers:
            del self._ifaces[rec.uid]
            self._removed += 1
            for obs in self._observers:
                if obs._bbio_matches(False, rec.type_name, rec.id):
                    events.append(
                        (
                            "bb_interface_destroyed",
                            obs.bb_interface_destroyed,
                            obs,
                            (rec.type_name, rec.id),
                        )
                    )

    def close_all(self) -> None:
        """Close every open instance (the blackboard's shutdown)."""
        with self._lock:
            instances = [i for r in list(self._ifaces.values()) for i in r.instances()]
        for iface in instances:
            self.close(iface)

    # ================================================================== listing

    @staticmethod
    def _infos(recs: Iterable[SharedInterface]) -> list[InterfaceInfo]:
        """The InterfaceInfo of each record, rebuilt only where something changed.

        Each record caches its last InterfaceInfo with the raw timestamp it was built for,
        and the instance-dependent fields as a tuple (reset on open/close). An unchanged
        record costs a 16-byte slice and compare; a written one a Time and a tuple, both
        built without Python-level ``__init__`` — two GC-tracked objects per interface,
        which is what the collector sees of a listing.
        """
        out: list[InterfaceInfo] = []
        append = out.append
        for rec in recs:
            ts = rec.data[:16]  # bytes: no GC-tracked object for the unchanged case
            info = rec.info
            if info is not None and rec.info_ts == ts:
                append(info)
                continue
            static = rec.info_static
            if static is None:
                w = rec.writer
                static = (
                    rec.type_name,
                    rec.id,
                    rec.uid,
                    rec.hash,
                    rec.hash.hex().upper(),
                    rec.mem_serial,
                    w is not None,
                    len(rec.readers),
                    w._owner if w is not None else "",
                    tuple(r._owner for r in rec.readers),
                )
                rec.info_static = static
            sec, usec = _unpack_ts(ts)
            t = _new(Time)
            _set_sec(t, sec)
            _set_usec(t, usec)
            info = _tuple_new(InterfaceInfo, (*static, t))
            rec.info = info
            rec.info_ts = ts
            append(info)
        return out

    def list_all(self) -> list[InterfaceInfo]:
        """Every interface as an :class:`InterfaceInfo`, sorted by uid."""
        with self._lock:
            return self._infos(self._sorted())

    def _sorted(self) -> list[SharedInterface]:
        """Every record sorted by uid (lock held), brought up to date since the last call."""
        order = self._order
        if self._removed:
            live = self._ifaces
            order = [r for r in order if live.get(r.uid) is r]
            self._removed = 0
        if self._added:
            live = self._ifaces
            order = order + [r for r in self._added if live.get(r.uid) is r]
            order.sort(key=_by_uid)
            self._added = []
        self._order = order
        return order

    def _matching(self, type_pattern: str, id_pattern: str) -> list[SharedInterface]:
        """Records whose type and id match the glob patterns, sorted by uid (lock held).

        Two patterns without wildcards look the uid up directly.
        """
        if _is_literal(type_pattern) and _is_literal(id_pattern):
            rec = self._ifaces.get(f"{type_pattern}::{id_pattern}")
            return [] if rec is None else [rec]
        type_ok = _matcher(type_pattern)
        id_ok = _matcher(id_pattern)
        return [
            r
            for r in self._sorted()
            if (type_ok is None or type_ok(r.type_name)) and (id_ok is None or id_ok(r.id))
        ]

    def list(self, type_pattern: str = "*", id_pattern: str = "*") -> list[InterfaceInfo]:
        """Interfaces whose type and id match the glob patterns, sorted by uid."""
        with self._lock:
            return self._infos(self._matching(type_pattern, id_pattern))

    def statistics(self) -> BlackBoardStatistics:
        """Counts of interfaces, instances, listeners and observers."""
        with self._lock:
            recs = list(self._ifaces.values())
            return BlackBoardStatistics(
                interfaces=len(recs),
                writers=sum(1 for r in recs if r.writer is not None),
                readers=sum(len(r.readers) for r in recs),
                listeners=len(self._listeners),
                observers=len(self._observers),
            )

    # ================================================================== listeners

    def _entries_of(self, iface: Interface) -> SharedInterface | None:
        rec = self._ifaces.get(iface._uid)
        if rec is None or iface._m is not rec or not iface._valid:
            return None
        return rec

    def _all_entries(self) -> Iterable[SharedInterface]:
        return list(self._ifaces.values())

    @staticmethod
    def _fire(events: _EventList) -> None:
        for what, fn, who, args in events:
            call_safely(what, who, fn, *args)

    def __repr__(self) -> str:
        return f"<LocalBlackBoard {len(self._ifaces)} interfaces>"
