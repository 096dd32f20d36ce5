"""Tests of fawkes.core.SyncPoint and SyncPointManager (§8)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import pytest

from fawkes.core import (
    WAIT_FOR_ALL,
    WAIT_FOR_ONE,
    SyncPoint,
    SyncPointManager,
    SyncPointStatistics,
)
from fawkes.errors import (
    SyncPointAlreadyRegisteredError,
    SyncPointError,
    SyncPointInvalidComponentError,
    SyncPointInvalidIdentifierError,
    SyncPointMultipleWaitCallsError,
    SyncPointNotRegisteredError,
    SyncPointReleasedByOwnerError,
    SyncPointTimeoutError,
)

WAIT = 5.0


def wait_until(predicate: Callable[[], bool], timeout: float = WAIT) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.001)
    return predicate()


class Runner:
    """Runs callables in Python threads, keeps their exceptions, joins them all."""

    def __init__(self) -> None:
        self.threads: list[threading.Thread] = []
        self.errors: list[BaseException] = []

    def run(self, fn: Callable[[], None], name: str) -> threading.Thread:
        def target() -> None:
            try:
                fn()
            except BaseException as e:
                self.errors.append(e)

        t = threading.Thread(target=target, name=name, daemon=True)
        self.threads.append(t)
        t.start()
        return t


@pytest.fixture
def runner() -> Iterator[Runner]:
    r = Runner()
    yield r
    for t in r.threads:
        t.join(WAIT)
    assert not [t for t in r.threads if t.is_alive()]


@pytest.fixture
def mgr() -> SyncPointManager:
    return SyncPointManager()


@pytest.mark.parametrize("bad", ["", "a", "a/b", "/a/", "/a//b", "//"])
def test_invalid_identifiers_are_rejected(mgr: SyncPointManager, bad: str) -> None:
    with pytest.raises(SyncPointInvalidIdentifierError) as info:
        mgr.get_syncpoint("c", bad)
    assert info.value.syncpoint == bad
    assert isinstance(info.value, SyncPointError)


def test_root_is_valid_and_has_no_parent(mgr: SyncPointManager) -> None:
    root = mgr.get_syncpoint("c", "/")
    assert root.get_identifier() == "/" and root.parent is None


def test_getting_a_child_creates_and_links_the_parents(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("comp", "/a/b/c")
    ids = [s.get_identifier() for s in mgr.get_syncpoints()]
    assert ids == ["/", "/a", "/a/b", "/a/b/c"]
    assert sp.parent is not None and sp.parent.get_identifier() == "/a/b"
    assert sp.parent.parent is not None and sp.parent.parent.get_identifier() == "/a"
    assert sp.parent.parent.parent is not None and sp.parent.parent.parent.identifier == "/"
    # the same object is shared, parents are watched by the holder of the child
    other = mgr.get_syncpoint("other", "/a/b")
    assert other is sp.parent
    assert other.get_watchers() == {"comp", "other"}
    assert sp.get_watchers() == {"comp"}
    a = other.parent
    assert a is not None and mgr.get_syncpoint("other", "/") is a.parent


def test_wait_for_all_with_two_emitters_in_threads(mgr: SyncPointManager, runner: Runner) -> None:
    sp = mgr.get_syncpoint("waiter", "/sensors")
    for e in ("e1", "e2"):
        mgr.get_syncpoint(e, "/sensors").register_emitter(e)
    assert sp.get_emitters() == {"e1", "e2"}
    returned = threading.Event()

    def wait() -> None:
        sp.wait("waiter", WAIT_FOR_ALL, timeout=WAIT)
        returned.set()

    runner.run(wait, "waiter")
    assert wait_until(lambda: sp.is_waiting("waiter"))
    runner.run(lambda: sp.emit("e1"), "e1").join(WAIT)
    assert not returned.wait(0.05)  # e2 still missing
    assert sp.is_waiting("waiter")
    runner.run(lambda: sp.emit("e2"), "e2")
    assert returned.wait(WAIT)
    assert not runner.errors


def test_wait_for_all_counts_only_emits_since_the_wait_started(
    mgr: SyncPointManager, runner: Runner
) -> None:
    sp = mgr.get_syncpoint("w", "/x")
    mgr.get_syncpoint("e", "/x").register_emitter("e")
    sp.emit("e")  # before the wait: does not count
    with pytest.raises(SyncPointTimeoutError):
        sp.wait("w", SyncPoint.WAIT_FOR_ALL, timeout=0.05)
    runner.run(lambda: sp.wait("w", WAIT_FOR_ALL, timeout=WAIT), "w")
    assert wait_until(lambda: sp.is_waiting("w"))
    sp.emit("e")
    runner.threads[0].join(WAIT)
    assert not runner.errors


def test_wait_for_one_returns_at_next_emit(mgr: SyncPointManager, runner: Runner) -> None:
    sp = mgr.get_syncpoint("w", "/one")
    for e in ("e1", "e2"):
        mgr.get_syncpoint(e, "/one").register_emitter(e)
    returned = threading.Event()

    def wait() -> None:
        sp.wait("w", WAIT_FOR_ONE, timeout=WAIT)
        returned.set()

    runner.run(wait, "w")
    assert wait_until(lambda: sp.is_waiting("w"))
    assert not returned.is_set()
    sp.emit("e2")
    assert returned.wait(WAIT)
    assert not runner.errors


def test_wait_for_all_without_emitters_returns_at_once(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("w", "/empty")
    sp.wait("w", WAIT_FOR_ALL, timeout=WAIT)
    sp.wait_for_all("w")  # no timeout: would hang if it waited
    assert sp.statistics().waits == 2 and not sp.is_waiting("w")


def test_timeout_names_late_emitters(mgr: SyncPointManager, runner: Runner) -> None:
    sp = mgr.get_syncpoint("w", "/late")
    for e in ("fast", "slow", "slower"):
        mgr.get_syncpoint(e, "/late").register_emitter(e)
    errors: list[SyncPointTimeoutError] = []

    def wait() -> None:
        try:
            sp.wait("w", WAIT_FOR_ALL, timeout=0.3)
        except SyncPointTimeoutError as e:
            errors.append(e)

    t = runner.run(wait, "w")
    assert wait_until(lambda: sp.is_waiting("w"))
    sp.emit("fast")
    t.join(WAIT)
    assert len(errors) == 1
    err = errors[0]
    assert err.late_emitters == ("slow", "slower")
    assert err.syncpoint == "/late" and err.component == "w"
    assert "slow" in str(err) and "/late" in str(err)
    assert not sp.is_waiting("w")  # released: may wait again
    stats = sp.statistics()
    assert stats.timeouts == 1 and stats.waits == 1


def test_wait_for_one_timeout_names_all_emitters(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("w", "/quiet")
    mgr.get_syncpoint("e", "/quiet").register_emitter("e")
    with pytest.raises(SyncPointTimeoutError) as info:
        sp.wait("w", WAIT_FOR_ONE, timeout=0.05)
    assert info.value.late_emitters == ("e",)


def test_parent_receives_childs_emit(mgr: SyncPointManager, runner: Runner) -> None:
    child = mgr.get_syncpoint("laser", "/sensors/laser")
    child.register_emitter("laser")
    parent = mgr.get_syncpoint("fusion", "/sensors")
    root = mgr.get_syncpoint("observer", "/")
    assert parent.get_emitters() == {"laser"}  # an emitter of a child emits the parent
    assert root.get_emitters() == {"laser"}
    runner.run(lambda: parent.wait("fusion", WAIT_FOR_ALL, timeout=WAIT), "fusion")
    runner.run(lambda: root.wait("observer", WAIT_FOR_ONE, timeout=WAIT), "observer")
    assert wait_until(lambda: parent.is_waiting("fusion") and root.is_waiting("observer"))
    child.emit("laser")
    for t in runner.threads:
        t.join(WAIT)
    assert not runner.errors
    assert parent.statistics().emits == 1 and root.statistics().emits == 1


def test_emitter_registered_on_two_children_counts_once_per_parent(
    mgr: SyncPointManager,
) -> None:
    a = mgr.get_syncpoint("e", "/p/a")
    b = mgr.get_syncpoint("e", "/p/b")
    a.register_emitter("e")
    b.register_emitter("e")
    parent = a.parent
    assert parent is not None and parent.get_emitters() == {"e"}
    a.unregister_emitter("e")
    assert parent.get_emitters() == {"e"}  # still registered through /p/b
    b.unregister_emitter("e")
    assert parent.get_emitters() == frozenset()


def test_unregistering_releases_a_wait_for_all(mgr: SyncPointManager, runner: Runner) -> None:
    sp = mgr.get_syncpoint("w", "/u")
    e_sp = mgr.get_syncpoint("e", "/u")
    e_sp.register_emitter("e")
    runner.run(lambda: sp.wait("w", WAIT_FOR_ALL, timeout=WAIT), "w")
    assert wait_until(lambda: sp.is_waiting("w"))
    sp.unregister_emitter("e")
    runner.threads[0].join(WAIT)
    assert not runner.errors


def test_release_unregisters_and_frees(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("e", "/r/s")
    sp.register_emitter("e")
    mgr.release_syncpoint("e", sp)
    assert sp.get_emitters() == frozenset() and sp.get_watchers() == frozenset()
    assert sp.parent is not None and sp.parent.get_watchers() == frozenset()
    assert mgr.get_syncpoint("e", "/r/s") is sp  # can be got again


# --------------------------------------------------------------------------- misuse


def test_emit_without_registering(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("c", "/m")
    with pytest.raises(SyncPointNotRegisteredError) as info:
        sp.emit("c")
    assert info.value.component == "c" and info.value.syncpoint == "/m"


def test_register_twice(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("c", "/m")
    sp.register_emitter("c")
    with pytest.raises(SyncPointAlreadyRegisteredError):
        sp.register_emitter("c")


def test_get_twice_by_the_same_component(mgr: SyncPointManager) -> None:
    mgr.get_syncpoint("c", "/m")
    with pytest.raises(SyncPointAlreadyRegisteredError):
        mgr.get_syncpoint("c", "/m")


def test_unregister_a_non_emitter(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("c", "/m")
    with pytest.raises(SyncPointNotRegisteredError):
        sp.unregister_emitter("c")


def test_use_without_holding(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("c", "/m")
    with pytest.raises(SyncPointNotRegisteredError):
        sp.wait("stranger", WAIT_FOR_ONE, timeout=0.01)
    with pytest.raises(SyncPointNotRegisteredError):
        sp.register_emitter("stranger")


def test_waiting_twice_concurrently(mgr: SyncPointManager, runner: Runner) -> None:
    sp = mgr.get_syncpoint("w", "/m")
    mgr.get_syncpoint("e", "/m").register_emitter("e")
    runner.run(lambda: sp.wait("w", WAIT_FOR_ONE, timeout=WAIT), "w")
    assert wait_until(lambda: sp.is_waiting("w"))
    with pytest.raises(SyncPointMultipleWaitCallsError):
        sp.wait("w", WAIT_FOR_ALL, timeout=WAIT)
    sp.emit("e")
    runner.threads[0].join(WAIT)
    assert not runner.errors


def test_release_of_a_syncpoint_not_held(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("c", "/m/n")
    with pytest.raises(SyncPointReleasedByOwnerError):
        mgr.release_syncpoint("other", sp)
    parent = sp.parent
    assert parent is not None
    with pytest.raises(SyncPointReleasedByOwnerError):
        mgr.release_syncpoint("c", parent)  # only watched through the child, not held
    mgr.release_syncpoint("c", sp)
    with pytest.raises(SyncPointReleasedByOwnerError):
        mgr.release_syncpoint("c", sp)  # twice
    with pytest.raises(SyncPointReleasedByOwnerError):
        SyncPointManager().release_syncpoint("c", sp)  # other manager


def test_invalid_component(mgr: SyncPointManager) -> None:
    with pytest.raises(SyncPointInvalidComponentError):
        mgr.get_syncpoint("", "/m")


def test_invalid_wait_type(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("c", "/m")
    with pytest.raises(TypeError):
        sp.wait("c", "all")  # type: ignore[arg-type]


def test_statistics(mgr: SyncPointManager) -> None:
    sp = mgr.get_syncpoint("c", "/st")
    sp.register_emitter("c")
    sp.emit("c")
    sp.emit("c")
    stats = {s.identifier: s for s in mgr.statistics()}
    assert stats["/st"] == SyncPointStatistics("/st", 2, 0, 0, 0.0, 0.0, 0.0)
    assert stats["/"].emits == 2
