"""The two replay defects of issue 15: enum fields in JSON, and initial states' stamps.

- Replay of a JSON recording of the demo round-trips every interface, enum fields included.
- An interface written long before the recording started is stamped at the start (its own
  time kept as the record's publish_time), so the recording and its replay start at once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from _shared import INTERFACES, require_interfaces
from fawkes import Application
from fawkes.clock import Time
from fawkes.config import Configuration
from fawkes.errors import PluginLoadError
from fawkes.interfaces import NavigatorInterface
from fawkes.interfaces import TestInterface as TI
from fawkes.plugins._mcap import read_flushed, time_to_ns
from fawkes.plugins.bblogger import BBLoggerPlugin
from fawkes.plugins.bblogreplay import BBLogReplayPlugin
from fawkes.testing import Harness

DEMO = "sim,static_transforms,localization,navigator,agent"


def _demo_config(**values: Any) -> Configuration:
    cfg = Configuration()
    cfg.set_string("/fawkes/mainapp/executor", "inline")
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 0)
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    cfg.set_float("/demo/sim/step", 0.05)
    cfg.set_strings("/demo/agent/waypoints", ["kitchen", "lab"])
    cfg.set_string("/fawkes/tf/static/laser/frame", "base_link")
    cfg.set_string("/fawkes/tf/static/laser/child_frame", "laser")
    cfg.set_floats("/fawkes/tf/static/laser/translation", [0.0, 0.0, 0.3])
    for path, value in values.items():
        cfg.set_value(path, value)
    return cfg


def test_replay_of_the_demo_round_trips_every_field(tmp_path: Path) -> None:
    path = tmp_path / "demo.mcap"
    app = Application(_demo_config(**{"/fawkes/bblogger/file": str(path)}))
    try:
        app.plugin_manager.load(DEMO)
        app.plugin_manager.load("bblogger")
        app.step(80)
        final = {
            i.uid: app.blackboard.open_for_reading(i.type, i.id).to_dict()
            for i in app.blackboard.list()
            if i.writer and i.writer != "bblogger"
        }
    finally:
        app.stop()
    uids = {m.topic for m in read_flushed(path)}
    assert uids == set(final)
    assert "NavigatorInterface::Navigator" in uids and "TransformInterface::/tf/odom" in uids
    nav = final["NavigatorInterface::Navigator"]
    assert isinstance(nav["drive_mode"], str)  # an enum field, recorded by item name

    cfg = {"/fawkes/bblogreplay/file": str(path), "/fawkes/bblogreplay/realtime": False}
    with Harness(config=cfg) as h:
        h.load(BBLogReplayPlugin, name="bblogreplay")
        thread: Any = h.thread("BBLogReplayThread")
        for _ in range(200):
            h.step()
            if thread.finished:
                break
        assert thread.finished
        for uid, values in final.items():
            assert h.read(uid).to_dict() == values, uid
        assert isinstance(h.read("NavigatorInterface::Navigator"), NavigatorInterface)
        cache = h.app.logger.cache_target
        assert cache is not None and cache.records(min_level="WARN") == []


def test_initial_state_is_stamped_at_the_recording_start(tmp_path: Path) -> None:
    path = tmp_path / "late.mcap"
    cfg = {"/fawkes/bblogger/file": str(path)}
    with Harness(config=cfg) as h:
        h.clock.set(100.0)
        old = h.open_writer(TI, "Old")
        old.test_int = 7
        old.write()
        old_ns = time_to_ns(old.timestamp())
        h.clock.set(400.0)  # 300 s later the recording starts
        h.load(BBLoggerPlugin, name="bblogger")
        h.step(advance=0.5)
        old.test_int = 8
        old.write()
        h.step(advance=0.5)
    msgs = list(read_flushed(path))
    assert [m.values()["test_int"] for m in msgs] == [7, 8]
    first, second = msgs
    assert first.log_time == 400 * 10**9  # the start of the recording
    assert first.publish_time == old_ns  # the state's own time, kept
    assert second.log_time == 400_500_000_000
    span = (msgs[-1].log_time - msgs[0].log_time) / 1e9
    assert span == 0.5

    replay = {"/fawkes/bblogreplay/file": str(path)}  # real time
    with Harness(config=replay) as h:
        h.clock.set(1000.0)
        h.load(BBLogReplayPlugin, name="bblogreplay")
        h.step()  # the first record at once
        assert h.read("TestInterface::Old").test_int == 7
        h.step(advance=0.5)
        assert h.read("TestInterface::Old").test_int == 8


def test_replay_rate_scales_the_pace(tmp_path: Path) -> None:
    path = tmp_path / "rate.mcap"
    with Harness(config={"/fawkes/bblogger/file": str(path)}) as h:
        h.load(BBLoggerPlugin, name="bblogger")
        ti = h.open_writer(TI, "R")
        for i in range(1, 5):
            ti.test_int = i
            ti.write()
            h.step(advance=1.0)  # one record per recorded second
    cfg = {"/fawkes/bblogreplay/file": str(path), "/fawkes/bblogreplay/rate": 4.0}
    with Harness(config=cfg) as h:
        h.load(BBLogReplayPlugin, name="bblogreplay")
        h.step()
        assert h.read("TestInterface::R").test_int == 1
        h.step(advance=0.5)  # 2 recorded seconds at 4x
        assert h.read("TestInterface::R").test_int == 3
        h.step(advance=0.25)
        assert h.read("TestInterface::R").test_int == 4
    with Harness(config={**cfg, "/fawkes/bblogreplay/rate": 0.0}) as h:
        with pytest.raises(PluginLoadError, match="rate must be > 0"):
            h.load(BBLogReplayPlugin, name="bblogreplay")


def test_every_write_is_recorded_not_one_per_loop(tmp_path: Path) -> None:
    """A writer faster than the main loop (1 kHz vs 30 Hz) loses nothing: the recorder taps
    every write (a listener in the writer's thread) and writes them out in its loop."""
    path = tmp_path / "fast.mcap"
    with Harness(config={"/fawkes/bblogger/file": str(path)}) as h:
        h.load(BBLoggerPlugin, name="bblogger")
        ti = h.open_writer(TI, "Fast")
        ti.set_auto_timestamping(False)
        h.step()  # the recorder picks the new interface up (observer, then a re-scan)
        n = 0
        for _loop in range(3):
            for _ in range(40):  # 40 writes between two loops, 1 ms apart
                n += 1
                ti.test_int = n
                ti.set_timestamp(Time.from_float(1.0 + n / 1000))
                ti.write()
            ti.write()  # no new data: not a record
            h.step()
        thread: Any = h.thread("BBLoggerThread")
        assert thread.dropped == 0
    got = [m.values()["test_int"] for m in read_flushed(path)]
    assert got == list(range(1, n + 1))


def test_recorder_uses_the_interfaces_own_class(tmp_path: Path) -> None:
    """With the C++ TestInterface XML in the interface paths (another hash than the bundled
    one), the bundled TestInterface an instance writes is still recorded, by its own class."""
    from fawkes.interface import registry

    require_interfaces()
    registry.add_path(INTERFACES)  # the suite's conftest restores the registry afterwards
    assert registry.get("TestInterface").hash() != TI.hash()
    path = tmp_path / "own.mcap"
    with Harness(config={"/fawkes/bblogger/file": str(path)}) as h:
        ti = h.open_writer(TI, "Bundled")
        h.load(BBLoggerPlugin, name="bblogger")
        ti.test_int = 5
        ti.write()
        h.step()
    [m] = list(read_flushed(path))
    assert m.hash == TI.hash_printable() and m.values()["test_int"] == 5
    with Harness(config={"/fawkes/bblogreplay/file": str(path)}) as h:  # and replayed
        h.load(BBLogReplayPlugin, name="bblogreplay")
        h.step()
        replayed = h.app.blackboard.open_for_reading(TI, "Bundled")
        assert replayed.test_int == 5
