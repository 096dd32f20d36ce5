"""A thread that runs callbacks one after another, so the network thread never runs user code.

Listener and observer callbacks of a remote blackboard run here, in the order their frames
arrived. A callback may therefore call blocking blackboard operations (open, list) — their
replies are received by the network thread meanwhile.
"""

from __future__ import annotations

import logging
import queue
from collections.abc import Callable
from functools import partial

from fawkes._service import Service

__all__ = ["EventThread"]

_log = logging.getLogger("fawkes.netcomm")


class EventThread:
    """Runs queued callables in one thread until stopped.

    Args:
        name: The Python thread's name.
    """

    def __init__(self, name: str) -> None:
        self._q: queue.SimpleQueue[Callable[[], object] | None] = queue.SimpleQueue()
        self._service = Service(name, self._run, wake=lambda: self._q.put(None))
        self._service.start()

    def put(self, fn: Callable[[], object]) -> None:
        """Run ``fn`` after everything queued before it."""
        self._q.put(fn)

    def put_all(self, fns: list[Callable[[], object]]) -> None:
        """Run each of ``fns`` in order after everything queued before them.

        One hand-off to the event thread for all of them (one wake-up, not one per call); a
        callable that raises is logged and the others still run.
        """
        self._q.put(partial(_run_all, fns))

    def is_current(self) -> bool:
        """True if called from this thread (from inside a callback)."""
        return self._service.is_current()

    def _run(self) -> None:
        while True:
            fn = self._q.get()
            if fn is None:
                return
            try:
                fn()
            except Exception:  # noqa: BLE001 - callback boundary: logged, the event thread goes on
                _log.exception("remote blackboard event callback failed")

    def stop(self) -> None:
        """Run what is queued, then end the thread and join it (not from inside it)."""
        self._service.stop()


def _run_all(fns: list[Callable[[], object]]) -> None:
    """Run each of ``fns`` in order; one that raises is logged, the others still run."""
    for fn in fns:
        try:
            fn()
        except Exception:  # noqa: BLE001 - callback boundary: logged, the event thread goes on
            _log.exception("remote blackboard event callback failed")
