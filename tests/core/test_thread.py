"""Tests of fawkes.core.Thread: opmodes, counted wake-ups, done callbacks, errors, stop."""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections.abc import Callable, Iterator

import pytest

from fawkes._context import current_fawkes_thread_name
from fawkes.core import OpMode, Thread, ThreadStatistics
from fawkes.errors import ThreadError

WAIT = 5.0  # generous upper bound for anything that should happen "soon"


def wait_until(predicate: Callable[[], bool], timeout: float = WAIT) -> bool:
    """Poll ``predicate`` until it holds or ``timeout`` passed; return the last result."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.001)
    return predicate()


@pytest.fixture
def threads() -> Iterator[list[Thread]]:
    """Threads appended here are stopped and joined after the test, and checked gone."""
    started: list[Thread] = []
    yield started
    for t in started:
        t.stop()
    for t in started:
        assert t.join(WAIT), f"{t.name} did not end"
    alive = {p.name for p in threading.enumerate()}
    assert not alive & {t.name for t in started}


class Recorder(Thread):
    """Records its life cycle calls; loop() blocks while ``gate`` is cleared."""

    def __init__(self, name: str, opmode: OpMode | None = OpMode.WAIT_FOR_WAKEUP) -> None:
        super().__init__(name, opmode)
        self.calls: list[str] = []
        self.gate = threading.Event()
        self.gate.set()
        self.in_loop = threading.Event()
        self.seen_names: list[str | None] = []

    def once(self) -> None:
        self.calls.append("once")

    def loop(self) -> None:
        self.calls.append("loop")
        self.seen_names.append(current_fawkes_thread_name())
        self.in_loop.set()
        assert self.gate.wait(WAIT)


def test_defaults_name_and_opmode_resolution() -> None:
    class Plain(Thread):
        pass

    class Blocked(Thread):
        def _default_opmode(self) -> OpMode:
            return OpMode.WAIT_FOR_WAKEUP

    t = Plain()
    assert t.name == "Plain" and t.opmode is None
    assert t.resolved_opmode() is OpMode.CONTINUOUS
    b = Blocked("b1")
    assert b.name == "b1" and b.opmode is None
    assert b.resolved_opmode() is OpMode.WAIT_FOR_WAKEUP
    b.opmode = OpMode.CONTINUOUS  # settable before start
    assert b.opmode is OpMode.CONTINUOUS and b.resolved_opmode() is OpMode.CONTINUOUS
    assert not t.started() and not t.is_running() and not t.busy()
    assert t.join(0) is True  # never started
    with pytest.raises(TypeError):
        Thread(opmode="continuous")  # type: ignore[arg-type]


def test_start_resolves_opmode_and_rejects_second_start(threads: list[Thread]) -> None:
    class Blocked(Thread):
        def _default_opmode(self) -> OpMode:
            return OpMode.WAIT_FOR_WAKEUP

    t = Blocked("resolve-me")
    threads.append(t)
    t.start()
    assert t.opmode is OpMode.WAIT_FOR_WAKEUP and t.started() and t.is_running()
    with pytest.raises(ThreadError, match="resolve-me"):
        t.start()
    with pytest.raises(ThreadError, match="after start"):
        t.opmode = OpMode.CONTINUOUS


def test_python_thread_is_named_daemon_and_marked(threads: list[Thread]) -> None:
    t = Recorder("marked-thread")
    threads.append(t)
    t.start()
    py = next(p for p in threading.enumerate() if p.name == "marked-thread")
    assert py.daemon
    assert getattr(py, "fawkes_thread_name", None) == "marked-thread"
    assert t.wakeup()
    assert t.wait_loop_done(WAIT)
    assert t.seen_names == ["marked-thread"]


def test_wait_for_wakeup_first_wakeup_runs_once_then_loop(threads: list[Thread]) -> None:
    t = Recorder("w4w-once")
    threads.append(t)
    t.start()
    time.sleep(0.05)
    assert t.calls == []  # nothing runs without a wake-up
    assert t.wakeup()
    assert t.wait_loop_done(WAIT)
    assert t.calls == ["once", "loop"]
    assert t.wakeup()
    assert t.wait_loop_done(WAIT)
    assert t.calls == ["once", "loop", "loop"]
    assert t.statistics().loops == 2


def test_three_wakeups_during_a_loop_give_three_more_loops(threads: list[Thread]) -> None:
    t = Recorder("counted")
    threads.append(t)
    t.start()
    t.gate.clear()
    t.wakeup()
    assert t.in_loop.wait(WAIT)
    for _ in range(3):
        assert t.wakeup()
    assert t.busy()
    t.gate.set()
    assert t.wait_loop_done(WAIT)
    assert t.calls.count("loop") == 4
    assert not t.busy()


def test_coalesced_wakeups_during_a_loop_give_one_more_loop(threads: list[Thread]) -> None:
    t = Recorder("coalesced")
    t.set_coalesce_wakeups(True)
    assert t.coalesce_wakeups
    threads.append(t)
    t.start()
    t.gate.clear()
    t.wakeup()
    assert t.in_loop.wait(WAIT)
    done: list[int] = []

    def callback(i: int) -> Callable[[Thread], None]:
        return lambda _t: done.append(i)

    for i in range(3):
        assert t.wakeup(callback(i))
    t.gate.set()
    assert t.wait_loop_done(WAIT)
    assert t.calls.count("loop") == 2
    assert wait_until(lambda: len(done) == 3)
    assert sorted(done) == [0, 1, 2]  # every collapsed wake-up is called back


def test_wakeups_before_start_are_kept(threads: list[Thread]) -> None:
    t = Recorder("early")
    t.wakeup()
    t.wakeup()
    assert t.busy()
    threads.append(t)
    t.start()
    assert t.wait_loop_done(WAIT)
    assert t.calls == ["once", "loop", "loop"]


def test_continuous_loops_repeatedly_and_ignores_wakeup(threads: list[Thread]) -> None:
    class Spinner(Thread):
        def __init__(self) -> None:
            super().__init__("spinner")
            self.onces = 0
            self.loops = 0

        def once(self) -> None:
            self.onces += 1

        def loop(self) -> None:
            self.loops += 1
            time.sleep(0.001)

    t = Spinner()
    assert t.resolved_opmode() is OpMode.CONTINUOUS
    threads.append(t)
    t.start()
    assert wait_until(lambda: t.loops >= 5)
    assert t.onces == 1
    called: list[Thread] = []
    assert t.wakeup(called.append) is False
    assert t.wakeup_if_idle(called.append) is False
    assert t.busy()  # a running CONTINUOUS thread is always busy
    t.stop()
    assert t.join(WAIT)
    assert called == []  # an ignored wake-up never calls back
    assert t.statistics().loops == t.loops
    assert not t.busy()


def test_continuous_thread_without_a_loop_sleeps_until_stopped(threads: list[Thread]) -> None:
    """A CONTINUOUS thread that does not override loop() does not spin an empty loop.

    (A test plugin of two such threads once held the interpreter lock so much that a web
    request starved for a minute on a loaded machine.)"""

    class Idle(Thread):
        def __init__(self) -> None:
            super().__init__("idle")
            self.onces = 0

        def once(self) -> None:
            self.onces += 1

    t = Idle()
    threads.append(t)
    t.start()
    assert wait_until(lambda: t.onces == 1)
    time.sleep(0.2)
    assert t.statistics().loops == 0  # an empty loop() would have run ~10^5 times by now
    assert t.busy()
    t.stop()
    assert t.join(WAIT)


def test_exception_in_loop_is_logged_counted_and_thread_goes_on(
    threads: list[Thread], caplog: pytest.LogCaptureFixture
) -> None:
    class Faulty(Thread):
        def __init__(self) -> None:
            super().__init__("faulty-thread", OpMode.WAIT_FOR_WAKEUP)
            self.loops = 0

        def loop(self) -> None:
            self.loops += 1
            if self.loops == 1:
                raise RuntimeError("boom in loop")

    t = Faulty()
    threads.append(t)
    done = threading.Event()
    caplog.set_level(logging.ERROR, logger="fawkes.thread")
    t.start()
    assert t.wakeup(lambda _t: done.set())
    assert done.wait(WAIT)  # called back although loop() raised
    assert t.wakeup()
    assert t.wait_loop_done(WAIT)
    assert t.loops == 2 and t.is_running()
    stats = t.statistics()
    assert (stats.loops, stats.exceptions) == (2, 1)
    records = [r for r in caplog.records if r.name == "fawkes.thread"]
    assert len(records) == 1
    assert "faulty-thread" in records[0].getMessage()
    assert records[0].exc_info is not None and "boom in loop" in caplog.text


def test_exception_in_once_is_counted_and_loop_still_runs(
    threads: list[Thread], caplog: pytest.LogCaptureFixture
) -> None:
    class BadOnce(Recorder):
        def once(self) -> None:
            raise ValueError("once failed")

    t = BadOnce("bad-once")
    threads.append(t)
    caplog.set_level(logging.ERROR, logger="fawkes.thread")
    t.start()
    t.wakeup()
    assert t.wait_loop_done(WAIT)
    assert t.calls == ["loop"]
    assert t.statistics().exceptions == 1
    assert "bad-once" in caplog.text and "once failed" in caplog.text


def test_done_callback_runs_in_the_thread_after_the_loop(threads: list[Thread]) -> None:
    t = Recorder("callback-thread")
    threads.append(t)
    t.start()
    seen: list[tuple[Thread, list[str], str, bool]] = []
    done = threading.Event()

    def on_done(thread: Thread) -> None:
        seen.append((thread, list(t.calls), threading.current_thread().name, thread.busy()))
        done.set()

    assert t.wakeup(on_done)
    assert done.wait(WAIT)
    thread, calls_then, py_name, busy_then = seen[0]
    assert thread is t
    assert calls_then == ["once", "loop"]  # the loop had finished
    assert py_name == "callback-thread"
    assert busy_then is False  # the executor may wake it again right away


def test_busy_and_wakeup_if_idle(threads: list[Thread]) -> None:
    t = Recorder("busy-thread")
    threads.append(t)
    t.start()
    assert not t.busy()
    t.gate.clear()
    assert t.wakeup_if_idle()
    assert t.in_loop.wait(WAIT)
    assert t.busy()
    assert t.wakeup_if_idle() is False  # skipped, not queued
    assert t.wait_loop_done(0.05) is False
    t.gate.set()
    assert t.wait_loop_done(WAIT)
    assert not t.busy()
    assert t.calls.count("loop") == 1


def test_stop_join_no_thread_left_and_no_loop_after_stop(threads: list[Thread]) -> None:
    class Spinner(Thread):
        def loop(self) -> None:
            time.sleep(0.001)

    w = Recorder("stop-w4w")
    c = Spinner("stop-cont")
    w.start()
    c.start()
    w.wakeup()
    assert w.wait_loop_done(WAIT)
    w.stop()
    c.cancel()
    assert w.stop_requested() and c.stop_requested()
    assert w.join(WAIT) and c.join(WAIT)
    assert not w.is_running() and not c.is_running() and w.started()
    names = {p.name for p in threading.enumerate()}
    assert "stop-w4w" not in names and "stop-cont" not in names
    assert w.wakeup() is False
    assert w.calls == ["once", "loop"]  # never loops again


def test_stop_drops_pending_wakeups_and_calls_them_back(threads: list[Thread]) -> None:
    t = Recorder("dropper")
    threads.append(t)
    t.start()
    t.gate.clear()
    t.wakeup()
    assert t.in_loop.wait(WAIT)
    dropped: list[Thread] = []
    t.wakeup(dropped.append)
    t.wakeup(dropped.append)
    t.stop()
    t.gate.set()
    assert t.join(WAIT)
    assert t.calls.count("loop") == 1
    assert dropped == [t, t]


def test_stop_before_start_calls_back_pending_wakeups() -> None:
    t = Recorder("never-started")
    dropped: list[Thread] = []
    t.wakeup(dropped.append)
    t.stop()
    assert dropped == [t] and not t.busy() and t.join(0)


def test_failing_done_callback_is_logged_and_thread_goes_on(
    threads: list[Thread], caplog: pytest.LogCaptureFixture
) -> None:
    def bad(_t: Thread) -> None:
        raise KeyError("callback")

    t = Recorder("cb-fail")
    threads.append(t)
    caplog.set_level(logging.ERROR, logger="fawkes.thread")
    t.start()
    t.wakeup(bad)
    ok = threading.Event()
    t.wakeup(lambda _t: ok.set())
    assert ok.wait(WAIT)
    assert "cb-fail" in caplog.text and "callback" in caplog.text


def test_run_init_and_finalize_act_as_the_thread() -> None:
    class Lifecycle(Thread):
        def __init__(self) -> None:
            super().__init__("lifecycle")
            self.names: list[str | None] = []

        def init(self) -> None:
            self.names.append(current_fawkes_thread_name())

        def prepare_finalize_user(self) -> bool:
            self.names.append(current_fawkes_thread_name())
            return False

        def finalize(self) -> None:
            self.names.append(current_fawkes_thread_name())

    t = Lifecycle()
    outside = current_fawkes_thread_name()
    t._run_init()
    assert t._run_prepare_finalize() is False
    t._run_finalize()
    assert t.names == ["lifecycle"] * 3
    assert current_fawkes_thread_name() == outside
    assert Thread().prepare_finalize_user() is True


def test_statistics_are_frozen_data(threads: list[Thread]) -> None:
    class Sleepy(Thread):
        def loop(self) -> None:
            time.sleep(0.01)

    t = Sleepy("sleepy", OpMode.WAIT_FOR_WAKEUP)
    s0 = t.statistics()
    assert s0 == ThreadStatistics("sleepy", 0, 0, 0.0, 0.0, 0.0)
    threads.append(t)
    t.start()
    for _ in range(2):
        t.wakeup()
    assert t.wait_loop_done(WAIT)
    s = t.statistics()
    assert s.name == "sleepy" and s.loops == 2 and s.exceptions == 0
    assert 0.0 < s.last_loop_time <= s.max_loop_time
    assert 0.0 < s.mean_loop_time <= s.max_loop_time
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.loops = 5  # type: ignore[misc]


def test_start_without_thread_init_is_a_clear_error() -> None:
    class Forgetful(Thread):
        def __init__(self) -> None:
            self.name = "forgetful"

    with pytest.raises(ThreadError, match=r"Thread\.__init__"):
        Forgetful().start()


def test_cooperative_mixin_init_runs() -> None:
    class Mixin:
        def __init__(self) -> None:
            super().__init__()
            self.mixin_ready = True

    class WithMixin(Thread, Mixin):
        pass

    t = WithMixin("mixed")
    assert t.mixin_ready and t.name == "mixed"
    assert "mixed" in repr(t)


def test_wait_loop_done_from_the_thread_itself_is_an_error(threads: list[Thread]) -> None:
    class SelfWaiter(Thread):
        def __init__(self) -> None:
            super().__init__("self-waiter", OpMode.WAIT_FOR_WAKEUP)
            self.errors: list[ThreadError] = []

        def loop(self) -> None:
            try:
                self.wait_loop_done(0.01)
            except ThreadError as e:
                self.errors.append(e)

    t = SelfWaiter()
    threads.append(t)
    t.start()
    t.wakeup()
    assert t.wait_loop_done(WAIT)
    assert len(t.errors) == 1 and t.errors[0].thread == "self-waiter"


def test_concurrent_wakeups_from_many_threads_are_all_counted(threads: list[Thread]) -> None:
    class Counter(Thread):
        def __init__(self) -> None:
            super().__init__("counter", OpMode.WAIT_FOR_WAKEUP)
            self.loops = 0

        def loop(self) -> None:
            self.loops += 1

    t = Counter()
    threads.append(t)
    t.start()
    callbacks: list[Thread] = []
    lock = threading.Lock()

    def on_done(thread: Thread) -> None:
        with lock:
            callbacks.append(thread)

    def produce() -> None:
        for _ in range(200):
            t.wakeup(on_done)

    producers = [threading.Thread(target=produce, name=f"producer-{i}") for i in range(3)]
    for p in producers:
        p.start()
    for p in producers:
        p.join(WAIT)
    assert not any(p.is_alive() for p in producers)
    assert t.wait_loop_done(WAIT)
    assert t.loops == 600 and t.statistics().loops == 600
    assert wait_until(lambda: len(callbacks) == 600)


class _WrappedWake(Thread):
    """Records each call of its wake-up wrapper and, in its loop, what it had seen then."""

    def __init__(self) -> None:
        super().__init__("wrapped", OpMode.WAIT_FOR_WAKEUP)
        self.wakes: list[str] = []
        self.seen_in_loop: list[int] = []

    def _wake_signal(self, signal: Callable[[], object]) -> Callable[[], object]:
        def wake() -> None:
            self.wakes.append(threading.current_thread().name)
            signal()

        return wake

    def loop(self) -> None:
        self.seen_in_loop.append(len(self.wakes))


def test_a_wake_signal_wrapper_runs_in_the_waker_once_per_wakeup_not_on_stop(
    threads: list[Thread],
) -> None:
    t = _WrappedWake()
    threads.append(t)
    t.start()
    done = threading.Semaphore(0)
    for _ in range(3):
        assert t.wakeup_if_idle(lambda _t: done.release())
        assert done.acquire(timeout=WAIT)
        assert wait_until(lambda: not t.busy())
    assert t.wakeup(lambda _t: done.release())
    assert done.acquire(timeout=WAIT)
    # called by the waker (this thread) before each loop it released, never by the thread
    assert t.wakes == [threading.current_thread().name] * 4
    assert t.seen_in_loop == [1, 2, 3, 4]
    assert wait_until(lambda: not t.busy())
    t.stop()  # a sleeping thread is released for stopping with the plain signal
    assert t.join(WAIT)
    assert len(t.wakes) == 4
