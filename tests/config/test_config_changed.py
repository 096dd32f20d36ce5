"""Which host values differ from the defaults, and resetting them (issue 17 item 13)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fawkes.config import Configuration, ConfigurationChangeHandler


@pytest.fixture
def cfg(tmp_path: Path) -> Configuration:
    (tmp_path / "config.yaml").write_text(
        "robot:\n  speed: 1.5\n  name: rex\n  limits: [1, 2]\n  nan: .nan\nother: 1\n"
    )
    return Configuration(defaults_dir=tmp_path, db_path=tmp_path / "host.db")


def test_changed_lists_host_values_that_differ_from_the_defaults(cfg: Configuration) -> None:
    cfg.set_float("/robot/speed", 2.0)
    cfg.set_string("/robot/name", "rex")  # equal to the default: not a change
    cfg.set_uints("/robot/limits", [1, 3])
    cfg.set_float("/robot/nan", math.nan)  # NaN equals NaN here
    cfg.set_bool("/robot/new", True)  # no default at all
    assert [(e.path, e.value) for e in cfg.changed()] == [
        ("/robot/limits", [1, 3]),
        ("/robot/new", True),
        ("/robot/speed", 2.0),
    ]
    assert [e.path for e in cfg.changed("/robot/s")] == ["/robot/speed"]
    assert cfg.is_changed("/robot/speed") and not cfg.is_changed("/robot/name")
    assert not cfg.is_changed("/other")  # no host value
    hidden = cfg.default_entry("/robot/speed")
    assert hidden is not None and (hidden.value, hidden.is_default) == (1.5, True)
    assert cfg.default_entry("/robot/new") is None
    cfg.close()


def test_a_type_change_is_a_change(cfg: Configuration) -> None:
    cfg.set_value("/other", 1.0)  # float where the default is uint 1
    assert [e.path for e in cfg.changed()] == ["/other"]
    cfg.close()


class _Recorder(ConfigurationChangeHandler):
    def __init__(self) -> None:
        super().__init__("/")
        self.events: list[tuple[str, object]] = []

    def config_value_changed(self, path: str, value: object) -> None:
        self.events.append((path, value))

    def config_value_erased(self, path: str) -> None:
        self.events.append((path, None))


def test_reset_erases_host_values_below_a_prefix_and_handlers_hear_it(
    cfg: Configuration,
) -> None:
    cfg.set_float("/robot/speed", 2.0)
    cfg.set_bool("/robot/new", True)
    cfg.set_uint("/other", 5)
    rec = _Recorder()
    cfg.add_change_handler(rec)
    assert cfg.reset("/robot/") == ["/robot/new", "/robot/speed"]
    assert cfg.get_float("/robot/speed") == 1.5 and not cfg.exists("/robot/new")
    assert sorted(rec.events, key=str) == sorted(
        [("/robot/speed", 1.5), ("/robot/new", None)], key=str
    )
    assert cfg.reset() == ["/other"]
    assert cfg.reset() == []
    assert cfg.get_uint("/other") == 1
    with pytest.raises(ValueError):
        cfg.reset("robot")
    cfg.close()


def test_reset_is_durable_in_the_database(tmp_path: Path, cfg: Configuration) -> None:
    cfg.set_float("/robot/speed", 2.0)
    cfg.reset()
    cfg.close()
    with Configuration(db_path=tmp_path / "host.db") as again:
        assert not again.exists("/robot/speed")
