"""Tests of fawkes.logging.Logger and ComponentLogger: components, exceptions, root capture,
isolation, targets and the record flow."""

from __future__ import annotations

import gc
import logging
import threading
from collections.abc import Iterator

import pytest

from fawkes._context import acting_as
from fawkes.clock import Clock, Time
from fawkes.logging import (
    CacheLogTarget,
    ComponentLogger,
    Logger,
    LogLevel,
    LogRecord,
    NetworkLogTarget,
)


class FixedTime:
    """A time source that tells a settable time."""

    def __init__(self, time: Time) -> None:
        self.time = time

    def get_time(self) -> Time:
        return self.time


class BrokenTime:
    """A time source that fails."""

    def get_time(self) -> Time:
        raise RuntimeError("simulator gone")


class Collect(logging.Handler):
    """A plain stdlib handler that keeps the stdlib records."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@pytest.fixture
def cache() -> CacheLogTarget:
    return CacheLogTarget(100)


@pytest.fixture
def log(cache: CacheLogTarget) -> Iterator[Logger]:
    logger = Logger(level="debug", targets=[cache])
    yield logger
    logger.close()


def newest(cache: CacheLogTarget) -> LogRecord:
    records = cache.records(1)
    assert records, "no record was logged"
    return records[0]


# ---------------------------------------------------------------------- components


def test_fawkes_style_calls_name_their_component(log: Logger, cache: CacheLogTarget) -> None:
    log.log_info("MotorThread", "speed %d m/s", 3)
    record = newest(cache)
    assert (record.component, record.level, record.message) == (
        "MotorThread",
        LogLevel.INFO,
        "speed 3 m/s",
    )
    log.log_warn("X", "100% sure")  # no args: '%' is left alone
    assert newest(cache).message == "100% sure"


def test_stdlib_style_calls_use_the_fawkes_thread_name(log: Logger, cache: CacheLogTarget) -> None:
    log.info("outside")
    assert newest(cache).component == "fawkes"
    with acting_as("MyThread"):
        log.warning("inside %s", "a thread")
        record = newest(cache)
        assert (record.component, record.message) == ("MyThread", "inside a thread")
        log.log_info("Explicit", "named")
        assert newest(cache).component == "Explicit"
    log.error("outside again")
    assert newest(cache).component == "fawkes"


def test_thread_name_is_per_python_thread(log: Logger, cache: CacheLogTarget) -> None:
    def run() -> None:
        with acting_as("Worker"):
            log.info("from worker")

    with acting_as("Main"):
        worker = threading.Thread(target=run)
        worker.start()
        worker.join(timeout=10)
        assert not worker.is_alive()
        log.info("from main")
    assert {(r.component, r.message) for r in cache.records()} == {
        ("Worker", "from worker"),
        ("Main", "from main"),
    }


def test_component_logger_offers_both_styles(log: Logger, cache: CacheLogTarget) -> None:
    view = log.for_component("LaserThread")
    assert isinstance(view, ComponentLogger)
    assert (view.component, view.logger) == ("LaserThread", log)
    view.log_info("LaserThread", "fawkes style")
    view.info("stdlib %s", "style")
    with acting_as("OtherThread"):
        view.debug("bound wins")
    view.log_error("Someone", "explicit component wins")
    got = [(r.component, r.level, r.message) for r in reversed(cache.records())]
    assert got == [
        ("LaserThread", LogLevel.INFO, "fawkes style"),
        ("LaserThread", LogLevel.INFO, "stdlib style"),
        ("LaserThread", LogLevel.DEBUG, "bound wins"),
        ("Someone", LogLevel.ERROR, "explicit component wins"),
    ]
    assert view.loglevel() is LogLevel.DEBUG
    log.set_loglevel("error")
    view.warning("dropped")
    assert not view.is_enabled_for("warn")
    assert len(cache) == 4


def test_critical_maps_to_error(log: Logger, cache: CacheLogTarget) -> None:
    log.critical("bad")
    assert newest(cache).level is LogLevel.ERROR


# ---------------------------------------------------------------------- exceptions


def _raise_value_error() -> None:
    raise ValueError("bad value 42")


def test_exception_carries_the_traceback(log: Logger, cache: CacheLogTarget) -> None:
    try:
        _raise_value_error()
    except ValueError:
        log.exception("failed to %s", "compute")
    record = newest(cache)
    assert (record.level, record.message) == (LogLevel.ERROR, "failed to compute")
    assert record.exception is not None
    assert record.exception.startswith("Traceback (most recent call last):")
    assert "_raise_value_error" in record.exception
    assert record.exception.rstrip().endswith("ValueError: bad value 42")


def test_log_exception_names_the_exception(log: Logger, cache: CacheLogTarget) -> None:
    try:
        _raise_value_error()
    except ValueError as exc:
        caught = exc
    log.log_exception("Planner", caught)
    record = newest(cache)
    assert (record.component, record.level, record.message) == (
        "Planner",
        LogLevel.ERROR,
        "ValueError: bad value 42",
    )
    assert record.exception is not None and "_raise_value_error" in record.exception
    log.for_component("Planner").log_exception("Planner", caught, "giving up", level="warn")
    record = newest(cache)
    assert (record.level, record.message) == (LogLevel.WARN, "giving up")
    assert record.exception is not None and "ValueError: bad value 42" in record.exception


def test_records_without_exception_have_none(log: Logger, cache: CacheLogTarget) -> None:
    log.info("plain")
    log.exception("not in an except block")
    assert [r.exception for r in cache.records()] == [None, None]


def test_exc_info_argument_like_stdlib(log: Logger, cache: CacheLogTarget) -> None:
    log.warning("with exception object", exc_info=KeyError("k"))
    record = newest(cache)
    assert record.exception is not None and "KeyError: 'k'" in record.exception


def test_bad_format_arguments_do_not_lose_the_record(log: Logger, cache: CacheLogTarget) -> None:
    log.info("%d items", "not a number")
    record = newest(cache)
    assert "%d items" in record.message and "not a number" in record.message


# ---------------------------------------------------------------------- time


def test_records_carry_the_fawkes_clock_time(cache: CacheLogTarget) -> None:
    clock = Clock()
    source = FixedTime(Time(12, 345))
    clock.set_time_source(source)
    with Logger(clock, targets=[cache]) as log:
        log.info("at 12 s")
        source.time = Time(13, 0)
        log.log_info("c", "at 13 s")
        assert [r.time for r in reversed(cache.records())] == [Time(12, 345), Time(13, 0)]
        assert log.clock is clock


def test_without_a_clock_system_time_is_used(log: Logger, cache: CacheLogTarget) -> None:
    before = Time.now_system()
    log.info("now")
    after = Time.now_system()
    assert before <= newest(cache).time <= after


def test_broken_time_source_falls_back_to_system_time(cache: CacheLogTarget) -> None:
    clock = Clock()
    clock.set_time_source(BrokenTime())
    with Logger(clock, targets=[cache]) as log:
        before = Time.now_system()
        log.info("still logged")
        assert newest(cache).time >= before


# ---------------------------------------------------------------------- stdlib handlers


def test_any_stdlib_handler_is_a_target_with_caller_info(log: Logger) -> None:
    collect = Collect()
    log.add_target(collect)
    log.info("a")
    line_a = test_any_stdlib_handler_is_a_target_with_caller_info.__code__.co_firstlineno + 3
    log.for_component("T").log_warn("T", "b")
    log.log_exception("T", RuntimeError("c"))
    assert [r.getMessage() for r in collect.records] == ["a", "b", "RuntimeError: c"]
    for record in collect.records:
        assert record.pathname == __file__
        assert record.funcName == "test_any_stdlib_handler_is_a_target_with_caller_info"
    assert collect.records[0].lineno == line_a
    assert collect.records[1].fawkes_component == "T"  # type: ignore[attr-defined]
    assert collect.records[0].name == log.name


def test_add_and_remove_targets(log: Logger, cache: CacheLogTarget) -> None:
    second = CacheLogTarget(10)
    log.add_target(second)
    log.add_target(second)  # twice: once
    assert log.targets() == [cache, second]
    log.info("both")
    log.remove_target(second)
    log.remove_target(second)  # not there: no-op
    log.info("first only")
    assert [r.message for r in second.records()] == ["both"]
    assert [r.message for r in cache.records()] == ["first only", "both"]
    with pytest.raises(TypeError):
        log.add_target(object())  # type: ignore[arg-type]


def test_close_removes_and_closes_targets_and_silences(cache: CacheLogTarget) -> None:
    closed: list[str] = []

    class Tracking(Collect):
        def close(self) -> None:
            closed.append("closed")
            super().close()

    tracking = Tracking()
    log = Logger(targets=[cache, tracking])
    log.close()
    log.close()  # idempotent
    assert log.closed and log.targets() == []
    assert closed == ["closed"]
    log.log_error("c", "after close")
    log.error("after close")
    assert cache.records() == [] and tracking.records == []
    with pytest.raises(ValueError, match="closed"):
        log.add_target(CacheLogTarget(1))


# ---------------------------------------------------------------------- isolation, root


def test_two_loggers_do_not_see_each_others_records() -> None:
    cache_a, cache_b = CacheLogTarget(10), CacheLogTarget(10)
    with Logger(targets=[cache_a]) as a, Logger(targets=[cache_b]) as b:
        assert a.name != b.name
        a.log_info("A", "for a")
        b.info("for b")
        assert [r.message for r in cache_a.records()] == ["for a"]
        assert [r.message for r in cache_b.records()] == ["for b"]


def test_fawkes_records_do_not_reach_the_root_logger() -> None:
    root_collect = Collect()
    root = logging.getLogger()
    root.addHandler(root_collect)
    try:
        with Logger(targets=[CacheLogTarget(10)]) as log:
            log.error("private")
    finally:
        root.removeHandler(root_collect)
    assert root_collect.records == []


def test_third_party_records_are_captured_until_close(cache: CacheLogTarget) -> None:
    root = logging.getLogger()
    handlers_before = list(root.handlers)
    log = Logger(targets=[cache], capture_root=True)
    assert log.captures_root and len(root.handlers) == len(handlers_before) + 1
    logging.getLogger("somelib").warning("disk %s full", "/dev/sda")
    record = newest(cache)
    assert (record.component, record.level, record.message) == (
        "somelib",
        LogLevel.WARN,
        "disk /dev/sda full",
    )
    log.close()
    assert root.handlers == handlers_before
    logging.getLogger("somelib").warning("after close")
    assert [r.message for r in cache.records()] == ["disk /dev/sda full"]


def test_captured_records_pass_the_logger_level(cache: CacheLogTarget) -> None:
    with Logger(targets=[cache], capture_root=True, level="error") as log:
        logging.getLogger("somelib").warning("too low")
        logging.getLogger("somelib").error("high enough")
        log.set_loglevel("warn")
        logging.getLogger("somelib").warning("now enough")
    assert [r.message for r in reversed(cache.records())] == ["high enough", "now enough"]


def test_captured_exception_and_component_extra(cache: CacheLogTarget) -> None:
    with Logger(targets=[cache], capture_root=True):
        try:
            _raise_value_error()
        except ValueError:
            logging.getLogger("somelib").exception("lib failed")
        record = newest(cache)
        assert record.component == "somelib"
        assert record.exception is not None and "bad value 42" in record.exception
        logging.getLogger("fawkes.blackboard").warning(
            "internal", extra={"fawkes_component": "BlackBoard"}
        )
        assert newest(cache).component == "BlackBoard"


def test_two_capturing_loggers_stamp_with_their_own_clocks() -> None:
    clock_a, clock_b = Clock(), Clock()
    clock_a.set_time_source(FixedTime(Time(1, 0)))
    clock_b.set_time_source(FixedTime(Time(2, 0)))
    cache_a, cache_b = CacheLogTarget(10), CacheLogTarget(10)
    with (
        Logger(clock_a, targets=[cache_a], capture_root=True),
        Logger(clock_b, targets=[cache_b], capture_root=True),
    ):
        logging.getLogger("somelib").warning("shared")
    assert [(r.time, r.message) for r in cache_a.records()] == [(Time(1, 0), "shared")]
    assert [(r.time, r.message) for r in cache_b.records()] == [(Time(2, 0), "shared")]


def test_set_capture_root_toggles() -> None:
    root = logging.getLogger()
    handlers_before = list(root.handlers)
    cache = CacheLogTarget(10)
    with Logger(targets=[cache]) as log:
        log.set_capture_root(True)
        log.set_capture_root(True)  # once
        assert len(root.handlers) == len(handlers_before) + 1
        log.set_capture_root(False)
        assert root.handlers == handlers_before and not log.captures_root
        logging.getLogger("somelib").warning("not captured")
    assert cache.records() == []


def test_forgotten_logger_leaves_the_root_logger_clean() -> None:
    root = logging.getLogger()
    handlers_before = list(root.handlers)
    log = Logger(capture_root=True)
    assert len(root.handlers) == len(handlers_before) + 1
    del log
    gc.collect()
    assert root.handlers == handlers_before


# ---------------------------------------------------------------------- listeners, loops


def test_listeners_get_records_and_failures_are_swallowed(log: Logger) -> None:
    got: list[LogRecord] = []

    def failing(record: LogRecord) -> None:
        raise RuntimeError("listener bug")

    assert log.network_target is None
    log.add_listener(failing)
    log.add_listener(got.append)
    target = log.network_target
    assert isinstance(target, NetworkLogTarget)
    log.log_warn("Nav", "blocked")
    assert [(r.component, r.message) for r in got] == [("Nav", "blocked")]
    assert target.listener_errors == 1
    log.remove_listener(got.append)
    log.info("unheard")
    assert len(got) == 1


def test_a_target_that_logs_again_does_not_loop(log: Logger) -> None:
    calls: list[str] = []

    def chatty(record: LogRecord) -> None:
        calls.append(record.message)
        log.error("listener logs: %s", record.message)
        logging.getLogger("somelib").error("and through stdlib")

    log.set_capture_root(True)
    log.add_listener(chatty)
    log.info("one")
    assert calls == ["one"]
    assert log.network_target is not None and log.network_target.listener_errors == 0


def test_logging_from_many_threads(log: Logger, cache: CacheLogTarget) -> None:
    def run(n: int) -> None:
        with acting_as(f"T{n}"):
            for i in range(20):
                log.info("msg %d", i)

    threads = [threading.Thread(target=run, args=(n,)) for n in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=20)
        assert not t.is_alive()
    records = cache.records()
    assert len(records) == 80
    for n in range(4):
        mine = [r.message for r in reversed(records) if r.component == f"T{n}"]
        assert mine == [f"msg {i}" for i in range(20)]
