"""``ThreadProducerAspect``: the thread may add and remove threads at run time.

``self.thread_collector.add(t)`` initialises ``t``'s aspects and ``init()`` and starts it
(like the thread manager); ``remove(t)`` stops and finalises it. Threads a producer added and
did not remove are removed when the producer itself is finalised.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import TYPE_CHECKING, Protocol

from fawkes.aspect.aspect import Aspect, AspectIniFin, AspectResource

if TYPE_CHECKING:
    from fawkes.core.thread import Thread

__all__ = ["ThreadCollector", "ThreadProducerAspect", "ThreadProducerAspectIniFin"]


class ThreadCollector(Protocol):
    """Adds and removes threads with full aspect initialisation (the thread manager)."""

    def add(self, threads: Thread | Sequence[Thread]) -> None:
        """Initialise and start ``threads``."""
        ...

    def remove(self, threads: Thread | Sequence[Thread]) -> None:
        """Stop and finalise ``threads``."""
        ...


class _ProducerCollector:
    """The collector of one producer thread: delegates and remembers what it added."""

    def __init__(self, target: ThreadCollector) -> None:
        self._target = target
        self._lock = threading.Lock()
        self.produced: list[Thread] = []

    def add(self, threads: Thread | Sequence[Thread]) -> None:
        """Initialise and start ``threads`` (remembered for clean-up)."""
        lst = [threads] if not isinstance(threads, Sequence) else list(threads)
        self._target.add(lst)
        with self._lock:
            self.produced.extend(lst)

    def remove(self, threads: Thread | Sequence[Thread]) -> None:
        """Stop and finalise ``threads``."""
        lst = [threads] if not isinstance(threads, Sequence) else list(threads)
        self._target.remove(lst)
        with self._lock:
            self.produced = [t for t in self.produced if all(t is not x for x in lst)]


class ThreadProducerAspect(Aspect):
    """Thread aspect: ``self.thread_collector`` adds and removes threads."""

    thread_collector = AspectResource[_ProducerCollector]("ThreadProducerAspect")


class ThreadProducerAspectIniFin(AspectIniFin):
    """Hands each producer its own collector; removes leftovers at finalisation."""

    aspect = ThreadProducerAspect

    def __init__(self, collector: ThreadCollector) -> None:
        self._collector = collector

    def init(self, thread: Thread) -> None:
        """Give the thread its collector."""
        assert isinstance(thread, ThreadProducerAspect)
        thread.thread_collector = _ProducerCollector(self._collector)

    def finalize(self, thread: Thread) -> None:
        """Remove the threads the producer left running, then the collector."""
        assert isinstance(thread, ThreadProducerAspect)
        coll = thread.__dict__.get(ThreadProducerAspect.thread_collector.key)
        if isinstance(coll, _ProducerCollector) and coll.produced:
            self._collector.remove(list(reversed(coll.produced)))
        del thread.thread_collector
