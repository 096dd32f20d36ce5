"""Hostile or broken config files end in one ``error:`` line naming the file and the key.

Issue 10 item 12: 5,000-deep nesting gave a ``RecursionError``, ``executor: bogus`` a
``ValueError`` and ``plugins: {paths: 5}`` a ``TypeError`` from ``fawkes run``; a list with
an unknown tag (``!!python/object/apply:...``) was read as a string list.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from fawkes import Application
from fawkes.config import Configuration, parse_value
from fawkes.config.yaml_loader import MAX_DEPTH, load_defaults
from fawkes.errors import ConfigError, ConfigTypeMismatchError, ConfigValueError


def _fawkes_run(tmp_path: Path, config_yaml: str) -> subprocess.CompletedProcess[str]:
    """``fawkes run`` on a config dir holding ``config_yaml`` (private runtime/state dirs)."""
    cfg = tmp_path / "cfg"
    cfg.mkdir()
    (cfg / "config.yaml").write_text(config_yaml)
    env = dict(os.environ)
    env.update(
        XDG_RUNTIME_DIR=str(tmp_path / "run"),
        XDG_STATE_HOME=str(tmp_path / "state"),
        PYTHONPATH=os.pathsep.join(p for p in sys.path if p),
    )
    (tmp_path / "run").mkdir(mode=0o700)
    return subprocess.run(
        [sys.executable, "-m", "fawkes.cli.main", "run", "--config-dir", str(cfg),
         "--config-db", str(tmp_path / "config.db"), "--name", "cfgtest"],
        capture_output=True, text=True, timeout=50, env=env, check=False,
    )  # fmt: skip


DEEP = "a: " + "{x: " * 5000 + "1" + "}" * 5000 + "\n"

CASES = {
    "deep nesting": (DEEP, "/a/x/x/x/...", "nested deeper than"),
    "unknown executor": (
        "fawkes:\n  mainapp:\n    executor: bogus\n",
        "/fawkes/mainapp/executor",
        "unknown executor 'bogus'",
    ),
    "plugin paths not strings": (
        "fawkes:\n  plugins:\n    paths: 5\n",
        "/fawkes/plugins/paths",
        "expected a directory or a list",
    ),
    "python tag on a list": (
        'a: !!python/object/apply:os.system ["echo pwned"]\n',
        "/a",
        "unsupported tag",
    ),
}


@pytest.mark.multiprocess
@pytest.mark.parametrize("case", sorted(CASES))
def test_fawkes_run_reports_a_bad_file_in_one_line(tmp_path: Path, case: str) -> None:
    text, key, problem = CASES[case]
    result = _fawkes_run(tmp_path, text)
    assert result.returncode == 1, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr[-2000:]
    assert "Traceback" not in result.stderr and "error:" in lines[0]
    assert lines[0].startswith("fawkes")
    assert str(tmp_path / "cfg" / "config.yaml") in lines[0]
    assert key in lines[0] and problem in lines[0]
    assert "pwned" not in result.stdout


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "config.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text",
    [
        'a: !!python/object/apply:os.system ["id"]\n',
        "a: !!python/object:collections.OrderedDict {x: 1}\n",
        "a: !!set {x, y}\n",
        "a: !!omap [{x: 1}]\n",
        "a: !custom [1, 2]\n",
        "a: !!python/tuple [1, 2]\n",
        "!!python/object:os.Env {a: 1}\n",
        "include: !!python/list [x.yaml]\n---\na: 1\n",
    ],
)
def test_a_tagged_list_or_mapping_is_an_error(tmp_path: Path, text: str) -> None:
    with pytest.raises(ConfigError, match="unsupported tag") as info:
        load_defaults(_write(tmp_path, text))
    assert str(tmp_path / "config.yaml") + ":1" in str(info.value)


def test_plain_lists_and_mappings_still_load(tmp_path: Path) -> None:
    text = "a: !!seq [1, 2]\nb: !!map {c: x}\nd: [x, y]\n"
    assert {k: v.value for k, v in load_defaults(_write(tmp_path, text)).items()} == {
        "/a": (1, 2),
        "/b/c": "x",
        "/d": ("x", "y"),
    }


def test_nesting_up_to_the_limit_loads_and_one_more_level_fails(tmp_path: Path) -> None:
    ok = "k: " + "{k: " * (MAX_DEPTH - 2) + "1" + "}" * (MAX_DEPTH - 2) + "\n"
    values = load_defaults(_write(tmp_path, ok))
    assert list(values) == ["/" + "/".join(["k"] * (MAX_DEPTH - 1))]
    deeper = "k: " + "[" * MAX_DEPTH + "]" * MAX_DEPTH + "\n"
    with pytest.raises(ConfigError, match=f"nested deeper than {MAX_DEPTH}"):
        load_defaults(_write(tmp_path, deeper))


def test_aliases_cannot_build_a_deep_tree(tmp_path: Path) -> None:
    # Each anchor nests the previous one: shallow text, a tree 3,000 levels deep.
    lines = ["a0: &a0 {v: 1}"] + [f"a{i}: &a{i} {{n: *a{i - 1}}}" for i in range(1, 3000)]
    with pytest.raises(ConfigError, match="nested deeper than"):
        load_defaults(_write(tmp_path, "\n".join(lines) + "\n"))


def test_a_deep_value_for_config_set_is_an_error() -> None:
    with pytest.raises(ConfigError, match="nested deeper than"):
        parse_value("[" * 5000 + "]" * 5000)


def test_application_names_file_and_key_of_a_bad_executor(tmp_path: Path) -> None:
    path = _write(tmp_path, "fawkes:\n  mainapp:\n    executor: bogus\n")
    with Configuration(defaults_dir=path) as config:
        with pytest.raises(ConfigValueError) as info:
            Application(config)
    assert info.value.path == "/fawkes/mainapp/executor"
    assert f"{path}:3: /fawkes/mainapp/executor: unknown executor 'bogus'" in str(info.value)


def test_application_names_the_database_of_bad_plugin_paths(tmp_path: Path) -> None:
    db = tmp_path / "host.db"
    with Configuration(db_path=db) as config:
        config.set_value("/fawkes/plugins/paths", 5)
        with pytest.raises(ConfigTypeMismatchError) as info:
            Application(config)
    assert f"host database {db}: /fawkes/plugins/paths" in str(info.value)
