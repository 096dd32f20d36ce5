"""How cost grows with the work (``make bench-scaling``, ``bench/run.py --scaling``).

Series of SPEC §23 / issue 18 measured here (each point the median of rounds, with the
Python floor of the same data size measured in the same rounds):

- write + notify with 0/1/10/100 readers and with 0/1/10/100 data listeners;
- ``read()`` and ``write()`` of data blocks of 64 B, 1 KiB, 16 KiB and 64 KiB;
- ``list_all()``, ``list("Test*", "*")`` and open+close of one reader with 100 … 100 000
  interfaces.

Each series ends with a least-squares line ``a + b per unit`` (the complexity seen). This
module has no ``BENCHMARKS`` list: its points are not SPEC figures with targets.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from bench.bb_local import _cls, _many
from bench.harness import Context, compare, floor_loop
from fawkes.blackboard import BlackBoardInterfaceListener, LocalBlackBoard
from fawkes.interface import Interface, load_xml

__all__ = ["Point", "Series", "markdown", "run_scaling"]


@dataclass(frozen=True)
class Point:
    """One measured point: ``x`` units of work cost ``value`` µs (floor ``floor`` µs)."""

    x: int
    value: float
    floor: float | None


@dataclass(frozen=True)
class Series:
    """A named series of points over one variable, with its fitted line."""

    name: str
    variable: str
    unit: str
    points: tuple[Point, ...]

    def fit(self) -> tuple[float, float]:
        """Least-squares ``(a, b)`` of ``value = a + b * x``."""
        xs = [float(p.x) for p in self.points]
        ys = [p.value for p in self.points]
        if len(xs) < 2:
            return (ys[0] if ys else 0.0, 0.0)
        b, a = statistics.linear_regression(xs, ys)
        return a, b

    def complexity(self) -> str:
        """The fitted line in words (``"0.8 us + 0.12 us per listener"``)."""
        a, b = self.fit()
        return f"{a:.3g} us + {b:.3g} us per {self.unit}"


class _Sink(BlackBoardInterfaceListener):
    """A data listener that only counts its events (the cost is the fan-out itself)."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.events = 0

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        self.events += 1

    def bb_interface_data_changed(self, iface: Interface) -> None:
        self.events += 1


def _write_loop(w: Any) -> Callable[[int], None]:
    def loop(n: int) -> None:
        for i in range(n):
            w.test_int = i
            w.write()

    return loop


def _fanout(ctx: Context, listeners: bool) -> Series:
    cls = _cls("TestInterface")
    points: list[Point] = []
    for k in (0, 1, 10, 100):
        bb = LocalBlackBoard()
        try:
            w: Any = bb.open_for_writing(cls, "s", owner="w")
            readers = [bb.open_for_reading(cls, "s", owner=f"r{i}") for i in range(k)]
            sinks: list[_Sink] = []
            if listeners:
                for i in range(k):
                    sink = _Sink(f"l{i}")
                    sink.bbil_add_data_interface(readers[i])
                    bb.register_listener(sink)
                    sinks.append(sink)
            c = compare(ctx, _write_loop(w), floor_loop(cls.data_size()))
            if listeners and k and sinks[-1].events == 0:
                raise RuntimeError("scaling: a data listener got no event")
            points.append(Point(k, c.value, c.baseline))
        finally:
            bb.close_all()
    what = "data listeners" if listeners else "readers (no listeners)"
    return Series(
        f"write + notify vs {what}", "count", "listener" if listeners else "reader", tuple(points)
    )


def _blob(size: int) -> type[Interface]:
    """An interface whose data block is ``size`` bytes (16 B timestamp + a byte array)."""
    xml = (
        f'<interface name="Blob{size}"><data><comment>c</comment>'
        f'<field type="byte" length="{size - 16}" name="payload">p</field>'
        f"</data></interface>"
    ).encode()
    cls = load_xml(xml)
    if cls.data_size() != size:
        raise RuntimeError(f"scaling: Blob{size} has {cls.data_size()} B, not {size}")
    return cls


def _size_points(ctx: Context, size: int) -> tuple[Point, Point]:
    """(write, read) of a ``size``-byte block against the floor of that size."""
    cls = _blob(size)
    bb = LocalBlackBoard()
    try:
        w: Any = bb.open_for_writing(cls, "s", owner="w")
        r: Any = bb.open_for_reading(cls, "s", owner="r")
        shared: bytearray = r._m.data

        def write(n: int) -> None:
            for i in range(n):
                w.set_element("payload", 0, i & 0x7F)
                w.write()

        def read(n: int) -> None:
            for i in range(n):
                shared[20] = i & 0xFF  # the block changed: read() copies it
                r.read()

        cw = compare(ctx, write, floor_loop(size))
        cr = compare(ctx, read, floor_loop(size, poke=20))
    finally:
        bb.close_all()
    return Point(size, cw.value, cw.baseline), Point(size, cr.value, cr.baseline)


def _sizes(ctx: Context) -> list[Series]:
    pts = [_size_points(ctx, size) for size in (64, 1024, 16 * 1024, 64 * 1024)]
    return [
        Series("set one element + write() vs data size", "bytes", "byte", tuple(p[0] for p in pts)),
        Series("read() (block changed) vs data size", "bytes", "byte", tuple(p[1] for p in pts)),
    ]


def _count_points(ctx: Context, n: int) -> tuple[Point, Point, Point]:
    """(cold list_all, list with a glob, open+close) with ``n`` interfaces open."""
    cls = _cls("TestInterface")
    gen: Iterator[tuple[LocalBlackBoard, list[Any]]] = _many(n)
    bb, writers = next(gen)
    try:
        cold: list[float] = []
        for _ in range(ctx.rounds):
            for w in writers:
                w.test_int += 1
                w.write()
            t0 = time.perf_counter_ns()
            bb.list_all()
            cold.append((time.perf_counter_ns() - t0) / 1e3)
        globbed: list[float] = []
        for _ in range(ctx.rounds):
            t0 = time.perf_counter_ns()
            bb.list("Test*", "*")
            globbed.append((time.perf_counter_ns() - t0) / 1e3)

        def open_close(k: int) -> None:
            for _ in range(k):
                bb.close(bb.open_for_reading(cls, "extra", owner="bench"))

        c = compare(ctx, open_close, floor_loop(cls.data_size()))
    finally:
        writers.clear()
        for _ in gen:
            pass
    return (
        Point(n, statistics.median(cold), None),
        Point(n, statistics.median(globbed), None),
        Point(n, c.value, c.baseline),
    )


def _counts(ctx: Context) -> list[Series]:
    counts = (100, 1000, 10_000) if ctx.quick else (100, 1000, 10_000, 100_000)
    pts = [_count_points(ctx, n) for n in counts]
    return [
        Series(
            "list_all() (all written since last list) vs interfaces",
            "count",
            "interface",
            tuple(p[0] for p in pts),
        ),
        Series(
            'list("Test*", "*") (unchanged) vs interfaces',
            "count",
            "interface",
            tuple(p[1] for p in pts),
        ),
        Series(
            "open_for_reading + close of one more vs interfaces",
            "count",
            "interface",
            tuple(p[2] for p in pts),
        ),
    ]


def run_scaling(ctx: Context, progress: Callable[[str], None] = print) -> list[Series]:
    """Measure every series of this module."""
    out: list[Series] = []
    parts: list[Callable[[], list[Series]]] = [
        lambda: [_fanout(ctx, False)],
        lambda: [_fanout(ctx, True)],
        lambda: _sizes(ctx),
        lambda: _counts(ctx),
    ]
    for part in parts:
        for s in part():
            progress(f"{s.name}: {s.complexity()}")
            out.append(s)
    return out


def markdown(series: list[Series]) -> str:
    """The series as Markdown tables (one per series, floor alongside) with their fits."""
    lines: list[str] = []
    for s in series:
        lines += [f"**{s.name}** — seen: {s.complexity()}", ""]
        lines += [f"| {s.variable} | µs | floor µs | ratio |", "|---:|---:|---:|---:|"]
        for p in s.points:
            floor = f"{p.floor:.3g}" if p.floor is not None else "-"
            ratio = f"{p.value / p.floor:.2f}" if p.floor else "-"
            lines.append(f"| {p.x:,} | {p.value:.3g} | {floor} | {ratio} |")
        lines.append("")
    return "\n".join(lines)
