"""ObjectPositionInterface: where an object is and how it moves."""

from __future__ import annotations

from typing import ClassVar

from fawkes.interface import Interface, constant, field

__all__ = ["ObjectPositionInterface"]


class ObjectPositionInterface(Interface):
    """Position, extent and velocity of one perceived object, in world and robot coordinates.

    object_type tells well-known RoboCup soccer objects apart; use TYPE_OTHER for anything else.
    flags says which groups of fields hold valid data.
    """

    TYPE_OTHER: ClassVar[int] = constant("uint32", 0, "object object without a more specific type.")
    TYPE_BALL: ClassVar[int] = constant("uint32", 1, "The ball.")
    TYPE_OPPONENT: ClassVar[int] = constant("uint32", 2, "A robot of the other team.")
    TYPE_TEAMMEMBER: ClassVar[int] = constant("uint32", 3, "A robot of our team.")
    TYPE_LINE: ClassVar[int] = constant(
        "uint32",
        4,
        "A line segment: world_x/y/z is one end, extent_x/y/z the vector to the other end.",
    )
    TYPE_SELF: ClassVar[int] = constant("uint32", 5, "The robot itself.")
    TYPE_GOAL_BLUE: ClassVar[int] = constant("uint32", 6, "The blue goal.")
    TYPE_GOAL_YELLOW: ClassVar[int] = constant("uint32", 7, "The yellow goal.")
    FLAG_NONE: ClassVar[int] = constant("uint32", 0, "Nothing valid.")
    FLAG_HAS_WORLD: ClassVar[int] = constant("uint32", 1, "The world_* position is valid.")
    FLAG_HAS_RELATIVE_CARTESIAN: ClassVar[int] = constant(
        "uint32", 2, "The relative_* position is valid."
    )
    FLAG_HAS_RELATIVE_POLAR: ClassVar[int] = constant(
        "uint32", 4, "distance, bearing and slope are valid."
    )
    FLAG_HAS_EULER_ANGLES: ClassVar[int] = constant(
        "uint32", 8, "roll, pitch and yaw are valid Euler angles in the robot frame."
    )
    FLAG_HAS_EXTENT: ClassVar[int] = constant("uint32", 16, "The extent_* fields are valid.")
    FLAG_HAS_VOLUME_EXTENT: ClassVar[int] = constant(
        "uint32",
        32,
        "The extent_* fields give the object's size (not a line vector); needs FLAG_HAS_EXTENT.",
    )
    FLAG_HAS_CIRCULAR_EXTENT: ClassVar[int] = constant(
        "uint32", 64, "Only extent_x is valid: the object's diameter."
    )
    FLAG_HAS_COVARIANCES: ClassVar[int] = constant(
        "uint32", 128, "The covariances of the valid values are valid too."
    )
    FLAG_HAS_WORLD_VELOCITY: ClassVar[int] = constant(
        "uint32", 256, "The world_*_velocity fields are valid."
    )
    FLAG_HAS_Z_AS_ORI: ClassVar[int] = constant(
        "uint32", 512, "Every Z coordinate holds an orientation instead."
    )
    FLAG_IS_FIXED_OBJECT: ClassVar[int] = constant(
        "uint32",
        1024,
        "The object does not move: while unseen, a world model moves it with the odometry.",
    )

    object_type: int = field("uint32", "Kind of object; one of the TYPE_* constants.")
    flags: int = field("uint32", "Which fields are valid: FLAG_* constants or-ed together.")
    visible: bool = field("bool", "True while the object is seen.")
    visibility_history: int = field(
        "int32",
        "Count of consecutive sightings: positive while the object is seen, negative (its "
        "magnitude counting misses) while it is not; 0 only before the first update.",
    )
    roll: float = field("float", "Orientation of the object: roll angle.")
    pitch: float = field("float", "Orientation of the object: pitch angle.")
    yaw: float = field("float", "Orientation of the object: yaw angle.")
    distance: float = field(
        "float", "Distance in metres from the robot to the object, on the ground plane."
    )
    bearing: float = field(
        "float", "Angle in radians on the ground plane between the robot's heading and the object."
    )
    slope: float = field(
        "float",
        "Angle in radians between the ground plane at the robot and the object's centre; with "
        "distance it gives the object's height.",
    )
    dbs_covariance: tuple[float, ...] = field(
        "float", "3x3 covariance of distance, bearing and slope, row by row.", length=9
    )
    world_x: float = field(
        "float", "X in the world frame (origin at the field centre, Y towards the opponent goal)."
    )
    world_y: float = field("float", "Y in the world frame (pointing towards the opponent goal).")
    world_z: float = field("float", "Z in the world frame.")
    world_xyz_covariance: tuple[float, ...] = field(
        "float", "3x3 covariance of world_x, world_y and world_z, row by row.", length=9
    )
    relative_x: float = field("float", "X in the robot frame.")
    relative_y: float = field("float", "Y in the robot frame.")
    relative_z: float = field("float", "Z in the robot frame.")
    relative_xyz_covariance: tuple[float, ...] = field(
        "float", "3x3 covariance of relative_x, relative_y and relative_z, row by row.", length=9
    )
    extent_x: float = field("float", "Size along the robot frame's X axis, in metres.")
    extent_y: float = field("float", "Size along the robot frame's Y axis, in metres.")
    extent_z: float = field("float", "Size along the robot frame's Z axis, in metres.")
    world_x_velocity: float = field("float", "Speed along the world X axis in m/s.")
    world_y_velocity: float = field("float", "Speed along the world Y axis in m/s.")
    world_z_velocity: float = field("float", "Speed along the world Z axis in m/s.")
    world_xyz_velocity_covariance: tuple[float, ...] = field(
        "float", "3x3 covariance of the world velocity, row by row.", length=9
    )
    relative_x_velocity: float = field("float", "Speed along the robot frame's X axis in m/s.")
    relative_y_velocity: float = field("float", "Speed along the robot frame's Y axis in m/s.")
    relative_z_velocity: float = field("float", "Speed along the robot frame's Z axis in m/s.")
    relative_xyz_velocity_covariance: tuple[float, ...] = field(
        "float", "3x3 covariance of the relative velocity, row by row.", length=9
    )
