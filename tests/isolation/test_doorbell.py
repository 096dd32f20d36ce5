"""The doorbell of a hooked worker thread (fawkes.isolation.doorbell), both ends in one
process: what a ring carries, how control rings and releases count, and that closing frees
every descriptor."""

import os

import pytest

from fawkes.isolation import doorbell
from fawkes.isolation.doorbell import MASK, Doorbell, WorkerBell

pytestmark = pytest.mark.skipif(not doorbell.supported(), reason="needs eventfd and memfd")


def _open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def test_a_ring_carries_the_time_and_the_answer_the_exceptions() -> None:
    before = _open_fds()
    bell = Doorbell()
    worker = WorkerBell([os.dup(fd) for fd in bell.fds()])  # what SCM_RIGHTS hands over
    bell.sent()
    bell.ring(12.5)
    assert worker.wait() == (1, 0)
    assert worker.followed_time() == 12.5
    bell.ring(None)
    assert worker.wait() == (1, 0) and worker.followed_time() is None
    worker.answer(4, True)
    value = bell.wait()
    assert value & MASK == 1 and bell.answer() == (4, True)
    worker.answer(5, False)
    assert bell.wait() & MASK == 1 and bell.answer() == (5, False)
    # control frames add up until the driver reads the counter; a loop wake beside them counts
    bell.ring_control()
    bell.ring_control()
    bell.ring(1.0)
    assert worker.wait() == (1, 2)
    # a release wakes the waiting proxy without an answer
    bell.release()
    assert bell.wait() & MASK == 0
    worker.close()
    bell.close()
    bell.close()  # idempotent
    bell.release()  # after close: nobody waits, nothing raised
    assert _open_fds() == before
