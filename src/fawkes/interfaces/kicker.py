"""KickerInterface: a soccer robot's kicking device."""

from __future__ import annotations

from enum import IntEnum

from fawkes.interface import Interface, Message, field

__all__ = ["KickerInterface"]


class KickerInterface(Interface):
    """A kicker with left, centre and right kicking units, kick counters and a ball guidance arm."""

    class GuideBallSideEnum(IntEnum):
        """Side on which the ball guidance arm is raised."""

        #: Raise the left arm.
        GUIDE_BALL_LEFT = 0
        #: Raise the right arm.
        GUIDE_BALL_RIGHT = 1

    num_kicks_left: int = field("int32", "Kicks done by the left unit.")
    num_kicks_center: int = field("int32", "Kicks done by the centre unit.")
    num_kicks_right: int = field("int32", "Kicks done by the right unit.")
    guide_ball_side: GuideBallSideEnum = field(
        "GuideBallSideEnum", "Side whose guidance arm is raised."
    )
    current_intensity: int = field("uint32", "Kick strength currently set.")

    class KickMessage(Message):
        """Kick with the chosen units and strength."""

        left: bool = field("bool", "True to fire the left unit.")
        center: bool = field("bool", "True to fire the centre unit.")
        right: bool = field("bool", "True to fire the right unit.")
        intensity: int = field("uint32", "Kick strength, 0 to 255.")

    class ResetCounterMessage(Message):
        """Set the kick counters to zero."""

    class GuideBallMessage(Message):
        """Raise the guidance arm on one side."""

        guide_ball_side: KickerInterface.GuideBallSideEnum = field(
            "GuideBallSideEnum", "Side to raise."
        )
