"""fawkes-py vs rclpy (P15) and the ros2 bridge (P16), SPEC §23, inside a private network namespace.

Everything that starts a DDS participant runs in ``unshare -n -m`` (only loopback up, a
private ``/dev/shm``), so no multicast leaves the machine and no Fast DDS file is left
behind. One worker process (``python -m bench.ros2 --worker``) runs in that namespace and
measures every row; it spawns a server process (``--server``: a fawkes-py Application with
its Zenoh hub and the ``ros2`` plugin, plus a plain rclpy publisher node) and two idle-loop
processes. Times are ``time.perf_counter`` (CLOCK_MONOTONIC, one clock for every process):
the sender puts its time into the data (a string field / ``frame_id``), the receiver takes
the time on entry to its callback. value = fawkes-py, baseline = rclpy (EventsExecutor), so
ratio < 1 means fawkes-py is ahead.

- ``P15`` in one process: ``write()`` -> data listener vs ``publish()`` -> subscription
  callback (the executor spinning in its own thread).
- ``P15r64`` / ``P15r360``: across two processes, remote update over Zenoh (P7's path:
  ``TestInterface``, ~64 B; ``Laser360Interface``, 360 floats) vs rclpy one-way
  (``std_msgs/String`` of the same size; ``sensor_msgs/LaserScan`` of 360 ranges).
- ``P15tp``: throughput, one writer -> one remote reader vs one publisher -> one subscriber
  (updates/s; ratio = rclpy / fawkes-py).
- ``P15cpu``: CPU (% of one core) of an idle 100 Hz main loop vs a 100 Hz rclpy timer.
- ``P16``: the bridge: ``Laser360Interface`` write in the server -> ``/bench_scan`` in the
  worker's rclpy subscriber, vs rclpy -> rclpy one-way of the same LaserScan, same run.
- ``P16loop``: the demo (sim, localization, navigator; threaded, 30 Hz) with the bridge on:
  iterations per second with / without it (a ratio; >= 0.95).
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script (worker, server, idle)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.harness import Benchmark, Context, Measurement, Target, percentile

__all__ = ["BENCHMARKS"]

REPO = Path(__file__).resolve().parents[1]
DOMAIN = 77
INSTANCE = "benchros"
_perf = time.perf_counter
SMALL = 48  # payload of the small rclpy message (the TestInterface block is about 64 B)


# ====================================================================== ROS helpers


def _rclpy_node(name: str) -> tuple[Any, Any, Any, threading.Event, threading.Thread]:
    """A context, node and EventsExecutor spinning (spin_once) in a daemon thread."""
    import rclpy
    from rclpy.experimental.events_executor import EventsExecutor

    ctx = rclpy.Context()
    rclpy.init(args=["--ros-args", "--disable-external-lib-logs"], context=ctx, domain_id=DOMAIN)
    node = rclpy.create_node(name, context=ctx)
    ex = EventsExecutor(context=ctx)
    ex.add_node(node)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            ex.spin_once(timeout_sec=0.05)

    t = threading.Thread(target=spin, daemon=True)
    t.start()
    return ctx, node, ex, stop, t


def _rclpy_close(ctx: Any, node: Any, ex: Any, stop: threading.Event, t: threading.Thread) -> None:
    import rclpy

    stop.set()
    t.join(5)
    ex.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=ctx)


def _scan_msg(stamp: float) -> Any:
    from sensor_msgs.msg import LaserScan

    m = LaserScan()
    m.header.frame_id = repr(stamp)
    m.ranges = [1.0] * 360
    return m


# ====================================================================== server process


def server(port: int) -> None:
    """Fawkes app (Zenoh hub + ros2 bridge) and an rclpy publisher; commands on stdin."""
    from std_msgs.msg import String

    from fawkes.app import Application
    from fawkes.config import Configuration
    from fawkes.interfaces import Laser360Interface, TestInterface

    cfg = Configuration()
    cfg.set_value("/fawkes/instance_name", INSTANCE)
    cfg.set_value("/fawkes/network/enable", True)
    cfg.set_value("/fawkes/network/listen", [f"tcp/127.0.0.1:{port}"])
    cfg.set_value("/fawkes/logging/targets", ["cache"])
    cfg.set_value("/fawkes/ros2/domain_id", DOMAIN)
    cfg.set_value("/fawkes/ros2/default_mapping", False)
    cfg.set_value("/fawkes/ros2/topics/bench/kind", "laser_scan")
    cfg.set_value("/fawkes/ros2/topics/bench/interface", "Laser360Interface::Bridge")
    cfg.set_value("/fawkes/ros2/topics/bench/topic", "/bench_scan")
    app = Application(cfg)
    app.plugin_manager.load("ros2")
    app.start()
    bb = app.blackboard
    small: Any = bb.open_for_writing(TestInterface, "Bench", owner="bench")
    scan: Any = bb.open_for_writing(Laser360Interface, "Bench", owner="bench")
    bridge: Any = bb.open_for_writing(Laser360Interface, "Bridge", owner="bench")
    scan.distances = [1.0] * 360
    bridge.distances = [1.0] * 360
    ros = _rclpy_node("bench_pub")
    node = ros[1]
    from rclpy.qos import QoSProfile

    qos = QoSProfile(depth=100)
    pub_small = node.create_publisher(String, "/bench_small", qos)
    from sensor_msgs.msg import LaserScan

    pub_scan = node.create_publisher(LaserScan, "/bench_scan_raw", qos)
    pad = "x" * SMALL
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        words = line.split()
        if not words or words[0] == "quit":
            break
        cmd, n = words[0], int(words[1])
        gap = 0.001
        if cmd == "fk_tp":
            small.test_string = "tp"  # no time in it: the receiver counts arrivals
        t0 = _perf()
        for i in range(n):
            if cmd == "fk_small":
                small.test_string = repr(_perf())
                small.write()
            elif cmd == "fk_scan":
                scan.frame = repr(_perf())
                scan.write()
            elif cmd == "bridge":
                bridge.frame = repr(_perf())
                bridge.write()
            elif cmd == "ros_small":
                s = repr(_perf())
                pub_small.publish(String(data=s + pad[len(s) :]))
            elif cmd == "ros_scan":
                pub_scan.publish(_scan_msg(_perf()))
            elif cmd == "fk_tp":
                small.test_int = i
                small.write()
                continue
            elif cmd == "ros_tp":
                pub_small.publish(String(data=pad))
                continue
            time.sleep(gap)
        print(json.dumps({"done": cmd, "seconds": _perf() - t0}), flush=True)
    _rclpy_close(*ros)
    app.stop()


# ====================================================================== idle loops


def idle(kind: str, seconds: float) -> None:
    """An idle 100 Hz loop (fawkes main loop / rclpy timer); prints its CPU % of one core."""
    if kind == "fawkes":
        from fawkes.app import Application
        from fawkes.config import Configuration

        cfg = Configuration()
        cfg.set_value("/fawkes/mainapp/desired_loop_time", 10_000)
        cfg.set_value("/fawkes/logging/targets", ["cache"])
        app = Application(cfg)
        app.start()
        time.sleep(min(1.0, seconds))  # settle
        c0, w0 = time.process_time(), _perf()
        time.sleep(seconds)
        c1, w1 = time.process_time(), _perf()
        app.stop()
    else:
        ros = _rclpy_node("bench_idle")
        ticks = [0]
        ros[1].create_timer(0.01, lambda: ticks.__setitem__(0, ticks[0] + 1))
        time.sleep(min(1.0, seconds))
        c0, w0 = time.process_time(), _perf()
        time.sleep(seconds)
        c1, w1 = time.process_time(), _perf()
        _rclpy_close(*ros)
    print(json.dumps({"cpu": (c1 - c0) / (w1 - w0) * 100.0}), flush=True)


# ====================================================================== worker


def _in_process(n: int) -> tuple[list[float], list[float]]:
    from std_msgs.msg import String

    from fawkes.blackboard import BlackBoardInterfaceListener, LocalBlackBoard
    from fawkes.interfaces import TestInterface

    bb = LocalBlackBoard()
    w: Any = bb.open_for_writing(TestInterface, "W")
    r: Any = bb.open_for_reading(TestInterface, "W")
    fk: list[float] = []

    class L(BlackBoardInterfaceListener):
        def bb_interface_data_refreshed(self, iface: Any) -> None:
            fk.append(_perf())

    li = L("bench")
    li.bbil_add_data_interface(r)
    bb.register_listener(li)
    out_fk = []
    for i in range(n):
        t0 = _perf()
        w.test_int = i
        w.write()
        out_fk.append((fk[-1] - t0) * 1e6)
    bb.unregister_listener(li)
    ros = _rclpy_node("bench_inproc")
    node = ros[1]
    got = threading.Event()
    arrival = [0.0]

    def cb(msg: Any) -> None:
        arrival[0] = _perf()
        got.set()

    node.create_subscription(String, "/bench_inproc", cb, 10)
    pub = node.create_publisher(String, "/bench_inproc", 10)
    deadline = time.monotonic() + 10
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    out_ros = []
    msg = String(data="x" * SMALL)
    for _ in range(n):
        got.clear()
        t0 = _perf()
        pub.publish(msg)
        if got.wait(1.0):
            out_ros.append((arrival[0] - t0) * 1e6)
    _rclpy_close(*ros)
    return out_fk, out_ros


class _Worker:
    """This side of the two-process rows: remote blackboard + rclpy subscriber node."""

    def __init__(self) -> None:
        import socket

        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import LaserScan
        from std_msgs.msg import String

        from fawkes.net import RemoteBlackBoard

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        env = dict(os.environ, PYTHONPATH=f"{REPO / 'src'}:{REPO}")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "bench.ros2", "--server", str(port)],
            cwd=REPO, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env,
        )  # fmt: skip
        self._answer()
        self.bb = RemoteBlackBoard(f"tcp/127.0.0.1:{port}", INSTANCE, timeout=10.0)
        self.samples: dict[str, list[float]] = {}
        self.arrivals: list[float] = []
        self.ros = _rclpy_node("bench_sub")
        node = self.ros[1]
        qos = QoSProfile(depth=100)

        def stamp_cb(kind: str, get: Any) -> Any:
            def cb(msg: Any) -> None:
                t1 = _perf()
                try:
                    self.samples.setdefault(kind, []).append((t1 - float(get(msg))) * 1e6)
                except ValueError:
                    self.arrivals.append(t1)  # throughput payloads carry no time

            return cb

        self._subs = [
            node.create_subscription(String, "/bench_small", stamp_cb(
                "ros_small", lambda m: m.data[: m.data.index("x")] if "x" in m.data else "x"),
                qos),
            node.create_subscription(LaserScan, "/bench_scan_raw", stamp_cb(
                "ros_scan", lambda m: m.header.frame_id), qos),
            node.create_subscription(LaserScan, "/bench_scan", stamp_cb(
                "bridge", lambda m: m.header.frame_id), qos),
        ]  # fmt: skip

    def _answer(self) -> dict[str, Any]:
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("the ros2 benchmark server process ended")
        answer: dict[str, Any] = json.loads(line)
        return answer

    def command(self, cmd: str, n: int) -> dict[str, Any]:
        assert self.proc.stdin is not None
        self.proc.stdin.write(f"{cmd} {n}\n")
        self.proc.stdin.flush()
        return self._answer()

    def remote(self, type_name: str, field: str, kind: str) -> Any:
        from fawkes.blackboard import BlackBoardInterfaceListener

        r: Any = self.bb.open_for_reading(type_name, "Bench", owner=f"bench-{kind}")
        samples = self.samples.setdefault(kind, [])
        arrivals = self.arrivals

        class L(BlackBoardInterfaceListener):
            def bb_interface_data_refreshed(self, iface: Any) -> None:
                t1 = _perf()
                iface.read()
                try:
                    samples.append((t1 - float(getattr(iface, field))) * 1e6)
                except ValueError:
                    arrivals.append(t1)

        li = L(f"bench-{kind}")
        li.bbil_add_data_interface(r)
        self.bb.register_listener(li)
        return li, r

    def close(self) -> None:
        _rclpy_close(*self.ros)
        self.bb.close()
        if self.proc.poll() is None and self.proc.stdin is not None:
            try:
                self.proc.stdin.write("quit\n")
                self.proc.stdin.close()
                self.proc.wait(15)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait(5)


def _rate(worker: _Worker, cmd: str, n: int) -> float:
    worker.arrivals.clear()
    worker.command(cmd, n)
    last, deadline = -1, time.monotonic() + 10
    while len(worker.arrivals) != last and time.monotonic() < deadline:
        last = len(worker.arrivals)
        time.sleep(0.2)
    got = list(worker.arrivals)
    if len(got) < 2:
        raise RuntimeError(f"{cmd}: only {len(got)} of {n} updates arrived")
    return (len(got) - 1) / (got[-1] - got[0])


def _demo_rate(with_bridge: bool, seconds: float) -> float:
    from fawkes.app import Application
    from fawkes.aspect import BlockedTimingAspect, WakeupHook
    from fawkes.config import Configuration, default_config_dir
    from fawkes.core import Thread
    from fawkes.plugin import Plugin

    count = [0]

    class Counter(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.POST_LOOP

        def loop(self) -> None:
            count[0] += 1

    class CounterPlugin(Plugin):
        def threads(self) -> list[Thread]:
            return [Counter()]

    cfg = Configuration(default_config_dir())
    cfg.set_value("/fawkes/logging/targets", ["cache"])
    cfg.set_value("/fawkes/network/enable", False)
    cfg.set_value("/fawkes/ros2/domain_id", DOMAIN)
    app = Application(cfg)
    app.plugin_manager.register("counter", CounterPlugin)
    app.plugin_manager.load(
        "sim,localization,navigator,agent,counter" + (",ros2" if with_bridge else "")
    )
    app.start()
    time.sleep(min(1.0, seconds))  # settle
    c0, t0 = count[0], _perf()
    time.sleep(seconds)
    c1, t1 = count[0], _perf()
    app.stop()
    return (c1 - c0) / (t1 - t0)


#: Longest wait for the first sample of a path before it is measured anyway.
WARMUP_TIMEOUT = 20.0


def worker(quick: bool) -> None:
    """Every row, inside the namespace; prints one JSON object of the raw figures."""
    n = 100 if quick else 3000
    res: dict[str, Any] = {}
    fk, ros = _in_process(n)
    res["P15"] = {"fawkes": fk, "rclpy": ros}
    w = _Worker()
    try:
        small = w.remote("TestInterface", "test_string", "fk_small")
        scan = w.remote("Laser360Interface", "frame", "fk_scan")
        time.sleep(0.5 if quick else 1.0)  # discovery and subscriptions
        m = 30 if quick else n
        for cmd in ("fk_small", "ros_small", "fk_scan", "ros_scan", "bridge"):
            # warm-up until the path delivers (on a loaded machine DDS matching of the
            # bridge's publisher can take seconds), bounded
            deadline = time.monotonic() + WARMUP_TIMEOUT
            for _ in range(100):
                w.command(cmd, 10 if quick else 50)
                time.sleep(0.1)
                if w.samples.get(cmd) or time.monotonic() > deadline:
                    break
                time.sleep(0.4)
            w.samples.setdefault(cmd, []).clear()
            w.command(cmd, m)
            time.sleep(0.3)
        res["lat"] = {k: v for k, v in w.samples.items()}
        tp_n = 2000 if quick else 30000
        fk_rates, ros_rates = [], []
        for _ in range(1 if quick else 3):
            fk_rates.append(_rate(w, "fk_tp", tp_n))
            ros_rates.append(_rate(w, "ros_tp", tp_n))
        res["tp"] = {"fawkes": fk_rates, "rclpy": ros_rates, "n": tp_n}
        for li, r in (small, scan):
            w.bb.unregister_listener(li)
            w.bb.close(r)
    finally:
        w.close()
    secs = 0.5 if quick else 5.0
    env = dict(os.environ, PYTHONPATH=f"{REPO / 'src'}:{REPO}")
    cpu = {}
    for kind in ("fawkes", "rclpy"):
        out = subprocess.run(
            [sys.executable, "-m", "bench.ros2", "--idle", kind, str(secs)],
            cwd=REPO, env=env, capture_output=True, text=True, timeout=120, check=True,
        )  # fmt: skip
        cpu[kind] = json.loads(out.stdout.strip().splitlines()[-1])["cpu"]
    res["cpu"] = cpu
    res["loop"] = {"without": _demo_rate(False, secs), "with": _demo_rate(True, secs)}
    print(json.dumps(res), flush=True)


# ====================================================================== this side


def _namespace_cmd(quick: bool) -> list[str]:
    inner = (
        "mount -t tmpfs -o size=256m tmpfs /dev/shm && ip link set lo up && "
        f"exec {sys.executable} -m bench.ros2 --worker" + (" --quick" if quick else "")
    )
    prefix = ["unshare", "-n", "-m"] if os.geteuid() == 0 else ["unshare", "-r", "-n", "-m"]
    return [*prefix, "sh", "-c", inner]


def _figures(ctx: Context) -> dict[str, Any]:
    def factory() -> Iterator[dict[str, Any]]:
        if shutil.which("unshare") is None:
            raise RuntimeError("P15/P16 need unshare (util-linux) for a private network namespace")
        env = dict(os.environ, PYTHONPATH=f"{REPO / 'src'}:{REPO}")
        env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
        out = subprocess.run(
            _namespace_cmd(ctx.quick), cwd=REPO, env=env, capture_output=True, text=True,
            timeout=900,
        )  # fmt: skip
        lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
        if out.returncode != 0 or not lines:
            raise RuntimeError(f"the ros2 benchmark worker failed: {out.stderr[-2000:]}")
        yield json.loads(lines[-1])

    return ctx.fixture("ros2-figures", factory)


def _lat(fk: list[float], ros: list[float], what: str) -> Measurement:
    return Measurement(
        value=statistics.median(fk),
        baseline=statistics.median(ros),
        baseline_name=f"rclpy EventsExecutor, {what}",
        p99=percentile(fk, 99),
        extra={"n": len(fk), "rclpy_n": len(ros), "rclpy_p99": round(percentile(ros, 99), 1)},
    )


def _p15(ctx: Context) -> Measurement:
    f = _figures(ctx)["P15"]
    return _lat(f["fawkes"], f["rclpy"], "publish -> callback, one process")


def _p15r64(ctx: Context) -> Measurement:
    lat = _figures(ctx)["lat"]
    return _lat(lat["fk_small"], lat["ros_small"], f"one-way, String of {SMALL} B")


def _p15r360(ctx: Context) -> Measurement:
    lat = _figures(ctx)["lat"]
    return _lat(lat["fk_scan"], lat["ros_scan"], "one-way, LaserScan of 360 ranges")


def _p15tp(ctx: Context) -> Measurement:
    tp = _figures(ctx)["tp"]
    fk, ros = statistics.median(tp["fawkes"]), statistics.median(tp["rclpy"])
    return Measurement(
        value=fk, baseline=ros, baseline_name="rclpy publisher -> subscriber, String",
        ratio=ros / fk, extra={"sent": tp["n"]},
    )  # fmt: skip


def _p15cpu(ctx: Context) -> Measurement:
    cpu = _figures(ctx)["cpu"]
    return Measurement(
        value=cpu["fawkes"], baseline=cpu["rclpy"], baseline_name="rclpy 100 Hz timer"
    )


def _p16(ctx: Context) -> Measurement:
    lat = _figures(ctx)["lat"]
    return _lat(lat["bridge"], lat["ros_scan"], "rclpy -> rclpy one-way, same LaserScan")


def _p16loop(ctx: Context) -> Measurement:
    loop = _figures(ctx)["loop"]
    ratio = loop["with"] / loop["without"]
    return Measurement(
        value=ratio, extra={"with_hz": round(loop["with"], 2), "without_hz": round(
            loop["without"], 2)},
    )  # fmt: skip


_AHEAD = Target(max_ratio=1.0, reference="fawkes-py ahead: ratio < 1")

BENCHMARKS = [
    Benchmark("P15", "in one process: write -> listener vs rclpy publish -> callback", "us",
              _AHEAD, _p15),
    Benchmark("P15r64", "two processes: remote update (Zenoh) vs rclpy one-way, ~64 B", "us",
              _AHEAD, _p15r64),
    Benchmark("P15r360", "two processes: remote update vs rclpy one-way, 360-float scan", "us",
              _AHEAD, _p15r360),
    Benchmark("P15tp", "throughput: writer -> remote reader vs publisher -> subscriber",
              "updates/s", _AHEAD, _p15tp),
    Benchmark("P15cpu", "CPU of an idle 100 Hz main loop vs rclpy 100 Hz timer", "%",
              _AHEAD, _p15cpu),
    Benchmark("P16", "ros2 bridge: write -> rclpy subscriber in another process", "us",
              Target(max_ratio=1.5), _p16),
    Benchmark("P16loop", "demo loop rate with the ros2 bridge / without", "x",
              Target(min_value=0.95), _p16loop),
]  # fmt: skip


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "--server":
        server(int(sys.argv[2]))
    elif len(sys.argv) >= 4 and sys.argv[1] == "--idle":
        idle(sys.argv[2], float(sys.argv[3]))
    elif len(sys.argv) >= 2 and sys.argv[1] == "--worker":
        worker("--quick" in sys.argv)
    else:
        print(__doc__)
