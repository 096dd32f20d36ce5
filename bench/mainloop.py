"""Main-loop figures P4, P5, P6 and P6cpu (SPEC §23).

- **P4** — threaded main loop, 10 hooks x 2 no-op ``BlockedTimingAspect`` threads in a real
  ``Application``: the time of one ``MainLoop.iterate()`` (what the loop thread runs per
  iteration, without padding), median and p99 of single iterations. Baseline, measured in the
  same run and interleaved round by round: 15 ``threading.Condition`` ping-pong round trips
  between two threads — the 30 thread hand-offs such an iteration needs at least (wake two
  threads per hook, the last of them wakes the next hook, the loop thread sleeps once).
  ``ratio`` = median iteration / median of 15 round trips. The row also carries
  ``per_hook``: the same iteration driven hook by hook from the loop thread (it sleeps once per
  hook), the design the chained executor replaced.
- **P5** — the same threads with the inline executor (every ``loop()`` runs in the caller),
  per iteration. Baseline: the 20 ``loop()`` calls alone.
- **P6 / P6cpu** — a 100 Hz loop (``desired_loop_time`` 10 000 us) with 20 no-op threads, run
  in the background for 10 s (1 s with ``--quick``): the main loop's own period jitter p99
  (|period - 10 ms|, from ``app.statistics()``), and the process CPU time
  (``time.process_time``) as % of one core over the same wall time. P6's baseline is the p99
  jitter of a plain Python thread sleeping to the same drift-free 10 ms schedule (1.5 s right
  before and 1.5 s right after the loop), i.e. what the OS timers and scheduler give.
  P6cpu's baseline is the CPU of the same wake pattern in bare Python (:class:`_WakeFloor`:
  20 threads on eventfds, chained, the loop thread padding in ``select()``), a quarter of the
  run time right before and right after the loop: the ratio is what fawkes' bookkeeping adds
  to the kernel wake-ups themselves.
"""

from __future__ import annotations

import functools
import os
import select
import statistics
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

from bench.core_handoff import ConditionPingPong
from bench.harness import Benchmark, Context, Measurement, Target, compare, percentile, time_each
from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.config import Configuration
from fawkes.core import Thread
from fawkes.mainloop import BlockedTimingExecutor

__all__ = ["BENCHMARKS"]

PER_HOOK = 2
PERIOD_US = 10_000


class _NoOp(Thread, BlockedTimingAspect):
    """A blocked-timing thread whose loop does nothing."""

    def loop(self) -> None:
        pass


def _app(executor: str, desired_us: int = 0, max_thread_us: int = 66_666) -> Application:
    """An Application with 10 hooks x 2 no-op threads."""
    cfg = Configuration()
    cfg.set_string("/fawkes/mainapp/executor", executor)
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", desired_us)
    cfg.set_uint("/fawkes/mainapp/max_thread_time", max_thread_us)
    cfg.set_bool("/fawkes/mainapp/enable_looptime_warnings", False)
    cfg.set_string("/fawkes/logging/level", "warn")
    app = Application(cfg)
    threads: list[Thread] = []
    for hook in WakeupHook:
        for i in range(PER_HOOK):
            t = _NoOp(f"noop-{hook.name.lower()}-{i}")
            t.wakeup_hook = hook
            threads.append(t)
    app.thread_manager.add(threads)
    return app


# ====================================================================== P4


def _p4(ctx: Context) -> Measurement:
    app = _app("threaded")
    ping = ConditionPingPong()
    ml = app.mainloop
    ex = ml.executor()
    timeout = ml.max_thread_time

    def fifteen() -> None:
        rt = ping.round_trip
        for _ in range(15):
            rt()

    def per_hook() -> None:
        BlockedTimingExecutor.run_iteration(ex, timeout)

    iterate = ml.iterate
    n = ctx.scale(300, 40)
    it: list[float] = []
    base: list[float] = []
    hooked: list[float] = []
    rt1: list[float] = []
    try:
        for op in (iterate, fifteen, per_hook, ping.round_trip):
            time_each(op, ctx.scale(200, 20))  # warm-up
        for r in range(ctx.rounds):
            order = [(iterate, it), (fifteen, base), (per_hook, hooked), (ping.round_trip, rt1)]
            for op, out in order if r % 2 == 0 else reversed(order):
                out.extend(time_each(op, n))
    finally:
        ping.close()
        app.stop()
    value = statistics.median(it)
    baseline = statistics.median(base)
    return Measurement(
        value=value,
        baseline=baseline,
        baseline_name="15 Condition ping-pong round trips",
        p99=percentile(it, 99),
        extra={
            "n": len(it),
            "baseline_p99": percentile(base, 99),
            "per_hook": statistics.median(hooked),
            "per_hook_ratio": round(statistics.median(hooked) / baseline, 3),
            "round_trip": statistics.median(rt1),
        },
    )


# ====================================================================== P5


def _p5(ctx: Context) -> Measurement:
    app = _app("inline")
    try:
        iterate = app.mainloop.iterate
        loops = [t.loop for t in app.thread_manager.threads()]

        def subject(n: int) -> None:
            for _ in range(n):
                iterate()

        def baseline(n: int) -> None:
            for _ in range(n):
                for loop in loops:
                    loop()

        c = compare(ctx, subject, baseline)
    finally:
        app.stop()
    return Measurement(
        value=c.value,
        baseline=c.baseline,
        baseline_name=f"{len(loops)} direct loop() calls",
        extra=c.extras(),
    )


# ====================================================================== P6


def _sleep_schedule_jitter(seconds: float) -> list[float]:
    """|period - 10 ms| (us) of a plain thread sleeping to a drift-free 10 ms schedule."""
    period = PERIOD_US / 1e6
    out: list[float] = []

    def run() -> None:
        nxt = time.perf_counter()
        last: float | None = None
        end = nxt + seconds
        while True:
            now = time.perf_counter()
            if last is not None:
                out.append(abs(now - last - period) * 1e6)
            last = now
            if now >= end:
                return
            nxt += period
            delay = nxt - time.perf_counter()
            if delay > 0:
                time.sleep(delay)

    t = threading.Thread(target=run, name="bench-sleeper")
    t.start()
    t.join()
    return out


class _WakeFloor:
    """The bare wake pattern of P6 in plain Python: P6cpu's in-run baseline.

    10 hooks x 2 threads, each asleep on its own eventfd (a pipe elsewhere); a loop thread
    wakes the first hook's two threads every 10 ms on a drift-free schedule and sleeps in
    ``select()`` until the next period; the last thread of a hook to finish wakes the next
    hook's threads. "Last" is decided the cheapest way bare Python has, the one the executor
    uses too: each thread takes a token with one atomic ``list.pop()`` from
    ``[True, False]``, and the one that gets ``True`` goes on. The same wake-ups, system calls
    and GIL hand-offs per iteration as the threaded executor, without fawkes' bookkeeping (no
    statistics, no state machine, no budgets), so ``P6cpu / floor`` is what fawkes adds to
    the cost of the kernel wake-ups themselves.

    Measured alternatives that are not cheaper on this VM, so not the floor: a
    ``threading.Lock`` hand-off instead of the eventfds (the woken thread wakes holding no
    GIL and waits for it: about 2x the iteration time), a counter under a lock instead of
    the tokens (one more lock round trip per thread), and waking the second thread of a hook
    from the first instead of both from the last one of the hook before (no steady gain).
    """

    def __init__(self) -> None:
        self._tokens: list[bool] = []
        self._stop = False
        self.iterations = 0
        self._fds: list[tuple[int, int]] = []
        self._sig: list[list[Callable[[], object]]] = []
        self._slp: list[list[Callable[[], object]]] = []
        for _h in range(len(WakeupHook)):
            sig: list[Callable[[], object]] = []
            slp: list[Callable[[], object]] = []
            for _i in range(PER_HOOK):
                if hasattr(os, "eventfd"):
                    fd = os.eventfd(0)
                    self._fds.append((fd, fd))
                    sig.append(functools.partial(os.eventfd_write, fd, 1))
                    slp.append(functools.partial(os.eventfd_read, fd))
                else:
                    r, w = os.pipe()
                    self._fds.append((r, w))
                    sig.append(functools.partial(os.write, w, b"\0"))
                    slp.append(functools.partial(os.read, r, 1))
            self._sig.append(sig)
            self._slp.append(slp)
        self._threads = [
            threading.Thread(target=self._worker, args=(h, i), daemon=True, name="bench-floor")
            for h in range(len(WakeupHook))
            for i in range(PER_HOOK)
        ]
        self._timer_r, self._timer_w = os.pipe()
        # The end of an iteration that outlasts its period: the loop thread waits for it
        # (as the executor does) instead of starting the next one over it.
        self._end_r, self._end_w = os.pipe()
        self._end_lock = threading.Lock()
        self._done = False
        self._notify = False
        for t in self._threads:
            t.start()
        self._loop = threading.Thread(target=self._run, daemon=True, name="bench-floor-loop")
        self._loop.start()

    def _wake(self, hook: int) -> None:
        if hook == len(self._sig):
            with self._end_lock:
                self._done = True
                if self._notify:
                    os.write(self._end_w, b"\0")
            return
        self._tokens = [True] + [False] * (PER_HOOK - 1)
        for sig in self._sig[hook]:
            sig()

    def _worker(self, hook: int, i: int) -> None:
        sleep = self._slp[hook][i]
        perf = time.perf_counter
        while True:
            sleep()
            if self._stop:
                return
            start = perf()  # what a loop's statistics need at least: two clock reads
            _elapsed = perf() - start
            if self._tokens.pop():
                self._wake(hook + 1)

    def _run(self) -> None:
        period = PERIOD_US / 1e6
        nxt = time.perf_counter()
        rlist = [self._timer_r]
        while not self._stop:
            self._done = self._notify = False
            self._wake(0)
            self.iterations += 1
            nxt += period
            delay = nxt - time.perf_counter()
            if delay > 0:
                select.select(rlist, [], [], delay)
            with self._end_lock:
                done = self._done
                self._notify = not done
            if not done:  # the iteration outlasted its period: wait for its end
                os.read(self._end_r, 1)
            now = time.perf_counter()
            if now > nxt + 0.1 * period:  # late: re-synchronise, as the main loop does
                nxt = now

    def close(self) -> None:
        """Stop and join every thread, close the descriptors."""
        self._stop = True
        os.write(self._timer_w, b"\0")
        self._loop.join(5.0)
        for sig in self._sig:
            for s in sig:
                s()
        for t in self._threads:
            t.join(5.0)
        for r, w in self._fds:
            os.close(r)
            if w != r:
                os.close(w)
        for fd in (self._timer_r, self._timer_w, self._end_r, self._end_w):
            os.close(fd)


def _wake_floor_cpu(seconds: float) -> tuple[float, int]:
    """Process CPU (seconds) and iterations of :class:`_WakeFloor` over ``seconds``."""
    floor = _WakeFloor()
    try:
        time.sleep(0.2)  # settle
        it0 = floor.iterations
        cpu0 = time.process_time()
        time.sleep(seconds)
        cpu = time.process_time() - cpu0
        its = floor.iterations - it0
    finally:
        floor.close()
    return cpu, its


def _p6_run(ctx: Context) -> Iterator[dict[str, Any]]:
    """Runs the 100 Hz loop once for P6 and P6cpu."""
    seconds = 1.0 if ctx.quick else 10.0
    floor_seconds = 0.25 if ctx.quick else 1.5
    floor = _sleep_schedule_jitter(floor_seconds)  # half of the baseline before the loop
    wake_seconds = seconds / 4  # the wake floor: a quarter before the loop, one after it
    wake_cpu, wake_its = _wake_floor_cpu(wake_seconds)
    app = _app("threaded", desired_us=PERIOD_US)
    try:
        app.start()
        time.sleep(0.2)  # settle
        it0 = app.statistics().mainloop.iterations
        cpu0, wall0 = time.process_time(), time.perf_counter()
        time.sleep(seconds)
        cpu1, wall1 = time.process_time(), time.perf_counter()
        st = app.statistics().mainloop
    finally:
        app.stop()
    iterations = st.iterations - it0
    floor += _sleep_schedule_jitter(floor_seconds)  # and half after it
    cpu2, its2 = _wake_floor_cpu(wake_seconds)
    wake_cpu += cpu2
    wake_its += its2
    yield {
        "seconds": seconds,
        "iterations": iterations,
        "jitter_p99_us": st.jitter_p99 * 1e6,
        "jitter_mean_us": st.jitter_mean * 1e6,
        "jitter_max_us": st.jitter_max * 1e6,
        "mean_period_us": st.mean_period * 1e6,
        "cpu_percent": 100.0 * (cpu1 - cpu0) / (wall1 - wall0),
        "cpu_per_iteration_us": 1e6 * (cpu1 - cpu0) / max(1, iterations),
        "floor_p99_us": percentile(floor, 99),
        "wake_floor_percent": 100.0 * wake_cpu / (2 * wake_seconds),
        "wake_floor_per_iteration_us": 1e6 * wake_cpu / max(1, wake_its),
    }


def _p6(ctx: Context) -> Measurement:
    r = ctx.fixture("mainloop_p6", lambda: _p6_run(ctx))
    return Measurement(
        value=r["jitter_p99_us"],
        baseline=r["floor_p99_us"],
        baseline_name="p99 of a plain thread sleeping to a 10 ms schedule",
        p99=r["jitter_p99_us"],
        extra={
            "iterations": r["iterations"],
            "seconds": r["seconds"],
            "mean_us": round(r["jitter_mean_us"], 1),
            "max_us": round(r["jitter_max_us"], 1),
            "mean_period_us": round(r["mean_period_us"], 1),
        },
    )


def _p6cpu(ctx: Context) -> Measurement:
    r = ctx.fixture("mainloop_p6", lambda: _p6_run(ctx))
    return Measurement(
        value=r["cpu_percent"],
        baseline=r["wake_floor_percent"],
        baseline_name="the same wake pattern in bare Python: 20 threads on eventfds, chained",
        extra={
            "iterations": r["iterations"],
            "seconds": r["seconds"],
            "cpu_per_iteration_us": round(r["cpu_per_iteration_us"], 1),
            "floor_per_iteration_us": round(r["wake_floor_per_iteration_us"], 1),
        },
    )


BENCHMARKS = [
    Benchmark(
        id="P4",
        figure="threaded main loop, 10 hooks x 2 no-op threads, per iteration",
        unit="us",
        target=Target(max_value=500.0, max_ratio=0.5, max_p99=2000.0, reference="C++: ~600 us"),
        run=_p4,
    ),
    Benchmark(
        id="P5",
        figure="inline executor, 10 hooks x 2 no-op threads, per iteration",
        unit="us",
        target=Target(max_value=30.0),
        run=_p5,
    ),
    Benchmark(
        id="P6",
        figure="100 Hz loop, 20 threads: period jitter p99",
        unit="us",
        target=Target(max_value=1000.0, or_max_ratio=0.5),
        run=_p6,
    ),
    Benchmark(
        id="P6cpu",
        figure="100 Hz loop, 20 threads: process CPU",
        unit="%",
        target=Target(max_value=5.0),
        run=_p6cpu,
    ),
]
