"""``Workers``: run blocking calls (plugin loads, config writes) off the event loop.

Each call gets its own short-lived Python thread (these requests are rare: a click on a
button), so that every thread can be joined when the server stops; the event loop awaits a
future the thread completes with ``call_soon_threadsafe``.
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

from fawkes._service import JOIN_TIMEOUT, Service
from fawkes.webview.rest import BadRequest

__all__ = ["Workers"]

_log = logging.getLogger("fawkes.webview")
R = TypeVar("R")


def _complete(fut: asyncio.Future[Any], result: object, exc: BaseException | None) -> None:
    if fut.done():
        return
    if exc is not None:
        fut.set_exception(exc)
    else:
        fut.set_result(result)


class Workers:
    """Runs blocking functions in joinable threads for coroutines.

    Not bound to one event loop: a test client and a server may share the application.

    Args:
        limit: At most this many calls run at once; more are refused (503).
    """

    def __init__(self, limit: int = 8) -> None:
        self._lock = threading.Lock()
        self._threads: set[Service] = set()
        self._limit = limit
        self._closed = False

    async def run(self, fn: Callable[[], R]) -> R:
        """Run ``fn()`` in a new thread and return (or raise) what it gave.

        Raises:
            BadRequest: 503 if the workers are closed (the server is stopping) or busy.
        """
        loop = asyncio.get_running_loop()
        fut: asyncio.Future[R] = loop.create_future()

        def work() -> None:
            result: object = None
            exc: BaseException | None = None
            try:
                result = fn()
            except BaseException as e:  # noqa: BLE001 - handed back to the awaiting request
                exc = e
            try:
                loop.call_soon_threadsafe(_complete, fut, result, exc)
            except RuntimeError:
                pass  # the loop is closed: nobody waits any more
            with self._lock:
                self._threads.discard(t)

        t = Service("webview-worker", work)
        with self._lock:
            if self._closed:
                raise BadRequest(503, "the web view is stopping")
            if len(self._threads) >= self._limit:
                raise BadRequest(503, f"{self._limit} requests are running; try again")
            self._threads.add(t)
        t.start()
        return await fut

    def busy(self) -> int:
        """Number of calls running now."""
        with self._lock:
            return len(self._threads)

    def close(self, timeout: float = JOIN_TIMEOUT) -> bool:
        """Refuse new calls and join the running ones (at most ``timeout`` seconds in all).

        Returns:
            True if every thread ended.
        """
        with self._lock:
            self._closed = True
            threads = list(self._threads)
        deadline = time.monotonic() + timeout
        for t in threads:
            t.join(max(0.0, deadline - time.monotonic()), warn=False)
        alive = [t for t in threads if t.is_alive()]
        if alive:
            _log.warning(
                "%d web view request(s) still run after %.1f s (waiting for a main-loop gap?)",
                len(alive),
                timeout,
            )
        return not alive
