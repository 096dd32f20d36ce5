"""``Configuration``: the configuration database (defaults from YAML, host values in SQLite)."""

from __future__ import annotations

import enum
import logging
import os
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import TypeVar, overload

from fawkes.config._sqlite_store import HostStore
from fawkes.config.change_handler import ChangeHandler
from fawkes.config.values import (
    ConfigEntry,
    ConfigValue,
    TypedValue,
    check_path,
    check_prefix,
    coerce,
    infer_value,
    make_value,
)
from fawkes.config.yaml_loader import load_defaults
from fawkes.errors import ConfigEntryNotFoundError

__all__ = ["Configuration"]

_logger = logging.getLogger("fawkes.config")

_D = TypeVar("_D")


class _Missing(enum.Enum):
    MISSING = enum.auto()


_MISSING = _Missing.MISSING


class Configuration:
    """The configuration database of one application (Fawkes' ``Configuration``).

    Two layers: **defaults**, read from the YAML files of ``defaults_dir`` (see
    :mod:`fawkes.config.yaml_loader`) and changed by ``set_default_*`` for this process only,
    and **host values** in the SQLite database ``db_path`` (in memory if None), which override
    the defaults. Every ``set_*`` and ``erase`` is committed at once; several processes can use
    one database file, and every read sees the others' committed writes (change handlers hear
    only about changes made through this object).

    Getters take an optional ``default`` returned when no value is at the path (a value of
    the wrong type still raises). Conversions: ``get_int`` accepts a ``uint`` up to 2**63-1,
    ``get_uint`` a non-negative ``int``, ``get_float`` any integer. Lists come back as new
    lists. All methods are thread-safe (one lock around the database connection).

    Args:
        defaults_dir: A config directory (``config.yaml`` + ``conf.d/*.yaml``) or one YAML
            file; None for an empty default layer.
        db_path: The SQLite file for host values (created with its parent directories);
            None or ``":memory:"`` keeps them in memory.

    Raises:
        ConfigError: If a YAML file is missing, malformed or holds an unsupported value, or
            the database cannot be opened (e.g. a corrupt file); the message names the file.
    """

    def __init__(
        self,
        defaults_dir: str | os.PathLike[str] | None = None,
        db_path: str | os.PathLike[str] | None = None,
    ) -> None:
        self._lock = threading.RLock()
        self._defaults_dir = None if defaults_dir is None else Path(defaults_dir)
        self._sources: dict[str, str] = {}
        self._defaults: dict[str, TypedValue] = (
            {} if defaults_dir is None else load_defaults(defaults_dir, self._sources)
        )
        self._store = HostStore(db_path)
        self._handlers: list[ChangeHandler] = []

    # ---------------------------------------------------------------- lifetime

    @property
    def defaults_dir(self) -> Path | None:
        """The directory (or file) the defaults were read from, or None."""
        return self._defaults_dir

    @property
    def db_path(self) -> Path | None:
        """The host database file, or None if host values are kept in memory."""
        return self._store.path

    def close(self) -> None:
        """Close the database; later reads and writes raise :class:`ConfigError`."""
        with self._lock:
            self._store.close()

    def __enter__(self) -> Configuration:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Configuration(defaults_dir={self._defaults_dir!r}, db={self._store.name!r})"

    # ---------------------------------------------------------------- lookup

    def _lookup(self, path: str) -> tuple[TypedValue, bool] | None:
        check_path(path)
        with self._lock:
            host = self._store.get(path)
            if host is not None:
                return host, False
            default = self._defaults.get(path)
        return None if default is None else (default, True)

    def _get(self, path: str, want: str | None, default: object) -> object:
        found = self._lookup(path)
        if found is None:
            if default is _MISSING:
                raise ConfigEntryNotFoundError(f"config entry {path} not found", path=path)
            return default
        value = found[0]
        return value.public() if want is None else coerce(path, value, want)

    def exists(self, path: str) -> bool:
        """True if a host or default value is at ``path``."""
        return self._lookup(path) is not None

    def is_default(self, path: str) -> bool:
        """True if the value at ``path`` comes from the default layer (no host value).

        Raises:
            ConfigEntryNotFoundError: If no value is at the path.
        """
        return self.get_entry(path).is_default

    def default_entry(self, path: str) -> ConfigEntry | None:
        """The default-layer value at ``path``, also when a host value hides it; else None.

        With :meth:`is_changed` this is what a config editor shows next to a host value
        ("changed from 33333").
        """
        check_path(path)
        with self._lock:
            value = self._defaults.get(path)
        return None if value is None else ConfigEntry(path, value.type, value.public(), True)

    def is_changed(self, path: str) -> bool:
        """True if a host value is at ``path`` and differs from the default (or has none).

        A host value equal to its default (same type and value) is not a change: it is
        what ``fawkes config list --changed`` leaves out and ``reset`` would not alter.
        """
        check_path(path)
        with self._lock:
            host = self._store.get(path)
            default = self._defaults.get(path)
        return host is not None and not _same(host, default)

    def changed(self, prefix: str = "") -> list[ConfigEntry]:
        """The host values below ``prefix`` that differ from the defaults, sorted by path.

        Raises:
            ValueError: If ``prefix`` is neither empty nor starts with ``/``.
        """
        check_prefix(prefix)
        with self._lock:
            host = self._store.items(prefix)
            defaults = dict(self._defaults)
        entries = [
            ConfigEntry(p, v.type, v.public(), False)
            for p, v in host
            if not _same(v, defaults.get(p))
        ]
        entries.sort(key=lambda entry: entry.path)
        return entries

    def reset(self, prefix: str = "") -> list[str]:
        """Erase every host value whose path starts with ``prefix`` (``""``: all of them).

        Each is erased as :meth:`erase` does (handlers hear about each one); the defaults
        show again.

        Returns:
            The paths erased, sorted.

        Raises:
            ValueError: If ``prefix`` is neither empty nor starts with ``/``.
        """
        check_prefix(prefix)
        with self._lock:
            paths = sorted(p for p, _ in self._store.items(prefix))
        return [p for p in paths if self.erase(p)]

    def origin(self, path: str) -> str:
        """Where the value at ``path`` was written, for error messages about it.

        ``"conf.d/robot.yaml:12"`` for a default read from YAML, ``"host database FILE"``
        for a host value, ``"a default set in this process"`` for ``set_default_*`` (e.g.
        ``fawkes run --set``), ``"no value"`` if nothing is at the path.
        """
        found = self._lookup(path)
        if found is None:
            return "no value"
        if not found[1]:
            return f"host database {self._store.name}"
        with self._lock:
            return self._sources.get(path, "a default set in this process")

    def get_type(self, path: str) -> str:
        """The type name of the value at ``path`` (``"uint"``, ``"string[]"``, ...).

        Raises:
            ConfigEntryNotFoundError: If no value is at the path.
        """
        return self.get_entry(path).type

    def get_entry(self, path: str) -> ConfigEntry:
        """The value at ``path`` with its type and layer.

        Raises:
            ConfigEntryNotFoundError: If no value is at the path.
        """
        found = self._lookup(path)
        if found is None:
            raise ConfigEntryNotFoundError(f"config entry {path} not found", path=path)
        value, is_default = found
        return ConfigEntry(path, value.type, value.public(), is_default)

    def search(self, prefix: str = "") -> list[ConfigEntry]:
        """Every value whose path starts with ``prefix`` (``""``: all), sorted by path.

        A host value hides the default at the same path.

        Raises:
            ValueError: If ``prefix`` is neither empty nor starts with ``/``.
        """
        check_prefix(prefix)
        with self._lock:
            host = dict(self._store.items(prefix))
            defaults = {p: v for p, v in self._defaults.items() if p.startswith(prefix)}
        entries = [ConfigEntry(p, v.type, v.public(), False) for p, v in host.items()]
        entries += [
            ConfigEntry(p, v.type, v.public(), True) for p, v in defaults.items() if p not in host
        ]
        entries.sort(key=lambda entry: entry.path)
        return entries

    # ---------------------------------------------------------------- getters

    @overload
    def get_int(self, path: str) -> int: ...
    @overload
    def get_int(self, path: str, default: _D) -> int | _D: ...
    def get_int(self, path: str, default: object = _MISSING) -> object:
        """The value at ``path`` as an int (an ``int``, or a ``uint`` up to 2**63-1)."""
        return self._get(path, "int", default)

    @overload
    def get_uint(self, path: str) -> int: ...
    @overload
    def get_uint(self, path: str, default: _D) -> int | _D: ...
    def get_uint(self, path: str, default: object = _MISSING) -> object:
        """The value at ``path`` as a uint (a ``uint``, or a non-negative ``int``)."""
        return self._get(path, "uint", default)

    @overload
    def get_float(self, path: str) -> float: ...
    @overload
    def get_float(self, path: str, default: _D) -> float | _D: ...
    def get_float(self, path: str, default: object = _MISSING) -> object:
        """The value at ``path`` as a float (a ``float``, or any integer converted)."""
        return self._get(path, "float", default)

    @overload
    def get_bool(self, path: str) -> bool: ...
    @overload
    def get_bool(self, path: str, default: _D) -> bool | _D: ...
    def get_bool(self, path: str, default: object = _MISSING) -> object:
        """The ``bool`` value at ``path``."""
        return self._get(path, "bool", default)

    @overload
    def get_string(self, path: str) -> str: ...
    @overload
    def get_string(self, path: str, default: _D) -> str | _D: ...
    def get_string(self, path: str, default: object = _MISSING) -> object:
        """The ``string`` value at ``path``."""
        return self._get(path, "string", default)

    @overload
    def get_value(self, path: str) -> ConfigValue: ...
    @overload
    def get_value(self, path: str, default: _D) -> ConfigValue | _D: ...
    def get_value(self, path: str, default: object = _MISSING) -> object:
        """The value at ``path`` whatever its type (lists as a new list)."""
        return self._get(path, None, default)

    @overload
    def get_ints(self, path: str) -> list[int]: ...
    @overload
    def get_ints(self, path: str, default: _D) -> list[int] | _D: ...
    def get_ints(self, path: str, default: object = _MISSING) -> object:
        """The list at ``path`` as ints (``int[]``, or ``uint[]`` whose elements fit)."""
        return self._get(path, "int[]", default)

    @overload
    def get_uints(self, path: str) -> list[int]: ...
    @overload
    def get_uints(self, path: str, default: _D) -> list[int] | _D: ...
    def get_uints(self, path: str, default: object = _MISSING) -> object:
        """The list at ``path`` as uints (``uint[]``, or ``int[]`` without negatives)."""
        return self._get(path, "uint[]", default)

    @overload
    def get_floats(self, path: str) -> list[float]: ...
    @overload
    def get_floats(self, path: str, default: _D) -> list[float] | _D: ...
    def get_floats(self, path: str, default: object = _MISSING) -> object:
        """The list at ``path`` as floats (``float[]``, ``int[]`` or ``uint[]``)."""
        return self._get(path, "float[]", default)

    @overload
    def get_bools(self, path: str) -> list[bool]: ...
    @overload
    def get_bools(self, path: str, default: _D) -> list[bool] | _D: ...
    def get_bools(self, path: str, default: object = _MISSING) -> object:
        """The ``bool[]`` list at ``path``."""
        return self._get(path, "bool[]", default)

    @overload
    def get_strings(self, path: str) -> list[str]: ...
    @overload
    def get_strings(self, path: str, default: _D) -> list[str] | _D: ...
    def get_strings(self, path: str, default: object = _MISSING) -> object:
        """The ``string[]`` list at ``path``."""
        return self._get(path, "string[]", default)

    # ---------------------------------------------------------------- host values

    def _set(self, path: str, make: Callable[[str], TypedValue]) -> None:
        check_path(path)
        value = make(path)
        with self._lock:
            self._store.put(path, value)
        self._notify_changed(path, value)

    def set_int(self, path: str, value: int) -> None:
        """Store the host value ``int`` at ``path`` (committed at once)."""
        self._set(path, lambda p: make_value(p, "int", value))

    def set_uint(self, path: str, value: int) -> None:
        """Store the host value ``uint`` at ``path``; a negative value is a type mismatch."""
        self._set(path, lambda p: make_value(p, "uint", value))

    def set_float(self, path: str, value: float) -> None:
        """Store the host value ``float`` at ``path`` (an int is converted)."""
        self._set(path, lambda p: make_value(p, "float", value))

    def set_bool(self, path: str, value: bool) -> None:
        """Store the host value ``bool`` at ``path`` (only True or False)."""
        self._set(path, lambda p: make_value(p, "bool", value))

    def set_string(self, path: str, value: str) -> None:
        """Store the host value ``string`` at ``path``."""
        self._set(path, lambda p: make_value(p, "string", value))

    def set_ints(self, path: str, values: Sequence[int]) -> None:
        """Store the host list ``int[]`` at ``path``."""
        self._set(path, lambda p: make_value(p, "int[]", values))

    def set_uints(self, path: str, values: Sequence[int]) -> None:
        """Store the host list ``uint[]`` at ``path``."""
        self._set(path, lambda p: make_value(p, "uint[]", values))

    def set_floats(self, path: str, values: Sequence[float]) -> None:
        """Store the host list ``float[]`` at ``path``."""
        self._set(path, lambda p: make_value(p, "float[]", values))

    def set_bools(self, path: str, values: Sequence[bool]) -> None:
        """Store the host list ``bool[]`` at ``path``."""
        self._set(path, lambda p: make_value(p, "bool[]", values))

    def set_strings(self, path: str, values: Sequence[str]) -> None:
        """Store the host list ``string[]`` at ``path``."""
        self._set(path, lambda p: make_value(p, "string[]", values))

    def set_value(self, path: str, value: object, value_type: str | None = None) -> None:
        """Store a host value at ``path``, typed by ``value_type`` or by the Python value.

        Without ``value_type``: ``bool`` → bool, ``int`` → ``int`` if negative else ``uint``
        (as for YAML integers), ``float`` → float, ``str`` → string, a list or tuple → the
        list type of its elements (ints with floats → ``float[]``; empty → ``string[]``).

        Raises:
            ConfigTypeMismatchError: If the value is of another type, a list mixes types, or
                it does not fit ``value_type``.
            ValueError: If ``value_type`` is not a value type name.
        """
        self._set(path, lambda p: _typed(p, value, value_type))

    def erase(self, path: str) -> bool:
        """Remove the host value at ``path``; a default there shows again.

        Handlers hear ``config_value_changed`` with the default, or ``config_value_erased``
        if no default is left.

        Returns:
            True if a host value was removed, False if there was none (nothing happens).
        """
        check_path(path)
        with self._lock:
            removed = self._store.delete(path)
            default = self._defaults.get(path)
        if removed:
            if default is not None:
                self._notify_changed(path, default)
            else:
                self._notify_erased(path)
        return removed

    # ---------------------------------------------------------------- defaults

    def _set_default(
        self, path: str, make: Callable[[str], TypedValue], origin: str | None = None
    ) -> None:
        check_path(path)
        value = make(path)
        with self._lock:
            self._defaults[path] = value
            if origin is None:
                self._sources.pop(path, None)
            else:
                self._sources[path] = origin
            hidden = self._store.get(path) is not None
        if not hidden:
            self._notify_changed(path, value)

    def set_default_int(self, path: str, value: int) -> None:
        """Set the default ``int`` at ``path`` (this process only, YAML is not rewritten)."""
        self._set_default(path, lambda p: make_value(p, "int", value))

    def set_default_uint(self, path: str, value: int) -> None:
        """Set the default ``uint`` at ``path`` (this process only)."""
        self._set_default(path, lambda p: make_value(p, "uint", value))

    def set_default_float(self, path: str, value: float) -> None:
        """Set the default ``float`` at ``path`` (this process only)."""
        self._set_default(path, lambda p: make_value(p, "float", value))

    def set_default_bool(self, path: str, value: bool) -> None:
        """Set the default ``bool`` at ``path`` (this process only)."""
        self._set_default(path, lambda p: make_value(p, "bool", value))

    def set_default_string(self, path: str, value: str) -> None:
        """Set the default ``string`` at ``path`` (this process only)."""
        self._set_default(path, lambda p: make_value(p, "string", value))

    def set_default_ints(self, path: str, values: Sequence[int]) -> None:
        """Set the default ``int[]`` at ``path`` (this process only)."""
        self._set_default(path, lambda p: make_value(p, "int[]", values))

    def set_default_uints(self, path: str, values: Sequence[int]) -> None:
        """Set the default ``uint[]`` at ``path`` (this process only)."""
        self._set_default(path, lambda p: make_value(p, "uint[]", values))

    def set_default_floats(self, path: str, values: Sequence[float]) -> None:
        """Set the default ``float[]`` at ``path`` (this process only)."""
        self._set_default(path, lambda p: make_value(p, "float[]", values))

    def set_default_bools(self, path: str, values: Sequence[bool]) -> None:
        """Set the default ``bool[]`` at ``path`` (this process only)."""
        self._set_default(path, lambda p: make_value(p, "bool[]", values))

    def set_default_strings(self, path: str, values: Sequence[str]) -> None:
        """Set the default ``string[]`` at ``path`` (this process only)."""
        self._set_default(path, lambda p: make_value(p, "string[]", values))

    def set_default_value(
        self,
        path: str,
        value: object,
        value_type: str | None = None,
        *,
        origin: str | None = None,
    ) -> None:
        """Set a default at ``path``, typed as :meth:`set_value` does (this process only).

        ``origin`` says where the value was written (``"--set /x=1"``, ``"robot.yaml:4"``)
        for :meth:`origin` and so for error messages about it.
        """
        self._set_default(path, lambda p: _typed(p, value, value_type), origin)

    def erase_default(self, path: str) -> bool:
        """Remove the default at ``path`` (this process only).

        Handlers hear ``config_value_erased`` unless a host value is still there.

        Returns:
            True if a default was removed, False if there was none.
        """
        check_path(path)
        with self._lock:
            removed = self._defaults.pop(path, None) is not None
            self._sources.pop(path, None)
            hidden = removed and self._store.get(path) is not None
        if removed and not hidden:
            self._notify_erased(path)
        return removed

    # ---------------------------------------------------------------- change handlers

    def add_change_handler(self, handler: ChangeHandler) -> None:
        """Call ``handler`` for changes of paths starting with ``handler.prefix``.

        Adding a handler twice registers it once. Callbacks run after the change was
        committed, in the changing thread, without the lock held; an exception in a
        callback is logged (logger ``fawkes.config``) and does not undo the change.

        Raises:
            ValueError: If ``handler.prefix`` is neither empty nor starts with ``/``.
        """
        check_prefix(handler.prefix)
        with self._lock:
            if not any(h is handler for h in self._handlers):
                self._handlers.append(handler)

    def remove_change_handler(self, handler: ChangeHandler) -> None:
        """Stop calling ``handler``; a handler not registered is ignored."""
        with self._lock:
            self._handlers = [h for h in self._handlers if h is not handler]

    def _matching(self, path: str) -> list[ChangeHandler]:
        with self._lock:
            return [h for h in self._handlers if path.startswith(h.prefix)]

    def _notify_changed(self, path: str, value: TypedValue) -> None:
        for handler in self._matching(path):
            try:
                handler.config_value_changed(path, value.public())
            except Exception:
                _logger.exception("config change handler %r failed for %s", handler, path)

    def _notify_erased(self, path: str) -> None:
        for handler in self._matching(path):
            try:
                handler.config_value_erased(path)
            except Exception:
                _logger.exception("config change handler %r failed for %s", handler, path)


def _same(host: TypedValue, default: TypedValue | None) -> bool:
    """True if a host value equals the default (type and value; NaN equals NaN)."""
    return default is not None and repr(host) == repr(default)


def _typed(path: str, value: object, value_type: str | None) -> TypedValue:
    return infer_value(path, value) if value_type is None else make_value(path, value_type, value)
