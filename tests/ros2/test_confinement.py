"""rclpy is imported by the ros2 plugin's thread only: nothing else of fawkes-py needs it."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.multiprocess

SRC = Path(__file__).resolve().parents[2] / "src" / "fawkes"
ROS_MODULES = ("rclpy", "std_msgs", "sensor_msgs", "geometry_msgs", "nav_msgs", "rosgraph_msgs",
               "builtin_interfaces")  # fmt: skip


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_only_the_ros2_plugin_imports_ros_modules() -> None:
    offenders = []
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC)
        if rel.parts[:2] == ("plugins", "ros2"):
            continue
        bad = _imports(path) & set(ROS_MODULES)
        if bad:
            offenders.append(f"{rel}: {sorted(bad)}")
    assert offenders == []
    # and the plugin itself imports them inside functions of thread.py only
    plugin = SRC / "plugins" / "ros2"
    top_level = set()
    for path in plugin.glob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:
            if isinstance(node, ast.Import | ast.ImportFrom):
                mods = (
                    [a.name for a in node.names]
                    if isinstance(node, ast.Import)
                    else [node.module or ""]
                )
                top_level.update(m.split(".")[0] for m in mods)
    assert not top_level & set(ROS_MODULES)


def test_importing_fawkes_and_the_plugin_does_not_load_rclpy() -> None:
    code = (
        "import sys, fawkes, fawkes.app, fawkes.cli.main, fawkes.plugins.ros2;"
        "from fawkes.plugins.ros2 import parse_settings;"
        f"print(sorted(m for m in sys.modules if m.split('.')[0] in {ROS_MODULES!r}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_without_rclpy_the_plugin_fails_to_load_with_the_install_hint() -> None:
    code = (
        "import sys; sys.modules['rclpy'] = None\n"  # as if the ros2 extra were not installed
        "from fawkes import Application\n"
        "from fawkes.errors import PluginLoadError\n"
        "app = Application()\n"
        "try:\n"
        "    app.plugin_manager.load('ros2')\n"
        "except PluginLoadError as e:\n"
        "    print('ERR', e)\n"
        "print('LOADED', app.plugin_manager.loaded())\n"
        "app.stop()\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "pip install 'fawkes-py[ros2]'" in out.stdout
    assert "LOADED []" in out.stdout
    assert "Traceback" not in out.stdout
