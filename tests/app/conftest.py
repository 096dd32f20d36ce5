"""Fixtures of the Application tests: ``make_app`` (tests/conftest.py) and a thread-leak check."""

import pytest


@pytest.fixture(autouse=True)
def _no_thread_left(no_thread_left: None) -> None:
    """Every test of this directory checks that it leaves no thread running."""
