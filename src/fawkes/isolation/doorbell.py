"""Doorbells: the per-loop wake of a hooked worker thread and its answer, off the channel.

Every main-loop iteration wakes each hooked thread of an isolated plugin once and waits for
its ``done``: two cross-process hand-offs per hook (SPEC §23 P13). Over the thread's channel
(:mod:`fawkes.isolation.channel`) each one is a pickled frame through a Unix socket, sent
with ``sendall`` and taken with ``recv`` into a buffer that is parsed again. A doorbell does
the same with the cheapest primitive Linux has for it: two ``eventfd`` counters and one small
shared-memory slot (a ``memfd``), made by the main process and passed to the worker beside a
channel message (``SCM_RIGHTS``)::

    main (proxy)                               worker (driver of the thread)
    slot.time = t; eventfd_write(wake, 1)  ->  eventfd_read(wake)  (blocked until then)
                                               run loop(); slot.exceptions = n
    eventfd_read(done)  (blocked)          <-  eventfd_write(done, 1)

Per hook and direction that is one 8-byte ``write`` and one ``read``; no framing, no pickle.
The channel still carries everything else (``init``, ``prep``, ``fin``, a failure text): the
main process rings the wake counter with :data:`CONTROL` after sending such a frame, so the
driver, which waits on the counter, reads exactly that many frames from the channel. An
``eventfd`` adds up what is written until it is read, so the low 32 bits count loop wakes
and the high bits control frames (or, on the done counter, a release: the proxy stops
waiting because its thread is stopping or the worker died).

Slot layout (native byte order, 32 bytes)::

    offset size  field
    0      8     float64  the main clock's followed time for this loop (NaN: none)
    8      8     int64    exceptions counted in the worker thread (after its loop)
    16     8     int64    1: a failure text was sent on the channel before this answer

Only Linux has ``eventfd`` and ``memfd_create``; elsewhere :func:`supported` is False and the
channel carries the wake-ups as before.
"""

from __future__ import annotations

import math
import mmap
import os
import struct
import weakref
from typing import Final

__all__ = ["CONTROL", "LOOP", "MASK", "Doorbell", "WorkerBell", "supported"]

#: Added to a counter per loop wake (wake) or loop answer (done).
LOOP: Final = 1
#: Added to the wake counter per control frame sent on the channel; to the done counter
#: when a waiting proxy is released.
CONTROL: Final = 1 << 32
#: The loop count of a counter value.
MASK: Final = CONTROL - 1

_SLOT = struct.Struct("=dqq")
_SIZE: Final = 32
_NAN = math.nan


def supported() -> bool:
    """True where doorbells work (Linux: ``os.eventfd`` and ``os.memfd_create``)."""
    return hasattr(os, "eventfd") and hasattr(os, "memfd_create")


def _close_fds(fds: tuple[int, ...], mem: mmap.mmap) -> None:
    mem.close()
    for fd in fds:
        try:
            os.close(fd)
        except OSError:
            pass


class Doorbell:
    """The main-process side of one hooked worker thread's doorbell.

    The descriptors are closed by :meth:`close` (the proxy's ``finalize()``, when its thread
    no longer waits) or, at the latest, when the object is collected.

    Raises:
        OSError: If the descriptors or the mapping cannot be made (the caller then keeps
            the channel path).
    """

    def __init__(self) -> None:
        wake = os.eventfd(0, os.EFD_CLOEXEC)
        try:
            done = os.eventfd(0, os.EFD_CLOEXEC)
        except OSError:
            os.close(wake)
            raise
        try:
            mfd = os.memfd_create("fawkes-doorbell", os.MFD_CLOEXEC)
        except OSError:
            os.close(wake)
            os.close(done)
            raise
        try:
            os.ftruncate(mfd, _SIZE)
            mem = mmap.mmap(mfd, _SIZE)
        except OSError:
            for fd in (wake, done, mfd):
                os.close(fd)
            raise
        _SLOT.pack_into(mem, 0, _NAN, 0, 0)
        self._wake = wake
        self._done = done
        self._memfd = mfd
        self._mem = mem
        self._closer = weakref.finalize(self, _close_fds, (wake, done, mfd), mem)

    def fds(self) -> list[int]:
        """The descriptors to send to the worker: slot, wake counter, done counter."""
        return [self._memfd, self._wake, self._done]

    def sent(self) -> None:
        """The worker has the slot: this process no longer needs the memfd (the mapping stays)."""
        mfd, self._memfd = self._memfd, -1
        if mfd >= 0:
            os.close(mfd)
            self._closer.detach()
            self._closer = weakref.finalize(self, _close_fds, (self._wake, self._done), self._mem)

    def ring(self, followed_time: float | None) -> None:
        """Wake the worker thread for one loop (with the main clock's time, if it follows one)."""
        struct.pack_into("=d", self._mem, 0, _NAN if followed_time is None else followed_time)
        os.eventfd_write(self._wake, LOOP)

    def ring_control(self) -> None:
        """Tell the worker thread one control frame waits on the channel."""
        os.eventfd_write(self._wake, CONTROL)

    def wait(self) -> int:
        """Block until the worker answered or :meth:`release` ran; the counter's value.

        ``value & MASK`` is the number of answers (0: released without one).
        """
        return os.eventfd_read(self._done)

    def answer(self) -> tuple[int, bool]:
        """``(exceptions, failure sent)`` of the last answer."""
        _, exceptions, failure = _SLOT.unpack_from(self._mem, 0)
        return int(exceptions), bool(failure)

    def release(self) -> None:
        """Make a waiting :meth:`wait` (or the next one) return without an answer."""
        try:
            os.eventfd_write(self._done, CONTROL)
        except (OSError, ValueError):
            pass  # closed already: nobody waits

    def close(self) -> None:
        """Close the descriptors and the mapping (idempotent); only when nobody waits."""
        self._closer()


class WorkerBell:
    """The worker side of a doorbell, from the descriptors :meth:`Doorbell.fds` sent.

    Args:
        fds: The slot memfd, the wake counter and the done counter (this object owns them;
            the memfd is closed once mapped).
    """

    def __init__(self, fds: list[int]) -> None:
        mfd, wake, done = fds
        try:
            mem = mmap.mmap(mfd, _SIZE)
        finally:
            os.close(mfd)
        self._wake = wake
        self._done = done
        self._mem = mem
        self._closer = weakref.finalize(self, _close_fds, (wake, done), mem)

    def wait(self) -> tuple[int, int]:
        """Block until rung: ``(loop wakes, control frames)`` since the last wait."""
        v = os.eventfd_read(self._wake)
        return v & MASK, v >> 32

    def followed_time(self) -> float | None:
        """The main clock's time sent with the last loop wake (None: it follows none)."""
        (t,) = struct.unpack_from("=d", self._mem, 0)
        return None if t != t else float(t)

    def answer(self, exceptions: int, failure_sent: bool) -> None:
        """Store the loop's result and wake the waiting proxy."""
        struct.pack_into("=qq", self._mem, 8, exceptions, 1 if failure_sent else 0)
        os.eventfd_write(self._done, LOOP)

    def interrupt(self) -> None:
        """Wake the waiting driver so it reads its (closed) channel and ends."""
        try:
            os.eventfd_write(self._wake, CONTROL)
        except (OSError, ValueError):
            pass

    def close(self) -> None:
        """Close the descriptors and the mapping (idempotent)."""
        self._closer()
