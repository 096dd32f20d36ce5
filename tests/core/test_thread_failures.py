"""Failures of a thread's loop (issue 10 items 9 and 10, SPEC §6, §24).

``SystemExit``/``KeyboardInterrupt`` in ``once()`` or ``loop()`` is a failure of the thread:
logged, counted, the thread stopped cleanly and marked failed (never busy for ever). The same
exception raised again and again is logged once with its traceback, then as a count.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Iterator

import pytest

import fawkes.core.thread as thread_module
from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.config import Configuration
from fawkes.core import OpMode, Thread

WAIT = 5.0


def wait_until(predicate: object, timeout: float = WAIT) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():  # type: ignore[operator]
            return True
        time.sleep(0.002)
    return bool(predicate())  # type: ignore[operator]


@pytest.fixture
def threads() -> Iterator[list[Thread]]:
    started: list[Thread] = []
    yield started
    for t in started:
        t.stop()
    for t in started:
        assert t.join(WAIT), f"{t.name} did not end"


class Exiting(Thread):
    """Raises ``exc`` in loop number ``at`` (1-based), else counts."""

    def __init__(
        self, name: str, exc: BaseException, at: int = 1, opmode: OpMode = OpMode.WAIT_FOR_WAKEUP
    ) -> None:
        super().__init__(name, opmode)
        self.exc = exc
        self.at = at
        self.loops = 0

    def loop(self) -> None:
        self.loops += 1
        if self.loops == self.at:
            raise self.exc
        if self.opmode is OpMode.CONTINUOUS:
            time.sleep(0.001)


@pytest.mark.parametrize("exc", [SystemExit(3), KeyboardInterrupt()], ids=["exit", "interrupt"])
def test_systemexit_in_loop_stops_the_thread_as_failed(
    threads: list[Thread], caplog: pytest.LogCaptureFixture, exc: BaseException
) -> None:
    t = Exiting("quitter", exc, at=2)
    threads.append(t)
    caplog.set_level(logging.ERROR, logger="fawkes.thread")
    t.start()
    assert t.wakeup() and t.wait_loop_done(WAIT)
    done = threading.Event()
    assert t.wakeup(lambda _t: done.set())
    assert done.wait(WAIT)  # the wake-up of the failing loop is answered
    assert t.join(WAIT) and not t.is_running()
    assert not t.busy()  # not busy for ever
    assert t.wakeup_if_idle() is False  # the executor skips it from now on
    assert not t.busy()
    failure = t.failure()
    assert failure is not None and type(exc).__name__ in failure and "loop()" in failure
    stats = t.statistics()
    assert (stats.loops, stats.exceptions) == (2, 1)
    assert stats.failed == failure
    records = [r for r in caplog.records if r.name == "fawkes.thread"]
    assert len(records) == 1 and "quitter" in records[0].getMessage()
    assert "failed" in records[0].getMessage() and records[0].exc_info is not None


def test_systemexit_in_a_continuous_loop(threads: list[Thread]) -> None:
    t = Exiting("cont-quitter", SystemExit(), at=3, opmode=OpMode.CONTINUOUS)
    threads.append(t)
    t.start()
    assert t.join(WAIT)
    assert not t.busy()
    assert t.failure() is not None and t.statistics().exceptions == 1 and t.loops == 3


def test_systemexit_in_once_skips_loop(threads: list[Thread]) -> None:
    class OnceExits(Thread):
        def __init__(self) -> None:
            super().__init__("once-exits", OpMode.WAIT_FOR_WAKEUP)
            self.loops = 0

        def once(self) -> None:
            raise SystemExit("bye")

        def loop(self) -> None:
            self.loops += 1

    t = OnceExits()
    threads.append(t)
    t.start()
    done = threading.Event()
    assert t.wakeup(lambda _t: done.set())
    assert done.wait(WAIT) and t.join(WAIT)
    assert t.loops == 0 and not t.busy()
    assert t.failure() == "SystemExit raised in once(): bye"


def test_systemexit_inline_does_not_escape_the_caller() -> None:
    t = Exiting("inline-quitter", SystemExit(1), at=1)
    t.run_inline()  # would raise SystemExit out of the main loop before the fix
    assert t.failure() is not None and t.statistics().exceptions == 1
    t.run_inline()
    assert t.loops == 1  # a failed thread does not loop again


def test_a_real_ctrl_c_in_an_inline_loop_on_the_main_thread_reaches_the_caller() -> None:
    assert threading.current_thread() is threading.main_thread()  # pytest runs tests there
    t = Exiting("inline-ctrl-c", KeyboardInterrupt(), at=1)
    with pytest.raises(KeyboardInterrupt):
        t.run_inline()
    assert t.failure() is None


class _Ticker(Thread, BlockedTimingAspect):
    wakeup_hook = WakeupHook.THINK

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.loops = 0

    def loop(self) -> None:
        self.loops += 1


class _ExitingTicker(_Ticker):
    def loop(self) -> None:
        super().loop()
        if self.loops == 2:
            raise SystemExit(0)


def test_systemexit_in_a_plugin_thread_is_in_the_fawkes_log_and_the_loop_goes_on() -> None:
    config = Configuration()
    config.set_uint("/fawkes/mainapp/desired_loop_time", 2_000)
    app = Application(config, capture_log=True)
    try:
        bad, good = _ExitingTicker("exiting-ticker"), _Ticker("good-ticker")
        app.thread_manager.add([bad, good])
        app.start()
        assert wait_until(lambda: bad.failure() is not None)
        loops = good.loops
        assert wait_until(lambda: good.loops >= loops + 5)  # the main loop goes on
        assert bad.loops == 2 and not bad.busy()
        st = {t.name: t for t in app.statistics().mainloop.threads}
        assert st["exiting-ticker"].exceptions == 1
        assert st["exiting-ticker"].failed is not None
        assert st["good-ticker"].failed is None
        cache = app.logger.cache_target
        assert cache is not None
        texts = [r.message for r in cache.records(min_level="error")]
        assert any("exiting-ticker" in m and "SystemExit" in m for m in texts), texts
    finally:
        app.stop()


# ---------------------------------------------------------------------- item 10: rate limit


class Raising(Thread):
    def __init__(self, name: str = "raiser") -> None:
        super().__init__(name, OpMode.WAIT_FOR_WAKEUP)
        self.message = "the same failure"

    def loop(self) -> None:
        raise ValueError(self.message)


def _records(caplog: pytest.LogCaptureFixture) -> list[logging.LogRecord]:
    return [r for r in caplog.records if r.name == "fawkes.thread"]


def test_identical_failures_are_logged_once_with_traceback_then_counted(
    caplog: pytest.LogCaptureFixture,
) -> None:
    t = Raising()
    caplog.set_level(logging.ERROR, logger="fawkes.thread")
    for _ in range(200):
        t.run_inline()
    assert t.statistics().exceptions == 200  # every failure is counted
    records = _records(caplog)
    assert len(records) == 1, [r.getMessage() for r in records]
    assert records[0].exc_info is not None and "the same failure" in caplog.text


def test_the_count_of_repeats_is_logged_after_the_interval(
    caplog: pytest.LogCaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(thread_module, "FAILURE_LOG_INTERVAL", 0.5)
    t = Raising()
    caplog.set_level(logging.ERROR, logger="fawkes.thread")
    for _ in range(5):
        t.run_inline()
    time.sleep(0.6)
    t.run_inline()  # the sixth, after the interval: the count of five repeats
    records = _records(caplog)
    assert len(records) == 2
    assert records[1].exc_info is None
    assert "repeated 5 more times" in records[1].getMessage()
    assert "ValueError: the same failure" in records[1].getMessage()


def test_a_different_failure_is_logged_with_its_traceback_and_flushes_the_count(
    caplog: pytest.LogCaptureFixture,
) -> None:
    t = Raising()
    caplog.set_level(logging.ERROR, logger="fawkes.thread")
    for _ in range(3):
        t.run_inline()
    t.message = "another failure"
    t.run_inline()
    records = _records(caplog)
    assert [r.exc_info is not None for r in records] == [True, False, True]
    assert "repeated 2 more times" in records[1].getMessage()
    assert "another failure" in str(records[2].exc_info[1])  # type: ignore[index]


def test_repeats_not_logged_yet_are_counted_when_the_thread_ends(
    threads: list[Thread], caplog: pytest.LogCaptureFixture
) -> None:
    t = Raising("ending-raiser")
    threads.append(t)
    caplog.set_level(logging.ERROR, logger="fawkes.thread")
    t.start()
    for _ in range(10):
        assert t.wakeup()
    assert t.wait_loop_done(WAIT)
    t.stop()
    assert t.join(WAIT)
    records = _records(caplog)
    assert len(records) == 2 and "repeated 9 more times" in records[1].getMessage()
