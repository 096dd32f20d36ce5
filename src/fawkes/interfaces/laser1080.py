"""Laser1080Interface: one scan of a 1080-beam range finder."""

from __future__ import annotations

from fawkes.interface import Interface, field

__all__ = ["Laser1080Interface"]


class Laser1080Interface(Interface):
    """A laser range scan of 1080 beams. Beams are a third of a degree apart."""

    frame: str = field("string", "Name of the coordinate frame of the scanner.", length=32)
    distances: tuple[float, ...] = field(
        "float", "Measured range of each beam in metres, in angle order.", length=1080
    )
    clockwise_angle: bool = field("bool", "True if the beam angle increases clockwise.")
