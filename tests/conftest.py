"""Suite-wide fixtures: every test starts with the interface registry as it found it.

The registry is a process-wide table of types; a test that registers a class or adds an XML
path must not change what later tests resolve by name.
"""

from collections.abc import Iterator

import pytest

from fawkes.interface import registry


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
