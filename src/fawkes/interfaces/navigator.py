"""NavigatorInterface: status of and commands to a navigation component."""

from __future__ import annotations

from enum import IntEnum
from typing import ClassVar

from fawkes.interface import Interface, Message, constant, field, ref

__all__ = ["NavigatorInterface"]


class NavigatorInterface(Interface):
    """Status and command interface of a navigation component.

    Positions refer to one of three right-handed frames with X forward, Y left and Z up: the robot
    frame (origin at the robot), the navigator frame (fixed when the navigator starts) and the
    odometry frame (reset now and then; the pose in it is the odometry delta).
    """

    ERROR_NONE: ClassVar[int] = constant("uint32", 0, "No failure.")
    ERROR_MOTOR: ClassVar[int] = constant("uint32", 1, "The drive could not be reached.")
    ERROR_OBSTRUCTION: ClassVar[int] = constant(
        "uint32", 2, "An obstacle blocks every way to the goal."
    )
    ERROR_UNKNOWN_PLACE: ClassVar[int] = constant(
        "uint32", 4, "A PlaceGoto named a place the navigator does not know."
    )
    ERROR_PATH_GEN_FAIL: ClassVar[int] = constant(
        "uint32", 8, "No path to the goal could be planned."
    )
    FLAG_NONE: ClassVar[int] = constant("uint32", 0, "No capabilities.")
    FLAG_CART_GOTO: ClassVar[int] = constant("uint32", 1, "Accepts goals in cartesian coordinates.")
    FLAG_POLAR_GOTO: ClassVar[int] = constant("uint32", 2, "Accepts goals in polar coordinates.")
    FLAG_PLACE_GOTO: ClassVar[int] = constant(
        "uint32", 4, "Accepts named places as goals (the places are agreed out of band)."
    )
    FLAG_UPDATES_DEST_DIST: ClassVar[int] = constant(
        "uint32", 8, "Keeps dest_dist up to date while driving."
    )
    FLAG_SECURITY_DISTANCE: ClassVar[int] = constant(
        "uint32", 16, "The security distance can be changed while running."
    )
    FLAG_ESCAPING: ClassVar[int] = constant(
        "uint32", 32, "Escaping from obstacles can be switched on and off."
    )

    class DriveMode(IntEnum):
        """How the navigator may move the robot."""

        #: The robot must not move.
        MovingNotAllowed = 0
        #: Drive forwards only.
        Forward = 1
        #: Drive forwards, backwards when that is better.
        AllowBackward = 2
        #: Drive backwards only.
        Backward = 3
        #: Get away from obstacles.
        ESCAPE = 4

    class OrientationMode(IntEnum):
        """When to reach the requested heading."""

        #: Turn to the requested heading once at the goal.
        OrientAtTarget = 0
        #: Turn while travelling, not at the goal (omnidirectional bases only).
        OrientDuringTravel = 1

    flags: int = field("uint32", "Capabilities of the navigator: FLAG_* constants or-ed together.")
    x: float = field("float", "X position of the robot in the navigator frame.")
    y: float = field("float", "Y position of the robot in the navigator frame.")
    dest_x: float = field("float", "X of the current goal (0.0 without a goal).")
    dest_y: float = field("float", "Y of the current goal (0.0 without a goal).")
    dest_ori: float = field("float", "Heading of the current goal (0.0 without a goal).")
    dest_dist: float = field("float", "Remaining distance to the goal in metres.")
    msgid: int = field("uint32", "ID of the command being executed, or 0 when idle.")
    final: bool = field(
        "bool", "True once the last goal has been reached or given up, False while moving."
    )
    error_code: int = field(
        "uint32", "When final: 0 on success, else ERROR_* constants or-ed together."
    )
    max_velocity: float = field("float", "Speed limit for driving.")
    max_rotation: float = field("float", "Speed limit for turning.")
    security_distance: float = field("float", "Clearance to keep from obstacles.")
    escaping_enabled: bool = field(
        "bool",
        "With built-in collision avoidance: True to escape when the path is blocked, False to "
        "stop.",
    )
    drive_mode: DriveMode = field("DriveMode", "Drive mode in use.")
    auto_drive_mode: bool = field(
        "bool",
        "True if the navigator picks the drive mode itself; a SetDriveModeMessage turns this off.",
    )
    stop_at_target: bool = field("bool", "True to come to a full stop at the goal.")
    orientation_mode: OrientationMode = field(
        "OrientationMode", "When the requested heading is reached."
    )
    target_frame: str = field("string", "Frame in which goals are planned.", length=64)

    class StopMessage(Message):
        """Halt at once."""

        msgid: int = field(
            "uint32",
            "0 halts any motion; otherwise halt only if the running command came with this "
            "message ID, which avoids cancelling a newer command from someone else.",
        )

    class TurnMessage(Message):
        """Turn on the spot by exactly the given angle (not normalised, so a full turn is
        possible).
        """

        angle: float = field("float", "Angle to turn by, in radians.")
        velocity: float = field("float", "Turn rate in rad/s; 0 for the default.")

    class CartesianGotoMessage(Message):
        """Go to a goal given in robot coordinates."""

        x: float = field("float", "Goal X in the robot frame.")
        y: float = field("float", "Goal Y in the robot frame.")
        orientation: float = field("float", "Heading wanted at the goal.")

    class CartesianGotoWithToleranceMessage(Message):
        """Go to a goal in robot coordinates, accepting the given position and heading error."""

        x: float = field("float", "Goal X in the robot frame.")
        y: float = field("float", "Goal Y in the robot frame.")
        orientation: float = field("float", "Heading wanted at the goal.")
        translation_tolerance: float = field("float", "Accepted position error in m.")
        orientation_tolerance: float = field("float", "Accepted heading error in rad.")

    class CartesianGotoWithFrameMessage(Message):
        """Go to a goal given in a named frame."""

        x: float = field("float", "Goal X in target_frame.")
        y: float = field("float", "Goal Y in target_frame.")
        orientation: float = field("float", "Heading wanted at the goal.")
        target_frame: str = field("string", "Frame the goal is given in.", length=64)

    class CartesianGotoWithFrameWithToleranceMessage(Message):
        """Go to a goal in a named frame, accepting the given position and heading error."""

        x: float = field("float", "Goal X in target_frame.")
        y: float = field("float", "Goal Y in target_frame.")
        orientation: float = field("float", "Heading wanted at the goal.")
        target_frame: str = field("string", "Frame the goal is given in.", length=64)
        translation_tolerance: float = field("float", "Accepted position error in m.")
        orientation_tolerance: float = field("float", "Accepted heading error in rad.")

    class PolarGotoMessage(Message):
        """Go to a goal given by direction and distance from the robot."""

        phi: float = field("float", "Direction of the goal relative to the robot's front.")
        dist: float = field("float", "Distance to the goal.")
        orientation: float = field("float", "Heading wanted at the goal.")

    class PlaceGotoMessage(Message):
        """Go to a named place."""

        place: str = field("string", "Name of the place.", length=64)

    class PlaceWithOriGotoMessage(Message):
        """Go to a named place and face the given heading there."""

        place: str = field("string", "Name of the place.", length=64)
        orientation: float = field("float", "Heading wanted at the place.")

    class ObstacleMessage(Message):
        """Report an obstacle in the scan area (used by the navigator GUI)."""

        x: float = field("float", "Obstacle X.")
        y: float = field("float", "Obstacle Y.")
        width: float = field("float", "Obstacle width.")

    class ResetOdometryMessage(Message):
        """Move the odometry frame's origin to the robot's current pose."""

    class SetMaxVelocityMessage(Message):
        """Change the speed limit for driving (not for turning)."""

        max_velocity: float = ref()

    class SetMaxRotationMessage(Message):
        """Change the speed limit for turning."""

        max_rotation: float = ref()

    class SetEscapingMessage(Message):
        """Allow or forbid escaping from obstacles."""

        escaping_enabled: bool = ref()

    class SetSecurityDistanceMessage(Message):
        """Change the clearance kept from obstacles, in metres."""

        security_distance: float = ref()

    class SetDriveModeMessage(Message):
        """Choose the drive mode (this ends automatic selection)."""

        drive_mode: NavigatorInterface.DriveMode = ref()

    class SetStopAtTargetMessage(Message):
        """Choose whether to stop fully at the goal."""

        stop_at_target: bool = ref()

    class SetOrientationModeMessage(Message):
        """Choose when the requested heading is reached."""

        orientation_mode: NavigatorInterface.OrientationMode = ref()

    class ResetParametersMessage(Message):
        """Restore the default of every settable parameter."""
