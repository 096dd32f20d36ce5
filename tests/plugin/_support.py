"""Helpers of the plugin tests: a recording thread, plugin class factories, waiting."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, LoggingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.interfaces import TestInterface
from fawkes.plugin import Plugin


class Journal:
    """A thread-safe list of ``(event, who)`` tuples in the order they happened."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._events: list[tuple[str, str]] = []

    def add(self, event: str, who: str) -> None:
        with self._lock:
            self._events.append((event, who))

    def events(self, event: str | None = None) -> list[tuple[str, str]]:
        with self._lock:
            return [e for e in self._events if event is None or e[0] == event]

    def who(self, event: str) -> list[str]:
        """The names that had ``event``, in order."""
        return [w for e, w in self.events(event)]

    def clear(self) -> None:
        with self._lock:
            self._events.clear()


class RecordingThread(Thread, BlockedTimingAspect, BlackBoardAspect, LoggingAspect):
    """Writes ``TestInterface::<name>`` (test_int counts loops) and records its life cycle.

    Args:
        name: Thread name, also the interface id.
        journal: Where the life-cycle events go.
        fail_init: Raise in ``init()`` (after opening the interface).
        veto: ``prepare_finalize_user()`` returns False while this is True.
        close_in_finalize: Close the interface in ``finalize()`` (False: leave it to the
            BlackBoardAspect to clean up).
    """

    wakeup_hook = WakeupHook.THINK

    def __init__(
        self,
        name: str,
        journal: Journal,
        *,
        fail_init: bool = False,
        veto: bool = False,
        close_in_finalize: bool = True,
    ) -> None:
        super().__init__(name=name)
        self.journal = journal
        self.fail_init = fail_init
        self.veto = veto
        self.close_in_finalize = close_in_finalize
        self.iface: Any = None
        self.aspects_at_finalize: tuple[bool, bool] | None = None

    def init(self) -> None:
        self.journal.add("init", self.name)
        self.iface = self.blackboard.open_for_writing(TestInterface, self.name)
        if self.fail_init:
            raise RuntimeError(f"{self.name} refuses to start")

    def loop(self) -> None:
        self.iface.test_int += 1
        self.iface.write()

    def prepare_finalize_user(self) -> bool:
        self.journal.add("prepare_finalize", self.name)
        return not self.veto

    def finalize(self) -> None:
        self.journal.add("finalize", self.name)
        self.aspects_at_finalize = (hasattr(self, "blackboard"), hasattr(self, "logger"))
        if self.close_in_finalize and self.iface is not None:
            self.blackboard.close(self.iface)


class RecordingPlugin(Plugin):
    """Base of the classes :func:`make_plugin` makes: remembers the threads it created."""

    created: ClassVar[list[RecordingThread]]


def make_plugin(
    plugin: str,
    journal: Journal,
    n_threads: int = 1,
    *,
    deps: Sequence[str] = (),
    fail_init: Sequence[int] = (),
    veto: Sequence[int] = (),
    close_in_finalize: bool = True,
) -> type[RecordingPlugin]:
    """A plugin class with ``n_threads`` RecordingThreads named ``<plugin>.<i>``.

    ``fail_init`` and ``veto`` list the indices of threads that fail in ``init()`` or veto.
    Every created thread is appended to the class attribute ``created``.
    """

    class _TestPlugin(RecordingPlugin):
        description = f"test plugin {plugin}"
        depends = tuple(deps)
        created = []

        def threads(self) -> list[Thread]:
            journal.add("threads", plugin)
            made = [
                RecordingThread(
                    f"{plugin}.{i}",
                    journal,
                    fail_init=i in fail_init,
                    veto=i in veto,
                    close_in_finalize=close_in_finalize,
                )
                for i in range(n_threads)
            ]
            type(self).created.extend(made)
            return list(made)

    _TestPlugin.__name__ = _TestPlugin.__qualname__ = f"Plugin_{plugin}"
    return _TestPlugin


def wait_for(predicate: Callable[[], bool], timeout: float = 10.0, step: float = 0.02) -> bool:
    """Poll ``predicate`` until it is true or ``timeout`` seconds passed; its last value."""
    deadline = time.monotonic() + timeout
    while True:
        if predicate():
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(step)


def read_field(app: Any, iface_id: str, field: str = "test_int") -> Any:
    """One field of ``TestInterface::<iface_id>`` as a fresh reader sees it now."""
    reader = app.blackboard.open_for_reading(TestInterface, iface_id)
    try:
        reader.read()
        return reader.get(field)
    finally:
        app.blackboard.close(reader)
