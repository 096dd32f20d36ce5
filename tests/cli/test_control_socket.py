"""The Unix-socket transport of the control endpoint, in-process: server, client, paths."""

from __future__ import annotations

import json
import os
import shutil
import socket
import stat
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.control import (
    ControlHandlers,
    UnixControlClient,
    UnixControlServer,
    check_instance_name,
    find_instance,
    running_instances,
    runtime_dir,
    socket_path,
)
from fawkes.control import server as server_module
from fawkes.control.protocol import MAX_REQUEST_BYTES
from fawkes.errors import ControlError, NetworkError
from fawkes.interfaces import TestInterface as TI


def _wait(cond: Callable[[], bool], timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.01)
    return cond()


@pytest.fixture
def xdg(monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A short, private XDG_RUNTIME_DIR (socket paths are limited to 107 bytes)."""
    d = Path(tempfile.mkdtemp(prefix="fxs", dir="/tmp"))
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(d))
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture
def make_server(xdg: Path) -> Iterator[Callable[[str], tuple[Application, UnixControlServer]]]:
    made: list[tuple[Application, UnixControlServer]] = []

    def make(name: str = "unit") -> tuple[Application, UnixControlServer]:
        app = Application(Configuration())
        server = UnixControlServer(
            ControlHandlers(app, name), socket_path(name, runtime_dir(create=True))
        )
        server.start()
        made.append((app, server))
        return app, server

    yield make
    for app, server in reversed(made):
        server.stop()
        app.stop()


@pytest.fixture
def served(
    make_server: Callable[[str], tuple[Application, UnixControlServer]],
) -> tuple[Application, UnixControlServer]:
    return make_server("unit")


def _raw(path: Path) -> socket.socket:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.settimeout(5.0)
    s.connect(str(path))
    return s


def _read_line(s: socket.socket) -> dict[str, Any]:
    buf = b""
    while not buf.endswith(b"\n"):
        chunk = s.recv(65536)
        if not chunk:
            break
        buf += chunk
    obj = json.loads(buf)
    assert isinstance(obj, dict)
    return obj


def _control_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name.startswith("fawkes-control")]


# ---------------------------------------------------------------------------- paths


def test_runtime_dir_and_socket_modes(served: tuple[Application, UnixControlServer], xdg: Path):
    _app, server = served
    assert server.path == xdg / "fawkes" / "unit.sock"
    assert stat.S_IMODE(os.stat(xdg / "fawkes").st_mode) == 0o700
    assert stat.S_IMODE(os.stat(server.path).st_mode) == 0o600
    assert stat.S_ISSOCK(os.lstat(server.path).st_mode)


def test_runtime_dir_without_xdg(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("XDG_RUNTIME_DIR", raising=False)
    assert runtime_dir() == Path("/tmp") / f"fawkes-{os.getuid()}"


def test_unsafe_runtime_dirs_are_refused(xdg: Path) -> None:
    d = xdg / "fawkes"
    d.mkdir(mode=0o755)
    os.chmod(d, 0o755)
    with pytest.raises(NetworkError, match="accessible to others"):
        runtime_dir()
    assert runtime_dir(create=True) == d  # the owner's own directory is tightened
    assert stat.S_IMODE(os.stat(d).st_mode) == 0o700
    d.rmdir()
    target = xdg / "elsewhere"
    target.mkdir(mode=0o700)
    d.symlink_to(target)
    with pytest.raises(NetworkError, match="symlink"):
        runtime_dir(create=True)


def test_socket_path_limits(xdg: Path) -> None:
    with pytest.raises(NetworkError, match="longer than"):
        socket_path("a" * 60, xdg / ("d" * 60))
    for bad in ["", ".hidden", "-x", "a/b", "a b", "x" * 65, "ä"]:
        with pytest.raises(ValueError, match="invalid instance name"):
            check_instance_name(bad)
    assert check_instance_name("robot-1.lab_2@x") == "robot-1.lab_2@x"


# ---------------------------------------------------------------------------- client


def test_call_and_errors(served: tuple[Application, UnixControlServer]) -> None:
    _app, server = served
    c = UnixControlClient(server.path, timeout=5.0)
    assert c.call("ping")["instance"] == "unit"
    with pytest.raises(ControlError, match="unknown plugin 'nosuch'") as info:
        c.call("plugin.load", names="nosuch")
    assert info.value.kind == "PluginNotFoundError"
    with pytest.raises(ControlError) as info:
        c.call("frobnicate")
    assert info.value.kind == "BadRequest"


def test_no_instance(xdg: Path) -> None:
    with pytest.raises(NetworkError, match="no fawkes instance is running"):
        find_instance()
    with pytest.raises(NetworkError, match="no fawkes instance named 'x'"):
        find_instance("x")
    with pytest.raises(NetworkError, match="no fawkes instance is listening"):
        UnixControlClient(xdg / "none.sock").call("ping")


def test_find_instance_by_name_or_the_only_one(
    make_server: Callable[[str], tuple[Application, UnixControlServer]],
) -> None:
    _a, one = make_server("one")
    assert find_instance() == one.path
    _b, two = make_server("two")
    assert list(running_instances()) == ["one", "two"]
    with pytest.raises(NetworkError, match=r"several .* \(one, two\); choose one with --name"):
        find_instance()
    assert find_instance("two") == two.path
    with pytest.raises(NetworkError, match="running: one, two"):
        find_instance("three")


def test_stale_socket_is_replaced_and_live_one_refused(xdg: Path) -> None:
    d = runtime_dir(create=True)
    path = socket_path("stale", d)
    dead = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    dead.bind(str(path))
    dead.close()  # the file stays, nobody listens
    assert running_instances() == {}
    with pytest.raises(NetworkError, match="stale socket"):
        UnixControlClient(path).call("ping")
    app = Application(Configuration())
    server = UnixControlServer(ControlHandlers(app, "stale"), path)
    try:
        server.start()
        assert UnixControlClient(path).call("ping")["instance"] == "stale"
        other = UnixControlServer(ControlHandlers(app, "stale"), path)
        with pytest.raises(NetworkError, match="already listens"):
            other.start()
        other.stop()  # never bound: must not remove the running server's socket
        assert path.exists()
        assert UnixControlClient(path).call("ping")["instance"] == "stale"
    finally:
        server.stop()
        app.stop()
    assert not path.exists()


# ---------------------------------------------------------------------------- bad input


def test_malformed_lines_are_answered_and_the_connection_stays(
    served: tuple[Application, UnixControlServer],
) -> None:
    _app, server = served
    s = _raw(server.path)
    try:
        s.sendall(b"this is not json\n")
        assert _read_line(s)["error"]["kind"] == "BadRequest"
        s.sendall(b"\n[1]\n")
        assert "object" in _read_line(s)["error"]["message"]
        s.sendall(b'{"op": "ping", "id": 3}\n')
        resp = _read_line(s)
        assert resp["ok"] is True and resp["id"] == 3
    finally:
        s.close()


def test_oversized_request_is_refused(served: tuple[Application, UnixControlServer]) -> None:
    _app, server = served
    s = _raw(server.path)
    try:
        s.sendall(b'{"op": "ping", "x": "' + b"a" * (MAX_REQUEST_BYTES + 10))
        resp = _read_line(s)
        assert resp["error"]["kind"] == "BadRequest"
        assert "longer than" in resp["error"]["message"]
        assert s.recv(10) == b""  # and the connection is closed
    finally:
        s.close()
    assert UnixControlClient(server.path).call("ping")["instance"] == "unit"


def test_client_vanishing_mid_request(served: tuple[Application, UnixControlServer]) -> None:
    _app, server = served
    for _ in range(5):
        s = _raw(server.path)
        s.sendall(b'{"op": "pi')
        s.close()
    assert _wait(lambda: server.connections() == 0)
    assert UnixControlClient(server.path).call("ping")["instance"] == "unit"


def test_too_many_connections(
    served: tuple[Application, UnixControlServer], monkeypatch: pytest.MonkeyPatch
) -> None:
    _app, server = served
    monkeypatch.setattr(server_module, "MAX_CONNECTIONS", 2)
    held = [_raw(server.path), _raw(server.path)]
    try:
        assert _wait(lambda: server.connections() == 2)
        extra = _raw(server.path)
        resp = _read_line(extra)
        extra.close()
        assert resp["error"]["kind"] == "Busy"
    finally:
        for s in held:
            s.close()
    assert _wait(lambda: server.connections() == 0)
    assert UnixControlClient(server.path).call("ping")


# ---------------------------------------------------------------------------- streams


def test_stream_through_the_socket_and_client_close(
    served: tuple[Application, UnixControlServer],
) -> None:
    app, server = served
    writer = app.blackboard.open_for_writing(TI, "S", owner="w")
    writer.test_int = 1
    writer.write()
    events = UnixControlClient(server.path, timeout=5.0).stream(
        "bb.watch", uid="TestInterface::S", interval=0.01
    )
    try:
        assert next(events) == {"result": {"uid": "TestInterface::S"}}
        first = next(events)["event"]
        assert {f["name"]: f["value"] for f in first["fields"]}["test_int"] == 1
        writer.test_int = 2
        writer.write()
        second = next(events)["event"]
        assert {f["name"]: f["value"] for f in second["fields"]}["test_int"] == 2
        assert writer.num_readers() == 1
    finally:
        events.close()
    assert _wait(lambda: writer.num_readers() == 0)
    assert _wait(lambda: server.connections() == 0)
    writer.close()


def test_stream_refused_raises(served: tuple[Application, UnixControlServer]) -> None:
    _app, server = served
    events = UnixControlClient(server.path).stream("bb.watch", uid="TestInterface::None")
    with pytest.raises(ControlError, match="no interface TestInterface::None"):
        next(events)


def test_stop_ends_streams_joins_threads_and_removes_the_socket(xdg: Path) -> None:
    app = Application(Configuration())
    server = UnixControlServer(
        ControlHandlers(app, "stopme"), socket_path("stopme", runtime_dir(create=True))
    )
    server.start()
    try:
        events = UnixControlClient(server.path).stream("config.watch", prefix="/")
        assert "result" in next(events)
        assert _wait(lambda: server.connections() == 1)
        assert len(_control_threads()) == 2
        server.stop()
        assert next(events) == {"end": True, "reason": "the instance is stopping"}
        with pytest.raises(StopIteration):
            next(events)
        assert _control_threads() == []
        assert not server.path.exists()
        server.stop()  # idempotent
    finally:
        server.stop()
        app.stop()
