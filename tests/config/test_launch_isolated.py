"""``isolated:`` in a launch file runs the named plugins in worker processes (SPEC §16)."""

from __future__ import annotations

from pathlib import Path

import pytest

from fawkes.config import TypedValue, load_launch_file
from fawkes.errors import ConfigError


def test_isolated_plugins_become_config_values(tmp_path: Path) -> None:
    f = tmp_path / "robot.yaml"
    f.write_text("plugins: [sim, navigator, localization]\nisolated: navigator, localization\n")
    launch = load_launch_file(f)
    assert launch.plugins == ["sim", "navigator", "localization"]
    assert launch.values == {
        "/fawkes/plugins/navigator/isolated": TypedValue("bool", True),
        "/fawkes/plugins/localization/isolated": TypedValue("bool", True),
    }


@pytest.mark.parametrize("bad", ["../evil", "/abs/path", "a b"])
def test_an_isolated_entry_must_be_a_plugin_name(tmp_path: Path, bad: str) -> None:
    f = tmp_path / "robot.yaml"
    f.write_text(f"isolated: [{bad!r}]\n")
    with pytest.raises(ConfigError, match="is not a plugin name: a plugin name is a dotted"):
        load_launch_file(f)
