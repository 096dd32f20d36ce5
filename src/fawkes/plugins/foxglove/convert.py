"""Interfaces as Foxglove's own message types (``foxglove.*`` schemas, protobuf-encoded).

Shared by the live ``foxglove`` plugin and ``bblogger``'s ``schemas: foxglove``:

============================  =========================  ==================================
interface / source            Foxglove schema            what the 3D panel draws
============================  =========================  ==================================
Laser360/720/1080Interface    ``foxglove.LaserScan``     the scan in the laser's frame
Position3DInterface           ``foxglove.PoseInFrame``   the pose (an arrow)
NavPathInterface              ``foxglove.PosesInFrame``  the planned path
the tf tree                   ``foxglove.FrameTransforms``  the frames, placing the rest
the demo map                  ``foxglove.SceneUpdate``   the walls as line loops
the log                       ``foxglove.Log``           (Log panel)
============================  =========================  ==================================

Every other interface goes as JSON with the JSON schema of its fields. Each converter returns
a message object with ``encode()`` and a static ``get_schema()`` (the SDK's message classes).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

from fawkes.clock import Time
from fawkes.tf import StampedTransform

if TYPE_CHECKING:
    from foxglove.messages import (
        Color,
        FrameTransforms,
        LaserScan,
        LinePrimitive,
        Log,
        Pose,
        PoseInFrame,
        PosesInFrame,
        SceneUpdate,
        Timestamp,
    )

    from fawkes.logging.record import LogRecord
    from fawkes.plugins._demo.geometry import FloatArray
    from fawkes.plugins._demo.map import MapData

__all__ = [
    "CONVERTERS",
    "converter_for",
    "frame_transforms",
    "log_message",
    "map_scene",
    "timestamp",
]

_NUM = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def timestamp(t: Time) -> Timestamp:
    """A fawkes :class:`~fawkes.clock.Time` as ``foxglove.Timestamp``."""
    from foxglove.messages import Timestamp

    return Timestamp(t.sec, t.usec * 1000)


def _pose(translation: Iterable[float], rotation: Iterable[float]) -> Pose:
    from foxglove.messages import Pose, Quaternion, Vector3

    tx, ty, tz = (float(v) for v in translation)
    qx, qy, qz, qw = (float(v) for v in rotation)
    if qx == qy == qz == qw == 0.0:  # never written: the identity, not a zero quaternion
        qw = 1.0
    return Pose(position=Vector3(x=tx, y=ty, z=tz), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def laser_scan(iface: Any) -> LaserScan:
    """A ``Laser*Interface`` as ``foxglove.LaserScan`` (0.0 = no return: an infinite range)."""
    from foxglove.messages import LaserScan

    d = [float(v) for v in iface.distances]
    n = len(d)
    sweep = 2.0 * math.pi * (n - 1) / n if n else 0.0
    if bool(getattr(iface, "clockwise_angle", False)):
        sweep = -sweep
    return LaserScan(
        timestamp=timestamp(iface.timestamp()),
        frame_id=str(iface.frame) or "laser",
        pose=_pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
        start_angle=0.0,
        end_angle=sweep,
        ranges=[v if v > 0.0 else math.inf for v in d],
    )


def pose_in_frame(iface: Any) -> PoseInFrame:
    """A ``Position3DInterface`` as ``foxglove.PoseInFrame``."""
    from foxglove.messages import PoseInFrame

    return PoseInFrame(
        timestamp=timestamp(iface.timestamp()),
        frame_id=str(iface.frame) or "map",
        pose=_pose(iface.translation, iface.rotation),
    )


def path_nodes(iface: Any) -> list[tuple[float, float]]:
    """The nodes of a ``NavPathInterface`` that are coordinates (``"x,y"`` or ``"x y"``)."""
    out = []
    n = min(int(iface.path_length), 40)
    for i in range(1, n + 1):
        nums = _NUM.findall(str(iface.get(f"path_node_{i}")))
        if len(nums) >= 2:
            out.append((float(nums[0]), float(nums[1])))
    return out


def poses_in_frame(iface: Any, frame: str = "map") -> PosesInFrame:
    """A ``NavPathInterface`` as ``foxglove.PosesInFrame`` (nodes in ``frame``)."""
    from foxglove.messages import PosesInFrame

    nodes = path_nodes(iface)
    poses = []
    for i, (x, y) in enumerate(nodes):
        nx, ny = nodes[i + 1] if i + 1 < len(nodes) else (x, y)
        yaw = math.atan2(ny - y, nx - x) if (nx, ny) != (x, y) else 0.0
        poses.append(_pose((x, y, 0.0), (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))))
    return PosesInFrame(timestamp=timestamp(iface.timestamp()), frame_id=frame, poses=poses)


def frame_transforms(
    transforms: Iterable[StampedTransform], stamp: Time | None = None
) -> FrameTransforms:
    """The tf tree (``Transformer.transforms()``) as ``foxglove.FrameTransforms``."""
    from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, Vector3

    out = []
    for tf in transforms:
        t, q = tf.translation, tf.rotation
        out.append(
            FrameTransform(
                timestamp=timestamp(stamp or tf.stamp),
                parent_frame_id=tf.frame,
                child_frame_id=tf.child_frame,
                translation=Vector3(x=t[0], y=t[1], z=t[2]),
                rotation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]),
            )
        )
    return FrameTransforms(transforms=out)


def map_scene(world: MapData, stamp: Time) -> SceneUpdate:
    """The demo map (``MapData``) as ``foxglove.SceneUpdate``: walls as line loops."""
    from foxglove.messages import (
        Color,
        LinePrimitive,
        LinePrimitiveLineType,
        Point3,
        SceneEntity,
        SceneUpdate,
    )

    def lines(polys: Iterable[FloatArray], color: Color) -> list[LinePrimitive]:
        return [
            LinePrimitive(
                type=LinePrimitiveLineType.LineLoop,
                pose=_pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
                thickness=0.05,
                points=[Point3(x=float(p[0]), y=float(p[1]), z=0.0) for p in poly],
                color=color,
            )
            for poly in polys
        ]

    walls = lines(world.polygons, Color(r=0.23, g=0.23, b=0.23, a=1.0))
    unmapped = lines(world.unmapped_polygons, Color(r=0.79, g=0.65, b=0.42, a=1.0))
    return SceneUpdate(
        entities=[
            SceneEntity(
                timestamp=timestamp(stamp),
                frame_id=world.frame,
                id=f"map/{world.name}",
                lines=walls + unmapped,
            )
        ]
    )


_LEVELS = {"DEBUG": "Debug", "INFO": "Info", "WARN": "Warning", "ERROR": "Error"}


def log_message(record: LogRecord) -> Log:
    """A fawkes ``LogRecord`` as ``foxglove.Log``."""
    from foxglove.messages import Log, LogLevel

    name = _LEVELS.get(getattr(record.level, "name", str(record.level)), "Unknown")
    level = getattr(LogLevel, name)
    return Log(
        timestamp=timestamp(record.time),
        level=level,
        message=str(record.message),
        name=str(record.component),
    )


CONVERTERS: dict[str, tuple[str, Callable[[object], object]]] = {
    "Laser360Interface": ("foxglove.LaserScan", laser_scan),
    "Laser720Interface": ("foxglove.LaserScan", laser_scan),
    "Laser1080Interface": ("foxglove.LaserScan", laser_scan),
    "Position3DInterface": ("foxglove.PoseInFrame", pose_in_frame),
    "NavPathInterface": ("foxglove.PosesInFrame", poses_in_frame),
}
"""Interface type -> (Foxglove schema name, converter)."""


def converter_for(type_name: str) -> tuple[object, Callable[[object], object]] | None:
    """The Foxglove message class and converter of an interface type, None for JSON."""
    entry = CONVERTERS.get(type_name)
    if entry is None:
        return None
    import foxglove.messages as fm

    cls = getattr(fm, entry[0].split(".", 1)[1])
    return cls, entry[1]
