"""Skiller figure P18 (SPEC §19, §23): ExecSkill enqueued -> status RUNNING visible to a reader.

An ``Application`` with the inline executor and the ``skiller`` plugin; a reader of
``SkillerInterface::Skiller`` enqueues ``ExecSkillMessage("wait(seconds=1000)")`` (alternating
two strings, so every message replaces a running skill), then runs main-loop iterations one
by one, ``read()``-ing after each, until the reader sees its ``msgid`` with status RUNNING
(at most 10 iterations).

- value: the worst case over all trials, in loop iterations (target: 1, the next iteration);
- ``p99``: the 99th percentile of iterations;
- extras: the time from enqueue to the reader seeing RUNNING in µs (median ``us``, ``us_p99``)
  and, as its in-run baseline, one idle iteration of the same application (``idle_us``) and
  ``us_ratio`` = ``us`` / ``idle_us`` (what taking a skill string costs on top of a loop).
"""

from __future__ import annotations

import statistics
import time
from typing import Any

from bench.harness import Benchmark, Context, Measurement, Target, percentile, time_each
from fawkes import Application
from fawkes.config import Configuration

__all__ = ["BENCHMARKS"]

MAX_ITERATIONS = 10


def _app() -> Application:
    cfg = Configuration()
    cfg.set_string("/fawkes/mainapp/executor", "inline")
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 0)
    cfg.set_bool("/fawkes/mainapp/enable_looptime_warnings", False)
    cfg.set_string("/fawkes/logging/level", "warn")
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    cfg.set_float("/skiller/reload_interval", 0.0)
    app = Application(cfg)
    app.plugin_manager.load("skiller")
    return app


def _p18(ctx: Context) -> Measurement:
    app = _app()
    try:
        iterate = app.mainloop.iterate
        # By type name, as the skiller opens it: the registry's definition (a C++ XML one
        # from the interface paths wins over the bundled class, whose hash may differ).
        reader: Any = app.blackboard.open_for_reading("SkillerInterface", "Skiller", owner="bench")
        iface = type(reader)
        running = iface.SkillStatusEnum.S_RUNNING
        texts = ("wait(seconds=1000)", "wait(seconds=999)")
        trials = ctx.scale(2000, 200)
        iterations: list[int] = []
        us: list[float] = []
        clock = time.perf_counter_ns
        for _ in range(50):  # warm-up
            reader.msgq_enqueue(iface.ExecSkillMessage(skill_string=texts[0]))
            iterate()
        for i in range(trials):
            t0 = clock()
            msgid = reader.msgq_enqueue(iface.ExecSkillMessage(skill_string=texts[i % 2]))
            n = 0
            while n < MAX_ITERATIONS:
                iterate()
                n += 1
                reader.read()
                if reader.msgid == msgid and reader.status == running:
                    break
            us.append((clock() - t0) / 1000.0)
            iterations.append(n if reader.msgid == msgid else MAX_ITERATIONS + 1)
        idle = time_each(iterate, ctx.scale(2000, 200))
        reader.close()
    finally:
        app.stop()
    idle_us = statistics.median(idle)
    us_median = statistics.median(us)
    return Measurement(
        value=float(max(iterations)),
        p99=percentile([float(x) for x in iterations], 99),
        extra={
            "us": us_median,
            "us_p99": percentile(us, 99),
            "idle_us": idle_us,
            "us_ratio": us_median / idle_us if idle_us > 0 else 0.0,
            "trials": trials,
        },
    )


BENCHMARKS = [
    Benchmark(
        id="P18",
        figure="skiller: ExecSkill enqueued -> RUNNING visible to a reader (inline executor)",
        unit="iterations",
        target=Target(max_value=1.0, reference="the next loop iteration"),
        run=_p18,
    ),
]
