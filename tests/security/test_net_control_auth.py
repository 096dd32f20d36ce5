"""Over TCP, remote control needs credentials; the data plane can be read-only.

Issue 10 item 2 (b), (d): any process that reached ``tcp/127.0.0.1:7447`` could set
``/fawkes/plugins/paths`` and load a plugin (code execution at the next start), and read the
web view token from the remote log.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from _netsec import app_with, free_port, private_runtime_dir, wait_until  # noqa: F401

from fawkes.app import Application
from fawkes.core import Thread
from fawkes.errors import AccessDeniedError, ControlError, NetworkError
from fawkes.interfaces import TestInterface as TI
from fawkes.net import RemoteBlackBoard, ZenohControlClient
from fawkes.net.hub import local_endpoint
from fawkes.plugin import Plugin

REPO = Path(__file__).resolve().parents[2]
TOKEN = "s3cr3t-T0ken-4f9a2b7c"


class SecPlugin(Plugin):
    description = "a plugin the attacker would like to load"

    def threads(self) -> list[Thread]:
        return []


@pytest.fixture(scope="module")
def open_tcp() -> Iterator[tuple[Application, str]]:
    port = free_port()
    app = app_with("tcpbot", ["local", f"tcp/127.0.0.1:{port}"])
    app.plugin_manager.register("secplugin", SecPlugin)
    yield app, f"tcp/127.0.0.1:{port}"
    app.stop()


def _fawkes(
    *args: str, env_extra: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"), **(env_extra or {}))
    return subprocess.run(
        [sys.executable, "-m", "fawkes.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=40,
        env=env,
        check=False,
    )


@pytest.mark.multiprocess
def test_control_over_tcp_without_credentials_is_refused(open_tcp: tuple[Application, str]) -> None:
    app, ep = open_tcp
    with ZenohControlClient(ep, "tcpbot", timeout=5.0) as c:
        assert c.call("ping")["instance"] == "tcpbot"  # reading is served
        assert "secplugin" in [p["name"] for p in c.call("plugin.list")]
        attacks = [
            ("config.set", {"path": "/fawkes/plugins/paths", "value": ["/tmp/evil"]}),
            ("config.set", {"path": "/fawkes/meta_plugins/x", "value": "secplugin"}),
            ("config.erase", {"path": "/fawkes/instance_name"}),
            ("plugin.load", {"names": "secplugin"}),
            ("plugin.reload", {"name": "secplugin"}),
            ("plugin.unload", {"name": "secplugin"}),
        ]
        for op, args in attacks:
            with pytest.raises(ControlError) as info:
                c.call(op, **args)
            assert info.value.kind == "AccessDeniedError", op
            assert op in str(info.value) and "credentials" in str(info.value)
    assert not app.plugin_manager.is_loaded("secplugin")
    assert app.config.get_value("/fawkes/plugins/paths", None) != ["/tmp/evil"]
    assert app.network is not None and app.network.statistics()["refused"] >= len(attacks)
    # The CLI says so in one line and fails.
    r = _fawkes("plugin", "load", "secplugin", "-r", f"{ep.split('/', 1)[1]}/tcpbot")
    assert r.returncode != 0 and "credentials" in r.stderr and "Traceback" not in r.stderr
    assert not app.plugin_manager.is_loaded("secplugin")
    # The same operations on the owner-only local socket work.
    with ZenohControlClient(local_endpoint("tcpbot"), "tcpbot", timeout=5.0) as c:
        assert "secplugin" in c.call("plugin.load", names="secplugin")["loaded"]
        c.call("plugin.unload", name="secplugin")


def test_the_data_plane_and_the_log_are_served_over_tcp(open_tcp: tuple[Application, str]) -> None:
    app, ep = open_tcp
    w = app.blackboard.open_for_writing(TI, "Data", owner="local-writer")
    try:
        with RemoteBlackBoard(ep, "tcpbot", timeout=3.0) as bb:
            r = bb.open_for_reading(TI, "Data")
            rw = bb.open_for_writing(TI, "RemoteW")  # writing is allowed (one-writer rule)
            rw.test_int = 4
            rw.write()
            with pytest.raises(Exception, match="already has a writer"):
                bb.open_for_writing(TI, "Data")
            r.msgq_enqueue(TI.SetTestIntMessage(test_int=7))
            assert wait_until(lambda: w.msgq_size() == 1)
            w.test_int = 3
            w.write()
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 3)
        with ZenohControlClient(ep, "tcpbot", timeout=5.0) as c:
            app.logger.log_info("sec", "a line for the remote log")
            assert wait_until(lambda: "a line for the remote log" in str(c.call("log")))
    finally:
        w.close()


def test_the_web_token_does_not_travel_with_the_log(open_tcp: tuple[Application, str]) -> None:
    app, ep = open_tcp
    got: list[bytes] = []
    with ZenohControlClient(ep, "tcpbot", timeout=5.0) as c:
        sub = c._session.declare_subscriber(
            "fawkes/tcpbot/log", lambda s: got.append(s.payload.to_bytes())
        )
        try:
            follow = c.stream("log.follow")
            next(follow)
            app.logger.log_info("webview", f"web view on http://127.0.0.1:8088/ (token {TOKEN})")
            app.logger.log_info("webview", f"open http://127.0.0.1:8088/#token={TOKEN}")
            events = []
            for item in follow:  # bounded: two events, or the 60 s test timeout
                if "event" in item:
                    events.append(str(item["event"]))
                if len(events) >= 2:
                    break
            follow.close()
            listed = str(c.call("log"))
            assert wait_until(lambda: len(got) >= 2)
        finally:
            sub.undeclare()
    published = b"".join(got).decode()
    for text in (published, listed, "".join(events)):
        assert TOKEN not in text and "<redacted>" in text


def test_a_read_only_data_plane_refuses_writers_and_messages() -> None:
    port = free_port()
    ep = f"tcp/127.0.0.1:{port}"
    app = app_with("robot-ro", ["local", ep], **{"/fawkes/network/read_only": True})
    w = app.blackboard.open_for_writing(TI, "RO", owner="local-writer")
    try:
        w.test_int = 5
        w.write()
        with RemoteBlackBoard(ep, "robot-ro", timeout=3.0) as bb:
            r = bb.open_for_reading(TI, "RO")
            r.read()
            assert r.test_int == 5
            with pytest.raises(AccessDeniedError, match="read-only"):
                bb.open_for_writing(TI, "Mine")
            r.msgq_enqueue(TI.SetTestIntMessage(test_int=9))
            assert app.network is not None
            assert wait_until(lambda: app.network.statistics()["refused"] >= 1)  # type: ignore[union-attr]
            assert w.msgq_size() == 0
        with ZenohControlClient(ep, "robot-ro", timeout=5.0) as c:
            with pytest.raises(ControlError) as info:
                c.call("bb.send", uid="TestInterface::RO", message="SetTestInt", fields={})
            assert info.value.kind == "AccessDeniedError"
        with RemoteBlackBoard(local_endpoint("robot-ro"), "robot-ro", timeout=3.0) as bb:
            mine = bb.open_for_writing(TI, "Mine")  # the local socket stays writable
            mine.close()
    finally:
        w.close()
        app.stop()


@pytest.mark.multiprocess
def test_user_password_authentication_allows_control(tmp_path: Path) -> None:
    users = tmp_path / "users.txt"
    users.write_text("operator:correct-horse\n")
    users.chmod(0o600)
    port = free_port()
    ep = f"tcp/127.0.0.1:{port}"
    app = app_with(
        "authbot",
        ["local", ep],
        **{"/fawkes/network/auth/dictionary_file": str(users)},
    )
    app.plugin_manager.register("secplugin", SecPlugin)
    try:
        with pytest.raises(NetworkError):  # no credentials: Zenoh refuses the connection
            ZenohControlClient(ep, "authbot", timeout=2.0)
        wrong = {"transport/auth/usrpwd/user": "operator", "transport/auth/usrpwd/password": "x"}
        with pytest.raises(NetworkError):
            ZenohControlClient(ep, "authbot", timeout=2.0, zenoh_options=wrong)
        good = {**wrong, "transport/auth/usrpwd/password": "correct-horse"}
        with ZenohControlClient(ep, "authbot", timeout=5.0, zenoh_options=good) as c:
            assert "secplugin" in c.call("plugin.load", names="secplugin")["loaded"]
        assert app.plugin_manager.is_loaded("secplugin")
        # The CLI takes the credentials from a Zenoh file named by $FAWKES_ZENOH_CONFIG.
        client_cfg = tmp_path / "client.json5"
        client_cfg.write_text(
            '{transport: {auth: {usrpwd: {user: "operator", password: "correct-horse"}}}}'
        )
        r = _fawkes(
            "plugin",
            "unload",
            "secplugin",
            "-r",
            f"127.0.0.1:{port}/authbot",
            env_extra={"FAWKES_ZENOH_CONFIG": str(client_cfg)},
        )
        assert r.returncode == 0, r.stderr
        assert not app.plugin_manager.is_loaded("secplugin")
    finally:
        app.stop()
