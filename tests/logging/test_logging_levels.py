"""Tests of fawkes.logging.LogLevel and level filtering in a Logger."""

from __future__ import annotations

import logging

import pytest

from fawkes.logging import CacheLogTarget, Logger, LogLevel


def test_levels_are_ordered_and_map_onto_stdlib() -> None:
    assert LogLevel.DEBUG < LogLevel.INFO < LogLevel.WARN < LogLevel.ERROR < LogLevel.NONE
    assert int(LogLevel.DEBUG) == logging.DEBUG
    assert int(LogLevel.INFO) == logging.INFO
    assert int(LogLevel.WARN) == logging.WARNING
    assert int(LogLevel.ERROR) == logging.ERROR
    assert LogLevel.NONE > logging.CRITICAL
    assert LogLevel.WARN.stdlib_level == logging.WARNING
    assert str(LogLevel.WARN) == "WARN"


@pytest.mark.parametrize(
    ("text", "level"),
    [
        ("debug", LogLevel.DEBUG),
        ("INFO", LogLevel.INFO),
        ("warn", LogLevel.WARN),
        ("Warning", LogLevel.WARN),
        (" error ", LogLevel.ERROR),
        ("none", LogLevel.NONE),
        (logging.ERROR, LogLevel.ERROR),
        (LogLevel.DEBUG, LogLevel.DEBUG),
    ],
)
def test_parse_accepts_names_values_and_members(text: str | int, level: LogLevel) -> None:
    assert LogLevel.parse(text) is level


@pytest.mark.parametrize("bad", ["loud", "", 15, True, 2.0])
def test_parse_rejects_unknown_levels(bad: object) -> None:
    with pytest.raises(ValueError, match="log level"):
        LogLevel.parse(bad)  # type: ignore[arg-type]


def test_from_stdlib_rounds_down_and_caps_at_error() -> None:
    assert LogLevel.from_stdlib(5) is LogLevel.DEBUG
    assert LogLevel.from_stdlib(logging.DEBUG) is LogLevel.DEBUG
    assert LogLevel.from_stdlib(logging.INFO + 5) is LogLevel.INFO
    assert LogLevel.from_stdlib(logging.WARNING) is LogLevel.WARN
    assert LogLevel.from_stdlib(logging.ERROR) is LogLevel.ERROR
    assert LogLevel.from_stdlib(logging.CRITICAL) is LogLevel.ERROR


def _messages(cache: CacheLogTarget) -> list[str]:
    return [r.message for r in reversed(cache.records())]


def test_records_below_the_level_are_dropped() -> None:
    cache = CacheLogTarget(100)
    with Logger(level=LogLevel.WARN, targets=[cache]) as log:
        log.log_debug("c", "d")
        log.log_info("c", "i")
        log.log_warn("c", "w")
        log.log_error("c", "e")
        log.debug("d2")
        log.info("i2")
        log.warning("w2")
        log.error("e2")
        assert _messages(cache) == ["w", "e", "w2", "e2"]
        assert log.loglevel() is LogLevel.WARN


def test_set_loglevel_changes_filtering_at_run_time() -> None:
    cache = CacheLogTarget(100)
    with Logger(targets=[cache]) as log:
        assert log.loglevel() is LogLevel.INFO
        log.log_debug("c", "hidden")
        log.set_loglevel("debug")
        log.log_debug("c", "shown")
        assert log.is_enabled_for(LogLevel.DEBUG)
        log.set_loglevel(LogLevel.ERROR)
        log.log_warn("c", "hidden too")
        log.log_error("c", "error shown")
        assert not log.is_enabled_for("warn")
        assert _messages(cache) == ["shown", "error shown"]


def test_level_none_disables_everything() -> None:
    cache = CacheLogTarget(100)
    with Logger(level="none", targets=[cache]) as log:
        log.log_error("c", "e")
        log.exception("x")
        log.log(LogLevel.ERROR, "c", "e")
        assert not log.is_enabled_for(LogLevel.ERROR)
        assert not log.is_enabled_for(LogLevel.NONE)
        assert cache.records() == []


def test_log_with_level_argument_and_none_level_record() -> None:
    cache = CacheLogTarget(100)
    with Logger(level="debug", targets=[cache]) as log:
        log.log("warn", "c", "as name")
        log.log(LogLevel.DEBUG, "c", "as member")
        log.log(LogLevel.NONE, "c", "never")  # NONE is a threshold, not a record level
        assert [(r.level, r.message) for r in reversed(cache.records())] == [
            (LogLevel.WARN, "as name"),
            (LogLevel.DEBUG, "as member"),
        ]
        with pytest.raises(ValueError):
            log.log("loud", "c", "x")
    with pytest.raises(ValueError):
        Logger(level="loud")


def test_per_target_level_filters_further() -> None:
    everything = CacheLogTarget(100)
    errors_only = CacheLogTarget(100, level="error")
    with Logger(level="debug", targets=[everything, errors_only]) as log:
        log.log_debug("c", "d")
        log.log_error("c", "e")
        assert [r.message for r in everything.records()] == ["e", "d"]
        assert [r.message for r in errors_only.records()] == ["e"]
