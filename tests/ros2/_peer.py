"""A plain rclpy node in its own process, driven by JSON lines on stdin (the tests' ROS 2 side).

Commands (one JSON object per line; every command is answered by one JSON line)::

    {"cmd": "sub", "topic": "/scan", "type": "LaserScan", "durability": "volatile"}
    {"cmd": "wait", "topic": "/scan", "count": 3, "timeout": 10}   -> {"count": n, "last": {...}}
    {"cmd": "pub", "topic": "/cmd_vel", "type": "Twist", "data": {...}, "times": 1}
    {"cmd": "graph"}                                   -> {"nodes": [...], "topics": [...]}
    {"cmd": "quit"}

Received messages are kept as plain dicts (the fields the tests look at). Runs only inside the
private network namespace the test made (see ``tests/ros2/_netns.py``).
"""

from __future__ import annotations

import json
import sys
import threading
import time
from typing import Any

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def _types() -> dict[str, Any]:
    from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist
    from nav_msgs.msg import OccupancyGrid, Odometry, Path
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import String

    return {
        c.__name__: c
        for c in (
            PoseStamped, PoseWithCovarianceStamped, Twist, OccupancyGrid, Odometry, Path,
            Clock, LaserScan, String,
        )
    }  # fmt: skip


def _stamp(h: Any) -> list[int]:
    return [int(h.stamp.sec), int(h.stamp.nanosec)]


def _pose(p: Any) -> dict[str, Any]:
    return {
        "position": [p.position.x, p.position.y, p.position.z],
        "orientation": [p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w],
    }


def plain(msg: Any) -> dict[str, Any]:
    """The fields of a received message the tests check."""
    name = type(msg).__name__
    if name == "LaserScan":
        return {
            "stamp": _stamp(msg.header), "frame": msg.header.frame_id,
            "ranges": [float(r) for r in msg.ranges], "angle_increment": msg.angle_increment,
            "range_max": msg.range_max,
        }  # fmt: skip
    if name == "Odometry":
        return {
            "stamp": _stamp(msg.header), "frame": msg.header.frame_id,
            "child_frame": msg.child_frame_id, "pose": _pose(msg.pose.pose),
            "vx": msg.twist.twist.linear.x, "omega": msg.twist.twist.angular.z,
        }  # fmt: skip
    if name == "PoseWithCovarianceStamped":
        return {
            "stamp": _stamp(msg.header), "frame": msg.header.frame_id,
            "pose": _pose(msg.pose.pose), "covariance": [float(c) for c in msg.pose.covariance],
        }  # fmt: skip
    if name == "Path":
        return {
            "stamp": _stamp(msg.header), "frame": msg.header.frame_id,
            "points": [[p.pose.position.x, p.pose.position.y] for p in msg.poses],
        }  # fmt: skip
    if name == "OccupancyGrid":
        data = list(msg.data)
        return {
            "frame": msg.header.frame_id, "width": msg.info.width, "height": msg.info.height,
            "resolution": msg.info.resolution, "occupied": sum(1 for v in data if v == 100),
            "free": sum(1 for v in data if v == 0), "cells": len(data),
        }  # fmt: skip
    if name == "Clock":
        return {"stamp": [int(msg.clock.sec), int(msg.clock.nanosec)]}
    if name == "String":
        return {"data": msg.data}
    return {}


def build(cls: Any, data: dict[str, Any]) -> Any:
    """A message of ``cls`` from nested plain data (attributes set recursively)."""
    msg = cls()

    def fill(obj: Any, values: dict[str, Any]) -> None:
        for key, value in values.items():
            if isinstance(value, dict):
                fill(getattr(obj, key), value)
            else:
                setattr(obj, key, value)

    fill(msg, data)
    return msg


def main() -> None:
    ctx = rclpy.Context()
    rclpy.init(
        args=["--ros-args", "--disable-external-lib-logs"],
        context=ctx,
        domain_id=int(sys.argv[1]) if len(sys.argv) > 1 else 0,
    )
    node = rclpy.create_node("test_peer", context=ctx)
    types = _types()
    received: dict[str, list[dict[str, Any]]] = {}
    cond = threading.Condition()
    pubs: dict[str, Any] = {}
    subs: list[Any] = []
    stop = threading.Event()
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()

    def answer(obj: dict[str, Any]) -> None:
        sys.stdout.write(json.dumps(obj) + "\n")
        sys.stdout.flush()

    answer({"ready": True})
    for line in sys.stdin:
        if not line.strip():
            continue
        req = json.loads(line)
        cmd = req["cmd"]
        if cmd == "quit":
            break
        topic = req.get("topic", "")
        qos = QoSProfile(
            depth=int(req.get("depth", 10)),
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL
            if req.get("durability") == "transient_local"
            else DurabilityPolicy.VOLATILE,
        )
        if cmd == "sub":
            received.setdefault(topic, [])

            def on_msg(msg: Any, topic: str = topic) -> None:
                with cond:
                    received[topic].append(plain(msg))
                    del received[topic][:-5]
                    counts[topic] = counts.get(topic, 0) + 1
                    cond.notify_all()

            subs.append(node.create_subscription(types[req["type"]], topic, on_msg, qos))
            answer({"ok": True})
        elif cmd == "wait":
            deadline = time.monotonic() + float(req.get("timeout", 10))
            want = int(req.get("count", 1))
            with cond:
                while counts.get(topic, 0) < want and time.monotonic() < deadline:
                    cond.wait(max(0.0, deadline - time.monotonic()))
                msgs = received.get(topic, [])
                answer(
                    {
                        "count": counts.get(topic, 0),
                        "last": msgs[-1] if msgs else None,
                        "recent": msgs,
                    }
                )
        elif cmd == "pub":
            pub = pubs.get(topic)
            if pub is None:
                pub = pubs[topic] = node.create_publisher(types[req["type"]], topic, qos)
                deadline = time.monotonic() + 10
                while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
                    time.sleep(0.01)
            for _ in range(int(req.get("times", 1))):
                pub.publish(build(types[req["type"]], req.get("data", {})))
            answer({"ok": True, "matched": pub.get_subscription_count()})
        elif cmd == "graph":
            answer({
                "nodes": [f"{ns.rstrip('/')}/{n}" for n, ns in
                          node.get_node_names_and_namespaces()],
                "topics": [t for t, _ in node.get_topic_names_and_types()],
            })  # fmt: skip
        else:
            answer({"error": f"unknown command {cmd!r}"})
    stop.set()
    spinner.join(5)
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=ctx)


counts: dict[str, int] = {}

if __name__ == "__main__":
    main()
