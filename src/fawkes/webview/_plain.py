"""Turning fawkes values into JSON-ready data (dataclasses, ``Time``, enums, bytes, floats)."""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping
from typing import Any

from fawkes.clock.time import Time

__all__ = ["plain"]


def plain(value: Any) -> Any:
    """``value`` as data ``json.dumps`` accepts with ``allow_nan=False``.

    Dataclasses become dicts, tuples and lists lists, ``Time`` a float of seconds, enums
    their names, bytes upper-case hex, non-finite floats ``None``; other objects their
    ``str()``.
    """
    if value is None or isinstance(value, (bool, int, str)):
        if isinstance(value, enum.Enum):
            return value.name
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, enum.Enum):
        return value.name
    if isinstance(value, Time):
        return value.to_float()
    if isinstance(value, (bytes, bytearray, memoryview)):
        return bytes(value).hex().upper()
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, tuple) and hasattr(value, "_asdict"):  # a NamedTuple (InterfaceInfo)
        return {str(k): plain(v) for k, v in value._asdict().items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [plain(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    return str(value)
