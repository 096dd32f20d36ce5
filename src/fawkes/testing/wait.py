"""``wait_until``: poll a condition with a deadline (for tests of threaded code)."""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["wait_until"]


def wait_until(predicate: Callable[[], object], timeout: float = 5.0, poll: float = 0.001) -> bool:
    """Call ``predicate`` until it returns something true or ``timeout`` seconds passed.

    Use it for what happens "soon" in other threads, with a generous timeout: it returns as
    soon as the condition holds, so a large bound costs nothing when things work.

    Returns:
        Whether the predicate held (its last result, as a bool).
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll)
    return bool(predicate())
