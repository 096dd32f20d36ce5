"""Finding plugins (SPEC §10): plugin dirs, entry points, bundled plugins, import failures."""

from __future__ import annotations

import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest

from fawkes import Application
from fawkes.errors import PluginLoadError, PluginNotFoundError

from ._support import read_field

PLUGIN_SOURCE = """
from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, WakeupHook
from fawkes.core import Thread
from fawkes.interfaces import TestInterface
from fawkes.plugin import Plugin

VALUE = {value}


class WriterThread(Thread, BlockedTimingAspect, BlackBoardAspect):
    wakeup_hook = WakeupHook.WORLDSTATE

    def init(self):
        self.iface = self.blackboard.open_for_writing(TestInterface, "{iface_id}")

    def loop(self):
        self.iface.test_int = VALUE
        self.iface.write()


class {cls}(Plugin):
    description = "{description}"

    def threads(self):
        return [WriterThread(name="{iface_id}-writer")]
"""


def plugin_source(
    value: int = 1,
    iface_id: str = "Dir",
    cls: str = "DirPlugin",
    description: str = "a plugin from a directory",
) -> str:
    """The source of a plugin whose thread writes ``VALUE`` to ``TestInterface::<iface_id>``."""
    return PLUGIN_SOURCE.format(value=value, iface_id=iface_id, cls=cls, description=description)


def test_plugin_from_a_plugin_dir(dir_app: Application, plugin_dir: Path) -> None:
    (plugin_dir / "myplugin.py").write_text(plugin_source(value=7))
    infos = {i.name: i for i in dir_app.plugin_manager.available()}
    assert infos["myplugin"].description == "a plugin from a directory"
    assert not infos["myplugin"].loaded
    dir_app.plugin_manager.load("myplugin")
    dir_app.step(2)
    assert read_field(dir_app, "Dir") == 7
    assert dir_app.plugin_manager.loader.source_files("myplugin") == [plugin_dir / "myplugin.py"]


def test_package_plugin_from_a_plugin_dir(dir_app: Application, plugin_dir: Path) -> None:
    pkg = plugin_dir / "pkgplugin"
    pkg.mkdir()
    (pkg / "threads.py").write_text(
        plugin_source(value=11, iface_id="Pkg").replace("class DirPlugin(Plugin)", "class _X")
    )
    (pkg / "__init__.py").write_text(
        textwrap.dedent(
            """
            from fawkes.plugin import Plugin
            from .threads import WriterThread

            class PkgPlugin(Plugin):
                description = "a package plugin"

                def threads(self):
                    return [WriterThread(name="pkg-writer")]
            """
        )
    )
    dir_app.plugin_manager.load("pkgplugin")
    dir_app.step(1)
    assert read_field(dir_app, "Pkg") == 11
    files = dir_app.plugin_manager.loader.source_files("pkgplugin")
    assert sorted(files) == [pkg / "__init__.py", pkg / "threads.py"]


def test_listing_does_not_execute_a_plugin_module_again(
    dir_app: Application, plugin_dir: Path, tmp_path: Path
) -> None:
    marker = tmp_path / "imports.txt"
    (plugin_dir / "counted.py").write_text(
        f"import pathlib\n"
        f"_m = pathlib.Path({str(marker)!r})\n"
        f"_m.write_text(_m.read_text() + 'x' if _m.exists() else 'x')\n"
        + plugin_source(iface_id="Counted")
    )
    dir_app.plugin_manager.available()
    dir_app.plugin_manager.available()
    dir_app.plugin_manager.load("counted")
    dir_app.plugin_manager.available()
    assert marker.read_text() == "x"


def test_plugin_module_with_a_syntax_error(dir_app: Application, plugin_dir: Path) -> None:
    (plugin_dir / "broken.py").write_text(plugin_source().replace("def loop(self):", "def loop(:"))
    with pytest.raises(PluginLoadError) as ei:
        dir_app.plugin_manager.load("broken")
    text = str(ei.value)
    assert ei.value.plugin == "broken"
    assert "Traceback" in text
    assert "SyntaxError" in text
    assert "broken.py" in text
    assert dir_app.plugin_manager.loaded() == []
    info = {i.name: i for i in dir_app.plugin_manager.available()}["broken"]
    assert "cannot be imported" in info.description


def test_plugin_module_raising_at_import(dir_app: Application, plugin_dir: Path) -> None:
    (plugin_dir / "raiser.py").write_text("raise ImportError('missing driver library')\n")
    with pytest.raises(PluginLoadError) as ei:
        dir_app.plugin_manager.load("raiser")
    assert "missing driver library" in str(ei.value)
    assert "Traceback" in str(ei.value)


def test_module_without_a_plugin_class(dir_app: Application, plugin_dir: Path) -> None:
    (plugin_dir / "empty.py").write_text("X = 1\n")
    (plugin_dir / "two.py").write_text(plugin_source(cls="One") + "\n\nclass Two(One):\n    pass\n")
    (plugin_dir / "chosen.py").write_text(
        plugin_source(cls="One", iface_id="Chosen")
        + "\n\nclass Two(One):\n    pass\n\nPLUGIN = Two\n"
    )
    with pytest.raises(PluginLoadError, match="0 Plugin classes"):
        dir_app.plugin_manager.load("empty")
    with pytest.raises(PluginLoadError, match="PLUGIN"):
        dir_app.plugin_manager.load("two")
    dir_app.plugin_manager.load("chosen")
    assert dir_app.plugin_manager.is_loaded("chosen")


def test_registered_plugins_come_before_plugin_dirs(dir_app: Application, plugin_dir: Path) -> None:
    from fawkes.plugin import Plugin

    class Registered(Plugin):
        description = "the registered one"

    (plugin_dir / "both.py").write_text(plugin_source(iface_id="Both"))
    dir_app.plugin_manager.register("both", Registered)
    infos = {i.name: i for i in dir_app.plugin_manager.available()}
    assert infos["both"].description == "the registered one"


def test_unknown_plugin_names_every_source(dir_app: Application) -> None:
    with pytest.raises(PluginNotFoundError) as ei:
        dir_app.plugin_manager.load("nowhere")
    text = str(ei.value)
    assert "nowhere" in text
    assert "entry point" in text and "plugin paths" in text


@pytest.fixture
def entry_point_dist(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A distribution on sys.path with a ``fawkes.plugins`` entry point ``epplugin``."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "tmp_ep_plugin.py").write_text(
        plugin_source(value=23, iface_id="Entry", cls="EntryPlugin", description="from an ep")
    )
    dist = site / "tmp_ep_dist-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: tmp-ep-dist\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        "[fawkes.plugins]\n"
        "epplugin = tmp_ep_plugin:EntryPlugin\n"
        "epmodule = tmp_ep_plugin\n"
        "epbroken = tmp_ep_missing_module:Nope\n"
    )
    monkeypatch.syspath_prepend(str(site))
    yield site


def test_plugin_from_an_entry_point(app: Application, entry_point_dist: Path) -> None:
    infos = {i.name: i for i in app.plugin_manager.available()}
    assert infos["epplugin"].description == "from an ep"
    app.plugin_manager.load("epplugin")
    app.step(1)
    assert read_field(app, "Entry") == 23
    assert app.plugin_manager.loader.source_files("epplugin") == [
        entry_point_dist / "tmp_ep_plugin.py"
    ]


def test_entry_point_naming_a_module(app: Application, entry_point_dist: Path) -> None:
    app.plugin_manager.load("epmodule")
    assert app.plugin_manager.is_loaded("epmodule")


def test_entry_point_that_fails_to_import(app: Application, entry_point_dist: Path) -> None:
    with pytest.raises(PluginLoadError) as ei:
        app.plugin_manager.load("epbroken")
    assert "tmp_ep_missing_module" in str(ei.value)
    assert "Traceback" in str(ei.value)


def test_bundled_plugin_by_name(app: Application) -> None:
    assert "examples" in app.plugin_manager.loader.names()
    app.plugin_manager.load("examples")
    assert app.plugin_manager.is_loaded("examples")
    files = {p.name for p in app.plugin_manager.loader.source_files("examples")}
    assert files == {"__init__.py", "threads.py"}
