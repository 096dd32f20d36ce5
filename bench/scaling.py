"""How cost grows with the work (``make bench-scaling``, ``bench/run.py --scaling``).

Series of SPEC §23 / issue 18 measured here (each point the median of rounds, with the
Python floor of the same data size measured in the same rounds):

- write + notify with 0/1/10/100 readers and with 0/1/10/100 data listeners;
- ``read()`` and ``write()`` of data blocks of 64 B, 1 KiB, 16 KiB and 64 KiB;
- ``list_all()``, ``list("Test*", "*")`` and open+close of one reader with 100 … 100 000
  interfaces;
- one main-loop iteration with 1, 2, 5, 10, 20 no-op threads per hook (10 hooks), threaded
  and inline executor;
- remote (Zenoh, loopback, a child process writes): update latency p50/p99 and updates/s
  per reader with 1, 4, 16 remote readers of one writer, and with 1, 10, 100 interfaces
  written at 100 Hz each.

:func:`plot` draws each series as a PNG (``make bench-scaling`` writes them to
``docs/images/``).

Each series ends with a least-squares line ``a + b per unit`` (the complexity seen). This
module has no ``BENCHMARKS`` list: its points are not SPEC figures with targets.
"""

from __future__ import annotations

import re
import statistics
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench.bb_local import _cls, _many
from bench.harness import Context, compare, floor_loop, percentile
from fawkes.blackboard import BlackBoardInterfaceListener, LocalBlackBoard
from fawkes.interface import Interface, load_xml

__all__ = ["Point", "Series", "markdown", "plot", "run_scaling"]

_perf = time.perf_counter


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
    measure: str = "us"  # what a point's value is in ("us", "updates/s")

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
        return f"{a:.3g} {self.measure} + {b:.3g} {self.measure} per {self.unit}"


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


def _mainloop_series(ctx: Context) -> list[Series]:
    """Main-loop iteration time vs threads per hook, threaded and inline (10 hooks)."""
    from fawkes import Application
    from fawkes.aspect import BlockedTimingAspect, WakeupHook
    from fawkes.config import Configuration
    from fawkes.core import Thread

    class NoOp(Thread, BlockedTimingAspect):
        def loop(self) -> None:
            pass

    out: list[Series] = []
    for executor in ("threaded", "inline"):
        points: list[Point] = []
        for k in (1, 2, 5, 10, 20):
            cfg = Configuration()
            cfg.set_string("/fawkes/mainapp/executor", executor)
            cfg.set_uint("/fawkes/mainapp/desired_loop_time", 0)
            cfg.set_bool("/fawkes/mainapp/enable_looptime_warnings", False)
            cfg.set_string("/fawkes/logging/level", "warn")
            app = Application(cfg)
            try:
                threads: list[Thread] = []
                for hook in WakeupHook:
                    for i in range(k):
                        t = NoOp(f"s-{hook.name.lower()}-{i}")
                        t.wakeup_hook = hook
                        threads.append(t)
                app.thread_manager.add(threads)
                iterate = app.mainloop.iterate

                def loop(n: int, iterate: Callable[[], None] = iterate) -> None:
                    for _ in range(n):
                        iterate()

                loop(ctx.scale(50, 5))  # warm-up
                rounds = []
                for _ in range(ctx.rounds):
                    t0 = time.perf_counter_ns()
                    loop(ctx.scale(50, 5))
                    rounds.append((time.perf_counter_ns() - t0) / 1e3 / ctx.scale(50, 5))
                points.append(Point(k * len(WakeupHook), statistics.median(rounds), None))
            finally:
                app.stop()
        out.append(
            Series(
                f"main loop iteration ({executor}) vs threads (10 hooks)",
                "threads",
                "thread",
                tuple(points),
            )
        )
    return out


def _remote_series(ctx: Context) -> list[Series]:
    """Remote readers over Zenoh (loopback, a child process writes; bench.net's pair).

    Latency: the child's writer stamps ``translation[0]`` with ``perf_counter()`` (one clock
    for both processes) and writes at about 1 kHz; each remote reader's data listener takes
    the time on entry. Throughput: the child writes as fast as it can; each reader counts.
    With many interfaces, the child writes each of them at 100 Hz for a while.
    """
    from bench.net import INSTANCE, _listener, _Pair
    from fawkes.interfaces import Position3DInterface
    from fawkes.net import RemoteBlackBoard

    pair = _Pair(ctx.quick)
    bbs: list[Any] = [pair.bb]
    lock = threading.Lock()
    p50s: list[Point] = []
    p99s: list[Point] = []
    rates: list[Point] = []
    m_rates: list[Point] = []
    m_p50s: list[Point] = []
    m_p99s: list[Point] = []

    def attach(bb: Any, ids: list[str], on: Callable[[Any], None]) -> Callable[[], None]:
        rs = [bb.open_for_reading(Position3DInterface, i, owner="bench-scaling") for i in ids]
        lst = _listener(on)
        for r in rs:
            lst.bbil_add_data_interface(r)
        bb.register_listener(lst)

        def detach() -> None:
            bb.unregister_listener(lst)
            for r in rs:
                bb.close(r)

        return detach

    try:
        for k in (1, 4, 16):
            while len(bbs) < k:
                bbs.append(RemoteBlackBoard(f"tcp/127.0.0.1:{pair.port}", INSTANCE, timeout=10.0))
            lat: list[float] = []
            arrivals: list[list[float]] = [[] for _ in range(k)]
            mode = ["latency"]

            def on_update(
                iface: Any,
                i: int,
                lat: list[float] = lat,
                arrivals: list[list[float]] = arrivals,
                mode: list[str] = mode,
            ) -> None:
                t1 = _perf()
                if mode[0] == "latency":
                    iface.read()
                    with lock:
                        lat.append((t1 - iface.get_element("translation", 0)) * 1e6)
                else:
                    arrivals[i].append(t1)

            detach = [attach(bbs[i], ["Bench"], lambda f, i=i: on_update(f, i)) for i in range(k)]
            try:
                time.sleep(0.3)  # the subscriptions reach the child
                pair.command("p7", ctx.scale(100, 10))
                lat.clear()
                pair.command("p7", ctx.scale(1000, 100))
                time.sleep(0.05)
                mode[0] = "rate"
                pair.command("p9", ctx.scale(20_000, 2000))
                time.sleep(0.3)
            finally:
                for d in detach:
                    d()
            per_reader = [
                (len(a) - 1) / (a[-1] - a[0]) for a in arrivals if len(a) > 1 and a[-1] > a[0]
            ]
            p50s.append(Point(k, statistics.median(lat), None))
            p99s.append(Point(k, percentile(lat, 99), None))
            rates.append(Point(k, statistics.median(per_reader) if per_reader else 0.0, None))
        seconds = 0.5 if ctx.quick else 2.0
        for m in (1, 10, 100):
            pair.command("open", m)
            lat = []
            got = [0]

            def on_multi(iface: Any, lat: list[float] = lat, got: list[int] = got) -> None:
                t1 = _perf()
                iface.read()
                with lock:
                    got[0] += 1
                    lat.append((t1 - iface.get_element("translation", 0)) * 1e6)

            detach1 = attach(pair.bb, [f"Multi{i}" for i in range(m)], on_multi)
            try:
                time.sleep(0.3)
                pair.command("multi", m, 0.2)  # warm-up
                time.sleep(0.05)
                with lock:
                    lat.clear()
                    got[0] = 0
                pair.command("multi", m, seconds, timeout=seconds + 60)
                time.sleep(0.1)
            finally:
                detach1()
            m_rates.append(Point(m, got[0] / seconds, None))
            m_p50s.append(Point(m, statistics.median(lat), None))
            m_p99s.append(Point(m, percentile(lat, 99), None))
    finally:
        for bb in bbs[1:]:
            bb.close()
        pair.close()
    v, vi = "remote readers", "interfaces"
    return [
        Series("remote update latency p50 vs remote readers (Zenoh)", v, "reader", tuple(p50s)),
        Series("remote update latency p99 vs remote readers (Zenoh)", v, "reader", tuple(p99s)),
        Series(
            "remote updates/s per reader vs remote readers (writer at full speed)",
            v,
            "reader",
            tuple(rates),
            "updates/s",
        ),
        Series(
            "remote updates/s received vs interfaces written at 100 Hz each",
            vi,
            "interface",
            tuple(m_rates),
            "updates/s",
        ),
        Series("remote latency p50 vs interfaces at 100 Hz each", vi, "interface", tuple(m_p50s)),
        Series("remote latency p99 vs interfaces at 100 Hz each", vi, "interface", tuple(m_p99s)),
    ]


def run_scaling(ctx: Context, progress: Callable[[str], None] = print) -> list[Series]:
    """Measure every series of this module."""
    out: list[Series] = []
    parts: list[Callable[[], list[Series]]] = [
        lambda: [_fanout(ctx, False)],
        lambda: [_fanout(ctx, True)],
        lambda: _sizes(ctx),
        lambda: _counts(ctx),
        lambda: _mainloop_series(ctx),
        lambda: _remote_series(ctx),
    ]
    for part in parts:
        for s in part():
            progress(f"{s.name}: {s.complexity()}")
            out.append(s)
    return out


def plot(series: list[Series], directory: Path) -> list[Path]:
    """One PNG per series into ``directory`` (log-log where x spans decades); returns them.

    Needs matplotlib (the ``dev`` extra); drawn off-screen (Agg).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    for s in series:
        xs = [p.x for p in s.points]
        fig, ax = plt.subplots(figsize=(5.5, 3.6), dpi=100)
        ax.plot(xs, [p.value for p in s.points], "o-", label="measured")
        if any(p.floor is not None for p in s.points):
            ax.plot(xs, [p.floor or 0.0 for p in s.points], "s--", label="floor (same run)")
        if xs and min(xs) > 0 and max(xs) / min(xs) >= 100:
            ax.set_xscale("log")
            ax.set_yscale("log")
        ax.set_xlabel(s.variable)
        ax.set_ylabel("µs" if s.measure == "us" else s.measure)
        ax.set_title(s.name, fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, title=s.complexity(), title_fontsize=7)
        fig.tight_layout()
        slug = re.sub(r"[^a-z0-9]+", "-", s.name.lower()).strip("-")
        path = directory / f"scaling-{slug}.png"
        fig.savefig(path)
        plt.close(fig)
        files.append(path)
    return files


def markdown(series: list[Series]) -> str:
    """The series as Markdown tables (one per series, floor alongside) with their fits."""
    lines: list[str] = []
    for s in series:
        lines += [f"**{s.name}** — seen: {s.complexity()}", ""]
        m = "µs" if s.measure == "us" else s.measure
        lines += [f"| {s.variable} | {m} | floor {m} | ratio |", "|---:|---:|---:|---:|"]
        for p in s.points:
            floor = f"{p.floor:.3g}" if p.floor is not None else "-"
            ratio = f"{p.value / p.floor:.2f}" if p.floor else "-"
            value = f"{p.value:.3g}" if p.value < 1000 else f"{p.value:,.0f}"
            lines.append(f"| {p.x:,} | {value} | {floor} | {ratio} |")
        lines.append("")
    return "\n".join(lines)
