"""The threaded executor's wake-up channels (file descriptors) are released when the main loop
and its threads stop, and a chained iteration consumes exactly the signal it was sent."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

import pytest

from fawkes import Application
from fawkes.aspect import WakeupHook
from fawkes.mainloop import MainLoop, ThreadedExecutor

from ._support import HookThread, Journal

MakeApp = Callable[..., Application]

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="counts the open descriptors in /proc/self/fd"
)


def _open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def test_no_descriptor_left_after_the_app_stopped(make_app: MakeApp, journal: Journal) -> None:
    before = _open_fds()
    app = make_app({"/fawkes/mainapp/desired_loop_time": 1_000})
    app.thread_manager.add(
        [
            HookThread(f"fd-{h.name}", h, journal)
            for h in (WakeupHook.SENSOR_ACQUIRE, WakeupHook.ACT)
        ]
    )
    app.start()
    assert app.mainloop.wait_first_iteration(5.0)
    app.stop()
    assert len(journal.runs("fd-SENSOR_ACQUIRE")) >= 1
    assert _open_fds() == before


def test_step_reuses_one_channel_and_close_releases_it(make_app: MakeApp, journal: Journal) -> None:
    app = make_app()
    app.thread_manager.add(
        [HookThread(f"ch-{i}", WakeupHook.THINK, journal) for i in range(3)]
        + [HookThread("ch-act", WakeupHook.ACT, journal)]
    )
    ex = app.mainloop.executor()
    assert isinstance(ex, ThreadedExecutor)
    app.step()
    fds = _open_fds()
    app.step(20)  # every iteration consumed its one signal: no descriptor grows, none stale
    assert _open_fds() == fds
    assert len(journal.runs("ch-act")) == 21
    acts, thinks = journal.runs("ch-act"), journal.runs("ch-0")
    for think, act in zip(thinks, acts, strict=True):  # THINK's threads ran before ACT's
        assert think.end <= act.start
    ex.close()
    assert _open_fds() == fds - 1
    app.step()  # made again when needed
    assert len(journal.runs("ch-act")) == 22


def test_an_empty_iteration_needs_no_signal() -> None:
    ml = MainLoop()
    ml.step(3)  # no threads: finished by the loop's own thread, nothing to wait for
    assert ml.statistics().iterations == 3
    ml.stop()
