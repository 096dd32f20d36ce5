"""Built-in skills ``wait(seconds=…)`` and ``say(text=…)``."""

from __future__ import annotations

import math
from typing import Any

from fawkes.errors import NoWritingInstanceError
from fawkes.skiller.hsm import Skill, T, on_init

__all__ = ["SPEECH_ID", "Say", "Wait"]

SPEECH_ID = "Speech"
"""The id of the ``SpeechSynthInterface`` the ``say`` skill talks to (writer: ``speech``)."""


class Wait(Skill):
    """Wait until ``seconds`` of clock time have passed, then succeed."""

    name = "wait"
    states = ["WAITING"]

    def setup(self, seconds: float) -> None:
        if not math.isfinite(seconds) or seconds < 0:
            self.fail(f"seconds must be a finite number >= 0, got {seconds}")
        self.seconds = seconds

    def time_is_up(self) -> bool:
        return self.time_in_state() >= self.seconds

    transitions = [T("WAITING", "FINAL", cond=time_is_up, desc="time is up")]


class Say(Skill):
    """Say ``text`` through ``SpeechSynthInterface::Speech``; succeed when it was spoken.

    With ``wait=False`` it succeeds as soon as the speech synthesis took the text.
    """

    name = "say"
    states = ["SPEAK", "SPEAKING"]

    def setup(self, text: str, wait: bool = True) -> None:
        self.text = text
        self.wait = wait
        self.msgid = 0

    @on_init("SPEAK")
    def send(self) -> None:
        speech: Any = self.reader("SpeechSynthInterface", SPEECH_ID)
        try:
            self.msgid = speech.msgq_enqueue(speech.create_message("SayMessage", text=self.text))
        except NoWritingInstanceError:
            self.fail(f"nobody speaks: SpeechSynthInterface::{SPEECH_ID} has no writer")

    def taken(self) -> bool:
        speech: Any = self.reader("SpeechSynthInterface", SPEECH_ID)
        return bool(speech.msgid == self.msgid) and (speech.final or not self.wait)

    transitions = [
        T("SPEAK", "SPEAKING", cond=True),
        T("SPEAKING", "FINAL", cond=taken, desc="spoken"),
        T("SPEAKING", "FAILED", timeout=60.0, desc="the speech synthesis did not finish in 60 s"),
    ]
