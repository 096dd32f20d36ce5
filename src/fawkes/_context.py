"""Which fawkes thread is running: the lowest-level piece of the thread model.

``fawkes.core.Thread`` marks the Python thread that runs a fawkes thread (and the thread
manager marks the caller while it runs a thread's ``init()``/``finalize()``), so code below
``core`` — message construction, ``open_for_writing(owner=None)`` — can name the fawkes thread
without importing ``core``.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["acting_as", "current_fawkes_thread_name", "current_owner_name"]

_local = threading.local()


def current_fawkes_thread_name() -> str | None:
    """The name of the fawkes thread running in this Python thread, or None."""
    stack: list[str] | None = getattr(_local, "stack", None)
    if stack:
        return stack[-1]
    name: str | None = getattr(threading.current_thread(), "fawkes_thread_name", None)
    return name


def current_owner_name() -> str:
    """The fawkes thread's name if one runs here, else the Python thread's name."""
    return current_fawkes_thread_name() or threading.current_thread().name


@contextmanager
def acting_as(name: str) -> Iterator[None]:
    """Within the block, this Python thread counts as the fawkes thread ``name``."""
    stack: list[str] | None = getattr(_local, "stack", None)
    if stack is None:
        stack = []
        _local.stack = stack
    stack.append(name)
    try:
        yield
    finally:
        stack.pop()
