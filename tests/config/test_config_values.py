"""Value types: typed getters and setters, conversions, set_value inference, lists, paths."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import cast

import pytest

from fawkes.config import Configuration
from fawkes.errors import (
    ConfigEntryNotFoundError,
    ConfigError,
    ConfigTypeMismatchError,
)


@pytest.fixture
def cfg() -> Iterator[Configuration]:
    with Configuration() as config:
        yield config


def test_empty_configuration_has_no_values(cfg: Configuration) -> None:
    assert cfg.search() == []
    assert not cfg.exists("/fawkes/network/enable")
    assert cfg.get_bool("/fawkes/network/enable", False) is False


@pytest.mark.parametrize(
    ("setter", "getter", "value", "type_name"),
    [
        ("set_int", "get_int", -5, "int"),
        ("set_int", "get_int", 7, "int"),
        ("set_uint", "get_uint", 2**64 - 1, "uint"),
        ("set_float", "get_float", 0.25, "float"),
        ("set_bool", "get_bool", True, "bool"),
        ("set_string", "get_string", "hello wörld", "string"),
        ("set_ints", "get_ints", [-1, 0, 2**63 - 1], "int[]"),
        ("set_uints", "get_uints", [0, 2**64 - 1], "uint[]"),
        ("set_floats", "get_floats", [0.5, -1.5], "float[]"),
        ("set_bools", "get_bools", [True, False], "bool[]"),
        ("set_strings", "get_strings", ["a", "b c"], "string[]"),
    ],
)
def test_typed_set_and_get_round_trip(
    cfg: Configuration, setter: str, getter: str, value: object, type_name: str
) -> None:
    getattr(cfg, setter)("/t/v", value)
    assert getattr(cfg, getter)("/t/v") == value
    assert cfg.get_value("/t/v") == value
    assert cfg.get_type("/t/v") == type_name


def test_missing_path_raises_not_found_naming_path(cfg: Configuration) -> None:
    with pytest.raises(ConfigEntryNotFoundError, match="/no/such/path") as info:
        cfg.get_int("/no/such/path")
    assert info.value.path == "/no/such/path"
    assert isinstance(info.value, KeyError)
    assert isinstance(info.value, ConfigError)
    for getter in ("get_uint", "get_float", "get_bool", "get_string", "get_value", "get_ints"):
        with pytest.raises(ConfigEntryNotFoundError):
            getattr(cfg, getter)("/no/such/path")


def test_default_argument_is_returned_only_for_missing_path(cfg: Configuration) -> None:
    assert cfg.get_int("/a", 3) == 3
    assert cfg.get_string("/a", None) is None
    assert cfg.get_value("/a", "x") == "x"
    assert cfg.get_strings("/a", []) == []
    cfg.set_string("/a", "text")
    assert cfg.get_string("/a", "other") == "text"
    # a value of the wrong type is an error even with a default
    with pytest.raises(ConfigTypeMismatchError):
        cfg.get_int("/a", 3)


def test_wrong_type_names_path_stored_type_and_asked_type(cfg: Configuration) -> None:
    cfg.set_uint("/x/count", 4)
    with pytest.raises(ConfigTypeMismatchError) as info:
        cfg.get_string("/x/count")
    message = str(info.value)
    assert "/x/count" in message and "uint" in message and "string" in message
    assert info.value.path == "/x/count"
    assert isinstance(info.value, TypeError)


def test_get_int_accepts_uint_that_fits(cfg: Configuration) -> None:
    cfg.set_uint("/u", 2**63 - 1)
    assert cfg.get_int("/u") == 2**63 - 1
    cfg.set_uint("/u", 2**63)
    with pytest.raises(ConfigTypeMismatchError, match="/u"):
        cfg.get_int("/u")


def test_get_uint_accepts_non_negative_int_only(cfg: Configuration) -> None:
    cfg.set_int("/i", 5)
    assert cfg.get_uint("/i") == 5
    cfg.set_int("/i", -1)
    with pytest.raises(ConfigTypeMismatchError, match="negative"):
        cfg.get_uint("/i")


def test_get_float_of_an_int_gives_a_float(cfg: Configuration) -> None:
    cfg.set_int("/i", -3)
    cfg.set_uint("/u", 3)
    assert cfg.get_float("/i") == -3.0 and isinstance(cfg.get_float("/i"), float)
    assert isinstance(cfg.get_float("/u"), float)
    cfg.set_uints("/l", [1, 2])
    assert cfg.get_floats("/l") == [1.0, 2.0]
    assert all(isinstance(x, float) for x in cfg.get_floats("/l"))


def test_no_conversion_between_bool_numbers_and_strings(cfg: Configuration) -> None:
    cfg.set_bool("/b", True)
    cfg.set_float("/f", 1.0)
    cfg.set_string("/s", "1")
    with pytest.raises(ConfigTypeMismatchError):
        cfg.get_int("/b")
    with pytest.raises(ConfigTypeMismatchError):
        cfg.get_int("/f")
    with pytest.raises(ConfigTypeMismatchError):
        cfg.get_bool("/s")
    with pytest.raises(ConfigTypeMismatchError):
        cfg.get_float("/s")


def test_scalar_getter_rejects_list_and_list_getter_rejects_scalar(cfg: Configuration) -> None:
    cfg.set_ints("/l", [1])
    cfg.set_int("/s", 1)
    with pytest.raises(ConfigTypeMismatchError, match=r"int\[\]"):
        cfg.get_int("/l")
    with pytest.raises(ConfigTypeMismatchError):
        cfg.get_ints("/s")


def test_list_getters_convert_elementwise_and_accept_empty(cfg: Configuration) -> None:
    cfg.set_ints("/l", [1, -2])
    with pytest.raises(ConfigTypeMismatchError, match="negative"):
        cfg.get_uints("/l")
    cfg.set_uints("/l", [1, 2])
    assert cfg.get_ints("/l") == [1, 2]
    cfg.set_strings("/e", [])
    assert cfg.get_ints("/e") == [] and cfg.get_bools("/e") == []
    with pytest.raises(ConfigTypeMismatchError):
        cfg.get_strings("/l")


def test_returned_lists_are_copies(cfg: Configuration) -> None:
    cfg.set_default_strings("/d", ["a"])
    cfg.get_strings("/d").append("b")
    value = cfg.get_value("/d")
    assert isinstance(value, list)
    cast(list[str], value).append("c")
    assert cfg.get_strings("/d") == ["a"]


@pytest.mark.parametrize(
    ("setter", "value"),
    [
        ("set_uint", -1),
        ("set_uint", 2**64),
        ("set_int", "x"),
        ("set_int", 1.5),
        ("set_int", True),
        ("set_int", 2**63),
        ("set_int", -(2**63) - 1),
        ("set_uint", False),
        ("set_float", "1.0"),
        ("set_float", True),
        ("set_bool", 1),
        ("set_bool", "true"),
        ("set_string", 5),
        ("set_string", None),
        ("set_ints", [1, "2"]),
        ("set_ints", "12"),
        ("set_uints", [1, -1]),
        ("set_bools", [True, 0]),
        ("set_strings", ["a", 1]),
        ("set_default_uint", -1),
        ("set_default_int", "x"),
        ("set_default_bool", 0),
    ],
)
def test_setters_check_types(cfg: Configuration, setter: str, value: object) -> None:
    with pytest.raises(ConfigTypeMismatchError, match="/t/p"):
        getattr(cfg, setter)("/t/p", value)
    assert not cfg.exists("/t/p")


def test_set_float_accepts_int(cfg: Configuration) -> None:
    cfg.set_float("/f", 2)
    assert cfg.get_type("/f") == "float"
    assert cfg.get_value("/f") == 2.0 and isinstance(cfg.get_value("/f"), float)


def test_special_floats_survive(cfg: Configuration) -> None:
    cfg.set_float("/inf", math.inf)
    cfg.set_float("/nan", math.nan)
    assert cfg.get_float("/inf") == math.inf
    assert math.isnan(cfg.get_float("/nan"))


@pytest.mark.parametrize(
    ("value", "type_name", "expected"),
    [
        (True, "bool", True),
        (False, "bool", False),
        (0, "uint", 0),
        (5, "uint", 5),
        (-5, "int", -5),
        (1.5, "float", 1.5),
        ("s", "string", "s"),
        ([1, 2], "uint[]", [1, 2]),
        ([1, -2], "int[]", [1, -2]),
        ((1, 2.5), "float[]", [1.0, 2.5]),
        ([True, False], "bool[]", [True, False]),
        (["a"], "string[]", ["a"]),
        ([], "string[]", []),
    ],
)
def test_set_value_infers_type(
    cfg: Configuration, value: object, type_name: str, expected: object
) -> None:
    cfg.set_value("/v", value)
    assert cfg.get_type("/v") == type_name
    assert cfg.get_value("/v") == expected


@pytest.mark.parametrize(
    "value", [[1, "a"], [True, 1], [1.5, False], [None], [[1]], None, {"a": 1}, b"x", 2**64]
)
def test_set_value_rejects_mixed_and_unsupported(cfg: Configuration, value: object) -> None:
    with pytest.raises(ConfigTypeMismatchError, match="/v"):
        cfg.set_value("/v", value)
    assert not cfg.exists("/v")


def test_set_value_with_explicit_type(cfg: Configuration) -> None:
    cfg.set_value("/v", 3, "int")
    assert cfg.get_type("/v") == "int"
    cfg.set_value("/v", [1, 2], "float[]")
    assert cfg.get_value("/v") == [1.0, 2.0]
    with pytest.raises(ConfigTypeMismatchError):
        cfg.set_value("/v", -1, "uint")
    with pytest.raises(ValueError, match="complex"):
        cfg.set_value("/v", 1, "complex")


@pytest.mark.parametrize("path", ["a/b", "", "/", "/a/", "/a//b", "relative"])
def test_paths_must_be_absolute_and_well_formed(cfg: Configuration, path: str) -> None:
    with pytest.raises(ValueError, match=repr(path).replace("[", r"\[")):
        cfg.set_int(path, 1)
    with pytest.raises(ValueError):
        cfg.get_int(path)
    with pytest.raises(ValueError):
        cfg.exists(path)


def test_search_prefix_must_start_with_slash(cfg: Configuration) -> None:
    with pytest.raises(ValueError, match="fawkes"):
        cfg.search("fawkes")
