"""Aspects that hand out a service (SPEC §7): blackboard, config, logger, clock, time source."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import pytest

from fawkes import Application, interfaces
from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    TimeSourceAspect,
    WakeupHook,
)
from fawkes.blackboard import BlackBoardInterfaceListener
from fawkes.clock import Clock, Time
from fawkes.core import Thread
from fawkes.errors import CannotInitializeThreadError
from fawkes.logging import LogRecord
from fawkes.testing import FakeClock, Harness

MakeApp = Callable[..., Application]
TI = interfaces.TestInterface


class Services(Thread, BlackBoardAspect, ConfigurableAspect, LoggingAspect, ClockAspect):
    """Uses every service in init()."""

    def __init__(self, name: str = "services") -> None:
        super().__init__(name)
        self.seen: dict[str, Any] = {}

    def init(self) -> None:
        self.seen["config"] = self.config
        self.seen["clock"] = self.clock
        self.seen["logger"] = self.logger
        self.seen["gain"] = self.config.get_float("/test/gain", 1.0)
        self.writer = self.blackboard.open_for_writing(TI, "out")
        self.logger.info("initialised with gain %s", self.seen["gain"])


def test_services_are_the_applications(make_app: MakeApp) -> None:
    app = make_app({"/test/gain": 2.5})
    records: list[LogRecord] = []
    app.logger.add_listener(records.append)
    t = Services()
    app.thread_manager.add(t)
    assert t.seen["config"] is app.config
    assert t.seen["clock"] is app.clock
    assert t.seen["gain"] == 2.5
    assert t.seen["logger"].component == "services"
    assert any(r.component == "services" and "gain 2.5" in r.message for r in records), records
    (info,) = app.blackboard.list("TestInterface", "out")
    assert info.writer == "services"  # owner: the thread's name


def test_blackboard_owner_parameter(make_app: MakeApp) -> None:
    class Owned(Thread, BlackBoardAspect):
        blackboard_owner = "laser-driver"

        def init(self) -> None:
            self.blackboard.open_for_writing(TI, "laser")

    app = make_app()
    app.thread_manager.add(Owned())
    (info,) = app.blackboard.list("TestInterface", "laser")
    assert info.writer == "laser-driver"


def test_what_a_thread_leaves_open_is_closed_when_it_goes(make_app: MakeApp) -> None:
    class Leaky(Thread, BlackBoardAspect):
        def init(self) -> None:
            self.w = self.blackboard.open_for_writing(TI, "leak")
            self.r = self.blackboard.open_for_reading(TI, "other")
            self.listener = BlackBoardInterfaceListener("leaky")
            self.listener.bbil_add_data_interface(self.r)
            self.blackboard.register_listener(self.listener)

        def loop(self) -> None:
            time.sleep(0.005)

    app = make_app()
    t = Leaky()
    app.thread_manager.add(t)
    assert len(app.blackboard.list_all()) == 2
    app.thread_manager.remove(t)
    assert app.blackboard.list_all() == []
    assert not t.w.is_valid() and not t.r.is_valid()
    assert not hasattr(t, "blackboard")


def test_service_resources_are_gone_after_removal(make_app: MakeApp) -> None:
    app = make_app()
    t = Services()
    app.thread_manager.add(t)
    app.thread_manager.remove(t)
    for attr in ("blackboard", "config", "logger", "clock"):
        assert not hasattr(t, attr)


# ---------------------------------------------------------------------- TimeSourceAspect


class Simulator(Thread, TimeSourceAspect):
    """Provides the fake clock as the application's time."""

    def __init__(self, source: Any, name: str = "simulator") -> None:
        super().__init__(name)
        self.time_source = source  # type: ignore[misc]

    def loop(self) -> None:
        time.sleep(0.005)


def test_time_source_makes_interface_timestamps_follow_the_fake_time(
    make_app: MakeApp,
) -> None:
    app = make_app()
    fake = FakeClock(Time(5000, 250))
    app.thread_manager.add(Simulator(fake))
    w = app.blackboard.open_for_writing(TI, "stamped", owner="test")
    w.test_int = 1
    w.write()
    assert w.timestamp() == Time(5000, 250)
    assert app.clock.now() == Time(5000, 250)
    fake.advance(1.5)
    w.test_int = 2
    w.write()
    assert w.timestamp() == Time(5001, 500_250)
    r = app.blackboard.open_for_reading(TI, "stamped", owner="test")
    r.read()
    assert r.timestamp() == Time(5001, 500_250)


def test_clock_aspect_threads_see_the_time_source(make_app: MakeApp) -> None:
    class Reader(Thread, ClockAspect):
        def loop(self) -> None:
            time.sleep(0.005)

    app = make_app()
    fake = FakeClock(Time(42, 0))
    reader = Reader()
    app.thread_manager.add([Simulator(fake), reader])
    assert reader.clock.now() == Time(42, 0)
    assert reader.clock.system_now() > Time(1_600_000_000, 0)  # wall clock stays available


def test_at_most_one_time_source(make_app: MakeApp) -> None:
    app = make_app()
    first = Simulator(FakeClock(), "sim-1")
    app.thread_manager.add(first)
    second = Simulator(FakeClock(), "sim-2")
    with pytest.raises(CannotInitializeThreadError) as info:
        app.thread_manager.add(second)
    assert info.value.aspect == "TimeSourceAspect"
    assert "sim-1" in str(info.value)
    assert not second.started()
    # When the source goes, the clock is back on system time and another may come.
    app.thread_manager.remove(first)
    assert app.clock.time_source() is None
    assert abs(app.clock.now() - Clock().system_now()) < 5.0
    app.thread_manager.add(Simulator(FakeClock(Time(7, 0)), "sim-3"))
    assert app.clock.now() == Time(7, 0)


def test_a_thread_with_get_time_is_its_own_source(make_app: MakeApp) -> None:
    class SelfTimed(Thread, TimeSourceAspect):
        def get_time(self) -> Time:
            return Time(123, 456)

        def loop(self) -> None:
            time.sleep(0.005)

    app = make_app()
    app.thread_manager.add(SelfTimed())
    assert app.clock.now() == Time(123, 456)


def test_a_time_source_without_get_time_is_refused(make_app: MakeApp) -> None:
    app = make_app()
    with pytest.raises(CannotInitializeThreadError, match="get_time"):
        app.thread_manager.add(Simulator(object()))
    assert app.clock.time_source() is None


def test_clock_aspect_in_the_harness_follows_each_step() -> None:
    class Stamper(Thread, BlockedTimingAspect, ClockAspect, BlackBoardAspect):
        wakeup_hook = WakeupHook.WORLDSTATE

        def init(self) -> None:
            self.seen: list[Time] = []
            self.out = self.blackboard.open_for_writing(TI, "stamper")

        def loop(self) -> None:
            self.seen.append(self.clock.now())
            self.out.test_int += 1
            self.out.write()

    with Harness(Stamper(), clock=FakeClock(Time(10, 0)), tick=0.5) as h:
        h.step(3)
        t = h.thread("Stamper")
        assert isinstance(t, Stamper)
        assert t.seen == [Time(10, 500_000), Time(11, 0), Time(11, 500_000)]
        assert h.read("TestInterface::stamper").timestamp() == Time(11, 500_000)
