"""Position3DInterface: a pose in 3D space with its uncertainty."""

from __future__ import annotations

from fawkes.interface import Interface, field

__all__ = ["Position3DInterface"]


class Position3DInterface(Interface):
    """A 3D pose (translation and rotation) in a named coordinate frame."""

    frame: str = field("string", "Name of the coordinate frame the pose is given in.", length=32)
    visibility_history: int = field(
        "int32",
        "Count of consecutive sightings: positive while the object is seen, negative (its "
        "magnitude counting misses) while it is not; 0 only before the first update.",
    )
    rotation: tuple[float, ...] = field(
        "double", "Orientation as a unit quaternion (x, y, z, w).", length=4
    )
    translation: tuple[float, ...] = field(
        "double", "Position (x, y, z) in metres relative to the frame origin.", length=3
    )
    covariance: tuple[float, ...] = field(
        "double",
        "6x6 pose covariance, row by row, over x, y, z and the rotations about the fixed X, Y and "
        "Z axes.",
        length=36,
    )
