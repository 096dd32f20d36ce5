"""BatteryInterface: battery readings and power commands."""

from __future__ import annotations

from fawkes.interface import Interface, Message, field

__all__ = ["BatteryInterface"]


class BatteryInterface(Interface):
    """Readings of the robot's battery, and messages to press its button or sleep."""

    current: int = field("uint32", "Current drawn in mA.")
    voltage: int = field("uint32", "Voltage in mV.")
    temperature: int = field("uint32", "Temperature in degrees Celsius.")
    absolute_soc: float = field("float", "Absolute state of charge in percent.")
    relative_soc: float = field("float", "Relative state of charge in percent.")

    class PushButtonMessage(Message):
        """Press the battery's power button."""

    class SleepMessage(Message):
        """Put the battery electronics to sleep."""
