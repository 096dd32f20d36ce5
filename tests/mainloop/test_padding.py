"""The threaded executor sleeps through an iteration and its padding in one wait.

In the background loop the loop's thread wakes once per period: the end of the hooks is not
signalled while the period is not over (the thread wakes at the period's end, or earlier to
take over a hook that used up ``max_thread_time``). A task for the gap and ``stop()`` end that
sleep early; an iteration still running at the period's end is waited for as before.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from fawkes import Application
from fawkes.aspect import WakeupHook
from fawkes.core import WakeChannel
from fawkes.mainloop import ThreadedExecutor
from fawkes.testing import wait_until

from ._support import HookThread, Journal

MakeApp = Callable[..., Application]


class CountingChannel(WakeChannel):
    """A wake-up channel that counts its signals."""

    __slots__ = ("signals",)

    def __init__(self) -> None:
        super().__init__()
        self.signals = 0
        signal = self.signal

        def counted() -> object:
            self.signals += 1
            return signal()

        self.signal = counted


def _counting(app: Application) -> CountingChannel:
    ex = app.mainloop.executor()
    assert isinstance(ex, ThreadedExecutor)
    channel = CountingChannel()
    ex._channel = channel
    return channel


def test_the_end_of_an_iteration_in_time_is_not_signalled(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 20_000})
    app.thread_manager.add(
        [HookThread(f"pad-{h.name}", h, journal) for h in (WakeupHook.THINK, WakeupHook.ACT)]
    )
    channel = _counting(app)
    app.start()
    assert wait_until(lambda: len(journal.runs("pad-ACT")) >= 12, 10.0)
    app.stop()
    runs = len(journal.runs("pad-ACT"))
    # Signalled per iteration, it would be about one per run; only an iteration that ran
    # past its period (a stalled machine) and stop()'s interruption signal now.
    assert channel.signals < runs // 2
    thinks, acts = journal.runs("pad-THINK"), journal.runs("pad-ACT")
    for think, act in zip(thinks, acts, strict=False):  # hooks still in order, one per period
        assert think.end <= act.start
    assert app.statistics().mainloop.iterations >= runs - 1


def test_a_task_for_the_gap_and_stop_end_the_padding_early(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app({"/fawkes/mainapp/desired_loop_time": 1_000_000})  # 1 s periods
    app.thread_manager.add(HookThread("slow-period", WakeupHook.THINK, journal))
    app.start()
    # the second iteration is the first one the executor pads (the first one is waited for)
    assert wait_until(lambda: len(journal.runs()) >= 2, 10.0)
    ran_in: list[str] = []
    t0 = time.perf_counter()
    app.mainloop.run_between_iterations(lambda: ran_in.append(threading.current_thread().name))
    took = time.perf_counter() - t0
    assert ran_in == ["fawkes-mainloop"]
    assert took < 0.5  # not at the end of the 1 s period: the task ended the sleep
    t0 = time.perf_counter()
    app.stop()
    assert time.perf_counter() - t0 < 0.5
    assert len(journal.runs()) == 2  # no iteration started early for the task or the stop


def test_an_iteration_longer_than_its_period_is_waited_for(
    make_app: MakeApp, journal: Journal
) -> None:
    app = make_app(
        {
            "/fawkes/mainapp/desired_loop_time": 10_000,
            "/fawkes/mainapp/max_thread_time": 5_000_000,
        }
    )
    app.thread_manager.add(
        [
            HookThread("long-think", WakeupHook.THINK, journal, sleep=0.03),  # 3 periods
            HookThread("long-act", WakeupHook.ACT, journal),
        ]
    )
    app.start()
    assert wait_until(lambda: len(journal.runs("long-act")) >= 4, 10.0)
    app.stop()
    thinks, acts = journal.runs("long-think"), journal.runs("long-act")
    for think, act in zip(thinks, acts, strict=False):
        assert think.end <= act.start  # ACT after the long THINK, every iteration
    st = app.statistics().mainloop
    assert st.max_loop_time >= 0.03
    assert st.loop_time_overruns >= 2
