"""Fixtures of the main-loop tests: a journal of runs, and a thread-leak check (``make_app``
is in tests/conftest.py)."""

from __future__ import annotations

import pytest

from ._support import Journal


@pytest.fixture(autouse=True)
def _no_thread_left(no_thread_left: None) -> None:
    """Every test of this directory checks that it leaves no thread running."""


@pytest.fixture
def journal() -> Journal:
    return Journal()
