"""A data or message frame is taken only from the Zenoh session that owns it.

Issue 10 item 2 (c): any session could put forged frames on ``fawkes/NAME/bb/data/...`` that
remote readers accepted, and a remote writer's frames (whose serial every reader sees in the
data header) could be forged on ``bb/write/...``. Now: the hub takes a remote writer's frame
only from the session that opened that writer (the owner of its liveliness token), remote
blackboards take data only from the hub's session; others are dropped and counted. On a
network endpoint the access-control list keeps foreign sessions from publishing as the hub or
listening to remote writers at all.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh
from _netsec import app_with, free_port, private_runtime_dir, wait_until  # noqa: F401

from fawkes.app import Application
from fawkes.interfaces import TestInterface as TI
from fawkes.net import RemoteBlackBoard
from fawkes.net.frames import encode_data, encode_message
from fawkes.net.hub import local_endpoint
from fawkes.net.keys import Keys
from fawkes.net.session import close_session, open_session, zenoh_config

KEYS = Keys("forgebot")
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[Application, str]]:
    port = free_port()
    app = app_with("forgebot", ["local", f"tcp/127.0.0.1:{port}"])
    yield app, f"tcp/127.0.0.1:{port}"
    app.stop()


def _foreign(ep: str) -> zenoh.Session:
    return open_session(zenoh_config(mode="client", connect=[ep], connect_timeout_ms=3000))


def _block(value: int) -> bytes:
    probe = TI()
    probe.test_int = value
    return probe.to_bytes()


def _forged_write(serial: uuid.UUID, value: int) -> bytes:
    return encode_data("TestInterface", "Forge", TI.hash(), serial, _block(value), True)


@pytest.mark.parametrize("where", ["local", "tcp"])
def test_forged_frames_for_a_remote_writer_are_dropped_and_counted(
    served: tuple[Application, str], where: str
) -> None:
    app, tcp = served
    ep = local_endpoint("forgebot") if where == "local" else tcp
    assert app.network is not None
    reader = app.blackboard.open_for_reading(TI, "Forge", owner="victim-reader")
    attacker = _foreign(ep)
    try:
        with RemoteBlackBoard(ep, "forgebot", timeout=3.0) as bb:
            w = bb.open_for_writing(TI, "Forge")
            w.test_int = 1
            w.write()
            assert wait_until(lambda: (reader.read(), reader.test_int)[1] == 1)
            before = app.network.statistics()["forged"]
            serial = w.serial()  # what every reader sees in the data frames' header
            for i in range(20):
                attacker.put(
                    KEYS.iface("write", "TestInterface", "Forge"), _forged_write(serial, 666)
                )
                # Even claiming the writer's session (a guess: the id is not visible) fails.
                attacker.put(
                    KEYS.iface("write", "TestInterface", "Forge"),
                    _forged_write(serial, 667),
                    source_info=zenoh.SourceInfo(attacker.declare_publisher("x").id, i),
                )
            assert wait_until(lambda: app.network.statistics()["forged"] >= before + 40)  # type: ignore[union-attr]
            reader.read()
            assert reader.test_int == 1  # never 666 or 667
            stats = app.statistics().network  # what `fawkes stats` shows
            assert stats is not None and stats["forged"] >= before + 40
            w.test_int = 2
            w.write()  # the owner still writes
            assert wait_until(lambda: (reader.read(), reader.test_int)[1] == 2)
    finally:
        close_session(attacker)
        reader.close()


def test_forged_messages_through_anothers_reader_are_dropped(
    served: tuple[Application, str],
) -> None:
    app, _ = served
    assert app.network is not None
    w = app.blackboard.open_for_writing(TI, "Cmd", owner="motor")
    attacker = _foreign(local_endpoint("forgebot"))
    try:
        with RemoteBlackBoard(local_endpoint("forgebot"), "forgebot", timeout=3.0) as bb:
            r = bb.open_for_reading(TI, "Cmd")
            before = app.network.statistics()["forged"]
            msg = TI.SetTestIntMessage(test_int=99)
            frame = encode_message(
                "TestInterface",
                "Cmd",
                TI.hash(),
                "SetTestIntMessage",
                r.serial(),
                r.serial(),
                r.serial(),
                1,
                0,
                "attacker",
                msg._data,
            )
            for _ in range(10):
                attacker.put(KEYS.iface("msg", "TestInterface", "Cmd"), frame)
            assert wait_until(lambda: app.network.statistics()["forged"] >= before + 10)  # type: ignore[union-attr]
            assert w.msgq_size() == 0
            r.msgq_enqueue(TI.SetTestIntMessage(test_int=5))  # the owner's message arrives
            assert wait_until(lambda: w.msgq_size() == 1)
            assert w.msgq_pop().test_int == 5  # type: ignore[union-attr]
    finally:
        close_session(attacker)
        w.close()


@pytest.mark.parametrize("where", ["local", "tcp", "link"])
def test_remote_readers_take_data_only_from_the_hub(
    served: tuple[Application, str], where: str
) -> None:
    """Over Zenoh (the local socket, TCP) and over the same-machine link, where the reader
    declares no Zenoh data subscription: forged data frames never reach it."""
    app, tcp = served
    ep = local_endpoint("forgebot") if where != "tcp" else tcp
    w = app.blackboard.open_for_writing(TI, "Seen", owner="sensor")
    w.test_int = 1
    w.write()
    attacker = _foreign(ep)
    try:
        with RemoteBlackBoard(ep, "forgebot", timeout=3.0, local_link=where == "link") as bb:
            assert bb.data_path == ("local" if where == "link" else "zenoh")
            r = bb.open_for_reading(TI, "Seen")
            r.read()
            assert r.test_int == 1
            frame = encode_data("TestInterface", "Seen", TI.hash(), w.serial(), _block(666), True)
            for _ in range(20):
                attacker.put(KEYS.iface("data", "TestInterface", "Seen"), frame)
            if where == "local":  # reached the reader: dropped there and counted
                assert wait_until(lambda: bb.forged >= 20)
            else:  # TCP: stopped by the access control; link: no Zenoh data subscription
                time.sleep(0.3)
                assert bb.forged == 0
            r.read()
            assert r.test_int == 1
            w.test_int = 2
            w.write()
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 2)
            assert (bb.local_frames >= 1) == (where == "link")  # the real data: by link
            # The hub's id is known now (the reader's fast path): forged frames, with no
            # source or with the attacker's own, are still dropped.
            before = bb.forged
            pub = attacker.declare_publisher(KEYS.iface("data", "TestInterface", "Seen"))
            try:
                for i in range(20):
                    src = zenoh.SourceInfo(pub.id, i) if i % 2 else None
                    pub.put(frame, source_info=src)
                if where == "local":
                    assert wait_until(lambda: bb.forged >= before + 20)
                else:
                    time.sleep(0.3)
                    assert bb.forged == before
            finally:
                pub.undeclare()
            r.read()
            assert r.test_int == 2
    finally:
        close_session(attacker)
        w.close()


def test_fawkes_stats_shows_the_dropped_frames(served: tuple[Application, str]) -> None:
    assert served[0].network is not None
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    r = subprocess.run(
        [sys.executable, "-m", "fawkes.cli.main", "stats", "-r", "local/forgebot"],
        capture_output=True,
        text=True,
        timeout=40,
        env=env,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    m = re.search(r"network: \d+ remote instances, (\d+) forged frames dropped", r.stdout)
    assert m, r.stdout
    assert int(m.group(1)) >= 1  # the tests above (module order) had frames dropped


def test_a_tcp_peer_can_neither_eavesdrop_on_writers_nor_answer_for_the_hub(
    served: tuple[Application, str],
) -> None:
    app, tcp = served
    spy = _foreign(tcp)
    heard: list[str] = []
    sub = spy.declare_subscriber("fawkes/forgebot/bb/write/**", lambda s: heard.append(str(s)))
    fake = spy.declare_queryable("fawkes/forgebot/bb/list", lambda q: q.reply(q.key_expr, b"{}"))
    reader = app.blackboard.open_for_reading(TI, "Spied", owner="r")
    try:
        time.sleep(0.2)
        with RemoteBlackBoard(tcp, "forgebot", timeout=3.0) as bb:  # the fake never answers
            w = bb.open_for_writing(TI, "Spied")
            for i in range(10):
                w.test_int = i
                w.write()
            assert wait_until(lambda: (reader.read(), reader.test_int)[1] == 9)
            assert bb.list("TestInterface", "Spied")[0].has_writer
        assert heard == []
        # Zenoh's admin space would list sessions (off by default for peers, denied by the
        # ACL besides): only the spy's own answers come back.
        own = f"@/{spy.zid()}/"
        keys = [str(r.ok.key_expr) for r in spy.get("@/**", timeout=1.0) if r.ok is not None]
        assert [k for k in keys if not k.startswith(own)] == [], keys
    finally:
        sub.undeclare()
        fake.undeclare()
        reader.close()
        close_session(spy)


def test_a_foreign_session_cannot_close_anothers_instances(
    served: tuple[Application, str],
) -> None:
    app, _ = served
    ep = local_endpoint("forgebot")
    attacker = _foreign(ep)
    try:
        with RemoteBlackBoard(ep, "forgebot", timeout=3.0) as bb:
            w = bb.open_for_writing(TI, "Kept")
            seen = [
                str(r.ok.key_expr)
                for r in attacker.liveliness().get("fawkes/forgebot/bb/client/*", timeout=1.0)
                if r.ok is not None
            ]
            assert f"fawkes/forgebot/bb/client/{bb.client_id}" in seen  # the id is public
            for doc in (
                {"client": bb.client_id, "all": True, "zid": str(attacker.zid())},
                {"client": bb.client_id, "serial": w.serial().hex, "zid": str(attacker.zid())},
            ):
                replies = list(
                    attacker.get(KEYS.bb("close"), payload=json.dumps(doc).encode(), timeout=2.0)
                )
                assert any(r.ok is not None for r in replies)
            assert app.blackboard.list("TestInterface", "Kept")[0].has_writer
            w.test_int = 8
            w.write()
            reader = app.blackboard.open_for_reading(TI, "Kept", owner="check")
            assert wait_until(lambda: (reader.read(), reader.test_int)[1] == 8)
            reader.close()
    finally:
        close_session(attacker)


@pytest.mark.parametrize("where", ["local", "tcp"])
def test_a_copied_liveliness_token_that_goes_does_not_close_the_owners_writer(
    served: tuple[Application, str], where: str
) -> None:
    app, tcp = served
    ep = local_endpoint("forgebot") if where == "local" else tcp
    attacker = _foreign(ep)
    try:
        with RemoteBlackBoard(ep, "forgebot", timeout=3.0) as bb:
            w = bb.open_for_writing(TI, "Token")
            for key in (
                KEYS.writer("TestInterface", "Token", bb.client_id),
                KEYS.client(bb.client_id),
            ):
                token = attacker.liveliness().declare_token(key)
                time.sleep(0.2)
                token.undeclare()  # Zenoh reports a DELETE only when the last such token goes
            time.sleep(0.5)
            assert app.blackboard.list("TestInterface", "Token")[0].has_writer
            w.close()
    finally:
        close_session(attacker)
