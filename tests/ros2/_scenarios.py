"""The fawkes side of the ROS 2 tests: run inside a private network namespace (``_netns``).

``python tests/ros2/_scenarios.py NAME`` runs one scenario: a fawkes-py Application with the
``ros2`` plugin in this process and a plain rclpy node (``_peer.py``) in a child process. It
prints one JSON line with what both sides saw; the pytest test asserts on it.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
DOMAIN = 42


class Peer:
    """The rclpy peer process (commands as JSON lines)."""

    def __init__(self, domain: int = DOMAIN) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, str(HERE / "_peer.py"), str(domain)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        )  # fmt: skip
        first = self._read()
        assert first.get("ready"), first

    def _read(self) -> dict[str, Any]:
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the rclpy peer ended (rc {self.proc.wait(5)})")
        answer: dict[str, Any] = json.loads(line)
        return answer

    def call(self, **req: Any) -> dict[str, Any]:
        assert self.proc.stdin is not None
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                assert self.proc.stdin is not None
                self.proc.stdin.write(json.dumps({"cmd": "quit"}) + "\n")
                self.proc.stdin.close()
                self.proc.wait(10)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait(5)
        if self.proc.stdout is not None:
            self.proc.stdout.close()


def make_app(plugins: str, **values: Any) -> Any:
    from fawkes import Application
    from fawkes.config import Configuration

    cfg = Configuration()
    cfg.set_string("/fawkes/mainapp/executor", "inline")
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 0)
    cfg.set_uint("/fawkes/mainapp/max_thread_time", 10_000_000)
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    cfg.set_float("/demo/sim/step", 0.05)
    cfg.set_string("/demo/map", "office")
    cfg.set_uint("/fawkes/ros2/domain_id", DOMAIN)
    for path, value in values.items():
        cfg.set_value(path, value)
    app = Application(cfg)
    app.plugin_manager.load(plugins)
    return app


class Stepper:
    """Steps an inline Application in a thread (about 200 Hz) until stopped."""

    def __init__(self, app: Any, watch: Any = None) -> None:
        self.app = app
        self.watch = watch
        self.steps = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set() and self.steps < 20_000:
            self.app.step()
            self.steps += 1
            if self.watch is not None:
                self.watch()
            time.sleep(0.005)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(10)


def _yaw(q: Any) -> float:
    x, y, z, w = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def demo() -> dict[str, Any]:
    """sim, localization, navigator and ros2: topics out, /cmd_vel and /goal_pose in."""
    from fawkes.errors import FawkesError

    app = make_app("sim,localization,navigator,ros2")
    bb = app.blackboard
    laser = bb.open_for_reading("Laser360Interface", "Laser")
    odom = bb.open_for_reading("Position3DInterface", "Odometry")
    pose = bb.open_for_reading("Position3DInterface", "Pose")
    motor = bb.open_for_reading("MotorInterface", "Motor")
    nav = bb.open_for_reading("NavigatorInterface", "Navigator")
    out: dict[str, Any] = {}
    peer = Peer()
    try:
        for topic, typ, dur in (
            ("/scan", "LaserScan", "volatile"), ("/odom", "Odometry", "volatile"),
            ("/amcl_pose", "PoseWithCovarianceStamped", "volatile"),
            ("/map", "OccupancyGrid", "transient_local"), ("/clock", "Clock", "volatile"),
            ("/plan", "Path", "volatile"),
        ):  # fmt: skip
            peer.call(cmd="sub", topic=topic, type=typ, durability=dur)
        stepper = Stepper(app)
        for topic in ("/scan", "/odom", "/amcl_pose", "/clock"):
            out[f"count{topic}"] = peer.call(cmd="wait", topic=topic, count=5, timeout=20)["count"]
        out["map"] = peer.call(cmd="wait", topic="/map", count=1, timeout=10)["last"]
        stepper.stop()
        time.sleep(0.3)  # the last publications arrive
        out["scan"] = peer.call(cmd="wait", topic="/scan", count=1)["last"]
        out["odom"] = peer.call(cmd="wait", topic="/odom", count=1)["last"]
        out["amcl_pose"] = peer.call(cmd="wait", topic="/amcl_pose", count=1)["last"]
        out["clock"] = peer.call(cmd="wait", topic="/clock", count=1)["last"]
        laser.read()
        odom.read()
        pose.read()
        out["bb_scan"] = {
            "stamp": [laser.timestamp().sec, laser.timestamp().usec * 1000],
            "distances": [d if d > 0 else math.inf for d in laser.distances],
        }
        out["bb_odom"] = {
            "stamp": [odom.timestamp().sec, odom.timestamp().usec * 1000],
            "translation": list(odom.translation), "rotation": list(odom.rotation),
        }  # fmt: skip
        out["bb_pose"] = {
            "stamp": [pose.timestamp().sec, pose.timestamp().usec * 1000],
            "translation": list(pose.translation), "covariance": list(pose.covariance),
        }  # fmt: skip
        now = app.clock.now()
        out["sim_now"] = now.sec + now.usec / 1e6

        # /cmd_vel turns the robot on the spot
        odom.read()
        seen: dict[str, float] = {"des_omega": 0.0, "yaw": _yaw(odom.rotation), "turned": 0.0}

        def watch_motor() -> None:
            motor.read()
            seen["des_omega"] = max(seen["des_omega"], float(motor.des_omega))
            # The turn summed step by step (each step's change wrapped to (-pi, pi]), so a
            # turn past +-pi is not read as a turn the other way.
            odom.read()
            yaw = _yaw(odom.rotation)
            d = yaw - seen["yaw"]
            seen["turned"] += math.atan2(math.sin(d), math.cos(d))
            seen["yaw"] = yaw

        stepper = Stepper(app, watch_motor)
        twist = {"linear": {"x": 0.0}, "angular": {"z": 0.8}}
        for _ in range(40):
            peer.call(cmd="pub", topic="/cmd_vel", type="Twist", data=twist)
            time.sleep(0.02)
        stepper.stop()
        out["cmd_vel"] = {"des_omega": seen["des_omega"], "turned": seen["turned"]}

        # /goal_pose makes it drive there
        for _ in range(60):  # let it stop turning (command timeout 1 s of sim time)
            app.step()
        goal = {
            "header": {"frame_id": "map"},
            "pose": {"position": {"x": 5.0, "y": 7.25}, "orientation": {"w": 1.0}},
        }
        peer.call(cmd="pub", topic="/goal_pose", type="PoseStamped", data=goal)
        done = False
        plan_seen = False
        for i in range(1200):
            app.step()
            nav.read()
            if i % 20 == 0 and not plan_seen:
                plan_seen = peer.call(cmd="wait", topic="/plan", count=1, timeout=0)["count"] > 0
            if nav.final and nav.msgid != 0:
                done = True
                break
            time.sleep(0.002)
        pose.read()
        out["goal"] = {
            "final": done, "error_code": int(nav.error_code), "dest": [nav.dest_x, nav.dest_y],
            "pose": list(pose.translation)[:2], "iterations": i + 1,
        }  # fmt: skip
        plan = peer.call(cmd="wait", topic="/plan", count=1, timeout=5)
        out["plan"] = {"count": plan["count"], "recent": plan["recent"]}
    except FawkesError as e:
        out["error"] = str(e)
    finally:
        peer.close()
        app.stop()
    return out


def _web_view(thread: Any) -> dict[str, Any]:
    """What the thread's web view routes answer (its JSON status and its page)."""
    import asyncio

    routes = {r.path: r for r in thread.webview_routes}
    api = asyncio.run(routes["/api/ros2/topics"].endpoint(None))
    page = asyncio.run(routes["/ros2/"].endpoint(None))
    return {
        "api": json.loads(api.body),
        "page_fetches_api": b"/api/ros2/topics" in page.body,
        "nav": [(n.title, n.url) for n in thread.webview_nav],
    }


def json_bridge() -> dict[str, Any]:
    """Generic JSON bridge: TestInterface fields out, a SetTestIntMessage back in."""
    from fawkes.interfaces import TestInterface

    app = make_app(
        "ros2",
        **{
            "/fawkes/ros2/default_mapping": False,
            "/fawkes/ros2/generic/interfaces": ["TestInterface::*"],
        },
    )
    bb = app.blackboard
    writer: Any = bb.open_for_writing(TestInterface, "Bridge 1", owner="test-writer")
    out: dict[str, Any] = {}
    peer = Peer()
    try:
        topic = "/fawkes/TestInterface/Bridge_1"
        app.step()  # POST_LOOP bridges the new interface
        thread: Any = app.plugin_manager.threads_of("ros2")[0]
        out["initial"] = [t["count"] for t in thread.plugin_status()["topics"]]
        peer.call(cmd="sub", topic=topic, type="String")
        peer.call(cmd="wait", topic=topic, count=1, timeout=0.5)  # discovery
        deadline = time.monotonic() + 15
        first = 0
        for i in range(1, 1000):  # until the subscription matched and a few arrived
            writer.test_int = i
            writer.test_string = f"hello {i}"
            writer.write()
            time.sleep(0.02)
            if not first and peer.call(cmd="wait", topic=topic, count=1, timeout=0)["count"]:
                first = i
            if (first and i > first + 3) or time.monotonic() > deadline:
                break
        time.sleep(0.2)
        got = peer.call(cmd="wait", topic=topic, count=1, timeout=10)
        out["received"] = json.loads(got["last"]["data"]) if got["last"] else None
        out["written"] = {"test_int": writer.test_int, "test_string": writer.test_string}
        t = writer.timestamp()
        out["stamp"] = t.sec + t.usec / 1e6
        msg = json.dumps({"message": "SetTestInt", "fields": {"test_int": 4711}})
        peer.call(cmd="pub", topic=topic + "/messages", type="String", data={"data": msg})
        bad = json.dumps({"message": "NoSuchMessage"})
        peer.call(cmd="pub", topic=topic + "/messages", type="String", data={"data": bad})
        deadline = time.monotonic() + 10
        popped: list[Any] = []
        while time.monotonic() < deadline and len(popped) < 1:
            m = writer.msgq_pop()
            if m is not None:
                popped.append({"type": m.type_name(), "test_int": m.test_int})
            time.sleep(0.01)
        time.sleep(0.3)
        out["messages"] = popped + [{"type": m.type_name()} for m in iter(writer.msgq_pop, None)]
        out["status"] = thread.plugin_status()
        out["web"] = _web_view(thread)
        out["graph"] = peer.call(cmd="graph")
    finally:
        peer.close()
        app.stop()
    return out


def reload() -> dict[str, Any]:
    """Load, unload and reload the plugin: no participant, no thread left; the node is back."""
    app = make_app("ros2", **{"/fawkes/ros2/namespace": "/robot1"})
    out: dict[str, Any] = {"cycles": []}
    base_threads = None
    peer = Peer()
    try:
        for cycle in range(3):
            if cycle:
                app.plugin_manager.load("ros2")
            app.step()
            graph: dict[str, Any] = {}
            deadline = time.monotonic() + 15
            while time.monotonic() < deadline:
                graph = peer.call(cmd="graph")
                if "/robot1/fawkes" in graph["nodes"]:
                    break
                time.sleep(0.1)
            loaded_threads = threading.active_count()
            app.plugin_manager.unload("ros2")
            deadline = time.monotonic() + 15
            gone: dict[str, Any] = {}
            while time.monotonic() < deadline:
                gone = peer.call(cmd="graph")
                if "/robot1/fawkes" not in gone["nodes"]:
                    break
                time.sleep(0.1)
            if base_threads is None:
                base_threads = threading.active_count()
            out["cycles"].append({
                "seen": "/robot1/fawkes" in graph["nodes"],
                "gone": "/robot1/fawkes" not in gone["nodes"],
                "threads_loaded": loaded_threads,
                "threads_after": threading.active_count(),
                "thread_names": sorted(t.name for t in threading.enumerate()),
                "fds": len(os.listdir("/proc/self/fd")),
                "shm": sorted(os.listdir("/dev/shm")),
            })  # fmt: skip
    finally:
        peer.close()
        app.stop()
    return out


SCENARIOS = {"demo": demo, "json_bridge": json_bridge, "reload": reload}

if __name__ == "__main__":
    result = SCENARIOS[sys.argv[1]]()
    print(json.dumps(result), flush=True)
