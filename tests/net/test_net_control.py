"""Remote control over Zenoh: ZenohControlClient and the ``fawkes`` tools with ``-r``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from collections.abc import Iterator
from typing import Any

import pytest

from fawkes.app import Application
from fawkes.core import Thread
from fawkes.errors import ControlError, NetworkError
from fawkes.interfaces import TestInterface as TI
from fawkes.net import ZenohControlClient, list_instances
from fawkes.net.hub import local_endpoint
from fawkes.plugin import Plugin

from ._support import REPO, endpoint, free_port, served_app, wait_until


class NetTestPlugin(Plugin):
    description = "a plugin for the network control tests"

    def threads(self) -> list[Thread]:
        return []


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[Application, int]]:
    app, port = served_app("ctlbot", **{"/fawkes/logging/targets": ["cache"]})
    app.plugin_manager.register("nettest", NetTestPlugin)
    yield app, port
    app.stop()


@pytest.fixture(scope="module")
def ctl(served: tuple[Application, int]) -> Iterator[ZenohControlClient]:
    with ZenohControlClient(local_endpoint("ctlbot"), "ctlbot", timeout=10.0) as c:
        yield c


def test_ping_and_instance_discovery(served: tuple[Application, int], ctl: Any) -> None:
    result = ctl.call("ping")
    assert result["instance"] == "ctlbot" and result["pid"] == os.getpid()
    assert ctl.ping()["instance"] == "ctlbot"
    assert list_instances(endpoint(served[1])) == ["ctlbot"]
    with ZenohControlClient(endpoint(served[1])) as only:  # the only one there
        assert only.instance == "ctlbot"
    with pytest.raises(NetworkError, match=r"no fawkes instance named 'x'.*ctlbot"):
        ZenohControlClient(endpoint(served[1]), "x", timeout=2.0)
    with pytest.raises(NetworkError):
        ZenohControlClient(endpoint(free_port()), "ctlbot", timeout=0.5)


def test_plugins(served: tuple[Application, int], ctl: Any) -> None:
    app = served[0]
    assert "nettest" in [p["name"] for p in ctl.call("plugin.list")]
    assert "nettest" in ctl.call("plugin.load", names="nettest")["loaded"]
    assert app.plugin_manager.is_loaded("nettest")
    assert ctl.call("plugin.unload", name="nettest") == {"name": "nettest", "was_loaded": True}
    assert not app.plugin_manager.is_loaded("nettest")
    with pytest.raises(ControlError) as info:
        ctl.call("plugin.load", names="no-such-plugin")
    assert info.value.kind == "PluginNotFoundError"


def test_blackboard_operations(served: tuple[Application, int], ctl: Any) -> None:
    app = served[0]
    w = app.blackboard.open_for_writing(TI, "Ctl", owner="ctl-writer")
    w.test_int = 4
    w.write()
    listed = ctl.call("bb.list", type="TestInterface", id="Ctl")
    assert [i["uid"] for i in listed] == ["TestInterface::Ctl"]
    shown = ctl.call("bb.show", uid="TestInterface::Ctl")
    assert {f["name"]: f["value"] for f in shown["fields"]}["test_int"] == 4
    fields = {"test_int": 9}
    result = ctl.call("bb.send", uid="TestInterface::Ctl", message="SetTestInt", fields=fields)
    assert result["msgid"] >= 1
    assert wait_until(lambda: w.msgq_size() == 1)
    assert w.msgq_pop().test_int == 9  # type: ignore[union-attr]
    w.close()


def test_config(served: tuple[Application, int], ctl: Any) -> None:
    app = served[0]
    ctl.call("config.set", path="/nettest/value", text="17", type="int")
    assert app.config.get_int("/nettest/value") == 17
    assert ctl.call("config.get", path="/nettest/value")["value"] == 17
    with pytest.raises(ControlError) as info:
        ctl.call("config.get", path="/nettest/missing")
    assert info.value.kind == "ConfigEntryNotFoundError"


def test_log_follow_stream(served: tuple[Application, int], ctl: Any) -> None:
    app = served[0]
    events: list[dict[str, Any]] = []
    done = threading.Event()

    def follow() -> None:
        gen = ctl.stream("log.follow", n=0, level="info")
        try:
            for obj in gen:
                events.append(obj)
                if any("remote log line 2" in json.dumps(e) for e in events):
                    break
        finally:
            gen.close()
            done.set()

    t = threading.Thread(target=follow)
    t.start()
    try:
        assert wait_until(lambda: bool(events))  # the stream is open ({"result": ...})
        for i in range(3):
            app.logger.log_info("nettest", f"remote log line {i}")
        assert done.wait(5.0)
    finally:
        app.logger.log_info("nettest", "remote log line 2")  # unblocks a stuck follower
        t.join(5.0)
    messages = [e["event"]["message"] for e in events if "event" in e]
    assert "remote log line 0" in messages and "remote log line 2" in messages


def test_bad_control_requests_are_answered(served: tuple[Application, int], ctl: Any) -> None:
    with pytest.raises(ControlError) as info:
        ctl.call("no.such.op")
    assert info.value.kind == "BadRequest"
    resp = ctl._query({"op": "ping", "stream": "not-hex"})
    assert resp["ok"] is False and "stream id" in resp["error"]["message"]
    assert ctl.call("ping")["instance"] == "ctlbot"  # still answering


def _fawkes(*args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    return subprocess.run(
        [sys.executable, "-m", "fawkes.cli.main", *args],
        capture_output=True,
        text=True,
        timeout=40,
        env=env,
        check=False,
    )


@pytest.mark.multiprocess
def test_cli_tools_against_the_remote_instance(served: tuple[Application, int]) -> None:
    app = served[0]
    remote = ["-r", "local/ctlbot"]
    r = _fawkes("plugin", "load", "nettest", *remote)
    assert r.returncode == 0, r.stderr
    assert app.plugin_manager.is_loaded("nettest")
    r = _fawkes("plugin", "list", "--json", *remote)
    assert r.returncode == 0 and "nettest" in r.stdout, r.stderr
    r = _fawkes("plugin", "unload", "nettest", *remote)
    assert r.returncode == 0 and not app.plugin_manager.is_loaded("nettest"), r.stderr
    r = _fawkes("config", "set", "/nettest/cli", "5", *remote)
    assert r.returncode == 0 and app.config.get_value("/nettest/cli") == 5, r.stderr
    r = _fawkes("config", "get", "/nettest/cli", *remote)
    assert r.returncode == 0 and "5" in r.stdout, r.stderr
    w = app.blackboard.open_for_writing(TI, "Cli", owner="cli-writer")
    try:
        r = _fawkes("bb", "list", "--json", *remote)
        assert r.returncode == 0 and "TestInterface::Cli" in r.stdout, r.stderr
        r = _fawkes("bb", "send", "TestInterface::Cli", "SetTestInt", "test_int=3", *remote)
        assert r.returncode == 0, r.stderr
        assert wait_until(lambda: w.msgq_size() == 1)
    finally:
        w.close()
    app.logger.log_info("nettest", "a line for the remote log view")
    r = _fawkes("log", "-n", "20", *remote)
    assert r.returncode == 0 and "a line for the remote log view" in r.stdout, r.stderr


@pytest.mark.multiprocess
def test_fawkes_instances_lists_the_remote_instances(served: tuple[Application, int]) -> None:
    port = served[1]
    r = _fawkes("instances", "-r", f"127.0.0.1:{port}", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == [{"name": "ctlbot", "via": f"tcp/127.0.0.1:{port}"}]
    r = _fawkes("instances", "-r", f"127.0.0.1:{port}")
    assert r.returncode == 0 and "ctlbot" in r.stdout, r.stderr
    r = _fawkes("instances", "-r", f"127.0.0.1:{free_port()}", "--timeout", "0.3")
    assert r.returncode == 1 and "127.0.0.1" in r.stderr
