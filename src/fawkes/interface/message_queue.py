"""``MessageQueue``: the FIFO of messages waiting for an interface's writer.

As in C++ Fawkes (``libs/interface/message_queue.h``) the queue belongs to the writing
instance: readers append through the blackboard, the writer pops in its own loop. One lock
guards the deque, so enqueueing from many threads while the writer pops is safe. When the
writer closes, the queue is closed too (:meth:`MessageQueue.close`, under the same lock): a
message that arrives afterwards is refused (:meth:`MessageQueue.put` returns False) rather
than left in a queue nobody pops, so an enqueue needs this one lock and no blackboard lock.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Iterator

from fawkes.interface.message import Message

__all__ = ["MessageQueue"]


class MessageQueue:
    """A thread-safe FIFO of :class:`Message` objects."""

    __slots__ = ("_closed", "_lock", "_q")

    def __init__(self) -> None:
        self._q: deque[Message] = deque()
        self._lock = threading.Lock()
        self._closed = False

    # The per-message paths take the lock with acquire()/release(): about half the cost of
    # `with` on a lock in CPython 3.11 (SPEC §23 P3).

    def append(self, msg: Message) -> None:
        """Add ``msg`` at the end (also to a closed queue: see :meth:`put`)."""
        lock = self._lock
        lock.acquire()
        try:
            self._q.append(msg)
        finally:
            lock.release()

    def put(self, msg: Message) -> bool:
        """Add ``msg`` at the end unless the queue is closed; True if added."""
        lock = self._lock
        lock.acquire()
        try:
            if self._closed:
                return False
            self._q.append(msg)
            return True
        finally:
            lock.release()

    def close(self) -> int:
        """Drop every message and refuse new ones (:meth:`put`); return how many there were."""
        with self._lock:
            n = len(self._q)
            self._q.clear()
            self._closed = True
            return n

    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._closed

    def pop(self) -> Message | None:
        """Remove and return the first message, or None if the queue is empty."""
        lock = self._lock
        lock.acquire()
        try:
            q = self._q
            return q.popleft() if q else None
        finally:
            lock.release()

    def first(self) -> Message | None:
        """The first message without removing it, or None."""
        with self._lock:
            q = self._q
            return q[0] if q else None

    def remove(self, msg_or_id: Message | int) -> bool:
        """Remove a message (the object itself, or the first with that id); True if found."""
        with self._lock:
            q = self._q
            for i, m in enumerate(q):
                if m is msg_or_id or (isinstance(msg_or_id, int) and m._id == msg_or_id):
                    del q[i]
                    return True
            return False

    def flush(self) -> int:
        """Remove every message; return how many there were."""
        with self._lock:
            n = len(self._q)
            self._q.clear()
            return n

    def snapshot(self) -> list[Message]:
        """The queued messages in FIFO order (a copy)."""
        with self._lock:
            return list(self._q)

    def __len__(self) -> int:
        return len(self._q)

    def __bool__(self) -> bool:
        return bool(self._q)

    def drain(self) -> Iterator[Message]:
        """Pop messages one after another until the queue is empty."""
        while True:
            m = self.pop()
            if m is None:
                return
            yield m
