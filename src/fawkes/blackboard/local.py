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
from bisect import bisect_left
from collections import deque
from fnmatch import translate
from functools import partial
from itertools import compress, repeat
from operator import attrgetter, is_, ne, setitem
from typing import TYPE_CHECKING, Any, cast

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
#: tuple.__new__(cls, fields): a tuple subclass instance in one C call (a Time, an InterfaceInfo).
_tuple_new: Callable[..., Any] = tuple.__new__
_GLOB_CHARS = re.compile(r"[*?\[]")
_by_uid = attrgetter("uid")
_data_of = attrgetter("data")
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
    build: Callable[[builtins.list[int] | None], builtins.list[InterfaceInfo]],
    positions: builtins.list[int] | None,
    count: int,
) -> builtins.list[InterfaceInfo]:
    """``build(positions)`` with the cyclic GC paused while it runs (for a large listing).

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
    if count < _GC_BATCH or not gc.isenabled():
        return build(positions)
    gc.disable()
    try:
        return build(positions)
    finally:
        gc.enable()


def _consume(it: Iterable[object]) -> None:
    """Run the iterator ``it`` to its end in C, keeping nothing (a C-level ``for`` loop)."""
    deque(it, 0)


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
        # The listing's columns, aligned with _order (see _infos): each record's data block,
        # the timestamp (sec, usec) its cached InterfaceInfo was built for (None: none is),
        # that InterfaceInfo, and its InterfaceInfo fields as a list (timestamp slot last).
        # Records whose writer or readers changed since the last listing wait in _stale.
        self._bufs: list[bytearray | memoryview] = []
        self._stamps: list[tuple[int, int] | None] = []
        self._cached: list[InterfaceInfo | None] = []
        self._fields: list[list[object] | None] = []
        self._stale: set[SharedInterface] = set()
        self._col_order: list[SharedInterface] = self._order
        self._hex: dict[bytes, str] = {}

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
            self._stale.add(rec)  # its listing entry names the instances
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
        for listener, own in entries:
            events.append((kind, getattr(listener, kind), listener, (own, serial)))
        if rec.writer is not None or rec.readers:
            self._stale.add(rec)  # its listing entry names the instances
        else:
            del self._ifaces[rec.uid]
            self._im.destroy(rec.uid, rec.block)
            self._removed += 1
            self._stale.discard(rec)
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
    #
    # A listing keeps four columns aligned with the uid order (_order as of the last
    # listing): each record's data block, the timestamp its cached InterfaceInfo was built
    # for, that InterfaceInfo, and its fields. The per-entry work runs as map/compress over
    # these lists, with C callables only (struct's unpack_from, tuple.__new__, operator's
    # ne/setitem), so no Python frame or bytecode runs per interface (SPEC §23 P10).

    def _fields_of(self, rec: SharedInterface) -> builtins.list[object]:
        """The InterfaceInfo fields of ``rec`` in field order, the timestamp slot still empty.

        Built for memory locality, because a large listing is bound by cache misses: every
        InterfaceInfo it builds increments the reference count of each of its fields. The
        hex digits of a hash are one string per hash, shared by every interface of that
        definition. The id, uid and serial are copies made here (equal, new objects), so they
        lie next to the field lists that the same pass allocates, instead of wherever the
        record's own strings were allocated at open; measured at 100 000 interfaces, building
        the InterfaceInfo entries went from about 530 to 320 ns each.
        """
        w = rec.writer
        h = rec.hash
        hp = self._hex.get(h)
        if hp is None:
            hp = self._hex[h] = h.hex().upper()
        return [
            rec.type_name,
            "".join((rec.id, "")),  # a copy (see above)
            "".join((rec.uid, "")),
            h,
            hp,
            rec.mem_serial + 0,  # a copy too, beyond the small-int cache
            w is not None,
            len(rec.readers),
            w.owner() if w is not None else "",
            tuple(r.owner() for r in rec.readers),
            None,
        ]

    def _columns(self) -> None:
        """Bring the listing's columns up to date with the records (lock held).

        After interfaces were created or destroyed, the columns are permuted into the new
        uid order in C (through a dict of the old positions), so what is cached for the
        other records stays. New records and records in ``_stale`` (an instance opened or
        closed) get their fields rebuilt and no cached entry.
        """
        old = self._col_order
        order = self._sorted()
        stale = self._stale
        if order is old and not stale:
            return
        fields = self._fields
        if order is not old:
            where = builtins.list(
                map(dict(zip(old, range(len(old)), strict=True)).get, order, repeat(-1))
            )
            stamps = self._stamps
            cached = self._cached
            for column in (stamps, cached, fields):
                column.append(None)  # position -1: what a new record starts with
            self._bufs = builtins.list(map(_data_of, order))
            self._stamps = builtins.list(map(stamps.__getitem__, where))
            self._cached = builtins.list(map(cached.__getitem__, where))
            self._fields = fields = builtins.list(map(fields.__getitem__, where))
            self._col_order = order
        for rec in stale:  # only live records: a destroyed one leaves the set
            i = bisect_left(order, rec.uid, key=_by_uid)
            if i < len(order) and order[i] is rec:
                fields[i] = None
        stale.clear()
        stamps = self._stamps
        for i in compress(range(len(fields)), map(is_, fields, repeat(None))):
            fields[i] = self._fields_of(order[i])
            stamps[i] = None

    def _infos(self, positions: builtins.list[int] | None) -> builtins.list[InterfaceInfo]:
        """The InterfaceInfo at ``positions`` of the columns (None: all), rebuilt if written.

        Columns up to date, lock held. Reads every timestamp in one ``map`` of
        ``unpack_from``; if none differs from the cached one (one list compare), the result is
        a copy of the cached entries. Otherwise only the entries whose timestamp changed are
        rebuilt: a ``Time`` from the unpacked pair and an InterfaceInfo from the record's
        field list with that Time in its last slot, one ``tuple.__new__`` each, and stored
        back at their positions. A returned entry never changes afterwards (a snapshot).
        """
        bufs = self._bufs
        old = self._stamps
        new: builtins.list[tuple[int, int] | None]
        if positions is None:
            new = builtins.list(map(_unpack_ts, bufs))
            if new == old:  # nothing written since the last listing
                return cast("builtins.list[InterfaceInfo]", self._cached[:])
            written = builtins.list(map(ne, new, old))
            self._stamps = new
            if all(written):  # the whole column is rebuilt, no positions to gather
                fields = cast("builtins.list[builtins.list[object]]", self._fields)
                times = map(_tuple_new, repeat(Time), new)
                _consume(map(setitem, fields, repeat(_TS_SLOT), times))
                self._cached = builtins.list(map(_tuple_new, repeat(InterfaceInfo), fields))
                return cast("builtins.list[InterfaceInfo]", self._cached[:])
            at = builtins.list(compress(range(len(new)), written))
        else:
            new = builtins.list(map(_unpack_ts, map(bufs.__getitem__, positions)))
            written = builtins.list(map(ne, new, map(old.__getitem__, positions)))
            at = builtins.list(compress(positions, written))
        stamps = builtins.list(compress(new, written))
        if positions is not None:
            _consume(map(old.__setitem__, at, stamps))
        fields = cast(
            "builtins.list[builtins.list[object]]", builtins.list(map(self._fields.__getitem__, at))
        )
        _consume(map(setitem, fields, repeat(_TS_SLOT), map(_tuple_new, repeat(Time), stamps)))
        cached = self._cached
        _consume(map(cached.__setitem__, at, map(_tuple_new, repeat(InterfaceInfo), fields)))
        if positions is None:
            return cast("builtins.list[InterfaceInfo]", cached[:])
        return cast(
            "builtins.list[InterfaceInfo]", builtins.list(map(cached.__getitem__, positions))
        )

    def _info_of(self, rec: SharedInterface) -> InterfaceInfo:
        """The InterfaceInfo of ``rec`` built now (the one-record lookup: no columns)."""
        fields = self._fields_of(rec)
        fields[_TS_SLOT] = _tuple_new(Time, _unpack_ts(rec.data))
        info: InterfaceInfo = _tuple_new(InterfaceInfo, fields)
        return info

    def list_all(self) -> list[InterfaceInfo]:
        """Every interface as an :class:`InterfaceInfo`, sorted by uid."""
        with self._lock:
            self._columns()
            return _without_gc_passes(self._infos, None, len(self._bufs))

    def _sorted(self) -> list[SharedInterface]:
        """Every record sorted by uid (lock held), brought up to date since the last call.

        A new list whenever records were created or destroyed since the last call (the
        listing's columns compare it by identity).
        """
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
        order = self._sorted()
        positions = self._positions(order, type_pattern, id_pattern)
        return order[:] if positions is None else [order[i] for i in positions]

    @staticmethod
    def _positions(
        order: builtins.list[SharedInterface], type_pattern: str, id_pattern: str
    ) -> builtins.list[int] | None:
        """Positions in ``order`` of the records matching the glob patterns; None: all."""
        type_ok = _matcher(type_pattern)
        id_ok = _matcher(id_pattern)
        if type_ok is None and id_ok is None:
            return None
        return [
            i
            for i, r in enumerate(order)
            if (type_ok is None or type_ok(r.type_name)) and (id_ok is None or id_ok(r.id))
        ]

    def list(self, type_pattern: str = "*", id_pattern: str = "*") -> list[InterfaceInfo]:
        """Interfaces whose type and id match the glob patterns, sorted by uid."""
        with self._lock:
            if _is_literal(type_pattern) and _is_literal(id_pattern):
                rec = self._ifaces.get(f"{type_pattern}::{id_pattern}")
                return [] if rec is None else [self._info_of(rec)]
            self._columns()
            positions = self._positions(self._order, type_pattern, id_pattern)
            count = len(self._bufs) if positions is None else len(positions)
            return _without_gc_passes(self._infos, positions, count)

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
