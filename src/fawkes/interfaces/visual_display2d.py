"""VisualDisplay2DInterface: drawing shapes on a 2D debug display."""

from __future__ import annotations

from enum import IntEnum

from fawkes.interface import Interface, Message, field

__all__ = ["VisualDisplay2DInterface"]


class VisualDisplay2DInterface(Interface):
    """A 2D drawing service for debugging views; components should work without it.

    Each Add* message adds a shape that stays until deleted; the message ID becomes the shape's ID
    for DeleteObjectMessage. DeleteAllMessage removes the sender's own shapes only. Lengths are in
    metres, angles in radians, colours RGBA bytes.
    """

    class LineStyle(IntEnum):
        """How outlines are drawn."""

        #: Continuous.
        LS_SOLID = 0
        #: Dashes.
        LS_DASHED = 1
        #: Dots.
        LS_DOTTED = 2
        #: Dashes and dots alternating.
        LS_DASH_DOTTED = 3

    class Anchor(IntEnum):
        """Point of a text's bounding box that is placed at the given position (its alignment)."""

        #: Middle of the box.
        CENTERED = 0
        #: Middle of the top edge.
        NORTH = 1
        #: Middle of the right edge.
        EAST = 2
        #: Middle of the bottom edge.
        SOUTH = 3
        #: Middle of the left edge.
        WEST = 4
        #: Top right corner.
        NORTH_EAST = 5
        #: Bottom right corner.
        SOUTH_EAST = 6
        #: Bottom left corner.
        SOUTH_WEST = 7
        #: Top left corner.
        NORTH_WEST = 8

    counter: int = field("uint32", "Counter maintained by the display.")

    class AddCartLineMessage(Message):
        """Draw a line between two points given in cartesian coordinates."""

        x: tuple[float, ...] = field("float", "X of the two end points.", length=2)
        y: tuple[float, ...] = field("float", "Y of the two end points.", length=2)
        style: VisualDisplay2DInterface.LineStyle = field("LineStyle", "Line style.")
        color: tuple[int, ...] = field(
            "byte", "Colour as red, green, blue and alpha bytes.", length=4
        )

    class AddCartCircleMessage(Message):
        """Draw a circle given by its centre and radius."""

        x: float = field("float", "X of the centre.")
        y: float = field("float", "Y of the centre.")
        radius: float = field("float", "Radius.")
        style: VisualDisplay2DInterface.LineStyle = field("LineStyle", "Line style.")
        color: tuple[int, ...] = field(
            "byte", "Colour as red, green, blue and alpha bytes.", length=4
        )

    class AddCartRectMessage(Message):
        """Draw a rectangle given by its lower right corner, width and height (growing along the
        axes of the Fawkes frame).
        """

        x: float = field("float", "X of the lower right corner.")
        y: float = field("float", "Y of the lower right corner.")
        width: float = field("float", "Width.")
        height: float = field("float", "Height.")
        style: VisualDisplay2DInterface.LineStyle = field("LineStyle", "Line style.")
        color: tuple[int, ...] = field(
            "byte", "Colour as red, green, blue and alpha bytes.", length=4
        )

    class AddCartTextMessage(Message):
        """Write a text at a point."""

        x: float = field("float", "X of the reference point.")
        y: float = field("float", "Y of the reference point.")
        text: str = field("string", "The text to show.", length=128)
        anchor: VisualDisplay2DInterface.Anchor = field(
            "Anchor", "Which point of the text sits on the reference point."
        )
        size: float = field("float", "Text height in metres.")
        color: tuple[int, ...] = field(
            "byte", "Colour as red, green, blue and alpha bytes.", length=4
        )

    class DeleteObjectMessage(Message):
        """Remove one shape; only its sender may remove it."""

        object_id: int = field("uint32", "ID of the shape: the ID of the message that added it.")

    class DeleteAllMessage(Message):
        """Remove every shape the sender added."""
