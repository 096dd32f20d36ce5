"""``ConfigReader``: the read side of the configuration, as a Protocol.

Most rooms only read settings: the logger its targets, the main loop its periods, the plugin
manager its meta plugins, the network hub its endpoints, aspects their options. They take a
``ConfigReader`` instead of a :class:`~fawkes.config.Configuration`, so a test can hand them
any object with these methods (a ``Configuration`` is one; no registration is needed), and
nothing needs a duck-typed ``hasattr(config, "search")`` check.

The methods have the semantics of :class:`~fawkes.config.Configuration`: a getter without a
default raises :class:`~fawkes.errors.ConfigEntryNotFoundError` for a missing path, one with a
default returns it; a value of the wrong type raises
:class:`~fawkes.errors.ConfigTypeMismatchError`.
"""

from __future__ import annotations

from typing import Protocol, TypeVar, overload

from fawkes.config.values import ConfigEntry, ConfigValue

__all__ = ["ConfigReader"]

_D = TypeVar("_D")


class ConfigReader(Protocol):
    """Reads configuration values by path (``/fawkes/mainapp/desired_loop_time``)."""

    def exists(self, path: str) -> bool:
        """True if a value (default or host) is at ``path``."""
        ...

    def origin(self, path: str) -> str:
        """Where the value at ``path`` comes from (``file:line`` or the database)."""
        ...

    def get_type(self, path: str) -> str:
        """The type name of the value at ``path`` (``int``, ``string[]``, ...)."""
        ...

    def get_entry(self, path: str) -> ConfigEntry:
        """The entry at ``path`` (value, type, whether it is a default)."""
        ...

    def search(self, prefix: str = "") -> list[ConfigEntry]:
        """Every entry at or below ``prefix``, sorted by path."""
        ...

    @overload
    def get_value(self, path: str) -> ConfigValue: ...
    @overload
    def get_value(self, path: str, default: _D) -> ConfigValue | _D: ...
    def get_value(self, path: str, default: object = ...) -> object:
        """The value at ``path`` whatever its type (``default`` if there is none)."""
        ...

    @overload
    def get_int(self, path: str) -> int: ...
    @overload
    def get_int(self, path: str, default: _D) -> int | _D: ...
    def get_int(self, path: str, default: object = ...) -> object:
        """The ``int`` value at ``path`` (``default`` if there is none)."""
        ...

    @overload
    def get_uint(self, path: str) -> int: ...
    @overload
    def get_uint(self, path: str, default: _D) -> int | _D: ...
    def get_uint(self, path: str, default: object = ...) -> object:
        """The ``uint`` value at ``path`` (``default`` if there is none)."""
        ...

    @overload
    def get_float(self, path: str) -> float: ...
    @overload
    def get_float(self, path: str, default: _D) -> float | _D: ...
    def get_float(self, path: str, default: object = ...) -> object:
        """The ``float`` value at ``path`` (``default`` if there is none)."""
        ...

    @overload
    def get_bool(self, path: str) -> bool: ...
    @overload
    def get_bool(self, path: str, default: _D) -> bool | _D: ...
    def get_bool(self, path: str, default: object = ...) -> object:
        """The ``bool`` value at ``path`` (``default`` if there is none)."""
        ...

    @overload
    def get_string(self, path: str) -> str: ...
    @overload
    def get_string(self, path: str, default: _D) -> str | _D: ...
    def get_string(self, path: str, default: object = ...) -> object:
        """The ``string`` value at ``path`` (``default`` if there is none)."""
        ...

    @overload
    def get_ints(self, path: str) -> list[int]: ...
    @overload
    def get_ints(self, path: str, default: _D) -> list[int] | _D: ...
    def get_ints(self, path: str, default: object = ...) -> object:
        """The ``int[]`` value at ``path`` (``default`` if there is none)."""
        ...

    @overload
    def get_uints(self, path: str) -> list[int]: ...
    @overload
    def get_uints(self, path: str, default: _D) -> list[int] | _D: ...
    def get_uints(self, path: str, default: object = ...) -> object:
        """The ``uint[]`` value at ``path`` (``default`` if there is none)."""
        ...

    @overload
    def get_floats(self, path: str) -> list[float]: ...
    @overload
    def get_floats(self, path: str, default: _D) -> list[float] | _D: ...
    def get_floats(self, path: str, default: object = ...) -> object:
        """The ``float[]`` value at ``path`` (``default`` if there is none)."""
        ...

    @overload
    def get_bools(self, path: str) -> list[bool]: ...
    @overload
    def get_bools(self, path: str, default: _D) -> list[bool] | _D: ...
    def get_bools(self, path: str, default: object = ...) -> object:
        """The ``bool[]`` value at ``path`` (``default`` if there is none)."""
        ...

    @overload
    def get_strings(self, path: str) -> list[str]: ...
    @overload
    def get_strings(self, path: str, default: _D) -> list[str] | _D: ...
    def get_strings(self, path: str, default: object = ...) -> object:
        """The ``string[]`` value at ``path`` (``default`` if there is none)."""
        ...
