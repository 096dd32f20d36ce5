"""Change handlers: prefix matching, set/erase events, erase over a default, failing handlers."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from pathlib import Path

import pytest

from fawkes.config import ChangeHandler, Configuration, ConfigurationChangeHandler, ConfigValue


class Recorder(ConfigurationChangeHandler):
    def __init__(self, prefix: str = "") -> None:
        super().__init__(prefix)
        self.events: list[tuple[str, str, object]] = []

    def config_value_changed(self, path: str, value: ConfigValue) -> None:
        self.events.append(("changed", path, value))

    def config_value_erased(self, path: str) -> None:
        self.events.append(("erased", path, None))


@pytest.fixture
def cfg(tmp_path: Path) -> Iterator[Configuration]:
    (tmp_path / "config.yaml").write_text("robot:\n  speed: 2\n", encoding="utf-8")
    with Configuration(tmp_path) as config:
        yield config


def test_base_class_is_a_no_op_handler(cfg: Configuration) -> None:
    handler = ConfigurationChangeHandler("/robot/")
    assert isinstance(handler, ChangeHandler)
    cfg.add_change_handler(handler)
    cfg.set_uint("/robot/speed", 3)
    cfg.erase("/robot/speed")
    assert cfg.get_uint("/robot/speed") == 2


def test_handler_hears_changes_below_its_prefix_only(cfg: Configuration) -> None:
    robot, everything = Recorder("/robot/"), Recorder()
    cfg.add_change_handler(robot)
    cfg.add_change_handler(everything)
    cfg.set_uint("/robot/speed", 3)
    cfg.set_strings("/robot/names", ["a"])
    cfg.set_bool("/other/flag", True)
    assert robot.events == [
        ("changed", "/robot/speed", 3),
        ("changed", "/robot/names", ["a"]),
    ]
    assert everything.events[-1] == ("changed", "/other/flag", True)
    assert len(everything.events) == 3


def test_erase_over_default_reports_changed_with_default(cfg: Configuration) -> None:
    handler = Recorder("/robot")
    cfg.add_change_handler(handler)
    cfg.set_uint("/robot/speed", 9)
    cfg.erase("/robot/speed")
    assert handler.events == [
        ("changed", "/robot/speed", 9),
        ("changed", "/robot/speed", 2),
    ]


def test_erase_without_default_reports_erased(cfg: Configuration) -> None:
    handler = Recorder("/robot")
    cfg.add_change_handler(handler)
    cfg.set_int("/robot/new", -1)
    cfg.erase("/robot/new")
    cfg.erase("/robot/new")  # nothing left: no event
    assert handler.events == [("changed", "/robot/new", -1), ("erased", "/robot/new", None)]


def test_default_changes_are_reported_when_visible(cfg: Configuration) -> None:
    handler = Recorder("/robot/")
    cfg.add_change_handler(handler)
    cfg.set_default_uint("/robot/speed", 4)
    cfg.set_uint("/robot/speed", 5)
    cfg.set_default_uint("/robot/speed", 6)  # hidden by the host value: no event
    cfg.erase_default("/robot/speed")  # hidden as well
    cfg.set_default_float("/robot/accel", 0.5)
    cfg.erase_default("/robot/accel")
    assert handler.events == [
        ("changed", "/robot/speed", 4),
        ("changed", "/robot/speed", 5),
        ("changed", "/robot/accel", 0.5),
        ("erased", "/robot/accel", None),
    ]


def test_remove_change_handler_and_double_add(cfg: Configuration) -> None:
    handler = Recorder()
    cfg.add_change_handler(handler)
    cfg.add_change_handler(handler)
    cfg.set_int("/a", 1)
    assert len(handler.events) == 1
    cfg.remove_change_handler(handler)
    cfg.remove_change_handler(handler)  # not registered: ignored
    cfg.set_int("/a", 2)
    assert len(handler.events) == 1


def test_failing_handler_is_logged_and_does_not_break_set(
    cfg: Configuration, caplog: pytest.LogCaptureFixture
) -> None:
    class Broken(ConfigurationChangeHandler):
        def config_value_changed(self, path: str, value: ConfigValue) -> None:
            raise RuntimeError("handler bug")

        def config_value_erased(self, path: str) -> None:
            raise RuntimeError("handler bug on erase")

    after = Recorder()
    cfg.add_change_handler(Broken())
    cfg.add_change_handler(after)
    with caplog.at_level(logging.ERROR, logger="fawkes.config"):
        cfg.set_int("/x", 1)
        cfg.erase("/x")
    assert cfg.exists("/x") is False
    assert after.events == [("changed", "/x", 1), ("erased", "/x", None)]
    records = [r for r in caplog.records if r.name == "fawkes.config"]
    assert len(records) == 2
    assert records[0].exc_info is not None and "handler bug" in str(records[0].exc_info[1])
    assert "/x" in records[0].getMessage()


def test_handler_may_read_configuration_in_callback(cfg: Configuration) -> None:
    seen: list[int] = []

    class Reader(ConfigurationChangeHandler):
        def config_value_changed(self, path: str, value: ConfigValue) -> None:
            seen.append(cfg.get_uint(path))

    cfg.add_change_handler(Reader("/robot/"))
    cfg.set_uint("/robot/speed", 8)
    assert seen == [8]


def test_duck_typed_handler_and_bad_prefix(cfg: Configuration) -> None:
    class Duck:
        prefix = "/d/"

        def __init__(self) -> None:
            self.paths: list[str] = []

        def config_value_changed(self, path: str, value: ConfigValue) -> None:
            self.paths.append(path)

        def config_value_erased(self, path: str) -> None:
            self.paths.append("-" + path)

    duck = Duck()
    cfg.add_change_handler(duck)
    cfg.set_int("/d/x", 1)
    cfg.erase("/d/x")
    assert duck.paths == ["/d/x", "-/d/x"]
    with pytest.raises(ValueError, match="robot"):
        ConfigurationChangeHandler("robot")
    bad = Duck()
    bad.prefix = "no-slash"
    with pytest.raises(ValueError, match="no-slash"):
        cfg.add_change_handler(bad)
