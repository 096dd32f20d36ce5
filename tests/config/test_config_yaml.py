"""YAML default layer: config.yaml, conf.d order, includes, scalar rules, bad input."""

from __future__ import annotations

import math
import socket
from pathlib import Path

import pytest

from fawkes.config import Configuration, default_config_dir, load_defaults, parse_value
from fawkes.errors import ConfigError


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def values(location: Path) -> dict[str, object]:
    return {path: tv.public() for path, tv in load_defaults(location).items()}


def test_nested_mappings_give_paths_and_slash_keys(tmp_path: Path) -> None:
    write(
        tmp_path / "config.yaml",
        "a:\n  b:\n    c: 1\n  d: text\nballposlog/log_level: 0\n/abs/key: true\n",
    )
    assert values(tmp_path) == {
        "/a/b/c": 1,
        "/a/d": "text",
        "/ballposlog/log_level": 0,
        "/abs/key": True,
    }


def test_conf_d_files_in_name_order_override_config_yaml(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "x: {v: main, w: main, only_main: 1}\n")
    write(tmp_path / "conf.d" / "20_b.yaml", "x: {v: b}\n")
    write(tmp_path / "conf.d" / "10_a.yaml", "x: {v: a, w: a}\n")
    write(tmp_path / "conf.d" / ".hidden.yaml", "x: {v: hidden}\n")
    write(tmp_path / "conf.d" / "notes.txt", "x: {v: txt}\n")
    assert values(tmp_path) == {"/x/v": "b", "/x/w": "a", "/x/only_main": 1}


def test_conf_d_without_config_yaml(tmp_path: Path) -> None:
    write(tmp_path / "conf.d" / "a.yaml", "k: 1\n")
    assert values(tmp_path) == {"/k": 1}


def test_empty_directory_and_empty_files(tmp_path: Path) -> None:
    assert values(tmp_path) == {}
    write(tmp_path / "config.yaml", "# only a comment\n")
    write(tmp_path / "conf.d" / "a.yaml", "")
    write(tmp_path / "conf.d" / "b.yaml", "---\n")
    assert values(tmp_path) == {}


def test_include_key_relative_to_including_file(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "include: [sub/extra.yaml]\nv: main\nw: main\n")
    write(tmp_path / "sub" / "extra.yaml", "include: deeper.yaml\nv: extra\n")
    write(tmp_path / "sub" / "deeper.yaml", "w: deeper\n")
    assert values(tmp_path) == {"/v": "extra", "/w": "deeper"}


def test_fawkes_meta_document_with_tags(tmp_path: Path) -> None:
    write(
        tmp_path / "config.yaml",
        "%YAML 1.2\n%TAG ! tag:fawkesrobotics.org,cfg/\n---\n"
        "include:\n  - !ignore-missing conf.d/\n  - !ignore-missing missing.yaml\n"
        "  - !host-specific host.yaml\n"
        "---\nfawkes:\n  mainapp:\n    net:\n      tcp_port: !tcp-port 1910\n"
        "include_value_elsewhere: {include: 1}\n",
    )
    write(tmp_path / "conf.d" / "a.yaml", "fawkes: {mainapp: {from_conf_d: yes}}\n")
    write(tmp_path / "host.yaml", "fawkes: {mainapp: {from_conf_d: no}}\n")
    assert values(tmp_path) == {
        "/fawkes/mainapp/net/tcp_port": 1910,
        "/fawkes/mainapp/from_conf_d": False,  # the host-specific file comes last
        "/include_value_elsewhere/include": 1,
    }


def test_host_specific_file_may_be_missing(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "include: [!host-specific host.yaml]\na: 1\n")
    assert values(tmp_path) == {"/a": 1}


def test_includes_are_read_depth_first_in_order(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "include: [base.yaml, override.yaml]\nk: main\n")
    write(tmp_path / "base.yaml", "include: [base_more.yaml]\nk: base\n")
    write(tmp_path / "base_more.yaml", "k: base_more\nonly_base_more: 1\n")
    write(tmp_path / "override.yaml", "k: override\n")
    assert values(tmp_path) == {"/k": "override", "/only_base_more": 1}


def test_conf_d_overrides_files_included_by_config_yaml(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "include: [extra.yaml]\n")
    write(tmp_path / "extra.yaml", "k: extra\n")
    write(tmp_path / "conf.d" / "a.yaml", "k: conf_d\n")
    assert values(tmp_path) == {"/k": "conf_d"}


def test_own_directory_on_top_of_shipped_defaults(tmp_path: Path) -> None:
    shipped = default_config_dir() / "config.yaml"
    write(tmp_path / "config.yaml", f"include: [{str(shipped)!r}]\n")
    write(tmp_path / "conf.d" / "robot.yaml", "fawkes: {mainapp: {desired_loop_time: 10000}}\n")
    with Configuration(tmp_path) as cfg:
        assert cfg.get_uint("/fawkes/mainapp/desired_loop_time") == 10000
        assert cfg.get_uint("/webview/port") == 8088  # from the shipped conf.d


def test_long_include_chain(tmp_path: Path) -> None:
    count = 1200  # deeper than the interpreter's recursion limit
    write(tmp_path / "config.yaml", "include: [f0.yaml]\n")
    for i in range(count):
        write(tmp_path / f"f{i}.yaml", f"include: [f{i + 1}.yaml]\nlast: {i}\n")
    write(tmp_path / f"f{count}.yaml", "end: true\n")
    assert values(tmp_path) == {"/last": count - 1, "/end": True}


def test_include_glob_and_directory(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "include: ['parts/*.yaml', dir/]\n")
    write(tmp_path / "parts" / "b.yaml", "p: b\n")
    write(tmp_path / "parts" / "a.yaml", "p: a\nq: a\n")
    write(tmp_path / "dir" / "x.yaml", "q: x\n")
    assert values(tmp_path) == {"/p": "b", "/q": "x"}
    write(tmp_path / "config.yaml", "include: ['nomatch/*.yaml']\nz: 1\n")
    assert values(tmp_path) == {"/z": 1}


def test_include_host_name_substitution(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "include: ['robot-$host.yaml']\n")
    write(tmp_path / f"robot-{socket.gethostname()}.yaml", "h: 1\n")
    assert values(tmp_path) == {"/h": 1}


def test_each_file_is_read_once(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "include: [conf.d/, config.yaml]\nv: main\n")
    write(tmp_path / "conf.d" / "a.yaml", "include: [../config.yaml]\nv: a\n")
    assert values(tmp_path) == {"/v": "a"}


def test_missing_include_is_an_error_naming_file(tmp_path: Path) -> None:
    main = write(tmp_path / "config.yaml", "a: 1\ninclude:\n  - nothere.yaml\n")
    with pytest.raises(ConfigError) as info:
        load_defaults(tmp_path)
    assert "nothere.yaml" in str(info.value) and f"{main}:3" in str(info.value)
    write(tmp_path / "config.yaml", "include: [nodir/]\n")
    with pytest.raises(ConfigError, match="nodir"):
        load_defaults(tmp_path)


def test_missing_defaults_dir(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="nowhere"):
        Configuration(tmp_path / "nowhere")


def test_single_file_as_defaults(tmp_path: Path) -> None:
    file = write(tmp_path / "robot.yaml", "include: [more.yaml]\na: 1\n")
    write(tmp_path / "more.yaml", "b: 2\n")
    with Configuration(file) as cfg:
        assert cfg.get_uint("/a") == 1 and cfg.get_uint("/b") == 2


def test_later_scalar_replaces_subtree_and_vice_versa(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "a: {b: 1, c: 2}\nx: 5\n")
    write(tmp_path / "conf.d" / "1.yaml", "a: 7\nx: {y: 1}\n")
    assert values(tmp_path) == {"/a": 7, "/x/y": 1}


@pytest.mark.parametrize(
    ("text", "type_name", "value"),
    [
        ("0", "uint", 0),
        ("42", "uint", 42),
        ("-42", "int", -42),
        ("+7", "uint", 7),
        ("007", "uint", 7),
        ("1_000", "uint", 1000),
        ("0x1F", "uint", 31),
        ("0o17", "uint", 15),
        ("18446744073709551615", "uint", 2**64 - 1),
        ("-9223372036854775808", "int", -(2**63)),
        ("1.5", "float", 1.5),
        ("-0.5", "float", -0.5),
        ("1e3", "float", 1000.0),
        ("2.", "float", 2.0),
        (".5", "float", 0.5),
        (".inf", "float", math.inf),
        ("-.inf", "float", -math.inf),
        ("true", "bool", True),
        ("False", "bool", False),
        ("yes", "bool", True),
        ("off", "bool", False),
        ("'5'", "string", "5"),
        ('"true"', "string", "true"),
        ("text", "string", "text"),
        ("127.0.0.1", "string", "127.0.0.1"),
        ("2024-01-02", "string", "2024-01-02"),
        ("1:30", "string", "1:30"),
        ("!!str 12", "string", "12"),
        ("!!float 3", "float", 3.0),
        ("[1, 2]", "uint[]", [1, 2]),
        ("[1, -2]", "int[]", [1, -2]),
        ("[1, 2.5]", "float[]", [1.0, 2.5]),
        ("[a, 'b']", "string[]", ["a", "b"]),
        ("[true, no]", "bool[]", [True, False]),
        ("[]", "string[]", []),
    ],
)
def test_yaml_scalar_types(tmp_path: Path, text: str, type_name: str, value: object) -> None:
    write(tmp_path / "config.yaml", f"k: {text}\n")
    typed = load_defaults(tmp_path)["/k"]
    assert typed.type == type_name
    assert typed.public() == value


def test_block_list_and_nan(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "l:\n  - a\n  - b\nn: .nan\n")
    with Configuration(tmp_path) as cfg:
        assert cfg.get_strings("/l") == ["a", "b"]
        assert math.isnan(cfg.get_float("/n"))


def test_aliases_and_merge_keys(tmp_path: Path) -> None:
    write(
        tmp_path / "config.yaml",
        "base: &base {speed: 1, name: base}\nrobot:\n  <<: *base\n  name: robot\ncopy: *base\n",
    )
    assert values(tmp_path) == {
        "/base/speed": 1,
        "/base/name": "base",
        "/robot/speed": 1,
        "/robot/name": "robot",
        "/copy/speed": 1,
        "/copy/name": "base",
    }


def test_syntax_error_names_file_and_line(tmp_path: Path) -> None:
    bad = write(tmp_path / "conf.d" / "bad.yaml", "good: 1\nlist: [1, 2\nother: 3\n")
    with pytest.raises(ConfigError) as info:
        Configuration(tmp_path)
    message = str(info.value)
    assert str(bad) in message
    assert f"{bad}:3" in message or f"{bad}:4" in message
    write(bad, "a: 1\n  b: 2\n")
    with pytest.raises(ConfigError, match=rf"{bad}:2"):
        load_defaults(tmp_path)


@pytest.mark.parametrize(
    ("text", "line", "path", "shown"),
    [
        ("a:\n  b: null\n", 2, "/a/b", "null"),
        ("a:\n  b:\n", 2, "/a/b", "''"),
        ("a:\n  - x: 1\n", 2, "/a", "'x'"),
        ("a:\n  - [1, 2]\n", 2, "/a", "'1'"),
        ("a: [1, x]\n", 1, "/a", "'x'"),
        ("a: [true, 1]\n", 1, "/a", "True"),
        ("a: !!binary aGVsbG8=\n", 1, "/a", "aGVsbG8="),
        ("a: !unknown 5\n", 1, "/a", "'5'"),
        ("a: !tcp-port 70000\n", 1, "/a", "70000"),
        ("a: !ipv4 300.1.1.1\n", 1, "/a", "300.1.1.1"),
        ("a: 18446744073709551616\n", 1, "/a", "18446744073709551616"),
    ],
)
def test_unsupported_values_name_file_line_path_value(
    tmp_path: Path, text: str, line: int, path: str, shown: str
) -> None:
    file = write(tmp_path / "config.yaml", text)
    with pytest.raises(ConfigError) as info:
        load_defaults(tmp_path)
    message = str(info.value)
    assert f"{file}:{line}" in message
    assert path in message
    assert shown in message
    assert info.value.path == path


def test_top_level_must_be_mapping(tmp_path: Path) -> None:
    file = write(tmp_path / "config.yaml", "- a\n- b\n")
    with pytest.raises(ConfigError, match=str(file)):
        load_defaults(tmp_path)


def test_meta_document_only_takes_include(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "include: []\nvalue: 1\n---\nother: 2\n")
    with pytest.raises(ConfigError, match="meta document"):
        load_defaults(tmp_path)


def test_invalid_utf8_names_file(tmp_path: Path) -> None:
    file = tmp_path / "config.yaml"
    file.write_bytes(b"a: \xff\xfe\n")
    with pytest.raises(ConfigError, match=str(file)):
        load_defaults(tmp_path)


def test_two_host_specific_files_are_an_error(tmp_path: Path) -> None:
    write(tmp_path / "config.yaml", "include: [!host-specific a.yaml, !host-specific b.yaml]\n")
    with pytest.raises(ConfigError, match="host-specific"):
        load_defaults(tmp_path)


def test_parse_value() -> None:
    assert parse_value("5") == 5
    assert parse_value("-1") == -1
    assert parse_value("[1, 2.5]") == [1.0, 2.5]
    assert parse_value("'5'") == "5"
    assert parse_value("on") is True
    with pytest.raises(ConfigError):
        parse_value("{a: 1}")
    with pytest.raises(ConfigError):
        parse_value("null")
    with pytest.raises(ConfigError):
        parse_value("[1, 2")


def test_alias_bomb_is_refused(tmp_path: Path) -> None:
    lines = ["l0: &l0 {a: 1, b: 2, c: 3, d: 4, e: 5, f: 6, g: 7, h: 8, i: 9, j: 10}"]
    for level in range(1, 9):
        refs = ", ".join(f"k{n}: *l{level - 1}" for n in range(10))
        lines.append(f"l{level}: &l{level} {{{refs}}}")
    file = write(tmp_path / "config.yaml", "\n".join(lines) + "\n")
    with pytest.raises(ConfigError, match=str(file)):
        load_defaults(tmp_path)
