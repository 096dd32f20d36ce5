"""``schemas: foxglove``: a recording of the demo that Foxglove's 3D panel can draw.

Typed channels with Foxglove's well-known schemas (protobuf; decoded here with the schema
stored in the file), ``/tf`` with the whole tree and ``/map``; the interface data stays
replayable.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.json_format import MessageToDict
from mcap.reader import make_reader

from fawkes import Application
from fawkes.config import Configuration
from fawkes.plugins._mcap import read_flushed
from fawkes.plugins.bblogreplay import BBLogReplayPlugin
from fawkes.testing import Harness


def _decoder(schema: Any) -> Any:
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    return lambda data: MessageToDict(cls.FromString(data), preserving_proto_field_name=True)


def test_foxglove_schemas_recording_of_the_demo(tmp_path: Path) -> None:
    path = tmp_path / "fox.mcap"
    cfg = Configuration()
    for k, v in {
        "/fawkes/mainapp/executor": "inline",
        "/fawkes/mainapp/desired_loop_time": 0,
        "/fawkes/logging/targets": ["cache"],
        "/demo/map": "office",
        "/fawkes/tf/static/laser/frame": "base_link",
        "/fawkes/tf/static/laser/child_frame": "laser",
        "/fawkes/tf/static/laser/translation": [0.0, 0.0, 0.3],
        "/fawkes/bblogger/file": str(path),
        "/fawkes/bblogger/schemas": "foxglove",
    }.items():
        cfg.set_value(k, v)
    app = Application(cfg)
    try:
        app.plugin_manager.load("sim,static_transforms,localization,navigator")
        app.plugin_manager.load("bblogger")
        app.step(20)
        laser = app.blackboard.open_for_reading("Laser360Interface", "Laser")
        final_ranges = list(laser.distances)
        pose = app.blackboard.open_for_reading("Position3DInterface", "Pose")
        final_pose = tuple(pose.translation)
    finally:
        app.stop()

    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        assert summary is not None
        chans = {c.topic: c for c in summary.channels.values()}
        schema_of = {t: summary.schemas[c.schema_id] for t, c in chans.items()}
        expect = {
            "Laser360Interface::Laser": "foxglove.LaserScan",
            "Position3DInterface::Pose": "foxglove.PoseInFrame",
            "NavPathInterface::NavPath": "foxglove.PosesInFrame",
            "/tf": "foxglove.FrameTransforms",
            "/map": "foxglove.SceneUpdate",
        }
        for topic, name in expect.items():
            assert schema_of[topic].name == name and schema_of[topic].encoding == "protobuf"
            assert chans[topic].message_encoding == "protobuf"
        assert chans["Laser360Interface::Laser/fields"].metadata["type"] == "Laser360Interface"
        assert schema_of["MotorInterface::Motor"].encoding == "jsonschema"  # no mapping: JSON
        fh.seek(0)
        got: dict[str, list[Any]] = {}
        for schema, channel, message in make_reader(fh).iter_messages():
            if schema is not None and schema.encoding == "protobuf":
                got.setdefault(channel.topic, []).append(_decoder(schema)(message.data))
    scan = got["Laser360Interface::Laser"][-1]
    assert scan["frame_id"] == "laser"
    assert len(scan["ranges"]) == 360
    for r, d in zip(scan["ranges"], final_ranges, strict=True):
        assert r == ("Infinity" if d == 0.0 else d)
    last_pose = got["Position3DInterface::Pose"][-1]["pose"]["position"]
    assert (last_pose.get("x", 0.0), last_pose.get("y", 0.0)) == final_pose[:2]
    edges = {
        (t["parent_frame_id"], t["child_frame_id"]) for m in got["/tf"] for t in m["transforms"]
    }
    assert edges == {("map", "odom"), ("odom", "base_link"), ("base_link", "laser")}
    [scene] = got["/map"]
    assert scene["entities"][0]["frame_id"] == "map" and scene["entities"][0]["lines"]

    # the interface data is still replayable; the views are skipped
    assert all(not m.topic.startswith("/") for m in read_flushed(path))
    assert any(m.topic == "/tf" for m in read_flushed(path, views=True))
    with Harness(
        config={"/fawkes/bblogreplay/file": str(path), "/fawkes/bblogreplay/realtime": False}
    ) as h:
        h.load(BBLogReplayPlugin, name="bblogreplay")
        thread: Any = h.thread("BBLogReplayThread")
        for _ in range(100):
            h.step()
            if thread.finished:
                break
        assert thread.finished
        assert list(h.read("Laser360Interface::Laser").get("distances")) == final_ranges
