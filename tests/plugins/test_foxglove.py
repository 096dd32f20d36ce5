"""The foxglove plugin against a real WebSocket client speaking the Foxglove protocol.

The client connects with the subprotocol the current Foxglove app uses (``foxglove.sdk.v1``),
reads ``serverInfo`` and ``advertise``, subscribes, decodes the binary message frames with the
advertised schemas (protobuf descriptors for the typed channels, JSON otherwise), and
publishes back (``advertise`` + client message frames), which must reach the blackboard.
Loopback only; every wait is bounded.
"""

from __future__ import annotations

import base64
import json
import math
import struct
import time
from collections.abc import Iterator
from typing import Any

import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import ClientConnection, connect

from fawkes.clock import Time
from fawkes.errors import ConfigError, PluginLoadError
from fawkes.interfaces import (
    Laser360Interface,
    NavigatorInterface,
    NavPathInterface,
    Position3DInterface,
)
from fawkes.interfaces import TestInterface as TI
from fawkes.plugins.foxglove import FoxglovePlugin, parse_settings
from fawkes.testing import Harness
from fawkes.tf import Transform, TransformPublisher

SUBPROTOCOL = "foxglove.sdk.v1"


def decoder(channel: dict[str, Any]) -> Any:
    """A function bytes -> dict for an advertised channel."""
    if channel["encoding"] == "json":
        return lambda data: json.loads(data)
    assert channel["encoding"] == "protobuf" and channel["schemaEncoding"] == "protobuf"
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))

    def decode(data: bytes) -> Any:
        from google.protobuf.json_format import MessageToDict

        return MessageToDict(cls.FromString(data), preserving_proto_field_name=True)

    return decode


class Client:
    """A minimal Foxglove WebSocket client (sync websockets)."""

    def __init__(self, port: int) -> None:
        self._cm = connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=5)
        self.ws: ClientConnection = self._cm.__enter__()
        assert self.ws.subprotocol == SUBPROTOCOL
        self.channels: dict[int, dict[str, Any]] = {}
        self.server_info: dict[str, Any] = {}
        self.messages: list[tuple[str, int, Any]] = []
        self._subs: dict[int, int] = {}

    def pump(self, until: Any, timeout: float = 5.0) -> bool:
        deadline = time.monotonic() + timeout
        while not until():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            try:
                frame = self.ws.recv(timeout=min(left, 0.2))
            except TimeoutError:
                continue
            if isinstance(frame, str):
                doc = json.loads(frame)
                if doc["op"] == "serverInfo":
                    self.server_info = doc
                elif doc["op"] == "advertise":
                    for ch in doc["channels"]:
                        self.channels[ch["id"]] = ch
            elif frame[0] == 0x01:
                sub, ts = struct.unpack_from("<IQ", frame, 1)
                ch = self.channels[self._subs[sub]]
                self.messages.append((ch["topic"], ts, decoder(ch)(frame[13:])))
        return True

    def topic_id(self, topic: str) -> int:
        return next(i for i, c in self.channels.items() if c["topic"] == topic)

    def subscribe(self, topics: list[str]) -> None:
        subs = []
        for n, topic in enumerate(topics, start=len(self._subs) + 1):
            self._subs[n] = self.topic_id(topic)
            subs.append({"id": n, "channelId": self._subs[n]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def last(self, topic: str) -> Any:
        return [m for t, _ts, m in self.messages if t == topic][-1]

    def publish(self, chan: int, topic: str, doc: dict[str, Any]) -> None:
        self.ws.send(
            json.dumps(
                {
                    "op": "advertise",
                    "channels": [
                        {"id": chan, "topic": topic, "encoding": "json", "schemaName": "x"}
                    ],
                }
            )
        )
        self.ws.send(b"\x01" + struct.pack("<I", chan) + json.dumps(doc).encode())

    def close(self) -> None:
        self._cm.__exit__(None, None, None)


@pytest.fixture
def served() -> Iterator[tuple[Harness, Any]]:
    cfg = {"/foxglove/port": 0, "/foxglove/interfaces": ["*::*"]}
    with Harness(config=cfg, tick=0.1) as h:
        h.clock.set(50.0)
        h.load(FoxglovePlugin, name="foxglove")
        yield h, h.thread("FoxgloveThread")


def wait_messages(h: Harness, client: Client, cond: Any, rounds: int = 50) -> bool:
    for _ in range(rounds):
        h.step()
        if client.pump(cond, timeout=0.1):
            return True
    return False


def test_typed_and_json_channels_reach_a_real_client(served: tuple[Harness, Any]) -> None:
    h, thread = served
    laser = h.open_writer(Laser360Interface, "Laser")
    laser.frame = "laser"
    laser.distances = [1.0 + i / 100 if i % 2 == 0 else 0.0 for i in range(360)]
    laser.write()
    pose = h.open_writer(Position3DInterface, "Pose")
    pose.frame = "map"
    pose.translation = (1.5, -2.0, 0.0)
    pose.rotation = (0.0, 0.0, math.sin(0.25), math.cos(0.25))
    pose.write()
    path = h.open_writer(NavPathInterface, "NavPath")
    path.path_node_1, path.path_node_2, path.path_length = "1.0,2.0", "3.0,2.0", 2
    path.write()
    ti = h.open_writer(TI, "T")
    ti.test_int, ti.test_string = 42, "hello"
    ti.write()
    tfp = TransformPublisher(h.app.blackboard, "test")
    tfp.send_transform(Transform.from_2d(1.0, 2.0, 0.5), Time(50), "map", "odom")
    h.step()
    client = Client(thread.port)
    try:
        topics = [
            "Laser360Interface::Laser",
            "Position3DInterface::Pose",
            "NavPathInterface::NavPath",
            "TestInterface::T",
            "/tf",
            "/log",
        ]
        assert client.pump(lambda: {c["topic"] for c in client.channels.values()} >= set(topics))
        assert "clientPublish" in client.server_info["capabilities"]
        assert client.server_info["supportedEncodings"] == ["json"]
        by_topic = {c["topic"]: c for c in client.channels.values()}
        assert by_topic["Laser360Interface::Laser"]["schemaName"] == "foxglove.LaserScan"
        assert by_topic["Position3DInterface::Pose"]["schemaName"] == "foxglove.PoseInFrame"
        assert by_topic["NavPathInterface::NavPath"]["schemaName"] == "foxglove.PosesInFrame"
        assert by_topic["/tf"]["schemaName"] == "foxglove.FrameTransforms"
        assert by_topic["TestInterface::T"]["encoding"] == "json"
        assert json.loads(by_topic["TestInterface::T"]["schema"])["title"] == "TestInterface"
        client.subscribe(topics)
        want = set(topics) - {"/log"}
        assert wait_messages(h, client, lambda: {t for t, _, _ in client.messages} >= want)

        scan = client.last("Laser360Interface::Laser")
        assert scan["frame_id"] == "laser"
        assert scan["ranges"][0] == 1.0 and scan["ranges"][2] == pytest.approx(1.02, rel=1e-6)
        assert scan["ranges"][1] == "Infinity"  # 0.0 = no return
        assert len(scan["ranges"]) == 360
        assert math.isclose(scan["end_angle"], 2 * math.pi * 359 / 360)
        p = client.last("Position3DInterface::Pose")
        assert p["frame_id"] == "map" and p["pose"]["position"] == {"x": 1.5, "y": -2.0}
        assert math.isclose(p["pose"]["orientation"]["z"], math.sin(0.25))
        assert p["timestamp"] == "1970-01-01T00:00:50Z"  # google.protobuf.Timestamp
        poses = client.last("NavPathInterface::NavPath")["poses"]
        assert [(q["position"]["x"], q["position"]["y"]) for q in poses] == [(1.0, 2.0), (3.0, 2.0)]
        [ft] = client.last("/tf")["transforms"]
        assert (ft["parent_frame_id"], ft["child_frame_id"]) == ("map", "odom")
        assert ft["translation"] == {"x": 1.0, "y": 2.0}
        assert client.last("TestInterface::T") == ti.to_dict()
        ts = [t for topic, t, _ in client.messages if topic == "Position3DInterface::Pose"]
        assert ts[-1] == 50 * 10**9  # log time = the interface timestamp

        h.app.logger.log_info("tester", "hello foxglove")
        assert client.pump(lambda: any(t == "/log" for t, _, _ in client.messages))
        log = client.last("/log")
        assert log["message"] == "hello foxglove" and log["name"] == "tester"
        assert log["level"] == "INFO"
    finally:
        client.close()
        tfp.close()


def test_client_publish_becomes_blackboard_messages(served: tuple[Harness, Any]) -> None:
    h, thread = served
    nav = h.open_writer(NavigatorInterface, "Navigator")
    ti = h.open_writer(TI, "T")
    h.step()
    client = Client(thread.port)
    try:
        assert client.pump(lambda: bool(client.server_info))
        # Foxglove's "publish pose" tool: a PoseInFrame-shaped JSON on /goal_pose
        yaw = 0.8
        client.publish(
            1,
            "/goal_pose",
            {
                "timestamp": {"sec": 1, "nsec": 0},
                "frame_id": "map",
                "pose": {
                    "position": {"x": 3.5, "y": -1.25, "z": 0.0},
                    "orientation": {
                        "x": 0.0,
                        "y": 0.0,
                        "z": math.sin(yaw / 2),
                        "w": math.cos(yaw / 2),
                    },
                },
            },
        )
        client.publish(2, "TestInterface::T/SetTestIntMessage", {"test_int": 17})
        for _ in range(100):
            h.step()
            if nav.msgq_size() and ti.msgq_size():
                break
            time.sleep(0.01)
        goal: Any = nav.msgq_pop()
        assert goal is not None and goal.type_name() == "CartesianGotoMessage"
        assert (goal.x, goal.y) == (3.5, -1.25) and math.isclose(
            goal.orientation, yaw, abs_tol=1e-6
        )
        m: Any = ti.msgq_pop()
        assert m is not None and m.type_name() == "SetTestIntMessage" and m.test_int == 17
        assert thread.messages_received == 2
        # a bad message is logged and dropped, the server keeps serving
        client.publish(3, "TestInterface::T/NoSuchMessage", {})
        for _ in range(50):
            h.step()
            cache = h.app.logger.cache_target
            if cache is not None and cache.records(min_level="WARN"):
                break
            time.sleep(0.01)
        assert cache is not None
        assert "NoSuchMessage" in cache.records(min_level="WARN")[0].message
    finally:
        client.close()


def test_server_stops_with_the_plugin() -> None:
    with Harness(config={"/foxglove/port": 0}) as h:
        h.load(FoxglovePlugin, name="foxglove")
        port = h.thread("FoxgloveThread").port  # type: ignore[attr-defined]
        client = Client(port)
        h.unload("foxglove")
        with pytest.raises(ConnectionClosed):
            for _ in range(50):
                client.ws.recv(timeout=0.1)
        client.close()


def test_settings_refuse_remote_hosts_without_opt_in() -> None:
    from fawkes.config import Configuration

    cfg = Configuration()
    assert parse_settings(cfg).port == 8765 and parse_settings(cfg).host == "127.0.0.1"
    cfg.set_string("/foxglove/host", "0.0.0.0")
    with pytest.raises(ConfigError, match="no authentication"):
        parse_settings(cfg)
    cfg.set_bool("/foxglove/allow_remote", True)
    assert parse_settings(cfg).host == "0.0.0.0"
    cfg.set_int("/foxglove/port", 70000)
    with pytest.raises(ConfigError, match="70000 is not a TCP port"):
        parse_settings(cfg)
    with (
        Harness(config={"/foxglove/host": "example"}) as h,
        pytest.raises(PluginLoadError, match="not an IP address"),
    ):
        h.load(FoxglovePlugin, name="foxglove")
