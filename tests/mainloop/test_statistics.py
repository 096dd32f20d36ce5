"""Main-loop statistics as data (SPEC §9): frozen dataclasses per hook, thread and loop."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import pytest

from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.mainloop import HookStatistics, MainLoopStatistics, ThreadTimingStatistics
from fawkes.testing import wait_until

from ._support import HookThread, Journal

MakeApp = Callable[..., Application]


class Faulty(Thread, BlockedTimingAspect):
    wakeup_hook = WakeupHook.WORLDSTATE

    def loop(self) -> None:
        raise ValueError("bad model")


@pytest.mark.parametrize("executor", ["threaded", "inline"])
def test_per_hook_and_per_thread_numbers(
    make_app: MakeApp, journal: Journal, executor: str
) -> None:
    app = make_app({"/fawkes/mainapp/executor": executor})
    app.thread_manager.add(
        [
            HookThread("sense", WakeupHook.SENSOR_ACQUIRE, journal, sleep=0.002),
            HookThread("think", WakeupHook.THINK, journal),
            HookThread("think2", WakeupHook.THINK, journal),
            Faulty(),
        ]
    )
    app.step(4)
    st = app.statistics().mainloop
    assert isinstance(st, MainLoopStatistics)
    assert st.executor == executor
    assert st.iterations == 4
    assert not st.running
    assert [h.hook for h in st.hooks] == [h.name for h in WakeupHook]
    hooks = {h.hook: h for h in st.hooks}
    assert all(h.runs == 4 for h in st.hooks)
    assert hooks["THINK"].threads == 2 and hooks["SKILL"].threads == 0
    sense = hooks["SENSOR_ACQUIRE"]
    assert sense.max_time >= sense.mean_time >= 0.0015
    assert sense.max_time >= sense.last_time > 0.0
    assert hooks["SKILL"].max_time < sense.mean_time  # no threads: (next to) nothing
    assert st.max_loop_time >= st.mean_loop_time >= sense.mean_time
    threads = {t.name: t for t in st.threads}
    assert [t.name for t in st.threads] == ["sense", "Faulty", "think", "think2"]
    assert [t.hook for t in st.threads] == ["SENSOR_ACQUIRE", "WORLDSTATE", "THINK", "THINK"]
    assert threads["sense"].loops == 4 and threads["sense"].mean_time >= 0.0015
    assert threads["Faulty"].exceptions == 4 and threads["Faulty"].loops == 4
    assert threads["think"].overruns == 0 and threads["think"].exceptions == 0


def test_statistics_are_frozen_snapshots(make_app: MakeApp, journal: Journal) -> None:
    app = make_app()
    app.thread_manager.add(HookThread("t", WakeupHook.ACT, journal))
    app.step()
    st = app.statistics().mainloop
    for obj in (st, st.hooks[0], st.threads[0]):
        assert dataclasses.is_dataclass(obj)
        with pytest.raises(dataclasses.FrozenInstanceError):
            obj.__setattr__(dataclasses.fields(obj)[0].name, None)
    assert isinstance(st.hooks[0], HookStatistics)
    assert isinstance(st.threads[0], ThreadTimingStatistics)
    app.step()
    assert st.iterations == 1  # a snapshot does not change
    assert app.statistics().mainloop.iterations == 2


def test_period_and_jitter_of_the_background_loop(make_app: MakeApp, journal: Journal) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 20_000})
    app.thread_manager.add(HookThread("t", WakeupHook.PRE_LOOP, journal))
    app.start()
    assert wait_until(lambda: app.statistics().mainloop.iterations >= 6, 10.0)
    running = app.statistics().mainloop
    app.stop()
    assert running.running
    assert running.last_period > 0.0 and running.mean_period > 0.0
    assert running.jitter_max >= running.jitter_p99 >= 0.0
    assert running.jitter_mean >= 0.0
    assert not app.statistics().mainloop.running


def test_app_statistics_bundle_everything(make_app: MakeApp, journal: Journal) -> None:
    app = make_app()
    app.thread_manager.add(HookThread("t", WakeupHook.ACT, journal))
    app.step(2)
    st = app.statistics()
    assert dataclasses.is_dataclass(st)
    with pytest.raises(dataclasses.FrozenInstanceError):
        st.__setattr__("threads", ())
    assert st.mainloop.iterations == 2
    assert [t.name for t in st.threads] == ["t"] and st.threads[0].loops == 2
    assert st.plugins.loaded == ()
    assert st.blackboard is not None
