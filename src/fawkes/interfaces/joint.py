"""JointInterface: the state of one joint."""

from __future__ import annotations

from fawkes.interface import Interface, field

__all__ = ["JointInterface"]


class JointInterface(Interface):
    """Position and velocity of one revolute joint."""

    position: float = field("float", "Joint angle in radians.")
    velocity: float = field("float", "Joint speed in rad/s.")
