"""The life-cycle state of a fawkes Thread (issue 11 item 2) and its wake-up channel.

``Thread.thread_state`` is one ``ThreadState`` whose values exclude each other (NEW, SLEEPING, BUSY,
STOPPING, STOPPED), replacing the flags ``started``/``stop_requested``/``sleeping``/``in_loop``.
The queries ``started()``, ``busy()`` and ``stop_requested()`` are read off it. The wake-up
channel of a started WAIT_FOR_WAKEUP thread is a file descriptor, closed when the thread ends.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable, Iterator

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fawkes.core import OpMode, Thread, ThreadState, WakeChannel

WAIT = 5.0


def wait_until(predicate: Callable[[], bool], timeout: float = WAIT) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.001)
    return predicate()


class Gated(Thread):
    """A WAIT_FOR_WAKEUP thread whose loop blocks while ``gate`` is cleared."""

    def __init__(self, name: str) -> None:
        super().__init__(name, OpMode.WAIT_FOR_WAKEUP)
        self.gate = threading.Event()
        self.gate.set()
        self.in_loop = threading.Event()
        self.loops = 0

    def loop(self) -> None:
        self.loops += 1
        self.in_loop.set()
        assert self.gate.wait(WAIT)


@pytest.fixture
def threads() -> Iterator[list[Thread]]:
    started: list[Thread] = []
    yield started
    for t in started:
        t.stop()
    for t in started:
        assert t.join(WAIT), f"{t.name} did not end"


def test_wait_for_wakeup_states_in_order(threads: list[Thread]) -> None:
    t = Gated("states")
    assert t.thread_state is ThreadState.NEW and not t.started() and not t.busy()
    threads.append(t)
    t.start()
    assert t.thread_state is ThreadState.SLEEPING and t.started() and not t.busy()
    t.gate.clear()
    assert t.wakeup_if_idle()
    assert t.in_loop.wait(WAIT)
    assert t.thread_state is ThreadState.BUSY and t.busy()
    assert t.wakeup_if_idle() is False  # busy: skipped
    t.gate.set()
    assert t.wait_loop_done(WAIT)
    assert t.thread_state is ThreadState.SLEEPING and not t.busy()
    t.stop()
    assert t.thread_state is ThreadState.STOPPED and t.stop_requested()
    assert t.join(WAIT)
    assert t.thread_state is ThreadState.STOPPED and t.started() and t.loops == 1
    assert t.wakeup() is False and t.wakeup_if_idle() is False


def test_stop_while_busy_is_stopping_until_the_loop_ends(threads: list[Thread]) -> None:
    t = Gated("stopping")
    threads.append(t)
    t.start()
    t.gate.clear()
    t.wakeup()
    assert t.in_loop.wait(WAIT)
    t.cancel()
    assert t.thread_state is ThreadState.STOPPING and t.stop_requested() and t.busy()
    assert t.wait_loop_done(0.05) is False  # the running loop is not interrupted
    t.gate.set()
    assert t.join(WAIT)
    assert t.thread_state is ThreadState.STOPPED and not t.busy() and t.loops == 1


def test_cancel_before_start_is_stopped_and_a_later_start_ends_at_once() -> None:
    t = Gated("never")
    called: list[Thread] = []
    t.wakeup(called.append)
    assert t.thread_state is ThreadState.NEW and t.busy()  # a queued wake-up is pending work
    t.cancel()
    assert t.thread_state is ThreadState.STOPPED and called == [t] and not t.busy()
    assert not t.started()
    t.start()
    assert t.started() and t.join(WAIT)
    assert t.loops == 0 and t.thread_state is ThreadState.STOPPED


def test_continuous_thread_is_busy_for_its_whole_run(threads: list[Thread]) -> None:
    class Spin(Thread):
        def loop(self) -> None:
            time.sleep(0.001)

    t = Spin("spin")
    threads.append(t)
    t.start()
    assert t.thread_state is ThreadState.BUSY
    assert wait_until(lambda: t.statistics().loops >= 2)
    assert t.wakeup_if_idle() is False and t.thread_state is ThreadState.BUSY
    t.stop()
    assert t.thread_state in (ThreadState.STOPPING, ThreadState.STOPPED)
    assert t.join(WAIT) and t.thread_state is ThreadState.STOPPED


def test_a_failed_loop_ends_in_stopped(threads: list[Thread]) -> None:
    class Quitter(Thread):
        def loop(self) -> None:
            raise SystemExit("bye")

    t = Quitter("quitter", OpMode.WAIT_FOR_WAKEUP)
    threads.append(t)
    t.start()
    t.wakeup()
    assert t.join(WAIT)
    assert t.thread_state is ThreadState.STOPPED and t.failure() is not None


def test_inline_failure_of_a_sleeping_thread_releases_it() -> None:
    """A started thread failing in run_inline() (inline executor) goes SLEEPING -> STOPPED,
    and its own Python thread, asleep on the channel, wakes and ends."""

    class Quitter(Thread):
        def loop(self) -> None:
            raise SystemExit("bye")

    t = Quitter("inline-quitter", OpMode.WAIT_FOR_WAKEUP)
    t.start()
    assert t.thread_state is ThreadState.SLEEPING
    t.run_inline()
    assert t.thread_state is ThreadState.STOPPED
    assert t.join(WAIT)


def _open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="counts /proc/self/fd")
def test_wake_channels_are_closed_when_the_threads_end() -> None:
    before = _open_fds()
    ts = [Gated(f"fd-{i}") for i in range(10)]
    for t in ts:
        t.start()
    assert _open_fds() >= before + 10  # one channel per started WAIT_FOR_WAKEUP thread
    for t in ts:
        t.wakeup()
    for t in ts:
        assert t.wait_loop_done(WAIT)
        t.stop()
    for t in ts:
        assert t.join(WAIT)
    assert _open_fds() == before


def test_wake_channel_signal_then_wait() -> None:
    ch = WakeChannel()
    try:
        assert ch.wait(0.01) is False  # nothing signalled: times out
        ch.signal()
        assert ch.wait(WAIT) is True  # consumed
        assert ch.wait(0.01) is False
        ch.signal()
        ch.sleep()  # returns at once: the signal was there
        woke = threading.Event()

        def sleeper() -> None:
            ch.sleep()
            woke.set()

        p = threading.Thread(target=sleeper, daemon=True)
        p.start()
        assert not woke.wait(0.05)
        ch.signal()
        assert woke.wait(WAIT)
        p.join(WAIT)
    finally:
        ch.close()
    ch.close()  # idempotent


_OPS = st.lists(st.sampled_from(["wakeup", "wakeup_if_idle", "pause", "resume"]), max_size=25)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ops=_OPS, stop_early=st.booleans())
def test_random_wakeups_each_run_one_loop_or_are_called_back(
    ops: list[str], stop_early: bool
) -> None:
    """Any sequence of wake-ups against a thread whose loop may be held: every accepted
    wake-up runs exactly one loop or (if the thread stopped first) is called back without
    one; a refused one is never called back; the state ends STOPPED and nothing is busy."""
    t = Gated("random")
    t.start()
    calls: list[int] = []
    accepted: list[int] = []
    try:
        for i, op in enumerate(ops):
            if op == "pause":
                t.gate.clear()
            elif op == "resume":
                t.gate.set()
            else:
                wake = t.wakeup if op == "wakeup" else t.wakeup_if_idle
                if wake(lambda _t, i=i: calls.append(i)):
                    accepted.append(i)
            assert t.thread_state in (ThreadState.SLEEPING, ThreadState.BUSY)
        if stop_early:
            t.cancel()
        t.gate.set()
        if not stop_early:
            assert t.wait_loop_done(WAIT)
            assert t.loops == len(accepted)
    finally:
        t.gate.set()
        t.stop()
        assert t.join(WAIT)
    assert t.thread_state is ThreadState.STOPPED and not t.busy()
    assert sorted(calls) == accepted  # each accepted wake-up answered once, none other
    assert t.loops <= len(accepted)
