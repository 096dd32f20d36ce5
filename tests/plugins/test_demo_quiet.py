"""Issue 17 item 3 (acceptance): a normal demo run logs no WARN or ERROR in its first minute.

The shipped configuration (``make run``'s demo without the web view, which would bind a
port), the inline executor and no padding: the simulation advances its fixed step per
iteration, so 1200 iterations are one simulated minute of patrolling, with the default
``max_thread_time`` budget measured in real time. Every record of at least WARN, from the
application's logger and from Python's ``fawkes`` loggers (the main loop warns there), fails
the test with its text.
"""

from __future__ import annotations

import logging

import pytest

from fawkes import Application
from fawkes.config import Configuration, default_config_dir
from fawkes.logging import LogLevel
from fawkes.plugins.navigator import PlanningThread

SIMULATED_SECONDS = 60.0


@pytest.mark.slow
def test_first_simulated_minute_of_the_demo_logs_no_warning(
    caplog: pytest.LogCaptureFixture,
) -> None:
    cfg = Configuration(default_config_dir())
    cfg.set_string("/fawkes/mainapp/executor", "inline")
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 0)
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    # stepped deterministically: the test waits for the planning thread, so it runs here
    # (the shipped config isolates navigator and localization; tests/isolation covers that)
    for name in ("navigator", "localization"):
        cfg.set_bool(f"/fawkes/plugins/{name}/isolated", False)
    caplog.set_level(logging.WARNING, logger="fawkes")
    app = Application(cfg)
    bad: list[str] = []
    app.logger.add_listener(
        lambda r: (
            bad.append(f"{r.level.name} {r.component}: {r.message}")
            if r.level >= LogLevel.WARN
            else None
        )
    )
    try:
        app.plugin_manager.load("sim,localization,navigator,agent")
        step = cfg.get_float("/demo/sim/step")
        t0 = app.clock.now()
        goals = 0
        nav = app.blackboard.open_for_reading("NavigatorInterface", "Navigator")
        last_msgid = 0
        planning = [t for t in app.thread_manager.threads() if isinstance(t, PlanningThread)]
        assert len(planning) == 1
        for _ in range(round(SIMULATED_SECONDS / step)):
            app.step()
            # a path asked for arrives in the next cycle: the run is deterministic
            assert planning[0].wait_idle(10.0)
            nav.read()
            if nav.msgid != last_msgid:
                last_msgid = nav.msgid
                goals += 1
        assert app.clock.now() - t0 == pytest.approx(SIMULATED_SECONDS, abs=1e-3)
        assert goals >= 2  # it patrolled: several goals were planned and driven
    finally:
        app.stop()
    python_records = [
        f"{r.levelname} {r.name}: {r.getMessage()}"
        for r in caplog.records
        if r.levelno >= logging.WARNING
    ]
    assert bad == [] and python_records == [], bad + python_records
