"""SpeechRecognitionInterface: results of a speech recogniser."""

from __future__ import annotations

from fawkes.interface import Interface, Message, field, ref

__all__ = ["SpeechRecognitionInterface"]


class SpeechRecognitionInterface(Interface):
    """Speech recognition: the last text understood, and switching it on or off."""

    text: str = field("string", "The text recognised last.", length=1024)
    counter: int = field("uint32", "Increases with every newly recognised text.")
    processing: bool = field("bool", "True while the recogniser is working on input.")
    enabled: bool = field("bool", "True while recognition is switched on.")

    class ResetMessage(Message):
        """Discard the recognised text and start afresh."""

    class SetEnabledMessage(Message):
        """Switch recognition on or off."""

        enabled: bool = ref()
