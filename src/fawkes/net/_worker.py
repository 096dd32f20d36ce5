"""A single background thread that runs jobs in order (reconnection, control requests).

Zenoh calls callbacks in its own threads, which must not block on the network (a blocking
query inside a callback can wait for a reply that the same thread would have to receive).
Work that blocks is handed to a :class:`Worker` instead.
"""

from __future__ import annotations

import logging
import queue
from collections.abc import Callable

from fawkes._service import JOIN_TIMEOUT, Service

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
        self._service = Service(name, self._run, wake=lambda: self._jobs.put(None))
        self._service.start()

    def submit(self, job: Callable[[], object]) -> bool:
        """Queue ``job``; False (and dropped) once the worker is stopping."""
        if self._stopped:
            return False
        self._jobs.put(job)
        return True

    def stop(self, timeout: float = JOIN_TIMEOUT) -> bool:
        """Let queued jobs finish, then end the thread; True if it ended within ``timeout``."""
        self._stopped = True
        return self._service.stop(timeout)

    def _run(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                return
            try:
                job()
            except Exception:  # noqa: BLE001 - job boundary: logged, the worker goes on
                _log.exception("network: background job failed")
