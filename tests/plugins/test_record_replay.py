"""bblogger / bblogreplay (SPEC §18, §24): MCAP content, raw round trip, replay, crash."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader

from fawkes.clock import Time
from fawkes.errors import CannotInitializeThreadError, PluginLoadError
from fawkes.interfaces import Position3DInterface
from fawkes.interfaces import TestInterface as TI
from fawkes.plugins._mcap import read_flushed
from fawkes.plugins.bblogger import BBLoggerPlugin
from fawkes.plugins.bblogreplay import BBLogReplayPlugin
from fawkes.testing import Harness

STEPS = 6


def _record(
    path: Path, encoding: str = "json"
) -> list[dict[str, tuple[Time, bytes, dict[str, Any]]]]:
    """Record STEPS changing interfaces; returns per step uid -> (ts, bytes, values)."""
    cfg = {
        "/fawkes/bblogger/file": str(path),
        "/fawkes/bblogger/interfaces": ["TestInterface::*", "Position3DInterface::Pose*"],
        "/fawkes/bblogger/encoding": encoding,
    }
    seen: list[dict[str, tuple[Time, bytes, dict[str, Any]]]] = []
    with Harness(config=cfg, tick=0.1) as h:
        h.load(BBLoggerPlugin, name="bblogger")
        ti = h.open_writer(TI, "A")
        other = h.open_writer(Position3DInterface, "Other")  # not matched
        pos = None
        for i in range(STEPS):
            ti.test_int = i * 10 - 7
            ti.test_string = f"step {i}"
            ti.test_bool = i % 2 == 1
            ti.write()
            other.frame = "x"
            other.write()
            if i == 2:  # appears later: picked up by the observer
                pos = h.open_writer(Position3DInterface, "Pose1")
            if pos is not None:
                pos.translation = (float(i), 2.5, -1.0)
                pos.frame = "map"
                pos.write()
            step = {"TestInterface::A": (ti.timestamp(), ti.to_bytes(), ti.to_dict())}
            if pos is not None:
                step["Position3DInterface::Pose1"] = (
                    pos.timestamp(),
                    pos.to_bytes(),
                    pos.to_dict(),
                )
            seen.append(step)
            h.step()
            if i == 3:  # unchanged interface in this step: nothing recorded for it
                h.step()
    return seen


def _ns(t: Time) -> int:
    return t.sec * 1_000_000_000 + t.usec * 1000


def test_json_recording_is_readable_by_mcap(tmp_path: Path) -> None:
    path = tmp_path / "rec.mcap"
    seen = _record(path)
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        assert summary is not None
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {"TestInterface::A", "Position3DInterface::Pose1"}
        ch = topics["TestInterface::A"]
        assert ch.message_encoding == "json"
        assert ch.metadata["hash"] == TI.hash_printable()
        schema = summary.schemas[ch.schema_id]
        assert schema.name == "TestInterface" and schema.encoding == "jsonschema"
        js = json.loads(schema.data)
        assert js["properties"]["test_int"]["type"] == "integer"
        assert js["properties"]["test_string"]["maxLength"] == 29
        pschema = json.loads(summary.schemas[topics["Position3DInterface::Pose1"].schema_id].data)
        assert pschema["properties"]["translation"]["maxItems"] == 3
        got: dict[str, list[tuple[int, dict[str, Any]]]] = {}
        fh.seek(0)
        for _s, c, m in make_reader(fh).iter_messages(log_time_order=False):
            got.setdefault(c.topic, []).append((m.log_time, json.loads(m.data)))
    for uid in ("TestInterface::A", "Position3DInterface::Pose1"):
        expect = [(_ns(s[uid][0]), s[uid][2]) for s in seen if uid in s]
        assert got[uid] == expect
    assert len(got["TestInterface::A"]) == STEPS
    assert len(got["Position3DInterface::Pose1"]) == STEPS - 2


def test_raw_encoding_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "raw.mcap"
    seen = _record(path, "raw")
    with open(path, "rb") as fh:
        msgs = [(c, s, m) for s, c, m in make_reader(fh).iter_messages(log_time_order=False)]
    ch, schema, _m = msgs[0]
    assert ch.message_encoding == "fawkes-raw"
    assert schema is not None and schema.encoding == "fawkes-c-struct"
    assert json.loads(schema.data)["hash"] == TI.hash_printable()
    recorded = [m.data for c, _s, m in msgs if c.topic == "TestInterface::A"]
    assert recorded == [s["TestInterface::A"][1] for s in seen]
    probe = TI()
    probe.from_bytes(recorded[-1])
    assert probe.to_bytes() == seen[-1]["TestInterface::A"][1]
    assert probe.test_string == f"step {STEPS - 1}"


@pytest.mark.parametrize("encoding", ["json", "raw"])
def test_replay_reproduces_values_and_timestamps(tmp_path: Path, encoding: str) -> None:
    path = tmp_path / "rec.mcap"
    seen = _record(path, encoding)
    cfg = {"/fawkes/bblogreplay/file": str(path), "/fawkes/bblogreplay/realtime": False}
    got: list[tuple[Time, bytes]] = []
    with Harness(config=cfg, clock=None, tick=0.1) as h:
        h.load(BBLogReplayPlugin, name="bblogreplay")
        r = h.reader("TestInterface::A")
        for _ in range(3 * STEPS):
            h.step()
            r.read()
            if r.refreshed():
                got.append((r.timestamp(), r.to_bytes()))
        pose = h.read("Position3DInterface::Pose1")
        assert list(pose.get("translation")) == [float(STEPS - 1), 2.5, -1.0]
        assert h.thread("BBLogReplayThread").finished  # type: ignore[attr-defined]
    assert got == [(s["TestInterface::A"][0], s["TestInterface::A"][1]) for s in seen]


def test_realtime_replay_follows_the_clock_and_loops(tmp_path: Path) -> None:
    path = tmp_path / "rec.mcap"
    seen = _record(path)
    cfg = {"/fawkes/bblogreplay/file": str(path), "/fawkes/bblogreplay/loop": True}
    ts = [s["TestInterface::A"][0] for s in seen]
    with Harness(config=cfg, tick=0.0) as h:
        h.load(BBLogReplayPlugin, name="bblogreplay")
        h.step()  # first message at the first loop
        assert h.read("TestInterface::A").timestamp() == ts[0]
        h.step(advance=0.05)
        assert h.read("TestInterface::A").timestamp() == ts[0]
        h.step(advance=float(ts[1] - ts[0]) - 0.05)
        assert h.read("TestInterface::A").timestamp() == ts[1]
        h.step(advance=100.0)  # everything due: the last one wins
        assert h.read("TestInterface::A").timestamp() == ts[-1]
        h.step()  # loop: starts over
        assert h.read("TestInterface::A").timestamp() == ts[0]
        assert h.thread("BBLogReplayThread").passes == 1  # type: ignore[attr-defined]


def test_replay_reports_hash_mismatch(tmp_path: Path) -> None:
    from mcap.writer import CompressionType, Writer

    path = tmp_path / "bad.mcap"
    with open(path, "wb") as fh:
        w = Writer(fh, compression=CompressionType.NONE)
        w.start()
        sid = w.register_schema("TestInterface", "jsonschema", b"{}")
        cid = w.register_channel(
            "TestInterface::A", "json", sid, {"type": "TestInterface", "id": "A", "hash": "00" * 16}
        )
        w.add_message(cid, 1_000_000_000, b"{}", 1_000_000_000)
        w.finish()  # type: ignore[no-untyped-call]
    with Harness(config={"/fawkes/bblogreplay/file": str(path)}) as h:
        with pytest.raises((PluginLoadError, CannotInitializeThreadError)) as ei:
            h.load(BBLogReplayPlugin, name="bblogreplay")
        text = repr(ei.value) + str(ei.value.__cause__)
        assert "hash" in text and TI.hash_printable() in text


_CRASH_SCRIPT = """
import sys, time
from fawkes.interfaces import TestInterface
from fawkes.plugins.bblogger import BBLoggerPlugin
from fawkes.testing import Harness

cfg = {"/fawkes/bblogger/file": sys.argv[1], "/fawkes/bblogger/flush_interval": 0.0,
       "/fawkes/bblogger/chunk_size": 256}
with Harness(config=cfg, tick=0.1) as h:
    h.load(BBLoggerPlugin, name="bblogger")
    w = h.open_writer(TestInterface, "C")
    for i in range(int(sys.argv[2])):
        w.test_int = i
        w.write()
        h.step()
    print("READY", flush=True)
    time.sleep(30)
"""


@pytest.fixture
def procs() -> Iterator[list[subprocess.Popen[str]]]:
    started: list[subprocess.Popen[str]] = []
    yield started
    for p in started:
        if p.poll() is None:
            p.kill()
        p.wait(timeout=10)
        if p.stdout is not None:
            p.stdout.close()


def test_crashed_recording_is_readable(tmp_path: Path, procs: list[subprocess.Popen[str]]) -> None:
    path = tmp_path / "crash.mcap"
    n = 25
    p = subprocess.Popen(
        [sys.executable, "-c", _CRASH_SCRIPT, str(path), str(n)],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    procs.append(p)
    assert p.stdout is not None
    deadline = time.monotonic() + 20
    line = ""
    while time.monotonic() < deadline and p.poll() is None:
        line = p.stdout.readline()
        if line.strip() == "READY":
            break
    assert line.strip() == "READY"
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=10)
    # The library's streaming reader reads the complete chunks and stops at the cut.
    vals: list[int] = []
    with open(path, "rb") as fh:
        reader = make_reader(_NonSeekable(fh))  # type: ignore[arg-type]
        try:
            for _s, c, m in reader.iter_messages(log_time_order=False):
                assert c.topic == "TestInterface::C"
                vals.append(json.loads(m.data)["test_int"])
        except EndOfFile:
            pass
    assert vals == list(range(n))
    assert [r.values()["test_int"] for r in read_flushed(path)] == list(range(n))


class _NonSeekable:
    """A read-only file wrapper that says it cannot seek (selects mcap's streaming reader)."""

    def __init__(self, fh: Any) -> None:
        self._fh = fh

    def read(self, n: int = -1) -> bytes:
        return bytes(self._fh.read(n))

    def seekable(self) -> bool:
        return False

    def readable(self) -> bool:
        return True
