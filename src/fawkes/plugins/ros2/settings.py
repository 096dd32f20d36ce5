"""The ``ros2`` plugin's configuration: node, discovery, and one :class:`Mapping` per topic.

Nothing here imports rclpy: settings are plain data, parsed and checked before the plugin
touches ROS 2, so a bad value fails the load with a :class:`~fawkes.errors.ConfigError`
naming the key. Keys (all under ``/fawkes/ros2``; see ``docs/ros2.md``)::

    node_name        string "fawkes"      the ROS 2 node's name
    namespace        string ""            its namespace ("" = the root)
    domain_id        uint   (unset)       the node's domain (0-232); unset: ROS_DOMAIN_ID, else 0
    discovery_range  string (unset)       LOCALHOST, SUBNET, OFF or SYSTEM_DEFAULT; unset: the
                                          environment's ROS_AUTOMATIC_DISCOVERY_RANGE, else
                                          LOCALHOST
    executor         string "events"      events (rclpy's EventsExecutor) or single_threaded
    default_mapping  bool   true          bridge the standard topics below
    topics/<name>/   per mapping: enabled, kind, topic, interface, frame, child_frame, rate,
                     reliability, durability, depth, range_min, range_max, resolution
    generic/interfaces  list []           "Type::id" globs bridged as JSON both ways
    generic/prefix      string "/fawkes"  topic prefix of the JSON bridge
    generic/rate        float 0           most JSON updates per second per interface (0 = all)
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from fawkes.errors import ConfigError

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = [
    "DEFAULT_MAPPINGS",
    "KINDS",
    "PREFIX",
    "Mapping",
    "Ros2Settings",
    "parse_settings",
    "topic_for_interface",
]

PREFIX = "/fawkes/ros2"

#: Mapping kinds: name -> (direction, ROS message type, fawkes interface type).
KINDS: dict[str, tuple[str, str, str]] = {
    "laser_scan": ("out", "sensor_msgs/msg/LaserScan", "Laser360Interface"),
    "odometry": ("out", "nav_msgs/msg/Odometry", "Position3DInterface"),
    "pose": ("out", "geometry_msgs/msg/PoseWithCovarianceStamped", "Position3DInterface"),
    "path": ("out", "nav_msgs/msg/Path", "NavPathInterface"),
    "map": ("out", "nav_msgs/msg/OccupancyGrid", ""),
    "clock": ("out", "rosgraph_msgs/msg/Clock", ""),
    "json": ("out", "std_msgs/msg/String", "*"),
    "cmd_vel": ("in", "geometry_msgs/msg/Twist", "MotorInterface"),
    "goal": ("in", "geometry_msgs/msg/PoseStamped", "NavigatorInterface"),
    "json_in": ("in", "std_msgs/msg/String", "*"),
}

_RELIABILITY = ("reliable", "best_effort")
_DURABILITY = ("volatile", "transient_local")
_RANGES = ("LOCALHOST", "SUBNET", "OFF", "SYSTEM_DEFAULT")
_EXECUTORS = ("events", "single_threaded")
_NODE_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_TOKEN = re.compile(r"[^A-Za-z0-9_]")


@dataclass(frozen=True)
class Mapping:
    """One bridged topic.

    Attributes:
        name: The mapping's name (its config key under ``topics/``).
        kind: One of :data:`KINDS`.
        topic: The ROS 2 topic name (relative names resolve in the node's namespace).
        interface: ``"Type::id"`` of the interface read (out) or sent messages to (in).
        frame: ``header.frame_id``; "" = the interface's ``frame`` field (or the kind's default).
        child_frame: ``child_frame_id`` of odometry.
        rate: Most messages per second (out); 0 = one per interface write.
        reliability: ``reliable`` or ``best_effort``.
        durability: ``volatile`` or ``transient_local`` (latched, as ``/map``).
        depth: History depth (KEEP_LAST).
        range_min: Laser scans: ``range_min`` in metres.
        range_max: Laser scans: ``range_max``; a beam of 0.0 (no return) is sent as +inf.
        resolution: Map: cell size in metres.
    """

    name: str
    kind: str
    topic: str
    interface: str = ""
    frame: str = ""
    child_frame: str = "base_link"
    rate: float = 0.0
    reliability: str = "reliable"
    durability: str = "volatile"
    depth: int = 10
    range_min: float = 0.05
    range_max: float = 30.0
    resolution: float = 0.05

    @property
    def direction(self) -> str:
        """``"out"`` (fawkes -> ROS 2) or ``"in"`` (ROS 2 -> fawkes)."""
        return KINDS[self.kind][0]

    @property
    def ros_type(self) -> str:
        """The ROS 2 message type, e.g. ``sensor_msgs/msg/LaserScan``."""
        return KINDS[self.kind][1]

    def interface_parts(self) -> tuple[str, str]:
        """``(type, id)`` of :attr:`interface`."""
        t, _, i = self.interface.partition("::")
        return t, i


#: The standard mapping, under the names Nav2 and RViz expect.
DEFAULT_MAPPINGS: tuple[Mapping, ...] = (
    Mapping("scan", "laser_scan", "/scan", "Laser360Interface::Laser"),
    Mapping("odom", "odometry", "/odom", "Position3DInterface::Odometry", frame="odom"),
    Mapping("amcl_pose", "pose", "/amcl_pose", "Position3DInterface::Pose", frame="map"),
    Mapping("plan", "path", "/plan", "NavPathInterface::NavPath", frame="map"),
    Mapping("cmd_vel", "cmd_vel", "/cmd_vel", "MotorInterface::Motor"),
    Mapping("goal_pose", "goal", "/goal_pose", "NavigatorInterface::Navigator", frame="map"),
    Mapping("map", "map", "/map", "", frame="map", durability="transient_local", depth=1),
    Mapping("clock", "clock", "/clock", "", depth=1),
)


@dataclass(frozen=True)
class Ros2Settings:
    """Everything the plugin reads from ``/fawkes/ros2``.

    Attributes:
        node_name: The node's name.
        namespace: The node's namespace.
        domain_id: The DDS domain; None when not configured (then the environment's
            ``ROS_DOMAIN_ID``, else 0).
        discovery_range: ``ROS_AUTOMATIC_DISCOVERY_RANGE`` for the node's context; "" when
            not configured (then the environment's value, else ``LOCALHOST``).
        executor: ``events`` or ``single_threaded``.
        mappings: The enabled topic mappings.
        generic_patterns: ``(type_glob, id_glob)`` pairs bridged as JSON.
        generic_prefix: Topic prefix of the JSON bridge.
        generic_rate: Most JSON updates per second per interface (0 = every write).
        map_source: ``/demo/map`` value for the ``/map`` topic ("" = no map to publish).
    """

    node_name: str = "fawkes"
    namespace: str = ""
    domain_id: int | None = None
    discovery_range: str = ""
    executor: str = "events"
    mappings: tuple[Mapping, ...] = ()
    generic_patterns: tuple[tuple[str, str], ...] = ()
    generic_prefix: str = "/fawkes"
    generic_rate: float = 0.0
    map_source: str = ""


def topic_for_interface(prefix: str, type_name: str, ident: str) -> str:
    """The JSON bridge's topic of an interface: ``<prefix>/<type>/<id>`` made a legal name.

    Characters a ROS 2 name cannot hold become ``_``, empty tokens are dropped, and a token
    starting with a digit gets a leading ``_``.
    """
    tokens = [t for t in f"{prefix}/{type_name}/{ident}".split("/") if t]
    clean = []
    for t in tokens:
        t = _TOKEN.sub("_", t)
        clean.append("_" + t if t[0].isdigit() else t)
    return "/" + "/".join(clean)


def _check_topic(topic: str, path: str) -> str:
    body = topic[1:] if topic.startswith("/") else topic
    toks = body.split("/") if body else []
    if topic.startswith("~"):
        toks = [body[1:]] if body[1:] else []
    ok = bool(toks) and all(t and not t[0].isdigit() and not _TOKEN.search(t) for t in toks)
    if not ok:
        raise ConfigError(
            f"{path}: {topic!r} is not a ROS 2 topic name (tokens of letters, digits and '_' "
            "separated by '/', none starting with a digit)",
            path=path,
        )
    return topic


def _choice(value: object, allowed: tuple[str, ...], path: str, upper: bool = False) -> str:
    text = str(value).strip()
    text = text.upper() if upper else text.lower()
    if text not in allowed:
        raise ConfigError(f"{path}: {value!r} is not one of {', '.join(allowed)}", path=path)
    return text


def _number(config: ConfigReader, path: str, default: float, low: float, high: float) -> float:
    value = config.get_value(path, default)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{path}: {value!r} is not a number", path=path)
    if not low <= float(value) <= high:
        raise ConfigError(f"{path}: {value} is outside [{low:g}, {high:g}]", path=path)
    return float(value)


def _interface(value: object, path: str) -> str:
    t, sep, i = str(value).strip().partition("::")
    if not sep or not t or not i:
        raise ConfigError(f"{path}: {value!r} is not a 'Type::id' interface", path=path)
    return f"{t}::{i}"


def _mapping(config: ConfigReader, base: Mapping | None, name: str) -> Mapping:
    p = f"{PREFIX}/topics/{name}"
    kind = str(config.get_value(f"{p}/kind", base.kind if base else "")).strip()
    if kind not in KINDS:
        raise ConfigError(f"{p}/kind: {kind!r} is not one of {', '.join(KINDS)}", path=f"{p}/kind")
    m = base if base is not None and base.kind == kind else Mapping(name, kind, "")
    topic = _check_topic(str(config.get_value(f"{p}/topic", m.topic or f"/{name}")), f"{p}/topic")
    needs_iface = KINDS[kind][2] != ""
    iface = m.interface
    if needs_iface:
        iface = _interface(config.get_value(f"{p}/interface", iface), f"{p}/interface")
        want = KINDS[kind][2]
        if want != "*" and iface.partition("::")[0] != want:
            raise ConfigError(
                f"{p}/interface: kind {kind} bridges a {want}, not {iface}", path=f"{p}/interface"
            )
    return replace(
        m,
        name=name,
        kind=kind,
        topic=topic,
        interface=iface,
        frame=str(config.get_value(f"{p}/frame", m.frame)),
        child_frame=str(config.get_value(f"{p}/child_frame", m.child_frame)),
        rate=_number(config, f"{p}/rate", m.rate, 0.0, 10_000.0),
        reliability=_choice(
            config.get_value(f"{p}/reliability", m.reliability), _RELIABILITY, f"{p}/reliability"
        ),
        durability=_choice(
            config.get_value(f"{p}/durability", m.durability), _DURABILITY, f"{p}/durability"
        ),
        depth=int(_number(config, f"{p}/depth", m.depth, 1, 10_000)),
        range_min=_number(config, f"{p}/range_min", m.range_min, 0.0, 1e6),
        range_max=_number(config, f"{p}/range_max", m.range_max, 0.0, 1e6),
        resolution=_number(config, f"{p}/resolution", m.resolution, 0.001, 10.0),
    )


def _configured_names(config: ConfigReader) -> list[str]:
    names: list[str] = []
    head = f"{PREFIX}/topics/"
    for entry in config.search(head):
        rest = entry.path[len(head) :]
        name = rest.split("/", 1)[0]
        if name and "/" in rest and name not in names:
            names.append(name)
    return names


def parse_settings(config: ConfigReader) -> Ros2Settings:
    """Read ``/fawkes/ros2/...`` (defaults for what is missing).

    Raises:
        ConfigError: For an unusable value, naming its key.
    """
    node = str(config.get_value(f"{PREFIX}/node_name", "fawkes"))
    if not _NODE_NAME.match(node):
        raise ConfigError(
            f"{PREFIX}/node_name: {node!r} is not a ROS 2 node name (letters, digits, '_')",
            path=f"{PREFIX}/node_name",
        )
    ns = str(config.get_value(f"{PREFIX}/namespace", ""))
    if ns not in ("", "/"):
        _check_topic(ns if ns.startswith("/") else "/" + ns, f"{PREFIX}/namespace")
        ns = ns if ns.startswith("/") else "/" + ns
    domain: int | None = None  # not configured: the environment's ROS_DOMAIN_ID, else 0
    if config.exists(f"{PREFIX}/domain_id"):
        domain = int(_number(config, f"{PREFIX}/domain_id", 0, 0, 232))
    rng = ""  # not configured: the environment's ROS_AUTOMATIC_DISCOVERY_RANGE, else LOCALHOST
    if config.exists(f"{PREFIX}/discovery_range"):
        rng = _choice(
            config.get_value(f"{PREFIX}/discovery_range"),
            _RANGES,
            f"{PREFIX}/discovery_range",
            upper=True,
        )
    executor = _choice(
        config.get_value(f"{PREFIX}/executor", "events"), _EXECUTORS, f"{PREFIX}/executor"
    )
    defaults = {m.name: m for m in DEFAULT_MAPPINGS}
    use_defaults = config.get_value(f"{PREFIX}/default_mapping", True)
    if not isinstance(use_defaults, bool):
        raise ConfigError(
            f"{PREFIX}/default_mapping: {use_defaults!r} is not a bool",
            path=f"{PREFIX}/default_mapping",
        )
    names = [m.name for m in DEFAULT_MAPPINGS] if use_defaults else []
    names += [n for n in _configured_names(config) if n not in names]
    mappings = []
    for name in names:
        enabled = config.get_value(f"{PREFIX}/topics/{name}/enabled", True)
        if not isinstance(enabled, bool):
            raise ConfigError(
                f"{PREFIX}/topics/{name}/enabled: {enabled!r} is not a bool",
                path=f"{PREFIX}/topics/{name}/enabled",
            )
        if enabled:
            mappings.append(_mapping(config, defaults.get(name), name))
    topics = [m.topic for m in mappings]
    for m in mappings:
        if topics.count(m.topic) > 1:
            raise ConfigError(
                f"{PREFIX}/topics/{m.name}/topic: {m.topic} is used by two mappings",
                path=f"{PREFIX}/topics/{m.name}/topic",
            )
    gpath = f"{PREFIX}/generic/interfaces"
    patterns = []
    specs = config.get_value(gpath, []) or []
    if isinstance(specs, (int, float)):
        raise ConfigError(f"{gpath}: expected a list of 'Type::id' patterns", path=gpath)
    for spec in specs:
        t, sep, i = str(spec).strip().partition("::")
        if not sep or not t or not i:
            raise ConfigError(f"{gpath}: {spec!r} is not a 'Type::id' pattern", path=gpath)
        patterns.append((t, i))
    prefix = str(config.get_value(f"{PREFIX}/generic/prefix", "/fawkes"))
    _check_topic(prefix, f"{PREFIX}/generic/prefix")
    map_source = str(config.get_value("/demo/map", "")) if config.exists("/demo/map") else ""
    return Ros2Settings(
        node_name=node,
        namespace="" if ns == "/" else ns,
        domain_id=domain,
        discovery_range=rng,
        executor=executor,
        mappings=tuple(mappings),
        generic_patterns=tuple(patterns),
        generic_prefix=prefix,
        generic_rate=_number(config, f"{PREFIX}/generic/rate", 0.0, 0.0, 10_000.0),
        map_source=map_source,
    )
