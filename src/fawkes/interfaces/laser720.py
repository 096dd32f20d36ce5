"""Laser720Interface: one scan of a 720-beam range finder."""

from __future__ import annotations

from fawkes.interface import Interface, field

__all__ = ["Laser720Interface"]


class Laser720Interface(Interface):
    """A laser range scan of 720 beams. Beams are half a degree apart."""

    frame: str = field("string", "Name of the coordinate frame of the scanner.", length=32)
    distances: tuple[float, ...] = field(
        "float", "Measured range of each beam in metres, in angle order.", length=720
    )
    clockwise_angle: bool = field("bool", "True if the beam angle increases clockwise.")
