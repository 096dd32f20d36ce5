"""The benchmark registry and timing helpers shared by every benchmark module.

A benchmark module is a file ``bench/<name>.py`` (not starting with ``_``) with a top-level
``BENCHMARKS: list[Benchmark]``. Each :class:`Benchmark` names its figure (``id``, text, unit,
:class:`Target`) and a ``run(ctx)`` callable that measures it and returns a
:class:`Measurement` (value, in-run baseline, optional p99). ``bench/run.py`` turns
measurements into :class:`Result` rows (ratio, verdict) for the table and the JSON file.

Timing rules (SPEC §23): each figure is the **median over rounds** of the per-operation time
of one round of ``n`` operations, measured with :func:`time.perf_counter_ns` after a warm-up,
with the garbage collector off during the timed section. The baseline is measured in the same
run, **interleaved round by round** with the subject (:func:`compare`), so both see the same
machine noise.
"""

from __future__ import annotations

import gc
import math
import statistics
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

__all__ = [
    "Benchmark",
    "Comparison",
    "Context",
    "Measurement",
    "Result",
    "Target",
    "calibrate",
    "compare",
    "floor_loop",
    "percentile",
    "time_each",
    "time_rounds",
]

T = TypeVar("T")

#: A timed loop: ``loop(n)`` performs the operation ``n`` times.
Loop = Callable[[int], object]

_NS_PER_UNIT = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}


@dataclass(frozen=True)
class Target:
    """The goal a figure is judged against (all given bounds must hold).

    Attributes:
        max_value: The value must be at most this (in the benchmark's unit).
        min_value: The value must be at least this (throughput figures).
        max_ratio: ``ratio`` (value / baseline) must be at most this.
        max_p99: The 99th percentile must be at most this (in the benchmark's unit).
        reference: A comparison shown with the target, e.g. ``"C++ Fawkes: 4.3 us"``.
        min_ratio: ``ratio`` must be at least this (throughput against its baseline).
        or_max_ratio: With ``max_value``: that bound also holds when ``ratio`` is at most
            this (P6: p99 <= 1000 us *or* <= 0.5x the plain-thread baseline of the run).
    """

    max_value: float | None = None
    min_value: float | None = None
    max_ratio: float | None = None
    max_p99: float | None = None
    reference: str = ""
    or_max_ratio: float | None = None
    min_ratio: float | None = None

    def describe(self, unit: str) -> str:
        """The target as text, e.g. ``"<= 1.0 us, <= 4x baseline"``."""
        parts: list[str] = []
        if self.max_value is not None:
            alt = f" or ratio <= {self.or_max_ratio:g}" if self.or_max_ratio is not None else ""
            parts.append(f"<= {self.max_value:g} {unit}{alt}")
        if self.min_value is not None:
            parts.append(f">= {self.min_value:g} {unit}")
        if self.max_ratio is not None:
            parts.append(f"ratio <= {self.max_ratio:g}")
        if self.min_ratio is not None:
            parts.append(f"ratio >= {self.min_ratio:g}")
        if self.max_p99 is not None:
            parts.append(f"p99 <= {self.max_p99:g} {unit}")
        if self.reference:
            parts.append(f"({self.reference})")
        return ", ".join(parts) or "-"

    def met_by(self, value: float, ratio: float | None, p99: float | None) -> bool:
        """True if every bound of this target holds for the measured figures."""
        if self.max_value is not None and not value <= self.max_value:
            alt = self.or_max_ratio
            if alt is None or ratio is None or not ratio <= alt:
                return False
        if self.min_value is not None and not value >= self.min_value:
            return False
        if self.max_ratio is not None and (ratio is None or not ratio <= self.max_ratio):
            return False
        if self.min_ratio is not None and (ratio is None or not ratio >= self.min_ratio):
            return False
        return self.max_p99 is None or (p99 is not None and p99 <= self.max_p99)


@dataclass(frozen=True)
class Measurement:
    """What a benchmark's ``run(ctx)`` measured (values in the benchmark's unit).

    Attributes:
        value: The figure (a median, or a rate for throughput figures).
        baseline: The in-run baseline in the same unit, or None if the figure has none.
        baseline_name: What the baseline is (``"floor: lock + 400 B memoryview copy"``).
        p99: The 99th percentile, where the figure asks for one.
        ratio: Overrides ``value / baseline`` when the figure defines its ratio otherwise.
        extra: Further figures written to the JSON row and printed (``{"warm": 120.5}``).
    """

    value: float
    baseline: float | None = None
    baseline_name: str = ""
    p99: float | None = None
    ratio: float | None = None
    extra: dict[str, float | int | str] = field(default_factory=dict)


@dataclass(frozen=True)
class Benchmark:
    """One registered figure.

    Attributes:
        id: The SPEC §23 id (``"P1"``, ``"P10open"``).
        figure: What is measured, in a few words.
        unit: The unit of ``value`` (``"us"``, ``"ms"``, ``"updates/s"``, ...).
        target: The SPEC target.
        run: Measures the figure; may use ``ctx.fixture`` for set-up shared with others.
    """

    id: str
    figure: str
    unit: str
    target: Target
    run: Callable[[Context], Measurement]


@dataclass(frozen=True)
class Result:
    """One row of the results table and of ``.bench/results.json``."""

    id: str
    figure: str
    value: float
    unit: str
    baseline: float | None
    ratio: float | None
    target: str
    verdict: str
    baseline_name: str = ""
    p99: float | None = None
    extra: dict[str, float | int | str] = field(default_factory=dict)
    quick: bool = False
    measured_at: str = ""
    #: True for throughput figures (a ``min_value`` target): a larger value/ratio is better.
    higher_is_better: bool = False

    @classmethod
    def of(cls, bench: Benchmark, m: Measurement, quick: bool) -> Result:
        """The row for measurement ``m`` of ``bench`` (ratio and verdict computed)."""
        ratio = m.ratio
        if ratio is None and m.baseline is not None and m.baseline > 0:
            ratio = m.value / m.baseline
        met = bench.target.met_by(m.value, ratio, m.p99)
        return cls(
            id=bench.id,
            figure=bench.figure,
            value=m.value,
            unit=bench.unit,
            baseline=m.baseline,
            ratio=ratio,
            target=bench.target.describe(bench.unit),
            verdict="meets" if met else "misses",
            baseline_name=m.baseline_name,
            p99=m.p99,
            extra=dict(m.extra),
            quick=quick,
            measured_at=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            higher_is_better=bench.target.min_value is not None and bench.target.max_value is None,
        )

    def to_json(self) -> dict[str, Any]:
        """The JSON object of this row (the five SPEC keys first)."""
        row: dict[str, Any] = {
            "id": self.id,
            "value": self.value,
            "unit": self.unit,
            "baseline": self.baseline,
            "ratio": self.ratio,
            "figure": self.figure,
            "target": self.target,
            "verdict": self.verdict,
            "baseline_name": self.baseline_name,
            "p99": self.p99,
            "quick": self.quick,
            "measured_at": self.measured_at,
        }
        row.update(self.extra)
        return row


class Context:
    """What a benchmark run hands to every ``run(ctx)``: mode, sizes and shared fixtures.

    Args:
        quick: Fewer rounds and shorter rounds (the smoke test); figures are not meaningful.
    """

    def __init__(self, quick: bool = False) -> None:
        self.quick = quick
        #: Timed rounds per figure; the figure is the median of the rounds.
        self.rounds = 3 if quick else 11
        #: Aimed-for duration of one timed round (see :func:`calibrate`).
        self.round_ns = 3_000_000 if quick else 25_000_000
        self._fixtures: dict[str, Any] = {}
        self._teardowns: list[Iterator[Any]] = []

    def scale(self, full: int, quick: int) -> int:
        """``full`` normally, ``quick`` in quick mode."""
        return quick if self.quick else full

    def fixture(self, name: str, factory: Callable[[], Iterator[T]]) -> T:
        """The fixture ``name``, set up once per run by the generator ``factory``.

        ``factory`` yields the fixture value once; the code after its ``yield`` is the
        tear-down, run by :meth:`close` (in reverse order of set-up).
        """
        if name not in self._fixtures:
            gen = factory()
            self._fixtures[name] = next(gen)
            self._teardowns.append(gen)
        value: T = self._fixtures[name]
        return value

    def close(self) -> None:
        """Tear every fixture down."""
        while self._teardowns:
            gen = self._teardowns.pop()
            for _ in gen:  # runs the code after the single yield
                pass
        self._fixtures.clear()


# ====================================================================== timing


def _timed(loop: Loop, n: int) -> int:
    """Nanoseconds ``loop(n)`` takes with the garbage collector off."""
    gc.collect()
    enabled = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter_ns()
        loop(n)
        t1 = time.perf_counter_ns()
    finally:
        if enabled:
            gc.enable()
    return t1 - t0


def calibrate(loop: Loop, round_ns: int, start: int = 64, limit: int = 50_000_000) -> int:
    """A count ``n`` such that ``loop(n)`` takes about ``round_ns`` (also warms it up).

    Doubles ``n`` until a loop takes at least a tenth of ``round_ns``, then scales.
    """
    n = start
    while True:
        elapsed = _timed(loop, n)
        if elapsed * 10 >= round_ns or n >= limit:
            break
        n *= 2
    per_op = max(elapsed / n, 1.0)
    return max(1, min(limit, int(round_ns / per_op)))


def time_rounds(loops: Sequence[Loop], n: int, rounds: int, warmup: int = 0) -> list[list[float]]:
    """Per-operation times (ns) of each loop, one entry per round.

    Rounds are interleaved (round ``r`` runs every loop once, in alternating order), so a
    subject and its baseline share the machine's noise. ``warmup`` operations of each loop
    run first, untimed.
    """
    if warmup:
        for loop in loops:
            loop(warmup)
    per_loop: list[list[float]] = [[] for _ in loops]
    order = list(range(len(loops)))
    for r in range(rounds):
        for i in order if r % 2 == 0 else reversed(order):
            per_loop[i].append(_timed(loops[i], n) / n)
    return per_loop


@dataclass(frozen=True)
class Comparison:
    """Medians of a subject loop and its baseline loop (per operation, in the chosen unit).

    Attributes:
        value: Median per-operation time of the subject.
        baseline: Median per-operation time of the baseline.
        n: Operations per round.
        rounds: The subject's per-round per-operation times.
        baseline_rounds: The baseline's per-round per-operation times.
    """

    value: float
    baseline: float
    n: int
    rounds: tuple[float, ...]
    baseline_rounds: tuple[float, ...]

    def spread(self) -> float:
        """(max - min) / median of the subject's rounds: how noisy the figure was."""
        return (max(self.rounds) - min(self.rounds)) / self.value if self.value else 0.0

    def extras(self) -> dict[str, float | int | str]:
        """Round size, best round and spread, for ``Measurement.extra``."""
        return {"n": self.n, "best": min(self.rounds), "spread": round(self.spread(), 3)}


def compare(ctx: Context, subject: Loop, baseline: Loop, unit: str = "us") -> Comparison:
    """Time ``subject`` against ``baseline`` in interleaved rounds; medians in ``unit``.

    The round size is calibrated on the subject (``ctx.round_ns``); both loops run the same
    number of operations per round and are warmed up first.
    """
    n = calibrate(subject, ctx.round_ns)
    calibrate(baseline, ctx.round_ns // 4)  # warm-up
    scale = _NS_PER_UNIT[unit]
    subj_ns, base_ns = time_rounds([subject, baseline], n, ctx.rounds, warmup=min(n, 10_000))
    subj = tuple(x / scale for x in subj_ns)
    base = tuple(x / scale for x in base_ns)
    return Comparison(statistics.median(subj), statistics.median(base), n, subj, base)


def time_each(op: Callable[[], object], n: int, unit: str = "us") -> list[float]:
    """Times of ``n`` single calls of ``op`` in ``unit`` (for percentiles of slow ops).

    Each call is timed on its own, so the timer's own cost (tens of ns) is included: use this
    only for operations of several microseconds or more.
    """
    scale = _NS_PER_UNIT[unit]
    clock = time.perf_counter_ns
    out: list[float] = []
    gc.collect()
    enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(n):
            t0 = clock()
            op()
            out.append((clock() - t0) / scale)
    finally:
        if enabled:
            gc.enable()
    return out


def percentile(samples: Sequence[float], q: float) -> float:
    """The ``q``-th percentile (0-100) of ``samples``, nearest-rank method."""
    if not samples:
        raise ValueError("percentile of no samples")
    ordered = sorted(samples)
    rank = max(1, math.ceil(q / 100 * len(ordered)))
    return ordered[min(rank, len(ordered)) - 1]


def floor_loop(size: int, poke: int | None = None) -> Loop:
    """The Python floor of SPEC §23: one lock round trip + a ``size``-byte memoryview copy.

    With ``poke`` (a byte offset), each operation also stores one byte into the source
    first, matching a subject loop that does the same (P2).
    """
    lock = threading.Lock()
    src = bytearray(size)
    dst = bytearray(size)
    s = memoryview(src)
    d = memoryview(dst)
    if poke is None:

        def loop(n: int) -> None:
            for _ in range(n):
                with lock:
                    d[:] = s

        return loop

    off = poke

    def loop_poke(n: int) -> None:
        for i in range(n):
            src[off] = i & 0xFF
            with lock:
                d[:] = s

    return loop_poke
