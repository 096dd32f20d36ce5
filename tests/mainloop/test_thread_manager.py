"""``ThreadManager`` (SPEC §6, §7, §14): atomic add with rollback, names, remove, errors."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import pytest

from fawkes import Application, interfaces
from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, LoggingAspect, WakeupHook
from fawkes.core import OpMode, Thread
from fawkes.errors import CannotInitializeThreadError
from fawkes.testing import wait_until

MakeApp = Callable[..., Application]


class Worker(Thread, BlockedTimingAspect, BlackBoardAspect, LoggingAspect):
    """Opens ``TestInterface::<name>`` in init(); records its life cycle in ``events``."""

    wakeup_hook = WakeupHook.THINK

    def __init__(self, name: str, events: list[str], fail: bool = False) -> None:
        super().__init__(name)
        self.events = events
        self.fail = fail
        self.iface: interfaces.TestInterface | None = None
        self.in_loop = False
        self.finalize_saw_loop = False
        self.finalize_had_blackboard = False

    def init(self) -> None:
        self.iface = self.blackboard.open_for_writing(interfaces.TestInterface, self.name)
        self.events.append(f"init {self.name}")
        if self.fail:
            raise RuntimeError(f"{self.name} cannot start")

    def loop(self) -> None:
        self.in_loop = True
        time.sleep(0.01)
        self.in_loop = False

    def finalize(self) -> None:
        self.finalize_saw_loop = self.in_loop
        self.finalize_had_blackboard = hasattr(self, "blackboard")
        self.events.append(f"finalize {self.name}")


def test_a_failing_init_rolls_back_that_thread_and_the_ones_before_it(
    make_app: MakeApp,
) -> None:
    app = make_app()
    events: list[str] = []
    a, b, c = Worker("a", events), Worker("b", events, fail=True), Worker("c", events)
    with pytest.raises(CannotInitializeThreadError) as info:
        app.thread_manager.add([a, b, c])
    err = info.value
    assert err.thread == "b"
    assert isinstance(err.__cause__, RuntimeError)
    assert "b cannot start" in str(err)
    # a was finalised again (its finalize() ran), b's init failed, c was never touched.
    assert events == ["init a", "init b", "finalize a"]
    for t in (a, b, c):
        assert not t.started()
        assert not hasattr(t, "blackboard")
        assert not hasattr(t, "logger")
    assert a.iface is not None and not a.iface.is_valid()
    assert b.iface is not None and not b.iface.is_valid()
    assert app.blackboard.list_all() == []
    assert app.mainloop.executor().threads(WakeupHook.THINK) == ()
    assert app.thread_manager.threads() == []
    # The same names can be added again afterwards.
    app.thread_manager.add([Worker("a", events), Worker("b", events)])
    assert app.thread_manager.names() == {"a", "b"}


def test_blocked_timing_with_explicit_continuous_fails_to_initialise(make_app: MakeApp) -> None:
    class Hooked(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.ACT

    app = make_app()
    t = Hooked(opmode=OpMode.CONTINUOUS)
    with pytest.raises(CannotInitializeThreadError) as info:
        app.thread_manager.add(t)
    assert info.value.aspect == "BlockedTimingAspect"
    assert "CONTINUOUS" in str(info.value)
    assert not t.started()
    assert app.mainloop.executor().threads(WakeupHook.ACT) == ()
    # Without an explicit opmode it is WAIT_FOR_WAKEUP.
    ok = Hooked()
    assert ok.resolved_opmode() is OpMode.WAIT_FOR_WAKEUP
    app.thread_manager.add(ok)
    assert ok.opmode is OpMode.WAIT_FOR_WAKEUP


def test_blocked_timing_needs_a_hook(make_app: MakeApp) -> None:
    class NoHook(Thread, BlockedTimingAspect):
        pass

    with pytest.raises(CannotInitializeThreadError, match="wakeup_hook"):
        make_app().thread_manager.add(NoHook())


def test_names_are_unique(make_app: MakeApp) -> None:
    app = make_app()
    events: list[str] = []
    app.thread_manager.add(Worker("x", events))
    with pytest.raises(CannotInitializeThreadError, match="'x'"):
        app.thread_manager.add(Worker("x", events))
    with pytest.raises(CannotInitializeThreadError, match="'y'"):
        app.thread_manager.add([Worker("y", events), Worker("y", events)])
    assert app.thread_manager.names() == {"x"}
    assert events == ["init x"]


def test_a_thread_cannot_be_added_twice_or_reused(make_app: MakeApp) -> None:
    app = make_app()
    events: list[str] = []
    t = Worker("w", events)
    app.thread_manager.add(t)
    with pytest.raises(CannotInitializeThreadError, match="added already"):
        app.thread_manager.add(t)
    app.thread_manager.remove(t)
    with pytest.raises(CannotInitializeThreadError, match="reused"):
        app.thread_manager.add(t)


def test_remove_joins_before_finalize_and_finalises_aspects_last(make_app: MakeApp) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 1_000})
    events: list[str] = []
    ts = [Worker(n, events) for n in ("p", "q", "r")]
    app.thread_manager.add(ts)
    app.start()
    assert wait_until(lambda: all(t.statistics().loops >= 2 for t in ts))
    app.thread_manager.remove(ts)
    assert events[3:] == ["finalize r", "finalize q", "finalize p"]  # reverse order
    for t in ts:
        assert not t.is_running()
        assert not t.finalize_saw_loop  # finalize() never runs while loop() does
        assert t.finalize_had_blackboard  # aspects are finalised after finalize()
        assert not hasattr(t, "blackboard")
        assert t.iface is not None and not t.iface.is_valid()


def test_prepare_finalize_reports_who_refuses(make_app: MakeApp) -> None:
    class Stubborn(Thread):
        def loop(self) -> None:
            time.sleep(0.01)

        def prepare_finalize_user(self) -> bool:
            return False

    app = make_app()
    t = Stubborn("stubborn")
    app.thread_manager.add(t)
    refusal = app.thread_manager.prepare_finalize([t])
    assert refusal is not None and "stubborn" in refusal
    assert t.is_running()


@pytest.mark.parametrize("executor", ["threaded", "inline"])
def test_an_exception_in_loop_is_logged_counted_and_the_loop_goes_on(
    make_app: MakeApp, caplog: pytest.LogCaptureFixture, executor: str
) -> None:
    ran: list[str] = []

    class Crashy(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.THINK

        def loop(self) -> None:
            ran.append(self.name)
            raise KeyError("missing")

    class Fine(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.ACT

        def loop(self) -> None:
            ran.append(self.name)

    app = make_app({"/fawkes/mainapp/executor": executor})
    crashy = Crashy("crashy")
    app.thread_manager.add([crashy, Fine("fine")])
    caplog.set_level(logging.ERROR)
    app.step(3)
    assert ran == ["crashy", "fine"] * 3
    assert crashy.statistics().exceptions == 3 and crashy.statistics().loops == 3
    logged = [r for r in caplog.records if "crashy" in r.getMessage()]
    # the first failure with its traceback; identical repeats are only counted (issue 10)
    assert [bool(r.exc_info) for r in logged] == [True]
    assert "KeyError" in caplog.text


def test_continuous_threads_run_on_their_own(make_app: MakeApp) -> None:
    ticks = threading.Semaphore(0)

    class Free(Thread):
        def loop(self) -> None:
            ticks.release()
            time.sleep(0.005)

    app = make_app()
    t = Free()
    app.thread_manager.add(t)
    assert t.opmode is OpMode.CONTINUOUS
    for _ in range(3):
        assert ticks.acquire(timeout=5.0)  # without any step()
    app.thread_manager.remove(t)
    assert not t.is_running()
