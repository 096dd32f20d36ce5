"""ThreadManager time limits: slow ``init()`` and threads that do not stop (issue 10 items 6, 7).

``initialize(..., timeout=...)`` gives up on an ``init()`` that does not return in time: the
threads before it are finalised again, the late one is detached and abandoned. ``remove()``
abandons a thread whose ``loop()`` does not end within ``join_timeout``: it is detached from
every hook, no longer managed, and named by ``abandoned()``. Each hang waits on an event
the test sets at its end.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Iterator

import pytest

from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, MainLoopAspect, WakeupHook
from fawkes.core import Thread
from fawkes.errors import CannotFinalizeThreadError, CannotInitializeThreadError
from fawkes.plugin.manager import INIT_TIMEOUT_DEFAULT
from fawkes.testing import wait_until

MakeApp = Callable[..., Application]


@pytest.fixture
def gate() -> Iterator[threading.Event]:
    g = threading.Event()
    yield g
    g.set()


class Recorded(Thread, BlockedTimingAspect):
    wakeup_hook = WakeupHook.THINK

    def __init__(self, name: str, journal: list[str], gate: threading.Event | None = None):
        super().__init__(name)
        self.journal = journal
        self.gate = gate

    def init(self) -> None:
        self.journal.append(f"{self.name} init")
        if self.gate is not None:
            self.gate.wait(30.0)

    def finalize(self) -> None:
        self.journal.append(f"{self.name} finalize")


def test_a_late_init_is_rolled_back_and_abandoned(
    make_app: MakeApp, gate: threading.Event, caplog: pytest.LogCaptureFixture
) -> None:
    app = make_app()
    tm = app.thread_manager
    journal: list[str] = []
    first, late = Recorded("tm-first", journal), Recorded("tm-late", journal, gate)
    caplog.set_level(logging.ERROR, logger="fawkes.thread_manager")
    with pytest.raises(CannotInitializeThreadError, match=r"did not return within 0\.3 s") as info:
        tm.initialize([first, late], timeout=0.3, owner="slowpoke")
    assert info.value.thread == "tm-late"
    assert journal == ["tm-first init", "tm-late init", "tm-first finalize"]
    assert [(a.name, a.plugin) for a in tm.abandoned()] == [("tm-late", "slowpoke")]
    assert app.mainloop.executor().all_threads() == []  # neither is at a hook
    assert "tm-late" in caplog.text and "abandoned" in caplog.text
    # the names are free again
    tm.add(Recorded("tm-late", journal))
    assert tm.names() == {"tm-late"}
    gate.set()
    assert wait_until(lambda: not any(t.name.startswith("fawkes-init") for t in _py_threads()))
    assert not late.started()


def _py_threads() -> list[threading.Thread]:
    return threading.enumerate()


def test_an_init_in_time_is_not_affected(make_app: MakeApp) -> None:
    app = make_app()
    journal: list[str] = []
    app.thread_manager.initialize([Recorded("quick", journal)], timeout=5.0)
    assert journal == ["quick init"] and app.thread_manager.abandoned() == []
    assert [t.name for _h, t in app.mainloop.executor().all_threads()] == ["quick"]


def test_an_init_failing_in_the_worker_is_a_normal_failure(make_app: MakeApp) -> None:
    class Exits(Recorded):
        def init(self) -> None:
            raise SystemExit(2)

    app = make_app()
    journal: list[str] = []
    with pytest.raises(CannotInitializeThreadError, match="SystemExit"):
        app.thread_manager.initialize(
            [Recorded("ok-one", journal), Exits("exits", journal)], timeout=5.0
        )
    assert journal == ["ok-one init", "ok-one finalize"]
    assert app.thread_manager.abandoned() == []
    assert app.mainloop.executor().all_threads() == []


def test_initialising_threads_are_not_woken_by_a_running_loop(
    make_app: MakeApp, gate: threading.Event
) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 2_000})

    class Counting(Recorded):
        loops = 0

        def loop(self) -> None:
            type(self).loops += 1

    ticker = Counting("ticking", [])
    app.thread_manager.add(ticker)
    app.start()
    slow = Counting("slow-init", [], gate)
    done = threading.Event()

    def add() -> None:
        app.thread_manager.add(slow)
        done.set()

    adder = threading.Thread(target=add, name="adder")
    adder.start()
    try:
        before = ticker.statistics().loops
        assert wait_until(lambda: ticker.statistics().loops > before + 5)  # loop goes on
        st = {t.name: t for t in app.statistics().mainloop.threads}
        assert st["ticking"].overruns == 0 and st["slow-init"].loops == 0
        assert not slow.busy()
    finally:
        gate.set()
        adder.join(10.0)
    assert done.is_set() and wait_until(lambda: slow.statistics().loops >= 1)


def test_a_mainloop_thread_being_initialised_leaves_the_hooks_running(
    make_app: MakeApp, gate: threading.Event
) -> None:
    class Replacing(Thread, MainLoopAspect):
        def init(self) -> None:
            gate.wait(30.0)

        def loop(self) -> None:
            self.mainloop_executor.wakeup_and_wait(WakeupHook.THINK, 1.0)

    app = make_app({"/fawkes/mainapp/desired_loop_time": 2_000})
    ticker = Recorded("hooked", [])
    app.thread_manager.add(ticker)
    app.start()
    replacing = Replacing("replacing")
    adder = threading.Thread(target=lambda: app.thread_manager.add(replacing), name="adder")
    adder.start()
    try:
        it = app.statistics().mainloop.hooks[int(WakeupHook.THINK)].runs
        assert wait_until(lambda: app.statistics().mainloop.hooks[int(WakeupHook.THINK)].runs > it)
    finally:
        gate.set()
        adder.join(10.0)


def test_a_thread_that_does_not_stop_is_abandoned_and_detached(
    make_app: MakeApp, gate: threading.Event
) -> None:
    hung = threading.Event()

    class Hanging(Recorded):
        def loop(self) -> None:
            hung.set()
            gate.wait(30.0)

    app = make_app(
        {"/fawkes/mainapp/desired_loop_time": 2_000, "/fawkes/mainapp/max_thread_time": 20_000}
    )
    tm = app.thread_manager
    tm.join_timeout = 0.3
    journal: list[str] = []
    hanging, fine = Hanging("hanging", journal), Recorded("fine", journal)
    tm.add([hanging, fine])
    app.start()
    assert hung.wait(10.0)
    with pytest.raises(CannotFinalizeThreadError, match="abandoned") as info:
        tm.remove([hanging, fine], owner="p")
    assert info.value.abandoned == ("hanging",)
    assert journal == ["hanging init", "fine init", "fine finalize"]  # hanging: not finalised
    assert tm.threads() == [] and app.mainloop.executor().all_threads() == []
    assert [(a.name, a.plugin) for a in tm.abandoned()] == [("hanging", "p")]
    assert hanging.is_running()  # still in its loop(); nobody waits for it
    gate.set()
    assert hanging.join(10.0)
    tm.remove_all()  # an abandoned thread that ended is finalised at the next remove
    assert journal[-1] == "hanging finalize"
    tm.remove_all()
    assert journal.count("hanging finalize") == 1


def test_init_timeout_is_range_checked(make_app: MakeApp, caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.ERROR)
    assert make_app().plugin_manager.init_timeout() == INIT_TIMEOUT_DEFAULT == 10.0
    assert make_app({"/fawkes/plugins/init_timeout": 2.5}).plugin_manager.init_timeout() == 2.5
    for bad in (0, -1, 1e9, float("nan"), "soon"):
        pm = make_app({"/fawkes/plugins/init_timeout": bad}).plugin_manager
        caplog.clear()
        assert pm.init_timeout() == 10.0
        assert "/fawkes/plugins/init_timeout" in caplog.text and "out of range" in caplog.text


def test_a_plugin_whose_init_loads_another_plugin(make_app: MakeApp) -> None:
    from fawkes.aspect import PluginDirectorAspect
    from fawkes.plugin import Plugin

    journal: list[str] = []

    class Inner(Plugin):
        def threads(self) -> list[Thread]:
            return [Recorded("inner-thread", journal)]

    class Director(Thread, PluginDirectorAspect):
        def init(self) -> None:
            self.plugin_manager.load("inner")  # from init(): not a deadlock

    class Outer(Plugin):
        def threads(self) -> list[Thread]:
            return [Director("director")]

    app = make_app({"/fawkes/mainapp/desired_loop_time": 2_000})
    app.plugin_manager.register("inner", Inner)
    app.plugin_manager.register("outer", Outer)
    app.start()
    app.plugin_manager.load("outer")
    assert app.plugin_manager.loaded() == ["inner", "outer"]
    assert journal == ["inner-thread init"]


def test_two_removes_of_the_same_threads_finalise_once(make_app: MakeApp) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 2_000})
    journal: list[str] = []
    t = Recorded("removed-twice", journal)
    app.thread_manager.add(t)
    app.start()
    removers = [
        threading.Thread(target=app.thread_manager.remove, args=(t,), name=f"remover-{i}")
        for i in range(2)
    ]
    for r in removers:
        r.start()
    for r in removers:
        r.join(10.0)
    assert journal == ["removed-twice init", "removed-twice finalize"]
    assert app.thread_manager.threads() == []
