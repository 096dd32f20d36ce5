"""Helpers of the network security tests: a private runtime dir, served applications.

Everything stays on 127.0.0.1 and Unix sockets, multicast scouting off, bounded waits.
"""

from __future__ import annotations

import os
import shutil
import socket
import tempfile
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from fawkes.app import Application
from fawkes.config import Configuration


@pytest.fixture(scope="module", autouse=True)
def private_runtime_dir() -> Iterator[str]:
    """``XDG_RUNTIME_DIR`` set to a fresh directory for the module (local sockets live there)."""
    old = os.environ.get("XDG_RUNTIME_DIR")
    d = tempfile.mkdtemp(prefix="fk-sec-")
    os.environ["XDG_RUNTIME_DIR"] = d
    yield d
    if old is None:
        os.environ.pop("XDG_RUNTIME_DIR", None)
    else:
        os.environ["XDG_RUNTIME_DIR"] = old
    shutil.rmtree(d, ignore_errors=True)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def wait_until(pred: Callable[[], object], timeout: float = 3.0, step: float = 0.01) -> bool:
    """Poll ``pred`` until it is true or ``timeout`` passed; the last result as bool."""
    deadline = time.monotonic() + timeout
    while True:
        if pred():
            return True
        if time.monotonic() >= deadline:
            return bool(pred())
        time.sleep(step)


def app_with(name: str, listen: list[str], **values: Any) -> Application:
    """A started application with the network on ``listen`` (plus ``values``)."""
    cfg = Configuration()
    cfg.set_value("/fawkes/instance_name", name)
    cfg.set_value("/fawkes/network/enable", True)
    cfg.set_value("/fawkes/network/listen", listen)
    cfg.set_value("/fawkes/logging/targets", ["cache"])
    cfg.set_value("/fawkes/mainapp/desired_loop_time", 10000)
    for path, value in values.items():
        cfg.set_value(path, value)
    app = Application(cfg)
    app.start()
    assert app.network is not None and app.network.is_running(), app.network
    return app
