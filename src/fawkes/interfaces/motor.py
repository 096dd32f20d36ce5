"""MotorInterface: state and commands of a mobile robot's drive."""

from __future__ import annotations

from typing import ClassVar

from fawkes.interface import Interface, Message, constant, field, ref

__all__ = ["MotorInterface"]


class MotorInterface(Interface):
    """Drive of a mobile base: wheel speeds, odometry, velocities and the motion commands.

    Laid out for an omnidirectional (holonomic) base; a differential drive uses a subset.
    """

    MOTOR_ENABLED: ClassVar[int] = constant(
        "uint32", 0, "Drive is on: motion commands move the robot."
    )
    MOTOR_DISABLED: ClassVar[int] = constant(
        "uint32", 1, "Drive is off: motion commands are accepted but ignored."
    )
    DRIVE_MODE_RPM: ClassVar[int] = constant(
        "uint32", 1, "Driving from direct wheel speeds (DriveRPMMessage)."
    )
    DRIVE_MODE_TRANS: ClassVar[int] = constant(
        "uint32", 2, "Driving from a translation command (TransMessage)."
    )
    DRIVE_MODE_ROT: ClassVar[int] = constant(
        "uint32", 3, "Driving from a rotation command (RotMessage)."
    )
    DRIVE_MODE_TRANS_ROT: ClassVar[int] = constant(
        "uint32", 4, "Driving from a combined command (TransRotMessage)."
    )
    DRIVE_MODE_ORBIT: ClassVar[int] = constant(
        "uint32", 5, "Circling around a point (OrbitMessage)."
    )
    DRIVE_MODE_LINE_TRANS_ROT: ClassVar[int] = constant(
        "uint32", 6, "Straight line while turning (LinTransRotMessage)."
    )

    motor_state: int = field("uint32", "Whether the drive is on; one of the MOTOR_* constants.")
    drive_mode: int = field(
        "uint32", "How the drive is being commanded; one of the DRIVE_MODE_* constants."
    )
    right_rpm: int = field("int32", "Speed of the front right wheel in revolutions per minute.")
    rear_rpm: int = field("int32", "Speed of the rear wheel in revolutions per minute.")
    left_rpm: int = field("int32", "Speed of the front left wheel in revolutions per minute.")
    odometry_path_length: float = field(
        "float", "Distance travelled in metres since odometry was last reset."
    )
    odometry_position_x: float = field(
        "float", "Odometry X position in metres since the last reset."
    )
    odometry_position_y: float = field(
        "float", "Odometry Y position in metres since the last reset."
    )
    odometry_orientation: float = field(
        "float", "Odometry heading in radians since the last reset."
    )
    vx: float = field("float", "Measured forward speed in m/s.")
    vy: float = field("float", "Measured sideways speed in m/s (positive to the left).")
    omega: float = field("float", "Measured turn rate in rad/s.")
    des_vx: float = field("float", "Commanded forward speed in m/s.")
    des_vy: float = field("float", "Commanded sideways speed in m/s (positive to the left).")
    des_omega: float = field("float", "Commanded turn rate in rad/s.")
    controller: int = field(
        "uint32",
        "Instance serial of the interface that holds control; motion commands from other senders "
        "are ignored.",
    )
    controller_thread_name: str = field(
        "string",
        "Thread name of the current controller, for diagnostics only (several threads may share "
        "one interface instance).",
        length=64,
    )

    class SetMotorStateMessage(Message):
        """Switch the drive on or off."""

        motor_state: int = field("uint32", "Requested state; one of the MOTOR_* constants.")

    class AcquireControlMessage(Message):
        """Make the sender the controller of the drive. Take control only when you must."""

        controller: int = ref()
        controller_thread_name: str = ref()

    class ResetOdometryMessage(Message):
        """Set path length, position and heading of the odometry to zero."""

    class SetOdometryMessage(Message):
        """Overwrite the odometry position and heading."""

        x: float = field("float", "New odometry X position in metres.")
        y: float = field("float", "New odometry Y position in metres.")
        odometry_orientation: float = field("float", "New odometry heading in radians.")

    class DriveRPMMessage(Message):
        """Set the wheel speeds directly; meant for debugging the drive."""

        front_right: float = field("float", "Front right wheel speed in RPM.")
        front_left: float = field("float", "Front left wheel speed in RPM.")
        rear: float = field("float", "Rear wheel speed in RPM.")

    class GotoMessage(Message):
        """Move to a pose given relative to the robot; a driver may execute it as a
        TransRotMessage.
        """

        x: float = field("float", "Forward offset of the goal in metres.")
        y: float = field("float", "Leftward offset of the goal in metres.")
        phi: float = field("float", "Heading change at the goal in radians.")
        time_sec: float = field("float", "Seconds allowed for reaching the goal.")

    class TransMessage(Message):
        """Drive with the given planar velocity, without turning."""

        vx: float = field("float", "Forward speed in m/s.")
        vy: float = field("float", "Sideways speed in m/s (positive to the left).")

    class RotMessage(Message):
        """Turn on the spot at the given rate."""

        omega: float = field("float", "Turn rate in rad/s.")

    class TransRotMessage(Message):
        """Drive and turn at once. The two motions are superimposed, so the robot follows an arc;
        use LinTransRotMessage to keep a straight line.
        """

        vx: float = field("float", "Forward speed in m/s.")
        vy: float = field("float", "Sideways speed in m/s (positive to the left).")
        omega: float = field("float", "Turn rate in rad/s.")

    class OrbitMessage(Message):
        """Circle around a point at a given angular speed, keeping the robot's heading fixed."""

        px: float = field("float", "X of the centre point in metres.")
        py: float = field("float", "Y of the centre point in metres.")
        omega: float = field("float", "Angular speed around the centre in rad/s.")

    class LinTransRotMessage(Message):
        """Follow a straight line at the given velocity while turning."""

        vx: float = field("float", "Forward speed along the line in m/s.")
        vy: float = field("float", "Sideways speed along the line in m/s.")
        omega: float = field("float", "Turn rate in rad/s.")
