"""``Service``: the one start/stop/join of the framework's background threads."""

from __future__ import annotations

import logging
import queue
import threading

import pytest

from fawkes.core import JOIN_TIMEOUT, Service, ServiceState, ServiceStatistics
from fawkes.errors import ThreadError
from fawkes.testing import wait_until


def test_runs_the_target_in_a_named_daemon_thread() -> None:
    seen: list[tuple[str, bool, bool]] = []

    def target() -> None:
        t = threading.current_thread()
        seen.append((t.name, t.daemon, svc.is_current()))

    svc = Service("svc-test-target", target)
    assert svc.state is ServiceState.NEW
    assert not svc.is_current()
    svc.start()
    assert svc.join()
    assert seen == [("svc-test-target", True, True)]
    assert svc.state is ServiceState.STOPPED
    assert svc.statistics() == ServiceStatistics("svc-test-target", ServiceState.STOPPED, True, 0)


def test_stop_sets_the_flag_wakes_and_joins() -> None:
    jobs: queue.SimpleQueue[int | None] = queue.SimpleQueue()
    done: list[int] = []

    def work() -> None:
        while True:
            job = jobs.get()
            if job is None:
                return
            done.append(job)

    svc = Service("svc-test-queue", work, wake=lambda: jobs.put(None))
    svc.start()
    assert svc.state is ServiceState.RUNNING
    jobs.put(1)
    jobs.put(2)
    assert svc.stop()
    assert done == [1, 2]
    assert svc.stopping
    assert not svc.is_alive()
    assert svc.stop()  # idempotent: the wake is not called again, the join returns at once


def test_loop_sleeps_on_the_stop_flag() -> None:
    rounds: list[int] = []

    class Poller(Service):
        def run(self) -> None:
            while not self.wait(0.001):
                rounds.append(1)
                if len(rounds) > 100_000:
                    return

    svc = Poller("svc-test-poller")
    svc.start()
    assert wait_until(lambda: rounds, 10.0)
    assert svc.stop()
    assert 0 < len(rounds) <= 100_000
    assert svc.state is ServiceState.STOPPED


def test_a_thread_that_would_not_stop_is_logged(caplog: pytest.LogCaptureFixture) -> None:
    release = threading.Event()
    svc = Service("svc-test-stuck", lambda: release.wait(10.0), join_timeout=0.05)
    svc.start()
    try:
        with caplog.at_level(logging.WARNING, logger="fawkes.service"):
            assert not svc.stop()
        assert svc.state is ServiceState.STOPPING
        assert any(
            "svc-test-stuck did not stop within 0.1 s" in r.getMessage() for r in caplog.records
        )
        caplog.clear()
        with caplog.at_level(logging.WARNING, logger="fawkes.service"):
            assert not svc.join(0.01, warn=False)
        assert not caplog.records
    finally:
        release.set()
        assert svc.join(JOIN_TIMEOUT)


def test_a_failing_target_is_logged_and_counted(caplog: pytest.LogCaptureFixture) -> None:
    def boom() -> None:
        raise ValueError("broken on purpose")

    svc = Service("svc-test-fails", boom)
    with caplog.at_level(logging.ERROR, logger="fawkes.service"):
        svc.start()
        assert svc.join()
    assert svc.statistics().failures == 1
    assert svc.state is ServiceState.STOPPED
    assert svc.stopping
    (record,) = [r for r in caplog.records if "svc-test-fails failed" in r.getMessage()]
    assert record.exc_info is not None and record.exc_info[0] is ValueError


def test_join_from_its_own_thread_does_not_wait() -> None:
    answers: list[bool] = []
    svc = Service("svc-test-self", lambda: answers.append(svc.join()))
    svc.start()
    assert svc.join()
    assert answers == [False]


def test_start_twice_and_stop_before_start() -> None:
    svc = Service("svc-test-twice", lambda: None)
    svc.start()
    with pytest.raises(ThreadError, match=r"svc-test-twice.*cannot be started: it is"):
        svc.start()
    assert svc.join()
    never = Service("svc-test-never", lambda: None)
    assert never.join()  # never started: nothing to wait for
    assert never.stop()
    assert never.state is ServiceState.STOPPED
    with pytest.raises(ThreadError, match="stopped"):
        never.start()


def test_bad_arguments_are_named() -> None:
    with pytest.raises(ThreadError, match="needs a name"):
        Service("")
    with pytest.raises(ThreadError, match=r"'svc-x'.*negative"):
        Service("svc-x", join_timeout=-1.0)


def test_non_daemon_on_request() -> None:
    svc = Service("svc-test-nondaemon", lambda: None, daemon=False)
    svc.start()
    assert svc.join()
    assert not svc.statistics().daemon
    assert repr(svc) == "<Service 'svc-test-nondaemon' stopped>"
