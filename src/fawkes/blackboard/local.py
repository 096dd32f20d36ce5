"""``LocalBlackBoard``: the in-process blackboard (Fawkes' ``LocalBlackBoard``).

Interfaces live in one dictionary of :class:`~fawkes.blackboard._shared.SharedInterface`
records by uid. Structural changes (open, close, listener registration) take the
blackboard's lock; data flow (``read``/``write``) only takes the interface's own lock, and
listener callbacks run outside the blackboard's lock, so a callback may open or close
interfaces itself.
"""

from __future__ import annotations

import builtins
import gc
import re
import threading
from fnmatch import translate
from functools import partial
from operator import attrgetter
from typing import TYPE_CHECKING

from fawkes.blackboard._shared import SharedInterface
from fawkes.blackboard.blackboard import check_names
from fawkes.blackboard.core import (
    BlackBoardCore,
    BlockStorage,
    EventList,
    InterfaceManager,
)
from fawkes.blackboard.interface_info import BlackBoardStatistics, InterfaceInfo
from fawkes.clock.clock import Clock
from fawkes.clock.time import Time
from fawkes.errors import (
    InterfaceInvalidError,
    InterfaceVersionMismatchError,
    WriterActiveError,
)
from fawkes.interface.binding import InstanceBinding
from fawkes.interface.interface import Interface
from fawkes.interface.layout import TIMESTAMP
from fawkes.interface.state import Lifecycle

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

__all__ = ["LocalBlackBoard"]

_TS = TIMESTAMP
_unpack_ts = _TS.unpack_from
_tuple_new = tuple.__new__
_GLOB_CHARS = re.compile(r"[*?\[]")
_by_uid = attrgetter("uid")
_OPEN = Lifecycle.OPEN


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


_TS_SLOT = InterfaceInfo._fields.index("timestamp")

#: Listings of fewer records than this build with the cyclic GC as it is.
_GC_BATCH = 2000


def _without_gc_passes(
    build: Callable[[builtins.list[SharedInterface]], builtins.list[InterfaceInfo]],
    recs: builtins.list[SharedInterface],
) -> builtins.list[InterfaceInfo]:
    """``build(recs)`` with the cyclic GC paused while it runs (for a large listing).

    A listing allocates two tracked objects per changed interface (a Time and an
    InterfaceInfo) that all survive. With the GC running, that triggers one young
    collection per 700 of them, and each of those counts toward the older generations, so a
    listing of 10 000 interfaces caused ~40 young, ~4 middle and often one full collection
    of the whole heap (measured: most of the listing's time at 100 000 interfaces). Paused,
    the next allocation after the listing runs one young collection of them all. None of
    these objects can be in a reference cycle, so nothing is collected later than it would
    have been. The GC is left alone when it is off already (the caller's choice); a thread
    that turns it off while a listing runs finds it on again afterwards.
    """
    if len(recs) < _GC_BATCH or not gc.isenabled():
        return build(recs)
    gc.disable()
    try:
        return build(recs)
    finally:
        gc.enable()


def _fields_of(rec: SharedInterface) -> builtins.list[object]:
    """The InterfaceInfo fields of ``rec`` in field order, the timestamp slot still empty."""
    w = rec.writer
    return [
        rec.type_name,
        rec.id,
        rec.uid,
        rec.hash,
        rec.hash.hex().upper(),
        rec.mem_serial,
        w is not None,
        len(rec.readers),
        w.owner() if w is not None else "",
        tuple(r.owner() for r in rec.readers),
        None,
    ]


class LocalBlackBoard(BlackBoardCore):
    """The in-process blackboard.

    Args:
        clock: The clock that time-stamps writes and messages (default: system time). The
            Application passes its own clock, so a ``TimeSourceAspect`` changes interface
            timestamps too.
        storage: Where the data blocks live (default: the Python heap, no limit; a
            :class:`~fawkes.blackboard.core.HeapStorage` with a capacity raises
            ``BlackBoardOutOfMemoryError`` when an interface would not fit).
    """

    def __init__(self, clock: Clock | None = None, *, storage: BlockStorage | None = None) -> None:
        super().__init__(clock)
        self._ifaces: dict[str, SharedInterface] = {}
        self._im = InterfaceManager(partial(SharedInterface, self.messages, self.close), storage)
        # Records sorted by uid as of the last listing, plus the records created since and a
        # count of those destroyed since: open and close stay O(1), and the next listing
        # merges (one sort of two sorted runs: linear) and drops the destroyed ones.
        self._order: list[SharedInterface] = []
        self._added: list[SharedInterface] = []
        self._removed = 0

    # ================================================================== opening

    def _resolve(self, type_: type[Interface] | str, ident: str) -> type[Interface]:
        if isinstance(type_, str):
            check_names(type_, ident)
            if self.interface_types.resolve(type_) is None:
                # an existing interface of a type the registry does not know (a plugin's
                # own class) can still be opened by name: with the class it was created with
                rec = self._ifaces.get(f"{type_}::{ident}")
                if rec is not None:
                    return rec.cls
        return super()._resolve(type_, ident)

    def _record(self, cls: type[Interface], ident: str, events: EventList) -> SharedInterface:
        """The record of ``cls::ident``, created (with *created* events) if missing."""
        tname = cls.type_name()
        uid = f"{tname}::{ident}"
        rec = self._ifaces.get(uid)
        if rec is None:
            rec = self._im.create(cls, ident, uid)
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
        self, cls: type[Interface], ident: str, owner: str, writer: bool, events: EventList
    ) -> Interface:
        with self._lock:
            uid = f"{cls.type_name()}::{ident}"
            existing = self._ifaces.get(uid)
            if writer and existing is not None and existing.writer is not None:
                if existing.hash != cls.hash():
                    self._record(cls, ident, events)  # raises the version mismatch
                w = existing.writer.owner()
                raise WriterActiveError(
                    f"interface {uid} already has a writer (owner '{w}')", uid=uid, writer=w
                )
            rec = self._record(cls, ident, events)
            iface = cls()
            binding = InstanceBinding.open(iface, rec, ident, writer, owner)
            serial = iface._serial
            if writer:
                rec.writer = iface
                rec.writer_binding = binding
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

    def _open_targets(
        self, type_pattern: str, id_pattern: str
    ) -> builtins.list[tuple[type[Interface], str]]:
        with self._lock:
            return [(r.cls, r.id) for r in self._matching(type_pattern, id_pattern)]

    def _batch(self) -> threading.RLock:
        return self._lock  # one open_multiple_for_reading is atomic for everyone else

    def _discard(self, iface: Interface) -> None:
        with self._lock:
            self._close_locked(iface, [])  # listeners never heard of it: no events

    # ================================================================== closing

    def close(self, iface: Interface) -> None:
        """Close ``iface``; the writer's pending messages are dropped.

        When the last instance of an interface closes, the interface is destroyed
        (observers get *destroyed*). Closing an instance twice is a no-op.

        Raises:
            InterfaceInvalidError: If ``iface`` belongs to another blackboard.
        """
        events: EventList = []
        with self._lock:
            self._close_locked(iface, events)
        if events:
            self._fire(events)

    def _close_locked(self, iface: Interface, events: EventList) -> None:
        # Reads the instance's slots directly (fawkes.blackboard may): open/close is P10open.
        binding = iface._binding
        if binding is None or iface._life is not _OPEN:
            return
        uid = iface._uid
        rec = self._ifaces.get(uid)
        if rec is None or iface._m is not rec:
            raise InterfaceInvalidError(f"{uid} is not an instance of this blackboard", uid=uid)
        serial = iface._serial
        # Listener entries on this instance go with it; a record without any (the common
        # case) has nothing to filter or recompute (P10open).
        if rec._data_listeners or rec.msg_listeners or rec.reader_listeners or rec.writer_listeners:
            rec.drop_instance(iface)
        if iface._writer:
            with rec.lock:
                rec.writer = None
                rec.writer_binding = None
                binding.close()
            kind = "bb_interface_writer_removed"
            entries = rec.writer_listeners
        else:
            rec.readers = [r for r in rec.readers if r is not iface]
            binding.close()
            kind = "bb_interface_reader_removed"
            entries = rec.reader_listeners
        rec.info = rec.info_static = None
        for listener, own in entries:
            events.append((kind, getattr(listener, kind), listener, (own, serial)))
        if rec.writer is None and not rec.readers:
            del self._ifaces[rec.uid]
            self._im.destroy(rec.uid, rec.block)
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

        Each record caches its last InterfaceInfo with the timestamp it was built for, and
        the instance-dependent fields as a list of all eleven fields whose last slot takes
        the new timestamp (reset on open/close). An unchanged record costs one unpack of
        the timestamp and a compare; a written one a Time and an InterfaceInfo, one
        ``tuple.__new__`` each (the Time from the unpacked pair, the InterfaceInfo from that
        list — no intermediate tuple).
        """
        out: list[InterfaceInfo] = []
        append = out.append
        unpack = _unpack_ts
        tuple_new = _tuple_new
        for rec in recs:
            ts = unpack(rec.data)  # (sec, usec), also what the new Time is made of
            if rec.info_ts == ts:
                info = rec.info
                if info is not None:
                    append(info)
                    continue
            fields = rec.info_static
            if fields is None:
                fields = _fields_of(rec)
                rec.info_static = fields
            fields[_TS_SLOT] = tuple_new(Time, ts)  # a Time is a (sec, usec) tuple
            rec.info = info = tuple_new(InterfaceInfo, fields)
            rec.info_ts = ts
            append(info)
        return out

    def list_all(self) -> list[InterfaceInfo]:
        """Every interface as an :class:`InterfaceInfo`, sorted by uid."""
        with self._lock:
            return _without_gc_passes(self._infos, self._sorted())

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
            return _without_gc_passes(self._infos, self._matching(type_pattern, id_pattern))

    def statistics(self) -> BlackBoardStatistics:
        """Counts of interfaces, instances, listeners and observers."""
        with self._lock:
            return self._statistics_of(self._ifaces.values())

    # ================================================================== listeners

    def _entries_of(self, iface: Interface) -> SharedInterface | None:
        rec = self._ifaces.get(iface.uid())
        if rec is None or iface._m is not rec or not iface.is_valid():
            return None
        return rec

    def _all_entries(self) -> Iterable[SharedInterface]:
        return builtins.list(self._ifaces.values())

    def __repr__(self) -> str:
        return f"<LocalBlackBoard {len(self._ifaces)} interfaces>"
