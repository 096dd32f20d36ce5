"""The blackboard core: replaceable block storage, its capacity, the shared ABC methods."""

from __future__ import annotations

import pytest

from fawkes.blackboard import BlackBoard, BlackBoardCore, HeapStorage, LocalBlackBoard
from fawkes.blackboard.core import Block, resolve_type
from fawkes.errors import BlackBoardOutOfMemoryError, InterfaceNotFoundError
from fawkes.interface import Interface


class _RecordingStorage:
    """A storage that hands out its own blocks and records what it was asked."""

    def __init__(self) -> None:
        self.allocated: list[tuple[str, int]] = []
        self.freed: list[str] = []

    def allocate(self, uid: str, size: int) -> Block:
        self.allocated.append((uid, size))
        return HeapStorage().allocate(uid, size)

    def free(self, uid: str, block: Block) -> None:
        self.freed.append(uid)


def test_blocks_come_from_the_given_storage(test_cls: type[Interface]) -> None:
    storage = _RecordingStorage()
    bb = LocalBlackBoard(storage=storage)
    w = bb.open_for_writing(test_cls, "A")
    r = bb.open_for_reading(test_cls, "A")
    assert storage.allocated == [("TestInterface::A", test_cls.data_size())]
    w.test_int = 5  # type: ignore[attr-defined]
    w.write()
    r.read()
    assert r.test_int == 5  # type: ignore[attr-defined]
    w.close()
    assert storage.freed == []
    r.close()
    assert storage.freed == ["TestInterface::A"]


def test_a_capped_heap_raises_out_of_memory_and_frees_on_destroy(
    test_cls: type[Interface],
) -> None:
    size = test_cls.data_size()
    storage = HeapStorage(capacity=2 * size)
    bb = LocalBlackBoard(storage=storage)
    a = bb.open_for_writing(test_cls, "A")
    bb.open_for_writing(test_cls, "B")
    with pytest.raises(BlackBoardOutOfMemoryError) as err:
        bb.open_for_reading(test_cls, "C")
    assert err.value.uid == "TestInterface::C"
    assert "TestInterface::C" in str(err.value)
    assert [i.uid for i in bb.list_all()] == ["TestInterface::A", "TestInterface::B"]
    a.close()
    assert storage.used == size
    bb.open_for_reading(test_cls, "C")  # room again
    bb.close_all()
    assert storage.used == 0


def test_heap_storage_rejects_a_negative_capacity() -> None:
    with pytest.raises(ValueError, match="capacity"):
        HeapStorage(capacity=-1)


def test_resolve_type_names_classes_and_rejects_the_rest(test_cls: type[Interface]) -> None:
    assert resolve_type(test_cls) is test_cls
    with pytest.raises(InterfaceNotFoundError):
        resolve_type("NoSuchTypeAnywhere")
    with pytest.raises(TypeError, match="expected an interface class"):
        resolve_type(42)  # type: ignore[arg-type]


def test_close_all_and_shutdown_are_part_of_every_blackboard(test_cls: type[Interface]) -> None:
    bb: BlackBoard = LocalBlackBoard()
    assert isinstance(bb, BlackBoardCore)
    w = bb.open_for_writing(test_cls, "A")
    bb.shutdown()  # a local blackboard has no connection: instances stay open
    assert w.is_valid()
    view = bb.with_owner("someone")
    view.close_all()  # a view owns nothing
    assert w.is_valid()
    bb.close_all()
    assert not w.is_valid() and bb.list_all() == []
