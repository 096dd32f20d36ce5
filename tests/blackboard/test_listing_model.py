"""Listings of the local blackboard against a model, under random open/close/write sequences.

``list_all()`` and ``list()`` keep cached entries in columns that follow the uid order and
rebuild only the entries whose timestamp changed, or whose writer or readers changed. This
state machine opens and closes writers and readers, writes (with automatic timestamps and
with explicit ones, repeated ones included, so a write can leave the timestamp as it was),
and lists with patterns in between. Every listing must equal the model's listing built from
scratch, and every listing taken earlier must still hold exactly what it held (snapshots).
"""

from __future__ import annotations

from fnmatch import fnmatchcase
from typing import Any

from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, invariant, precondition, rule

from fawkes.blackboard import InterfaceInfo, LocalBlackBoard
from fawkes.clock.time import Time
from fawkes.errors import WriterActiveError
from fawkes.interface import Interface, field


class ModelAInterface(Interface):
    """One int field."""

    n: int = field("int32", "a count")


class ModelBInterface(Interface):
    """One float field."""

    x: float = field("double", "a value")


CLASSES = {"ModelAInterface": ModelAInterface, "ModelBInterface": ModelBInterface}
IDS = ["a", "b", "a1", "c", "b2"]
OWNERS = ["w1", "w2", "r1", "r2"]
PATTERNS = [
    ("*", "*"),
    ("ModelAInterface", "*"),
    ("*", "a*"),
    ("Model?Interface", "?"),
    ("*B*", "[ab]*"),
    ("ModelAInterface", "a"),  # a literal uid: the direct lookup
    ("ModelBInterface", "zzz"),
]


def _frozen(listing: list[InterfaceInfo]) -> list[tuple[Any, ...]]:
    """The values of a listing (plain tuples of plain values), to compare later."""
    return [(*info[:-1], info.timestamp.sec, info.timestamp.usec) for info in listing]


class ListingMachine(RuleBasedStateMachine):
    """Random open/close/write/list sequences on one LocalBlackBoard."""

    def __init__(self) -> None:
        super().__init__()
        self.bb = LocalBlackBoard()
        self.instances: list[Interface] = []
        self.stamp: dict[str, Time] = {}  # uid -> timestamp of the shared data
        self.taken: list[tuple[list[InterfaceInfo], list[tuple[Any, ...]]]] = []

    def teardown(self) -> None:
        self.bb.close_all()

    # ------------------------------------------------------------------ the model

    def expected(self, type_pattern: str = "*", id_pattern: str = "*") -> list[tuple[Any, ...]]:
        by_uid: dict[str, list[Interface]] = {}
        for i in self.instances:
            by_uid.setdefault(i.uid(), []).append(i)
        rows = []
        for uid in sorted(by_uid):
            group = by_uid[uid]
            first = group[0]
            if not (
                fnmatchcase(first.type_name(), type_pattern) and fnmatchcase(first.id(), id_pattern)
            ):
                continue
            writers = [i for i in group if i.is_writer()]
            readers = [i for i in group if not i.is_writer()]
            cls = CLASSES[first.type_name()]
            ts = self.stamp.get(uid, Time(0, 0))
            rows.append(
                (
                    first.type_name(),
                    first.id(),
                    uid,
                    cls.hash(),
                    cls.hash_printable(),
                    first.mem_serial(),
                    bool(writers),
                    len(readers),
                    writers[0].owner() if writers else "",
                    tuple(r.owner() for r in readers),
                    ts.sec,
                    ts.usec,
                )
            )
        return rows

    def _forget_destroyed(self) -> None:
        live = {i.uid() for i in self.instances}
        for uid in [u for u in self.stamp if u not in live]:
            del self.stamp[uid]  # destroyed: a new interface of that uid starts at zero

    # ------------------------------------------------------------------ rules

    @rule(
        tname=st.sampled_from(sorted(CLASSES)),
        ident=st.sampled_from(IDS),
        owner=st.sampled_from(OWNERS),
    )
    def open_writer(self, tname: str, ident: str, owner: str) -> None:
        try:
            w = self.bb.open_for_writing(CLASSES[tname], ident, owner=owner)
        except WriterActiveError:
            assert any(i.is_writer() and i.uid() == f"{tname}::{ident}" for i in self.instances)
            return
        self.instances.append(w)

    @rule(
        tname=st.sampled_from(sorted(CLASSES)),
        ident=st.sampled_from(IDS),
        owner=st.sampled_from(OWNERS),
    )
    def open_reader(self, tname: str, ident: str, owner: str) -> None:
        self.instances.append(self.bb.open_for_reading(CLASSES[tname], ident, owner=owner))

    @precondition(lambda self: self.instances)
    @rule(data=st.data())
    def close(self, data: st.DataObject) -> None:
        iface = data.draw(st.sampled_from(self.instances))
        self.instances.remove(iface)
        iface.close()
        self._forget_destroyed()

    @precondition(lambda self: any(i.is_writer() for i in self.instances))
    @rule(data=st.data(), value=st.integers(0, 5), explicit=st.sampled_from([None, 0, 1, 2]))
    def write(self, data: st.DataObject, value: int, explicit: int | None) -> None:
        w: Any = data.draw(st.sampled_from([i for i in self.instances if i.is_writer()]))
        if isinstance(w, ModelAInterface):
            w.n = value
        else:
            w.x = float(value)
        if explicit is None:
            w.set_auto_timestamping(True)
        else:  # the same explicit stamp again leaves the shared timestamp as it was
            w.set_auto_timestamping(False)
            w.set_timestamp(Time(1_700_000_000 + explicit, 250_000 * explicit))
        w.write()
        self.stamp[w.uid()] = w.timestamp()

    @rule()
    def write_all(self) -> None:
        for w in [i for i in self.instances if i.is_writer()]:
            w.set_auto_timestamping(True)
            setattr(w, "n" if isinstance(w, ModelAInterface) else "x", 1)  # a setter: stamps
            w.write()
            self.stamp[w.uid()] = w.timestamp()

    @rule()
    def list_all(self) -> None:
        got = self.bb.list_all()
        assert all(type(i) is InterfaceInfo and type(i.timestamp) is Time for i in got)
        assert _frozen(got) == self.expected()
        self.taken.append((got, _frozen(got)))

    @rule(patterns=st.sampled_from(PATTERNS))
    def list_matching(self, patterns: tuple[str, str]) -> None:
        got = self.bb.list(*patterns)
        assert _frozen(got) == self.expected(*patterns)
        self.taken.append((got, _frozen(got)))

    @invariant()
    def earlier_listings_unchanged(self) -> None:
        for listing, values in self.taken[-20:]:
            assert _frozen(listing) == values


TestListingModel = ListingMachine.TestCase
TestListingModel.settings = settings(max_examples=150, stateful_step_count=40, deadline=None)
