"""Fixtures of the plugin tests (SPEC §10): applications, plugin dirs, module hygiene."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from fawkes import Application
from fawkes.config import Configuration

from ._support import Journal


@pytest.fixture(autouse=True)
def _forget_plugin_modules() -> Iterator[None]:
    """Drop modules imported from temporary plugin dirs, so tests do not see each other's."""
    before = set(sys.modules)
    yield
    for name in set(sys.modules) - before:
        if name.startswith(("fawkes_plugin_", "tmp_ep_")):
            del sys.modules[name]


@pytest.fixture
def journal() -> Journal:
    return Journal()


@pytest.fixture
def make_app() -> Iterator[Callable[..., Application]]:
    """Makes applications (optionally on a given Configuration) and stops them afterwards."""
    apps: list[Application] = []

    def make(config: Configuration | None = None) -> Application:
        app = Application(config)
        apps.append(app)
        return app

    yield make
    for app in reversed(apps):
        app.stop()


@pytest.fixture
def app(make_app: Callable[..., Application]) -> Application:
    return make_app()


@pytest.fixture
def plugin_dir(tmp_path: Path) -> Path:
    d = tmp_path / "plugins"
    d.mkdir()
    return d


@pytest.fixture
def dir_app(make_app: Callable[..., Application], plugin_dir: Path) -> Application:
    """An application whose ``/fawkes/plugins/paths`` is ``plugin_dir``."""
    config = Configuration()
    config.set_strings("/fawkes/plugins/paths", [str(plugin_dir)])
    return make_app(config)
