"""The hub's default endpoint is local and owner-only; instances run side by side.

Issue 10 item 2 (a) and issue 17 item 2: every instance listened on ``tcp/127.0.0.1:7447``, so
any process on the machine could connect, and a second instance failed with an error full of
Rust source paths.
"""

from __future__ import annotations

import os
import socket
import stat
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from _netsec import app_with, free_port, private_runtime_dir  # noqa: F401 (autouse fixture)

from fawkes.config import Configuration
from fawkes.errors import NetworkError
from fawkes.interfaces import TestInterface as TI
from fawkes.net import NetworkHub, NetworkSettings, RemoteBlackBoard, ZenohControlClient
from fawkes.net.control import local_endpoints, parse_remote
from fawkes.net.hub import local_endpoint
from fawkes.net.session import zenoh_message

pytestmark = pytest.mark.multiprocess

REPO = Path(__file__).resolve().parents[2]
NOBODY = 65534


def _sock(name: str) -> Path:
    return Path(local_endpoint(name).split("/", 1)[1])


def test_the_shipped_default_is_the_local_socket_only() -> None:
    shipped = REPO / "src" / "fawkes" / "config" / "defaults" / "conf.d" / "network.yaml"
    assert 'listen: ["local"]' in shipped.read_text()
    s = NetworkSettings(Configuration())
    assert s.listen == ["local"] and s.local and not s.has_network
    assert s.local_endpoint() == f"unixsock-stream/{os.environ['XDG_RUNTIME_DIR']}/fawkes/" + (
        f"{s.instance}.zenoh"
    )


def test_the_local_socket_is_owner_only_and_removed_on_stop() -> None:
    app = app_with("ownerbot", ["local"])
    try:
        assert app.network is not None
        assert app.network.endpoints == [local_endpoint("ownerbot")]  # no TCP at all
        sock = _sock("ownerbot")
        st = os.lstat(sock)
        assert stat.S_ISSOCK(st.st_mode) and stat.S_IMODE(st.st_mode) == 0o600
        assert st.st_uid == os.getuid()
        d = os.lstat(sock.parent)
        assert stat.S_IMODE(d.st_mode) == 0o700 and d.st_uid == os.getuid()
    finally:
        app.stop()
    assert not sock.exists()


@pytest.mark.skipif(os.getuid() != 0, reason="needs root to switch to another user")
def test_another_user_cannot_connect_to_the_local_socket() -> None:
    app = app_with("privatebot", ["local"])
    try:
        path = str(_sock("privatebot"))
        # Fork (no exec: the interpreter lives in root's home) and become nobody in the child.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
        if pid == 0:  # pragma: no cover - the child reports through its exit status
            code = 4
            try:
                os.setgroups([])
                os.setgid(NOBODY)
                os.setuid(NOBODY)
                with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
                    s.settimeout(2.0)
                    s.connect(path)
                code = 3  # connected: the hole
            except PermissionError:
                code = 0
            except BaseException:
                code = 5
            os._exit(code)
        _, status = os.waitpid(pid, 0)
        assert os.waitstatus_to_exitcode(status) == 0, "another user could reach the socket"
        # The owner can.
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
            s.settimeout(2.0)
            s.connect(path)
    finally:
        app.stop()


def test_two_instances_on_one_machine_both_work() -> None:
    a = app_with("twin-a", ["local"])
    b = app_with("twin-b", ["local"])
    try:
        wa = a.blackboard.open_for_writing(TI, "Who", owner="a")
        wb = b.blackboard.open_for_writing(TI, "Who", owner="b")
        wa.test_int, wb.test_int = 1, 2
        wa.write()
        wb.write()
        for name, want in (("twin-a", 1), ("twin-b", 2)):
            with RemoteBlackBoard(local_endpoint(name), name, timeout=3.0) as bb:
                r = bb.open_for_reading(TI, "Who")
                r.read()
                assert r.test_int == want
        assert set(local_endpoints()) >= {"twin-a", "twin-b"}
        assert parse_remote("local/twin-b") == (local_endpoint("twin-b"), "twin-b")
        with ZenohControlClient(*parse_remote("local/twin-a"), timeout=5.0) as c:
            assert c.call("ping")["instance"] == "twin-a"
    finally:
        a.stop()
        b.stop()


def test_the_same_name_twice_is_a_clear_error_without_rust_paths() -> None:
    a = app_with("samename", ["local"])
    try:
        assert a.network is not None
        with pytest.raises(NetworkError) as info:
            NetworkHub(a, NetworkSettings(a.config)).start()
        text = str(info.value)
        assert "another fawkes instance named 'samename'" in text and "--name" in text
        assert ".rs" not in text and "cargo" not in text
    finally:
        a.stop()


def test_zenoh_errors_never_show_rust_paths() -> None:
    port = free_port()
    holder = app_with("portholder", [f"tcp/127.0.0.1:{port}"])
    try:
        other = app_with("portholder2", ["local"])
        other.stop()
        cfg = Configuration()
        cfg.set_value("/fawkes/instance_name", "portclash")
        cfg.set_value("/fawkes/network/listen", [f"tcp/127.0.0.1:{port}"])
        with pytest.raises(NetworkError) as info:
            NetworkHub(holder, NetworkSettings(cfg)).start()
        assert "Address already in use" in str(info.value)
        assert ".rs:" not in str(info.value) and "cargo" not in str(info.value)
    finally:
        holder.stop()
    raw = Exception("Timeout! at /root/.cargo/git/checkouts/zenoh-1/io/zenoh-link/src/tcp.rs:61.")
    assert zenoh_message(raw) == "Timeout!"
    # -r against nothing: the CLI's one-line error names the endpoint, not Rust internals.
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    r = subprocess.run(
        [sys.executable, "-m", "fawkes.cli.main", "stats", "-r", f"127.0.0.1:{free_port()}/x"],
        capture_output=True,
        text=True,
        timeout=40,
        env=env,
        check=False,
    )
    assert r.returncode != 0 and "127.0.0.1" in r.stderr
    assert ".rs" not in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run(
        [sys.executable, "-m", "fawkes.cli.main", "stats", "-r", "local/nobody-here"],
        capture_output=True,
        text=True,
        timeout=40,
        env=env,
        check=False,
    )
    assert r.returncode != 0 and "nobody-here" in r.stderr, r.stderr
    assert ".rs" not in r.stderr and "Traceback" not in r.stderr
