"""``fawkes plugin new NAME``: a plugin package that passes its own test (issue 17 item 16).

The skeleton is generated into a temporary directory and used without pip: its test runs
with this interpreter, the plugin loads from its ``src`` directory through the plugin path,
and its entry point names the Plugin class.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from fawkes import Application
from fawkes.cli.main import main
from fawkes.config import Configuration
from fawkes.interfaces import TestInterface as TI
from fawkes.plugin import Plugin

pytestmark = pytest.mark.multiprocess

NAME = "skeleton_bot"


@pytest.fixture
def skeleton(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    assert main(["plugin", "new", NAME, "--dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert f"wrote plugin {NAME!r}" in out
    return tmp_path / NAME


def _env(src: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(src), *(p for p in sys.path if p)])
    return env


def test_the_skeleton_passes_its_own_test(skeleton: Path) -> None:
    assert sorted(str(p.relative_to(skeleton)) for p in skeleton.rglob("*") if p.is_file()) == [
        "README.md",
        "pyproject.toml",
        f"src/{NAME}/__init__.py",
        f"src/{NAME}/thread.py",
        f"tests/test_{NAME}.py",
    ]
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"],
        cwd=skeleton, env=_env(skeleton / "src"), capture_output=True, text=True, timeout=50,
    )  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    assert "2 passed" in result.stdout


def test_the_entry_point_names_the_plugin_class(skeleton: Path) -> None:
    project = tomllib.loads((skeleton / "pyproject.toml").read_text())
    entry = project["project"]["entry-points"]["fawkes.plugins"]
    assert entry == {NAME: f"{NAME}:SkeletonBotPlugin"}
    assert "fawkes-py" in project["project"]["dependencies"]
    module_name, _, attr = entry[NAME].partition(":")
    sys.path.insert(0, str(skeleton / "src"))
    try:
        cls = getattr(importlib.import_module(module_name), attr)
        assert issubclass(cls, Plugin)
    finally:
        sys.path.remove(str(skeleton / "src"))
        for mod in [m for m in sys.modules if m == NAME or m.startswith(NAME + ".")]:
            del sys.modules[mod]


def test_the_plugin_loads_from_its_src_directory(skeleton: Path) -> None:
    cfg = Configuration()
    cfg.set_value("/fawkes/mainapp/executor", "inline")
    cfg.set_value("/fawkes/mainapp/desired_loop_time", 0)
    cfg.set_value(f"/{NAME}/step", 2)
    with Application(cfg) as app:
        app.plugin_manager.loader.paths.append(skeleton / "src")
        app.plugin_manager.load(NAME)
        app.step(3)
        reader = app.blackboard.open_for_reading(TI, NAME)
        reader.read()
        assert reader.test_int == 6
        app.blackboard.close(reader)


def test_the_skeleton_is_ruff_and_mypy_clean(skeleton: Path) -> None:
    bin_dir = Path(sys.executable).parent
    ruff = subprocess.run(
        [str(bin_dir / "ruff"), "check", "--line-length", "100", "--select", "E,F,W,I,B,UP",
         "--isolated", "."],
        cwd=skeleton, capture_output=True, text=True, timeout=50,
    )  # fmt: skip
    assert ruff.returncode == 0, ruff.stdout + ruff.stderr
    mypy = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", "src", "tests"],
        cwd=skeleton, env=_env(skeleton / "src"), capture_output=True, text=True, timeout=55,
    )  # fmt: skip
    assert mypy.returncode == 0, mypy.stdout + mypy.stderr


@pytest.mark.parametrize(
    ("name", "needle"),
    [
        ("My-Bot", "lower-case Python identifier"),
        ("class", "lower-case Python identifier"),
        ("json", "a Python module of that name exists"),
        ("sim", "a bundled plugin has that name"),
    ],
)
def test_bad_names_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, needle: str
) -> None:
    assert main(["plugin", "new", name, "--dir", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert needle in err and len(err.splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_an_existing_directory_is_not_overwritten(
    skeleton: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (skeleton / "README.md").write_text("mine")
    assert main(["plugin", "new", NAME, "--dir", str(skeleton.parent)]) == 1
    assert "exists already" in capsys.readouterr().err
    assert (skeleton / "README.md").read_text() == "mine"
