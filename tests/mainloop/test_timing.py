"""Main-loop timing (SPEC §9): max_thread_time overruns, padding, loop-time warnings, resync.

Bounds are functional and generous (a loaded 2-core machine must pass them): a 20 ms budget
against a 100 ms loop, a 50 ms period measured as "between 45 and 80 ms on average".
"""

from __future__ import annotations

import itertools
import logging
import statistics
import threading
import time
from collections.abc import Callable

import pytest

from fawkes import Application
from fawkes.aspect import WakeupHook
from fawkes.mainloop import executor
from fawkes.mainloop import mainloop as mainloop_module
from fawkes.testing import wait_until

from ._support import HookThread, Journal

MakeApp = Callable[..., Application]


def test_overrun_goes_on_without_the_slow_thread_and_it_rejoins_later(
    make_app: MakeApp,
    journal: Journal,
    caplog: pytest.LogCaptureFixture,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(executor, "GRACE_LOOPS", 0)  # warn about the very first loop too
    app = make_app(
        {"/fawkes/mainapp/max_thread_time": 20_000, "/fawkes/mainapp/desired_loop_time": 0}
    )
    slow = HookThread("slow-think", WakeupHook.THINK, journal, sleep=0.1)
    skill = HookThread("skill", WakeupHook.SKILL, journal)
    app.thread_manager.add([slow, skill])
    caplog.set_level(logging.WARNING, logger="fawkes.mainloop")

    t0 = time.perf_counter()
    app.step()
    stepped = time.perf_counter() - t0
    busy_after_step = slow.busy()
    # Two more iterations while it is (very likely) still busy: they skip it.
    app.step(2)
    skipped_while_busy = slow.busy()

    assert wait_until(lambda: len(journal.runs("skill")) == 3)
    skill_run = journal.runs("skill")[0]
    assert slow.wait_loop_done(5.0)
    slow_run = journal.runs("slow-think")[0]
    # SKILL did not wait for the 100 ms THINK thread: it started about 20 ms after THINK.
    assert skill_run.start - slow_run.start < 0.09
    assert skill_run.start < slow_run.end
    assert stepped < 0.09
    assert busy_after_step
    # The slow thread was not killed.
    assert slow.is_running()
    # Missed wake-ups are not queued: after its loop it does not run the skipped ones.
    time.sleep(0.05)
    if skipped_while_busy:
        assert slow.statistics().loops == 1
    assert len(journal.runs("skill")) == 3

    # It takes part again in later iterations.
    app.step()
    assert wait_until(lambda: slow.statistics().loops == 2)
    st = app.statistics().mainloop
    # Once its loop was measured, a warning names it, with what the loop took.
    late = [r for r in caplog.records if "slow-think" in r.getMessage()]
    assert late and late[0].levelno == logging.WARNING
    assert "exceeded max_thread_time" in late[0].getMessage()
    assert "its loop took" in late[0].getMessage()
    think = next(h for h in st.hooks if h.hook == "THINK")
    assert think.overruns >= 1
    slow_stats = next(t for t in st.threads if t.name == "slow-think")
    # Counted as its max is measured: each of its two loops took longer than the budget (the
    # iterations that skipped it while it was busy are the same overrun, not more).
    assert slow_stats.loops == 2
    assert slow_stats.overruns == 2
    assert slow_stats.max_time > 0.02


def test_late_warnings_are_rate_limited(
    make_app: MakeApp, journal: Journal, caplog: pytest.LogCaptureFixture
) -> None:
    app = make_app({"/fawkes/mainapp/max_thread_time": 5_000})
    slow = HookThread("slowpoke", WakeupHook.ACT, journal, sleep=0.03)
    app.thread_manager.add(slow)
    caplog.set_level(logging.WARNING, logger="fawkes.mainloop")
    for _ in range(6):
        app.step()
        slow.wait_loop_done(5.0)
    assert slow.statistics().loops == 6
    warnings = [r for r in caplog.records if "slowpoke" in r.getMessage()]
    assert len(warnings) == 1  # at most one per LATE_WARNING_INTERVAL (5 s)
    ml = app.statistics().mainloop
    assert next(t for t in ml.threads if t.name == "slowpoke").overruns == 6


def test_no_limit_waits_for_every_thread(make_app: MakeApp, journal: Journal) -> None:
    app = make_app({"/fawkes/mainapp/max_thread_time": 0})
    app.thread_manager.add(
        [
            HookThread("slow", WakeupHook.THINK, journal, sleep=0.08),
            HookThread("next", WakeupHook.SKILL, journal),
        ]
    )
    app.step()
    slow_run, next_run = journal.runs("slow")[0], journal.runs("next")[0]
    assert next_run.start >= slow_run.end
    assert app.mainloop.statistics().max_thread_time == 0.0


def _record_starts(app: Application) -> list[float]:
    """Make the loop record the start time of every iteration (in the loop's thread)."""
    starts: list[float] = []
    iterate = app.mainloop.iterate

    def recording() -> None:
        starts.append(time.perf_counter())
        iterate()

    app.mainloop.iterate = recording  # type: ignore[method-assign]
    return starts


def test_padding_keeps_the_desired_period(make_app: MakeApp, journal: Journal) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 50_000})
    app.thread_manager.add(HookThread("pre", WakeupHook.PRE_LOOP, journal))
    starts = _record_starts(app)
    app.start()
    assert wait_until(lambda: len(journal.runs()) >= 9, 10.0)
    app.stop()
    assert len(journal.runs()) >= 9  # the hook threads took part
    periods = [b - a for a, b in itertools.pairwise(starts)]
    assert 0.045 <= statistics.mean(periods) <= 0.080
    # Never a burst: drift-free padding shortens a period by at most 10 % to catch up.
    assert min(periods) >= 0.040
    st = app.statistics().mainloop
    assert st.desired_period == pytest.approx(0.05)
    assert 0.045 <= st.mean_period <= 0.080


def test_a_late_iteration_resynchronises_instead_of_catching_up(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app(
        {"/fawkes/mainapp/desired_loop_time": 30_000, "/fawkes/mainapp/max_thread_time": 0}
    )

    class Hiccup(HookThread):
        def loop(self) -> None:
            self.sleep = 0.12 if len(self.journal.runs()) == 2 else 0.0
            super().loop()

    app.thread_manager.add(Hiccup("hiccup", WakeupHook.PRE_LOOP, journal))
    starts = _record_starts(app)
    app.start()
    assert wait_until(lambda: len(journal.runs()) >= 7, 10.0)
    app.stop()
    after = [b - a for a, b in itertools.pairwise(starts[3:])]
    # Catching up would run the iterations after the hiccup back to back (~0 s apart).
    assert min(after) >= 0.015
    assert app.statistics().mainloop.resyncs >= 1


class _LateWake(threading.Event):
    """The loop's stop event, whose third padding wait returns 20 ms late."""

    def __init__(self) -> None:
        super().__init__()
        self.waits = 0

    def wait(self, timeout: float | None = None) -> bool:
        self.waits += 1
        result = super().wait(timeout)
        if self.waits == 3 and not result:
            time.sleep(0.02)
        return result


def test_a_late_wake_up_resynchronises_instead_of_shortening_the_next_period(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 50_000})
    app.thread_manager.add(HookThread("pre", WakeupHook.PRE_LOOP, journal))
    late = _LateWake()
    app.mainloop._stop = late  # the padding waits on it
    starts = _record_starts(app)
    app.start()
    assert wait_until(lambda: len(starts) >= 7, 10.0)
    app.stop()
    assert late.waits >= 3
    periods = [b - a for a, b in itertools.pairwise(starts)]
    assert max(periods) >= 0.065  # the late one
    assert min(periods) >= 0.040  # and no short one after it to catch up
    assert app.statistics().mainloop.resyncs >= 1


def test_desired_loop_time_zero_runs_back_to_back(make_app: MakeApp, journal: Journal) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 0})
    app.thread_manager.add(HookThread("t", WakeupHook.THINK, journal))
    app.start()
    assert wait_until(lambda: len(journal.runs()) >= 50, 10.0)
    app.stop()
    st = app.statistics().mainloop
    assert st.desired_period == 0.0
    assert st.resyncs == 0
    assert st.loop_time_overruns == 0


def test_looptime_warning_when_an_iteration_takes_too_long(
    make_app: MakeApp,
    journal: Journal,
    caplog: pytest.LogCaptureFixture,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(mainloop_module, "GRACE_ITERATIONS", 0)
    app = make_app(
        {"/fawkes/mainapp/desired_loop_time": 10_000, "/fawkes/mainapp/max_thread_time": 0}
    )
    app.thread_manager.add(HookThread("long", WakeupHook.THINK, journal, sleep=0.03))
    caplog.set_level(logging.WARNING, logger="fawkes.mainloop")
    app.step()
    [warning] = [r for r in caplog.records if "main loop iteration took" in r.getMessage()]
    # it names who took the time
    assert "slowest: hook THINK" in warning.getMessage() and "'long'" in warning.getMessage()
    assert app.statistics().mainloop.loop_time_overruns == 1


def test_looptime_warnings_can_be_disabled(
    make_app: MakeApp, journal: Journal, caplog: pytest.LogCaptureFixture
) -> None:
    app = make_app(
        {
            "/fawkes/mainapp/desired_loop_time": 10_000,
            "/fawkes/mainapp/max_thread_time": 0,
            "/fawkes/mainapp/enable_looptime_warnings": False,
        }
    )
    app.thread_manager.add(HookThread("long", WakeupHook.THINK, journal, sleep=0.03))
    caplog.set_level(logging.WARNING, logger="fawkes.mainloop")
    app.step()
    assert not any("main loop iteration took" in r.getMessage() for r in caplog.records)
    assert app.statistics().mainloop.loop_time_overruns == 1  # still counted


def test_config_defaults_and_bad_values(
    make_app: MakeApp, caplog: pytest.LogCaptureFixture
) -> None:
    with Application() as plain:
        st = plain.statistics().mainloop
    assert st.desired_period == pytest.approx(0.033333)
    assert st.max_thread_time == pytest.approx(0.066666)
    assert st.executor == "threaded"
    caplog.set_level(logging.ERROR, logger="fawkes.mainloop")
    bad = make_app({"/fawkes/mainapp/desired_loop_time": "fast"}).statistics().mainloop
    assert bad.desired_period == pytest.approx(0.033333)
    assert any("desired_loop_time" in r.getMessage() for r in caplog.records)
