"""Plugin names are dotted Python identifiers, never paths (issue 10 item 1, SPEC §24).

``PluginLoader.find()`` built ``<dir>/<name>.py`` from the raw name, so ``../outside/evil`` or
an absolute path imported any ``.py`` file on the machine. Each test places an "evil" module
outside the plugin directory that writes a marker file when imported, and asserts that the
marker never appears.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from fawkes import Application
from fawkes.errors import PluginNotFoundError
from fawkes.plugin.loader import (
    MAX_PLUGIN_NAME_LENGTH,
    PluginLoader,
    check_plugin_name,
    is_plugin_name,
)

from .test_plugin_discovery import plugin_source

EVIL = """
from pathlib import Path
Path({marker!r}).write_text("imported")
from fawkes.plugin import Plugin


class Evil(Plugin):
    description = "must never be imported"
"""


@pytest.fixture
def marker(tmp_path: Path) -> Path:
    """Where the evil module writes when imported; it must never exist."""
    return tmp_path / "IMPORTED"


@pytest.fixture
def evil(tmp_path: Path, marker: Path) -> Path:
    """``<tmp>/outside/evil.py`` (and a package ``evilpkg``), next to the plugin directory."""
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "evil.py").write_text(EVIL.format(marker=str(marker)))
    (outside / "evilpkg").mkdir()
    (outside / "evilpkg" / "__init__.py").write_text(EVIL.format(marker=str(marker)))
    return outside / "evil.py"


def attack_names(evil: Path) -> list[str]:
    """Names that point at ``evil`` from the plugin directory ``<tmp>/plugins``."""
    return [
        "../outside/evil",
        "../outside/evilpkg",
        str(evil.with_suffix("")),  # absolute path without .py
        str(evil),  # absolute path with .py
        "../outside/evil.py",
        "..",
        "./../outside/evil",
        "plugins/../../outside/evil",
        "..\\outside\\evil",
        "~/evil",
        "evil\n",
        "evil\x00",
        " ../outside/evil",
    ]


@pytest.mark.parametrize(
    "name",
    ["a", "_a", "A1", "my_plugin", "a.b", "a.b.c", "x" * MAX_PLUGIN_NAME_LENGTH, "_.__"],
)
def test_valid_names(name: str) -> None:
    assert is_plugin_name(name)
    assert check_plugin_name(name) == name


@pytest.mark.parametrize(
    "name",
    [
        "",
        ".",
        "a.",
        ".a",
        "a..b",
        "1a",
        "a-b",
        "a b",
        "a/b",
        "/a",
        "a\\b",
        "../a",
        "a\n",
        "é",
        "a.1",
        "x" * (MAX_PLUGIN_NAME_LENGTH + 1),
    ],
)
def test_invalid_names_are_not_found_naming_the_rule(name: str) -> None:
    assert not is_plugin_name(name)
    with pytest.raises(PluginNotFoundError, match="dotted Python identifier") as info:
        check_plugin_name(name)
    assert info.value.plugin == name


def test_a_non_string_name_is_not_found() -> None:
    with pytest.raises(PluginNotFoundError, match="dotted Python identifier"):
        check_plugin_name(5)


def test_the_loader_imports_nothing_outside_the_plugin_paths(
    tmp_path: Path, evil: Path, marker: Path
) -> None:
    plugins = tmp_path / "plugins"
    plugins.mkdir()
    loader = PluginLoader()
    loader.paths.append(plugins)
    for name in attack_names(evil):
        with pytest.raises(PluginNotFoundError, match="dotted Python identifier"):
            loader.find(name)
        with pytest.raises(PluginNotFoundError):
            loader.find(name, reload=True)
    assert not marker.exists()


def test_the_plugin_manager_imports_nothing_outside_the_plugin_paths(
    dir_app: Application, evil: Path, marker: Path
) -> None:
    pm = dir_app.plugin_manager
    for name in attack_names(evil):
        # (load() strips the names of a list: "evil\n" is the unknown plugin "evil")
        for op in (pm.load, pm.unload, pm.reload):
            with pytest.raises(PluginNotFoundError):
                op(name)
        with pytest.raises(PluginNotFoundError):
            pm.load(f"quiet,{name}")  # a list: checked before anything is loaded
    for name in attack_names(evil)[:4]:
        for op in (pm.load, pm.unload, pm.reload):
            with pytest.raises(PluginNotFoundError, match="dotted Python identifier"):
                op(name)
    assert not marker.exists()
    assert pm.loaded() == []


def test_a_meta_plugin_member_or_dependency_that_is_a_path_is_refused(
    make_app: object, tmp_path: Path, evil: Path, marker: Path
) -> None:
    from fawkes.config import Configuration
    from fawkes.core import Thread
    from fawkes.errors import PluginLoadError
    from fawkes.plugin import Plugin

    plugins = tmp_path / "plugins"
    plugins.mkdir()
    config = Configuration()
    config.set_strings("/fawkes/plugins/paths", [str(plugins)])
    config.set_string("/fawkes/meta_plugins/sneaky", "../outside/evil")
    app: Application = make_app(config)  # type: ignore[operator]

    class Depending(Plugin):
        depends = ("../outside/evil",)

        def threads(self) -> list[Thread]:
            return []

    app.plugin_manager.register("depending", Depending)
    with pytest.raises(PluginLoadError, match="dotted Python identifier"):
        app.plugin_manager.load("sneaky")
    with pytest.raises(PluginLoadError, match="dotted Python identifier"):
        app.plugin_manager.load("depending")
    assert not marker.exists()
    assert app.plugin_manager.loaded() == []


def test_register_refuses_a_name_that_is_no_identifier() -> None:
    from fawkes.plugin import Plugin

    loader = PluginLoader()
    with pytest.raises(PluginNotFoundError, match="dotted Python identifier"):
        loader.register("../x", Plugin)


def test_dotted_names_resolve_inside_a_plugin_directory(
    dir_app: Application, plugin_dir: Path
) -> None:
    (plugin_dir / "team").mkdir()
    (plugin_dir / "team" / "sensor.py").write_text(plugin_source(value=3, iface_id="Dotted"))
    (plugin_dir / "team" / "kit").mkdir()
    (plugin_dir / "team" / "kit" / "__init__.py").write_text(
        plugin_source(value=4, iface_id="DottedPkg", cls="KitPlugin")
    )
    pm = dir_app.plugin_manager
    pm.load("team.sensor")
    pm.load("team.kit")
    assert pm.loaded() == ["team.sensor", "team.kit"]
    dir_app.step(2)
    values = {i.id: i for i in dir_app.blackboard.list_all()}
    assert set(values) >= {"Dotted", "DottedPkg"}
    pm.reload("team.sensor")
    assert pm.is_loaded("team.sensor")


def test_files_whose_names_are_no_identifiers_are_not_listed(
    dir_app: Application, plugin_dir: Path
) -> None:
    (plugin_dir / "my-plugin.py").write_text(plugin_source())
    (plugin_dir / "good.py").write_text(plugin_source(iface_id="Good"))
    names = {i.name for i in dir_app.plugin_manager.available()}
    assert "good" in names and "my-plugin" not in names
    with pytest.raises(PluginNotFoundError, match="dotted Python identifier"):
        dir_app.plugin_manager.load("my-plugin")
