"""The slow kinds of tests are ``slow`` too, so ``-m "not slow"`` is the quick inner loop."""

from __future__ import annotations

import pytest

from _markers import SLOW_KINDS, mark_slow_kinds


class _Item:
    """Just the marker interface of a collected pytest item."""

    def __init__(self, *names: str) -> None:
        self.names = list(names)

    def get_closest_marker(self, name: str) -> object | None:
        return name if name in self.names else None

    def add_marker(self, marker: pytest.MarkDecorator) -> None:
        self.names.append(marker.name)


def test_every_slow_kind_implies_slow() -> None:
    items = [_Item(kind) for kind in SLOW_KINDS]
    mark_slow_kinds(items)
    assert [i.names for i in items] == [[kind, "slow"] for kind in SLOW_KINDS]


def test_other_tests_stay_quick_and_slow_is_not_added_twice() -> None:
    plain, slow, both = _Item(), _Item("slow"), _Item("browser", "slow")
    mark_slow_kinds([plain, slow, both])
    assert plain.names == []
    assert slow.names == ["slow"]
    assert both.names == ["browser", "slow"]


def test_the_kinds_are_registered_markers(pytestconfig: pytest.Config) -> None:
    registered = {line.split(":", 1)[0] for line in pytestconfig.getini("markers")}
    assert {"slow", *SLOW_KINDS} <= registered


@pytest.mark.browser
def test_a_marked_test_is_deselected_by_not_slow(request: pytest.FixtureRequest) -> None:
    # Runs only when slow tests are selected; the hook gave it the slow marker.
    assert request.node.get_closest_marker("slow") is not None
