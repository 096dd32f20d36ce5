"""Fixtures of the Fawkes network protocol tests: the corpus XML and a thread-leak check."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import pytest

from fawkes.interface import registry

from ._recordings import INTERFACES

_TEST_HASH = bytes.fromhex("e4e201a9c8878d3da3abc9cdf30f5a33")


@pytest.fixture(autouse=True)
def corpus_interfaces() -> None:
    """Resolve interface types from the C++ XML corpus, so hashes match the recordings.

    Loaded once; again only if another test reset the registry meanwhile.
    """
    if not INTERFACES.is_dir():
        return  # the modules that need the corpus skip themselves
    cls = registry.resolve("TestInterface")
    if cls is None or cls.hash() != _TEST_HASH or INTERFACES not in registry.paths():
        registry.add_path(INTERFACES)


@pytest.fixture(autouse=True)
def no_leaked_threads() -> Iterator[None]:
    """Every network thread a test starts must be stopped and joined by its end."""
    before = {t.ident for t in threading.enumerate()}
    yield
    deadline = time.monotonic() + 2.0
    while True:
        left = [
            t.name
            for t in threading.enumerate()
            if t.ident not in before and t.name.startswith("fawkesnet")
        ]
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.01)
    assert not left, f"threads left running: {left}"
