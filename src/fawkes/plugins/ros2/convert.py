"""Conversions between fawkes interfaces and ROS 2 messages (the default mapping's rules).

Each ``*_to_ros`` function fills a ROS 2 message from a fawkes interface instance that was
just read; each ``*_to_message`` function turns a received ROS 2 message into the fawkes
interface message the mapping sends. The ROS 2 message classes are passed in (``msgs``), so
this module itself imports neither rclpy nor a message package. Conventions:

- stamps: ``header.stamp`` is the interface's write time (``Interface.timestamp()``);
- laser: beam *i* at ``i`` degrees (counter-clockwise, or clockwise when the interface's
  ``clockwise_angle`` is set: then ``angle_increment`` is negative); 0.0 (no return) is +inf
  (REP 117);
- poses: ``translation`` (x, y, z) and ``rotation`` (x, y, z, w) one to one; the 6x6
  covariance row by row;
- paths: ``NavPathInterface`` nodes ``"x,y"``, each pose facing the next node;
- the map: the occupancy of the demo map's distance grid, 100 inside or on an obstacle,
  0 free, row-major from the grid's lower-left corner.
"""

from __future__ import annotations

import array
import json
import math
import struct
import threading
from dataclasses import dataclass
from typing import Any

from fawkes.clock import Time

__all__ = [
    "LaserScanFiller",
    "RosMsgs",
    "goal_to_message",
    "interface_to_json",
    "json_to_message",
    "laser_to_ros",
    "odometry_to_ros",
    "path_points",
    "path_to_ros",
    "pose_to_ros",
    "stamp_of",
    "twist_to_message",
    "yaw_to_quaternion",
]


@dataclass(frozen=True)
class RosMsgs:
    """The ROS 2 message classes the bridge uses (imported by the thread, passed here)."""

    Time: Any
    Header: Any
    String: Any
    LaserScan: Any
    Odometry: Any
    PoseWithCovarianceStamped: Any
    PoseStamped: Any
    Path: Any
    Twist: object
    OccupancyGrid: Any
    Clock: Any


def stamp_of(msgs: RosMsgs, t: Time) -> object:
    """A ``builtin_interfaces/Time`` of a fawkes time."""
    return msgs.Time(sec=int(t.sec), nanosec=int(t.usec) * 1000)


def _header(msgs: RosMsgs, t: Time, frame: str) -> object:
    return msgs.Header(stamp=stamp_of(msgs, t), frame_id=frame)


def _frame(configured: str, iface: object, fallback: str) -> str:
    if configured:
        return configured
    own = str(getattr(iface, "frame", "") or "")
    return own or fallback


def laser_to_ros(msgs: RosMsgs, iface: Any, frame: str, range_min: float, range_max: float) -> Any:
    """A new ``sensor_msgs/LaserScan`` of a ``Laser360Interface``."""
    return LaserScanFiller(msgs, frame, range_min, range_max).fill(iface)


_BEAMS = 360
_offsets: dict[type, int] = {}
_offsets_lock = threading.Lock()


def _distances_offset(cls: type) -> int:
    """Byte offset of the 360 ``distances`` floats in ``cls``'s data block (-1: not found).

    Found once per class on a detached probe instance: known values are set through the
    public setter and looked up in :meth:`~fawkes.interface.Interface.to_bytes`, so the
    offset follows whatever layout the interface definition gives.
    """
    with _offsets_lock:
        off = _offsets.get(cls)
        if off is None:
            probe = cls()
            values = [float(i + 1) for i in range(_BEAMS)]
            probe.distances = values
            off = probe.to_bytes().find(struct.pack(f"<{_BEAMS}f", *values))
            _offsets[cls] = off
        return off


class LaserScanFiller:
    """Fills one reused ``sensor_msgs/LaserScan`` from a ``Laser360Interface`` per publish.

    The bridge publishes a scan after every write of the interface, in the writer's thread,
    so what a conversion costs is latency of that write (SPEC §23 P16). Building a fresh
    message costs a constructor with ten field setters, a header, a stamp, a Python list of
    360 floats and its element-wise conversion to ``array.array``; this class builds the
    message once (with ``check_fields=False``: the values are typed here) and per call sets
    the stamp, the frame, the angles and the ranges, whose float32 block is copied from the
    interface's data (one ``frombytes``) instead of passing through 360 Python floats. A
    beam of 0.0 (no return), a negative one or NaN becomes +inf, as REP 117 asks.

    Not thread-safe: :meth:`fill` mutates the one message; the bridge calls it and publishes
    under one lock (``publish`` serialises the message before it returns).

    Args:
        msgs: The ROS 2 message classes.
        frame: The configured frame (empty: the interface's ``frame``, else ``"laser"``).
        range_min: ``range_min`` of the scans in metres.
        range_max: ``range_max`` of the scans in metres.
    """

    def __init__(self, msgs: RosMsgs, frame: str, range_min: float, range_max: float) -> None:
        self._msgs = msgs
        self._configured = frame
        self._range_min = float(range_min)
        self._range_max = float(range_max)
        self._msg: Any = None
        self._clockwise: bool | None = None
        self._offset = -2  # not looked up yet
        self._np: Any = None

    def _new(self) -> Any:
        return self._msgs.LaserScan(
            header=self._msgs.Header(stamp=self._msgs.Time()),
            time_increment=0.0,
            scan_time=0.0,
            range_min=self._range_min,
            range_max=self._range_max,
            intensities=array.array("f"),
            check_fields=False,
        )

    def fill(self, iface: Any) -> Any:
        """A new message of ``iface`` (the reused one is left alone)."""
        msg = self._new()
        self._set(msg, iface, None)
        return msg

    def __call__(self, iface: Any) -> Any:
        """The reused message, filled from ``iface`` (read just before)."""
        msg = self._msg
        if msg is None:
            msg = self._msg = self._new()
        self._clockwise = self._set(msg, iface, self._clockwise)
        return msg

    def _set(self, msg: Any, iface: Any, clockwise: bool | None) -> bool:
        cw = bool(iface.clockwise_angle)
        if cw is not clockwise:
            step = math.radians(1.0) * (-1.0 if cw else 1.0)
            msg.angle_min = 0.0
            msg.angle_max = step * (_BEAMS - 1)
            msg.angle_increment = step
        t = iface.timestamp()
        header = msg.header
        stamp = header.stamp
        stamp.sec = int(t.sec)
        stamp.nanosec = int(t.usec) * 1000
        header.frame_id = _frame(self._configured, iface, "laser")
        msg.ranges = self._ranges(iface)
        return cw

    def _ranges(self, iface: Any) -> array.array[float]:
        off = self._offset
        if off == -2:
            off = self._offset = _distances_offset(type(iface))
            if off >= 0:
                import numpy  # a dependency of the ROS 2 message packages

                self._np = numpy
        np = self._np
        if off < 0 or np is None:  # an unexpected layout: element by element
            inf = math.inf
            return array.array("f", [d if d > 0.0 else inf for d in iface.distances])
        x = np.frombuffer(iface.to_bytes(), dtype="<f4", count=_BEAMS, offset=off)
        if not x.min() > 0.0:  # (a NaN makes the minimum NaN, which compares False)
            x = np.where(x > 0.0, x, np.float32(math.inf))
        out = array.array("f")
        out.frombytes(x.astype("=f4", copy=False).tobytes())
        return out


def _pose(msgs: RosMsgs, target: Any, iface: Any) -> None:
    tx, ty, tz = iface.translation
    qx, qy, qz, qw = iface.rotation
    if qx == qy == qz == qw == 0.0:  # never written: the identity, not an invalid quaternion
        qw = 1.0
    target.position.x, target.position.y, target.position.z = float(tx), float(ty), float(tz)
    o = target.orientation
    o.x, o.y, o.z, o.w = float(qx), float(qy), float(qz), float(qw)


def odometry_to_ros(
    msgs: RosMsgs, iface: Any, frame: str, child_frame: str, motor: Any | None
) -> object:
    """A ``nav_msgs/Odometry`` of a ``Position3DInterface`` (twist from ``motor`` if given)."""
    msg = msgs.Odometry(
        header=_header(msgs, iface.timestamp(), _frame(frame, iface, "odom")),
        child_frame_id=child_frame,
    )
    _pose(msgs, msg.pose.pose, iface)
    msg.pose.covariance = [float(c) for c in iface.covariance]
    if motor is not None:
        msg.twist.twist.linear.x = float(motor.vx)
        msg.twist.twist.linear.y = float(motor.vy)
        msg.twist.twist.angular.z = float(motor.omega)
    return msg


def pose_to_ros(msgs: RosMsgs, iface: Any, frame: str) -> Any:
    """A ``geometry_msgs/PoseWithCovarianceStamped`` of a ``Position3DInterface``."""
    msg = msgs.PoseWithCovarianceStamped(
        header=_header(msgs, iface.timestamp(), _frame(frame, iface, "map"))
    )
    _pose(msgs, msg.pose.pose, iface)
    msg.pose.covariance = [float(c) for c in iface.covariance]
    return msg


def path_points(iface: Any) -> list[tuple[float, float]]:
    """The ``(x, y)`` nodes of a ``NavPathInterface`` (entries that do not parse are skipped)."""
    n = max(0, min(int(iface.path_length), 40))
    points: list[tuple[float, float]] = []
    for i in range(1, n + 1):
        text = str(getattr(iface, f"path_node_{i}", "") or "")
        xs, sep, ys = text.partition(",")
        try:
            if sep:
                points.append((float(xs), float(ys)))
        except ValueError:
            continue
    return points


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w) of a rotation by ``yaw`` about Z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def path_to_ros(msgs: RosMsgs, iface: Any, frame: str) -> Any:
    """A ``nav_msgs/Path`` of a ``NavPathInterface`` (each pose faces the next node)."""
    header = _header(msgs, iface.timestamp(), frame or "map")
    points = path_points(iface)
    poses = []
    yaw = 0.0
    for k, (x, y) in enumerate(points):
        if k + 1 < len(points):
            nx, ny = points[k + 1]
            yaw = math.atan2(ny - y, nx - x)
        p = msgs.PoseStamped(header=header)
        p.pose.position.x, p.pose.position.y = x, y
        q = yaw_to_quaternion(yaw)
        o = p.pose.orientation
        o.x, o.y, o.z, o.w = q
        poses.append(p)
    return msgs.Path(header=header, poses=poses)


def twist_to_message(iface_cls: Any, msg: Any) -> Any:
    """The ``MotorInterface`` ``TransRotMessage`` of a ``geometry_msgs/Twist``."""
    return iface_cls.TransRotMessage(
        vx=float(msg.linear.x), vy=float(msg.linear.y), omega=float(msg.angular.z)
    )


def goal_to_message(iface_cls: Any, msg: Any, default_frame: str) -> Any:
    """The ``NavigatorInterface`` ``CartesianGotoWithFrameMessage`` of a ``PoseStamped``.

    The heading is the yaw of the orientation; the frame is the header's (else
    ``default_frame``).
    """
    o = msg.pose.orientation
    yaw = math.atan2(2.0 * (o.w * o.z + o.x * o.y), 1.0 - 2.0 * (o.y * o.y + o.z * o.z))
    if o.x == o.y == o.z == o.w == 0.0:
        yaw = math.nan  # no orientation given: any heading
    return iface_cls.CartesianGotoWithFrameMessage(
        x=float(msg.pose.position.x),
        y=float(msg.pose.position.y),
        orientation=float(yaw),
        target_frame=str(msg.header.frame_id or default_frame),
    )


def interface_to_json(iface: Any) -> str:
    """The JSON bridge's text of an interface: type, id, write time (s) and field values."""
    t = iface.timestamp()
    return json.dumps(
        {
            "type": iface.type_name(),
            "id": iface.id(),
            "timestamp": t.sec + t.usec / 1e6,
            "fields": iface.to_dict(),
        }
    )


def _enum_value(iface_cls: object, ftype: str, value: object) -> object:
    enum = getattr(iface_cls, ftype, None)
    if isinstance(value, str) and isinstance(enum, type):
        try:
            return enum[value]  # type: ignore[index]
        except KeyError:
            raise ValueError(f"{value!r} is not an item of {ftype}") from None
    return value


def json_to_message(iface_cls: Any, text: str) -> Any:
    """The interface message of a JSON bridge text ``{"message": NAME, "fields": {...}}``.

    ``NAME`` may omit the ``Message`` suffix; enum fields take item names or numbers.

    Raises:
        ValueError: For text that is not such an object, an unknown message type or field, or
            a value a field does not take (the text says which).
    """
    try:
        obj = json.loads(text)
    except ValueError as e:
        raise ValueError(f"not JSON ({e})") from None
    if not isinstance(obj, dict) or not isinstance(obj.get("message"), str):
        raise ValueError('expected {"message": "<MessageType>", "fields": {...}}')
    fields = obj.get("fields", {})
    if not isinstance(fields, dict):
        raise ValueError('"fields" must be an object')
    types = {m.type_name(): m for m in iface_cls.message_types()}
    name = obj["message"]
    mcls = types.get(name) or types.get(f"{name}Message")
    if mcls is None:
        raise ValueError(
            f"{iface_cls.type_name()} has no message type {name!r} "
            f"(known: {', '.join(types) or 'none'})"
        )
    msg = mcls()
    known = {f.name: f for f in mcls.fields()}
    for key, value in fields.items():
        f = known.get(key)
        if f is None:
            raise ValueError(f"{mcls.type_name()} has no field {key!r}")
        try:
            msg.set(key, _enum_value(iface_cls, f.type, value))
        except (TypeError, ValueError, OverflowError) as e:
            raise ValueError(f"field {key!r}: {e}") from None
    return msg
