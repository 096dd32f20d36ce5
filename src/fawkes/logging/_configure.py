"""Reading the ``/fawkes/logging/...`` configuration into a level and a list of targets."""

from __future__ import annotations

import logging as _stdlog
from typing import TYPE_CHECKING

from fawkes.errors import ConfigError, ConfigTypeMismatchError
from fawkes.logging.level import LogLevel
from fawkes.logging.targets import (
    DEFAULT_BACKUP_COUNT,
    DEFAULT_CACHE_SIZE,
    DEFAULT_MAX_BYTES,
    CacheLogTarget,
    ConsoleLogTarget,
    FileLogTarget,
    NetworkLogTarget,
)

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = [
    "DEFAULT_FILE_PATH",
    "DEFAULT_LEVEL",
    "DEFAULT_TARGETS",
    "PREFIX",
    "TARGET_NAMES",
    "read_logging_config",
]

PREFIX = "/fawkes/logging"
TARGET_NAMES = ("console", "file", "cache", "network")
DEFAULT_TARGETS = ("console", "cache")
DEFAULT_LEVEL = "info"
DEFAULT_FILE_PATH = "~/.local/state/fawkes/fawkes.log"


def _get(config: ConfigReader | None, path: str, default: object) -> object:
    if config is None:
        return default
    return config.get_value(path, default)


def _level(config: ConfigReader | None, path: str, default: object) -> LogLevel | None:
    value = _get(config, path, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise ConfigTypeMismatchError(f"{path} must be a log level name, got {value!r}", path=path)
    try:
        return LogLevel.parse(value)
    except ValueError as exc:
        raise ConfigError(f"{path}: {exc}", path=path) from None


def _count(config: ConfigReader | None, path: str, default: int, minimum: int) -> int:
    value = _get(config, path, default)
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigTypeMismatchError(f"{path} must be an integer, got {value!r}", path=path)
    if value < minimum:
        raise ConfigError(f"{path} must be >= {minimum}, got {value!r}", path=path)
    return value


def _target_names(config: ConfigReader | None) -> list[str]:
    path = f"{PREFIX}/targets"
    value = _get(config, path, list(DEFAULT_TARGETS))
    if isinstance(value, str):
        value = [part for part in value.split(",") if part.strip()]
    if not isinstance(value, (list, tuple)):
        raise ConfigTypeMismatchError(
            f"{path} must be a list of target names, got {value!r}", path=path
        )
    names: list[str] = []
    for entry in value:
        if not isinstance(entry, str):
            raise ConfigTypeMismatchError(
                f"{path} must be a list of target names, got the entry {entry!r}", path=path
            )
        name = entry.strip().lower()
        if name not in TARGET_NAMES:
            raise ConfigError(
                f"{path}: unknown log target {entry!r} (known: {', '.join(TARGET_NAMES)})",
                path=path,
            )
        if name not in names:
            names.append(name)
    return names


def _make_target(config: ConfigReader | None, name: str) -> _stdlog.Handler:
    if name == "console":
        return ConsoleLogTarget()
    if name == "cache":
        return CacheLogTarget(_count(config, f"{PREFIX}/cache/size", DEFAULT_CACHE_SIZE, 1))
    if name == "network":
        return NetworkLogTarget()
    path_key = f"{PREFIX}/file/path"
    path = _get(config, path_key, DEFAULT_FILE_PATH)
    if not isinstance(path, str) or not path.strip():
        raise ConfigTypeMismatchError(
            f"{path_key} must be a file path, got {path!r}", path=path_key
        )
    max_bytes = _count(config, f"{PREFIX}/file/max_bytes", DEFAULT_MAX_BYTES, 0)
    backup_count = _count(config, f"{PREFIX}/file/backup_count", DEFAULT_BACKUP_COUNT, 0)
    try:
        return FileLogTarget(path, max_bytes=max_bytes, backup_count=backup_count)
    except OSError as exc:
        raise ConfigError(
            f"{path_key}: cannot open log file {path!r}: {exc}", path=path_key
        ) from exc


def read_logging_config(config: ConfigReader | None) -> tuple[LogLevel, list[_stdlog.Handler]]:
    """The level and the new targets that ``config`` asks for.

    Keys (all optional): ``/fawkes/logging/level`` (default info), ``/fawkes/logging/targets``
    (list or comma-separated string of console, file, cache, network; default console and
    cache), ``/fawkes/logging/file/path``, ``.../file/max_bytes``, ``.../file/backup_count``,
    ``.../cache/size``, and ``/fawkes/logging/<target>/level`` (an extra per-target threshold).

    Raises:
        ConfigError: If a value is unusable; no target is left open then.
    """
    level = _level(config, f"{PREFIX}/level", DEFAULT_LEVEL)
    assert level is not None
    targets: list[_stdlog.Handler] = []
    try:
        for name in _target_names(config):
            target = _make_target(config, name)
            targets.append(target)
            target_level = _level(config, f"{PREFIX}/{name}/level", None)
            if target_level is not None:
                target.setLevel(int(target_level))
    except BaseException:
        for target in targets:
            target.close()
        raise
    return level, targets
