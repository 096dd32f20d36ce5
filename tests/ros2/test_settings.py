"""``/fawkes/ros2`` parsing and the conversions, without starting ROS 2 (no DDS participant)."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest

from fawkes.blackboard import LocalBlackBoard
from fawkes.config import Configuration
from fawkes.errors import ConfigError
from fawkes.interfaces import Laser360Interface, MotorInterface, NavPathInterface
from fawkes.interfaces import TestInterface as _TestInterface
from fawkes.plugins.ros2 import DEFAULT_MAPPINGS, convert, parse_settings, topic_for_interface


def cfg(**values: Any) -> Configuration:
    c = Configuration()
    for path, value in values.items():
        c.set_value("/fawkes/ros2/" + path, value)
    return c


def test_defaults_are_the_nav2_and_rviz_names() -> None:
    s = parse_settings(Configuration())
    topics = {m.topic: (m.kind, m.interface) for m in s.mappings}
    assert topics == {
        "/scan": ("laser_scan", "Laser360Interface::Laser"),
        "/odom": ("odometry", "Position3DInterface::Odometry"),
        "/amcl_pose": ("pose", "Position3DInterface::Pose"),
        "/plan": ("path", "NavPathInterface::NavPath"),
        "/cmd_vel": ("cmd_vel", "MotorInterface::Motor"),
        "/goal_pose": ("goal", "NavigatorInterface::Navigator"),
        "/map": ("map", ""),
        "/clock": ("clock", ""),
    }
    by_name = {m.name: m for m in s.mappings}
    assert by_name["map"].durability == "transient_local" and by_name["map"].depth == 1
    assert all(m.reliability == "reliable" for m in s.mappings)
    assert (s.node_name, s.namespace, s.domain_id, s.executor) == ("fawkes", "", None, "events")
    assert s.discovery_range == ""  # not configured: environment, else LOCALHOST
    assert s.map_source == ""  # no /demo/map: no map to publish
    assert len(DEFAULT_MAPPINGS) == 8


def test_per_mapping_overrides_and_own_mappings() -> None:
    s = parse_settings(
        cfg(
            **{
                "namespace": "robot1",
                "domain_id": 7,
                "discovery_range": "subnet",
                "topics/scan/topic": "front/scan",
                "topics/scan/reliability": "best_effort",
                "topics/scan/rate": 10.0,
                "topics/scan/frame": "laser",
                "topics/scan/depth": 3,
                "topics/plan/enabled": False,
                "topics/rear/kind": "laser_scan",
                "topics/rear/interface": "Laser360Interface::Rear",
                "topics/mine/kind": "json",
                "topics/mine/interface": "TestInterface::Mine",
            }
        )
    )
    by_name = {m.name: m for m in s.mappings}
    assert s.namespace == "/robot1" and s.domain_id == 7 and s.discovery_range == "SUBNET"
    scan = by_name["scan"]
    assert (scan.topic, scan.reliability, scan.rate, scan.frame, scan.depth) == (
        "front/scan", "best_effort", 10.0, "laser", 3)  # fmt: skip
    assert "plan" not in by_name
    assert by_name["rear"].topic == "/rear" and by_name["rear"].direction == "out"
    assert by_name["mine"].ros_type == "std_msgs/msg/String"


@pytest.mark.parametrize(
    ("path", "value", "needle"),
    [
        ("domain_id", 300, "domain_id"),
        ("node_name", "bad name", "node_name"),
        ("discovery_range", "WORLD", "discovery_range"),
        ("executor", "fast", "executor"),
        ("topics/scan/topic", "/2scan", "topics/scan/topic"),
        ("topics/scan/reliability", "sometimes", "reliability"),
        ("topics/scan/durability", "forever", "durability"),
        ("topics/scan/rate", -1.0, "rate"),
        ("topics/scan/interface", "Position3DInterface::X", "interface"),
        ("topics/x/kind", "telepathy", "topics/x/kind"),
        ("topics/odom/topic", "/scan", "used by two mappings"),
        ("generic/interfaces", ["NoSeparator"], "generic/interfaces"),
    ],
)
def test_bad_values_name_their_key(path: str, value: Any, needle: str) -> None:
    with pytest.raises(ConfigError, match=needle.replace("/", ".")):
        parse_settings(cfg(**{path: value}))


def test_json_topic_names_are_legal() -> None:
    assert topic_for_interface("/fawkes", "TestInterface", "Bridge 1") == (
        "/fawkes/TestInterface/Bridge_1"
    )
    assert topic_for_interface("/fawkes", "TransformInterface", "/tf/base-link") == (
        "/fawkes/TransformInterface/tf/base_link"
    )
    assert topic_for_interface("/x", "T", "1st.one") == "/x/T/_1st_one"


def test_json_messages_become_interface_messages() -> None:
    text = json.dumps({"message": "SetTestInt", "fields": {"test_int": -5}})
    msg = convert.json_to_message(_TestInterface, text)
    assert msg.type_name() == "SetTestIntMessage" and msg.test_int == -5
    for bad, needle in (
        ("{", "not JSON"),
        ('{"fields": {}}', "expected"),
        ('{"message": "Nope"}', "no message type 'Nope'"),
        ('{"message": "SetTestInt", "fields": {"nope": 1}}', "no field 'nope'"),
        ('{"message": "SetTestInt", "fields": {"test_int": "x"}}', "test_int"),
    ):
        with pytest.raises(ValueError, match=needle):
            convert.json_to_message(_TestInterface, bad)


def test_path_points_skip_what_does_not_parse() -> None:
    bb = LocalBlackBoard()
    p: Any = bb.open_for_writing(NavPathInterface, "P")
    p.path_node_1, p.path_node_2, p.path_node_3 = "1.0,2.0", "garbage", "3,4"
    p.path_length = 3
    assert convert.path_points(p) == [(1.0, 2.0), (3.0, 4.0)]
    assert convert.yaw_to_quaternion(math.pi / 2) == pytest.approx(
        (0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5))
    )


def test_laser_and_twist_conversions_with_the_real_message_classes() -> None:
    pytest.importorskip("sensor_msgs.msg", reason="the ros2 extra is not installed")
    from fawkes.plugins.ros2.thread import _import_messages

    msgs = _import_messages()
    bb = LocalBlackBoard()
    laser: Any = bb.open_for_writing(Laser360Interface, "L")
    laser.frame = "base_laser"
    laser.distances = [0.0] + [1.5] * 359
    laser.write()
    scan = convert.laser_to_ros(msgs, laser, "", 0.05, 20.0)
    t = laser.timestamp()
    assert (scan.header.stamp.sec, scan.header.stamp.nanosec) == (t.sec, t.usec * 1000)
    assert scan.header.frame_id == "base_laser" and len(scan.ranges) == 360
    assert math.isinf(scan.ranges[0]) and scan.ranges[1] == pytest.approx(1.5)
    laser.clockwise_angle = True
    assert convert.laser_to_ros(msgs, laser, "x", 0.0, 1.0).angle_increment < 0
    tw = msgs.Twist()
    tw.linear.x, tw.angular.z = 0.4, -0.2
    m = convert.twist_to_message(MotorInterface, tw)
    assert m.type_name() == "TransRotMessage"
    assert (m.vx, m.omega) == pytest.approx((0.4, -0.2))


def test_laser_scan_filler_reuses_one_message_and_maps_no_return_to_inf() -> None:
    pytest.importorskip("sensor_msgs.msg", reason="the ros2 extra is not installed")
    from fawkes.plugins.ros2.thread import _import_messages

    msgs = _import_messages()
    bb = LocalBlackBoard()
    laser: Any = bb.open_for_writing(Laser360Interface, "L")
    reader: Any = bb.open_for_reading(Laser360Interface, "L")
    fill = convert.LaserScanFiller(msgs, "", 0.05, 20.0)
    first = None
    for k, special in enumerate((0.0, -2.0, math.nan, 0.25)):
        values = [special if i % (k + 2) == 0 else 0.5 + i for i in range(360)]
        laser.distances = values
        laser.clockwise_angle = k % 2 == 1
        laser.frame = f"laser{k}"
        laser.write()
        reader.read()
        scan = fill(reader)
        first = scan if first is None else first
        assert scan is first  # one message, filled again
        expected = [v if v > 0.0 else math.inf for v in values]
        assert list(scan.ranges) == pytest.approx(expected)
        assert (scan.angle_increment < 0) is (k % 2 == 1)
        assert scan.header.frame_id == f"laser{k}" and scan.range_max == 20.0
        t = reader.timestamp()
        assert (scan.header.stamp.sec, scan.header.stamp.nanosec) == (t.sec, t.usec * 1000)
        fresh = convert.laser_to_ros(msgs, reader, "", 0.05, 20.0)  # a message of its own
        assert fresh is not scan and list(fresh.ranges) == list(scan.ranges)


class _Sink:
    """Stands in for a publisher: keeps what is published."""

    def __init__(self) -> None:
        self.sent: list[Any] = []

    def publish(self, msg: Any) -> None:
        self.sent.append(msg)


def test_rate_limits_publishing_and_every_write_goes_out_without_one() -> None:
    from fawkes.plugins.ros2 import Ros2Thread, TopicStats

    thread = Ros2Thread(parse_settings(Configuration()))
    thread._closing = False  # as after init(): no node needed for the limiter
    bb = LocalBlackBoard()
    w: Any = bb.open_for_writing(_TestInterface, "R")
    r: Any = bb.open_for_reading(_TestInterface, "R")
    limited, every = _Sink(), _Sink()
    st1 = TopicStats("/a", "std_msgs/msg/String", "out", "")
    st2 = TopicStats("/b", "std_msgs/msg/String", "out", "")
    fn_limited = thread._publisher_fn(limited, st1, lambda i: i.test_int, rate=0.5)
    fn_every = thread._publisher_fn(every, st2, lambda i: i.test_int, rate=0.0)
    for k in range(1, 21):
        w.test_int = k
        w.write()
        fn_limited(r)
        fn_every(r)
    assert every.sent == list(range(1, 21))
    assert limited.sent == [1]  # at most one per 2 s
    assert (st1.count, st2.count) == (1, 20)
    thread._closing = True  # unloading: nothing goes out any more
    fn_every(r)
    assert len(every.sent) == 20
