"""Fixtures of the aspect tests: applications that are stopped, and a thread-leak check."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.testing import wait_until

#: Host values every test application gets unless the test gives its own.
GENEROUS: dict[str, Any] = {"/fawkes/mainapp/max_thread_time": 10_000_000}


@pytest.fixture(autouse=True)
def _no_thread_left() -> Iterator[None]:
    """Every Python thread a test started has ended (soon) after it."""
    before = set(threading.enumerate())
    yield

    def leftovers() -> list[str]:
        return [t.name for t in threading.enumerate() if t not in before and t.is_alive()]

    assert wait_until(lambda: not leftovers(), 5.0), f"threads left running: {leftovers()}"


@pytest.fixture
def make_app() -> Iterator[Callable[..., Application]]:
    """Makes applications from host config values; stops them after the test.

    ``max_thread_time`` is 10 s unless a test sets it: on a loaded machine a hook may take
    longer than the default 66 ms, and the tests that count loops must not see a skip.
    """
    apps: list[Application] = []

    def make(values: Mapping[str, Any] | None = None) -> Application:
        cfg = Configuration()
        for path, value in {**GENEROUS, **(values or {})}.items():
            cfg.set_value(path, value)
        app = Application(cfg)
        apps.append(app)
        return app

    yield make
    for app in reversed(apps):
        app.stop()
