"""``fawkes skill exec|status|stop|list`` against an instance in this process, locally (Unix
control socket) and with ``-r`` (Zenoh on loopback, scouting off)."""

from __future__ import annotations

import json
import os
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes import Application
from fawkes.cli.main import main
from fawkes.config import Configuration
from fawkes.control.handlers import ControlHandlers
from fawkes.control.paths import socket_path
from fawkes.control.server import UnixControlServer
from fawkes.interfaces import SkillerInterface
from fawkes.testing import wait_until

NAME = "skillbot"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@pytest.fixture(scope="module")
def instance(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Application, int]]:
    runtime = tmp_path_factory.mktemp("rt")
    old = os.environ.get("XDG_RUNTIME_DIR")
    os.environ["XDG_RUNTIME_DIR"] = str(runtime)
    port = free_port()
    cfg = Configuration()
    cfg.set_value("/fawkes/instance_name", NAME)
    cfg.set_value("/fawkes/network/enable", True)
    cfg.set_value("/fawkes/network/listen", [f"tcp/127.0.0.1:{port}"])
    cfg.set_value("/fawkes/mainapp/desired_loop_time", 10000)
    cfg.set_value("/fawkes/logging/targets", ["cache"])
    cfg.set_value("/skiller/reload_interval", 0.0)
    app = Application(cfg)
    d = runtime / "fawkes"
    d.mkdir(mode=0o700, exist_ok=True)
    server = UnixControlServer(ControlHandlers(app, NAME), socket_path(NAME, d))
    try:
        server.bind()
        server.start()
        app.start()
        app.plugin_manager.load("skiller")
        yield app, port
    finally:
        server.stop()
        app.stop()
        if old is None:
            os.environ.pop("XDG_RUNTIME_DIR", None)
        else:
            os.environ["XDG_RUNTIME_DIR"] = old


@pytest.fixture(params=["local", "remote"])
def where(request: pytest.FixtureRequest, instance: tuple[Application, int]) -> list[str]:
    if request.param == "local":
        return ["--name", NAME]
    return ["-r", f"127.0.0.1:{instance[1]}/{NAME}"]


def fawkes(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_exec_waits_for_final(capsys: Any, where: list[str]) -> None:
    code, out, _ = fawkes(capsys, "skill", "exec", "wait(seconds=0.2)", *where)
    assert code == 0
    assert out.strip() == "FINAL: wait(seconds=0.2)"


def test_exec_reports_failure(capsys: Any, where: list[str]) -> None:
    code, out, _ = fawkes(capsys, "skill", "exec", "wait(seconds=__import__('os'))", *where)
    assert code == 1
    assert out.startswith("FAILED: ") and "not a literal" in out


def test_no_wait_status_and_stop(capsys: Any, where: list[str], instance: Any) -> None:
    app = instance[0]
    code, out, _ = fawkes(capsys, "skill", "exec", "--no-wait", "wait(seconds=30)", *where)
    assert code == 0 and out.startswith("RUNNING: wait(seconds=30)")
    code, out, _ = fawkes(capsys, "skill", "status", "--json", *where)
    st = json.loads(out)
    assert st["status"] == "RUNNING" and st["skill_string"] == "wait(seconds=30)"
    assert st["active"] == [["wait:WAITING"]]
    code, out, _ = fawkes(capsys, "skill", "status", *where)
    assert "active:       wait:WAITING" in out
    code, out, _ = fawkes(capsys, "skill", "stop", *where)
    assert code == 0 and "stopped wait(seconds=30)" in out
    sk = app.blackboard.open_for_reading(SkillerInterface, "Skiller")
    try:
        assert wait_until(lambda: (sk.read(), sk.status == 0)[1], 10.0)
        assert sk.skill_string == "" and sk.msgid == 0
    finally:
        sk.close()


def test_list_shows_parameters_and_doc(capsys: Any, where: list[str]) -> None:
    code, out, _ = fawkes(capsys, "skill", "list", "--json", *where)
    skills = {s["name"]: s for s in json.loads(out)}
    assert [p["name"] for p in skills["wait"]["parameters"]] == ["seconds"]
    code, out, _ = fawkes(capsys, "skill", "list", *where)
    assert code == 0
    assert any(ln.strip().startswith("goto") for ln in out.splitlines())
    assert "x: float" in out and "place: str = ''" in out and "seconds: float" in out


def test_a_controller_blocks_exec_and_stop(capsys: Any, instance: Any) -> None:
    app = instance[0]
    ctl = app.blackboard.open_for_reading(SkillerInterface, "Skiller")
    try:
        ctl.msgq_enqueue(SkillerInterface.AcquireControlMessage(steal_control=False))
        assert wait_until(lambda: (ctl.read(), ctl.exclusive_controller != "")[1], 10.0)
        code, _, err = fawkes(capsys, "skill", "exec", "wait(seconds=1)", "--name", NAME)
        assert code == 1 and "controlled exclusively" in err
        code, _, err = fawkes(capsys, "skill", "stop", "--name", NAME)
        assert code == 1 and "only the controller" in err
    finally:
        ctl.close()  # closing the controller's reader releases control
    watcher = app.blackboard.open_for_reading(SkillerInterface, "Skiller")
    try:
        assert wait_until(lambda: (watcher.read(), watcher.exclusive_controller == "")[1], 10.0)
    finally:
        watcher.close()
    code, out, _ = fawkes(capsys, "skill", "status", "--name", NAME)
    assert "controller:   (none)" in out


def test_no_skiller_is_a_clear_error(capsys: Any, instance: Any, tmp_path: Path) -> None:
    app = instance[0]
    app.plugin_manager.unload("skiller")
    try:
        code, _, err = fawkes(capsys, "skill", "status", "--name", NAME)
        assert code == 1
        assert "runs no skiller" in err or "no writer" in err
    finally:
        app.plugin_manager.load("skiller")


def test_a_remote_controller_is_released_when_its_reader_closes(instance: Any) -> None:
    from fawkes.net import RemoteBlackBoard

    app, port = instance
    local = app.blackboard.open_for_reading(SkillerInterface, "Skiller")
    try:
        with RemoteBlackBoard(f"tcp/127.0.0.1:{port}", NAME, timeout=5.0) as rbb:
            remote = rbb.open_for_reading(SkillerInterface, "Skiller")
            remote.msgq_enqueue(SkillerInterface.AcquireControlMessage(steal_control=False))
            assert wait_until(lambda: (local.read(), local.exclusive_controller != "")[1], 10.0)
            controller = local.exclusive_controller
            mid = remote.msgq_enqueue(
                SkillerInterface.ExecSkillMessage(skill_string="wait(seconds=9)")
            )
            assert wait_until(lambda: (local.read(), local.msgid == mid)[1], 10.0)
            assert local.skill_string == "wait(seconds=9)"
            remote.close()
            assert wait_until(lambda: (local.read(), local.exclusive_controller == "")[1], 10.0), (
                f"control of {controller} not released"
            )
    finally:
        local.close()
