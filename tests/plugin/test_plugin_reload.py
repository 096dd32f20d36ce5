"""Reloading plugins (SPEC §10): ``reload(name)`` and the file-watching ``PluginReloader``.

Every wait is a bounded poll (at most 10 s); the applications run their main loop in the
background, as under ``fawkes run --reload``.
"""

from __future__ import annotations

import functools
import shutil
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.errors import PluginLoadError, PluginUnloadError
from fawkes.plugin.reloader import PluginReloader, ReloadResult

from ._support import Journal, make_plugin, read_field, wait_for
from .test_plugin_discovery import plugin_source

BROKEN = "\n\ndef broken(:\n    pass\n"


def _value(app: Application, iface_id: str = "Dir") -> Any:
    return read_field(app, iface_id)


def _has_value(app: Application, value: int) -> bool:
    return bool(_value(app) == value)


# ---------------------------------------------------------------------- reload(name)


def test_reload_picks_up_a_changed_plugin_file(dir_app: Application, plugin_dir: Path) -> None:
    path = plugin_dir / "hot.py"
    path.write_text(plugin_source(value=1))
    dir_app.start()
    dir_app.plugin_manager.load("hot")
    assert wait_for(lambda: _value(dir_app) == 1)
    path.write_text(plugin_source(value=2))  # same size, most likely the same second
    dir_app.plugin_manager.reload("hot")
    assert dir_app.plugin_manager.is_loaded("hot")
    assert wait_for(lambda: _value(dir_app) == 2)
    assert dir_app.is_running()


def test_reload_of_a_broken_edit_leaves_it_unloaded_until_fixed(
    dir_app: Application, plugin_dir: Path, journal: Journal
) -> None:
    path = plugin_dir / "hot.py"
    path.write_text(plugin_source(value=1))
    dir_app.plugin_manager.register("steady", make_plugin("steady", journal))
    dir_app.start()
    dir_app.plugin_manager.load("steady,hot")
    path.write_text(plugin_source(value=2) + BROKEN)
    with pytest.raises(PluginLoadError) as ei:
        dir_app.plugin_manager.reload("hot")
    assert "SyntaxError" in str(ei.value) and "Traceback" in str(ei.value)
    assert dir_app.plugin_manager.loaded() == ["steady"]
    before = _value(dir_app, "steady.0")
    assert wait_for(lambda: _value(dir_app, "steady.0") > before)  # the rest keeps running
    path.write_text(plugin_source(value=3))
    dir_app.plugin_manager.reload("hot")  # not loaded now: reload loads the fixed code
    assert wait_for(lambda: _value(dir_app) == 3)
    assert dir_app.plugin_manager.loaded() == ["steady", "hot"]


def test_a_failed_reload_is_the_last_failure(dir_app: Application, plugin_dir: Path) -> None:
    path = plugin_dir / "hot.py"
    path.write_text(plugin_source(value=1))
    dir_app.plugin_manager.load("hot")
    path.write_text(plugin_source(value=2) + BROKEN)
    with pytest.raises(PluginLoadError):
        dir_app.plugin_manager.reload("hot")
    failure = dir_app.plugin_manager.last_failure("hot")
    assert failure is not None and "SyntaxError" in failure
    path.write_text(plugin_source(value=3))
    dir_app.plugin_manager.reload("hot")
    assert dir_app.plugin_manager.last_failure("hot") is None


def _meta_dir_app(make_app: Any, plugin_dir: Path) -> Application:
    config = Configuration()
    config.set_strings("/fawkes/plugins/paths", [str(plugin_dir)])
    config.set_string("/fawkes/meta_plugins/both", "pa,pb")
    app: Application = make_app(config)
    (plugin_dir / "pa.py").write_text(plugin_source(value=1, iface_id="A"))
    (plugin_dir / "pb.py").write_text(plugin_source(value=1, iface_id="B"))
    app.plugin_manager.load("both")
    app.step(1)
    return app


def test_reload_of_a_meta_plugin_reimports_its_members(make_app: Any, plugin_dir: Path) -> None:
    app = _meta_dir_app(make_app, plugin_dir)
    (plugin_dir / "pa.py").write_text(plugin_source(value=2, iface_id="A"))
    (plugin_dir / "pb.py").write_text(plugin_source(value=3, iface_id="B"))
    app.plugin_manager.reload("both")
    app.step(1)
    assert (_value(app, "A"), _value(app, "B")) == (2, 3)
    assert app.plugin_manager.loaded() == ["pa", "pb", "both"]


def test_reloading_a_member_keeps_its_meta_plugin_loaded(make_app: Any, plugin_dir: Path) -> None:
    app = _meta_dir_app(make_app, plugin_dir)
    (plugin_dir / "pa.py").write_text(plugin_source(value=5, iface_id="A"))
    app.plugin_manager.reload("pa")
    app.step(1)
    assert _value(app, "A") == 5
    assert app.plugin_manager.is_loaded("both")
    (plugin_dir / "pa.py").write_text(plugin_source(value=6, iface_id="A") + BROKEN)
    with pytest.raises(PluginLoadError):
        app.plugin_manager.reload("pa")
    assert app.plugin_manager.loaded() == ["pb"]  # a member is gone: so is the meta plugin


def test_reload_refused_by_a_veto_keeps_the_old_code(app: Application, journal: Journal) -> None:
    cls = make_plugin("p", journal, veto=[0])
    app.plugin_manager.register("p", cls)
    app.plugin_manager.load("p")
    with pytest.raises(PluginUnloadError):
        app.plugin_manager.reload("p")
    assert app.plugin_manager.is_loaded("p")
    assert cls.created[0].is_running()
    assert journal.who("threads") == ["p"]


def test_reload_of_a_package_plugin_reimports_its_submodules(
    dir_app: Application, plugin_dir: Path
) -> None:
    pkg = plugin_dir / "pkg"
    pkg.mkdir()
    (pkg / "values.py").write_text("VALUE = 5\n")
    (pkg / "__init__.py").write_text(
        plugin_source(iface_id="Pkg").replace("VALUE = 1", "from .values import VALUE")
    )
    dir_app.start()
    dir_app.plugin_manager.load("pkg")
    assert wait_for(lambda: _value(dir_app, "Pkg") == 5)
    (pkg / "values.py").write_text("VALUE = 6\n")
    dir_app.plugin_manager.reload("pkg")
    assert wait_for(lambda: _value(dir_app, "Pkg") == 6)


@pytest.fixture
def registered_module(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A module ``tmp_ep_registered`` on sys.path defining a plugin class ``RegPlugin``."""
    site = tmp_path / "regsite"
    site.mkdir()
    path = site / "tmp_ep_registered.py"
    path.write_text(plugin_source(value=1, iface_id="Reg", cls="RegPlugin"))
    monkeypatch.syspath_prepend(str(site))
    yield path


def test_reload_of_a_registered_plugin_reloads_its_module(
    app: Application, registered_module: Path
) -> None:
    import tmp_ep_registered  # type: ignore[import-not-found]

    app.plugin_manager.register("reg", tmp_ep_registered.RegPlugin)
    assert app.plugin_manager.loader.source_files("reg") == [registered_module]
    app.plugin_manager.load("reg")
    app.step(1)
    assert _value(app, "Reg") == 1
    registered_module.write_text(plugin_source(value=2, iface_id="Reg", cls="RegPlugin"))
    app.plugin_manager.reload("reg")
    app.step(1)
    assert _value(app, "Reg") == 2
    assert sys.modules["tmp_ep_registered"].VALUE == 2


def test_reload_of_the_bundled_examples_plugin(app: Application) -> None:
    app.plugin_manager.load("examples")
    old = sys.modules["fawkes.plugins.examples.threads"]
    app.step(2)
    app.plugin_manager.reload("examples")
    assert app.plugin_manager.is_loaded("examples")
    assert sys.modules["fawkes.plugins.examples.threads"] is not old  # re-imported
    app.step(3)
    # nobody kept the interface open across the reload: the new writer starts from zero
    assert read_field(app, "Example", "test_uint") == 3


# ---------------------------------------------------------------------- PluginReloader


class _RecordingLogger:
    """A fawkes-style logger that keeps ``(level, component, message)``."""

    def __init__(self) -> None:
        self.records: list[tuple[str, str, str]] = []

    def log_info(self, component: str, message: object) -> None:
        self.records.append(("info", component, str(message)))

    def log_warn(self, component: str, message: object) -> None:
        self.records.append(("warn", component, str(message)))

    def log_error(self, component: str, message: object) -> None:
        self.records.append(("error", component, str(message)))

    def log_exception(self, component: str, exc: BaseException, message: object = None) -> None:
        self.records.append(("error", component, str(message)))

    def errors(self) -> list[str]:
        return [m for level, _, m in self.records if level == "error"]


@pytest.fixture
def reloader_for() -> Iterator[Any]:
    made: list[PluginReloader] = []

    def make(app: Application, logger: Any = None) -> PluginReloader:
        r = PluginReloader(app.plugin_manager, logger, debounce=0.05)
        made.append(r)
        return r

    yield make
    for r in made:
        r.stop()
        assert not r.is_running()


def _last_result(reloader: PluginReloader, count: int) -> ReloadResult | None:
    results = reloader.results()
    return results[-1] if len(results) >= count else None


def test_reloader_reloads_an_edited_plugin_and_survives_a_syntax_error(
    dir_app: Application, plugin_dir: Path, journal: Journal, reloader_for: Any
) -> None:
    path = plugin_dir / "hot.py"
    path.write_text(plugin_source(value=1))
    dir_app.plugin_manager.register("steady", make_plugin("steady", journal))
    dir_app.start()
    dir_app.plugin_manager.load("steady,hot")
    logger = _RecordingLogger()
    reloader = reloader_for(dir_app, logger)
    reloader.start()
    assert reloader.wait_ready(10)
    assert reloader.watched()["hot"] == [path]
    assert wait_for(lambda: _value(dir_app) == 1)

    # 1. an edit is picked up
    path.write_text(
        plugin_source(value=22)
    )  # another size: polling watchers compare size + mtime (s)
    assert wait_for(lambda: _value(dir_app) == 22, timeout=10)
    assert wait_for(lambda: _last_result(reloader, 1) is not None)
    first = reloader.results()[0]
    assert first.name == "hot" and first.ok and first.files == (path,)
    assert any("reloaded plugin 'hot'" in m for _, _, m in logger.records)

    # 2. a syntax error is reported; the plugin is unloaded, the rest keeps running
    path.write_text(plugin_source(value=3) + BROKEN)
    assert wait_for(lambda: _last_result(reloader, 2) is not None, timeout=10)
    failed = reloader.results()[1]
    assert not failed.ok and not failed.loaded
    assert "SyntaxError" in failed.error
    assert any("SyntaxError" in m and "Traceback" in m for m in logger.errors())
    assert dir_app.is_running()
    assert dir_app.plugin_manager.loaded() == ["steady"]
    steady = _value(dir_app, "steady.0")
    assert wait_for(lambda: _value(dir_app, "steady.0") > steady)
    assert reloader.watched()["hot"] == [path]  # still watched while broken

    # 3. fixing it loads it again
    path.write_text(plugin_source(value=4444))
    assert wait_for(lambda: _value(dir_app) == 4444, timeout=10)
    assert dir_app.plugin_manager.loaded() == ["steady", "hot"]
    assert wait_for(lambda: len(reloader.results()) >= 3)
    assert reloader.results()[2].ok
    assert "steady" not in [r.name for r in reloader.results()]  # it never reloaded


def test_reloader_in_polling_mode_sees_edits_in_the_same_second(
    dir_app: Application, plugin_dir: Path
) -> None:
    path = plugin_dir / "hot.py"
    path.write_text(plugin_source(value=1))
    dir_app.start()
    dir_app.plugin_manager.load("hot")
    reloader = PluginReloader(dir_app.plugin_manager, debounce=0.05, force_polling=True)
    with reloader:
        assert reloader.wait_ready(10)
        for value in (2, 3, 4):  # same size each time, quicker than a second apart
            path.write_text(plugin_source(value=value))
            assert wait_for(functools.partial(_has_value, dir_app, value), timeout=10), value
    assert [r.ok for r in reloader.results()] == [True, True, True]


def test_reloader_follows_loads_and_unloads(
    dir_app: Application, plugin_dir: Path, reloader_for: Any
) -> None:
    a = plugin_dir / "pa.py"
    b_dir = plugin_dir / "other"
    b_dir.mkdir()
    b = b_dir / "pb.py"
    a.write_text(plugin_source(value=1, iface_id="A"))
    b.write_text(plugin_source(value=1, iface_id="B"))
    dir_app.plugin_manager.loader.paths.append(b_dir)
    dir_app.start()
    reloader = reloader_for(dir_app)
    reloader.start()
    assert reloader.wait_ready(10)
    assert reloader.watched() == {}

    dir_app.plugin_manager.load("pa,pb")  # pb is in another directory: a new watch
    assert reloader.watched() == {"pa": [a], "pb": [b]}
    assert reloader.wait_ready(10)
    b.write_text(plugin_source(value=22, iface_id="B"))
    assert wait_for(lambda: _value(dir_app, "B") == 22, timeout=10)

    dir_app.plugin_manager.unload("pa")  # unloaded by the user: no longer watched
    assert reloader.watched() == {"pb": [b]}
    assert reloader.handle_changes([a]) == []
    assert not dir_app.plugin_manager.is_loaded("pa")


def test_reloader_survives_a_deleted_plugin_directory(
    dir_app: Application, plugin_dir: Path, tmp_path: Path, reloader_for: Any
) -> None:
    gone, third = tmp_path / "gone", tmp_path / "third"
    gone.mkdir()
    third.mkdir()
    dir_app.plugin_manager.loader.paths.extend([gone, third])
    (gone / "pa.py").write_text(plugin_source(value=1, iface_id="A"))
    (plugin_dir / "pb.py").write_text(plugin_source(value=1, iface_id="B"))
    (third / "pc.py").write_text(plugin_source(value=1, iface_id="C"))
    dir_app.start()
    dir_app.plugin_manager.load("pa,pb")
    reloader = reloader_for(dir_app, _RecordingLogger())
    reloader.start()
    assert reloader.wait_ready(10)
    shutil.rmtree(gone)
    dir_app.plugin_manager.load("pc")  # a new directory: the watch restarts without "gone"
    assert reloader.wait_ready(10)
    (plugin_dir / "pb.py").write_text(plugin_source(value=22, iface_id="B"))
    assert wait_for(lambda: _value(dir_app, "B") == 22, timeout=10)
    assert dir_app.plugin_manager.is_loaded("pa")  # still running its imported code
    gone.mkdir()
    (gone / "pa.py").write_text(plugin_source(value=333, iface_id="A"))
    assert wait_for(lambda: _value(dir_app, "A") == 333, timeout=10)
    assert reloader.is_running()


def test_reloader_reports_a_refused_reload(
    app: Application, registered_module: Path, reloader_for: Any
) -> None:
    import tmp_ep_registered

    app.plugin_manager.register("reg", tmp_ep_registered.RegPlugin)
    app.plugin_manager.register("user", make_plugin("user", Journal(), deps=["reg"]))
    app.plugin_manager.load("user")
    logger = _RecordingLogger()
    reloader = reloader_for(app, logger)
    reloader.start()
    [result] = reloader.handle_changes([registered_module])
    assert result.name == "reg" and not result.ok and result.loaded
    assert "user" in result.error
    assert any("keeps running the old code" in m for m in logger.errors())
    assert app.plugin_manager.loaded() == ["reg", "user"]


def test_reloader_start_twice_and_stop_twice(app: Application) -> None:
    reloader = PluginReloader(app.plugin_manager)
    with reloader:
        assert reloader.is_running()
        with pytest.raises(RuntimeError):
            reloader.start()
    assert not reloader.is_running()
    reloader.stop()


def test_reloader_rejects_a_negative_debounce(app: Application) -> None:
    with pytest.raises(ValueError):
        PluginReloader(app.plugin_manager, debounce=-1)
