"""LocalizationInterface: status of and commands to a self-localisation component."""

from __future__ import annotations

from fawkes.interface import Interface, Message, field

__all__ = ["LocalizationInterface"]


class LocalizationInterface(Interface):
    """Self-localisation status and commands. The estimated pose itself is published in a
    Position3DInterface.
    """

    map: str = field("string", "Name of the map in use.", length=64)

    class SetInitialPoseMessage(Message):
        """Suggest a starting pose to the localisation (as ROS' initialpose); writers may ignore
        it.
        """

        frame: str = field("string", "Name of the frame the pose is given in.", length=32)
        rotation: tuple[float, ...] = field(
            "double", "Orientation as a unit quaternion (x, y, z, w).", length=4
        )
        translation: tuple[float, ...] = field(
            "double", "Position (x, y, z) in metres in the frame.", length=3
        )
        covariance: tuple[float, ...] = field(
            "double",
            "6x6 pose covariance, row by row, over x, y, z and the rotations about the fixed X, Y "
            "and Z axes.",
            length=36,
        )
