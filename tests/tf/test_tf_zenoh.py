"""A transform published in one instance and looked up in another over Zenoh (SPEC §15, §20)."""

from __future__ import annotations

import math

from tests.net._support import endpoint, served_app

from fawkes.clock import Time
from fawkes.net import RemoteBlackBoard
from fawkes.testing import wait_until
from fawkes.tf import Transform, TransformListener, TransformPublisher


def test_transform_crosses_instances_over_zenoh() -> None:
    app, port = served_app("tfserver")
    try:
        pub = TransformPublisher(app.blackboard, "odometry")
        pub.send_transform(Transform.from_2d(1.0, 0.0, math.pi / 2), Time(5), "map", "odom")
        with (
            RemoteBlackBoard(endpoint(port), "tfserver", timeout=3.0) as rbb,
            TransformListener(rbb, owner="remote-tf") as listener,
        ):
            tf = listener.transformer
            assert wait_until(lambda: tf.frame_exists("odom"), 5.0)
            # a frame published after the listener started: found through the observer
            pub.send_transform(Transform.from_2d(2.0, 0.0, 0.0), Time(5), "odom", "base_link")
            assert wait_until(lambda: tf.can_transform("map", "base_link", Time(5)), 5.0)
            p = tf.transform_point("map", (0.0, 0.0, 0.0), "base_link", Time(5))
            assert all(abs(a - b) < 1e-9 for a, b in zip(p, (1.0, 2.0, 0.0), strict=True))
            # an update reaches the remote tree with its timestamp
            pub.send_transform(Transform.from_2d(4.0, 0.0, 0.0), Time(7), "odom", "base_link")
            assert wait_until(lambda: tf.can_transform("odom", "base_link", Time(7)), 5.0)
            assert tf.lookup("odom", "base_link", Time(6)).translation == (3.0, 0.0, 0.0)
        pub.close()
    finally:
        app.stop()
