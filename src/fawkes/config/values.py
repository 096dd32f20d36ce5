"""Configuration value types: names, checks, type inference and the conversions of the getters.

A configuration value is one of five scalar types or a list of one of them:

========  =======================  ==========================================
type      Python value             range / rule
========  =======================  ==========================================
int       ``int``                  -2**63 .. 2**63-1
uint      ``int``                  0 .. 2**64-1
float     ``float``                any float (an int is converted)
bool      ``bool``                 True / False only (never 0 / 1)
string    ``str``                  any string
``T[]``   ``list`` of the above    all elements of type T
========  =======================  ==========================================

Inside the package a value is held as an immutable :class:`TypedValue` (lists as tuples);
what the API hands out is a fresh ``list`` each time, so callers cannot change stored values.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

from fawkes.errors import ConfigTypeMismatchError

__all__ = [
    "INT_MAX",
    "INT_MIN",
    "LIST_TYPES",
    "SCALAR_TYPES",
    "UINT_MAX",
    "VALUE_TYPES",
    "ConfigEntry",
    "ConfigValue",
    "Scalar",
    "TypedValue",
    "check_path",
    "check_prefix",
    "coerce",
    "infer_value",
    "make_value",
    "type_of_list",
]

Scalar = int | float | bool | str
"""One scalar configuration value (``bool`` is checked before ``int``)."""

ConfigValue = int | float | bool | str | list[int] | list[float] | list[bool] | list[str]
"""A configuration value as the API returns it."""

SCALAR_TYPES: tuple[str, ...] = ("int", "uint", "float", "bool", "string")
"""The names of the scalar value types."""

LIST_TYPES: tuple[str, ...] = tuple(f"{t}[]" for t in SCALAR_TYPES)
"""The names of the list value types (``"int[]"`` and so on)."""

VALUE_TYPES: tuple[str, ...] = SCALAR_TYPES + LIST_TYPES
"""Every value type name."""

INT_MIN = -(2**63)
"""Smallest ``int`` value."""
INT_MAX = 2**63 - 1
"""Largest ``int`` value (and largest ``uint`` that ``get_int`` accepts)."""
UINT_MAX = 2**64 - 1
"""Largest ``uint`` value."""


class TypedValue(NamedTuple):
    """A stored value with its type name; lists are tuples here."""

    type: str
    value: Scalar | tuple[Scalar, ...]

    def public(self) -> ConfigValue:
        """The value as the API hands it out (lists as a new ``list``)."""
        if isinstance(self.value, tuple):
            return list(self.value)  # type: ignore[return-value]
        return self.value


class ConfigEntry(NamedTuple):
    """One configuration value as :meth:`Configuration.search` reports it.

    Attributes:
        path: The configuration path, e.g. ``/fawkes/mainapp/desired_loop_time``.
        type: The type name: ``int``, ``uint``, ``float``, ``bool``, ``string`` or a list
            type such as ``int[]``.
        value: The value (a list for a list type).
        is_default: True if the value comes from the default layer (no host value is set).
    """

    path: str
    type: str
    value: ConfigValue
    is_default: bool


# --------------------------------------------------------------------------- paths


def check_path(path: object) -> str:
    """Return ``path`` if it is a valid configuration path.

    A path starts with ``/``, has at least one non-empty component, no empty components
    (``//``) and no trailing ``/``.

    Raises:
        ValueError: If the path is not valid; the message names it.
    """
    if not isinstance(path, str):
        raise ValueError(f"config path must be a string, not {type(path).__name__}: {path!r}")
    if not path.startswith("/"):
        raise ValueError(f"config path {path!r} does not start with '/'")
    if path == "/" or path.endswith("/") or "//" in path:
        raise ValueError(f"config path {path!r} has an empty component")
    return path


def check_prefix(prefix: object) -> str:
    """Return ``prefix`` if it can prefix paths: empty, or starting with ``/``.

    Raises:
        ValueError: If the prefix is not a string or does not start with ``/``.
    """
    if not isinstance(prefix, str):
        raise ValueError(f"config prefix must be a string, not {type(prefix).__name__}")
    if prefix and not prefix.startswith("/"):
        raise ValueError(f"config prefix {prefix!r} does not start with '/'")
    return prefix


# --------------------------------------------------------------------------- checking


def _mismatch(path: str, problem: str) -> ConfigTypeMismatchError:
    return ConfigTypeMismatchError(f"config value {path}: {problem}", path=path)


class _Unfit(Exception):
    """A value does not fit a type; the argument says why (without the path)."""


def _what(value: object) -> str:
    return f"{value!r} ({type(value).__name__})"


def _check_scalar(type_name: str, value: object) -> Scalar:
    """Check ``value`` for the scalar type ``type_name`` and return it in stored form.

    Raises:
        _Unfit: If it does not fit.
    """
    if type_name in ("int", "uint"):
        if not isinstance(value, int) or isinstance(value, bool):
            raise _Unfit(f"{_what(value)} is not a {type_name}")
        low, high = (INT_MIN, INT_MAX) if type_name == "int" else (0, UINT_MAX)
        if not low <= value <= high:
            raise _Unfit(f"{value} is out of range for {type_name}")
        return value
    if type_name == "float":
        if isinstance(value, float):
            return value
        if isinstance(value, int) and not isinstance(value, bool):
            try:
                return float(value)
            except OverflowError:
                raise _Unfit(f"{value} is out of range for float") from None
        raise _Unfit(f"{_what(value)} is not a float")
    if type_name == "bool":
        if not isinstance(value, bool):
            raise _Unfit(f"{_what(value)} is not a bool")
        return value
    if type_name == "string":
        if not isinstance(value, str):
            raise _Unfit(f"{_what(value)} is not a string")
        return value
    raise ValueError(f"unknown config value type {type_name!r}")


def make_value(path: str, type_name: str, value: object) -> TypedValue:
    """Check ``value`` against the type ``type_name`` and return it as a :class:`TypedValue`.

    Used by the typed setters (``set_int`` ...): an int is accepted for ``float``; ``bool``
    is never accepted for a number and a number never for ``bool``.

    Raises:
        ConfigTypeMismatchError: If the value does not fit the type (names path and value).
        ValueError: If ``type_name`` is not a value type.
    """
    if type_name not in VALUE_TYPES:
        raise ValueError(f"config value {path}: unknown value type {type_name!r}")
    if type_name.endswith("[]"):
        element = type_name[:-2]
        if isinstance(value, str | bytes) or not isinstance(value, Sequence):
            raise _mismatch(path, f"{_what(value)} is not a list ({type_name})")
        items: list[Scalar] = []
        for index, item in enumerate(value):
            try:
                items.append(_check_scalar(element, item))
            except _Unfit as exc:
                raise _mismatch(path, f"element {index}: {exc}") from None
        return TypedValue(type_name, tuple(items))
    try:
        return TypedValue(type_name, _check_scalar(type_name, value))
    except _Unfit as exc:
        raise _mismatch(path, str(exc)) from None


def _scalar_type(value: object) -> str | None:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int" if value < 0 else "uint"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "string"
    return None


def type_of_list(types: Sequence[str]) -> str | None:
    """The list type for elements of the scalar types ``types``, or None if they mix.

    ``int`` and ``uint`` elements give ``int[]`` if any is an ``int`` (negative), else
    ``uint[]``; integers together with floats give ``float[]``; an empty list is
    ``string[]``. object other mix (e.g. bool with int, string with float) gives None.
    """
    kinds = set(types)
    if not kinds:
        return "string[]"
    if len(kinds) == 1:
        return f"{next(iter(kinds))}[]"
    if kinds == {"int", "uint"}:
        return "int[]"
    if kinds <= {"int", "uint", "float"}:
        return "float[]"
    return None


def infer_value(path: str, value: object) -> TypedValue:
    """Return ``value`` with the type ``set_value`` gives it.

    ``bool`` → ``bool``; ``int`` → ``int`` if negative, else ``uint`` (like YAML integers);
    ``float`` → ``float``; ``str`` → ``string``; a list or tuple → the list type of its
    elements (see :func:`type_of_list`).

    Raises:
        ConfigTypeMismatchError: For a value of another Python type, a list with elements of
            mixed or unsupported types, or an integer outside the int/uint range.
    """
    scalar = _scalar_type(value)
    if scalar is not None:
        return make_value(path, scalar, value)
    if isinstance(value, list | tuple):
        types: list[str] = []
        for index, item in enumerate(value):
            item_type = _scalar_type(item)
            if item_type is None:
                raise _mismatch(path, f"element {index} {_what(item)} is not a scalar value")
            types.append(item_type)
        list_type = type_of_list(types)
        if list_type is None:
            names = ", ".join(sorted(set(types)))
            raise _mismatch(path, f"list {value!r} mixes element types ({names})")
        return make_value(path, list_type, value)
    raise _mismatch(path, f"{_what(value)} is not a config value type")


# --------------------------------------------------------------------------- getters


def _coerce_scalar(path: str, stored: str, value: Scalar, want: str, shown: str) -> Scalar:
    if want == stored:
        return value
    if want == "int" and stored == "uint":
        assert isinstance(value, int)
        if value <= INT_MAX:
            return value
        raise _mismatch(path, f"stored type {shown} with value {value} does not fit {want}")
    if want == "uint" and stored == "int":
        assert isinstance(value, int)
        if value >= 0:
            return value
        raise _mismatch(path, f"stored type {shown} with negative value {value}, asked for uint")
    if want == "float" and stored in ("int", "uint"):
        assert isinstance(value, int)
        return float(value)
    raise _mismatch(path, f"stored type {shown}, asked for {want}")


def coerce(path: str, stored: TypedValue, want: str) -> ConfigValue:
    """Return the stored value converted for a getter that asks for the type ``want``.

    Rules: ``int`` accepts a ``uint`` up to 2**63-1; ``uint`` accepts a non-negative ``int``;
    ``float`` accepts ``int`` and ``uint`` (converted); otherwise the types must be equal.
    A list getter (``want`` ``"T[]"``) applies the rule to every element, and accepts an
    empty list of any list type.

    Raises:
        ConfigTypeMismatchError: If the value cannot be given as ``want``; the message names
            the path, the stored type and the asked type.
    """
    if want.endswith("[]"):
        if not isinstance(stored.value, tuple):
            raise _mismatch(path, f"stored type {stored.type}, asked for {want}")
        element = want[:-2]
        stored_element = stored.type[:-2]
        out = [
            _coerce_scalar(path, stored_element, item, element, stored.type)
            for item in stored.value
        ]
        return out  # type: ignore[return-value]
    if isinstance(stored.value, tuple):
        raise _mismatch(path, f"stored type {stored.type}, asked for {want}")
    return _coerce_scalar(path, stored.type, stored.value, want, stored.type)
