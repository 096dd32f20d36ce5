"""The ten hooks (SPEC §9): order within one iteration, concurrency within a hook, executors.

Counted and coalesced wake-ups of a single thread are tested in
``tests/core/test_thread.py`` (``test_three_wakeups_during_a_loop_give_three_more_loops``,
``test_coalesced_wakeups_during_a_loop_give_one_more_loop``); here the main loop drives them.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable

import pytest

from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.mainloop import InlineExecutor, ThreadedExecutor

from ._support import HookThread, Journal, config, one_per_hook

MakeApp = Callable[..., Application]
INLINE = {"/fawkes/mainapp/executor": "inline"}


def test_wakeup_hook_is_the_spec_order() -> None:
    assert [h.name for h in WakeupHook] == [
        "PRE_LOOP",
        "SENSOR_ACQUIRE",
        "SENSOR_PREPARE",
        "SENSOR_PROCESS",
        "WORLDSTATE",
        "THINK",
        "SKILL",
        "ACT",
        "ACT_EXEC",
        "POST_LOOP",
    ]
    assert list(WakeupHook) == sorted(WakeupHook)


def test_one_step_runs_all_ten_hooks_in_order(make_app: MakeApp, journal: Journal) -> None:
    app = make_app()
    app.thread_manager.add(one_per_hook(journal))  # registered in reverse hook order
    app.step()
    assert journal.hooks() == list(WakeupHook)
    runs = journal.runs()
    for before, after in itertools.pairwise(runs):
        assert after.start >= before.end, "a hook started before the previous one finished"
    assert all(r.ident != threading.get_ident() for r in runs)  # threaded: own threads


def test_hooks_with_two_threads_each_run_one_after_another(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app()
    app.thread_manager.add(one_per_hook(journal, per_hook=2))
    app.step(3)
    runs = journal.runs()
    assert len(runs) == 3 * 20
    for it in range(3):
        chunk = runs[it * 20 : (it + 1) * 20]
        by_hook = {h: [r for r in chunk if r.hook is h] for h in WakeupHook}
        assert all(len(v) == 2 for v in by_hook.values())
        for h, nxt in itertools.pairwise(WakeupHook):
            assert min(r.start for r in by_hook[nxt]) >= max(r.end for r in by_hook[h])


def test_inline_executor_runs_the_hooks_in_the_same_order_in_the_caller(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app(INLINE)
    threads = one_per_hook(journal)
    app.thread_manager.add(threads)
    app.step()
    assert journal.hooks() == list(WakeupHook)
    me = threading.get_ident()
    assert all(r.ident == me for r in journal.runs())
    # The caller acts as each fawkes thread while its loop() runs.
    assert [r.acting_as for r in journal.runs()] == [r.thread for r in journal.runs()]
    assert isinstance(app.mainloop.executor(), InlineExecutor)


def test_inline_runs_the_threads_of_a_hook_in_registration_order(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app(INLINE)
    names = ["c", "a", "b"]
    app.thread_manager.add([HookThread(n, WakeupHook.THINK, journal) for n in names])
    app.step(2)
    assert [r.thread for r in journal.runs()] == names * 2


def test_threaded_and_inline_give_the_same_order(make_app: MakeApp) -> None:
    orders = []
    for values in ({}, INLINE):
        journal = Journal()
        app = make_app(values)
        app.thread_manager.add(one_per_hook(journal))
        app.step(2)
        orders.append([(r.thread, r.hook) for r in journal.runs()])
        app.stop()
    assert orders[0] == orders[1]


class BarrierThread(Thread, BlockedTimingAspect):
    """Waits at a shared barrier in every loop; records whether the barrier held."""

    wakeup_hook = WakeupHook.THINK

    def __init__(self, name: str, barrier: threading.Barrier) -> None:
        super().__init__(name)
        self.barrier = barrier
        self.met = 0
        self.broken = 0

    def loop(self) -> None:
        try:
            self.barrier.wait(timeout=5.0)
            self.met += 1
        except threading.BrokenBarrierError:
            self.broken += 1


def test_two_threads_of_one_hook_run_concurrently(make_app: MakeApp) -> None:
    app = make_app({"/fawkes/mainapp/max_thread_time": 10_000_000})
    barrier = threading.Barrier(2)
    a, b = BarrierThread("a", barrier), BarrierThread("b", barrier)
    app.thread_manager.add([a, b])
    app.step(3)
    assert (a.met, b.met) == (3, 3)
    assert (a.broken, b.broken) == (0, 0)


def test_step_n_runs_n_iterations(make_app: MakeApp, journal: Journal) -> None:
    app = make_app()
    t = HookThread("t", WakeupHook.ACT, journal)
    app.thread_manager.add(t)
    app.step(5)
    assert len(journal.runs("t")) == 5
    assert app.mainloop.statistics().iterations == 5


def test_a_hook_thread_runs_once_before_its_first_loop(make_app: MakeApp) -> None:
    calls: list[str] = []

    class T(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.SENSOR_ACQUIRE

        def once(self) -> None:
            calls.append("once")

        def loop(self) -> None:
            calls.append("loop")

    for values in ({}, INLINE):
        calls.clear()
        app = make_app(values)
        app.thread_manager.add(T())
        assert calls == []
        app.step(2)
        assert calls == ["once", "loop", "loop"]
        app.stop()


def test_wakeup_and_wait_runs_only_that_hook(make_app: MakeApp, journal: Journal) -> None:
    app = make_app()
    app.thread_manager.add(one_per_hook(journal))
    app.mainloop.executor().wakeup_and_wait(WakeupHook.SKILL, 5.0)
    assert journal.hooks() == [WakeupHook.SKILL]


def test_switching_the_executor_keeps_the_registered_threads(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app()
    app.thread_manager.add(one_per_hook(journal))
    app.mainloop.set_executor("inline")
    assert isinstance(app.mainloop.executor(), InlineExecutor)
    app.mainloop.executor().run_iteration(None)
    assert journal.hooks() == list(WakeupHook)
    app.mainloop.set_executor("threaded")
    assert isinstance(app.mainloop.executor(), ThreadedExecutor)
    assert len(app.mainloop.executor().all_threads()) == 10


def test_unknown_executor_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="fibers"):
        Application(config({"/fawkes/mainapp/executor": "fibers"}))


def test_a_thread_removed_between_iterations_is_not_woken_again(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app()
    keep = HookThread("keep", WakeupHook.THINK, journal)
    gone = HookThread("gone", WakeupHook.THINK, journal)
    app.thread_manager.add([keep, gone])
    app.step()
    app.thread_manager.remove(gone)
    app.step(2)
    assert len(journal.runs("keep")) == 3
    assert len(journal.runs("gone")) == 1
    assert not gone.is_running()
