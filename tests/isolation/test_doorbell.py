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


class _Owner:
    """What a hooked proxy asks its isolated plugin for (the parts its loop() and
    finalize() use); the test plays the worker end of the channel itself."""

    def followed_time(self) -> float | None:
        return 3.25

    def alive(self) -> bool:
        return True

    def thread_finalised(self, proxy: object) -> None:
        pass


def test_a_hooked_proxy_loops_over_its_doorbell_and_stops_waiting_once_released() -> None:
    import socket
    import threading

    from fawkes.aspect import WakeupHook
    from fawkes.isolation.channel import Channel
    from fawkes.isolation.proxy import HookProxyThread

    before = _open_fds()
    ours, theirs = socket.socketpair()
    proxy = HookProxyThread(_Owner(), "T", Channel(ours), WakeupHook.THINK)  # type: ignore[arg-type]
    worker_end = Channel(theirs, fds=True)
    assert worker_end.recv(5.0) == ("bell",)
    bell = WorkerBell([worker_end.take_fd() for _ in range(3)])
    seen: list[tuple[tuple[int, int], float | None]] = []

    def one_loop() -> None:
        seen.append((bell.wait(), bell.followed_time()))
        bell.answer(7, False)

    worker = threading.Thread(target=one_loop, daemon=True)
    worker.start()
    proxy.loop()  # rings (no waker did), waits for the answer
    worker.join(5.0)
    assert seen == [((1, 0), 3.25)]
    assert proxy.statistics().exceptions == 7  # the worker's count, taken from the slot
    # the worker died: this loop and every later one return without an answer
    proxy.release()
    for _ in range(3):
        proxy.loop()
    proxy.finalize()
    bell.close()
    worker_end.close()
    assert _open_fds() == before
