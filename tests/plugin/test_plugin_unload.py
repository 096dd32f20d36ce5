"""Unloading plugins (SPEC §10): no-op, veto, reverse order, dependencies.

The vision master's refusal to unload while vision threads run is in
tests/aspect/test_dependency_aspects.py.
"""

from __future__ import annotations

import pytest

from fawkes import Application
from fawkes.errors import PluginLoadError, PluginUnloadError

from ._support import Journal, make_plugin, read_field


def test_unloading_a_plugin_not_loaded_is_a_noop(app: Application, journal: Journal) -> None:
    app.plugin_manager.register("p", make_plugin("p", journal))
    app.plugin_manager.unload("p")  # registered, never loaded
    app.plugin_manager.unload("never_heard_of")  # not even known
    app.plugin_manager.load("p")
    app.plugin_manager.unload("p")
    app.plugin_manager.unload("p")
    assert journal.who("finalize") == ["p.0"]
    assert app.plugin_manager.loaded() == []


def test_unload_stops_and_finalises_in_reverse_order(app: Application, journal: Journal) -> None:
    cls = make_plugin("p", journal, 3, close_in_finalize=False)
    app.plugin_manager.register("p", cls)
    app.plugin_manager.load("p")
    app.step(2)
    app.plugin_manager.unload("p")
    assert journal.who("finalize") == ["p.2", "p.1", "p.0"]
    for t in cls.created:
        assert not t.is_running()
        assert t.aspects_at_finalize == (True, True)
        assert not hasattr(t, "blackboard")  # aspects finalised after finalize()
    assert app.blackboard.list_all() == []  # the aspect closed what they left open
    assert app.thread_manager.threads() == []
    assert not app.plugin_manager.is_loaded("p")


def test_unload_veto_keeps_everything_loaded(app: Application, journal: Journal) -> None:
    cls = make_plugin("p", journal, 3, veto=[1])
    app.plugin_manager.register("p", cls)
    app.plugin_manager.load("p")
    app.step(1)
    with pytest.raises(PluginUnloadError) as ei:
        app.plugin_manager.unload("p")
    assert "p.1" in str(ei.value)
    assert "refused" in str(ei.value)
    assert ei.value.plugin == "p"
    assert app.plugin_manager.is_loaded("p")
    assert journal.who("finalize") == []
    assert all(t.is_running() for t in cls.created)
    app.step(2)  # and the threads still work
    assert read_field(app, "p.2") == 3
    cls.created[1].veto = False
    app.plugin_manager.unload("p")
    assert not app.plugin_manager.is_loaded("p")
    assert journal.who("finalize") == ["p.2", "p.1", "p.0"]


def test_veto_in_a_started_application(app: Application, journal: Journal) -> None:
    cls = make_plugin("p", journal, 1, veto=[0])
    app.plugin_manager.register("p", cls)
    app.start()
    app.plugin_manager.load("p")
    with pytest.raises(PluginUnloadError, match=r"p\.0"):
        app.plugin_manager.unload("p")
    assert cls.created[0].is_running()
    cls.created[0].veto = False
    app.plugin_manager.unload("p")
    assert journal.who("finalize") == ["p.0"]


def test_dependencies_are_loaded_first(app: Application, journal: Journal) -> None:
    pm = app.plugin_manager
    pm.register("base", make_plugin("base", journal))
    pm.register("mid", make_plugin("mid", journal, deps=["base"]))
    pm.register("top", make_plugin("top", journal, deps=["mid", "base"]))
    pm.load("top")
    assert pm.loaded() == ["base", "mid", "top"]
    assert journal.who("init") == ["base.0", "mid.0", "top.0"]


def test_unloading_a_depended_on_plugin_is_refused(app: Application, journal: Journal) -> None:
    pm = app.plugin_manager
    pm.register("base", make_plugin("base", journal))
    pm.register("top", make_plugin("top", journal, deps=["base"]))
    pm.load("top")
    with pytest.raises(PluginUnloadError) as ei:
        pm.unload("base")
    assert "top" in str(ei.value)
    assert pm.loaded() == ["base", "top"]
    assert journal.who("finalize") == []
    pm.unload("top")
    pm.unload("base")
    assert pm.loaded() == []


def test_a_failing_dependency_fails_the_load(app: Application, journal: Journal) -> None:
    pm = app.plugin_manager
    pm.register("ok", make_plugin("ok", journal))
    pm.register("bad", make_plugin("bad", journal, fail_init=[0]))
    pm.register("top", make_plugin("top", journal, deps=["ok", "bad"]))
    with pytest.raises(PluginLoadError) as ei:
        pm.load("top")
    assert "bad" in str(ei.value)
    assert pm.loaded() == ["ok"]  # what loaded before the failure stays
    assert "top.0" not in journal.who("init")


def test_unknown_dependency_fails_the_load(app: Application, journal: Journal) -> None:
    app.plugin_manager.register("top", make_plugin("top", journal, deps=["missing_dep"]))
    with pytest.raises(PluginLoadError, match="missing_dep"):
        app.plugin_manager.load("top")
    assert app.plugin_manager.loaded() == []


def test_circular_dependencies_are_an_error(app: Application, journal: Journal) -> None:
    app.plugin_manager.register("a", make_plugin("a", journal, deps=["b"]))
    app.plugin_manager.register("b", make_plugin("b", journal, deps=["a"]))
    with pytest.raises(PluginLoadError, match="circular"):
        app.plugin_manager.load("a")
    assert app.plugin_manager.loaded() == []


def test_stop_unloads_everything_in_reverse_despite_vetoes_and_dependencies(
    journal: Journal,
) -> None:
    app = Application()
    pm = app.plugin_manager
    pm.register("base", make_plugin("base", journal))
    pm.register("top", make_plugin("top", journal, deps=["base"], veto=[0]))
    pm.register("last", make_plugin("last", journal))
    pm.load("top,last")
    app.start()
    app.stop()
    assert journal.who("finalize") == ["last.0", "top.0", "base.0"]
    assert pm.loaded() == []
