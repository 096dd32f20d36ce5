"""The same-machine link (``fawkes.net._local_link``): data frames over a Unix socket.

A remote blackboard on the serving hub's machine gets its data frames over the hub's
owner-only link socket instead of Zenoh: chosen automatically, off by configuration or by
``local_link=False``, falling back to Zenoh silently when the socket is missing or refused
and when the link ends; a reader that stops reading never blocks the writer.
"""

from __future__ import annotations

import itertools
import json
import logging
import os
import re
import socket
import stat
import struct
import subprocess
import sys
import tempfile
import threading
import time
import uuid
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes.app import Application
from fawkes.blackboard import BlackBoardInterfaceListener
from fawkes.errors import ConfigError, NetworkError
from fawkes.interfaces import Laser1080Interface, Position3DInterface
from fawkes.interfaces import TestInterface as TI
from fawkes.net import NetworkSettings, RemoteBlackBoard, local_endpoint
from fawkes.net._local_link import (
    LINK_STATS,
    LINK_SUFFIX,
    LinkConnection,
    LinkRoutes,
    LocalLinkClient,
    LocalLinkServer,
    host_identity,
    route_key,
)
from fawkes.net.frames import ZERO_SERIAL, encode_data
from fawkes.net.keys import Keys
from fawkes.net.session import close_session, open_session, zenoh_config

from ._support import (
    REPO,
    Instance,
    endpoint,
    free_port,
    network_config,
    served_app,
    wait_until,
)

_ids = itertools.count(1)
_LEN = struct.Struct("<I")
_ZERO: uuid.UUID = ZERO_SERIAL


def link_threads(instance: str) -> list[threading.Thread]:
    """The running link threads of ``instance``'s link server."""
    return [t for t in threading.enumerate() if t.name == f"fawkes-net-link-{instance}"]


def fresh(prefix: str = "L") -> str:
    """A fresh interface id."""
    return f"{prefix}{next(_ids)}"


@pytest.fixture(scope="module")
def server() -> Iterator[tuple[Application, int]]:
    app, port = served_app("linktest")
    yield app, port
    app.stop()


def _stats(app: Application) -> dict[str, int]:
    assert app.network is not None
    return app.network.statistics()


class Waiter(BlackBoardInterfaceListener):
    """A data listener that records the values it saw; optionally blocks until released."""

    def __init__(self, block: bool = False) -> None:
        super().__init__("waiter")
        self.seen: list[int] = []
        self.entered = threading.Event()
        self.release = threading.Event()
        if not block:
            self.release.set()

    def bb_interface_data_refreshed(self, iface: Any) -> None:
        self.entered.set()
        self.release.wait(30)
        iface.read()
        self.seen.append(iface.test_int if isinstance(iface, TI) else 0)


# ====================================================================== chosen automatically


@pytest.mark.parametrize("where", ["tcp", "local"])
def test_same_machine_reader_gets_updates_over_the_link(
    server: tuple[Application, int], where: str
) -> None:
    app, port = server
    ep = endpoint(port) if where == "tcp" else local_endpoint("linktest")
    ident = fresh()
    w = app.blackboard.open_for_writing(TI, ident, owner="w")
    before = _stats(app)["local_frames"]
    try:
        with RemoteBlackBoard(ep, "linktest", timeout=3.0) as bb:
            assert bb.data_path == "local"
            r = bb.open_for_reading(TI, ident)
            lst = Waiter()
            lst.bbil_add_data_interface(r)
            bb.register_listener(lst)
            for i in range(1, 21):
                w.test_int = i
                w.write()
            assert wait_until(lambda: lst.seen[-1:] == [20])
            assert lst.seen == sorted(lst.seen) and len(set(lst.seen)) == len(lst.seen)
            assert bb.local_frames >= 20
            assert bb.errors == 0 and bb.forged == 0
            st = _stats(app)
            assert st["local_clients"] >= 1 and st["local_frames"] >= before + 20
        assert wait_until(lambda: _stats(app)["local_clients"] == 0)
    finally:
        w.close()


def test_remote_writer_gets_its_echo_and_local_readers_its_data_over_the_link(
    server: tuple[Application, int],
) -> None:
    app, port = server
    ident = fresh()
    with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0) as bb:
        w = bb.open_for_writing(TI, ident)
        lst = Waiter()
        lst.bbil_add_data_interface(w)
        bb.register_listener(lst)
        r = app.blackboard.open_for_reading(TI, ident, owner="r")
        w.test_int = 5
        w.write()
        assert wait_until(lambda: (r.read(), r.test_int)[1] == 5)
        assert wait_until(lambda: bool(lst.seen))  # the hub's echo came back by link
        assert bb.local_frames >= 1
        r.close()


def test_only_frames_of_interfaces_the_client_opened(server: tuple[Application, int]) -> None:
    app, port = server
    mine, theirs = fresh(), fresh()
    wm = app.blackboard.open_for_writing(TI, mine, owner="w")
    wt = app.blackboard.open_for_writing(TI, theirs, owner="w")
    try:
        with (
            RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0) as a,
            RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0) as b,
        ):
            ra = a.open_for_reading(TI, mine)
            rb = b.open_for_reading(TI, theirs)
            for i in range(10):
                wm.test_int = i + 1
                wm.write()
            assert wait_until(lambda: (ra.read(), ra.test_int)[1] == 10)
            time.sleep(0.1)
            assert a.local_frames == 10 and b.local_frames == 0
            wt.test_int = 3
            wt.write()
            assert wait_until(lambda: (rb.read(), rb.test_int)[1] == 3)
            assert a.local_frames == 10 and b.local_frames == 1
            a.close(ra)  # closed: no more frames for it
            wm.test_int = 99
            wm.write()
            time.sleep(0.1)
            assert a.local_frames == 10
    finally:
        wm.close()
        wt.close()


@pytest.mark.multiprocess
def test_two_processes_use_the_link() -> None:
    """A served instance in another process: its data reaches this one over the link."""
    port = free_port()
    inst = Instance("linkproc", port, "--writer", "TestInterface::P")
    try:
        with RemoteBlackBoard(endpoint(port), "linkproc", timeout=5.0) as bb:
            assert bb.data_path == "local"
            r = bb.open_for_reading(TI, "P")
            assert inst.command("set", "P", 41) == {"ok": True}
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 41)
            assert bb.local_frames >= 1
    finally:
        inst.stop()


@pytest.mark.multiprocess
def test_fawkes_stats_shows_the_same_machine_links(server: tuple[Application, int]) -> None:
    _, port = server
    with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0) as bb:
        assert bb.data_path == "local"
        r = subprocess.run(
            [sys.executable, "-m", "fawkes.cli.main", "stats", "-r", "local/linktest"],
            capture_output=True,
            text=True,
            timeout=40,
            env=dict(os.environ, PYTHONPATH=str(REPO / "src")),
            check=False,
        )
    assert r.returncode == 0, r.stderr
    m = re.search(r"bad inputs, (\d+) same-machine links", r.stdout)
    assert m, r.stdout
    assert int(m.group(1)) >= 1


# ====================================================================== the same results


@pytest.mark.parametrize("local_link", [True, False], ids=["link", "zenoh"])
def test_both_paths_give_the_same_updates_and_events(
    server: tuple[Application, int], local_link: bool
) -> None:
    app, port = server
    ident = fresh()
    w = app.blackboard.open_for_writing(Position3DInterface, ident, owner="w")
    events: list[tuple[str, bool]] = []

    class L(BlackBoardInterfaceListener):
        def bb_interface_data_refreshed(self, iface: Any) -> None:
            events.append(("refreshed", False))

        def bb_interface_data_changed(self, iface: Any) -> None:
            events.append(("changed", True))

    try:
        with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0, local_link=local_link) as bb:
            assert bb.data_path == ("local" if local_link else "zenoh")
            r = bb.open_for_reading(Position3DInterface, ident)
            lst = L("l")
            lst.bbil_add_data_interface(r)
            bb.register_listener(lst)
            w.set_element("translation", 0, 1.5)
            w.write()
            w.write()  # same values: refreshed, not changed
            assert wait_until(lambda: len(events) == 3)
            assert events == [("refreshed", False), ("changed", True), ("refreshed", False)]
            r.read()
            assert r.get_element("translation", 0) == 1.5
            assert r.timestamp() == w.timestamp()
            assert (bb.local_frames >= 2) == local_link
    finally:
        w.close()


def test_known_headers_keep_the_changed_flags_and_follow_a_reopened_interface(
    server: tuple[Application, int],
) -> None:
    """Frames with a header seen before take the short way: the same events in order; a
    closed and reopened interface gets the frames on its new mirror."""
    app, port = server
    ident = fresh()
    w = app.blackboard.open_for_writing(TI, ident, owner="w")
    events: list[tuple[str, int]] = []

    class L(BlackBoardInterfaceListener):
        def bb_interface_data_refreshed(self, iface: Any) -> None:
            iface.read()
            events.append(("refreshed", iface.test_int))

        def bb_interface_data_changed(self, iface: Any) -> None:
            events.append(("changed", iface.test_int))

    try:
        with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0) as bb:
            assert bb.data_path == "local"
            values = [1, 1, 2, 2, 2, 3, 3, 4]
            for _ in range(2):  # the second time on a new mirror of the same interface
                events.clear()
                r = bb.open_for_reading(TI, ident)
                lst = L("l")
                lst.bbil_add_data_interface(r)
                bb.register_listener(lst)
                for v in values:
                    w.test_int = v
                    w.write()
                assert wait_until(lambda: len(events) >= 12)
                time.sleep(0.05)
                expected: list[tuple[str, int]] = []
                last = None
                for v in values:
                    expected.append(("refreshed", v))
                    if v != last:
                        expected.append(("changed", v))
                    last = v
                assert events == expected
                bb.unregister_listener(lst)
                bb.close(r)
            assert bb.errors == 0
    finally:
        w.close()


class _Receiver:
    """A PayloadReceiver that records what it got."""

    def __init__(self) -> None:
        self.applied: list[tuple[bool, bytes, bytes]] = []

    def on_payload(self, buf: bytes) -> None:
        raise AssertionError("not called by LinkRoutes")

    def apply(self, changed: bool, serial: bytes, block: memoryview) -> None:
        self.applied.append((changed, serial, bytes(block)))


def test_link_routes_forget_headers_when_the_receivers_change() -> None:
    routes = LinkRoutes()
    route = route_key("TestInterface", "R")
    serial = uuid.uuid4()
    frame = encode_data("TestInterface", "R", TI.hash(), serial, bytes(TI.data_size()), True)
    head = frame[: len(frame) - TI.data_size()]
    a, b = _Receiver(), _Receiver()
    routes.learn(route, frame, a)  # not routed to a: not learnt
    assert routes.known == {}
    routes.add(route, a)
    assert routes.get(route) is a and len(routes) == 1
    routes.learn(route, frame, a)
    size, apply, changed, known_serial = routes.known[head]
    assert size == len(frame) and changed is True and known_serial == serial.bytes
    apply(changed, known_serial, memoryview(frame)[len(head) :])
    assert a.applied == [(True, serial.bytes, bytes(TI.data_size()))]
    routes.add(route, b)  # replaced: the header is forgotten, a late learn for a refused
    assert routes.known == {}
    routes.learn(route, frame, a)
    assert routes.known == {}
    routes.learn(route, frame, b)
    assert routes.known[head][1] == b.apply
    routes.remove(route)
    assert routes.known == {} and routes.get(route) is None
    # bounded: writers that come and go do not grow it without end
    routes.add(route, a)
    for _ in range(50):
        f = encode_data("TestInterface", "R", TI.hash(), uuid.uuid4(), bytes(TI.data_size()))
        routes.learn(route, f, a)
    assert 0 < len(routes.known) <= 8


# ====================================================================== switched off, fallback


def test_disabled_by_config() -> None:
    app, port = served_app("linkoff", **{"/fawkes/network/local_link": False})
    try:
        assert app.network is not None and app.network.local_link_path is None
        w = app.blackboard.open_for_writing(TI, "X", owner="w")
        with RemoteBlackBoard(endpoint(port), "linkoff", timeout=3.0) as bb:
            assert bb.data_path == "zenoh"
            r = bb.open_for_reading(TI, "X")
            w.test_int = 4
            w.write()
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 4)
            assert bb.local_frames == 0
        assert all(_stats(app)[k] == 0 for k in LINK_STATS)
        w.close()
    finally:
        app.stop()


@pytest.mark.parametrize("value", ["yes", 0, -3, True])
def test_bad_link_settings_are_refused(value: object) -> None:
    key = "local_link" if value == "yes" else "local_link_max_clients"
    path = f"/fawkes/network/{key}"
    cfg = network_config("linkbad", free_port(), **{path: value})
    with pytest.raises(ConfigError) as e:
        NetworkSettings(cfg)
    assert e.value.path == path


def test_switched_off_by_the_client(server: tuple[Application, int]) -> None:
    app, port = server
    with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0, local_link=False) as bb:
        assert bb.data_path == "zenoh"
        assert _stats(app)["local_clients"] == 0


def test_missing_socket_falls_back_to_zenoh_quietly(caplog: pytest.LogCaptureFixture) -> None:
    app, port = served_app("linkgone")
    try:
        assert app.network is not None
        path = app.network.local_link_path
        assert path is not None
        os.unlink(path)  # gone (a cleaned-up runtime dir): the offer points nowhere
        w = app.blackboard.open_for_writing(TI, "G", owner="w")
        with caplog.at_level(logging.INFO, logger="fawkes.net"):
            with RemoteBlackBoard(endpoint(port), "linkgone", timeout=3.0) as bb:
                assert bb.data_path == "zenoh"
                r = bb.open_for_reading(TI, "G")
                w.test_int = 8
                w.write()
                assert wait_until(lambda: (r.read(), r.test_int)[1] == 8)
        assert not [rec for rec in caplog.records if rec.levelno >= logging.WARNING]
        w.close()
    finally:
        app.stop()


def test_too_many_clients_are_refused_and_stay_on_zenoh() -> None:
    app, port = served_app("linkfull", **{"/fawkes/network/local_link_max_clients": 1})
    try:
        w = app.blackboard.open_for_writing(TI, "F", owner="w")
        with (
            RemoteBlackBoard(endpoint(port), "linkfull", timeout=3.0) as a,
            RemoteBlackBoard(endpoint(port), "linkfull", timeout=3.0) as b,
        ):
            assert a.data_path == "local" and b.data_path == "zenoh"
            assert _stats(app)["local_refused"] >= 1
            ra, rb = a.open_for_reading(TI, "F"), b.open_for_reading(TI, "F")
            w.test_int = 2
            w.write()
            assert wait_until(lambda: (ra.read(), ra.test_int)[1] == 2)
            assert wait_until(lambda: (rb.read(), rb.test_int)[1] == 2)
        w.close()
    finally:
        app.stop()


def test_link_lost_while_the_hub_stays_goes_on_over_zenoh(server: tuple[Application, int]) -> None:
    app, port = server
    assert app.network is not None
    ident = fresh()
    w = app.blackboard.open_for_writing(TI, ident, owner="w")
    try:
        with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0) as bb:
            r = bb.open_for_reading(TI, ident)
            assert bb.data_path == "local"
            link = app.network._link
            assert link is not None
            for conn in list(link._conns):
                if conn.client == bb.client_id:
                    conn.sock.shutdown(socket.SHUT_RDWR)  # the hub's end goes away
            assert wait_until(lambda: bb.data_path == "zenoh")
            time.sleep(0.1)  # the Zenoh data subscription reaches the hub
            w.test_int = 12
            w.write()
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 12)
            assert bb.is_alive() and r.is_valid()
    finally:
        w.close()


def _export(app: Application, uid: str) -> Any:
    """The hub's export of ``uid`` (the one server that has one)."""
    assert app.network is not None
    found = [
        sv.server._exports[uid]
        for sv in app.network._serving
        if sv.server is not None and uid in sv.server._exports
    ]
    assert len(found) == 1
    return found[0]


def test_no_zenoh_put_while_every_client_takes_the_link(server: tuple[Application, int]) -> None:
    """All proxies on links and no Zenoh subscriber: the frame goes over the links only; a
    Zenoh subscriber of the data key, or a client on Zenoh, gets every frame again."""
    app, port = server
    ident = fresh()
    uid = f"TestInterface::{ident}"
    w = app.blackboard.open_for_writing(TI, ident, owner="w")
    keys = Keys("linktest")
    raw = open_session(zenoh_config(mode="client", connect=[endpoint(port)]))
    try:
        with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0) as bb:
            r = bb.open_for_reading(TI, ident)
            assert bb.data_path == "local"
            export = _export(app, uid)
            assert wait_until(lambda: export.zput is False)
            w.test_int = 1
            w.write()
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 1)  # the link still has it
            # A plain Zenoh subscriber of the data key: the hub puts again.
            got: list[bytes] = []
            sub = raw.declare_subscriber(
                keys.iface("data", "TestInterface", ident),
                lambda s: got.append(s.payload.to_bytes()),
            )
            assert wait_until(lambda: export.zput is True)

            def written_and_seen(value: int) -> bool:
                w.test_int = value
                w.write()
                return wait_until(lambda: len(got) > 0, timeout=0.2)

            assert wait_until(lambda: written_and_seen(2))
            sub.undeclare()
            assert wait_until(lambda: export.zput is False)
            # A client on Zenoh: the put is back the moment its open returns.
            with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0, local_link=False) as z:
                rz = z.open_for_reading(TI, ident)
                assert export.zput is True
                w.test_int = 3
                w.write()
                assert wait_until(lambda: (rz.read(), rz.test_int)[1] == 3)
                z.close(rz)
                # its proxy closed and its Zenoh subscription gone: links only again
                assert wait_until(lambda: export.zput is False)
            w.test_int = 4
            w.write()
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 4)
    finally:
        close_session(raw)
        w.close()


def test_the_zenoh_put_comes_back_when_the_link_is_lost(server: tuple[Application, int]) -> None:
    app, port = server
    assert app.network is not None
    ident = fresh()
    w = app.blackboard.open_for_writing(TI, ident, owner="w")
    try:
        with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0) as bb:
            bb.open_for_reading(TI, ident)
            export = _export(app, f"TestInterface::{ident}")
            assert wait_until(lambda: export.zput is False)
            link = app.network._link
            assert link is not None
            for conn in list(link._conns):
                if conn.client == bb.client_id:
                    conn.sock.shutdown(socket.SHUT_RDWR)
            assert wait_until(lambda: export.links == ())
            assert export.zput is True  # the hub knows before any Zenoh subscription arrives
    finally:
        w.close()


def test_hub_restart_gets_a_new_link() -> None:
    port = free_port()
    app, _ = served_app("linkagain", port)
    try:
        assert app.network is not None
        w = app.blackboard.open_for_writing(TI, "A", owner="w")
        with RemoteBlackBoard(endpoint(port), "linkagain", timeout=3.0) as bb:
            r = bb.open_for_reading(TI, "A")
            first = app.network.local_link_path
            app.network.stop()
            assert first is not None and not first.exists()
            assert wait_until(lambda: not r.is_valid(), 5.0)
            app.network.start()
            assert wait_until(lambda: r.is_valid() and bb.data_path == "local", 10.0)
            assert app.network.local_link_path != first
            w.test_int = 31
            w.write()
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 31)
            assert bb.local_frames >= 1
        w.close()
    finally:
        app.stop()


# ====================================================================== cost and robustness


def test_a_stuck_reader_never_blocks_the_writer(server: tuple[Application, int]) -> None:
    """The reader's link thread is blocked in a listener: the socket fills, the writer goes
    on; waiting updates of one interface collapse to the newest, which arrives at the end."""
    app, port = server
    ident = fresh()
    w = app.blackboard.open_for_writing(Laser1080Interface, ident, owner="w")
    with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0) as bb:
        r = bb.open_for_reading(Laser1080Interface, ident)
        lst = Waiter(block=True)
        lst.bbil_add_data_interface(r)
        bb.register_listener(lst)
        before = _stats(app)["local_coalesced"]
        done = threading.Event()

        def write_many() -> None:
            for i in range(3000):  # 13 MB: far beyond what the socket buffers
                w.set_element("distances", 1 + i % 1000, 1.0)
                w.set_element("distances", 0, float(i))
                w.write()
            done.set()

        t = threading.Thread(target=write_many, daemon=True)
        t.start()
        assert lst.entered.wait(10)
        assert done.wait(30), "the writer was blocked by a reader that does not read"
        assert _stats(app)["local_coalesced"] > before
        assert bb.data_path == "local"  # one interface's backlog stays small: not dropped
        lst.release.set()
        assert wait_until(lambda: (r.read(), r.get_element("distances", 0))[1] == 2999.0, 10.0)
        t.join(5)
    w.close()


class _Owner:
    """A stand-in blackboard server for the link server alone."""

    def __init__(self) -> None:
        self.attached: list[LinkConnection] = []
        self.detached: list[LinkConnection] = []

    def link_attached(self, conn: LinkConnection) -> None:
        self.attached.append(conn)

    def link_detached(self, conn: LinkConnection) -> None:
        self.detached.append(conn)


def _hello(path: Path, doc: dict[str, object]) -> tuple[socket.socket, dict[str, Any]]:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.settimeout(3.0)
    s.connect(str(path))
    body = json.dumps(doc).encode()
    s.sendall(_LEN.pack(len(body)) + body)
    head = b""
    while len(head) < 4:
        chunk = s.recv(4 - len(head))
        if not chunk:
            return s, {"closed": True}
        head += chunk
    size = _LEN.unpack(head)[0]
    body = b""
    while len(body) < size:
        body += s.recv(size - len(body))
    return s, json.loads(body)


@pytest.fixture
def link_server() -> Iterator[LocalLinkServer]:
    d = Path(os.environ["XDG_RUNTIME_DIR"]) / f"lk{next(_ids)}"
    d.mkdir(mode=0o700)
    srv = LocalLinkServer("unit", d, max_clients=2, max_backlog=1 << 20 | 4096)
    srv.start()
    yield srv
    srv.stop()
    d.rmdir()


def test_socket_is_owner_only_and_removed_on_stop(link_server: LocalLinkServer) -> None:
    st = os.lstat(link_server.path)
    assert stat.S_ISSOCK(st.st_mode) and stat.S_IMODE(st.st_mode) == 0o600
    assert link_server.path.name.endswith(LINK_SUFFIX)
    assert link_threads("unit")
    link_server.stop()
    assert not link_server.path.exists()
    assert not link_threads("unit")


def test_stale_link_sockets_of_a_killed_hub_are_removed() -> None:
    d = Path(os.environ["XDG_RUNTIME_DIR"]) / f"lk{next(_ids)}"
    d.mkdir(mode=0o700)
    stale, other = d / f"unit.dead0001{LINK_SUFFIX}", d / f"other.dead0002{LINK_SUFFIX}"
    for p in (stale, other):  # bound, then closed without unlinking: what kill -9 leaves
        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        s.bind(str(p))
        s.close()
    srv = LocalLinkServer("unit", d)
    srv.start()
    try:
        assert not stale.exists()
        assert other.exists()  # another instance's: not this hub's to judge by name
        assert srv.path.exists()
    finally:
        srv.stop()
        other.unlink()
        d.rmdir()


def test_an_offer_is_taken_only_for_a_link_socket_of_this_user(tmp_path: Path) -> None:
    tmp_path.chmod(0o755)  # others may enter: not a private directory
    for path in ("/tmp/x.sock", "relative.link", str(tmp_path / "x.link")):
        offer = {"path": path, "token": "0" * 32, "host": host_identity()}
        with pytest.raises(NetworkError) as e:
            LocalLinkClient(
                offer, "t", LinkRoutes(), lambda f, err: None, lambda: None, timeout=1.0
            )
        assert "Traceback" not in str(e.value) and path in str(e.value)
    offer = {"path": "/tmp/y.link", "token": "0" * 32, "host": "elsewhere"}
    with pytest.raises(NetworkError, match="not for this machine"):
        LocalLinkClient(offer, "t", LinkRoutes(), lambda f, err: None, lambda: None)


def test_hub_stop_removes_the_socket_and_its_thread() -> None:
    app, _ = served_app("linkclean")
    assert app.network is not None
    path = app.network.local_link_path
    assert (
        path is not None
        and path.exists()
        and path.parent == Path(local_endpoint("linkclean").split("/", 1)[1]).parent
    )
    app.stop()
    assert not path.exists()
    assert wait_until(lambda: not any("linkclean" in t.name for t in threading.enumerate()))


def test_hello_needs_a_valid_one_time_token(link_server: LocalLinkServer) -> None:
    owner = _Owner()
    assert link_server.offer(owner, "c" * 32, "abc", "another machine") is None
    offer = link_server.offer(owner, "c" * 32, "abc", host_identity())
    assert offer is not None and offer["path"] == str(link_server.path)
    s, reply = _hello(link_server.path, {"token": "0" * 32})
    assert reply["ok"] is False and "token" in reply["message"]
    s.close()
    s, reply = _hello(link_server.path, {"token": offer["token"]})
    assert reply["ok"] is True
    assert wait_until(lambda: len(owner.attached) == 1)
    s2, reply = _hello(link_server.path, {"token": offer["token"]})  # used up
    assert reply["ok"] is False
    s2.close()
    assert link_server.stats()["local_refused"] == 2
    s.close()
    assert wait_until(lambda: len(owner.detached) == 1)
    assert link_server.stats()["local_clients"] == 0


_NOBODY = 65534


def _as_nobody(path: Path, token: str) -> int:
    """Exit status of a forked child that, as user nobody, connects to ``path`` and says hello
    with ``token``: 0 connection refused by permissions, 1 hello refused, 3 accepted."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # fork with threads: no exec
        pid = os.fork()
    if pid == 0:  # pragma: no cover - the child reports through its exit status
        code = 5
        try:
            os.setgroups([])
            os.setgid(_NOBODY)
            os.setuid(_NOBODY)
            _, reply = _hello(path, {"token": token})
            code = 3 if reply.get("ok") is True else 1
        except PermissionError:
            code = 0
        except BaseException:
            code = 5
        os._exit(code)
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status)


@pytest.mark.skipif(os.getuid() != 0, reason="needs root to switch to another user")
def test_another_user_can_neither_reach_nor_use_a_link(server: tuple[Application, int]) -> None:
    app, _ = server
    assert app.network is not None and app.network.local_link_path is not None
    assert _as_nobody(app.network.local_link_path, "0" * 32) == 0  # the 0700 directory
    # Even where the socket is reachable (made so here), the hub checks the peer's user.
    d = Path(tempfile.mkdtemp(prefix="fk-lk-"))
    d.chmod(0o755)
    srv = LocalLinkServer("open", d)
    srv.start()
    try:
        os.chmod(srv.path, 0o666)
        owner = _Owner()
        offer = srv.offer(owner, "e" * 32, "abe", host_identity())
        assert offer is not None
        assert _as_nobody(srv.path, offer["token"]) == 1
        assert srv.stats()["local_refused"] == 1 and owner.attached == []
    finally:
        srv.stop()
        d.rmdir()


def test_garbage_hello_is_refused(link_server: LocalLinkServer) -> None:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.settimeout(3.0)
    s.connect(str(link_server.path))
    s.sendall(_LEN.pack(1 << 30) + b"x")  # announces a huge record
    assert s.recv(4096)  # the refusal
    s.close()
    assert wait_until(lambda: link_server.stats()["local_refused"] == 1)


def test_a_connection_that_says_no_hello_is_closed(link_server: LocalLinkServer) -> None:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.settimeout(10.0)
    s.connect(str(link_server.path))
    try:
        refusal = s.recv(4096)  # after the hello deadline (2 s): the refusal, then the end
        assert b"no hello" in refusal
        assert wait_until(lambda: link_server.stats()["local_refused"] == 1)
    finally:
        s.close()


def test_a_reader_that_never_reads_is_disconnected_past_its_backlog(
    link_server: LocalLinkServer, caplog: pytest.LogCaptureFixture
) -> None:
    """Many interfaces, nobody reading: the backlog (newest per interface) passes its bound,
    the client is disconnected and counted; sending never blocked."""
    owner = _Owner()
    offer = link_server.offer(owner, "d" * 32, "abd", host_identity())
    assert offer is not None
    s, reply = _hello(link_server.path, {"token": offer["token"]})
    assert reply["ok"] is True
    assert wait_until(lambda: len(owner.attached) == 1)
    conn = owner.attached[0]
    block = bytes(Laser1080Interface.data_size())
    with caplog.at_level(logging.WARNING, logger="fawkes.net"):
        for i in range(2000):  # 2000 interfaces x 4.3 KB: over the 1 MiB bound
            ident = f"I{i}"
            frame = encode_data(
                "Laser1080Interface", ident, Laser1080Interface.hash(), _ZERO, block
            )
            conn.send(route_key("Laser1080Interface", ident), frame)
        assert wait_until(lambda: link_server.stats()["local_disconnected"] == 1)
    assert wait_until(lambda: owner.detached == [conn])
    assert any("did not read" in r.getMessage() for r in caplog.records)
    s.close()


def test_garbage_over_the_link_is_rejected_by_the_reader(
    server: tuple[Application, int], caplog: pytest.LogCaptureFixture
) -> None:
    app, port = server
    assert app.network is not None
    ident = fresh()
    w = app.blackboard.open_for_writing(TI, ident, owner="w")
    w.test_int = 1
    w.write()
    try:
        with RemoteBlackBoard(endpoint(port), "linktest", timeout=3.0) as bb:
            r = bb.open_for_reading(TI, ident)
            link = app.network._link
            assert link is not None
            conn = next(c for c in link._conns if c.client == bb.client_id)
            route = route_key("TestInterface", ident)
            bad = [
                encode_data("TestInterface", ident, bytes(16), _ZERO, bytes(TI.data_size())),
                encode_data("TestInterface", ident, TI.hash(), _ZERO, bytes(8)),
                b"FK\x01\x01" + bytes(60),
                b"xx",
            ]
            with caplog.at_level(logging.ERROR, logger="fawkes.net"):
                for frame in bad:
                    conn.send(route, frame)
                assert wait_until(lambda: bb.errors >= len(bad))
            assert any("wrong hash" in rec.getMessage() for rec in caplog.records)
            r.read()
            assert r.test_int == 1 and r.is_valid()
            assert bb.data_path == "local"  # bad frames are dropped, the link stays
            w.test_int = 2
            w.write()
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 2)
    finally:
        w.close()
