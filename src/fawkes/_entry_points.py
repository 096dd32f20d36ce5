"""One scan of the installed distributions' entry points, shared by the process for a moment.

A scan reads every distribution's metadata (~10 ms with the ros2 extra's 140 distributions).
The plugin loader (group ``fawkes.plugins``) and the skiller (``fawkes.skills``) both ask at
start-up, and a plugin listing asks once per plugin: :func:`entry_points` answers every group
from one scan of all of them, reused for :data:`CACHE_S` seconds while ``sys.path`` is the
same, so something installed while the process runs is seen within that time.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterable
from importlib import metadata
from typing import Protocol

__all__ = ["CACHE_S", "entry_points"]

#: How long one scan is reused (seconds).
CACHE_S = 2.0


class _Scan(Protocol):
    """What ``importlib.metadata.entry_points()`` returns (its type differs by Python)."""

    def select(self, *, group: str) -> Iterable[metadata.EntryPoint]:
        """The entry points of ``group``."""
        ...


_lock = threading.Lock()
_cache: tuple[float, tuple[str, ...], _Scan] | None = None


def entry_points(group: str) -> tuple[metadata.EntryPoint, ...]:
    """The entry points of ``group``, from a scan at most :data:`CACHE_S` old of the same
    ``sys.path`` (a changed path scans again)."""
    global _cache
    now = time.monotonic()
    path = tuple(sys.path)
    with _lock:
        cached = _cache
    if cached is None or now - cached[0] >= CACHE_S or cached[1] != path:
        scan: _Scan = metadata.entry_points()
        cached = (now, path, scan)
        with _lock:
            _cache = cached
    return tuple(cached[2].select(group=group))
