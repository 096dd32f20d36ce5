"""``SyncPointAspect`` and ``SyncPointManagerAspect`` (SPEC §7, §8): custom pipelines."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import pytest

from fawkes import Application
from fawkes.aspect import BlockedTimingAspect, SyncPointAspect, SyncPointManagerAspect, WakeupHook
from fawkes.core import WAIT_FOR_ONE, OpMode, SyncPointManager, Thread
from fawkes.errors import CannotInitializeThreadError
from fawkes.testing import wait_until

MakeApp = Callable[..., Application]


class Producer(Thread, SyncPointAspect):
    """Produces one item per ``gate`` release; the aspect emits /pipe/raw after each loop."""

    syncpoint_emit = "/pipe/raw"

    def __init__(self) -> None:
        super().__init__("producer")
        self.gate = threading.Semaphore(0)
        self.items: list[int] = []

    def loop(self) -> None:
        while not self.gate.acquire(timeout=0.02):
            if self.stop_requested():
                return
        self.items.append(len(self.items) + 1)


class Consumer(Thread, SyncPointAspect):
    """Runs once per emit of /pipe/raw and takes the producer's newest item."""

    syncpoint_wait_for = "/pipe/raw"
    syncpoint_wait_type = WAIT_FOR_ONE

    def __init__(self, producer: Producer) -> None:
        super().__init__("consumer")
        self.producer = producer
        self.seen: list[int] = []

    def loop(self) -> None:
        if not self.stop_requested():
            self.seen.append(self.producer.items[-1])


def test_one_thread_emits_and_another_waits(make_app: MakeApp) -> None:
    app = make_app()
    producer = Producer()
    consumer = Consumer(producer)
    app.thread_manager.add([producer, consumer])
    assert producer.opmode is OpMode.CONTINUOUS and consumer.opmode is OpMode.CONTINUOUS
    raw = app.syncpoint_manager.get_syncpoint("test", "/pipe/raw")
    try:
        assert raw.is_emitter("producer")
        for k in (1, 2, 3):
            assert wait_until(lambda: raw.is_waiting("consumer"))
            producer.gate.release()
            assert wait_until(lambda k=k: consumer.seen == list(range(1, k + 1)))
        time.sleep(0.05)
        assert consumer.seen == [1, 2, 3]  # nothing runs without an emit
    finally:
        app.syncpoint_manager.release_syncpoint("test", raw)
    app.thread_manager.remove([producer, consumer])
    assert not raw.is_emitter("producer")
    assert "consumer" not in raw.get_watchers()


def test_syncpoint_aspect_refuses_wait_for_wakeup(make_app: MakeApp) -> None:
    class Hooked(Thread, BlockedTimingAspect, SyncPointAspect):
        wakeup_hook = WakeupHook.THINK
        syncpoint_emit = "/pipe/x"

    app = make_app()
    with pytest.raises(CannotInitializeThreadError) as info:
        app.thread_manager.add(Hooked())
    assert info.value.aspect == "SyncPointAspect"
    assert app.mainloop.executor().threads(WakeupHook.THINK) == ()  # rolled back


def test_a_bad_identifier_fails_to_initialise(make_app: MakeApp) -> None:
    class Bad(Thread, SyncPointAspect):
        syncpoint_emit = "no-slash"

    with pytest.raises(CannotInitializeThreadError, match="no-slash"):
        make_app().thread_manager.add(Bad())


def test_syncpoint_manager_aspect_gives_the_applications_manager(make_app: MakeApp) -> None:
    class User(Thread, SyncPointManagerAspect):
        def init(self) -> None:
            self.sp = self.syncpoint_manager.get_syncpoint(self.name, "/custom")

        def loop(self) -> None:
            time.sleep(0.005)

        def finalize(self) -> None:
            self.syncpoint_manager.release_syncpoint(self.name, self.sp)

    app = make_app()
    u = User()
    app.thread_manager.add(u)
    assert isinstance(u.syncpoint_manager, SyncPointManager)
    assert u.syncpoint_manager is app.syncpoint_manager
    assert "/custom" in [sp.get_identifier() for sp in app.syncpoint_manager.get_syncpoints()]
    app.thread_manager.remove(u)
    assert not hasattr(u, "syncpoint_manager")
