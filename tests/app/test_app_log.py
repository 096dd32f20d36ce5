"""Each Application's framework records reach its own log, and only its own (issue 11, 5/6).

Framework code logs to module-level stdlib loggers (``fawkes.thread`` ...). These tests pin
that a thread's loop exception shows up in its application's ``Logger`` without
``capture_log``, that the failure rate limit still holds there, that a normal run logs no
warning, and that two applications in one process never see each other's records.
"""

from __future__ import annotations

import logging

import pytest

from fawkes.app import Application
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.config import Configuration
from fawkes.core import Thread
from fawkes.logging import CacheLogTarget, LogLevel
from fawkes.plugin import Plugin

THIRD_PARTY = logging.getLogger("some.library")


class Failing(Thread, BlockedTimingAspect):
    """Raises the same error in every loop; logs one third-party warning per loop."""

    wakeup_hook = WakeupHook.THINK

    def __init__(self, name: str, tag: str) -> None:
        super().__init__(name)
        self.tag = tag

    def loop(self) -> None:
        THIRD_PARTY.warning("library warning of %s", self.tag)
        raise ValueError(f"broken sensor of {self.tag}")


class Quiet(Thread, BlockedTimingAspect):
    """Counts its loops, nothing else."""

    wakeup_hook = WakeupHook.THINK

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.loops = 0

    def loop(self) -> None:
        self.loops += 1


def _app(capture_log: bool = False, loop_time_us: int = 1_000) -> Application:
    config = Configuration()
    config.set_value("/fawkes/logging/targets", ["cache"])
    config.set_value("/fawkes/mainapp/desired_loop_time", loop_time_us)
    return Application(config, capture_log=capture_log)


def _cache(app: Application) -> CacheLogTarget:
    cache = app.logger.cache_target
    assert cache is not None
    return cache


def _messages(cache: CacheLogTarget, min_level: LogLevel = LogLevel.WARN) -> list[str]:
    return [r.message for r in reversed(cache.records(min_level=min_level))]


def test_a_loop_exception_reaches_the_app_log_without_capture_log() -> None:
    app = _app(capture_log=False)
    assert not app.logger.captures_root
    cache = _cache(app)
    try:
        thread = Failing("sensor", "A")
        app.thread_manager.add(thread)
        app.step(20)
        errors = [r for r in cache.records(min_level=LogLevel.ERROR)]
        # The rate limit holds: 20 identical failures within seconds are one record so far.
        assert len(errors) == 1, _messages(cache)
        (first,) = errors
        assert "exception in loop() of thread 'sensor'" in first.message
        assert first.exception is not None and "broken sensor of A" in first.exception
        assert first.component == "fawkes.thread"
        # Third-party records are not taken in without capture_log.
        assert not any("library warning" in m for m in _messages(cache))
        app.thread_manager.remove(thread)  # the thread ends: the repeats are summed up
        summary = _messages(cache, LogLevel.ERROR)[1:]
        assert len(summary) == 1
        assert "repeated 19 more times" in summary[0]
        assert thread.statistics().exceptions == 20
    finally:
        app.stop()


def test_a_normal_run_logs_no_warning_or_error() -> None:
    # a 100 ms period: on a loaded machine a 1 ms one overruns and rightly warns about it
    app = _app(loop_time_us=100_000)
    cache = _cache(app)
    try:
        thread = Quiet("quiet")
        app.thread_manager.add(thread)
        app.step(5)
        app.start()
        app.mainloop.wait_first_iteration(5.0)
    finally:
        app.stop()
    assert thread.loops >= 5
    assert _messages(cache) == []
    assert cache.records(), "the run logged nothing at all (the cache target is not fed)"


@pytest.mark.parametrize("capture_log", [False, True])
def test_two_apps_never_see_each_others_records(capture_log: bool) -> None:
    a, b = _app(capture_log), _app(capture_log)
    cache_a, cache_b = _cache(a), _cache(b)
    try:
        a.thread_manager.add(Failing("sensor", "A"))
        b.thread_manager.add(Failing("sensor", "B"))
        a.step(3)
        b.step(3)
        a.start()  # the main-loop thread logs for its own application too
        b.start()
        a.mainloop.wait_first_iteration(5.0)
        b.mainloop.wait_first_iteration(5.0)
    finally:
        a.stop()
        b.stop()
    for cache, own, other in ((cache_a, "A", "B"), (cache_b, "B", "A")):
        text = "\n".join(
            f"{r.message}\n{r.exception or ''}" for r in cache.records(min_level=LogLevel.WARN)
        )
        assert f"broken sensor of {own}" in text
        assert f"broken sensor of {other}" not in text
        assert f"library warning of {other}" not in text
        assert (f"library warning of {own}" in text) is capture_log


def test_records_of_no_application_still_reach_every_capturing_app() -> None:
    a, b = _app(capture_log=True), _app(capture_log=True)
    try:
        THIRD_PARTY.warning("a library warning in no application's thread")
        for app in (a, b):
            assert "a library warning in no application's thread" in _messages(_cache(app))
    finally:
        a.stop()
        b.stop()


class _QuietPlugin(Plugin):
    def threads(self) -> list[Thread]:
        return [Quiet("quiet-plugin-thread")]


class _BrokenListener:
    def plugin_loaded(self, name: str) -> None:
        raise RuntimeError(f"listener bug on {name}")


def test_a_failing_plugin_listener_reaches_the_app_log_whoever_loads() -> None:
    app = _app(capture_log=False)
    cache = _cache(app)
    try:
        app.plugin_manager.register("quietplugin", _QuietPlugin)
        app.plugin_manager.add_listener(_BrokenListener())
        app.plugin_manager.load("quietplugin")  # from the test's thread, routed to no app
        assert app.plugin_manager.is_loaded("quietplugin")
        (record,) = [r for r in cache.records(min_level=LogLevel.ERROR)]
        assert "plugin listener" in record.message and "plugin_loaded" in record.message
        assert record.exception is not None and "listener bug on quietplugin" in record.exception
    finally:
        app.stop()
