"""``MainLoopAspect`` (SPEC §7, §9): a thread replaces the main loop's iteration."""

from __future__ import annotations

import threading
from collections.abc import Callable

import pytest

from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, MainLoopAspect, WakeupHook
from fawkes.core import OpMode, Thread
from fawkes.errors import CannotInitializeThreadError
from fawkes.testing import wait_until

MakeApp = Callable[..., Application]


class Hooked(Thread, BlockedTimingAspect):
    def __init__(self, hook: WakeupHook, log: list[str]) -> None:
        super().__init__(f"at-{hook.name}")
        self.wakeup_hook = hook
        self.log = log

    def loop(self) -> None:
        self.log.append(self.wakeup_hook.name)


class ActFirst(Thread, MainLoopAspect):
    """Runs only ACT and THINK, in that order (a custom schedule)."""

    def __init__(self, log: list[str], name: str = "act-first") -> None:
        super().__init__(name)
        self.log = log
        self.idents: list[int] = []

    def loop(self) -> None:
        self.idents.append(threading.get_ident())
        self.log.append("begin")
        self.mainloop_executor.wakeup_and_wait(WakeupHook.ACT, 5.0)
        self.mainloop_executor.wakeup_and_wait(WakeupHook.THINK, 5.0)


@pytest.mark.parametrize("executor", ["threaded", "inline"])
def test_the_mainloop_thread_decides_which_hooks_run(make_app: MakeApp, executor: str) -> None:
    app = make_app({"/fawkes/mainapp/executor": executor})
    log: list[str] = []
    ml = ActFirst(log)
    app.thread_manager.add([Hooked(h, log) for h in WakeupHook] + [ml])
    assert ml.opmode is OpMode.WAIT_FOR_WAKEUP
    app.step(2)
    assert log == ["begin", "ACT", "THINK"] * 2
    me = threading.get_ident()
    if executor == "inline":
        assert ml.idents == [me, me]  # run in the caller, like every inline loop
    else:
        assert me not in ml.idents


def test_the_normal_loop_comes_back_when_the_thread_goes(make_app: MakeApp) -> None:
    app = make_app()
    log: list[str] = []
    ml = ActFirst(log)
    app.thread_manager.add([Hooked(WakeupHook.SKILL, log), ml])
    app.step()
    assert log == ["begin"]  # SKILL is not in its schedule
    app.thread_manager.remove(ml)
    log.clear()
    app.step()
    assert log == ["SKILL"]


def test_the_mainloop_thread_drives_the_background_loop(make_app: MakeApp) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 2_000})
    log: list[str] = []
    app.thread_manager.add([Hooked(WakeupHook.THINK, log), ActFirst(log)])
    app.start()
    assert wait_until(lambda: log.count("THINK") >= 3)
    app.stop()
    assert "ACT" not in log  # no thread at ACT: nothing but THINK ran
    assert log[:2] == ["begin", "THINK"]


def test_at_most_one_mainloop_thread(make_app: MakeApp) -> None:
    app = make_app()
    app.thread_manager.add(ActFirst([], "first"))
    second = ActFirst([], "second")
    with pytest.raises(CannotInitializeThreadError) as info:
        app.thread_manager.add(second)
    assert info.value.aspect == "MainLoopAspect"
    assert "first" in str(info.value)
    assert not hasattr(second, "mainloop_executor")


def test_a_continuous_mainloop_thread_is_refused(make_app: MakeApp) -> None:
    app = make_app()
    bad = ActFirst([], "bad")
    bad.opmode = OpMode.CONTINUOUS
    with pytest.raises(CannotInitializeThreadError, match="WAIT_FOR_WAKEUP"):
        app.thread_manager.add(bad)
    assert not bad.started()
