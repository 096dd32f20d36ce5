"""``fawkes config --config-db FILE``: working on a host database without a running instance."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fawkes.cli.main import main
from fawkes.config import Configuration


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture
def defaults(tmp_path: Path) -> Path:
    d = tmp_path / "cfg"
    d.mkdir()
    (d / "config.yaml").write_text("robot:\n  name: rex\n  speed: 1.5\n")
    return d


def test_set_get_list_erase(
    tmp_path: Path, defaults: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = str(tmp_path / "sub" / "host.db")
    opts = ["--config-db", db, "--config-dir", str(defaults)]
    assert _run(capsys, "config", "set", *opts, "/robot/speed", "2") == (
        0,
        "/robot/speed = 2.0  (float, host value)\n",
        "",
    )
    with Configuration(db_path=db) as cfg:  # durable in the file, typed as the default
        assert cfg.get_entry("/robot/speed").type == "float"
        assert cfg.get_float("/robot/speed") == 2.0
    status, out, _ = _run(capsys, "config", "get", *opts, "/robot/name")
    assert (status, out) == (0, '/robot/name = "rex"  (string, default)\n')
    status, out, _ = _run(capsys, "config", "list", *opts, "/robot/", "--json")
    assert json.loads(out) == [
        {"path": "/robot/name", "type": "string", "value": "rex", "is_default": True}
        | {"changed": False, "default": "rex"},
        {"path": "/robot/speed", "type": "float", "value": 2.0, "is_default": False}
        | {"changed": True, "default": 1.5},
    ]
    status, out, _ = _run(capsys, "config", "list", *opts, "/robot/")
    assert "/robot/speed" in out and "host" in out and "default" in out
    status, out, _ = _run(capsys, "config", "erase", *opts, "/robot/speed")
    assert status == 0 and "the default shows again: /robot/speed = 1.5" in out


def test_type_errors_name_path_and_types(
    tmp_path: Path, defaults: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    opts = ["--config-db", str(tmp_path / "h.db"), "--config-dir", str(defaults)]
    status, out, err = _run(capsys, "config", "set", *opts, "/robot/name", "5")
    assert status == 1 and out == ""
    [line] = err.splitlines()
    assert line.startswith("fawkes: error: config value /robot/name has type string")
    assert "'5' is a uint" in line
    assert _run(capsys, "config", "set", *opts, "/robot/name", "5", "--type", "string")[0] == 0
    status, out, _ = _run(capsys, "config", "get", *opts, "/robot/name", "--json")
    assert json.loads(out)["value"] == "5"
    status, _, err = _run(capsys, "config", "set", *opts, "/robot/speed", "fast")
    assert status == 1 and "has type float" in err and "'fast' is a string" in err


def test_direct_mode_errors(
    tmp_path: Path, defaults: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = str(tmp_path / "none.db")
    status, _, err = _run(capsys, "config", "get", "--config-db", missing, "/a")
    assert status == 1 and "no configuration database" in err
    assert not Path(missing).exists()  # reading does not create a database
    status, _, err = _run(capsys, "config", "list", "--config-dir", str(defaults))
    assert status == 1 and "--config-dir is only used together with --config-db" in err
    status, _, err = _run(capsys, "config", "get", "--config-db", missing, "--name", "x", "/a")
    assert status == 1 and "drop --name" in err
    db = str(tmp_path / "h.db")
    _run(capsys, "config", "set", "--config-db", db, "/a", "1")
    status, _, err = _run(capsys, "config", "get", "--config-db", db, "bad")
    assert status == 1 and "'bad' does not start with '/'" in err
    status, _, err = _run(capsys, "config", "get", "--config-db", db, "/nope")
    assert status == 1 and "/nope not found" in err
    (tmp_path / "junk.db").write_bytes(b"not a database at all" * 100)
    status, _, err = _run(capsys, "config", "get", "--config-db", str(tmp_path / "junk.db"), "/a")
    assert status == 1 and len(err.splitlines()) == 1 and "junk.db" in err


def test_the_shipped_defaults_are_the_default_layer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = str(tmp_path / "h.db")
    _run(capsys, "config", "set", "--config-db", db, "/x", "1")
    status, out, _ = _run(capsys, "config", "get", "--config-db", db, "/fawkes/mainapp/executor")
    assert status == 0 and out == '/fawkes/mainapp/executor = "threaded"  (string, default)\n'
