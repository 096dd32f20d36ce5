"""Issue 17 items 3 and 4: an overrun belongs to the thread whose loop took the time, it is
counted as the thread's max is measured, and the first loops after start or load are not
warned about.

A 20 ms budget against 150-200 ms sleeps: functional bounds a loaded machine passes.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import pytest

from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.mainloop.statistics import MainLoopStatistics

from ._support import HookThread, Journal

MakeApp = Callable[..., Application]
BUDGET_US = 20_000


class SlowOnce(Thread, BlockedTimingAspect):
    """Its once() (first-loop set-up) is slow, every loop() is quick."""

    def __init__(self, name: str, hook: WakeupHook, once_time: float) -> None:
        super().__init__(name=name)
        self.wakeup_hook = hook
        self.once_time = once_time

    def once(self) -> None:
        time.sleep(self.once_time)

    def loop(self) -> None:
        pass


class SlowFirstLoops(Thread, BlockedTimingAspect):
    """Its first ``n`` loops are slow (warming up), then quick."""

    wakeup_hook = WakeupHook.THINK

    def __init__(self, n: int, took: float) -> None:
        super().__init__(name="warming-up")
        self.n = n
        self.took = took
        self.loops = 0

    def loop(self) -> None:
        self.loops += 1
        if self.loops <= self.n:
            time.sleep(self.took)


def thread_stats(st: MainLoopStatistics, name: str) -> tuple[int, float]:
    t = next(t for t in st.threads if t.name == name)
    return t.overruns, t.max_time


def consistent(st: MainLoopStatistics) -> None:
    """Overruns and max are one measurement: overruns imply a max above the budget."""
    for t in st.threads:
        if t.overruns:
            assert t.max_time > st.max_thread_time, t
    for h in st.hooks:
        if h.overruns:
            assert h.max_time >= st.max_thread_time, h


def warnings_of(caplog: pytest.LogCaptureFixture) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]


@pytest.mark.parametrize("executor", ["threaded", "inline"])
def test_a_thread_waiting_for_its_turn_is_not_blamed(
    make_app: MakeApp, journal: Journal, caplog: pytest.LogCaptureFixture, executor: str
) -> None:
    app = make_app(
        {
            "/fawkes/mainapp/max_thread_time": BUDGET_US,
            "/fawkes/mainapp/desired_loop_time": 0,
            "/fawkes/mainapp/executor": executor,
        }
    )
    quick = SlowOnce("quick-loop", WakeupHook.ACT, once_time=0.15)
    app.thread_manager.add([quick, HookThread("other", WakeupHook.ACT, journal)])
    caplog.set_level(logging.DEBUG, logger="fawkes.mainloop")
    for _ in range(5):
        app.step()
        assert quick.wait_loop_done(5.0)
    st = app.statistics().mainloop
    overruns, max_time = thread_stats(st, "quick-loop")
    assert (overruns, max_time < 0.02) == (0, True)  # its loops were quick: no overrun
    assert thread_stats(st, "other")[0] == 0
    consistent(st)
    assert warnings_of(caplog) == []


def test_the_slow_thread_is_named_and_not_its_neighbour(
    make_app: MakeApp, journal: Journal, caplog: pytest.LogCaptureFixture
) -> None:
    app = make_app({"/fawkes/mainapp/max_thread_time": BUDGET_US})
    slow = HookThread("planner", WakeupHook.ACT, journal, sleep=0.15)
    clock = HookThread("clock", WakeupHook.ACT, journal)
    app.thread_manager.add([clock, slow])
    caplog.set_level(logging.WARNING, logger="fawkes.mainloop")
    for _ in range(4):  # beyond the grace of the first loops
        app.step()
        assert slow.wait_loop_done(5.0)
    st = app.statistics().mainloop
    assert thread_stats(st, "planner")[0] == 4
    assert thread_stats(st, "clock")[0] == 0
    consistent(st)
    [warning] = warnings_of(caplog)
    assert warning.startswith("thread 'planner' at hook ACT exceeded max_thread_time")
    assert "its loop took" in warning and "clock" not in warning


def test_first_loops_after_a_load_are_counted_but_not_warned(
    make_app: MakeApp, caplog: pytest.LogCaptureFixture
) -> None:
    app = make_app({"/fawkes/mainapp/max_thread_time": BUDGET_US})
    t = SlowFirstLoops(n=2, took=0.15)
    app.thread_manager.add(t)
    caplog.set_level(logging.DEBUG, logger="fawkes.mainloop")
    for _ in range(6):
        app.step()
        assert t.wait_loop_done(5.0)
    st = app.statistics().mainloop
    overruns, max_time = thread_stats(st, "warming-up")
    assert overruns == 2 and max_time > 0.02  # what happened is counted
    consistent(st)
    assert warnings_of(caplog) == []
    grace = [r for r in caplog.records if "not warned in the first" in r.getMessage()]
    assert len(grace) == 2 and all(r.levelno == logging.DEBUG for r in grace)
