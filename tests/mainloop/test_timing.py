"""Main-loop timing (SPEC §9): max_thread_time overruns, padding, loop-time warnings, resync.

No assertion here bounds wall-clock time from above (a loaded machine would break it): the
overrun test orders events with a thread that blocks until released, and the pacing tests run
the loop's clock and padding waits on a :class:`FakeClock`, so periods are exact. What remains
are lower bounds (a thread that sleeps 30 ms took at least 30 ms).
"""

from __future__ import annotations

import itertools
import logging
import threading
import time
from collections.abc import Callable

import pytest

from fawkes import Application
from fawkes.aspect import WakeupHook
from fawkes.mainloop import executor
from fawkes.mainloop import mainloop as mainloop_module
from fawkes.testing import FakeClock, wait_until

from ._support import HookThread, Journal, Run

MakeApp = Callable[..., Application]


class _Gated(HookThread):
    """A hook thread whose every ``loop()`` blocks until the test releases it (bounded)."""

    def __init__(self, name: str, hook: WakeupHook, journal: Journal) -> None:
        super().__init__(name, hook, journal)
        self.hook = hook
        self.gate = threading.Semaphore(0)

    def loop(self) -> None:
        start = time.perf_counter()
        released = self.gate.acquire(timeout=GATE_TIMEOUT)
        self.journal.add(Run(self.name, self.hook, start, time.perf_counter(), 0, None))
        assert released, f"{self.name}: not released within {GATE_TIMEOUT} s"


#: Bound of a gated loop's wait for the test (seconds): only reached if the test is broken.
GATE_TIMEOUT = 30.0
#: The loop budget of the overrun test (``max_thread_time``, seconds).
BUDGET = 0.02


def test_overrun_goes_on_without_the_slow_thread_and_it_rejoins_later(
    make_app: MakeApp,
    journal: Journal,
    caplog: pytest.LogCaptureFixture,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # The slow thread blocks until released, so "the iteration went on without it" is an
    # order of events, not a wall-clock bound (which a loaded machine can break).
    monkeypatch.setattr(executor, "GRACE_LOOPS", 0)  # warn about the very first loop too
    app = make_app(
        {
            "/fawkes/mainapp/max_thread_time": int(BUDGET * 1e6),
            "/fawkes/mainapp/desired_loop_time": 0,
        }
    )
    slow = _Gated("slow-think", WakeupHook.THINK, journal)
    skill = HookThread("skill", WakeupHook.SKILL, journal)
    app.thread_manager.add([slow, skill])
    caplog.set_level(logging.WARNING, logger="fawkes.mainloop")

    app.step()
    stepped = time.perf_counter()
    assert slow.busy()  # the step ended while THINK's thread was still in its loop
    # Two more iterations while it is busy: they skip it.
    app.step(2)
    assert slow.busy()
    assert wait_until(lambda: len(journal.runs("skill")) == 3)
    skill_run = journal.runs("skill")[0]
    time.sleep(BUDGET)  # its loop surely takes longer than the budget
    slow.gate.release()
    assert slow.wait_loop_done(5.0)
    slow_run = journal.runs("slow-think")[0]
    # SKILL did not wait for THINK: it ran, and the step returned, before THINK's loop ended.
    assert slow_run.start < skill_run.start < slow_run.end
    assert stepped < slow_run.end
    # The slow thread was not killed.
    assert slow.is_running()
    # Missed wake-ups are not queued: after its loop it does not run the skipped ones.
    time.sleep(0.05)
    assert slow.statistics().loops == 1
    assert len(journal.runs("skill")) == 3

    # It takes part again in later iterations.
    app.step()
    time.sleep(BUDGET)
    slow.gate.release()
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
    assert slow_stats.max_time > BUDGET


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


class _FakePacing(threading.Event):
    """The main loop's pacing on a :class:`FakeClock`: its monotonic clock and its stop event.

    Installed as the loop's clock (``mainloop._perf``) and as its stop event (the padding
    waits on it), a padding wait of ``t`` seconds moves the fake clock by ``t`` at once (plus
    ``late`` for the wait numbered ``late_wait``), so every period is exact and the test
    checks the schedule, not the machine's load.
    """

    def __init__(self, late_wait: int = 0, late: float = 0.0) -> None:
        super().__init__()
        self.clock = FakeClock(0.0)
        self.waits = 0
        self.late_wait = late_wait
        self.late = late

    def now(self) -> float:
        return float(self.clock.now())

    def wait(self, timeout: float | None = None) -> bool:
        if self.is_set() or timeout is None:
            return super().wait(timeout)
        self.waits += 1
        self.clock.advance(timeout + (self.late if self.waits == self.late_wait else 0.0))
        return self.is_set()


def _fake_pacing(
    app: Application, monkeypatch: pytest.MonkeyPatch, late_wait: int = 0, late: float = 0.0
) -> _FakePacing:
    pacing = _FakePacing(late_wait, late)
    monkeypatch.setattr(mainloop_module, "_perf", pacing.now)
    app.mainloop._stop = pacing
    app.mainloop._pad_in_executor = False  # the padding is the fake stop event's wait
    return pacing


def _record_starts(app: Application, pacing: _FakePacing, work: float = 0.0) -> list[float]:
    """Make the loop record the (fake) start time of every iteration, which takes ``work``."""
    starts: list[float] = []
    iterate = app.mainloop.iterate

    def recording() -> None:
        starts.append(pacing.now())
        pacing.clock.advance(work)
        iterate()

    app.mainloop.iterate = recording  # type: ignore[method-assign]
    return starts


def test_padding_keeps_the_desired_period(
    make_app: MakeApp, journal: Journal, monkeypatch: pytest.MonkeyPatch
) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 50_000})
    app.thread_manager.add(HookThread("pre", WakeupHook.PRE_LOOP, journal))
    pacing = _fake_pacing(app, monkeypatch)
    starts = _record_starts(app, pacing, work=0.01)  # 10 ms of work, padded to 50 ms
    app.start()
    assert wait_until(lambda: len(journal.runs()) >= 9, 10.0)
    app.stop()
    assert len(journal.runs()) >= 9  # the hook threads took part
    periods = [b - a for a, b in itertools.pairwise(starts)]
    # Drift-free padding: every period is the desired one, never a burst.
    assert periods == pytest.approx([0.05] * len(periods), abs=1e-5)
    st = app.statistics().mainloop
    assert st.desired_period == pytest.approx(0.05)
    assert st.mean_period == pytest.approx(0.05, abs=1e-5)
    assert st.resyncs == 0


def test_a_late_iteration_resynchronises_instead_of_catching_up(
    make_app: MakeApp, journal: Journal, monkeypatch: pytest.MonkeyPatch
) -> None:
    app = make_app(
        {"/fawkes/mainapp/desired_loop_time": 30_000, "/fawkes/mainapp/max_thread_time": 0}
    )
    pacing = _fake_pacing(app, monkeypatch)

    class Hiccup(HookThread):
        def loop(self) -> None:
            if len(self.journal.runs()) == 2:
                pacing.clock.advance(0.12)  # the third iteration takes four periods
            super().loop()

    app.thread_manager.add(Hiccup("hiccup", WakeupHook.PRE_LOOP, journal))
    starts = _record_starts(app, pacing)
    app.start()
    assert wait_until(lambda: len(journal.runs()) >= 7, 10.0)
    app.stop()
    assert starts[3] - starts[2] == pytest.approx(0.12, abs=1e-5)
    after = [b - a for a, b in itertools.pairwise(starts[3:])]
    # Catching up would run the iterations after the hiccup back to back (0 s apart).
    assert after == pytest.approx([0.03] * len(after), abs=1e-5)
    assert app.statistics().mainloop.resyncs >= 1


def test_a_late_wake_up_resynchronises_instead_of_shortening_the_next_period(
    make_app: MakeApp, journal: Journal, monkeypatch: pytest.MonkeyPatch
) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 50_000})
    app.thread_manager.add(HookThread("pre", WakeupHook.PRE_LOOP, journal))
    pacing = _fake_pacing(app, monkeypatch, late_wait=3, late=0.02)  # third wait 20 ms late
    starts = _record_starts(app, pacing)
    app.start()
    assert wait_until(lambda: len(starts) >= 7, 10.0)
    app.stop()
    assert pacing.waits >= 3
    periods = [b - a for a, b in itertools.pairwise(starts)]
    expected = [0.05] * len(periods)
    expected[2] = 0.07  # the late one; no short one after it to catch up
    assert periods == pytest.approx(expected, abs=1e-5)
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
