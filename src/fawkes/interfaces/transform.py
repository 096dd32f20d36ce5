"""TransformInterface: one coordinate transform between two frames."""

from __future__ import annotations

from fawkes.interface import Interface, field

__all__ = ["TransformInterface"]


class TransformInterface(Interface):
    """A transform from a parent frame to a child frame, in the spirit of ROS tf; the transform
    library reads and writes these.

    Set the timestamp to the time the underlying data was measured, not the time of writing.
    """

    frame: str = field(
        "string", "Name of the parent frame, in which the transform is expressed.", length=64
    )
    child_frame: str = field(
        "string", "Name of the child frame, whose origin the transform places.", length=64
    )
    static_transform: bool = field("bool", "True if the transform never changes.")
    translation: tuple[float, ...] = field(
        "double", "Translation (x, y, z) of the child origin in the parent frame.", length=3
    )
    rotation: tuple[float, ...] = field(
        "double", "Rotation of the child frame as a unit quaternion (x, y, z, w).", length=4
    )
