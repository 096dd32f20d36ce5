"""``fawkes.testing``: FakeClock, Harness (inline stepping, blackboard helpers, clean-up)."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import pytest

from fawkes import interfaces
from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    TimeSourceAspect,
    WakeupHook,
)
from fawkes.clock import Time
from fawkes.config import Configuration
from fawkes.core import Thread
from fawkes.errors import CannotInitializeThreadError, NoWritingInstanceError, PluginLoadError
from fawkes.interface import Interface
from fawkes.logging import LogRecord
from fawkes.plugin import Plugin
from fawkes.testing import FakeClock, Harness, plugin_name_of, wait_until

TI = interfaces.TestInterface


@pytest.fixture(autouse=True)
def _no_thread_left() -> Iterator[None]:
    before = set(threading.enumerate())
    yield
    assert wait_until(
        lambda: all(t in before or not t.is_alive() for t in threading.enumerate()), 5.0
    )


# ---------------------------------------------------------------------- FakeClock


def test_fake_clock_moves_only_when_told() -> None:
    c = FakeClock()
    start = c.now()
    assert start == Time(1000, 0) and not start.is_zero()
    time.sleep(0.01)
    assert c.get_time() == start
    assert c.advance(0.25) == Time(1000, 250_000)
    assert c.advance(0) == Time(1000, 250_000)
    c.set(Time(5, 5))
    assert c.now() == Time(5, 5)
    c.set(12.5)
    assert c.now() == Time(12, 500_000)
    assert FakeClock(3.0).now() == Time(3, 0)
    assert "FakeClock" in repr(c)


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf")])
def test_fake_clock_refuses_going_back_by_advance(bad: float) -> None:
    c = FakeClock()
    with pytest.raises(ValueError):
        c.advance(bad)
    assert c.now() == Time(1000, 0)


def test_fake_clock_type_errors() -> None:
    with pytest.raises(TypeError):
        FakeClock().advance("1")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        FakeClock("now")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        FakeClock().set(True)


# ---------------------------------------------------------------------- a plugin under test


class Doubler(Thread, BlockedTimingAspect, BlackBoardAspect, ConfigurableAspect, ClockAspect):
    """THINK: reads ``TestInterface::in``, writes ``in * gain`` to ``TestInterface::out``;
    a SetTestIntMessage to ``out`` sets an offset."""

    wakeup_hook = WakeupHook.THINK

    def init(self) -> None:
        self.gain = self.config.get_int("/doubler/gain", 2)
        self.offset = 0
        self.inp = self.blackboard.open_for_reading(TI, "in")
        self.out = self.blackboard.open_for_writing(TI, "out")
        self.stamps: list[Time] = []

    def loop(self) -> None:
        for msg in self.out.messages():
            if isinstance(msg, TI.SetTestIntMessage):
                self.offset = msg.test_int
        self.inp.read()
        self.out.test_int = self.inp.test_int * self.gain + self.offset
        self.out.write()
        self.stamps.append(self.clock.now())


class Sensor(Thread, BlockedTimingAspect, BlackBoardAspect):
    """SENSOR_ACQUIRE: writes a counter to ``TestInterface::in``."""

    wakeup_hook = WakeupHook.SENSOR_ACQUIRE

    def init(self) -> None:
        self.w = self.blackboard.open_for_writing(TI, "in")

    def loop(self) -> None:
        self.w.test_int += 1
        self.w.write()


class DoublerPlugin(Plugin):
    description = "a sensor and a doubler"

    def threads(self) -> list[Thread]:
        return [Sensor(), Doubler()]


def test_a_plugin_steps_deterministically_with_the_fake_clock() -> None:
    with Harness(DoublerPlugin, config={"/doubler/gain": 3}, tick=0.1) as h:
        assert h.app.plugin_manager.loaded() == ["doubler"]
        out = h.open_reader(TI, "out")
        assert out.test_int == 0
        h.step()
        out.read()
        assert out.test_int == 3  # SENSOR_ACQUIRE ran before THINK in the same iteration
        assert out.timestamp() == Time(1000, 100_000)
        h.step(2)
        assert h.read("TestInterface::out").test_int == 9
        assert h.read("TestInterface::out").timestamp() == Time(1000, 300_000)
        doubler = h.thread("Doubler")
        assert isinstance(doubler, Doubler)
        assert doubler.stamps == [Time(1000, 100_000), Time(1000, 200_000), Time(1000, 300_000)]
        assert h.iterations == 3
        h.step(advance=5.0)
        assert h.clock.now() == Time(1005, 300_000)


def test_send_a_message_to_a_thread() -> None:
    with Harness(DoublerPlugin) as h:
        h.step()
        msgid = h.send("TestInterface::out", "SetTestIntMessage", test_int=100)
        assert isinstance(msgid, int)
        h.step()
        assert h.read("TestInterface::out").test_int == 104
        h.send(h.reader("TestInterface::out"), TI.SetTestIntMessage(test_int=0))
        h.step()
        assert h.read("TestInterface::out").test_int == 6
        with pytest.raises(TypeError):
            h.send("TestInterface::out", TI.SetTestIntMessage(), test_int=1)
        with pytest.raises(NoWritingInstanceError):
            h.send("TestInterface::nobody", "SetTestIntMessage", test_int=1)
        with pytest.raises(ValueError, match="Type::id"):
            h.read("no-separator")


def test_feed_inputs_with_a_writer_and_run_one_hook() -> None:
    with Harness(Doubler()) as h:
        inp = h.open_writer(TI, "in")
        inp.test_int = 21
        inp.write()
        h.step_hook(WakeupHook.THINK)
        assert h.read("TestInterface::out").test_int == 42
        assert h.iterations == 0  # a single hook is not an iteration
        h.step_hook(WakeupHook.ACT)  # nothing at ACT
        assert h.thread("Doubler").statistics().loops == 1
        with pytest.raises(KeyError):
            h.thread("nobody")


def test_inline_runs_everything_in_the_test_thread() -> None:
    idents: list[int] = []

    class Where(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.ACT

        def loop(self) -> None:
            idents.append(threading.get_ident())

    with Harness([Where()]) as h:
        h.step(2)
        assert h.app.statistics().mainloop.executor == "inline"
        assert idents == [threading.get_ident()] * 2
    with Harness([Where("w2")], executor="threaded") as h:
        h.step()
        assert idents[-1] != threading.get_ident()


def test_logs_and_aspects_use_the_fake_time() -> None:
    class Talker(Thread, BlockedTimingAspect, LoggingAspect):
        wakeup_hook = WakeupHook.POST_LOOP

        def loop(self) -> None:
            self.logger.info("tick")

    records: list[LogRecord] = []
    with Harness(clock=FakeClock(Time(50, 0)), tick=1.0) as h:
        h.app.logger.add_listener(records.append)
        h.add(Talker())
        h.step(2)
    ticks = [r for r in records if r.message == "tick"]
    assert [r.time for r in ticks] == [Time(51, 0), Time(52, 0)]
    assert all(r.component == "Talker" for r in ticks)


def test_close_stops_everything_and_is_idempotent() -> None:
    h = Harness(DoublerPlugin)
    mine = h.open_reader(TI, "out")
    threads = h.app.thread_manager.threads()
    assert all(t.is_running() for t in threads)
    h.close()
    h.close()
    assert not any(t.is_running() for t in threads)
    assert not mine.is_valid()
    assert h.app.plugin_manager.loaded() == []


def test_a_failing_set_up_cleans_up_and_raises() -> None:
    class Broken(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.THINK

        def init(self) -> None:
            raise RuntimeError("no hardware")

    with pytest.raises(CannotInitializeThreadError, match="no hardware"):
        Harness([Sensor(), Broken()])

    class BrokenPlugin(Plugin):
        def threads(self) -> list[Thread]:
            return [Broken()]

    with pytest.raises(PluginLoadError, match="no hardware"):
        Harness(BrokenPlugin)


def test_load_and_unload_by_class_or_name() -> None:
    assert plugin_name_of(DoublerPlugin) == "doubler"

    class Plugin2(Plugin):
        pass

    assert plugin_name_of(Plugin2) == "plugin2"
    with Harness() as h:
        assert h.load(DoublerPlugin, name="dbl") == "dbl"
        h.unload("dbl")
        h.app.plugin_manager.register("again", DoublerPlugin)
        assert h.load("again") == "again"
        assert h.app.plugin_manager.loaded() == ["again"]


def test_config_object_keeps_its_host_values() -> None:
    cfg = Configuration()
    cfg.set_string("/fawkes/mainapp/executor", "threaded")
    with Harness(config=cfg) as h:
        assert h.config is cfg
        assert h.app.statistics().mainloop.executor == "threaded"
        assert cfg.get_uint("/fawkes/mainapp/desired_loop_time") == 0  # a default only
        assert cfg.is_default("/fawkes/mainapp/desired_loop_time")
    with pytest.raises(ValueError, match="executor"):
        Harness(executor="fibers")


def test_a_time_source_under_test_needs_install_clock_false() -> None:
    class Sim(Thread, TimeSourceAspect):
        def get_time(self) -> Time:
            return Time(9, 9)

        def loop(self) -> None:
            time.sleep(0.005)

    with Harness() as h, pytest.raises(CannotInitializeThreadError, match="TimeSourceAspect"):
        h.add(Sim())
    with Harness(install_clock=False) as h:
        h.add(Sim())
        assert h.app.clock.now() == Time(9, 9)


def test_open_reader_returns_the_typed_interface() -> None:
    with Harness() as h:
        w = h.open_writer(TI, "typed")
        w.test_string = "hello"
        w.write()
        r = h.open_reader(TI, "typed")
        assert isinstance(r, Interface) and r.test_string == "hello"
        assert h.blackboard.owner == "harness"
        assert r.owner() == "harness"
