"""The blackboard conformance tests, run against the shared-memory backend.

The ``bb`` fixture here is a :class:`SharedMemoryBlackBoard` connected to a
:class:`SharedMemoryHost` over a fresh ``LocalBlackBoard`` in this process: every instance a
test opens lives in the worker-side blackboard, every one has its main-side proxy, and data
goes through a shared-memory segment. The test modules beside this file import the local
blackboard's test functions, so the same assertions run unchanged.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from fawkes.blackboard import LocalBlackBoard
from fawkes.blackboard._shm_block import list_segments
from fawkes.blackboard._shm_host import SharedMemoryHost
from fawkes.blackboard.shm import SharedMemoryBlackBoard


@pytest.fixture
def main_bb() -> Iterator[LocalBlackBoard]:
    board = LocalBlackBoard()
    yield board
    board.close_all()


@pytest.fixture
def host(main_bb: LocalBlackBoard, tmp_path: Path) -> Iterator[SharedMemoryHost]:
    h = SharedMemoryHost(main_bb, tmp_path / "rt")
    yield h
    h.close()


@pytest.fixture
def bb(host: SharedMemoryHost, main_bb: LocalBlackBoard) -> Iterator[SharedMemoryBlackBoard]:
    """A worker-side blackboard (in this process) on a fresh host; leaks are checked after."""
    before = set(list_segments(os.getpid()))
    board = SharedMemoryBlackBoard.connect(host.accept_worker("conformance"))
    yield board
    board.shutdown()
    host.worker_gone("conformance")
    assert main_bb.list_all() == []
    assert set(list_segments(os.getpid())) <= before


#: Local-blackboard tests that check that backend's internals or rely on patching code the
#: main-side blackboard of this in-process setup shares; what they stand for is tested for
#: the shared-memory backend in ``tests/blackboard/test_shm_process.py`` and below.
NOT_FOR_SHM = {
    "test_interface_info_is_a_named_record": (
        "checks that the local blackboard reuses the cached InterfaceInfo object; the "
        "shared-memory backend builds its listing from the main process's reply"
    ),
    "test_open_close_churn_without_listing_keeps_no_destroyed_record": (
        "inspects LocalBlackBoard._added, a private list the shared-memory backend lacks"
    ),
    "test_open_multiple_for_reading_is_all_or_nothing": (
        "patches InstanceBinding.open, which in this one-process setup also breaks the main "
        "side's proxy opens; the rollback is tested in test_shm_backend.py"
    ),
}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    here = Path(__file__).parent
    for item in items:
        reason = NOT_FOR_SHM.get(getattr(item, "originalname", item.name))
        if reason is not None and Path(str(item.fspath)).parent == here:
            item.add_marker(pytest.mark.skip(reason=reason))
