"""Fixtures of the web view tests: a running Application with the webview plugin."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.testing import wait_until

from ._fakes import TEST_PLUGINS

TOKEN = "test-token-0123456789"


@dataclass
class Running:
    """A started Application with the web view loaded."""

    app: Application
    thread: Any
    url: str
    token: str

    @property
    def auth(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.token}"}


@pytest.fixture(autouse=True, scope="session")
def _private_state_dir(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Token files go to a temporary state dir, never to the user's ~/.local/state."""
    mp = pytest.MonkeyPatch()
    mp.setenv("XDG_STATE_HOME", str(tmp_path_factory.mktemp("state")))
    try:
        yield
    finally:
        mp.undo()


@pytest.fixture(autouse=True)
def _no_thread_left() -> Iterator[None]:
    """Every Python thread a test started has ended (soon) after it."""
    before = set(threading.enumerate())
    yield

    def leftovers() -> list[str]:
        return [t.name for t in threading.enumerate() if t not in before and t.is_alive()]

    assert wait_until(lambda: not leftovers(), 10.0), f"threads left running: {leftovers()}"


def start_app(
    plugins: str = "webview",
    token: str = TOKEN,
    settings: dict[str, tuple[Any, str]] | None = None,
    capture_log: bool = False,
) -> Running:
    """An Application with the test plugins registered and ``plugins`` loaded.

    ``settings`` are more config values (path -> (value, type)); an empty ``token`` uses the
    instance's stored token.
    """
    cfg = Configuration()
    cfg.set_value("/webview/port", 0, "uint")
    cfg.set_value("/webview/token", token, "string")
    for path, (value, kind) in (settings or {}).items():
        cfg.set_value(path, value, kind)
    app = Application(cfg, capture_log=capture_log)
    for name, cls in TEST_PLUGINS.items():
        app.plugin_manager.register(name, cls)
    app.start()
    try:
        app.plugin_manager.load(plugins)
    except BaseException:
        app.stop()
        raise
    thread = app.plugin_manager.threads_of("webview")[0]
    return Running(app, thread, thread.url, token)


@pytest.fixture
def running() -> Iterator[Running]:
    """The web view with the fake demo robot."""
    r = start_app("fakedemo,webview")
    try:
        yield r
    finally:
        r.app.stop()
