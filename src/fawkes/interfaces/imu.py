"""IMUInterface: readings of an inertial measurement unit."""

from __future__ import annotations

from fawkes.interface import Interface, field

__all__ = ["IMUInterface"]


class IMUInterface(Interface):
    """Orientation, turn rates and accelerations from an inertial measurement unit, laid out like
    ROS sensor_msgs/Imu.

    Units are m/s^2 and rad/s. Each quantity has a 3x3 covariance: all zeros means unknown; -1 in
    its first element means the quantity is not measured and must be ignored.
    """

    frame: str = field("string", "Name of the coordinate frame of the sensor.", length=32)
    orientation: tuple[float, ...] = field(
        "float", "Orientation as a unit quaternion (x, y, z, w).", length=4
    )
    orientation_covariance: tuple[float, ...] = field(
        "double", "Covariance of the orientation about x, y, z, row by row.", length=9
    )
    angular_velocity: tuple[float, ...] = field("float", "Turn rates (x, y, z) in rad/s.", length=3)
    angular_velocity_covariance: tuple[float, ...] = field(
        "double", "Covariance of the turn rates, row by row.", length=9
    )
    linear_acceleration: tuple[float, ...] = field(
        "float", "Accelerations (x, y, z) in m/s^2.", length=3
    )
    linear_acceleration_covariance: tuple[float, ...] = field(
        "double", "Covariance of the accelerations, row by row.", length=9
    )
