"""Tests of configuring a Logger from ``/fawkes/logging/...`` values."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import pytest

from fawkes.errors import ConfigError, ConfigTypeMismatchError
from fawkes.logging import (
    CacheLogTarget,
    ConsoleLogTarget,
    FileLogTarget,
    Logger,
    LogLevel,
    NetworkLogTarget,
)

_MISSING = object()


class FakeConfig:
    """The part of fawkes.config.Configuration that logging uses: get_value(path, default)."""

    def __init__(self, values: dict[str, Any]) -> None:
        self.values = values
        self.asked: list[str] = []

    def get_value(self, path: str, default: Any = _MISSING) -> Any:
        self.asked.append(path)
        if path in self.values:
            return self.values[path]
        if default is _MISSING:
            raise KeyError(path)
        return default


def target_types(log: Logger) -> list[type]:
    return [type(t) for t in log.targets()]


def test_without_config_console_and_cache_at_info() -> None:
    with Logger.from_config(None) as log:
        assert target_types(log) == [ConsoleLogTarget, CacheLogTarget]
        assert log.loglevel() is LogLevel.INFO
        assert log.cache_target is not None and log.cache_target.size == 1000
        assert log.network_target is None


def test_empty_config_gives_the_defaults() -> None:
    config = FakeConfig({})
    with Logger.from_config(config) as log:
        assert target_types(log) == [ConsoleLogTarget, CacheLogTarget]
    assert "/fawkes/logging/targets" in config.asked
    assert "/fawkes/logging/level" in config.asked


def test_targets_are_chosen_by_config() -> None:
    config = FakeConfig(
        {
            "/fawkes/logging/targets": ["cache", "network"],
            "/fawkes/logging/level": "debug",
            "/fawkes/logging/cache/size": 3,
        }
    )
    with Logger.from_config(config) as log:
        assert target_types(log) == [CacheLogTarget, NetworkLogTarget]
        assert log.loglevel() is LogLevel.DEBUG
        cache = log.cache_target
        assert cache is not None and cache.size == 3
        assert isinstance(log.network_target, NetworkLogTarget)
        for i in range(5):
            log.log_debug("c", f"m{i}")
        assert [r.message for r in cache.records()] == ["m4", "m3", "m2"]


def test_file_target_from_config(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "robot.log"
    config = FakeConfig(
        {
            "/fawkes/logging/targets": "file, Cache",
            "/fawkes/logging/level": "warn",
            "/fawkes/logging/file/path": str(path),
            "/fawkes/logging/file/max_bytes": 1000,
            "/fawkes/logging/file/backup_count": 3,
        }
    )
    with Logger.from_config(config) as log:
        assert target_types(log) == [FileLogTarget, CacheLogTarget]
        file_target = log.targets()[0]
        assert isinstance(file_target, FileLogTarget)
        assert file_target.path == path
        assert (file_target.maxBytes, file_target.backupCount) == (1000, 3)
        log.log_info("c", "dropped")
        log.log_warn("c", "kept")
    assert path.read_text(encoding="utf-8").splitlines()[-1].endswith("WARN c: kept")
    assert "dropped" not in path.read_text(encoding="utf-8")


def test_empty_target_list_logs_nowhere() -> None:
    with Logger.from_config(FakeConfig({"/fawkes/logging/targets": []})) as log:
        assert log.targets() == []
        log.log_error("c", "into the void")  # nothing printed, nothing raised


def test_duplicate_names_give_one_target() -> None:
    config = FakeConfig({"/fawkes/logging/targets": ["cache", "CACHE"]})
    with Logger.from_config(config) as log:
        assert target_types(log) == [CacheLogTarget]


def test_per_target_level_from_config() -> None:
    config = FakeConfig(
        {
            "/fawkes/logging/targets": ["console", "cache"],
            "/fawkes/logging/level": "debug",
            "/fawkes/logging/console/level": "error",
        }
    )
    with Logger.from_config(config) as log:
        console, cache = log.targets()
        assert console.level == logging.ERROR
        assert cache.level == logging.NOTSET


@pytest.mark.parametrize(
    ("values", "error", "match"),
    [
        ({"/fawkes/logging/targets": ["console", "syslog"]}, ConfigError, "'syslog'"),
        ({"/fawkes/logging/targets": [1]}, ConfigTypeMismatchError, "targets"),
        ({"/fawkes/logging/targets": 7}, ConfigTypeMismatchError, "targets"),
        ({"/fawkes/logging/level": "loud"}, ConfigError, "'loud'"),
        ({"/fawkes/logging/level": True}, ConfigTypeMismatchError, "level"),
        (
            {"/fawkes/logging/targets": ["cache"], "/fawkes/logging/cache/size": 0},
            ConfigError,
            "cache/size",
        ),
        (
            {"/fawkes/logging/targets": ["file"], "/fawkes/logging/file/max_bytes": "big"},
            ConfigTypeMismatchError,
            "max_bytes",
        ),
        (
            {"/fawkes/logging/targets": ["file"], "/fawkes/logging/file/path": ""},
            ConfigTypeMismatchError,
            "file/path",
        ),
    ],
)
def test_bad_values_name_the_path(
    values: dict[str, Any], error: type[Exception], match: str
) -> None:
    root_before = list(logging.getLogger().handlers)
    with pytest.raises(error, match=match) as info:
        Logger.from_config(FakeConfig(values), capture_root=True)
    assert isinstance(info.value, ConfigError)
    assert info.value.path is not None and info.value.path.startswith("/fawkes/logging/")
    assert logging.getLogger().handlers == root_before  # nothing leaked


def test_a_failing_later_target_closes_the_earlier_ones(tmp_path: Path) -> None:
    config = FakeConfig(
        {
            "/fawkes/logging/targets": ["file", "cache"],
            "/fawkes/logging/file/path": str(tmp_path / "a.log"),
            "/fawkes/logging/cache/size": -1,
        }
    )
    with pytest.raises(ConfigError, match="cache/size"):
        Logger.from_config(config)
    # An unclosed file would surface as a ResourceWarning (an error in this suite).


def test_unopenable_log_file_is_a_config_error(tmp_path: Path) -> None:
    blocker = tmp_path / "not_a_dir"
    blocker.write_text("x", encoding="utf-8")
    config = FakeConfig(
        {
            "/fawkes/logging/targets": ["file"],
            "/fawkes/logging/file/path": str(blocker / "fawkes.log"),
        }
    )
    with pytest.raises(ConfigError, match="file/path"):
        Logger.from_config(config)


def test_configure_adds_to_an_existing_logger() -> None:
    own = CacheLogTarget(5)
    with Logger(targets=[own]) as log:
        log.configure(
            FakeConfig({"/fawkes/logging/targets": ["network"], "/fawkes/logging/level": "error"})
        )
        assert target_types(log) == [CacheLogTarget, NetworkLogTarget]
        assert log.loglevel() is LogLevel.ERROR
        assert log.cache_target is own
