"""GripperInterface: a simple open/close gripper."""

from __future__ import annotations

from enum import IntEnum

from fawkes.interface import Interface, Message, field

__all__ = ["GripperInterface"]


class GripperInterface(Interface):
    """A gripper that is either open or closed (first used on the Robotino)."""

    class GripperState(IntEnum):
        """Open or closed."""

        #: The jaws are apart.
        OPEN = 0
        #: The jaws are shut.
        CLOSED = 1

    gripper_state: GripperState = field("GripperState", "State the gripper is in.")

    class OpenGripperMessage(Message):
        """Open the gripper."""

    class CloseGripperMessage(Message):
        """Close the gripper."""
