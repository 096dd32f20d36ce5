"""A single background thread that runs jobs in order (reconnection, control requests).

Zenoh calls callbacks in its own threads, which must not block on the network (a blocking
query inside a callback can wait for a reply that the same thread would have to receive).
Work that blocks is handed to a :class:`Worker` instead.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable

__all__ = ["Worker"]

_log = logging.getLogger("fawkes.net")


class Worker:
    """A daemon thread running submitted jobs one after another.

    Args:
        name: The thread's name.
    """

    def __init__(self, name: str) -> None:
        self._jobs: queue.SimpleQueue[Callable[[], object] | None] = queue.SimpleQueue()
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, job: Callable[[], object]) -> bool:
        """Queue ``job``; False (and dropped) once the worker is stopping."""
        if self._stopped:
            return False
        self._jobs.put(job)
        return True

    def stop(self, timeout: float = 5.0) -> bool:
        """Let queued jobs finish, then end the thread; True if it ended within ``timeout``."""
        self._stopped = True
        self._jobs.put(None)
        if self._thread is threading.current_thread():
            return False
        self._thread.join(timeout)
        return not self._thread.is_alive()

    def _run(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                return
            try:
                job()
            except Exception:  # noqa: BLE001 - job boundary: logged, the worker goes on
                _log.exception("network: background job failed")
