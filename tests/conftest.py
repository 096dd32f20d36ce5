"""Suite-wide fixtures.

- Every test starts with the interface registry as it found it: the registry is a
  process-wide table of types, and a test that registers a class or adds an XML path must
  not change what later tests resolve by name.
- Property tests (hypothesis) are derandomized when ``CI`` is set.
- A test of a slow kind (``soak``, ``browser``, ``multiprocess``, ``bench``) is also ``slow``:
  ``pytest -m "not slow"`` (``make test-quick``) leaves them out.
- ``make_app`` makes applications from host config values and stops them after the test;
  ``no_thread_left`` checks that every Python thread a test started has ended (the app,
  aspect and main-loop tests use it for all their tests).
"""

import os
import threading
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import pytest
from hypothesis import settings

from _markers import mark_slow_kinds
from fawkes import Application
from fawkes.config import Configuration
from fawkes.interface import registry
from fawkes.testing import wait_until

# CI runs the property tests derandomized (the same examples every run: a failure there is a
# regression, never luck); developers' runs explore new examples each time.
settings.register_profile("ci", derandomize=True, database=None)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.hookimpl(tryfirst=True)  # before ``-m`` deselects by marker
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark every test of a slow kind ``slow`` as well (see ``tests/_markers.py``)."""
    mark_slow_kinds(items)


#: Host values every ``make_app`` application gets unless the test gives its own: on a
#: loaded machine a hook may take longer than the default 66 ms, and the tests that count
#: loops must not see a skip.
GENEROUS: dict[str, Any] = {"/fawkes/mainapp/max_thread_time": 10_000_000}


@pytest.fixture
def no_thread_left() -> Iterator[None]:
    """Every Python thread the test started has ended (soon) after it."""
    before = set(threading.enumerate())
    yield

    def leftovers() -> list[str]:
        return [t.name for t in threading.enumerate() if t not in before and t.is_alive()]

    assert wait_until(lambda: not leftovers(), 5.0), f"threads left running: {leftovers()}"


@pytest.fixture
def make_app() -> Iterator[Callable[..., Application]]:
    """Makes applications from host config values (``max_thread_time`` 10 s unless given)."""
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


@pytest.fixture(autouse=True)
def _restore_interface_registry() -> Iterator[None]:
    saved = (
        dict(registry._registered),
        dict(registry._from_paths),
        list(registry._paths),
    )
    yield
    with registry._lock:
        registry._registered.clear()
        registry._registered.update(saved[0])
        registry._from_paths.clear()
        registry._from_paths.update(saved[1])
        registry._paths[:] = saved[2]
