"""Helpers of the main-loop tests: a journal of loop runs, hook threads, configurations."""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from fawkes._context import current_fawkes_thread_name
from fawkes.aspect import BlockedTimingAspect, WakeupHook
from fawkes.config import Configuration
from fawkes.core import Thread


def config(values: Mapping[str, Any] | None = None) -> Configuration:
    """An in-memory configuration with the given host values."""
    cfg = Configuration()
    for path, value in (values or {}).items():
        cfg.set_value(path, value)
    return cfg


@dataclass(frozen=True)
class Run:
    """One ``loop()`` of a hook thread."""

    thread: str
    hook: WakeupHook
    start: float
    end: float
    ident: int
    acting_as: str | None


class Journal:
    """A thread-safe list of loop runs."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._runs: list[Run] = []

    def add(self, run: Run) -> None:
        with self._lock:
            self._runs.append(run)

    def runs(self, thread: str | None = None) -> list[Run]:
        with self._lock:
            return [r for r in self._runs if thread is None or r.thread == thread]

    def hooks(self) -> list[WakeupHook]:
        return [r.hook for r in self.runs()]

    def clear(self) -> None:
        with self._lock:
            self._runs.clear()


class HookThread(Thread, BlockedTimingAspect):
    """A blocked-timing thread that records each loop in a journal (and may sleep in it).

    Args:
        name: Thread name.
        hook: The hook it runs at.
        journal: Where its loops are recorded.
        sleep: Seconds each ``loop()`` sleeps.
    """

    def __init__(self, name: str, hook: WakeupHook, journal: Journal, sleep: float = 0.0) -> None:
        super().__init__(name)
        self.wakeup_hook = hook
        self.journal = journal
        self.sleep = sleep

    def loop(self) -> None:
        start = time.perf_counter()
        if self.sleep:
            time.sleep(self.sleep)
        self.journal.add(
            Run(
                self.name,
                WakeupHook(self.wakeup_hook),
                start,
                time.perf_counter(),
                threading.get_ident(),
                current_fawkes_thread_name(),
            )
        )


def one_per_hook(journal: Journal, per_hook: int = 1) -> list[HookThread]:
    """Threads for every hook, listed (and so registered) in reverse hook order."""
    return [
        HookThread(f"{hook.name.lower()}-{i}", hook, journal)
        for hook in reversed(list(WakeupHook))
        for i in range(per_hook)
    ]
