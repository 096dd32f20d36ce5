"""JoystickInterface: axes and buttons of a joystick, and force feedback."""

from __future__ import annotations

from enum import IntEnum
from typing import ClassVar

from fawkes.interface import Interface, Message, constant, field

__all__ = ["JoystickInterface"]


class JoystickInterface(Interface):
    """A joystick or gamepad: up to eight axis values in -1.0..1.0, up to 32 buttons as bits, and
    force-feedback effects.
    """

    BUTTON_1: ClassVar[int] = constant("uint32", 1, "Bit of button 1 in pressed_buttons.")
    BUTTON_2: ClassVar[int] = constant("uint32", 2, "Bit of button 2 in pressed_buttons.")
    BUTTON_3: ClassVar[int] = constant("uint32", 4, "Bit of button 3 in pressed_buttons.")
    BUTTON_4: ClassVar[int] = constant("uint32", 8, "Bit of button 4 in pressed_buttons.")
    BUTTON_5: ClassVar[int] = constant("uint32", 16, "Bit of button 5 in pressed_buttons.")
    BUTTON_6: ClassVar[int] = constant("uint32", 32, "Bit of button 6 in pressed_buttons.")
    BUTTON_7: ClassVar[int] = constant("uint32", 64, "Bit of button 7 in pressed_buttons.")
    BUTTON_8: ClassVar[int] = constant("uint32", 128, "Bit of button 8 in pressed_buttons.")
    BUTTON_9: ClassVar[int] = constant("uint32", 256, "Bit of button 9 in pressed_buttons.")
    BUTTON_10: ClassVar[int] = constant("uint32", 512, "Bit of button 10 in pressed_buttons.")
    BUTTON_11: ClassVar[int] = constant("uint32", 1024, "Bit of button 11 in pressed_buttons.")
    BUTTON_12: ClassVar[int] = constant("uint32", 2048, "Bit of button 12 in pressed_buttons.")
    BUTTON_13: ClassVar[int] = constant("uint32", 4096, "Bit of button 13 in pressed_buttons.")
    BUTTON_14: ClassVar[int] = constant("uint32", 8192, "Bit of button 14 in pressed_buttons.")
    BUTTON_15: ClassVar[int] = constant("uint32", 16384, "Bit of button 15 in pressed_buttons.")
    BUTTON_16: ClassVar[int] = constant("uint32", 32768, "Bit of button 16 in pressed_buttons.")
    BUTTON_17: ClassVar[int] = constant("uint32", 65536, "Bit of button 17 in pressed_buttons.")
    BUTTON_18: ClassVar[int] = constant("uint32", 131072, "Bit of button 18 in pressed_buttons.")
    BUTTON_19: ClassVar[int] = constant("uint32", 262144, "Bit of button 19 in pressed_buttons.")
    BUTTON_20: ClassVar[int] = constant("uint32", 524288, "Bit of button 20 in pressed_buttons.")
    BUTTON_21: ClassVar[int] = constant("uint32", 1048576, "Bit of button 21 in pressed_buttons.")
    BUTTON_22: ClassVar[int] = constant("uint32", 2097152, "Bit of button 22 in pressed_buttons.")
    BUTTON_23: ClassVar[int] = constant("uint32", 4194304, "Bit of button 23 in pressed_buttons.")
    BUTTON_24: ClassVar[int] = constant("uint32", 8388608, "Bit of button 24 in pressed_buttons.")
    BUTTON_25: ClassVar[int] = constant("uint32", 16777216, "Bit of button 25 in pressed_buttons.")
    BUTTON_26: ClassVar[int] = constant("uint32", 33554432, "Bit of button 26 in pressed_buttons.")
    BUTTON_27: ClassVar[int] = constant("uint32", 67108864, "Bit of button 27 in pressed_buttons.")
    BUTTON_28: ClassVar[int] = constant("uint32", 134217728, "Bit of button 28 in pressed_buttons.")
    BUTTON_29: ClassVar[int] = constant("uint32", 268435456, "Bit of button 29 in pressed_buttons.")
    BUTTON_30: ClassVar[int] = constant("uint32", 536870912, "Bit of button 30 in pressed_buttons.")
    BUTTON_31: ClassVar[int] = constant(
        "uint32", 1073741824, "Bit of button 31 in pressed_buttons."
    )
    BUTTON_32: ClassVar[int] = constant(
        "uint32", 2147483648, "Bit of button 32 in pressed_buttons."
    )
    JFF_RUMBLE: ClassVar[int] = constant("uint8", 1, "Rumble effect.")
    JFF_PERIODIC: ClassVar[int] = constant("uint8", 2, "Periodic force effect.")
    JFF_RAMP: ClassVar[int] = constant("uint8", 4, "Force that ramps up or down.")
    JFF_SPRING: ClassVar[int] = constant("uint8", 8, "Spring effect.")
    JFF_FRICTION: ClassVar[int] = constant("uint8", 16, "Friction effect.")
    JFF_DAMPER: ClassVar[int] = constant("uint8", 32, "Damper effect.")
    JFF_INERTIA: ClassVar[int] = constant("uint8", 64, "Inertia effect.")
    JFF_CONSTANT: ClassVar[int] = constant("uint8", 128, "Constant force effect.")

    class Direction(IntEnum):
        """Direction of a force-feedback effect."""

        #: Towards the user.
        DIRECTION_DOWN = 0
        #: To the left.
        DIRECTION_LEFT = 16384
        #: Away from the user.
        DIRECTION_UP = 32768
        #: To the right.
        DIRECTION_RIGHT = 49152

    num_axes: int = field("byte", "Number of axes the device has.")
    num_buttons: int = field("byte", "Number of buttons the device has.")
    supported_ff_effects: int = field(
        "byte", "Force-feedback effects the device offers: JFF_* bits."
    )
    pressed_buttons: int = field("uint32", "Buttons held down: BUTTON_* bits.")
    axis: tuple[float, ...] = field("float", "Axis values in -1.0..1.0.", length=8)
    ff_effects: int = field("uint8", "Effects playing now: JFF_* bits, 0 for none.")

    class StartRumbleMessage(Message):
        """Start a rumble effect."""

        length: int = field("uint16", "Duration in ms; 0 plays until stopped.")
        delay: int = field("uint16", "Wait in ms before the effect begins.")
        direction: JoystickInterface.Direction = field("Direction", "Direction of the effect.")
        strong_magnitude: int = field("uint16", "Strength of the heavy motor.")
        weak_magnitude: int = field("uint16", "Strength of the light motor.")

    class StopRumbleMessage(Message):
        """Stop the rumble effect."""

    class StopAllMessage(Message):
        """Stop every running effect."""
