"""The main loop's time values are range-checked (issue 10 item 8, SPEC §24).

``desired_loop_time: 18446744073709551615`` ended the main-loop thread with ``OverflowError``
after one iteration, and ``max_thread_time`` at that value made every iteration fail. Every
time value out of its documented range is a logged error, and the default is used.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import pytest

from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.mainloop import MainLoop
from fawkes.mainloop.mainloop import MAX_DESIRED_LOOP_TIME_US, MAX_THREAD_TIME_US
from fawkes.testing import wait_until

from ._support import config

MakeApp = Callable[..., Application]
HUGE = 18446744073709551615  # 2**64 - 1, as in the report

BAD_VALUES: list[Any] = [HUGE, -1, float("nan"), float("inf"), "fast", True]


class _Ticker(Thread, BlockedTimingAspect):
    wakeup_hook = WakeupHook.THINK

    def __init__(self) -> None:
        super().__init__("range-ticker")
        self.loops = 0

    def loop(self) -> None:
        self.loops += 1


def _errors(caplog: pytest.LogCaptureFixture) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]


@pytest.mark.parametrize("value", BAD_VALUES, ids=repr)
def test_bad_desired_loop_time_gives_the_default_and_an_error(
    caplog: pytest.LogCaptureFixture, value: Any
) -> None:
    caplog.set_level(logging.ERROR, logger="fawkes.mainloop")
    loop = MainLoop(config({"/fawkes/mainapp/desired_loop_time": value}))
    assert loop.desired_period == pytest.approx(0.033333)
    errors = _errors(caplog)
    assert any("/fawkes/mainapp/desired_loop_time" in e and "out of range" in e for e in errors)
    assert any(str(MAX_DESIRED_LOOP_TIME_US) in e for e in errors)


@pytest.mark.parametrize("value", BAD_VALUES, ids=repr)
def test_bad_max_thread_time_gives_the_default_and_an_error(
    caplog: pytest.LogCaptureFixture, value: Any
) -> None:
    caplog.set_level(logging.ERROR, logger="fawkes.mainloop")
    loop = MainLoop(config({"/fawkes/mainapp/max_thread_time": value}))
    assert loop.max_thread_time == pytest.approx(0.066666)
    assert any(
        "/fawkes/mainapp/max_thread_time" in e and str(MAX_THREAD_TIME_US) in e
        for e in _errors(caplog)
    )


def test_values_in_range_are_taken() -> None:
    loop = MainLoop(
        config(
            {
                "/fawkes/mainapp/desired_loop_time": MAX_DESIRED_LOOP_TIME_US,
                "/fawkes/mainapp/max_thread_time": 0,
            }
        )
    )
    assert loop.desired_period == 10.0 and loop.max_thread_time is None
    loop = MainLoop(config({"/fawkes/mainapp/desired_loop_time": 0}))
    assert loop.desired_period == 0.0


@pytest.mark.parametrize(
    "path", ["/fawkes/mainapp/desired_loop_time", "/fawkes/mainapp/max_thread_time"]
)
def test_a_huge_time_value_does_not_stop_the_running_loop(
    make_app: MakeApp, caplog: pytest.LogCaptureFixture, path: str
) -> None:
    caplog.set_level(logging.ERROR)
    app = make_app({path: HUGE})
    ticker = _Ticker()
    app.thread_manager.add(ticker)
    app.start()
    assert wait_until(lambda: ticker.loops >= 5, 10.0)
    assert wait_until(lambda: app.statistics().mainloop.iterations >= 5, 10.0)
    assert app.mainloop.is_running()
    assert not [e for e in _errors(caplog) if "iteration failed" in e]
    assert any(path in e for e in _errors(caplog))
