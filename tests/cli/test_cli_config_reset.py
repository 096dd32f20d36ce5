"""``fawkes config list --changed`` and ``fawkes config reset PATH|--all`` (issue 17 item 13).

Config edits persist in the host database; these show what differs from the defaults and
take it back, on a database directly and through a running instance.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from _cli_support import Env, one_error_line

from fawkes.cli.main import main
from fawkes.config import Configuration

pytestmark = pytest.mark.multiprocess


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture
def opts(tmp_path: Path) -> list[str]:
    d = tmp_path / "cfg"
    d.mkdir()
    (d / "config.yaml").write_text("robot:\n  name: rex\n  speed: 1.5\n  arm:\n    reach: 2\n")
    db = tmp_path / "host.db"
    with Configuration(db_path=db) as cfg:
        cfg.set_float("/robot/speed", 2.5)
        cfg.set_string("/robot/name", "rex")  # same as the default
        cfg.set_uint("/robot/arm/reach", 3)
        cfg.set_bool("/extra/on", True)
    return ["--config-db", str(db), "--config-dir", str(d)]


def test_list_changed_shows_differing_host_values_with_their_defaults(
    opts: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    status, out, _ = _run(capsys, "config", "list", "--changed", *opts, "--json")
    assert status == 0
    rows = json.loads(out)
    assert [(r["path"], r["value"], r["default"]) for r in rows] == [
        ("/extra/on", True, None),
        ("/robot/arm/reach", 3, 2),
        ("/robot/speed", 2.5, 1.5),
    ]
    status, out, _ = _run(capsys, "config", "list", "/robot/", "--changed", *opts)
    assert status == 0 and "Default" in out
    assert "/robot/speed" in out and "1.5" in out and "/robot/name" not in out
    assert "/extra/on" not in out


def test_reset_a_subtree_then_all(opts: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = _run(capsys, "config", "reset", "/robot/arm", *opts)
    assert status == 0 and "reset /robot/arm/reach" in out and "1 host value" in out
    status, out, _ = _run(capsys, "config", "get", "/robot/arm/reach", *opts)
    assert "= 2  (uint, default)" in out
    status, out, _ = _run(capsys, "config", "reset", "--all", *opts, "--json")
    assert json.loads(out) == {"erased": ["/extra/on", "/robot/name", "/robot/speed"]}
    status, out, _ = _run(capsys, "config", "list", "--changed", *opts)
    assert (status, out.strip()) == (0, "no changed values")
    status, out, _ = _run(capsys, "config", "reset", "--all", *opts)
    assert "nothing to reset" in out


def test_reset_needs_a_path_or_all(opts: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(capsys, "config", "reset", *opts)[0] == 1
    status, _, err = _run(capsys, "config", "reset", "/robot", "--all", *opts)
    assert status == 1 and "either PATH or --all" in err
    status, _, err = _run(capsys, "config", "reset", "robot", *opts)
    assert status == 1 and "robot" in err and len(err.splitlines()) == 1


def test_list_changed_and_reset_on_a_running_instance(fenv: Env) -> None:
    fenv.start()
    assert fenv.fawkes("config", "set", "/test/speed", "4.5").returncode == 0
    assert (
        fenv.fawkes("config", "set", "/fawkes/mainapp/desired_loop_time", "30000").returncode == 0
    )
    result = fenv.fawkes("config", "list", "--changed", "--json")
    assert result.returncode == 0, result.stderr
    rows = {r["path"]: r for r in json.loads(result.stdout)}
    assert set(rows) == {"/test/speed", "/fawkes/mainapp/desired_loop_time"}
    assert rows["/fawkes/mainapp/desired_loop_time"]["default"] == 20000
    result = fenv.fawkes("config", "reset", "/fawkes")
    assert result.returncode == 0 and "reset /fawkes/mainapp/desired_loop_time" in result.stdout
    got = json.loads(
        fenv.fawkes("config", "get", "/fawkes/mainapp/desired_loop_time", "--json").stdout
    )
    assert (got["value"], got["is_default"]) == (20000, True)
    assert fenv.fawkes("config", "reset", "--all").returncode == 0
    assert json.loads(fenv.fawkes("config", "list", "--changed", "--json").stdout) == []
    line = one_error_line(fenv.fawkes("config", "reset", "no/slash"))
    assert "no/slash" in line
