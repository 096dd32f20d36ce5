"""``Ros2Thread``: one rclpy node that bridges blackboard interfaces and ROS 2 topics.

Life cycle: ``init()`` imports rclpy (the only place in fawkes-py that does), creates a
private rclpy context (domain id, discovery range) with one node, the publishers and
subscriptions of the configured mappings, and starts the executor in a daemon thread of its
own. ``finalize()`` takes all of it down again, so unloading and reloading the plugin leaves
no DDS participant and no thread behind.

Data paths:

- **out** (interface -> topic): a data listener on a reader of the interface converts and
  publishes in the writer's thread, right after its ``write()`` (at most ``rate`` per second
  when a rate is configured); ``/clock`` is published at POST_LOOP while a time source (the
  sim) drives the clock; ``/map`` once at start (transient-local, so late subscribers get it).
- **in** (topic -> interface messages): subscription callbacks run in the executor thread and
  enqueue the converted message on a reader of the interface.
"""

from __future__ import annotations

import collections
import os
import threading
import time
from fnmatch import fnmatchcase
from typing import Any

from fawkes._service import Service
from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    WakeupHook,
    WebviewAspect,
    WebviewNavEntry,
)
from fawkes.blackboard.interface_listener import BlackBoardInterfaceListener
from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
from fawkes.core.thread import Thread
from fawkes.errors import ConfigError, FawkesError, PluginLoadError
from fawkes.plugins.ros2 import convert
from fawkes.plugins.ros2.settings import Mapping, Ros2Settings, topic_for_interface

__all__ = ["Ros2Thread", "TopicStats"]

#: How long the executor waits for work before it looks at its stop flag (seconds).
SPIN_TIMEOUT = 0.05
#: Arrivals kept per topic to compute its rate.
RATE_WINDOW = 50


class TopicStats:
    """Counters of one bridged topic (thread-safe enough: appends and increments only).

    Attributes:
        topic: The fully resolved topic name.
        ros_type: Its ROS 2 message type.
        direction: ``out`` (published) or ``in`` (subscribed).
        interface: The fawkes interface ``Type::id`` (or ``""``).
        count: Messages published / received so far.
        dropped: Received messages that could not be delivered (no writer, bad content).
        last_error: Why the last one was dropped.
    """

    def __init__(self, topic: str, ros_type: str, direction: str, interface: str) -> None:
        self.topic = topic
        self.ros_type = ros_type
        self.direction = direction
        self.interface = interface
        self.count = 0
        self.dropped = 0
        self.last_error = ""
        self._times: collections.deque[float] = collections.deque(maxlen=RATE_WINDOW)

    def tick(self) -> None:
        """Count one message now."""
        self.count += 1
        self._times.append(time.monotonic())

    def rate(self) -> float:
        """Messages per second over the last few (0 when none came for 2 s)."""
        times = list(self._times)
        if len(times) < 2 or time.monotonic() - times[-1] > 2.0:
            return 0.0
        span = times[-1] - times[0]
        return (len(times) - 1) / span if span > 0 else 0.0

    def as_dict(self) -> dict[str, object]:
        """JSON-ready counters (``rate_hz`` rounded to 0.1)."""
        return {
            "topic": self.topic,
            "type": self.ros_type,
            "direction": self.direction,
            "interface": self.interface,
            "count": self.count,
            "rate_hz": round(self.rate(), 1),
            "dropped": self.dropped,
            "last_error": self.last_error,
        }


class _DataListener(BlackBoardInterfaceListener):
    """Calls ``fn(iface)`` after every write of one interface."""

    def __init__(self, name: str, iface: Any, fn: Any) -> None:
        super().__init__(name)
        self._fn = fn
        self.bbil_add_data_interface(iface)

    def bb_interface_data_refreshed(self, iface: object) -> None:
        self._fn(iface)


class _CreatedObserver(BlackBoardInterfaceObserver):
    """Sets a flag when an interface matching the JSON bridge's patterns appears."""

    def __init__(self, patterns: tuple[tuple[str, str], ...], flag: threading.Event) -> None:
        super().__init__()
        self._flag = flag
        for t, i in patterns:
            self.bbio_add_observed_create(t, i)

    def bb_interface_created(self, type_name: str, ident: str) -> None:
        self._flag.set()


class Ros2Thread(
    Thread,
    BlockedTimingAspect,
    BlackBoardAspect,
    ConfigurableAspect,
    ClockAspect,
    LoggingAspect,
    WebviewAspect,
):
    """The ``ros2`` plugin's thread (POST_LOOP: ``/clock`` and new JSON-bridged interfaces).

    Args:
        settings: The parsed ``/fawkes/ros2`` configuration.

    Attributes:
        settings: What the thread was configured with.
        node: The rclpy node (after ``init()``).
    """

    wakeup_hook = WakeupHook.POST_LOOP

    def __init__(self, settings: Ros2Settings) -> None:
        super().__init__("Ros2Thread")
        self.settings = settings
        self.node: Any = None
        self._rclpy: Any = None
        self._context: object = None
        self._executor: Any = None
        self._spin_thread: Service | None = None
        self._stop = threading.Event()
        self._life = threading.Lock()
        self._closing = True
        self._msgs: convert.RosMsgs | None = None
        self._stats: dict[str, TopicStats] = {}
        self._readers: list[Any] = []
        self._listeners: list[BlackBoardInterfaceListener] = []
        self._observer: _CreatedObserver | None = None
        self._generic_flag = threading.Event()
        self._generic_done: set[str] = set()
        self._clock_pub: Any = None
        self._clock_stats: TopicStats | None = None
        self._warned: set[str] = set()
        self._discovery = ""
        self._domain = 0
        self._executor_kind = ""
        # Per instance: the routes are bound to this thread (the aspect allows that).
        self.webview_routes = self._routes()
        self.webview_nav = [WebviewNavEntry("ROS 2", "/ros2/")]

    # ------------------------------------------------------------------ life cycle

    def init(self) -> None:
        """Create the context, node, endpoints and executor thread.

        Raises:
            PluginLoadError: If rclpy (the ``ros2`` extra) is not installed.
            ConfigError: If a mapping cannot be set up (its key is named).
        """
        try:
            import rclpy
            from rclpy.executors import SingleThreadedExecutor
        except ImportError as e:
            raise PluginLoadError(
                f"the ros2 plugin needs rclpy, which is not installed ({e.name}): "
                "pip install 'fawkes-py[ros2]'",
                plugin="ros2",
            ) from None
        try:
            self._msgs = _import_messages()
        except ImportError as e:
            raise PluginLoadError(
                f"the ros2 plugin needs the ROS 2 message packages, {e.name} is missing: "
                "pip install 'fawkes-py[ros2]'",
                plugin="ros2",
            ) from None
        s = self.settings
        rng = s.discovery_range or os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") or "LOCALHOST"
        if rng != "SYSTEM_DEFAULT":
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = rng
        self._discovery = rng
        self._domain = s.domain_id if s.domain_id is not None else _env_domain()
        self._rclpy = rclpy
        ctx = rclpy.Context()
        rclpy.init(
            args=["--ros-args", "--disable-external-lib-logs", "--disable-rosout-logs"],
            context=ctx,
            domain_id=self._domain,
        )
        self._context = ctx
        try:
            self.node = rclpy.create_node(s.node_name, namespace=s.namespace or None, context=ctx)
            for m in s.mappings:
                self._setup(m)
            self._setup_generic()
            executor: Any = None
            if s.executor == "events":
                try:
                    from rclpy.experimental.events_executor import EventsExecutor

                    executor = EventsExecutor(context=ctx)
                except ImportError:
                    executor = None
            if executor is None:
                executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(self.node)
            self._executor = executor
            kind = type(executor).__name__
            self._executor_kind = "events" if kind == "EventsExecutor" else "single_threaded"
            self._stop.clear()
            self._closing = False
            self._spin_thread = Service("ros2-executor", self._spin)
            self._spin_thread.start()
        except BaseException:
            self._teardown()
            raise
        self.logger.log_debug(
            self.name,
            "ROS 2 node %s (domain %d, discovery %s): %d topics",
            self.node_fqn(),
            self._domain,
            rng,
            len(self._stats),
        )

    def loop(self) -> None:
        """Publish ``/clock`` (when a time source drives the clock); bridge new interfaces."""
        pub = self._clock_pub
        if pub is not None and self.clock.time_source() is not None and self._msgs is not None:
            with self._life:
                if not self._closing:
                    pub.publish(
                        self._msgs.Clock(clock=convert.stamp_of(self._msgs, self.clock.now()))
                    )
                    if self._clock_stats is not None:
                        self._clock_stats.tick()
        if self._generic_flag.is_set():
            self._generic_flag.clear()
            self._scan_generic()

    def finalize(self) -> None:
        """Stop the executor thread, destroy the node and shut the context down."""
        self._teardown()

    def _teardown(self) -> None:
        with self._life:
            self._closing = True
        bb = self.blackboard
        for li in self._listeners:
            bb.unregister_listener(li)
        self._listeners.clear()
        if self._observer is not None:
            bb.unregister_observer(self._observer)
            self._observer = None
        self._stop.set()
        if self._executor is not None and hasattr(self._executor, "wake"):
            self._executor.wake()
        if self._spin_thread is not None:
            self._spin_thread.join()
            self._spin_thread = None
        if self._executor is not None:
            self._executor.shutdown()
            self._executor = None
        if self.node is not None:
            self.node.destroy_node()
            self.node = None
        if self._context is not None:
            self._rclpy.shutdown(context=self._context)
            self._context = None
        for r in self._readers:
            bb.close(r)
        self._readers.clear()
        self._clock_pub = None

    def _spin(self) -> None:
        executor = self._executor
        while not self._stop.is_set():
            try:
                executor.spin_once(timeout_sec=SPIN_TIMEOUT)
            except Exception as e:  # noqa: BLE001 - the context went down, or a callback bug: logged
                if self._stop.is_set():
                    break
                self.logger.log_error(self.name, "ROS 2 executor: %s", e)
                time.sleep(SPIN_TIMEOUT)

    # ------------------------------------------------------------------ status

    def node_fqn(self) -> str:
        """The node's fully qualified name (``/namespace/name``)."""
        ns = self.settings.namespace.rstrip("/")
        return f"{ns}/{self.settings.node_name}"

    def plugin_status(self) -> dict[str, object]:
        """The bridge's node and topics with counts and rates (for ``fawkes plugin list``)."""
        return {
            "node": self.node_fqn(),
            "domain_id": self._domain,
            "discovery_range": self._discovery,
            "executor": self._executor_kind,
            "topics": [st.as_dict() for st in self._stats.values()],
        }

    def _routes(self) -> list[object]:
        try:
            from starlette.responses import HTMLResponse, JSONResponse
            from starlette.routing import Route
        except ImportError:  # no web extra: no page
            return []

        async def topics(request: object) -> object:
            return JSONResponse(self.plugin_status())

        async def page(request: object) -> object:
            return HTMLResponse(_PAGE)

        return [Route("/api/ros2/topics", topics), Route("/ros2/", page)]

    # ------------------------------------------------------------------ set-up

    def _stat(self, topic: str, ros_type: str, direction: str, interface: str) -> TopicStats:
        st = TopicStats(topic, ros_type, direction, interface)
        self._stats[f"{direction} {topic}"] = st
        return st

    def _qos(self, m: Mapping) -> object:
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=m.depth,
            reliability=ReliabilityPolicy.RELIABLE
            if m.reliability == "reliable"
            else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL
            if m.durability == "transient_local"
            else DurabilityPolicy.VOLATILE,
        )

    def _reader(self, spec: str) -> Any:
        t, _, i = spec.partition("::")
        r = self.blackboard.open_for_reading(t, i)
        self._readers.append(r)
        return r

    def _msg_class(self, m: Mapping) -> object:
        msgs = self._msgs
        assert msgs is not None
        return getattr(msgs, m.ros_type.rsplit("/", 1)[1])

    def _setup(self, m: Mapping) -> None:
        node = self.node
        qos = self._qos(m)
        cls = self._msg_class(m)
        if m.direction == "in":
            self._setup_in(m, cls, qos)
            return
        pub = node.create_publisher(cls, m.topic, qos)
        st = self._stat(pub.topic_name, m.ros_type, "out", m.interface)
        if m.kind == "clock":
            self._clock_pub, self._clock_stats = pub, st
            return
        if m.kind == "map":
            self._publish_map(m, pub, st)
            return
        reader = self._reader(m.interface)
        make = self._converter(m)
        publish = self._publisher_fn(pub, st, make, m.rate)
        if reader.has_writer():  # loaded after the writer: its current state goes out at once
            publish(reader, force=True)
        self._listen(m.name, reader, publish)

    def _converter(self, m: Mapping) -> object:
        msgs = self._msgs
        assert msgs is not None
        if m.kind == "laser_scan":
            return convert.LaserScanFiller(msgs, m.frame, m.range_min, m.range_max)
        if m.kind == "odometry":
            motor = self._reader("MotorInterface::Motor")
            lock = threading.Lock()

            def odom(i: object) -> object:
                with lock:
                    motor.read()
                    return convert.odometry_to_ros(
                        msgs, i, m.frame, m.child_frame, motor if motor.has_writer() else None
                    )

            return odom
        if m.kind == "pose":
            return lambda i: convert.pose_to_ros(msgs, i, m.frame)
        if m.kind == "path":
            return lambda i: convert.path_to_ros(msgs, i, m.frame)
        return lambda i: msgs.String(data=convert.interface_to_json(i))  # json

    def _publisher_fn(self, pub: Any, st: TopicStats, make: Any, rate: float) -> Any:
        period = 1.0 / rate if rate > 0 else 0.0
        last = [-1e18]
        life = self._life

        def publish(iface: Any, force: bool = False) -> None:
            if period:
                now = time.monotonic()
                if now - last[0] < period:
                    return
                last[0] = now
            iface.read()
            with life:  # also guards a converter's reused message (LaserScanFiller)
                if self._closing and not force:
                    return
                pub.publish(make(iface))
            st.tick()

        return publish

    def _listen(self, name: str, reader: object, fn: object) -> None:
        li = _DataListener(f"ros2-{name}", reader, fn)
        self.blackboard.register_listener(li)
        self._listeners.append(li)

    def _setup_in(self, m: Mapping, cls: object, qos: object) -> None:
        reader = self._reader(m.interface)
        iface_cls = type(reader)
        if m.kind == "cmd_vel":
            build = lambda msg: convert.twist_to_message(iface_cls, msg)  # noqa: E731
        elif m.kind == "goal":
            build = lambda msg: convert.goal_to_message(iface_cls, msg, m.frame or "map")  # noqa: E731
        else:  # json_in
            build = lambda msg: convert.json_to_message(iface_cls, msg.data)  # noqa: E731
        st = self._stat(m.topic, m.ros_type, "in", m.interface)
        sub = self.node.create_subscription(cls, m.topic, self._deliver_fn(reader, build, st), qos)
        del self._stats[f"in {m.topic}"]
        st.topic = sub.topic_name
        self._stats[f"in {st.topic}"] = st

    def _deliver_fn(self, reader: Any, build: Any, st: TopicStats) -> Any:
        def deliver(msg: object) -> None:
            st.tick()
            try:
                reader.msgq_enqueue(build(msg))
            except (FawkesError, ValueError, TypeError, OverflowError) as e:
                st.dropped += 1
                st.last_error = str(e)
                if st.topic not in self._warned:
                    self._warned.add(st.topic)
                    self.logger.log_warn(
                        self.name,
                        "%s: message not delivered to %s: %s",
                        st.topic,
                        reader.uid(),
                        e,
                    )

        return deliver

    def _publish_map(self, m: Mapping, pub: Any, st: TopicStats) -> None:
        if not self.settings.map_source:
            return
        try:
            import numpy as np

            from fawkes.plugins._demo.map import map_from_config
        except ImportError as e:
            raise ConfigError(
                f"/fawkes/ros2/topics/{m.name}: the map needs numpy (the sim extra): {e}",
                path=f"/fawkes/ros2/topics/{m.name}",
            ) from None
        msgs = self._msgs
        assert msgs is not None
        world = map_from_config(self.config)
        grid = world.distance_grid(m.resolution)
        occ = np.where(grid.data <= m.resolution * 0.5, 100, 0).astype(np.int8)
        now = convert.stamp_of(msgs, self.clock.now())
        msg = msgs.OccupancyGrid(header=msgs.Header(stamp=now, frame_id=m.frame or world.frame))
        info = msg.info
        info.map_load_time = now
        info.resolution = float(grid.resolution)
        info.width, info.height = grid.width, grid.height
        info.origin.position.x = float(grid.origin_x)
        info.origin.position.y = float(grid.origin_y)
        info.origin.orientation.w = 1.0
        msg.data = occ.ravel().tolist()
        pub.publish(msg)
        st.tick()

    # ------------------------------------------------------------------ JSON bridge

    def _setup_generic(self) -> None:
        patterns = self.settings.generic_patterns
        if not patterns:
            return
        self._observer = _CreatedObserver(patterns, self._generic_flag)
        self.blackboard.register_observer(self._observer)
        self._scan_generic()

    def _scan_generic(self) -> None:
        s = self.settings
        for info in self.blackboard.list():
            uid = f"{info.type}::{info.id}"
            if uid in self._generic_done:
                continue
            if not any(
                fnmatchcase(info.type, t) and fnmatchcase(info.id, i) for t, i in s.generic_patterns
            ):
                continue
            self._generic_done.add(uid)
            m = Mapping(
                f"json-{uid}",
                "json",
                topic_for_interface(s.generic_prefix, info.type, info.id),
                uid,
                rate=s.generic_rate,
            )
            self._setup(m)
            back = Mapping(f"json-in-{uid}", "json_in", m.topic + "/messages", uid)
            self._setup(back)


def _env_domain() -> int:
    """``ROS_DOMAIN_ID`` of the environment if it is a valid domain id, else 0."""
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    return int(text) if text.isdigit() and int(text) <= 232 else 0


def _import_messages() -> convert.RosMsgs:
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist
    from nav_msgs.msg import OccupancyGrid, Odometry, Path
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import LaserScan
    from std_msgs.msg import Header, String

    return convert.RosMsgs(
        Time=Time,
        Header=Header,
        String=String,
        LaserScan=LaserScan,
        Odometry=Odometry,
        PoseWithCovarianceStamped=PoseWithCovarianceStamped,
        PoseStamped=PoseStamped,
        Path=Path,
        Twist=Twist,
        OccupancyGrid=OccupancyGrid,
        Clock=Clock,
    )


_PAGE = """<!doctype html>
<html><head><meta charset="utf-8"><title>ROS 2 bridge</title>
<style>body{font-family:sans-serif;margin:1em}table{border-collapse:collapse}
td,th{padding:2px 10px;border-bottom:1px solid #ccc;text-align:left}
td.n{text-align:right}</style></head>
<body><h2>ROS 2 bridge <span id="node"></span></h2>
<table><thead><tr><th>direction</th><th>topic</th><th>type</th><th>interface</th>
<th>rate (Hz)</th><th>count</th><th>dropped</th></tr></thead><tbody id="rows"></tbody></table>
<script>
async function refresh() {
  try {
    const r = await fetch("/api/ros2/topics");
    const s = await r.json();
    document.getElementById("node").textContent =
      s.node + " (domain " + s.domain_id + ", discovery " + s.discovery_range + ")";
    const body = document.getElementById("rows");
    body.replaceChildren();
    for (const t of s.topics) {
      const tr = document.createElement("tr");
      for (const [v, cls] of [[t.direction], [t.topic], [t.type], [t.interface],
                              [t.rate_hz, "n"], [t.count, "n"], [t.dropped, "n"]]) {
        const td = document.createElement("td");
        td.textContent = String(v);
        if (cls) td.className = cls;
        tr.appendChild(td);
      }
      body.appendChild(tr);
    }
  } catch (e) { /* the plugin was unloaded: keep the last table */ }
}
refresh();
setInterval(refresh, 1000);
</script></body></html>
"""
