"""``fawkes plugin|config|log|bb -r fawkes://HOST[:PORT]`` (issue 16, item 6).

The tools reach a Fawkes network server (here fawkes-py's ``fawkesnet``, standing in for a
C++ Fawkes: it speaks the same protocol, as the replay tests show) instead of Zenoh.
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import pytest

from fawkes.cli.main import main
from fawkes.config import Configuration
from fawkes.netcomm.control import parse_fawkes_url

from ._fixtures import fawkes_app
from ._recordings import require_recordings

require_recordings()


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_plugin_config_and_bb_tools_over_the_fawkes_protocol(
    capsys: pytest.CaptureFixture[str],
) -> None:
    cfg = Configuration()
    cfg.set_uint("/wire/uint", 7)
    with fawkes_app(config=cfg) as (app, port):
        r = f"fawkes://127.0.0.1:{port}"
        code, out, _ = _run(capsys, "plugin", "list", "-r", r, "--json")
        rows = {row["name"]: row for row in json.loads(out)}
        assert code == 0 and rows["fawkesnet"]["loaded"] and not rows["example"]["loaded"]
        assert _run(capsys, "plugin", "load", "example", "-r", r)[0] == 0
        assert app.plugin_manager.is_loaded("example")
        code, out, _ = _run(capsys, "bb", "list", "-r", r, "--json")
        assert code == 0 and [i["uid"] for i in json.loads(out)] == ["TestInterface::Test"]
        code, out, _ = _run(capsys, "bb", "show", "TestInterface::Test", "-r", r, "--json")
        assert code == 0 and json.loads(out)["has_writer"] is True
        code, out, _ = _run(capsys, "config", "get", "/wire/uint", "-r", r, "--json")
        assert code == 0 and json.loads(out)["value"] == 7
        assert _run(capsys, "config", "set", "/wire/uint", "9", "-r", r)[0] == 0
        assert app.config.get_uint("/wire/uint") == 9
        code, out, _ = _run(capsys, "config", "list", "/wire", "-r", r, "--json")
        assert code == 0 and [e["path"] for e in json.loads(out)] == ["/wire/uint"]
        assert _run(capsys, "config", "erase", "/wire/uint", "-r", r)[0] == 0
        code, _, err = _run(capsys, "config", "get", "/wire/uint", "-r", r)
        assert code == 1 and "/wire/uint" in err and "Traceback" not in err
        # the first unload is refused by the example plugin (as in C++): a one-line error
        # (the lines before it are the in-process server's own log)
        code, _, err = _run(capsys, "plugin", "unload", "example", "-r", r)
        last = err.strip().splitlines()[-1]
        assert code == 1 and last.startswith("fawkes: error:") and "'example'" in last
        assert _run(capsys, "plugin", "unload", "example", "-r", r)[0] == 0
        assert not app.plugin_manager.is_loaded("example")


def test_log_follow_over_the_fawkes_protocol(capsys: pytest.CaptureFixture[str]) -> None:
    with fawkes_app() as (app, port):
        r = f"fawkes://127.0.0.1:{port}"

        def later() -> None:
            for _ in range(100):  # until the follower subscribed (bounded: 5 s)
                time.sleep(0.05)
                app.logger.log_warn("wiretest", "hello over fawkes://")

        t = threading.Thread(target=later, daemon=True)
        t.start()
        code, out, _ = _run(capsys, "log", "-f", "--count", "1", "--json", "-r", r)
        t.join()
        line: Any = json.loads(out.strip().splitlines()[0])
        assert code == 0
        assert (line["component"], line["message"], line["level"]) == (
            "wiretest",
            "hello over fawkes://",
            "WARN",
        )


def test_bad_fawkes_urls() -> None:
    assert parse_fawkes_url("fawkes://robot") == ("robot", 1910)
    assert parse_fawkes_url("fawkes://10.0.0.2:1911") == ("10.0.0.2", 1911)
    for bad in ("fawkes://", "fawkes://host/name", "fawkes://host:x"):
        with pytest.raises(ValueError):
            parse_fawkes_url(bad)


def test_unreachable_server_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(capsys, "plugin", "list", "-r", "fawkes://127.0.0.1:1")
    assert code == 1 and err.startswith("fawkes") and err.count("\n") == 1
