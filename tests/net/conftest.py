"""Network tests run with a runtime dir of their own (local Zenoh sockets, control sockets).

The local endpoint of an instance is a Unix socket in ``$XDG_RUNTIME_DIR/fawkes``; a private
directory keeps these tests' instances apart from anything else running on the machine.
Subprocesses inherit it.
"""

import os
import shutil
import tempfile
from collections.abc import Iterator

import pytest


@pytest.fixture(scope="session", autouse=True)
def private_runtime_dir() -> Iterator[str]:
    """``XDG_RUNTIME_DIR`` set to a fresh 0700 directory for the whole session."""
    old = os.environ.get("XDG_RUNTIME_DIR")
    d = tempfile.mkdtemp(prefix="fk-rt-")
    os.environ["XDG_RUNTIME_DIR"] = d
    yield d
    if old is None:
        os.environ.pop("XDG_RUNTIME_DIR", None)
    else:
        os.environ["XDG_RUNTIME_DIR"] = old
    shutil.rmtree(d, ignore_errors=True)
