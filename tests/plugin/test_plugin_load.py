"""Loading plugins (SPEC §10): order, name lists, idempotence, atomic load, listeners, listing."""

from __future__ import annotations

from typing import Any

import pytest

from fawkes import Application
from fawkes.aspect import BlackBoardAspect, LoggingAspect
from fawkes.core import Thread
from fawkes.errors import PluginError, PluginLoadError, PluginNotFoundError
from fawkes.plugin import Plugin, PluginInfo

from ._support import Journal, make_plugin, read_field


def test_load_initialises_starts_and_runs_the_threads(app: Application, journal: Journal) -> None:
    cls = make_plugin("p", journal, 2)
    app.plugin_manager.register("p", cls)
    app.plugin_manager.load("p")
    assert app.plugin_manager.is_loaded("p")
    assert journal.who("init") == ["p.0", "p.1"]
    assert all(t.is_running() for t in cls.created)
    assert [t.name for t in app.plugin_manager.threads_of("p")] == ["p.0", "p.1"]
    app.step(3)
    assert read_field(app, "p.0") == 3
    assert read_field(app, "p.1") == 3


def test_threads_is_called_once_with_config_set(app: Application, journal: Journal) -> None:
    seen: list[Any] = []

    class ConfigPlugin(Plugin):
        def threads(self) -> list[Thread]:
            seen.append((self.name, self.config))
            return []

    app.plugin_manager.register("cfg", ConfigPlugin)
    app.plugin_manager.load("cfg")
    app.plugin_manager.load("cfg")
    assert seen == [("cfg", app.config)]


def test_load_order_is_the_order_given(app: Application, journal: Journal) -> None:
    for name in ("a", "b", "c"):
        app.plugin_manager.register(name, make_plugin(name, journal))
    app.plugin_manager.load("c")
    app.plugin_manager.load(["a", "b"])
    assert app.plugin_manager.loaded() == ["c", "a", "b"]
    assert journal.who("init") == ["c.0", "a.0", "b.0"]


def test_comma_separated_name_list(app: Application, journal: Journal) -> None:
    for name in ("a", "b"):
        app.plugin_manager.register(name, make_plugin(name, journal))
    app.plugin_manager.load("b, a")
    assert app.plugin_manager.loaded() == ["b", "a"]


def test_in_a_list_those_before_a_failure_stay_loaded(app: Application, journal: Journal) -> None:
    app.plugin_manager.register("a", make_plugin("a", journal))
    app.plugin_manager.register("bad", make_plugin("bad", journal, fail_init=[0]))
    app.plugin_manager.register("c", make_plugin("c", journal))
    with pytest.raises(PluginLoadError):
        app.plugin_manager.load("a,bad,c")
    assert app.plugin_manager.loaded() == ["a"]
    assert "c.0" not in journal.who("init")


def test_empty_name_list_is_an_error(app: Application) -> None:
    with pytest.raises(PluginNotFoundError):
        app.plugin_manager.load(" , ")


def test_loading_a_loaded_plugin_is_a_noop(app: Application, journal: Journal) -> None:
    cls = make_plugin("p", journal)
    app.plugin_manager.register("p", cls)
    app.plugin_manager.load("p")
    app.plugin_manager.load("p")
    app.plugin_manager.load("p,p")
    assert journal.who("threads") == ["p"]
    assert len(cls.created) == 1
    assert app.plugin_manager.loaded() == ["p"]
    assert [t.name for t in app.thread_manager.threads()] == ["p.0"]


def test_unknown_plugin(app: Application) -> None:
    with pytest.raises(PluginNotFoundError) as ei:
        app.plugin_manager.load("no_such_plugin")
    assert "no_such_plugin" in str(ei.value)
    assert ei.value.plugin == "no_such_plugin"
    assert isinstance(ei.value, PluginError)
    assert app.plugin_manager.loaded() == []


def test_atomic_load_rolls_back_the_threads_before_the_failing_one(
    app: Application, journal: Journal
) -> None:
    # thread 0 leaves its interface open: its BlackBoardAspect must close it on rollback
    cls = make_plugin("p", journal, 3, fail_init=[1], close_in_finalize=False)
    app.plugin_manager.register("p", cls)
    with pytest.raises(PluginLoadError) as ei:
        app.plugin_manager.load("p")
    err = ei.value
    assert err.plugin == "p"
    assert err.thread == "p.1"
    assert "p.1" in str(err) and "refuses to start" in str(err)
    t0, t1, t2 = cls.created
    assert journal.who("init") == ["p.0", "p.1"]  # the third was never initialised
    assert journal.who("finalize") == ["p.0"]  # the first was finalised; the failing one not
    assert t0.aspects_at_finalize == (True, True)  # finalize() ran before its aspects went
    for t in (t0, t1, t2):
        assert not t.started()
        assert not hasattr(t, "blackboard")
        assert not hasattr(t, "logger")
    assert app.aspect_manager.threads_with(BlackBoardAspect) == []
    assert app.aspect_manager.threads_with(LoggingAspect) == []
    assert app.blackboard.list_all() == []  # nothing left open
    assert app.thread_manager.threads() == []
    assert not app.plugin_manager.is_loaded("p")
    assert app.plugin_manager.last_failure("p") is not None


def test_a_failed_plugin_can_be_loaded_after_the_cause_is_gone(
    app: Application, journal: Journal
) -> None:
    cls = make_plugin("p", journal, 2, fail_init=[1])
    app.plugin_manager.register("p", cls)
    with pytest.raises(PluginLoadError):
        app.plugin_manager.load("p")
    app.plugin_manager.register("p", make_plugin("p", journal, 2))
    app.plugin_manager.load("p")  # same thread names: the rollback freed them
    assert app.plugin_manager.is_loaded("p")
    assert app.plugin_manager.last_failure("p") is None


def test_threads_raising_is_a_load_error(app: Application) -> None:
    class Broken(Plugin):
        def threads(self) -> list[Thread]:
            raise ValueError("no threads today")

    app.plugin_manager.register("broken", Broken)
    with pytest.raises(PluginLoadError, match="no threads today"):
        app.plugin_manager.load("broken")
    assert app.plugin_manager.loaded() == []


def test_thread_name_clash_with_a_loaded_plugin_fails_to_load(
    app: Application, journal: Journal
) -> None:
    app.plugin_manager.register("one", make_plugin("same", journal))
    app.plugin_manager.register("two", make_plugin("same", journal))
    app.plugin_manager.load("one")
    with pytest.raises(PluginLoadError) as ei:
        app.plugin_manager.load("two")
    assert ei.value.thread == "same.0"
    assert app.plugin_manager.loaded() == ["one"]


def test_register_rejects_non_plugins(app: Application) -> None:
    with pytest.raises(TypeError):
        app.plugin_manager.register("x", object)  # type: ignore[arg-type]


class _Listener:
    def __init__(self) -> None:
        self.events: list[tuple[str, str]] = []

    def plugin_loaded(self, name: str) -> None:
        self.events.append(("loaded", name))

    def plugin_unloaded(self, name: str) -> None:
        self.events.append(("unloaded", name))


def test_plugin_listeners(app: Application, journal: Journal) -> None:
    listener = _Listener()

    class OnlyLoads:
        def __init__(self) -> None:
            self.names: list[str] = []

        def plugin_loaded(self, name: str) -> None:
            self.names.append(name)

    class Raising:
        def plugin_loaded(self, name: str) -> None:
            raise RuntimeError("listener bug")

    only = OnlyLoads()
    pm = app.plugin_manager
    pm.add_listener(Raising())  # must not break loading or the other listeners
    pm.add_listener(listener)
    pm.add_listener(only)
    pm.register("dep", make_plugin("dep", journal))
    pm.register("top", make_plugin("top", journal, deps=["dep"]))
    pm.register("bad", make_plugin("bad", journal, fail_init=[0]))
    pm.load("top")
    with pytest.raises(PluginLoadError):
        pm.load("bad")
    pm.unload("top")
    pm.unload("top")  # not loaded: no event
    pm.remove_listener(listener)
    pm.unload("dep")
    assert listener.events == [("loaded", "dep"), ("loaded", "top"), ("unloaded", "top")]
    assert only.names == ["dep", "top"]


def test_loaded_is_in_load_order(app: Application, journal: Journal) -> None:
    for name in ("x", "y", "z"):
        app.plugin_manager.register(name, make_plugin(name, journal))
    app.plugin_manager.load("z,x,y")
    app.plugin_manager.unload("x")
    app.plugin_manager.load("x")
    assert app.plugin_manager.loaded() == ["z", "y", "x"]


def test_available_lists_plugin_infos(app: Application, journal: Journal) -> None:
    app.plugin_manager.register("alpha", make_plugin("alpha", journal))
    app.plugin_manager.register("beta", make_plugin("beta", journal))
    app.plugin_manager.load("beta")
    infos = {i.name: i for i in app.plugin_manager.available()}
    assert infos["alpha"] == PluginInfo("alpha", "test plugin alpha", False)
    assert infos["beta"] == PluginInfo("beta", "test plugin beta", True)
    assert infos["examples"].loaded is False  # bundled plugins are listed too
    assert "TestInterface" in infos["examples"].description
    names = [i.name for i in app.plugin_manager.available()]
    assert names == sorted(names)


def test_threads_returning_no_thread_is_a_load_error(app: Application) -> None:
    class NotThreads(Plugin):
        def threads(self) -> list[Thread]:
            return ["not a thread"]  # type: ignore[list-item]

    app.plugin_manager.register("notthreads", NotThreads)
    with pytest.raises(PluginLoadError, match=r"not a fawkes\.core\.Thread"):
        app.plugin_manager.load("notthreads")
    assert not app.plugin_manager.is_loaded("notthreads")
