"""What the navigator makes of NavigatorInterface messages, and how it writes NavPath.

Motion messages become a :class:`GoalCommand` in the map frame, a :class:`TurnCommand` or a
:class:`RejectedCommand`:

- ``CartesianGotoMessage`` / ``CartesianGotoWithToleranceMessage``: in the frame
  ``/demo/navigator/goto_frame`` (``map`` by default; ``robot`` or ``base_link``: relative to
  the robot, as the interface's comment says);
- ``CartesianGotoWithFrame(WithTolerance)Message``: in ``target_frame`` (the map's frame, or
  ``robot`` / ``base_link``); another frame is rejected;
- ``PolarGotoMessage``: ``dist`` along ``phi`` from the robot's heading, ``orientation``
  relative to the robot's heading;
- ``PlaceGotoMessage`` / ``PlaceWithOriGotoMessage``: a place of the map (unknown: rejected
  with ``place_unknown``);
- ``TurnMessage``: turn on the spot by ``angle`` (not normalised).

An orientation of NaN means "any heading". Tolerances of 0 or less take the defaults.
The ``Set*Message`` parameters change the interface's fields (:func:`apply_parameter`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from fawkes.plugins._demo.geometry import normalize_angle
from fawkes.plugins._demo.map import MapData

__all__ = [
    "MOTION_MESSAGES",
    "GoalCommand",
    "NavDefaults",
    "RejectedCommand",
    "TurnCommand",
    "apply_parameter",
    "motion_command",
    "reset_parameters",
    "write_path",
]

MOTION_MESSAGES = frozenset(
    {
        "CartesianGotoMessage",
        "CartesianGotoWithToleranceMessage",
        "CartesianGotoWithFrameMessage",
        "CartesianGotoWithFrameWithToleranceMessage",
        "PolarGotoMessage",
        "PlaceGotoMessage",
        "PlaceWithOriGotoMessage",
        "TurnMessage",
    }
)
"""Type names of the messages that start a motion."""

ROBOT_FRAMES = ("robot", "base_link")
MAX_PATH_NODES = 40


@dataclass(frozen=True, slots=True)
class NavDefaults:
    """The navigator's parameter defaults (from the config).

    Attributes:
        max_velocity: Speed limit in m/s.
        max_rotation: Turn rate limit in rad/s.
        security_distance: Clearance kept from laser end points in metres.
        tolerance: Default (position, heading) tolerance at a goal.
    """

    max_velocity: float = 0.8
    max_rotation: float = 1.5
    security_distance: float = 0.08
    tolerance: tuple[float, float] = (0.15, 0.1)


@dataclass(frozen=True, slots=True)
class GoalCommand:
    """Go to a pose in the map frame.

    Attributes:
        x: Goal X.
        y: Goal Y.
        ori: Heading wanted at the goal (NaN: any).
        tolerance: Accepted (position, heading) error.
    """

    x: float
    y: float
    ori: float
    tolerance: tuple[float, float]


@dataclass(frozen=True, slots=True)
class TurnCommand:
    """Turn on the spot.

    Attributes:
        angle: Angle to turn by in radians (positive: counter-clockwise).
        velocity: Turn rate in rad/s; 0 for the navigator's limit.
    """

    angle: float
    velocity: float


@dataclass(frozen=True, slots=True)
class RejectedCommand:
    """A motion message that cannot be executed.

    Attributes:
        reason: Why.
        place_unknown: True for a place name the map does not know.
    """

    reason: str
    place_unknown: bool = False


def _tolerance(msg: Any, default: tuple[float, float]) -> tuple[float, float]:
    t = float(msg.translation_tolerance)
    o = float(msg.orientation_tolerance)
    return (t if t > 0.0 else default[0], o if o > 0.0 else default[1])


def _in_frame(
    frame: str,
    gx: float,
    gy: float,
    ori: float,
    tol: tuple[float, float],
    pose: tuple[float, float, float],
    world: MapData,
) -> GoalCommand | RejectedCommand:
    frame = frame.strip().lstrip("/")
    if frame in ROBOT_FRAMES:
        x, y, theta = pose
        c, s = math.cos(theta), math.sin(theta)
        gx, gy = x + c * gx - s * gy, y + s * gx + c * gy
        ori = ori if math.isnan(ori) else normalize_angle(theta + ori)
    elif frame not in ("", world.frame):
        return RejectedCommand(f"unknown frame {frame!r}")
    return GoalCommand(gx, gy, ori, tol)


def motion_command(
    msg: Any,
    pose: tuple[float, float, float],
    world: MapData,
    goto_frame: str,
    defaults: NavDefaults,
) -> GoalCommand | TurnCommand | RejectedCommand:
    """The command a motion message (a type in :data:`MOTION_MESSAGES`) asks for.

    Args:
        msg: The message.
        pose: The robot's pose ``(x, y, theta)`` in the map frame.
        world: The map (frame name, places).
        goto_frame: Frame of plain CartesianGoto goals.
        defaults: Parameter defaults (tolerances).

    Raises:
        ValueError: For a message that is not a motion message.
    """
    kind = msg.type_name()
    tol = defaults.tolerance
    if kind in ("CartesianGotoMessage", "CartesianGotoWithToleranceMessage"):
        if kind == "CartesianGotoWithToleranceMessage":
            tol = _tolerance(msg, tol)
        return _in_frame(goto_frame, msg.x, msg.y, msg.orientation, tol, pose, world)
    if kind in ("CartesianGotoWithFrameMessage", "CartesianGotoWithFrameWithToleranceMessage"):
        if kind == "CartesianGotoWithFrameWithToleranceMessage":
            tol = _tolerance(msg, tol)
        return _in_frame(msg.target_frame, msg.x, msg.y, msg.orientation, tol, pose, world)
    if kind == "PolarGotoMessage":
        x, y, theta = pose
        gx = x + msg.dist * math.cos(theta + msg.phi)
        gy = y + msg.dist * math.sin(theta + msg.phi)
        ori = msg.orientation
        return GoalCommand(gx, gy, ori if math.isnan(ori) else normalize_angle(theta + ori), tol)
    if kind in ("PlaceGotoMessage", "PlaceWithOriGotoMessage"):
        name = str(msg.place).strip()
        place = world.places.get(name)
        if place is None:
            return RejectedCommand(f"unknown place {name!r}", place_unknown=True)
        ori = msg.orientation if kind == "PlaceWithOriGotoMessage" else place[2]
        return GoalCommand(place[0], place[1], ori, tol)
    if kind == "TurnMessage":
        return TurnCommand(float(msg.angle), abs(float(msg.velocity)))
    raise ValueError(f"{kind} is not a motion message")


def reset_parameters(nav: Any, defaults: NavDefaults) -> None:
    """Set every settable parameter field of ``nav`` to its default."""
    nav.max_velocity = defaults.max_velocity
    nav.max_rotation = defaults.max_rotation
    nav.security_distance = defaults.security_distance
    nav.escaping_enabled = False
    nav.drive_mode = nav.DriveMode.Forward
    nav.auto_drive_mode = True
    nav.stop_at_target = True
    nav.orientation_mode = nav.OrientationMode.OrientAtTarget


def apply_parameter(nav: Any, msg: Any, defaults: NavDefaults) -> bool:
    """Apply a ``Set*Message`` / ``ResetParametersMessage``; False if not one of those."""
    kind = msg.type_name()
    if kind == "SetMaxVelocityMessage":
        v = float(msg.max_velocity)
        nav.max_velocity = v if v > 0.0 else defaults.max_velocity
    elif kind == "SetMaxRotationMessage":
        w = float(msg.max_rotation)
        nav.max_rotation = w if w > 0.0 else defaults.max_rotation
    elif kind == "SetSecurityDistanceMessage":
        nav.security_distance = max(0.0, float(msg.security_distance))
    elif kind == "SetEscapingMessage":
        nav.escaping_enabled = bool(msg.escaping_enabled)
    elif kind == "SetDriveModeMessage":
        nav.drive_mode = msg.drive_mode
        nav.auto_drive_mode = False
    elif kind == "SetStopAtTargetMessage":
        nav.stop_at_target = bool(msg.stop_at_target)
    elif kind == "SetOrientationModeMessage":
        nav.orientation_mode = msg.orientation_mode
    elif kind == "ResetParametersMessage":
        reset_parameters(nav, defaults)
    else:
        return False
    return True


def write_path(iface: Any, points: list[tuple[float, float]]) -> None:
    """Write up to 40 waypoints to a NavPathInterface as ``"x,y"`` (2 decimals) and publish."""
    nodes = points[:MAX_PATH_NODES]
    for i in range(MAX_PATH_NODES):
        text = f"{nodes[i][0]:.2f},{nodes[i][1]:.2f}" if i < len(nodes) else ""
        iface.set(f"path_node_{i + 1}", text)
    iface.path_length = len(nodes)
    iface.write()
