"""A large listing pauses the cyclic GC while it builds, and restores it (SPEC §23 P10).

``list_all()``/``list()`` of thousands of interfaces build with the GC paused (one young
collection afterwards instead of dozens during the build). These tests pin that the GC's
state is what it was before, also when the GC was off and when the build fails, that small
listings leave it alone, and that the snapshot rule holds for a large listing.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from typing import Any

import pytest

import fawkes.blackboard.local as local_module
from fawkes.blackboard import LocalBlackBoard
from fawkes.interface import Interface, field


class CountInterface(Interface):
    """One int field."""

    n: int = field("int32", "a count")


@pytest.fixture
def big() -> Iterator[tuple[LocalBlackBoard, list[Any]]]:
    bb = LocalBlackBoard()
    writers: list[Any] = [
        bb.open_for_writing(CountInterface, f"i{k:05d}", owner="w")
        for k in range(local_module._GC_BATCH + 10)
    ]
    yield bb, writers
    bb.close_all()


def test_gc_paused_during_a_large_build_and_on_again(
    big: tuple[LocalBlackBoard, list[Any]], monkeypatch: pytest.MonkeyPatch
) -> None:
    bb, _ = big
    seen: list[bool] = []
    real = LocalBlackBoard._infos

    def spy(self: LocalBlackBoard, positions: Any) -> Any:
        seen.append(gc.isenabled())
        return real(self, positions)

    monkeypatch.setattr(LocalBlackBoard, "_infos", spy)
    assert gc.isenabled()
    assert len(bb.list_all()) == len(big[1])
    assert len(bb.list("CountInterface", "i*")) == len(big[1])
    assert seen == [False, False]
    assert gc.isenabled()
    # a small listing: the GC stays on
    assert len(bb.list("CountInterface", "i0000?")) == 10
    assert seen[-1] is True


def test_gc_off_stays_off_and_a_failed_build_restores(
    big: tuple[LocalBlackBoard, list[Any]], monkeypatch: pytest.MonkeyPatch
) -> None:
    bb, _ = big
    gc.disable()
    try:
        bb.list_all()
        assert not gc.isenabled()
    finally:
        gc.enable()

    def broken(self: LocalBlackBoard, positions: Any) -> Any:
        raise RuntimeError("build failed")

    monkeypatch.setattr(LocalBlackBoard, "_infos", broken)
    with pytest.raises(RuntimeError, match="build failed"):
        bb.list_all()
    assert gc.isenabled()


def test_large_listing_is_a_snapshot(big: tuple[LocalBlackBoard, list[Any]]) -> None:
    bb, writers = big
    first = bb.list_all()
    stamps = [i.timestamp for i in first]
    for k, w in enumerate(writers):
        w.n = k + 1
        w.write()
    second = bb.list_all()
    assert [i.timestamp for i in first] == stamps  # the old listing did not change
    assert all(a is not b for a, b in zip(first, second, strict=True))
    assert all(not b.timestamp.is_zero() for b in second)
    third = bb.list_all()  # nothing written since: the same entries again
    assert all(a is b for a, b in zip(second, third, strict=True))
