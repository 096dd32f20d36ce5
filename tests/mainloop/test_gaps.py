"""Plugin loads, unloads and thread changes happen between iterations (SPEC §9, §24).

A THINK thread records the windows in which its ``loop()`` runs; plugins are loaded and
unloaded from another Python thread while the loop runs; the new threads are started and told
to stop never inside a window. Their ``init()`` and ``finalize()`` run outside the loop, which
goes on meanwhile (SPEC §24: a slow ``init()`` cannot stall the main loop).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import pytest

from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.errors import PluginLoadError
from fawkes.plugin import Plugin
from fawkes.testing import wait_until

from ._support import HookThread, Journal

MakeApp = Callable[..., Application]


class Stamps:
    """Thread-safe lists of time stamps by label."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._stamps: dict[str, list[float]] = {}

    def add(self, label: str) -> None:
        with self._lock:
            self._stamps.setdefault(label, []).append(time.perf_counter())

    def get(self, label: str) -> list[float]:
        with self._lock:
            return list(self._stamps.get(label, []))


def _plugin(stamps: Stamps) -> type[Plugin]:
    class Newcomer(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.ACT

        def init(self) -> None:
            stamps.add("init")

        def loop(self) -> None:
            stamps.add("loop")

        def finalize(self) -> None:
            stamps.add("finalize")

        def start(self) -> None:
            stamps.add("start")
            super().start()

        def cancel(self) -> None:
            stamps.add("stop")
            super().cancel()

    class NewcomerPlugin(Plugin):
        description = "one ACT thread that records its life cycle"

        def threads(self) -> list[Thread]:
            return [Newcomer()]

    return NewcomerPlugin


def _inside(t: float, windows: list[tuple[float, float]]) -> bool:
    return any(a < t < b for a, b in windows)


def test_plugins_load_and_unload_only_between_iterations(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 0, "/fawkes/mainapp/max_thread_time": 0})
    stamps = Stamps()
    app.plugin_manager.register("newcomer", _plugin(stamps))
    app.thread_manager.add(HookThread("think", WakeupHook.THINK, journal, sleep=0.05))
    app.start()
    assert wait_until(lambda: len(journal.runs()) >= 1)

    errors: list[BaseException] = []

    def director() -> None:
        try:
            for _ in range(3):
                app.plugin_manager.load("newcomer")
                time.sleep(0.02)
                app.plugin_manager.unload("newcomer")
        except BaseException as e:  # reported below
            errors.append(e)

    d = threading.Thread(target=director, name="director")
    d.start()
    d.join(20.0)
    assert not d.is_alive()
    app.stop()
    assert errors == []
    windows = [(r.start, r.end) for r in journal.runs()]
    inits, finals = stamps.get("init"), stamps.get("finalize")
    assert len(inits) == 3 and len(finals) == 3
    starts, stops = stamps.get("start"), stamps.get("stop")
    assert len(starts) == 3 and len(stops) == 3
    for t in starts + stops:
        assert not _inside(t, windows), "a plugin changed while a hook ran"


def test_a_pending_load_gets_its_turn_with_desired_loop_time_zero(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 0})
    stamps = Stamps()
    app.plugin_manager.register("newcomer", _plugin(stamps))
    app.thread_manager.add(HookThread("spin", WakeupHook.THINK, journal))
    app.start()
    assert wait_until(lambda: len(journal.runs()) >= 10)
    loader = threading.Thread(target=app.plugin_manager.load, args=("newcomer",))
    loader.start()
    loader.join(10.0)
    assert not loader.is_alive(), "the load starved behind back-to-back iterations"
    assert app.plugin_manager.is_loaded("newcomer")
    assert wait_until(lambda: len(stamps.get("loop")) >= 3)  # the new thread takes part
    before = len(journal.runs())
    assert wait_until(lambda: len(journal.runs()) > before + 10)  # the loop goes on


def test_thread_manager_add_and_remove_while_running(make_app: MakeApp, journal: Journal) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 1_000})
    app.start()
    late = HookThread("late", WakeupHook.SKILL, journal)
    adder = threading.Thread(target=app.thread_manager.add, args=(late,))
    adder.start()
    adder.join(10.0)
    assert late in app.thread_manager
    assert wait_until(lambda: len(journal.runs("late")) >= 3)
    app.thread_manager.remove(late)
    n = len(journal.runs("late"))
    time.sleep(0.05)
    assert len(journal.runs("late")) == n
    assert not late.is_running()


def test_errors_of_a_gap_task_reach_the_caller(make_app: MakeApp) -> None:
    class Broken(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.THINK

        def init(self) -> None:
            raise RuntimeError("no sensor")

    class BrokenPlugin(Plugin):
        def threads(self) -> list[Thread]:
            return [Broken()]

    app = make_app({"/fawkes/mainapp/desired_loop_time": 1_000})
    app.plugin_manager.register("broken", BrokenPlugin)
    app.start()
    with pytest.raises(PluginLoadError, match="no sensor"):
        app.plugin_manager.load("broken")
    assert not app.plugin_manager.is_loaded("broken")
    assert app.mainloop.is_running()


def test_run_between_iterations_returns_the_result(make_app: MakeApp) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 1_000})
    ml = app.mainloop
    assert ml.run_between_iterations(lambda: 42) == 42  # not running: at once
    app.start()
    seen: list[str] = []
    assert ml.run_between_iterations(lambda: seen.append(threading.current_thread().name)) is None
    assert seen == ["fawkes-mainloop"]  # ran by the loop's thread, in its gap


def test_a_task_queued_during_the_padding_runs_in_that_gap(make_app: MakeApp) -> None:
    # A 5 s period: after its first iteration the loop pads for 5 s. A task queued then runs
    # at once, by the loop's thread, without waiting for the next iteration (plugin loads at
    # start-up would otherwise each wait for the end of the next iteration).
    app = make_app({"/fawkes/mainapp/desired_loop_time": 5_000_000})
    ml = app.mainloop
    app.start()
    assert wait_until(lambda: ml.statistics().iterations >= 1, 5.0)
    seen: list[tuple[str, int]] = []
    ml.run_between_iterations(
        lambda: seen.append((threading.current_thread().name, ml.statistics().iterations))
    )
    assert seen == [("fawkes-mainloop", 1)]  # in the padding after the first iteration
    # the padding goes on to the schedule: no iteration was started early
    ml.run_between_iterations(lambda: seen.append(("again", ml.statistics().iterations)))
    assert seen[-1] == ("again", 1)
    app.stop()
