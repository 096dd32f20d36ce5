"""Configuration operations of the control endpoint and ``fawkes config`` (on any Configuration).

``fawkes config`` runs these through a running instance's control endpoint, or, with
``--config-db``, directly on a database. Values for ``set`` come as text, parsed with the
YAML rules of :func:`fawkes.config.parse_value` (``5`` is a uint, ``'5'`` a string), or as
JSON values. A value that is already there keeps its type: setting ``5`` where a string is
stored is refused naming both types, unless an explicit type is given.
"""

from __future__ import annotations

from typing import Any

from fawkes.config.configuration import Configuration
from fawkes.config.values import (
    VALUE_TYPES,
    ConfigEntry,
    check_path,
    check_prefix,
    infer_value,
    make_value,
)
from fawkes.config.yaml_loader import parse_value
from fawkes.errors import ConfigError, ConfigTypeMismatchError

__all__ = [
    "config_erase",
    "config_get",
    "config_list",
    "config_reset",
    "config_set",
    "entry_dict",
    "value_for",
]


def entry_dict(entry: ConfigEntry, cfg: Configuration | None = None) -> dict[str, object]:
    """A ``ConfigEntry`` as JSON-ready data.

    With ``cfg`` it also says whether the value differs from the default layer:
    ``"changed"`` (a host value that differs from its default, or has none) and
    ``"default"`` (the default value, also when a host value hides it; None if there is
    none) -- what ``fawkes config list --changed`` filters on and a config editor marks.
    """
    out: dict[str, object] = {
        "path": entry.path,
        "type": entry.type,
        "value": entry.value,
        "is_default": entry.is_default,
    }
    if cfg is not None:
        default = entry if entry.is_default else cfg.default_entry(entry.path)
        out["changed"] = not entry.is_default and cfg.is_changed(entry.path)
        out["default"] = None if default is None else default.value
    return out


def _path(path: object) -> str:
    try:
        return check_path(path)
    except ValueError as e:
        raise ConfigError(str(e), path=path if isinstance(path, str) else None) from None


def config_get(cfg: Configuration, path: str) -> dict[str, object]:
    """The entry at ``path``.

    Raises:
        ConfigError: For an invalid path.
        ConfigEntryNotFoundError: If nothing is stored there.
    """
    return entry_dict(cfg.get_entry(_path(path)), cfg)


def config_list(
    cfg: Configuration, prefix: str = "", changed: bool = False
) -> list[dict[str, object]]:
    """Every entry whose path starts with ``prefix``, sorted by path.

    Args:
        cfg: The configuration.
        prefix: ``""`` or a path prefix starting with ``/``.
        changed: Only the host values that differ from the defaults.

    Raises:
        ConfigError: For a prefix that is neither empty nor starts with ``/``.
    """
    try:
        check_prefix(prefix)
    except ValueError as e:
        raise ConfigError(str(e)) from None
    entries = cfg.changed(prefix) if changed else cfg.search(prefix)
    return [entry_dict(e, cfg) for e in entries]


def config_reset(cfg: Configuration, path: str | None = None) -> list[str]:
    """Erase the host value at ``path`` and every host value below it; None: all of them.

    Returns:
        The paths whose host values were erased, sorted (the defaults show again).

    Raises:
        ConfigError: For an invalid path.
    """
    if path is None:
        return cfg.reset("")
    path = _path(path)
    erased = [path] if cfg.erase(path) else []
    return sorted(erased + cfg.reset(path + "/"))


def _article(type_name: str) -> str:
    return "an" if type_name.startswith("int") else "a"


def value_for(
    cfg: Configuration,
    path: str,
    *,
    text: str | None = None,
    value: object = None,
    value_type: str | None = None,
) -> tuple[Any, str]:
    """The value and type ``config_set`` stores (checked, nothing stored).

    Args:
        cfg: The configuration (for the type of a value already at ``path``).
        path: The path.
        text: The value as text (YAML rules), or None to use ``value``.
        value: The value as a JSON value (when ``text`` is None).
        value_type: An explicit type (``int``, ``string[]``, ...); with ``string`` the text
            is taken verbatim.

    Raises:
        ConfigError: For an invalid path, text that does not parse or an unknown type.
        ConfigTypeMismatchError: If the value does not fit the explicit type, or the type of
            the value already at ``path``; the message names the path and both types.
    """
    path = _path(path)
    if value_type is not None and value_type not in VALUE_TYPES:
        raise ConfigError(
            f"unknown config value type {value_type!r} (one of {', '.join(VALUE_TYPES)})",
            path=path,
        )
    if text is not None:
        parsed: object = text if value_type == "string" else parse_value(text)
        shown = repr(text)
    else:
        parsed = value
        shown = repr(value)
    if value_type is not None:
        return make_value(path, value_type, parsed).public(), value_type
    inferred = infer_value(path, parsed)
    try:
        stored = cfg.get_type(path)
    except KeyError:
        return inferred.public(), inferred.type
    try:
        return make_value(path, stored, parsed).public(), stored
    except ConfigTypeMismatchError as e:
        if inferred.type == stored:
            raise
        hint = "quote it to set a string, or " if stored == "string" else ""
        raise ConfigTypeMismatchError(
            f"config value {path} has type {stored}, but {shown} is {_article(inferred.type)} "
            f"{inferred.type} ({hint}give --type {inferred.type} to change the type)",
            path=path,
        ) from e


def config_set(
    cfg: Configuration,
    path: str,
    *,
    text: str | None = None,
    value: object = None,
    value_type: str | None = None,
) -> dict[str, object]:
    """Store a host value (see :func:`value_for`); returns the new entry.

    Raises:
        ConfigError: As :func:`value_for`.
        ConfigTypeMismatchError: As :func:`value_for`.
    """
    checked, type_name = value_for(cfg, path, text=text, value=value, value_type=value_type)
    cfg.set_value(path, checked, type_name)
    return entry_dict(cfg.get_entry(path), cfg)


def config_erase(cfg: Configuration, path: str) -> dict[str, object]:
    """Remove the host value at ``path``.

    Returns:
        ``{"path": path, "erased": <whether a host value was removed>, "entry": <the entry
        now at path (the default) or None>}``.

    Raises:
        ConfigError: For an invalid path.
    """
    path = _path(path)
    erased = cfg.erase(path)
    try:
        entry: dict[str, object] | None = entry_dict(cfg.get_entry(path), cfg)
    except KeyError:
        entry = None
    return {"path": path, "erased": erased, "entry": entry}
