"""Recording figures P19rec and P19recmb (issue 15): what ``bblogger`` costs on the demo.

The demo (sim, static_transforms, localization, navigator, agent; threaded executor, 30 Hz)
runs in real time with a Python thread writing a ``TestInterface`` at 1 kHz, once without and
once with ``bblogger`` recording every interface (JSON). Measured in the same run:

- **P19rec** — CPU the recorder adds: process CPU time per wall second (% of one core) with
  the recorder minus without it. Baseline: the process's CPU without the recorder.
- **P19recmb** — MB the recording grows per minute. No baseline.

``--quick`` (the smoke test) runs the sim alone for 0.3 s: it shows the harness works, the
figures mean nothing then.

Extras: ``dropped`` (writes of the 1 kHz interface that are not in the file, must be 0),
``writes`` (how many it wrote), ``records`` (messages in the file), ``seconds``.
"""

from __future__ import annotations

import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from bench.harness import Benchmark, Context, Measurement, Target

__all__ = ["BENCHMARKS"]

DEMO = "sim,static_transforms,localization,navigator,agent"


def _session(seconds: float, record_to: Path | None, plugins: str = DEMO) -> dict[str, Any]:
    from fawkes import Application
    from fawkes.clock import Time
    from fawkes.config import Configuration, default_config_dir
    from fawkes.interfaces import TestInterface

    cfg = Configuration(default_config_dir())
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    cfg.set_bool("/fawkes/network/enable", False)
    if record_to is not None:
        cfg.set_string("/fawkes/bblogger/file", str(record_to))
    app = Application(cfg)
    stop = threading.Event()
    writes = 0
    try:
        app.start()
        app.plugin_manager.load(plugins)
        fast = app.blackboard.open_for_writing(TestInterface, "Fast1kHz", "bench")
        fast.set_auto_timestamping(False)
        recorder: Any = None
        if record_to is not None:
            app.plugin_manager.load("bblogger")
            recorder = app.plugin_manager.threads_of("bblogger")[0]
            deadline = time.monotonic() + 10.0  # until its scan picked the interface up
            while "TestInterface::Fast1kHz" not in recorder._recorded:
                if time.monotonic() > deadline:
                    raise RuntimeError("P19rec: the recorder did not pick up the 1 kHz writer")
                time.sleep(0.01)

        def writer() -> None:
            nonlocal writes
            period, nxt = 0.001, time.monotonic()
            while not stop.is_set():
                writes += 1
                fast.test_int = writes
                fast.set_timestamp(Time.now_system())
                fast.write()
                nxt += period
                delay = nxt - time.monotonic()
                if delay > 0:
                    time.sleep(delay)

        t = threading.Thread(target=writer, name="bench-1kHz", daemon=True)
        cpu0, wall0 = time.process_time(), time.monotonic()
        t.start()
        time.sleep(seconds)
        stop.set()
        t.join(5.0)
        cpu = time.process_time() - cpu0
        wall = time.monotonic() - wall0
    finally:
        stop.set()
        app.stop()
    queue_drops = recorder.dropped if recorder is not None else 0
    return {"cpu": 100.0 * cpu / wall, "wall": wall, "writes": writes, "queue_drops": queue_drops}


def _runs(ctx: Context) -> dict[str, Any]:
    def factory() -> Iterator[dict[str, Any]]:
        from fawkes.plugins._mcap import read_flushed

        # quick (the smoke test): the sim alone for a moment, only to show the harness works
        seconds = 0.3 if ctx.quick else 20.0
        plugins = "sim" if ctx.quick else DEMO
        with tempfile.TemporaryDirectory(prefix="fawkes-bench-rec-") as d:
            path = Path(d) / "demo.mcap"
            without = _session(seconds, None, plugins)
            with_rec = _session(seconds, path, plugins)
            msgs = list(read_flushed(path))
            fast = [m for m in msgs if m.topic == "TestInterface::Fast1kHz"]
            yield {
                "without": without,
                "with": with_rec,
                "records": len(msgs),
                "fast_records": len(fast),
                "bytes": path.stat().st_size,
            }

    return ctx.fixture("record_runs", factory)


def _p19rec(ctx: Context) -> Measurement:
    r = _runs(ctx)
    added = r["with"]["cpu"] - r["without"]["cpu"]
    return Measurement(
        value=added,
        baseline=r["without"]["cpu"],
        baseline_name="CPU of the demo + 1 kHz writer without the recorder (% of one core)",
        extra={
            "dropped": r["with"]["writes"] - r["fast_records"],
            "queue_drops": r["with"]["queue_drops"],
            "writes": r["with"]["writes"],
            "records": r["records"],
            "seconds": round(r["with"]["wall"], 2),
        },
    )


def _p19recmb(ctx: Context) -> Measurement:
    r = _runs(ctx)
    mb_per_min = r["bytes"] / 1e6 / r["with"]["wall"] * 60.0
    return Measurement(value=mb_per_min, extra={"bytes": r["bytes"]})


BENCHMARKS = [
    Benchmark(
        id="P19rec",
        figure="bblogger on the demo + a 1 kHz TestInterface: CPU added (JSON, no drops)",
        unit="%",
        target=Target(max_value=25.0),
        run=_p19rec,
    ),
    Benchmark(
        id="P19recmb",
        figure="bblogger on the demo + a 1 kHz TestInterface: MB per minute (JSON)",
        unit="MB/min",
        target=Target(max_value=200.0),
        run=_p19recmb,
    ),
]
