"""SpeechSynthInterface: text to speech output."""

from __future__ import annotations

from fawkes.interface import Interface, Message, field, ref

__all__ = ["SpeechSynthInterface"]


class SpeechSynthInterface(Interface):
    """Text-to-speech output. Each SayMessage is spoken in turn, in the order received."""

    text: str = field("string", "The text spoken last (or now).", length=1024)
    msgid: int = field("uint32", "ID of the SayMessage being spoken, or 0 when silent.")
    final: bool = field("bool", "True once the text has been spoken completely.")
    duration: float = field(
        "float", "Seconds the whole current text takes to speak (not what is left), -1 if unknown."
    )

    class SayMessage(Message):
        """Speak a text."""

        text: str = ref()
