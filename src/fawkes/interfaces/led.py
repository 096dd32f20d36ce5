"""LedInterface: a dimmable light."""

from __future__ import annotations

from typing import ClassVar

from fawkes.interface import Interface, Message, constant, field, ref

__all__ = ["LedInterface"]


class LedInterface(Interface):
    """A light with an intensity from 0.0 (off) to 1.0 (full); lights that cannot dim know only
    these two values.
    """

    ON: ClassVar[float] = constant("float", 1.0, "Full intensity.")
    OFF: ClassVar[float] = constant("float", 0.0, "Dark.")

    intensity: float = field("float", "Current intensity, 0.0 to 1.0.")

    class SetIntensityMessage(Message):
        """Fade to a new intensity."""

        time_sec: float = field("float", "Seconds the fade may take.")
        intensity: float = ref()

    class TurnOnMessage(Message):
        """Switch to full intensity now."""

    class TurnOffMessage(Message):
        """Switch off now."""
