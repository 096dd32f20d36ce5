"""Local blackboard figures P1, P2, P3, P10, P10big and P10open (SPEC §23).

Interface classes are loaded from the Fawkes XML corpus beside the repository
(``<repo>/../shared/fawkes-interfaces``) with :func:`fawkes.interface.load_xml`, so the
figures do not depend on the standard library package.

Baselines (measured in the same run, interleaved round by round with the subject):

- P1, P2, P3, P10open: the Python floor — one ``threading.Lock`` round trip plus a
  ``memoryview`` slice copy of the same byte count as the data block involved (400 B for
  Position3DInterface, 24 B for SetTestIntMessage, 64 B for TestInterface).
- P10, P10big: building a list of 10 000 (100 000) frozen dataclasses with the fields of
  ``InterfaceInfo`` (the result type ``list_all`` had until issue 18) by keyword from
  precomputed values. A fixed reference, independent of the current result type, so the
  ratio stays comparable between runs and versions.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench.harness import (
    Benchmark,
    Context,
    Measurement,
    Target,
    compare,
    floor_loop,
    time_rounds,
)
from fawkes.blackboard import InterfaceInfo, LocalBlackBoard
from fawkes.clock.time import Time
from fawkes.interface import Interface, load_xml

__all__ = ["BENCHMARKS"]

CORPUS = Path(__file__).resolve().parents[1] / ".." / "shared" / "fawkes-interfaces"
N_INTERFACES = 10_000
N_BIG = 100_000

_classes: dict[str, type[Interface]] = {}


@dataclass(frozen=True)
class _FrozenInfo:
    """The former ``InterfaceInfo`` (a frozen dataclass): the fixed baseline of P10."""

    type: str
    id: str
    uid: str
    hash: bytes
    hash_printable: str
    mem_serial: int
    has_writer: bool
    num_readers: int
    writer: str
    readers: tuple[str, ...]
    timestamp: Time


def _cls(name: str) -> type[Interface]:
    """The interface class ``name`` loaded (once) from the corpus XML."""
    cls = _classes.get(name)
    if cls is None:
        cls = load_xml(CORPUS / f"{name}.xml")
        _classes[name] = cls
    return cls


def _field_offset(cls: type[Interface], name: str, value: Any) -> int:
    """Byte offset of the first byte that setting ``name`` to ``value`` changes."""
    probe: Any = cls()
    before = probe.to_bytes()
    setattr(probe, name, value)
    after = probe.to_bytes()
    return next(i for i, (a, b) in enumerate(zip(before, after, strict=True)) if a != b)


# ====================================================================== P1


def _p1(ctx: Context) -> Measurement:
    cls = _cls("Position3DInterface")
    bb = LocalBlackBoard()
    try:
        w: Any = bb.open_for_writing(cls, "bench", owner="bench")

        def subject(n: int) -> None:
            for i in range(n):
                w.visibility_history = i
                w.write()

        c = compare(ctx, subject, floor_loop(cls.data_size()))
    finally:
        bb.close_all()
    return Measurement(
        value=c.value,
        baseline=c.baseline,
        baseline_name=f"floor: lock + {cls.data_size()} B memoryview copy",
        extra=c.extras(),
    )


# ====================================================================== P2


def _p2(ctx: Context) -> Measurement:
    cls = _cls("Position3DInterface")
    size = cls.data_size()
    off = _field_offset(cls, "visibility_history", 1)
    bb = LocalBlackBoard()
    try:
        w: Any = bb.open_for_writing(cls, "bench", owner="bench-writer")
        r: Any = bb.open_for_reading(cls, "bench", owner="bench-reader")
        w.visibility_history = 7
        w.write()
        # The shared block itself: each operation changes one byte of it first (a stand-in
        # for a writer's publish that costs one bytearray store), so every read() takes the
        # full path (compare, timestamp check, copy). The floor stores a byte the same way.
        shared: bytearray = r._m.data

        def subject(n: int) -> None:
            for i in range(n):
                shared[off] = i & 0xFF
                r.read()
                r.visibility_history  # noqa: B018 - the field get is the measured operation

        def unchanged(n: int) -> None:
            for _ in range(n):
                r.read()
                r.visibility_history  # noqa: B018

        c = compare(ctx, subject, floor_loop(size, poke=off))
        c_same = compare(ctx, unchanged, floor_loop(size))
    finally:
        bb.close_all()
    return Measurement(
        value=c.value,
        baseline=c.baseline,
        baseline_name=f"floor: byte store + lock + {size} B memoryview copy",
        extra={
            **c.extras(),
            "unchanged": c_same.value,
            "unchanged_ratio": c_same.value / c_same.baseline,
        },
    )


# ====================================================================== P3


def _p3(ctx: Context) -> Measurement:
    cls: Any = _cls("TestInterface")
    msg_cls = cls.SetTestIntMessage
    bb = LocalBlackBoard()
    try:
        w: Any = bb.open_for_writing(cls, "bench", owner="bench-writer")
        r: Any = bb.open_for_reading(cls, "bench", owner="bench-reader")

        def subject(n: int) -> None:
            enqueue = r.msgq_enqueue
            pop = w.msgq_pop
            for i in range(n):
                enqueue(msg_cls(test_int=i))
                pop()

        c = compare(ctx, subject, floor_loop(msg_cls.data_size()))
        leftover = w.msgq_size()
    finally:
        bb.close_all()
    if leftover:
        raise RuntimeError(f"P3: {leftover} messages left in the queue")
    return Measurement(
        value=c.value,
        baseline=c.baseline,
        baseline_name=f"floor: lock + {msg_cls.data_size()} B memoryview copy",
        extra=c.extras(),
    )


# ====================================================================== P10 / P10open


def _many(n: int = N_INTERFACES) -> Iterator[tuple[LocalBlackBoard, list[Any]]]:
    """A blackboard with ``n`` TestInterfaces ``t000000``.. open, one writer each."""
    cls = _cls("TestInterface")
    bb = LocalBlackBoard()
    writers: list[Any] = [bb.open_for_writing(cls, f"t{i:06d}", owner="bench") for i in range(n)]
    yield bb, writers
    bb.close_all()


def _write_all(writers: list[Any], k: int) -> None:
    for w in writers:
        w.test_int = k
        w.write()


def _p10(ctx: Context) -> Measurement:
    bb, writers = ctx.fixture("many_interfaces", _many)
    return _list_all_figure(ctx, bb, writers, "P10")


def _p10big(ctx: Context) -> Measurement:
    n = ctx.scale(N_BIG, N_INTERFACES // 2)
    gen = _many(n)
    bb, writers = next(gen)
    try:
        return _list_all_figure(ctx, bb, writers, "P10big")
    finally:
        writers.clear()
        for _ in gen:  # closes every instance
            pass


def _list_all_figure(
    ctx: Context, bb: LocalBlackBoard, writers: list[Any], ident: str
) -> Measurement:
    """``list_all()`` of the interfaces of ``writers``, each written since the last listing."""
    count = len(writers)
    listed: list[list[InterfaceInfo]] = [bb.list_all()]
    if len(listed[0]) != count:
        raise RuntimeError(f"{ident}: list_all() does not list the {count} interfaces")
    cls = _cls("TestInterface")
    hash_ = cls.hash()
    hp = cls.hash_printable()
    tname = cls.type_name()
    ts = Time(1, 2)
    rows = [(w.id(), w.uid(), w.mem_serial()) for w in writers]

    def subject(_n: int) -> None:
        listed.append(bb.list_all())

    def baseline(_n: int) -> None:
        [
            _FrozenInfo(
                type=tname,
                id=ident,
                uid=uid,
                hash=hash_,
                hash_printable=hp,
                mem_serial=ms,
                has_writer=True,
                num_readers=0,
                writer="bench",
                readers=(),
                timestamp=ts,
            )
            for ident, uid, ms in rows
        ]

    # Cold: every interface was written since the previous listing (no cached entries).
    cold: list[float] = []
    base: list[float] = []
    for k in range(ctx.rounds):
        _write_all(writers, k + 1)
        (s,), (b,) = time_rounds([subject, baseline], 1, 1)
        cold.append(s / 1e3)
        base.append(b / 1e3)
        before, after = listed[-2:]
        if any(x is y or x.timestamp == y.timestamp for x, y in zip(before, after, strict=True)):
            raise RuntimeError(f"{ident}: an interface was not re-written between two listings")
        del listed[:-1]
    # Warm: nothing changed since the previous listing.
    (warm,) = time_rounds([subject], 1, ctx.rounds, warmup=1)
    value = statistics.median(cold)
    return Measurement(
        value=value,
        baseline=statistics.median(base),
        baseline_name=f"{count} frozen-dataclass constructions (the former InterfaceInfo)",
        extra={
            "best": min(cold),
            "warm": statistics.median(warm) / 1e3,
            "interfaces": count,
        },
    )


def _p10open(ctx: Context) -> Measurement:
    bb, _writers = ctx.fixture("many_interfaces", _many)
    cls = _cls("TestInterface")

    def subject(n: int) -> None:
        open_ = bb.open_for_reading
        close = bb.close
        for _ in range(n):
            close(open_(cls, "extra", owner="bench"))

    c = compare(ctx, subject, floor_loop(cls.data_size()))
    if len(bb.list_all()) != N_INTERFACES:
        raise RuntimeError("P10open: the extra interface was not destroyed")
    return Measurement(
        value=c.value,
        baseline=c.baseline,
        baseline_name=f"floor: lock + {cls.data_size()} B memoryview copy",
        extra={**c.extras(), "interfaces": N_INTERFACES},
    )


BENCHMARKS = [
    Benchmark(
        id="P1",
        figure="set one field + write(), Position3DInterface, no listeners",
        unit="us",
        target=Target(max_value=1.0, max_ratio=4.0),
        run=_p1,
    ),
    Benchmark(
        id="P2",
        figure="read() + one field get, Position3DInterface (shared block changed)",
        unit="us",
        target=Target(max_value=0.6),
        run=_p2,
    ),
    Benchmark(
        id="P3",
        figure="msgq_enqueue(new SetTestIntMessage) + writer msgq_pop",
        unit="us",
        target=Target(max_value=3.0, reference="C++ Fawkes: 4.3 us"),
        run=_p3,
    ),
    Benchmark(
        id="P10",
        figure="list_all() with 10 000 interfaces open (all written since last list)",
        unit="us",
        target=Target(max_value=10_000.0),
        run=_p10,
    ),
    Benchmark(
        id="P10big",
        figure="list_all() with 100 000 interfaces open (all written since last list)",
        unit="us",
        target=Target(max_value=100_000.0),
        run=_p10big,
    ),
    Benchmark(
        id="P10open",
        figure="open_for_reading + close of one more interface, 10 000 open",
        unit="us",
        target=Target(max_value=20.0),
        run=_p10open,
    ),
]
