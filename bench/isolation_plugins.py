"""Isolated-plugin figures of the main loop: P13, P14 and P14crash (SPEC §23).

- **P13** — a threaded main loop with one isolated plugin that has a no-op
  ``BlockedTimingAspect`` thread on each of the 10 hooks (one worker process, 10 proxy
  threads in the main loop): the time of one ``MainLoop.iterate()``, median of single
  iterations. Baseline, interleaved round by round in the same run: the same plugin loaded
  in-process in a second application. ``overhead_us`` = value - baseline; the target is on the
  value (≤ 1 ms per iteration).
- **P14** — two CPU-bound plugins, each one thread at THINK doing a fixed pure-Python work per
  loop, in a main loop running as fast as it can: iterations per second with both plugins
  isolated (two worker processes: the work runs in parallel) vs both in-process (one
  interpreter lock: the work runs one after the other). ``ratio`` = isolated / in-process
  throughput (the target is ≥ 1.7 on 2 cores; the machine's load counts).
- **P14crash** — an isolated plugin writing ``Position3DInterface`` at every loop, the main
  loop at the demo's 30 Hz: the time from ``kill -9`` of its worker to a reader in the main
  process seeing ``has_writer() == False``, median over several kills (the plugin is loaded
  again between them). Baseline: one loop period.

The plugins are written to a temporary plugin directory, so the workers load them by name
with the ordinary loader rules.
"""

from __future__ import annotations

import os
import signal
import statistics
import tempfile
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from bench.harness import Benchmark, Context, Measurement, Target, percentile, time_each
from fawkes import Application
from fawkes.config import Configuration
from fawkes.interfaces import Position3DInterface

__all__ = ["BENCHMARKS"]

_NOOP = """
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.plugin import Plugin


class NoOp(Thread, BlockedTimingAspect):
    def loop(self):
        pass


class NoOpPlugin(Plugin):
    def threads(self):
        out = []
        for hook in WakeupHook:
            t = NoOp(f"{self.name}-{hook.name.lower()}")
            t.wakeup_hook = hook
            out.append(t)
        return out
"""

_CPU = """
from fawkes.aspect import BlockedTimingAspect, ConfigurableAspect, WakeupHook
from fawkes.core import Thread
from fawkes.plugin import Plugin


class Work(Thread, BlockedTimingAspect, ConfigurableAspect):
    wakeup_hook = WakeupHook.THINK

    def init(self):
        self.n = self.config.get_int("/bench/cpu_work", 200000)

    def loop(self):
        total = 0
        for i in range(self.n):
            total += i * i
        self.result = total


class WorkPlugin(Plugin):
    def threads(self):
        return [Work(f"{self.name}-work")]
"""

_WRITER = """
from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.interfaces import Position3DInterface
from fawkes.plugin import Plugin


class Writer(Thread, BlockedTimingAspect, BlackBoardAspect):
    wakeup_hook = WakeupHook.WORLDSTATE

    def init(self):
        self.pose = self.blackboard.open_for_writing(Position3DInterface, "CrashPose")

    def loop(self):
        self.pose.visibility_history = self.pose.visibility_history + 1
        self.pose.write()


class WriterPlugin(Plugin):
    def threads(self):
        return [Writer()]
"""


def _plugin_dir() -> Iterator[Path]:
    with tempfile.TemporaryDirectory(prefix="fawkes-bench-iso-") as d:
        root = Path(d)
        (root / "bench_noop.py").write_text(textwrap.dedent(_NOOP))
        (root / "bench_cpu_a.py").write_text(textwrap.dedent(_CPU))
        (root / "bench_cpu_b.py").write_text(textwrap.dedent(_CPU))
        (root / "bench_writer.py").write_text(textwrap.dedent(_WRITER))
        yield root


def _app(plugins: Path, isolated: tuple[str, ...], values: dict[str, Any]) -> Application:
    cfg = Configuration()
    cfg.set_value("/fawkes/plugins/paths", [str(plugins)])
    cfg.set_value("/fawkes/mainapp/enable_looptime_warnings", False)
    cfg.set_value("/fawkes/logging/level", "warn")
    cfg.set_value("/fawkes/plugins/init_timeout", 60.0)
    for name in isolated:
        cfg.set_value(f"/fawkes/plugins/{name}/isolated", True)
    for path, value in values.items():
        cfg.set_value(path, value)
    return Application(cfg)


# ====================================================================== P13


def _p13(ctx: Context) -> Measurement:
    plugins = ctx.fixture("isolation-plugins", _plugin_dir)
    values = {"/fawkes/mainapp/desired_loop_time": 0, "/fawkes/mainapp/max_thread_time": 0}
    iso = _app(plugins, ("bench_noop",), values)
    local = _app(plugins, (), values)
    try:
        iso.plugin_manager.load("bench_noop")
        local.plugin_manager.load("bench_noop")
        subject, baseline = iso.mainloop.iterate, local.mainloop.iterate
        for op in (subject, baseline):
            time_each(op, ctx.scale(200, 20))  # warm-up
        n = ctx.scale(300, 40)
        sub: list[float] = []
        base: list[float] = []
        for r in range(ctx.rounds):
            order = [(subject, sub), (baseline, base)]
            for op, out in order if r % 2 == 0 else reversed(order):
                out.extend(time_each(op, n))
    finally:
        iso.stop()
        local.stop()
    value, base_value = statistics.median(sub), statistics.median(base)
    return Measurement(
        value=value,
        baseline=base_value,
        baseline_name="the same 10 no-op threads in-process (P4-like iteration)",
        p99=percentile(sub, 99),
        extra={"n": len(sub), "overhead_us": round(value - base_value, 1)},
    )


# ====================================================================== P14


def _throughput(app: Application, seconds: float) -> float:
    """Main-loop iterations per second over ``seconds`` (after one warm-up iteration)."""
    app.mainloop.iterate()
    count = 0
    end = time.perf_counter() + seconds
    start = time.perf_counter()
    while time.perf_counter() < end:
        app.mainloop.iterate()
        count += 1
    return count / (time.perf_counter() - start)


def _p14(ctx: Context) -> Measurement:
    plugins = ctx.fixture("isolation-plugins", _plugin_dir)
    names = ("bench_cpu_a", "bench_cpu_b")
    values = {
        "/fawkes/mainapp/desired_loop_time": 0,
        "/fawkes/mainapp/max_thread_time": 0,
        "/bench/cpu_work": ctx.scale(300_000, 60_000),
    }
    iso = _app(plugins, names, values)
    local = _app(plugins, (), values)
    seconds = ctx.scale(1.5, 0.3)
    iso_rates: list[float] = []
    local_rates: list[float] = []
    try:
        for app in (iso, local):
            app.plugin_manager.load(",".join(names))
        for r in range(ctx.scale(5, 2)):
            order = [(iso, iso_rates), (local, local_rates)]
            for app, out in order if r % 2 == 0 else reversed(order):
                out.append(_throughput(app, seconds))
    finally:
        iso.stop()
        local.stop()
    value, base = statistics.median(iso_rates), statistics.median(local_rates)
    return Measurement(
        value=value,
        baseline=base,
        baseline_name="the same two plugins as threads in one process (iterations/s)",
        ratio=value / base if base else None,
        extra={"cpus": os.cpu_count() or 0, "rounds": len(iso_rates)},
    )


# ====================================================================== P14crash


def _p14crash(ctx: Context) -> Measurement:
    plugins = ctx.fixture("isolation-plugins", _plugin_dir)
    period_us = 33_333
    # Each kill is logged as an ERROR ("plugin 'bench_writer' failed: worker process ...
    # died: signal SIGKILL"): intended here, so this app logs into its ring buffer only and
    # the bench output stays quiet.
    values = {"/fawkes/mainapp/desired_loop_time": period_us, "/fawkes/logging/targets": ["cache"]}
    app = _app(plugins, ("bench_writer",), values)
    pm = app.plugin_manager
    app.start()
    reader = app.blackboard.open_for_reading(Position3DInterface, "CrashPose", owner="bench")
    times: list[float] = []
    try:
        for _ in range(ctx.scale(7, 2)):
            pm.load("bench_writer")
            deadline = time.monotonic() + 10
            while not reader.has_writer() and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(0.1)  # a few loops of writing
            info = pm.isolation_info("bench_writer")
            assert info is not None
            t0 = time.perf_counter()
            os.kill(int(info["pid"]), signal.SIGKILL)
            while reader.has_writer() and time.perf_counter() - t0 < 10:
                pass
            times.append((time.perf_counter() - t0) * 1000.0)
            deadline = time.monotonic() + 10
            while pm.is_loaded("bench_writer") and time.monotonic() < deadline:
                time.sleep(0.01)
    finally:
        app.blackboard.close(reader)
        app.stop()
    return Measurement(
        value=statistics.median(times),
        baseline=period_us / 1000.0,
        baseline_name="one loop period of the demo (30 Hz)",
        extra={"max_ms": round(max(times), 2), "kills": len(times)},
    )


BENCHMARKS = [
    Benchmark(
        id="P13",
        figure="main loop, 10 hooks, one isolated worker with a no-op thread per hook",
        unit="us",
        target=Target(max_value=1000.0),
        run=_p13,
    ),
    Benchmark(
        id="P14",
        figure="two CPU-bound plugins isolated vs as threads: main-loop throughput",
        unit="iterations/s",
        target=Target(min_ratio=1.7),
        run=_p14,
    ),
    Benchmark(
        id="P14crash",
        figure="kill -9 of a worker -> its interfaces have no writer",
        unit="ms",
        target=Target(max_ratio=1.0),
        run=_p14crash,
    ),
]
