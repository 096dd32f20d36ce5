"""Default layer versus host values: override, erase, is_default, search, set_default."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from fawkes.config import ConfigEntry, Configuration
from fawkes.errors import ConfigEntryNotFoundError


@pytest.fixture
def defaults_dir(tmp_path: Path) -> Path:
    (tmp_path / "config.yaml").write_text(
        "fawkes:\n"
        "  mainapp:\n"
        "    desired_loop_time: 33333\n"
        "    executor: threaded\n"
        "  plugins:\n"
        "    paths: [a, b]\n"
        "other:\n"
        "  value: -2\n",
        encoding="utf-8",
    )
    return tmp_path


@pytest.fixture
def cfg(defaults_dir: Path) -> Iterator[Configuration]:
    with Configuration(defaults_dir) as config:
        yield config


def test_defaults_are_read_and_marked_default(cfg: Configuration) -> None:
    assert cfg.get_uint("/fawkes/mainapp/desired_loop_time") == 33333
    assert cfg.get_int("/other/value") == -2
    assert cfg.is_default("/fawkes/mainapp/desired_loop_time")
    assert cfg.exists("/fawkes/plugins/paths")
    assert cfg.defaults_dir is not None


def test_host_value_overrides_default_and_erase_shows_default_again(cfg: Configuration) -> None:
    path = "/fawkes/mainapp/desired_loop_time"
    cfg.set_uint(path, 10000)
    assert cfg.get_uint(path) == 10000
    assert not cfg.is_default(path)
    assert cfg.erase(path) is True
    assert cfg.get_uint(path) == 33333
    assert cfg.is_default(path)
    assert cfg.erase(path) is False  # no host value left: nothing happens
    assert cfg.get_uint(path) == 33333


def test_host_value_may_change_type_of_default(cfg: Configuration) -> None:
    cfg.set_string("/fawkes/mainapp/desired_loop_time", "fast")
    assert cfg.get_type("/fawkes/mainapp/desired_loop_time") == "string"
    cfg.erase("/fawkes/mainapp/desired_loop_time")
    assert cfg.get_type("/fawkes/mainapp/desired_loop_time") == "uint"


def test_erase_without_default_removes_the_path(cfg: Configuration) -> None:
    cfg.set_bool("/host/only", True)
    assert cfg.exists("/host/only")
    assert cfg.erase("/host/only")
    assert not cfg.exists("/host/only")
    with pytest.raises(ConfigEntryNotFoundError):
        cfg.get_bool("/host/only")


def test_is_default_of_missing_path_raises(cfg: Configuration) -> None:
    with pytest.raises(ConfigEntryNotFoundError, match="/nothing"):
        cfg.is_default("/nothing")


def test_set_default_changes_default_layer_only(cfg: Configuration, defaults_dir: Path) -> None:
    before = (defaults_dir / "config.yaml").read_text(encoding="utf-8")
    cfg.set_default_string("/fawkes/mainapp/executor", "inline")
    assert cfg.get_string("/fawkes/mainapp/executor") == "inline"
    assert cfg.is_default("/fawkes/mainapp/executor")
    cfg.set_default_int("/new/default", -1)
    assert cfg.get_entry("/new/default") == ConfigEntry("/new/default", "int", -1, True)
    assert (defaults_dir / "config.yaml").read_text(encoding="utf-8") == before
    with Configuration(defaults_dir) as fresh:
        assert fresh.get_string("/fawkes/mainapp/executor") == "threaded"
        assert not fresh.exists("/new/default")


def test_set_default_under_host_value_is_hidden_until_erase(cfg: Configuration) -> None:
    cfg.set_uint("/x", 1)
    cfg.set_default_uint("/x", 2)
    assert cfg.get_uint("/x") == 1
    cfg.erase("/x")
    assert cfg.get_uint("/x") == 2


def test_erase_default(cfg: Configuration) -> None:
    assert cfg.erase_default("/other/value") is True
    assert not cfg.exists("/other/value")
    assert cfg.erase_default("/other/value") is False
    cfg.set_int("/fawkes/mainapp/desired_loop_time", 5)
    cfg.erase_default("/fawkes/mainapp/desired_loop_time")
    assert cfg.get_int("/fawkes/mainapp/desired_loop_time") == 5  # host value stays
    cfg.erase("/fawkes/mainapp/desired_loop_time")
    assert not cfg.exists("/fawkes/mainapp/desired_loop_time")


def test_search_merges_layers_sorted_by_path(cfg: Configuration) -> None:
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 1)
    cfg.set_float("/fawkes/mainapp/aaa", 0.5)
    assert cfg.search("/fawkes/mainapp/") == [
        ConfigEntry("/fawkes/mainapp/aaa", "float", 0.5, False),
        ConfigEntry("/fawkes/mainapp/desired_loop_time", "uint", 1, False),
        ConfigEntry("/fawkes/mainapp/executor", "string", "threaded", True),
    ]
    everything = cfg.search()
    assert [e.path for e in everything] == sorted(e.path for e in everything)
    assert len(everything) == 5
    assert cfg.search("/fawkes/plugins") == [
        ConfigEntry("/fawkes/plugins/paths", "string[]", ["a", "b"], True)
    ]
    assert cfg.search("/nothing") == []


def test_search_prefix_is_a_string_prefix(cfg: Configuration) -> None:
    cfg.set_int("/fawkesnet/x", 1)
    assert [e.path for e in cfg.search("/fawkes/")] == [
        "/fawkes/mainapp/desired_loop_time",
        "/fawkes/mainapp/executor",
        "/fawkes/plugins/paths",
    ]
    assert "/fawkesnet/x" in [e.path for e in cfg.search("/fawkes")]


def test_search_entries_fields(cfg: Configuration) -> None:
    entry = cfg.search("/other/value")[0]
    assert entry.path == "/other/value"
    assert entry.type == "int"
    assert entry.value == -2
    assert entry.is_default is True


def test_value_and_subtree_at_same_path(cfg: Configuration) -> None:
    cfg.set_int("/fawkes/mainapp", 1)
    assert cfg.get_int("/fawkes/mainapp") == 1
    assert cfg.get_uint("/fawkes/mainapp/desired_loop_time") == 33333
