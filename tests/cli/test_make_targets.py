"""``make run`` installs only what the demo needs, visibly; ``make test`` adds the rest.

Issue 17 item 10: a first ``make run`` was silent for 80 s while it installed every extra,
the test and lint tools included. The Makefile is read with ``make -n`` (nothing runs); the
demo's real imports are compared with the extras ``make run`` installs.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
pytestmark = [
    pytest.mark.multiprocess,
    pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed"),
]


def _dry_run(target: str, tmp_path: Path) -> list[str]:
    """The commands ``make TARGET`` would run for a fresh venv in ``tmp_path``."""
    out = subprocess.run(
        ["make", "-n", "-B", target, f"VENV={tmp_path / 'venv'}"],
        cwd=REPO, capture_output=True, text=True, timeout=30, check=True,
    ).stdout  # fmt: skip
    return out.splitlines()


def _installs(lines: list[str]) -> list[list[str]]:
    """The extras of each ``pip install -e '.[...]'`` line, in order."""
    found = []
    for line in lines:
        if "pip install" in line:
            assert " -q" not in line, f"pip must show its progress: {line}"
            m = re.search(r"\.\[([a-z0-9,]+)\]", line)
            assert m, line
            found.append(m.group(1).split(","))
    return found


def _extras() -> dict[str, list[str]]:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    result: dict[str, list[str]] = project["optional-dependencies"]
    return result


def test_make_run_installs_the_demo_extras_only(tmp_path: Path) -> None:
    installs = _installs(_dry_run("run", tmp_path))
    assert len(installs) == 1
    assert "dev" not in installs[0] and "record" not in installs[0]
    assert {"net", "web", "sim"} <= set(installs[0])


def test_make_test_installs_every_extra_and_the_browser(tmp_path: Path) -> None:
    lines = _dry_run("test", tmp_path)
    installs = _installs(lines)
    assert set(installs[-1]) == set(_extras())
    assert any("apt-get install" in line and "chromium" in line for line in lines)
    assert any("pytest" in line for line in lines)


DEMO_SCRIPT = """
import json, sys
from fawkes import Application
from fawkes.config import Configuration, default_config_dir
cfg = Configuration(defaults_dir=default_config_dir())
cfg.set_value("/fawkes/network/enable", False)  # the hub's imports are checked below
cfg.set_value("/fawkes/mainapp/executor", "inline")
cfg.set_value("/fawkes/mainapp/desired_loop_time", 0)
cfg.set_value("/fawkes/logging/targets", ["cache"])
cfg.set_value("/webview/port", 0, "uint")
with Application(cfg) as app:
    app.plugin_manager.load("demo")
    app.step(3)
import fawkes.net.hub  # /fawkes/network/enable is true in the shipped config
print(json.dumps(sorted({m.split(".")[0] for m in sys.modules})))
"""


def test_the_demo_imports_nothing_make_run_does_not_install(tmp_path: Path) -> None:
    run_extras = _installs(_dry_run("run", tmp_path))[0]
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    allowed = {re.split(r"[<>=\[ ]", r)[0].lower() for r in project["dependencies"]}
    for extra in run_extras:
        allowed |= {re.split(r"[<>=\[ ]", r)[0].lower() for r in _extras()[extra]}
    others = [r for name, reqs in _extras().items() if name not in run_extras for r in reqs]
    not_installed = {re.split(r"[<>=\[ ]", r)[0].lower() for r in others} - allowed
    out = subprocess.run(
        [sys.executable, "-c", DEMO_SCRIPT],
        capture_output=True, text=True, timeout=50, check=True, cwd=tmp_path,
    ).stdout  # fmt: skip
    modules = json.loads(out.strip().splitlines()[-1])
    owners = packages_distributions()
    used = {d.lower() for m in modules for d in owners.get(m, []) if d.lower() != "fawkes-py"}
    # Dependencies of the extras (anyio, h11, ...) come with them; the other extras' must not.
    assert not used & not_installed, f"make run lacks: {sorted(used & not_installed)}"
    for direct in ("numpy", "starlette", "uvicorn", "zenoh"):
        assert direct in modules, f"the demo should import {direct}"
    assert {"numpy", "starlette", "uvicorn", "eclipse-zenoh"} <= used
    assert {"numpy", "starlette", "uvicorn", "eclipse-zenoh"} <= allowed
