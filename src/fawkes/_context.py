"""Which fawkes thread is running: the lowest-level piece of the thread model.

``fawkes.core.Thread`` marks the Python thread that runs a fawkes thread (attribute
``fawkes_thread_name`` on the ``threading.Thread`` object), and the thread manager marks the
caller while it runs a thread's ``init()``/``finalize()`` (:func:`acting_as`), so code below
``core`` — message construction, ``open_for_writing(owner=None)`` — can name the fawkes thread
without importing ``core``. The answer is cached per Python thread (one attribute lookup on
the hot path of message construction).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["acting_as", "current_fawkes_thread_name", "current_owner_name"]

_local = threading.local()


def current_fawkes_thread_name() -> str | None:
    """The name of the fawkes thread running in this Python thread, or None."""
    name: str | None = getattr(_local, "name", None)
    if name is None:
        name = getattr(threading.current_thread(), "fawkes_thread_name", None) or ""
        _local.name = name
    return name or None


def current_owner_name() -> str:
    """The fawkes thread's name if one runs here, else the Python thread's name."""
    return current_fawkes_thread_name() or threading.current_thread().name


@contextmanager
def acting_as(name: str) -> Iterator[None]:
    """Within the block, this Python thread counts as the fawkes thread ``name``."""
    previous: str | None = getattr(_local, "name", None)
    _local.name = name
    try:
        yield
    finally:
        if previous is None:
            del _local.name
        else:
            _local.name = previous
