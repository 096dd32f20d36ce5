"""The demo's frames: map -> odom (localization), odom -> base_link (sim), base_link -> laser."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest

from fawkes import Application
from fawkes.config import Configuration, default_config_dir
from fawkes.interfaces import Laser360Interface, MotorInterface, Position3DInterface
from fawkes.tf import TransformListener, quaternion_to_yaw


@pytest.fixture
def demo() -> Iterator[Application]:
    cfg = Configuration(default_config_dir())  # the shipped defaults: the laser mount too
    cfg.set_string("/fawkes/mainapp/executor", "inline")
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 0)
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    cfg.set_float("/demo/localization/noise", 0.2)  # odometry drifts: map -> odom is not 0
    app = Application(cfg)
    app.plugin_manager.load("sim,static_transforms,localization")
    yield app
    app.stop()


def test_demo_publishes_map_odom_base_link_laser(demo: Application) -> None:
    bb = demo.blackboard
    motor = bb.open_for_reading(MotorInterface, "Motor")
    pose = bb.open_for_reading(Position3DInterface, "Pose")
    odo = bb.open_for_reading(Position3DInterface, "Odometry")
    laser = bb.open_for_reading(Laser360Interface, "Laser")
    with TransformListener(bb) as listener:
        tf = listener.transformer
        demo.step(2)
        motor.msgq_enqueue(MotorInterface.TransRotMessage(vx=0.5, vy=0.0, omega=0.4))
        for _ in range(60):
            demo.step()
            if _ % 10 == 0:
                motor.msgq_enqueue(MotorInterface.TransRotMessage(vx=0.5, vy=0.0, omega=0.4))
        ids = sorted(i.id for i in bb.list("TransformInterface", "/tf/*"))
        assert ids == ["/tf/base_link", "/tf/laser", "/tf/odom"]
        assert tf.parent("laser") == "base_link" and tf.parent("base_link") == "odom"
        assert tf.parent("odom") == "map"
        for iface in (pose, odo, laser):
            iface.read()
        assert laser.frame == "laser"
        # map -> base_link through the tree is the localization's pose
        got = tf.lookup("map", "base_link")
        assert got.stamp == pose.timestamp()
        px, py, _ = pose.translation
        # (1e-6: MotorInterface carries odometry as float32, the transforms as double)
        assert math.hypot(got.translation[0] - px, got.translation[1] - py) < 1e-6
        assert abs(quaternion_to_yaw(got.rotation) - quaternion_to_yaw(pose.rotation)) < 1e-6
        # odom -> base_link is odometry; the robot moved, and map -> odom corrects its drift
        ob = tf.lookup("odom", "base_link", odo.timestamp())
        assert ob.translation[:2] == pytest.approx(odo.translation[:2], abs=1e-9)
        assert math.hypot(*odo.translation[:2]) > 0.5
        assert tf.lookup("map", "odom").translation != (0.0, 0.0, 0.0)
        # the laser sits 0.3 m above base_link
        ml = tf.lookup("map", "laser")
        assert ml.translation == pytest.approx((px, py, 0.3), abs=1e-6)
