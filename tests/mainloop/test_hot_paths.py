"""The written-out hot paths of both executors keep the slow paths' semantics.

The inline executor runs every thread of an iteration in one loop
(``Thread._run_inline_hooks``) and checks one ready flag per thread; the threaded executor
wakes a hook's threads in one loop of ``_Chain.advance``. These tests drive the cases
those loops hand to their slow paths: a thread asked to stop between iterations, a thread
whose ``loop()`` raises, a thread still busy from an earlier iteration.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.core import Thread

from ._support import HookThread, Journal

MakeApp = Callable[..., Application]
INLINE = {"/fawkes/mainapp/executor": "inline"}


class _Raiser(Thread, BlockedTimingAspect):
    """Raises in every loop (counted as an exception, the thread goes on)."""

    wakeup_hook = WakeupHook.THINK

    def loop(self) -> None:
        raise ValueError("planned failure")


def test_inline_thread_stopped_between_iterations_runs_no_more_loops(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app(INLINE)
    a = HookThread("a", WakeupHook.THINK, journal)
    b = HookThread("b", WakeupHook.THINK, journal)
    app.thread_manager.add([a, b])
    app.step(2)
    a.cancel()
    app.step(2)
    assert [r.thread for r in journal.runs()] == ["a", "b", "a", "b", "b", "b"]
    assert a.statistics().loops == 2
    assert b.statistics().loops == 4


def test_inline_loop_that_raises_is_counted_and_its_sibling_runs(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app(INLINE)
    bad = _Raiser("raiser")
    good = HookThread("good", WakeupHook.THINK, journal)
    app.thread_manager.add([bad, good])
    app.step(3)
    st = bad.statistics()
    assert (st.loops, st.exceptions) == (3, 3)
    assert good.statistics().loops == 3
    assert st.failed is None


def test_threaded_loop_that_raises_is_counted_and_the_chain_goes_on(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app()
    bad = _Raiser("raiser")
    after = HookThread("after", WakeupHook.ACT, journal)
    app.thread_manager.add([bad, after])
    app.step(3)
    st = bad.statistics()
    assert (st.loops, st.exceptions) == (3, 3)
    assert after.statistics().loops == 3


class _Gate(Thread, BlockedTimingAspect):
    """Blocks its first loop until released (busy across iterations)."""

    wakeup_hook = WakeupHook.THINK

    def __init__(self) -> None:
        super().__init__("gate")
        self.release = threading.Event()
        self.entered = threading.Event()

    def loop(self) -> None:
        self.entered.set()
        self.release.wait(10.0)


def test_threaded_hook_with_a_busy_thread_skips_it_and_goes_on(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app({"/fawkes/mainapp/max_thread_time": 20_000})
    gate = _Gate()
    sibling = HookThread("sibling", WakeupHook.THINK, journal)
    after = HookThread("after", WakeupHook.ACT, journal)
    app.thread_manager.add([gate, sibling, after])
    try:
        app.step()  # the gate's hook runs out of time; the loop goes on
        assert gate.entered.is_set()
        app.step(2)  # the gate is still busy: skipped, its sibling and ACT run
        assert sibling.statistics().loops == 3
        assert after.statistics().loops == 3
        assert gate.statistics().loops == 0
        hooks = {h.hook: h for h in app.statistics().mainloop.hooks}
        assert hooks["THINK"].overruns == 1  # only the iteration that waited for it
        assert hooks["THINK"].runs == 3
    finally:
        gate.release.set()
    assert gate.wait_loop_done(5.0)
    assert gate.statistics().loops == 1  # its first loop ended when released
    app.step()  # and it rejoins the next iteration
    assert gate.statistics().loops == 2
    assert sibling.statistics().loops == 4
