"""``OpMode``: whether a thread loops on its own or waits for wake-ups."""

from __future__ import annotations

import enum

__all__ = ["OpMode"]


class OpMode(enum.Enum):
    """How a thread loops (C++ ``Thread::OpMode``)."""

    CONTINUOUS = "continuous"
    """Call ``loop()`` again right after it returned, until the thread is stopped."""

    WAIT_FOR_WAKEUP = "wait_for_wakeup"
    """Every ``loop()``, the first included, waits for a ``wakeup()``."""
