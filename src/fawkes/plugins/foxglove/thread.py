"""``FoxgloveThread``: a Foxglove WebSocket server (foxglove-sdk) fed from the blackboard.

Each loop it reads the chosen interfaces and logs every new state (new interface timestamp)
on its channel: typed channels with Foxglove's own schemas where a mapping exists
(:mod:`fawkes.plugins.foxglove.convert`), JSON with the interface's JSON schema otherwise;
plus ``/tf`` (``foxglove.FrameTransforms`` of the whole tree), ``/map`` (the demo map as a
``foxglove.SceneUpdate``) and ``/log`` (``foxglove.Log``). Conversion happens only for
channels a client subscribed to.

Clients may publish (capability ``clientPublish``, JSON): a pose on ``/foxglove/goal_topic``
(Foxglove's *publish pose* tool; ``foxglove.PoseInFrame`` or ``geometry_msgs/PoseStamped``
shape) becomes a ``CartesianGotoMessage`` to the navigator; a JSON object on a topic
``Type::id/MessageName`` becomes that message. They are enqueued in the loop, not in the
server's threads.
"""

from __future__ import annotations

import ipaddress
import json
import math
import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass
from fnmatch import fnmatchcase
from typing import TYPE_CHECKING, Any

from foxglove.websocket import ServerListener

from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    TransformAspect,
    TransformAspectMode,
    WakeupHook,
)
from fawkes.core.thread import Thread
from fawkes.errors import ConfigError, InterfaceVersionMismatchError
from fawkes.interface.interface import Interface
from fawkes.plugins._mcap import json_schema, time_to_ns
from fawkes.plugins.bblogger.thread import (
    CreationObserver,
    open_existing_reader,
    parse_patterns,
)
from fawkes.plugins.foxglove.convert import (
    converter_for,
    frame_transforms,
    log_message,
    map_scene,
)

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader
    from fawkes.logging.record import LogRecord
    from fawkes.plugins._demo.map import MapData

__all__ = ["PREFIX", "FoxgloveSettings", "FoxgloveThread", "parse_settings"]

PREFIX = "/foxglove"


@dataclass(frozen=True)
class FoxgloveSettings:
    """The configuration of the Foxglove server.

    Attributes:
        host: Bind address (loopback unless ``allow_remote``).
        port: TCP port (8765, Foxglove's default; 0 picks a free one).
        patterns: ``(type_glob, id_glob)`` pairs of the interfaces served.
        goal_topic: Client topic whose poses become navigator goals.
        navigator: ``Type::id`` of the navigator the goals go to.
        send_map: Serve the demo map (``/demo/map``) on ``/map``.
        hook: The hook the thread runs at.
    """

    host: str = "127.0.0.1"
    port: int = 8765
    patterns: tuple[tuple[str, str], ...] = (("*", "*"),)
    goal_topic: str = "/goal_pose"
    navigator: str = "NavigatorInterface::Navigator"
    send_map: bool = True
    hook: WakeupHook = WakeupHook.POST_LOOP


def parse_settings(config: ConfigReader) -> FoxgloveSettings:
    """Read ``/foxglove/...``.

    Raises:
        ConfigError: For a bad port or hook, or a non-loopback host without
            ``/foxglove/allow_remote`` (Foxglove's protocol has no authentication).
    """
    host = str(config.get_string(f"{PREFIX}/host", "127.0.0.1"))
    try:
        loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        raise ConfigError(
            f"{PREFIX}/host: {host!r} is not an IP address", path=f"{PREFIX}/host"
        ) from None
    if not loopback and not bool(config.get_bool(f"{PREFIX}/allow_remote", False)):
        raise ConfigError(
            f"{PREFIX}/host: {host} is not a loopback address; the Foxglove protocol has no "
            f"authentication, so set {PREFIX}/allow_remote to true to serve other machines",
            path=f"{PREFIX}/host",
        )
    port = int(config.get_int(f"{PREFIX}/port", 8765))
    if not 0 <= port <= 65535:
        raise ConfigError(f"{PREFIX}/port: {port} is not a TCP port", path=f"{PREFIX}/port")
    hook_name = str(config.get_string(f"{PREFIX}/hook", "POST_LOOP")).strip().upper()
    try:
        hook = WakeupHook[hook_name]
    except KeyError:
        raise ConfigError(
            f"{PREFIX}/hook: unknown hook {hook_name!r}", path=f"{PREFIX}/hook"
        ) from None
    navigator = str(config.get_string(f"{PREFIX}/navigator", "NavigatorInterface::Navigator"))
    if "::" not in navigator:
        raise ConfigError(
            f"{PREFIX}/navigator: {navigator!r} is not 'Type::id'", path=f"{PREFIX}/navigator"
        )
    return FoxgloveSettings(
        host=host,
        port=port,
        patterns=parse_patterns(
            list(config.get_strings(f"{PREFIX}/interfaces", ["*::*"])), f"{PREFIX}/interfaces"
        ),
        goal_topic=str(config.get_string(f"{PREFIX}/goal_topic", "/goal_pose")),
        navigator=navigator,
        send_map=bool(config.get_bool(f"{PREFIX}/send_map", True)),
        hook=hook,
    )


def yaw_of_pose(doc: dict[str, object]) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of a pose message in ``PoseInFrame`` or ``PoseStamped`` JSON shape.

    Raises:
        ValueError: If it has no ``pose.position``/``pose.orientation`` numbers.
    """
    pose = doc.get("pose")
    if isinstance(pose, dict) and isinstance(pose.get("pose"), dict):
        pose = pose["pose"]  # PoseWithCovariance shape
    if not isinstance(pose, dict):
        raise ValueError("no 'pose' object")
    p, q = pose.get("position"), pose.get("orientation")
    if not isinstance(p, dict) or not isinstance(q, dict):
        raise ValueError("'pose' needs 'position' and 'orientation' objects")
    try:
        x, y = float(p.get("x", 0.0)), float(p.get("y", 0.0))
        qx, qy = float(q.get("x", 0.0)), float(q.get("y", 0.0))
        qz, qw = float(q.get("z", 0.0)), float(q.get("w", 1.0))
    except (TypeError, ValueError):
        raise ValueError("pose coordinates must be numbers") from None
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return x, y, yaw


class _Listener(ServerListener):
    """The server's callbacks (they run in the SDK's threads: only queue and flag here)."""

    def __init__(self, owner: FoxgloveThread) -> None:
        self._owner = owner
        self.topics: dict[tuple[int, int], tuple[str, str]] = {}
        self.lock = threading.Lock()

    def on_subscribe(self, client: object, channel: object) -> None:
        self._owner._resend.set()

    def on_unsubscribe(self, client: object, channel: object) -> None:
        return None

    def on_client_advertise(self, client: Any, channel: Any) -> None:
        with self.lock:
            self.topics[(client.id, channel.id)] = (channel.topic, channel.encoding)

    def on_client_unadvertise(self, client: Any, client_channel_id: int) -> None:
        with self.lock:
            self.topics.pop((client.id, client_channel_id), None)

    def on_message_data(self, client: Any, client_channel_id: int, data: bytes) -> None:
        with self.lock:
            topic = self.topics.get((client.id, client_channel_id))
        if topic is not None:
            self._owner._incoming.put((topic[0], topic[1], bytes(data)))


@dataclass
class _Served:
    iface: Interface
    channel: Any
    convert: Callable[[Any], Any] | None
    last_ns: int = 0


class FoxgloveThread(
    Thread,
    BlockedTimingAspect,
    BlackBoardAspect,
    ConfigurableAspect,
    ClockAspect,
    LoggingAspect,
    TransformAspect,
):
    """Serves interfaces, the tf tree, the map and the log to Foxglove.

    Attributes:
        port: The port the server listens on (after ``init()``).
        messages_sent: Messages logged to channels so far.
        messages_received: Client messages turned into blackboard messages.
    """

    blackboard_owner = "foxglove"
    tf_mode = TransformAspectMode.ONLY_LISTENER

    def __init__(self, settings: FoxgloveSettings, name: str = "FoxgloveThread") -> None:
        super().__init__(name=name)
        self.settings = settings
        self.wakeup_hook = settings.hook
        self.port = 0
        self.messages_sent = 0
        self.messages_received = 0
        self._served: dict[str, _Served] = {}
        self._refused: set[str] = set()
        self._observer = CreationObserver(settings.patterns)
        self._incoming: queue.SimpleQueue[tuple[str, str, bytes]] = queue.SimpleQueue()
        self._resend = threading.Event()
        self._tf_dirty = threading.Event()
        self._targets: dict[str, Interface] = {}
        self._server: Any = None
        self._ctx: Any = None
        self._channels: list[Any] = []
        self._tf_channel: Any = None
        self._map_channel: Any = None
        self._log_channel: Any = None
        self._world: MapData | None = None
        self._log_sink: Any = None

    # ------------------------------------------------------------------ set-up

    def _typed_channel(self, topic: str, cls: Any, metadata: dict[str, str] | None = None) -> Any:
        import foxglove

        s = cls.get_schema()
        ch = foxglove.Channel(
            topic,
            schema=foxglove.Schema(name=s.name, encoding=s.encoding, data=s.data),
            message_encoding="protobuf",
            context=self._ctx,
            metadata=metadata,
        )
        self._channels.append(ch)
        return ch

    def init(self) -> None:
        """Start the server and open the fixed channels.

        Raises:
            OSError: If the port is taken.
        """
        import foxglove
        from foxglove.messages import FrameTransforms, Log, SceneUpdate

        self._ctx = foxglove.Context()
        listener = _Listener(self)
        self._server = foxglove.start_server(
            name=f"fawkes-py {self.name}",
            host=self.settings.host,
            port=self.settings.port,
            capabilities=[foxglove.Capability.ClientPublish, foxglove.Capability.Time],
            supported_encodings=["json"],
            server_listener=listener,
            context=self._ctx,
        )
        self.port = self._server.port
        self._tf_channel = self._typed_channel("/tf", FrameTransforms)
        self._log_channel = self._typed_channel("/log", Log)
        if self.settings.send_map and self.config.exists("/demo/map"):
            try:
                from fawkes.plugins._demo.map import map_from_config

                self._world = map_from_config(self.config)
                self._map_channel = self._typed_channel("/map", SceneUpdate)
            except Exception as e:  # noqa: BLE001 - a broken map file: logged, the rest is served
                self.logger.log_warn(self.name, f"no /map channel: {e}")
        self.tf_listener.add_listener(self._on_tf)
        self._log_sink = self.logger.logger
        self._log_sink.add_listener(self._on_log)
        self.blackboard.register_observer(self._observer)
        self.logger.log_info(self.name, f"Foxglove server on ws://{self.settings.host}:{self.port}")

    def _on_tf(self, _tf: object) -> None:
        self._tf_dirty.set()

    def _on_log(self, record: LogRecord) -> None:
        ch = self._log_channel
        if ch is not None and ch.has_sinks():
            try:
                ch.log(log_message(record).encode(), log_time=time_to_ns(record.time))
            except Exception:  # noqa: BLE001 - the log path must never raise into the logger
                return

    def _matches(self, type_name: str, ident: str) -> bool:
        return any(
            fnmatchcase(type_name, t) and fnmatchcase(ident, i) for t, i in self.settings.patterns
        )

    def _scan(self) -> None:
        import foxglove

        self._observer.dirty.clear()
        for info in self.blackboard.list():
            if info.uid in self._served or not self._matches(info.type, info.id):
                continue
            if info.uid in self._refused:
                continue
            try:
                iface = open_existing_reader(self.blackboard, info)
            except InterfaceVersionMismatchError as e:  # serve the others
                self._refused.add(info.uid)
                self.logger.log_warn(self.name, f"not serving {info.uid}: {e}")
                continue
            cls = type(iface)
            meta = {"type": cls.type_name(), "id": info.id, "hash": cls.hash_printable()}
            typed = converter_for(cls.type_name())
            if typed is not None:
                ch = self._typed_channel(info.uid, typed[0], meta)
                self._served[info.uid] = _Served(iface, ch, typed[1])
            else:
                ch = foxglove.Channel(
                    info.uid, schema=json_schema(cls), context=self._ctx, metadata=meta
                )
                self._channels.append(ch)
                self._served[info.uid] = _Served(iface, ch, None)

    # ------------------------------------------------------------------ loop

    def loop(self) -> None:
        """Serve new states, the tree, the map; turn client messages into messages."""
        if self._observer.dirty.is_set():
            self._scan()
        resend = self._resend.is_set()
        if resend:
            self._resend.clear()
        for served in self._served.values():
            iface = served.iface
            if not iface.is_valid() or not served.channel.has_sinks():
                continue
            iface.read()
            ns = time_to_ns(iface.timestamp())
            if ns == 0 or (ns == served.last_ns and not resend):
                continue
            served.last_ns = ns
            if served.convert is not None:
                served.channel.log(served.convert(iface).encode(), log_time=ns)
            else:
                served.channel.log(iface.to_dict(), log_time=ns)
            self.messages_sent += 1
        now = self.clock.now()
        if (self._tf_dirty.is_set() or resend) and self._tf_channel.has_sinks():
            self._tf_dirty.clear()
            tree = self.tf_listener.transforms()
            if tree:
                self._tf_channel.log(frame_transforms(tree).encode(), log_time=time_to_ns(now))
                self.messages_sent += 1
        world = self._world
        if (
            resend
            and world is not None
            and self._map_channel is not None
            and self._map_channel.has_sinks()
        ):
            scene = map_scene(world, now)
            self._map_channel.log(scene.encode(), log_time=time_to_ns(now))
            self.messages_sent += 1
        self._server.broadcast_time(time_to_ns(now))
        self._handle_incoming()

    def _target(self, uid: str) -> Interface:
        iface = self._targets.get(uid)
        if iface is None or not iface.is_valid():
            type_name, _, ident = uid.partition("::")
            iface = self.blackboard.open_for_reading(type_name, ident)
            self._targets[uid] = iface
        return iface

    def _handle_incoming(self) -> None:
        for _ in range(1000):  # bounded per loop
            try:
                topic, encoding, data = self._incoming.get_nowait()
            except queue.Empty:
                return
            try:
                self._deliver(topic, encoding, data)
                self.messages_received += 1
            except Exception as e:  # noqa: BLE001 - a client's bad message: logged, the loop goes on
                self.logger.log_warn(self.name, f"client message on {topic!r} dropped: {e}")

    def _deliver(self, topic: str, encoding: str, data: bytes) -> None:
        if encoding != "json":
            raise ValueError(f"encoding {encoding!r} is not supported (only json)")
        doc = json.loads(data)
        if not isinstance(doc, dict):
            raise ValueError("a JSON object is expected")
        if topic == self.settings.goal_topic:
            x, y, yaw = yaw_of_pose(doc)
            nav = self._target(self.settings.navigator)
            msg = type(nav).create_message("CartesianGotoMessage", x=x, y=y, orientation=yaw)
            nav.msgq_enqueue(msg)
            self.logger.log_info(self.name, f"goal from Foxglove: ({x:.2f}, {y:.2f}, {yaw:.2f})")
            return
        uid, sep, msg_name = topic.rpartition("/")
        if not sep or "::" not in uid or not msg_name:
            raise ValueError(
                f"topic is neither {self.settings.goal_topic!r} nor 'Type::id/MessageName'"
            )
        target = self._target(uid)
        target.msgq_enqueue(type(target).create_message(msg_name, **doc))

    # ------------------------------------------------------------------ teardown

    def finalize(self) -> None:
        """Stop the server, close channels and interfaces."""
        self.blackboard.unregister_observer(self._observer)
        if self._log_sink is not None:
            self._log_sink.remove_listener(self._on_log)
            self._log_sink = None
        self.tf_listener.remove_listener(self._on_tf)
        if self._server is not None:
            self._server.stop()
            self._server = None
        for ch in self._channels:
            ch.close()
        self._channels.clear()
        for iface in [s.iface for s in self._served.values()] + list(self._targets.values()):
            if iface.is_valid():
                self.blackboard.close(iface)
        self._served.clear()
        self._targets.clear()
