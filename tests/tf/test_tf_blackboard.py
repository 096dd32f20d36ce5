"""Transforms over the blackboard: publisher, listener, static config, TransformAspect."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest

from fawkes.aspect import BlockedTimingAspect, TransformAspect, TransformAspectMode, WakeupHook
from fawkes.aspect.tf import TransformAspectIniFin
from fawkes.blackboard import LocalBlackBoard
from fawkes.clock import Time
from fawkes.config import Configuration
from fawkes.core import Thread
from fawkes.errors import CannotInitializeThreadError, ConfigError, WriterActiveError
from fawkes.interfaces import TransformInterface
from fawkes.plugins.static_transforms import StaticTransformsPlugin
from fawkes.testing import Harness
from fawkes.tf import (
    StampedTransform,
    Transform,
    TransformListener,
    TransformPublisher,
    static_transforms_from_config,
    tf_interface_id,
)


@pytest.fixture
def bb() -> Iterator[LocalBlackBoard]:
    b = LocalBlackBoard()
    yield b
    b.close_all()


def test_publisher_writes_tf_interfaces_as_cpp_fawkes(bb: LocalBlackBoard) -> None:
    pub = TransformPublisher(bb, "odometry")
    stamp = Time(12, 500)
    pub.send_transform(StampedTransform("odom", "base_link", stamp, Transform.from_2d(1, 2, 0)))
    [info] = bb.list("TransformInterface", "*")
    assert info.id == "/tf/base_link" and info.writer == "odometry"
    r = bb.open_for_reading(TransformInterface, "/tf/base_link")
    assert (r.frame, r.child_frame, r.static_transform) == ("odom", "base_link", False)
    assert r.translation == (1.0, 2.0, 0.0) and r.rotation == (0.0, 0.0, 0.0, 1.0)
    assert r.timestamp() == stamp
    pub.close()
    assert not bb.list("TransformInterface", "*")[0].has_writer


def test_listener_follows_existing_and_new_interfaces(bb: LocalBlackBoard) -> None:
    early = TransformPublisher(bb, "loc")
    early.send(
        "map",
        "odom",
        (1.0, 0.0, 0.0),
        (0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)),
        Time(1),
    )
    with TransformListener(bb) as listener:
        tf = listener.transformer
        assert tf.frames() == ["map", "odom"]
        late = TransformPublisher(bb, "odo")
        late.send_transform(Transform.from_2d(2.0, 0.0, 0.0), Time(1), "odom", "base_link")
        assert listener.interfaces() == ["/tf/base_link", "/tf/odom"]
        got = tf.lookup("map", "base_link", Time(1))
        assert all(abs(a - b) < 1e-9 for a, b in zip(got.translation, (1.0, 2.0, 0.0), strict=True))
        late.send_transform(Transform.from_2d(4.0, 0.0, 0.0), Time(3), "odom", "base_link")
        assert tf.lookup("odom", "base_link", Time(2)).translation == (3.0, 0.0, 0.0)
        assert "by odo" in tf.frames_text()
        late.close()
    early.close()


def test_zero_stamp_takes_the_clock_time(bb: LocalBlackBoard) -> None:
    with TransformListener(bb) as listener:
        pub = TransformPublisher(bb, static=True)
        pub.send("base_link", "laser", (0.1, 0.0, 0.3))
        [t] = listener.transformer.transforms()
        assert t.static and not t.stamp.is_zero()
        pub.close()


def test_publisher_checks_frames(bb: LocalBlackBoard) -> None:
    pub = TransformPublisher(bb)
    with pytest.raises(ValueError, match="longer than 60"):
        pub.send("a", "x" * 61)
    with pytest.raises(ValueError, match="to itself"):
        pub.send("a", "a")
    with pytest.raises(ValueError, match="needs frame and child_frame"):
        pub.send_transform(Transform())
    with pytest.raises(ValueError, match="non-empty"):
        tf_interface_id("")
    other = TransformPublisher(bb, "first", frame="laser")
    with pytest.raises(WriterActiveError, match="first"):
        TransformPublisher(bb, "second", frame="laser")
    other.close()
    pub.close()


def static_cfg(**entries: dict[str, object]) -> Configuration:
    cfg = Configuration()
    for name, keys in entries.items():
        for k, v in keys.items():
            cfg.set_value(f"/fawkes/tf/static/{name}/{k}", v)
    return cfg


def test_static_transforms_from_config() -> None:
    cfg = static_cfg(
        laser={"frame": "base_link", "child_frame": "laser", "translation": [0.1, 0.0, 0.3]},
        cam={"frame": "base_link", "child_frame": "cam", "yaw": math.pi / 2},
        imu={"frame": "base_link", "child_frame": "imu", "rotation": [0.0, 0.0, 0.0, 2.0]},
    )
    got = {t.child_frame: t for t in static_transforms_from_config(cfg)}
    assert sorted(got) == ["cam", "imu", "laser"]
    assert got["laser"].translation == (0.1, 0.0, 0.3) and got["laser"].static
    assert abs(got["cam"].transform.yaw - math.pi / 2) < 1e-12
    assert got["imu"].rotation == (0.0, 0.0, 0.0, 1.0)


@pytest.mark.parametrize(
    ("keys", "match"),
    [
        ({"child_frame": "laser"}, r"static/x/frame: a frame name is required"),
        ({"frame": "a", "child_frame": "b", "translation": [1, 2]}, r"x/translation: .*3 numbers"),
        ({"frame": "a", "child_frame": "b", "rotation": [0, 0, 0, 0]}, "not a usable rotation"),
        ({"frame": "a", "child_frame": "b", "colour": "red"}, "unknown key 'colour'"),
        ({"frame": "a", "child_frame": "b", "yaw": 1.0, "rotation": [0, 0, 0, 1]}, "not both"),
    ],
)
def test_static_config_errors_name_the_entry(keys: dict[str, object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        static_transforms_from_config(static_cfg(x=keys))


class Odometry(Thread, BlockedTimingAspect, TransformAspect):
    wakeup_hook = WakeupHook.SENSOR_ACQUIRE
    tf_mode = TransformAspectMode.ONLY_PUBLISHER
    tf_frame_id = "base_link"

    def __init__(self) -> None:
        super().__init__("Odometry")
        self.x = 0.0

    def loop(self) -> None:
        self.x += 1.0
        self.tf_publisher.send("odom", "base_link", (self.x, 0.0, 0.0))


class Consumer(Thread, BlockedTimingAspect, TransformAspect):
    wakeup_hook = WakeupHook.THINK

    def __init__(self) -> None:
        super().__init__("Consumer")
        self.seen: list[tuple[float, float, float]] = []

    def loop(self) -> None:
        self.seen.append(self.tf_listener.transform_point("odom", (0.0, 0.0, 0.0), "laser"))


def test_transform_aspect_publisher_and_listener_with_static_config() -> None:
    cfg = {
        "/fawkes/tf/static/laser/frame": "base_link",
        "/fawkes/tf/static/laser/child_frame": "laser",
        "/fawkes/tf/static/laser/translation": [0.5, 0.0, 0.3],
    }
    with Harness(config=cfg, tick=0.1) as h:
        h.load(StaticTransformsPlugin, "static_transforms")
        odo, consumer = Odometry(), Consumer()
        h.add([odo, consumer])
        assert h.blackboard.list("TransformInterface", "/tf/base_link")[0].writer == "Odometry"
        h.step(3)
        assert consumer.seen == [(1.5, 0.0, 0.3), (2.5, 0.0, 0.3), (3.5, 0.0, 0.3)]
        inifin = h.app.aspect_manager.inifin(TransformAspect)
        assert isinstance(inifin, TransformAspectIniFin)
        assert consumer.tf_listener is inifin.transformer
        assert inifin.users() == 3  # the static publisher, Odometry, Consumer
        h.remove([odo, consumer])
        # writer and the shared listener's reader closed: the interface is gone
        assert h.blackboard.list("TransformInterface", "/tf/base_link") == []
        assert inifin.users() == 1


class BadMode(Thread, BlockedTimingAspect, TransformAspect):
    wakeup_hook = WakeupHook.THINK
    tf_mode = "both"  # type: ignore[assignment]


def test_bad_tf_mode_is_refused() -> None:
    with Harness() as h, pytest.raises(CannotInitializeThreadError, match="TransformAspectMode"):
        h.add(BadMode("bad"))
