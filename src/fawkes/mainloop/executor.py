"""Executors: how the main loop runs the threads of one hook.

Both executors keep the same registry of blocked-timing threads per :class:`WakeupHook`
(they are the ``HookRegistry`` of ``BlockedTimingAspect``):

* :class:`ThreadedExecutor` (Fawkes semantics) wakes every thread of the hook, which then run
  concurrently in their own Python threads, and waits until all are done or
  ``max_thread_time`` passed. A late thread is not cancelled: it is named in a rate-limited
  warning, not woken while still busy (missed wake-ups are not queued), and rejoins once it
  finished. The wait is one lock used as a binary semaphore, released by the last thread.
* :class:`InlineExecutor` calls each thread's loop itself, in registration order, in the
  calling thread: deterministic, for simulation, tests and maximum rate.
"""

from __future__ import annotations

import abc
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from fawkes.aspect.blocked_timing import WakeupHook
from fawkes.core.thread import Thread

__all__ = ["BlockedTimingExecutor", "HookRun", "InlineExecutor", "ThreadedExecutor"]

_log = logging.getLogger("fawkes.mainloop")
_perf = time.perf_counter

#: At most one "thread is late" warning per thread in this many seconds.
LATE_WARNING_INTERVAL = 5.0


class HookRun:
    """One run of a hook in the threaded executor: counts the threads still running.

    The counter starts one above the number of threads (the executor's own share, given back
    once every thread was woken), so a thread finishing early cannot release the waiter
    before all threads were woken.
    """

    __slots__ = ("_count", "_lock", "done_event")

    def __init__(self, n: int) -> None:
        self._count = n + 1
        self._lock = threading.Lock()
        self.done_event = threading.Lock()
        self.done_event.acquire()

    def finished(self, thread: Thread | None = None) -> None:
        """One participant finished; the last one releases the waiter."""
        with self._lock:
            self._count -= 1
            last = self._count == 0
        if last:
            self.done_event.release()

    def wait(self, timeout: float | None) -> bool:
        """Wait until every participant finished; False on timeout."""
        if timeout is None:
            return self.done_event.acquire()
        return self.done_event.acquire(timeout=timeout)


@dataclass
class _ThreadTiming:
    """Per-thread bookkeeping of the executor."""

    hook: WakeupHook
    overruns: int = 0
    last_warning: float = -1e9
    late: bool = False


class BlockedTimingExecutor(abc.ABC):
    """The registry of blocked-timing threads per hook, shared by both executors."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._hooks: dict[WakeupHook, tuple[Thread, ...]] = {h: () for h in WakeupHook}
        self._timing: dict[int, _ThreadTiming] = {}

    def add_thread(self, hook: WakeupHook, thread: Thread) -> None:
        """Wake ``thread`` at ``hook`` from the next iteration on."""
        with self._lock:
            self._hooks[hook] = (*self._hooks[hook], thread)
            self._timing[id(thread)] = _ThreadTiming(hook)

    def remove_thread(self, thread: Thread) -> None:
        """Stop waking ``thread``."""
        with self._lock:
            for hook, threads in self._hooks.items():
                if any(t is thread for t in threads):
                    self._hooks[hook] = tuple(t for t in threads if t is not thread)
            self._timing.pop(id(thread), None)

    def threads(self, hook: WakeupHook) -> tuple[Thread, ...]:
        """The threads of ``hook`` in registration order."""
        return self._hooks[hook]

    def all_threads(self) -> list[tuple[WakeupHook, Thread]]:
        """Every registered thread with its hook, in hook order."""
        return [(h, t) for h in WakeupHook for t in self._hooks[h]]

    def overruns(self, thread: Thread) -> int:
        """How often ``thread`` was still running when its hook's time was up."""
        timing = self._timing.get(id(thread))
        return timing.overruns if timing is not None else 0

    @abc.abstractmethod
    def run_hook(self, hook: WakeupHook, timeout: float | None) -> bool:
        """Run the threads of ``hook``; True if all finished within ``timeout``."""

    def wakeup_and_wait(self, hook: WakeupHook, timeout: float | None = None) -> None:
        """Run the threads of ``hook`` and wait (the API of a MainLoopAspect thread)."""
        self.run_hook(hook, timeout)

    def _late(self, thread: Thread, hook: WakeupHook, what: str) -> None:
        timing = self._timing.get(id(thread))
        if timing is None:
            return
        timing.overruns += 1
        now = _perf()
        if now - timing.last_warning >= LATE_WARNING_INTERVAL:
            timing.last_warning = now
            _log.warning(
                "thread %r at hook %s %s (overrun #%d; it keeps running and rejoins when done)",
                thread.name,
                hook.name,
                what,
                timing.overruns,
            )


class ThreadedExecutor(BlockedTimingExecutor):
    """Wakes a hook's threads to run concurrently and waits for all (Fawkes semantics)."""

    def run_hook(self, hook: WakeupHook, timeout: float | None) -> bool:
        """Wake every idle thread of ``hook`` and wait until they finished or time is up.

        A thread still busy from an earlier iteration is skipped (counted as an overrun).

        Returns:
            True if every woken thread finished in time (and none had to be skipped).
        """
        threads = self._hooks[hook]
        if not threads:
            return True
        run = HookRun(len(threads))
        finished = run.finished
        all_in = True
        for t in threads:
            if not t.wakeup_if_idle(finished):
                finished(None)
                if t.busy():
                    all_in = False
                    self._late(t, hook, "is still busy from an earlier iteration, not woken")
        finished(None)
        if run.wait(timeout):
            return all_in
        for t in threads:
            if t.busy():
                self._late(t, hook, f"exceeded max_thread_time ({timeout:.3f} s)")
        return False


class InlineExecutor(BlockedTimingExecutor):
    """Runs a hook's threads one after another in the calling thread, deterministically."""

    def __init__(self) -> None:
        super().__init__()
        self.loop_runner: Callable[[Thread], None] = _run_inline

    def run_hook(self, hook: WakeupHook, timeout: float | None) -> bool:
        """Call each thread's loop in registration order (``timeout`` only for reporting)."""
        ok = True
        for t in self._hooks[hook]:
            start = _perf()
            self.loop_runner(t)
            if timeout is not None and _perf() - start > timeout:
                ok = False
                self._late(t, hook, f"exceeded max_thread_time ({timeout:.3f} s)")
        return ok


def _run_inline(thread: Thread) -> None:
    thread.run_inline()
