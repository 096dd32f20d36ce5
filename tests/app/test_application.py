"""``fawkes.Application`` (SPEC §14): life cycle, step, thread hygiene, names, statistics."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import pytest

from fawkes import Application, interfaces
from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, LoggingAspect, WakeupHook
from fawkes.blackboard import LocalBlackBoard
from fawkes.clock import Clock, Time
from fawkes.config import Configuration
from fawkes.core import Thread
from fawkes.errors import CannotInitializeThreadError, PluginLoadError
from fawkes.logging import Logger
from fawkes.plugin import Plugin
from fawkes.testing import FakeClock, wait_until

MakeApp = Callable[..., Application]


class Ticker(Thread, BlockedTimingAspect, BlackBoardAspect, LoggingAspect):
    """Writes its loop count to ``TestInterface::<name>``; records whether finalize overlapped."""

    wakeup_hook = WakeupHook.THINK

    def __init__(self, name: str, hook: WakeupHook = WakeupHook.THINK, sleep: float = 0.0):
        super().__init__(name)
        self.wakeup_hook = hook
        self.sleep = sleep
        self.in_loop = False
        self.finalized_during_loop: bool | None = None

    def init(self) -> None:
        self.out = self.blackboard.open_for_writing(interfaces.TestInterface, self.name)

    def loop(self) -> None:
        self.in_loop = True
        if self.sleep:
            time.sleep(self.sleep)
        self.out.test_int += 1
        self.out.write()
        self.in_loop = False

    def finalize(self) -> None:
        self.finalized_during_loop = self.in_loop


class Napper(Thread):
    """A CONTINUOUS thread that naps in its loop."""

    def loop(self) -> None:
        time.sleep(0.005)


def _plugin(*names: str, sleep: float = 0.0, veto: bool = False) -> type[Plugin]:
    class P(Plugin):
        description = f"threads {', '.join(names)}"

        def threads(self) -> list[Thread]:
            out: list[Thread] = []
            for n in names:
                t = Ticker(n, sleep=sleep)
                if veto:
                    t.prepare_finalize_user = lambda: False  # type: ignore[method-assign]
                out.append(t)
            return out

    return P


def _fawkes_threads() -> set[threading.Thread]:
    return {t for t in threading.enumerate() if t is not threading.main_thread()}


def test_defaults() -> None:
    app = Application()
    try:
        assert isinstance(app.config, Configuration)
        assert isinstance(app.blackboard, LocalBlackBoard)
        assert isinstance(app.clock, Clock)
        assert isinstance(app.logger, Logger)
        assert app.blackboard.clock is app.clock  # a time source reaches interface timestamps
        assert app.thread_manager.threads() == []
        assert app.plugin_manager.loaded() == []
        assert not app.is_running()
    finally:
        app.stop()


def test_given_config_and_blackboard_are_used() -> None:
    cfg = Configuration()
    bb = LocalBlackBoard()
    with Application(cfg, bb) as app:
        assert app.config is cfg
        assert app.blackboard is bb
        assert app.clock is bb.clock


def test_no_thread_is_left_running_after_stop(make_app: MakeApp) -> None:
    before = _fawkes_threads()
    app = make_app({"/fawkes/mainapp/desired_loop_time": 2_000})
    app.plugin_manager.register("tickers", _plugin("t1", "t2", sleep=0.002))
    app.plugin_manager.load("tickers")
    app.thread_manager.add([Ticker("direct", WakeupHook.ACT), Napper("napper")])
    app.start()
    assert app.is_running()
    assert wait_until(lambda: app.statistics().mainloop.iterations >= 5)
    during = _fawkes_threads() - before
    assert {t.name for t in during} >= {"t1", "t2", "direct", "napper", "fawkes-mainloop"}
    app.stop()
    assert not app.is_running()
    left = [t for t in threading.enumerate() if t in during and t.is_alive()]
    assert left == []  # stop() joined every thread before it returned
    assert _fawkes_threads() - before == set()
    assert app.plugin_manager.loaded() == []
    assert app.thread_manager.threads() == []


def test_stop_is_idempotent_and_fine_on_a_never_started_app() -> None:
    app = Application()
    app.stop()
    app.stop()
    stepped = Application()
    stepped.thread_manager.add(Ticker("t"))
    stepped.step(2)
    stepped.stop()
    stepped.stop()
    started = Application()
    started.start()
    started.stop()
    started.stop()
    assert not started.is_running()


def test_a_stopped_app_cannot_start_again() -> None:
    app = Application()
    app.start()
    app.stop()
    with pytest.raises(RuntimeError, match="stopped"):
        app.start()


def test_step_on_a_started_app_raises(make_app: MakeApp) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 5_000})
    app.start()
    app.start()  # a second start() is a no-op
    with pytest.raises(RuntimeError, match="step"):
        app.step()
    assert app.is_running()


def test_step_runs_iterations_in_the_caller_without_padding(make_app: MakeApp) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 200_000})
    t = Ticker("t")
    app.thread_manager.add(t)
    t0 = time.perf_counter()
    app.step(3)
    assert time.perf_counter() - t0 < 0.5  # three 200 ms periods would take 0.6 s
    assert t.statistics().loops == 3
    assert app.statistics().mainloop.iterations == 3


def test_stop_unloads_in_reverse_despite_vetoes_and_never_finalizes_a_running_loop(
    make_app: MakeApp,
) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 0})
    order: list[str] = []

    class Listener:
        def plugin_unloaded(self, name: str) -> None:
            order.append(name)

    app.plugin_manager.add_listener(Listener())
    app.plugin_manager.register("first", _plugin("a", sleep=0.003, veto=True))
    app.plugin_manager.register("second", _plugin("b", sleep=0.003))
    app.plugin_manager.load("first,second")
    direct = Ticker("direct", WakeupHook.ACT, sleep=0.003)
    app.thread_manager.add(direct)
    threads = app.plugin_manager.threads_of("first") + app.plugin_manager.threads_of("second")
    app.start()
    assert wait_until(lambda: direct.statistics().loops >= 3)
    app.stop()
    assert order == ["second", "first"]
    for t in [*threads, direct]:
        assert isinstance(t, Ticker)
        assert t.finalized_during_loop is False
        assert not t.is_running()


def test_names_are_unique_across_plugins_and_the_thread_manager(make_app: MakeApp) -> None:
    app = make_app()
    app.thread_manager.add(Ticker("shared"))
    app.plugin_manager.register("clash", _plugin("shared"))
    with pytest.raises(PluginLoadError, match="shared"):
        app.plugin_manager.load("clash")
    assert not app.plugin_manager.is_loaded("clash")
    app.plugin_manager.register("other", _plugin("mine"))
    app.plugin_manager.load("other")
    with pytest.raises(CannotInitializeThreadError, match="mine"):
        app.thread_manager.add(Ticker("mine"))
    assert sorted(app.thread_manager.names()) == ["mine", "shared"]


def test_an_exception_in_loop_is_logged_counted_and_the_app_goes_on(
    make_app: MakeApp, caplog: pytest.LogCaptureFixture
) -> None:
    class Crashing(Ticker):
        def loop(self) -> None:
            super().loop()
            raise ZeroDivisionError("bad math")

    app = make_app({"/fawkes/mainapp/desired_loop_time": 2_000})
    crashing, healthy = Crashing("crashing"), Ticker("healthy", WakeupHook.ACT)
    app.thread_manager.add([crashing, healthy])
    caplog.set_level(logging.ERROR, logger="fawkes.thread")
    app.start()
    assert wait_until(lambda: crashing.statistics().exceptions >= 3)
    assert wait_until(lambda: healthy.statistics().loops >= 3)
    assert app.is_running() and crashing.is_running()
    stats = {t.name: t for t in app.statistics().threads}
    assert stats["crashing"].exceptions >= 3 and stats["healthy"].exceptions == 0
    records = [r for r in caplog.records if "crashing" in r.getMessage()]
    assert records and records[0].exc_info is not None
    assert "ZeroDivisionError" in caplog.text


def test_statistics_of_a_running_app(make_app: MakeApp) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 2_000})
    app.plugin_manager.register("tickers", _plugin("p1"))
    app.plugin_manager.load("tickers")
    app.start()
    assert wait_until(lambda: app.statistics().mainloop.iterations >= 3)
    st = app.statistics()
    assert st.mainloop.running
    assert [p.name for p in st.plugins.loaded] == ["tickers"]
    assert st.plugins.loaded[0].threads == ("p1",)
    assert [t.name for t in st.threads] == ["p1"] and st.threads[0].loops >= 2
    assert st.blackboard is not None


def test_two_applications_are_independent() -> None:
    with Application() as a, Application() as b:
        fake = FakeClock(Time(77, 0))
        a.clock.set_time_source(fake)
        assert a.clock.now() == Time(77, 0)
        assert b.clock.now() != Time(77, 0)
        a.thread_manager.add(Ticker("same-name"))
        b.thread_manager.add(Ticker("same-name"))  # names are unique per application
        a.step()
        b.step()
        assert a.blackboard.list_all()[0].timestamp == Time(77, 0)
        assert abs(b.blackboard.list_all()[0].timestamp - Time.now_system()) < 60.0
