"""Meta plugins from the configuration (SPEC §10): ``/fawkes/meta_plugins/<name>``."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.errors import PluginLoadError

from ._support import Journal, make_plugin


def _app(
    make_app: Callable[..., Application], journal: Journal, metas: dict[str, object]
) -> Application:
    config = Configuration()
    for name, value in metas.items():
        config.set_value(f"/fawkes/meta_plugins/{name}", value)
    app = make_app(config)
    for name in ("a", "b", "c"):
        app.plugin_manager.register(name, make_plugin(name, journal))
    app.plugin_manager.register("bad", make_plugin("bad", journal, fail_init=[0]))
    return app


@pytest.mark.parametrize("value", ["a,b", " a , b ", ["a", "b"]])
def test_meta_plugin_loads_its_members_in_order(
    make_app: Callable[..., Application], journal: Journal, value: object
) -> None:
    app = _app(make_app, journal, {"m": value})
    app.plugin_manager.load("m")
    assert app.plugin_manager.loaded() == ["a", "b", "m"]
    assert app.plugin_manager.is_loaded("m")
    assert journal.who("init") == ["a.0", "b.0"]
    app.plugin_manager.load("m")  # loaded: a no-op
    assert journal.who("init") == ["a.0", "b.0"]


def test_meta_plugin_with_a_loaded_member(
    make_app: Callable[..., Application], journal: Journal
) -> None:
    app = _app(make_app, journal, {"m": "a,b"})
    app.plugin_manager.load("b")
    app.plugin_manager.load("m")
    assert app.plugin_manager.loaded() == ["b", "a", "m"]


def test_a_failing_member_keeps_the_members_before_and_not_the_meta_plugin(
    make_app: Callable[..., Application], journal: Journal
) -> None:
    app = _app(make_app, journal, {"m": "a,bad,c"})
    with pytest.raises(PluginLoadError) as ei:
        app.plugin_manager.load("m")
    assert "bad" in str(ei.value)
    assert app.plugin_manager.loaded() == ["a"]
    assert not app.plugin_manager.is_loaded("m")
    assert "c.0" not in journal.who("init")


def test_unloading_a_member_marks_the_meta_plugin_unloaded(
    make_app: Callable[..., Application], journal: Journal
) -> None:
    app = _app(make_app, journal, {"m": "a,b,c"})
    app.plugin_manager.load("m")
    app.plugin_manager.unload("b")
    assert app.plugin_manager.loaded() == ["a", "c"]
    assert not app.plugin_manager.is_loaded("m")
    assert journal.who("finalize") == ["b.0"]


def test_unloading_the_meta_plugin_unloads_members_in_reverse(
    make_app: Callable[..., Application], journal: Journal
) -> None:
    app = _app(make_app, journal, {"m": ["a", "b", "c"]})
    app.plugin_manager.load("m")
    events: list[str] = []

    class Listener:
        def plugin_unloaded(self, name: str) -> None:
            events.append(name)

    app.plugin_manager.add_listener(Listener())
    app.plugin_manager.unload("m")
    assert journal.who("finalize") == ["c.0", "b.0", "a.0"]
    assert app.plugin_manager.loaded() == []
    assert set(events) == {"a", "b", "c", "m"}


@pytest.mark.parametrize("value", ["", " , ", []])
def test_an_empty_meta_plugin_is_an_error(
    make_app: Callable[..., Application], journal: Journal, value: object
) -> None:
    config = Configuration()
    if value == []:
        config.set_strings("/fawkes/meta_plugins/empty", [])
    else:
        config.set_string("/fawkes/meta_plugins/empty", str(value))
    app = make_app(config)
    with pytest.raises(PluginLoadError, match="empty"):
        app.plugin_manager.load("empty")
    assert app.plugin_manager.loaded() == []


def test_meta_plugins_are_available_and_in_loaded(
    make_app: Callable[..., Application], journal: Journal
) -> None:
    app = _app(make_app, journal, {"m": "a,b", "n": "c"})
    app.plugin_manager.load("n")
    app.plugin_manager.load("m")
    assert app.plugin_manager.loaded() == ["c", "n", "a", "b", "m"]
    infos = {i.name: i for i in app.plugin_manager.available()}
    assert infos["m"].meta and infos["m"].loaded
    assert "a, b" in infos["m"].description
    assert infos["n"].meta and infos["n"].loaded
    assert not infos["a"].meta


def test_meta_plugin_of_meta_plugins(
    make_app: Callable[..., Application], journal: Journal
) -> None:
    app = _app(make_app, journal, {"inner": "a,b", "outer": "inner,c"})
    app.plugin_manager.load("outer")
    assert app.plugin_manager.loaded() == ["a", "b", "inner", "c", "outer"]
    app.plugin_manager.unload("outer")
    assert journal.who("finalize") == ["c.0", "b.0", "a.0"]
    assert app.plugin_manager.loaded() == []
