"""SwitchInterface: a switch or button, and commands to set it."""

from __future__ import annotations

from fawkes.interface import Interface, Message, field, ref

__all__ = ["SwitchInterface"]


class SwitchInterface(Interface):
    """State of a switch or button, with timing and click counters; switches settable by software
    accept the messages.
    """

    enabled: bool = field("bool", "True while the switch is on.")
    value: float = field("float", "For switches with more than two states: the current level.")
    history: float = field(
        "float",
        "Seconds the switch has kept its state: positive while on, negative while off, 0 right "
        "after start-up.",
    )
    short_activations: int = field("uint32", "Number of short presses in a row (optional).")
    long_activations: int = field("uint32", "Number of long presses in a row (optional).")
    activation_count: int = field("uint32", "Increases with every press, short or long.")

    class SetMessage(Message):
        """Set state and level of the switch."""

        enabled: bool = ref()
        value: float = ref()

    class EnableSwitchMessage(Message):
        """Turn the switch on."""

    class DisableSwitchMessage(Message):
        """Turn the switch off."""

    class EnableDurationMessage(Message):
        """Turn the switch on for a while, optionally at a level; not every writer supports it."""

        duration: float = field("float", "How long to stay on, in seconds.")
        value: float = ref()
