"""The threaded hot path's hand-offs keep the thread's semantics.

A waker that takes a thread out of SLEEPING leaves that wake-up's done callbacks in the
thread's ``woken`` slot (not in the queue of pending wake-ups), and the thread takes them
after its sleep without the state lock. A hook's end is decided by one atomic
``list.pop()`` of a token per thread, the front token going to the loop's thread when it
takes over an overdue hook. These tests drive the cases those shortcuts must get right: a
stop that comes between the wake-up and the loop, wake-ups queued while the thread is busy,
the skipped threads of a hook, a late thread finishing after its hook was taken over, and
threads of different classes sharing the hot path.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator

import pytest

from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.core import OpMode, Thread
from fawkes.core import thread as thread_module
from fawkes.core.thread import WakeChannel

from ._support import HookThread, Journal

MakeApp = Callable[..., Application]


class _Counter(Thread):
    """A WAIT_FOR_WAKEUP thread that counts its loops; a loop may wait for a gate."""

    def __init__(self, name: str = "counter") -> None:
        super().__init__(name, OpMode.WAIT_FOR_WAKEUP)
        self.loops_run = 0
        self.gate: threading.Event | None = None
        self.in_loop = threading.Event()

    def loop(self) -> None:
        self.loops_run += 1
        self.in_loop.set()
        if self.gate is not None:
            self.gate.wait(10.0)


class _Calls:
    """Records done callbacks (thread name and a tag), thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.calls: list[tuple[str, str]] = []
        self.any = threading.Event()

    def cb(self, tag: str) -> Callable[[Thread], None]:
        def done(t: Thread) -> None:
            with self._lock:
                self.calls.append((t.name, tag))
            self.any.set()

        return done


@pytest.fixture
def held_after_sleep(
    monkeypatch: pytest.MonkeyPatch,
) -> Iterator[tuple[threading.Event, threading.Event]]:
    """Threads started now hold right after a sleep returns, until ``release`` is set.

    Yields ``(woke, release)``: ``woke`` is set when a sleep returned (the thread then
    waits for ``release`` before it looks at its state).
    """
    woke = threading.Event()
    release = threading.Event()

    class _HeldChannel(WakeChannel):
        def __init__(self) -> None:
            super().__init__()
            inner = self.sleep

            def sleep() -> object:
                r = inner()
                woke.set()
                release.wait(10.0)
                return r

            self.sleep = sleep

    monkeypatch.setattr(thread_module, "WakeChannel", _HeldChannel)
    try:
        yield woke, release
    finally:
        release.set()


def test_a_stop_between_the_wakeup_and_the_loop_runs_no_loop_and_answers_the_callback(
    held_after_sleep: tuple[threading.Event, threading.Event],
) -> None:
    woke, release = held_after_sleep
    t = _Counter()
    calls = _Calls()
    release.set()  # the first sleep (entered at start) is not the one we hold
    t.start()
    assert t.wakeup(calls.cb("first"))
    assert calls.any.wait(5.0)
    assert t.loops_run == 1
    # Now hold the thread right after the next sleep returns, with the wake-up taken.
    woke.clear()
    release.clear()
    calls.any.clear()
    assert t.wakeup_if_idle(calls.cb("second"))
    assert woke.wait(5.0)
    t.cancel()  # BUSY -> STOPPING while the thread has not looked yet
    assert t.thread_state is thread_module.ThreadState.STOPPING
    release.set()
    assert t.join(5.0)
    assert t.loops_run == 1  # the woken loop never ran
    assert calls.calls == [("counter", "first"), ("counter", "second")]  # answered at exit
    assert t.statistics().loops == 1


def test_a_stop_while_asleep_ends_the_thread_without_stale_callbacks() -> None:
    t = _Counter()
    calls = _Calls()
    t.start()
    assert t.wakeup(calls.cb("only"))
    assert calls.any.wait(5.0)
    t.cancel()  # SLEEPING -> STOPPED: the stop itself releases the sleep
    assert t.join(5.0)
    assert calls.calls == [("counter", "only")]  # the old wake-up is not answered twice
    assert t.thread_state is thread_module.ThreadState.STOPPED


def test_wakeups_queued_while_busy_run_in_order_after_the_slot_one() -> None:
    t = _Counter()
    t.gate = threading.Event()
    calls = _Calls()
    t.start()
    try:
        assert t.wakeup(calls.cb("a"))  # from SLEEPING: the slot
        assert t.in_loop.wait(5.0)
        assert t.wakeup(calls.cb("b"))  # while busy: queued, counted
        assert t.wakeup(calls.cb("c"))
        assert not t.wakeup_if_idle(calls.cb("skipped"))  # busy: not taken
    finally:
        t.gate.set()
    assert t.wait_loop_done(5.0)
    assert t.loops_run == 3
    assert [tag for _, tag in calls.calls] == ["a", "b", "c"]
    # Asleep again: the next wake-up uses the slot again, with its own callback only.
    t.gate = None
    calls.any.clear()
    assert t.wakeup_if_idle(calls.cb("d"))
    assert calls.any.wait(5.0)
    assert t.wait_loop_done(5.0)
    assert [tag for _, tag in calls.calls] == ["a", "b", "c", "d"]
    t.cancel()
    assert t.join(5.0)


def test_coalesced_wakeups_while_busy_give_one_more_loop() -> None:
    t = _Counter()
    t.set_coalesce_wakeups()
    t.gate = threading.Event()
    calls = _Calls()
    t.start()
    try:
        assert t.wakeup(calls.cb("a"))
        assert t.in_loop.wait(5.0)
        for tag in ("b", "c", "d"):
            assert t.wakeup(calls.cb(tag))
    finally:
        t.gate.set()
    assert t.wait_loop_done(5.0)
    assert t.loops_run == 2  # the running one, and one for the three collapsed
    assert [tag for _, tag in calls.calls] == ["a", "b", "c", "d"]
    t.cancel()
    assert t.join(5.0)


def test_wakeup_idle_threads_wakes_the_sleeping_and_returns_the_others_in_order() -> None:
    a, b, c = _Counter("a"), _Counter("b"), _Counter("c")
    b.gate = threading.Event()
    calls = _Calls()
    for t in (a, b, c):
        t.start()
    try:
        assert b.wakeup()
        assert b.in_loop.wait(5.0)  # b is busy now
        never = _Counter("never-started")
        skipped = Thread._wakeup_idle_threads((a, b, never, c), calls.cb("x"))
        assert skipped == [b, never]
    finally:
        b.gate.set()
    for t in (a, b, c):
        assert t.wait_loop_done(5.0)
    assert sorted(calls.calls) == [("a", "x"), ("c", "x")]
    assert (a.loops_run, b.loops_run, c.loops_run) == (1, 1, 1)
    calls.calls.clear()
    assert Thread._wakeup_idle_threads((a, b, c), calls.cb("y")) is None  # all were asleep
    for t in (a, b, c):
        assert t.wait_loop_done(5.0)
    assert sorted(calls.calls) == [("a", "y"), ("b", "y"), ("c", "y")]
    assert (a.loops_run, b.loops_run, c.loops_run) == (2, 2, 2)
    for t in (a, b, c):
        t.cancel()
        assert t.join(5.0)


class _Slow(Thread, BlockedTimingAspect):
    """Takes longer than the hook's budget in its first loop only."""

    wakeup_hook = WakeupHook.THINK

    def __init__(self, name: str, first: float) -> None:
        super().__init__(name)
        self.first = first
        self.done_first = threading.Event()

    def loop(self) -> None:
        if not self.done_first.is_set():
            threading.Event().wait(self.first)
            self.done_first.set()


def test_a_late_thread_finishing_after_the_take_over_does_not_advance_the_chain(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app({"/fawkes/mainapp/max_thread_time": 20_000})
    slow = _Slow("slow", 0.15)
    fast = HookThread("fast", WakeupHook.THINK, journal)
    after = HookThread("after", WakeupHook.ACT, journal)
    app.thread_manager.add([slow, fast, after])
    app.step()  # THINK is taken over after 20 ms; ACT runs once, from the loop's thread
    assert [r.thread for r in journal.runs()] == ["fast", "after"]
    assert slow.done_first.wait(5.0)
    assert slow.wait_loop_done(5.0)  # its late finish took a False token (or none)
    assert [r.thread for r in journal.runs()] == ["fast", "after"]  # nothing ran again
    app.step(2)
    assert [r.thread for r in journal.runs()] == ["fast", "after"] * 3
    hooks = {h.hook: h for h in app.statistics().mainloop.hooks}
    assert hooks["THINK"].overruns == 1
    assert hooks["ACT"].runs == 3
    assert slow.statistics().loops == 3


class _PlainA(Thread, BlockedTimingAspect):
    wakeup_hook = WakeupHook.SENSOR_ACQUIRE

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.n = 0

    def loop(self) -> None:
        self.n += 1


class _PlainB(Thread, BlockedTimingAspect):
    wakeup_hook = WakeupHook.SENSOR_ACQUIRE
    __slots__ = ("extra",)  # a subclass with slots of its own shares the hot path too

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.extra = 0

    def loop(self) -> None:
        self.extra += 1


def test_threads_of_different_classes_share_the_hot_path(make_app: MakeApp) -> None:
    app = make_app()
    ts: list[Thread] = []
    for i in range(3):
        ts += [_PlainA(f"a{i}"), _PlainB(f"b{i}")]
    app.thread_manager.add(ts)
    app.step(5)
    for t in ts:
        st = t.statistics()
        assert st.loops == 5, t.name
        assert st.mean_loop_time > 0.0
        assert st.max_loop_time >= st.last_loop_time
    assert [t.n for t in ts if isinstance(t, _PlainA)] == [5, 5, 5]
    assert [t.extra for t in ts if isinstance(t, _PlainB)] == [5, 5, 5]
