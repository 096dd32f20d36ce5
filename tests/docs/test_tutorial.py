"""docs/tutorial.md: its launch file works with its plugin (the Python blocks run in
``test_doc_blocks.py``)."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from fawkes import Application
from fawkes.config import Configuration, default_config_dir, load_launch_file

TUTORIAL = Path(__file__).resolve().parents[2] / "docs" / "tutorial.md"


def _block(lang: str, first_line: str | None = None) -> str:
    blocks = re.findall(rf"^```{lang}\n(.*?)^```", TUTORIAL.read_text(), flags=re.S | re.M)
    return next(b for b in blocks if first_line is None or b.startswith(first_line))


def test_the_launch_file_runs_the_wanderer_with_its_config(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "wanderer.py").write_text(_block("python", "# wanderer.py"))
    (tmp_path / "robot.yaml").write_text(_block("yaml"))
    launch = load_launch_file(tmp_path / "robot.yaml")
    assert launch.name == "wanderbot"
    assert launch.plugins == ["sim", "localization", "webview", "wanderer"]
    assert launch.plugin_paths == [tmp_path.resolve()]
    config = Configuration(defaults_dir=default_config_dir())
    for path, value in launch.values.items():
        config.set_default_value(path, value.public(), value.type)
    config.set_default_value("/fawkes/network/enable", False)
    config.set_default_value("/fawkes/mainapp/executor", "inline")
    config.set_default_value("/fawkes/mainapp/desired_loop_time", 0)
    config.set_default_value("/fawkes/logging/targets", ["cache"])
    assert config.get_uint("/webview/port") == 8089
    try:
        with Application(config) as app:
            app.plugin_manager.loader.paths[0:0] = launch.plugin_paths
            for plugin in ("sim", "wanderer"):  # the web view would bind a port
                app.plugin_manager.load(plugin)
            app.step(2)
            [thread] = app.plugin_manager.threads_of("wanderer")
            assert thread.clearance == 0.9  # type: ignore[attr-defined]
    finally:
        config.close()
        sys.modules.pop("fawkes_plugin_wanderer", None)
