"""The web view's token never reaches a log target; it is stable and rotatable (SPEC §24).

Issue 10 item 2 found the token in the remote log (``fawkes log -r ... | grep token``): the
web view logged its URL with the token. Now the URL with the token goes to stdout only, and
every log record of a whole web view session (start, wrong and right tokens, config writes,
plugin loads, a reload of the web view, a rotation with ``fawkes webview token --new``,
debug level, stdlib loggers captured as ``fawkes run`` does) is free of it.
"""

from __future__ import annotations

import json
import logging
import os
import stat
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx2 as httpx
import pytest

from fawkes import Application
from fawkes.cli.main import main as fawkes_main
from fawkes.config import Configuration
from fawkes.logging.record import LogRecord
from fawkes.webview.rest import WRONG_TOKEN
from fawkes.webview.token import TokenStore, token_path

NAME = "token-log-test"


class Records:
    """Every Fawkes log record, as JSON text (thread-safe)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.texts: list[str] = []

    def __call__(self, record: LogRecord) -> None:
        with self.lock:
            self.texts.append(json.dumps(record.to_dict(), default=str))

    def containing(self, secret: str) -> list[str]:
        with self.lock:
            return [t for t in self.texts if secret in t]


@pytest.fixture
def state(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    return tmp_path / "state" / "fawkes"


@pytest.fixture
def app(state: Path) -> Iterator[Application]:
    cfg = Configuration()
    cfg.set_value("/webview/port", 0, "uint")
    cfg.set_value("/fawkes/instance_name", NAME, "string")
    a = Application(cfg, capture_log=True)
    a.logger.set_loglevel("debug")
    a.start()
    try:
        yield a
    finally:
        a.stop()


def webview(app: Application) -> Any:
    return app.plugin_manager.threads_of("webview")[0]


def put_config(url: str, token: str, value: int) -> httpx.Response:
    return httpx.put(
        url + "/api/config/test/token-log",
        json={"value": value},
        headers={"Authorization": f"Bearer {token}"},
        timeout=10,
    )


def test_no_log_record_contains_the_token(
    app: Application,
    state: Path,
    capsys: pytest.CaptureFixture[str],
    caplog: pytest.LogCaptureFixture,
) -> None:
    records = Records()
    app.logger.add_listener(records)
    caplog.set_level(logging.DEBUG)
    app.plugin_manager.load("webview")
    token = webview(app).token
    url = webview(app).url
    assert f"{url}/#token={token}" in capsys.readouterr().out  # stdout: the one place

    assert put_config(url, "wrong-" + token, 1).status_code == 403
    assert put_config(url, token, 2).status_code == 200
    assert (
        httpx.get(
            url + "/api/log?n=500", headers={"Authorization": f"Bearer {token}"}, timeout=10
        ).status_code
        == 200
    )
    app.plugin_manager.reload("webview")  # unload and load again: the same stored token
    assert webview(app).token == token
    url = webview(app).url
    assert f"#token={token}" in capsys.readouterr().out

    assert fawkes_main(["webview", "token", "--new", "--name", NAME]) == 0
    new = capsys.readouterr().out.strip()
    assert new != token and len(new) >= 16
    stale = put_config(url, token, 3)
    assert stale.status_code == 403 and stale.json()["error"] == WRONG_TOKEN
    assert "fawkes webview token" in WRONG_TOKEN
    assert put_config(url, new, 4).status_code == 200  # at once, without a restart
    assert webview(app).token == new
    app.plugin_manager.unload("webview")

    assert records.texts, "the listener saw no records"
    assert any("web view on" in t for t in records.texts)
    for secret in (token, new):
        assert records.containing(secret) == []
        assert [r.getMessage() for r in caplog.records if secret in r.getMessage()] == []


def test_token_file_is_owner_only_and_the_cli_prints_it(
    app: Application, state: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    app.plugin_manager.load("webview")
    token = webview(app).token
    path = token_path(NAME)
    assert path.parent == state
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    assert stat.S_IMODE(os.stat(state).st_mode) == 0o700
    capsys.readouterr()
    assert fawkes_main(["webview", "token", "--name", NAME]) == 0
    assert capsys.readouterr().out.strip() == token


def test_an_unsafe_or_empty_token_file_is_replaced(state: Path) -> None:
    path = token_path("unsafe", state)
    store = TokenStore(path)
    first = store.current()
    assert TokenStore(path).current() == first  # stable: read back, not made again
    os.chmod(path, 0o644)  # others could have read it: not to be trusted
    second = TokenStore(path).current()
    assert second != first and stat.S_IMODE(os.stat(path).st_mode) == 0o600
    path.write_text("\n")
    third = TokenStore(path).current()
    assert third not in ("", second)
    target = state / "elsewhere"
    target.write_text("a-token-someone-else-planted-0123")
    path.unlink()
    path.symlink_to(target)
    fourth = TokenStore(path).current()
    assert fourth != "a-token-someone-else-planted-0123" and not path.is_symlink()


def test_a_configured_token_wins_and_is_not_stored(state: Path) -> None:
    cfg = Configuration()
    cfg.set_value("/webview/port", 0, "uint")
    cfg.set_value("/webview/token", "configured-token-0123456789", "string")
    cfg.set_value("/fawkes/instance_name", "configured", "string")
    a = Application(cfg)
    a.start()
    try:
        a.plugin_manager.load("webview")
        assert webview(a).token == "configured-token-0123456789"
        assert not token_path("configured").exists()
    finally:
        a.stop()
