"""The slow kinds of tests and the rule that each of them is ``slow`` too.

``pytest -m "not slow"`` (``make test-quick``) is the quick inner loop; ``make test`` runs
everything. A test is of a slow kind when it carries one of :data:`SLOW_KINDS` as a marker
(usually as the module's ``pytestmark``); ``tests/conftest.py`` applies :func:`mark_slow_kinds`
to the collected items before ``-m`` selects.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

import pytest

#: Markers of the slow kinds: a bounded soak run, Chromium, other processes, the benchmarks.
SLOW_KINDS = ("soak", "browser", "multiprocess", "bench")


class _Markable(Protocol):
    def get_closest_marker(self, name: str) -> object | None: ...

    def add_marker(self, marker: pytest.MarkDecorator) -> None: ...


def mark_slow_kinds(items: Iterable[_Markable]) -> None:
    """Add the ``slow`` marker to every item of a slow kind that lacks it."""
    for item in items:
        if item.get_closest_marker("slow") is None and any(
            item.get_closest_marker(kind) is not None for kind in SLOW_KINDS
        ):
            item.add_marker(pytest.mark.slow)
