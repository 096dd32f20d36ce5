"""Soak test (SPEC §24): plugins loaded and unloaded in a loop while the main loop runs.

One application serves its blackboard over the Zenoh hub (127.0.0.1, scouting off), its
main loop runs with the threaded executor. A stable plugin writes ``TestInterface::SoakStable``
every loop; a :class:`~fawkes.net.RemoteBlackBoard` in this process reads it. A churn plugin
(three threads at different hooks, writers, readers, a listener, one interface left open on
purpose) is loaded and unloaded for a bounded time. Threads, interfaces and blackboard
instance counts must come back exactly; file descriptors and memory within a slack.
"""

from __future__ import annotations

import gc
import itertools
import os
import socket
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import pytest

from fawkes.app import Application
from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, WakeupHook
from fawkes.blackboard import BlackBoardInterfaceListener
from fawkes.config import Configuration
from fawkes.core import Thread
from fawkes.interface import Interface
from fawkes.interfaces import TestInterface as TI
from fawkes.net import RemoteBlackBoard
from fawkes.plugin import Plugin
from fawkes.testing import wait_until

pytestmark = pytest.mark.soak

INSTANCE = "soak"
STABLE_ID = "SoakStable"
CHURN_HOOKS = (WakeupHook.SENSOR_ACQUIRE, WakeupHook.THINK, WakeupHook.ACT)
#: Seconds and cycles of the measured churn (whichever ends first).
SOAK_SECONDS = 30.0
SOAK_CYCLES = 1500
#: Unmeasured cycles first: imports, caches and Zenoh's lazily opened resources settle.
WARMUP_CYCLES = 20
#: Allowed growth of open file descriptors and of RSS (second half vs first half of the run).
FD_SLACK = 5
RSS_TREND_SLACK_KB = 30 * 1024


def _free_port() -> int:
    """A TCP port on 127.0.0.1 that nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def _config(port: int) -> Configuration:
    """The serving instance: hub on 127.0.0.1:``port``, no scouting, a 10 ms loop."""
    cfg = Configuration()
    for path, value in {
        "/fawkes/instance_name": INSTANCE,
        "/fawkes/network/enable": True,
        "/fawkes/network/listen": [f"tcp/127.0.0.1:{port}"],
        "/fawkes/network/multicast_scouting": False,
        "/fawkes/mainapp/executor": "threaded",
        "/fawkes/mainapp/desired_loop_time": 10_000,
        # a loaded machine must not make the loop skip the churn threads
        "/fawkes/mainapp/max_thread_time": 10_000_000,
    }.items():
        cfg.set_value(path, value)
    return cfg


class _Counter(BlackBoardInterfaceListener):
    """Counts data-changed events of the interfaces it listens to."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.changes = 0

    def bb_interface_data_changed(self, iface: Interface) -> None:
        self.changes += 1


class ChurnThread(Thread, BlockedTimingAspect, BlackBoardAspect):
    """Writes ``Soak-<n>`` every loop, reads its neighbour and the stable interface.

    Thread 0 leaves its neighbour reader open (the TrackingBlackBoard must close it);
    thread 1 registers a listener it never unregisters (the TrackingBlackBoard must drop it).
    """

    def __init__(self, n: int) -> None:
        super().__init__(name=f"soak-churn-{n}")
        self.n = n
        self.wakeup_hook = CHURN_HOOKS[n]
        self.out: Any = None
        self.neighbour: Any = None
        self.stable: Any = None
        self.listener = _Counter(f"soak-listener-{n}")

    def init(self) -> None:
        self.out = self.blackboard.open_for_writing(TI, f"Soak-{self.n}")
        self.neighbour = self.blackboard.open_for_reading(TI, f"Soak-{(self.n + 1) % 3}")
        self.stable = self.blackboard.open_for_reading(TI, STABLE_ID)
        if self.n == 1:
            self.listener.bbil_add_data_interface(self.neighbour)
            self.blackboard.register_listener(self.listener)

    def loop(self) -> None:
        self.neighbour.read()
        self.stable.read()
        self.out.test_int = self.out.test_int + 1
        self.out.test_uint = self.stable.test_int & 0xFFFFFFFF
        self.out.write()

    def finalize(self) -> None:
        self.blackboard.close(self.out)
        self.blackboard.close(self.stable)
        if self.n != 0:  # thread 0 leaves its neighbour reader open on purpose
            self.blackboard.close(self.neighbour)


class StableThread(Thread, BlockedTimingAspect, BlackBoardAspect):
    """Writes ``TestInterface::SoakStable`` (test_int counts loops) every loop."""

    wakeup_hook = WakeupHook.WORLDSTATE

    def __init__(self) -> None:
        super().__init__(name="soak-stable")
        self.out: Any = None

    def init(self) -> None:
        self.out = self.blackboard.open_for_writing(TI, STABLE_ID)

    def loop(self) -> None:
        self.out.test_int = self.out.test_int + 1
        self.out.write()

    def finalize(self) -> None:
        self.blackboard.close(self.out)


class ChurnPlugin(Plugin):
    """Three churn threads at three hooks."""

    description = "soak test: churn"

    def threads(self) -> list[Thread]:
        return [ChurnThread(n) for n in range(3)]


class StablePlugin(Plugin):
    """One thread writing the interface the remote client reads."""

    description = "soak test: stable writer"

    def threads(self) -> list[Thread]:
        return [StableThread()]


@dataclass(frozen=True)
class Snapshot:
    """What must not grow."""

    threads: list[str]
    interfaces: list[str]
    counts: tuple[int, int, int, int, int]
    fds: int
    rss_kb: int


def _rss_kb() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise AssertionError("no VmRSS in /proc/self/status")


def _snapshot(app: Application) -> Snapshot:
    gc.collect()
    s = app.blackboard.statistics()
    return Snapshot(
        threads=sorted(t.name for t in threading.enumerate()),
        interfaces=sorted(i.uid for i in app.blackboard.list_all()),
        counts=(s.interfaces, s.writers, s.readers, s.listeners, s.observers),
        fds=len(os.listdir("/proc/self/fd")),
        rss_kb=_rss_kb(),
    )


@pytest.fixture
def served() -> Iterator[tuple[Application, RemoteBlackBoard]]:
    """The serving application (stable plugin loaded) and a remote client connected to it."""
    port = _free_port()
    cfg = _config(port)
    app = Application(cfg)
    remote: RemoteBlackBoard | None = None
    try:
        app.plugin_manager.register("soak_stable", StablePlugin)
        app.plugin_manager.register("soak_churn", ChurnPlugin)
        app.start()
        assert app.network is not None and app.network.is_running()
        app.plugin_manager.load("soak_stable")
        remote = RemoteBlackBoard(f"tcp/127.0.0.1:{port}", INSTANCE, timeout=10.0)
        yield app, remote
    finally:
        if remote is not None:
            remote.close()
        app.stop()


def _cycle(app: Application) -> None:
    pm = app.plugin_manager
    pm.load("soak_churn")
    assert pm.is_loaded("soak_churn")
    pm.unload("soak_churn")
    assert not pm.is_loaded("soak_churn")


@pytest.mark.timeout(120)
def test_load_unload_churn_leaks_nothing(served: tuple[Application, RemoteBlackBoard]) -> None:
    app, remote = served
    assert app.mainloop.executor_name == "threaded"
    reader = remote.open_for_reading(TI, STABLE_ID)
    assert isinstance(reader, TI)

    def remote_value() -> int:
        reader.read()
        value: int = reader.test_int
        return value

    assert wait_until(lambda: remote_value() > 0, 10.0), "remote reader sees no data"

    for _ in range(WARMUP_CYCLES):
        _cycle(app)
    time.sleep(0.5)
    before = _snapshot(app)

    # The churn plugin really runs while loaded: its threads write, read and listen.
    app.plugin_manager.load("soak_churn")
    churn = [t for t in app.plugin_manager.threads_of("soak_churn") if isinstance(t, ChurnThread)]
    assert len(churn) == 3
    assert wait_until(lambda: all(t.out.test_int > 3 for t in churn), 5.0)
    assert wait_until(lambda: churn[1].listener.changes > 0, 5.0)
    assert len(app.blackboard.list("TestInterface", "Soak-*")) == 3
    app.plugin_manager.unload("soak_churn")
    assert app.blackboard.list("TestInterface", "Soak-*") == []

    cycles = 0
    rss_samples: list[int] = []
    seen = [remote_value()]
    start = time.monotonic()
    while cycles < SOAK_CYCLES and time.monotonic() - start < SOAK_SECONDS:
        _cycle(app)
        cycles += 1
        if cycles % 5 == 0:
            assert reader.is_valid(), f"remote reader invalid after {cycles} cycles"
            seen.append(remote_value())
            rss_samples.append(_rss_kb())
    assert cycles >= 20, f"only {cycles} load/unload cycles ran"

    time.sleep(1.0)
    after = _snapshot(app)
    report = (
        f"cycles={cycles} threads {len(before.threads)}->{len(after.threads)} "
        f"interfaces {len(before.interfaces)}->{len(after.interfaces)} "
        f"counts {before.counts}->{after.counts} fds {before.fds}->{after.fds} "
        f"rss {before.rss_kb}->{after.rss_kb} kB"
    )
    print(report)

    assert after.threads == before.threads, report
    assert after.interfaces == before.interfaces, report
    assert app.blackboard.list("TestInterface", "Soak-*") == []
    assert after.counts == before.counts, report
    assert after.fds <= before.fds + FD_SLACK, report
    half = len(rss_samples) // 2
    first, second = rss_samples[:half], rss_samples[half:]
    trend = max(second) - max(first)
    print(f"rss trend (max of 2nd half - max of 1st half): {trend} kB")
    assert trend < RSS_TREND_SLACK_KB, f"{report}; rss trend {trend} kB"
    assert after.rss_kb - before.rss_kb < RSS_TREND_SLACK_KB, report

    # The remote reader stayed valid and kept seeing fresh data throughout and at the end.
    assert all(b >= a for a, b in itertools.pairwise(seen)), seen
    assert seen[-1] > seen[0], seen
    assert reader.is_valid()
    last = remote_value()
    assert wait_until(lambda: remote_value() > last, 5.0), "remote reader sees no fresh data"
    assert remote.is_alive()
