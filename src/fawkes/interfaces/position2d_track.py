"""Position2DTrackInterface: a history of 2D positions of one tracked object."""

from __future__ import annotations

from fawkes.interface import Interface, field

__all__ = ["Position2DTrackInterface"]


class Position2DTrackInterface(Interface):
    """A track of up to 30 planar positions, oldest first."""

    track_x_positions: tuple[float, ...] = field(
        "float", "X of each track point, oldest first.", length=30
    )
    track_y_positions: tuple[float, ...] = field(
        "float", "Y of each track point, oldest first.", length=30
    )
    track_timestamps: tuple[int, ...] = field(
        "int32", "Time of each track point, oldest first.", length=30
    )
    length: int = field("uint32", "Number of valid track points (from index 0).")
    track_id: int = field("uint32", "Identifier of the track.")
