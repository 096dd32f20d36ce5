"""Laser360Interface: one scan of a 360-beam range finder."""

from __future__ import annotations

from fawkes.interface import Interface, field

__all__ = ["Laser360Interface"]


class Laser360Interface(Interface):
    """A laser range scan of 360 beams. Beams are 1 degree apart; beam 0 points forward (along +X),
    and clockwise_angle gives the direction in which the angle increases.
    """

    frame: str = field("string", "Name of the coordinate frame of the scanner.", length=32)
    distances: tuple[float, ...] = field(
        "float", "Measured range of each beam in metres, in angle order.", length=360
    )
    clockwise_angle: bool = field("bool", "True if the beam angle increases clockwise.")
