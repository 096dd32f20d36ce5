"""``speech``: the demo's speech synthesis — logs and shows what it is told to say.

Writer of ``SpeechSynthInterface::Speech``. Each ``SayMessage`` is "spoken" in turn, in the
order received: the text is logged (``says: "..."``), ``text`` and ``msgid`` show it,
``duration`` is the time it takes (``/speech/seconds_per_char`` times its length, at least
``/speech/min_duration``; clock time), and ``final`` turns true when it is over. The ``say``
skill of the skiller talks to it.
"""

from __future__ import annotations

from collections import deque
from typing import Any, cast

from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    WakeupHook,
)
from fawkes.core import Thread
from fawkes.plugin import Plugin

__all__ = ["SPEECH_ID", "SpeechPlugin", "SpeechThread"]

SPEECH_ID = "Speech"
"""The id of the interface the plugin writes."""


class SpeechThread(
    Thread, BlockedTimingAspect, BlackBoardAspect, ClockAspect, ConfigurableAspect, LoggingAspect
):
    """Speaks (logs) SayMessages one after the other.

    Attributes:
        spoken: Every text spoken so far, in order (for tests and the curious).
    """

    wakeup_hook = WakeupHook.ACT

    def __init__(self) -> None:
        super().__init__("SpeechThread")
        self.spoken: list[str] = []
        self._queue: deque[tuple[int, str]] = deque()
        self._until = 0.0
        self._speaking = False

    def init(self) -> None:
        cfg = self.config
        per_char = cfg.get_float("/speech/seconds_per_char", 0.06) if cfg is not None else 0.06
        minimum = cfg.get_float("/speech/min_duration", 0.5) if cfg is not None else 0.5
        for path, v in (("seconds_per_char", per_char), ("min_duration", minimum)):
            if not (0.0 <= float(v) <= 60.0):
                raise ValueError(f"/speech/{path} must be 0..60 seconds, got {v}")
        self.per_char = float(per_char)
        self.minimum = float(minimum)
        self.iface: Any = cast(
            Any, self.blackboard.open_for_writing("SpeechSynthInterface", SPEECH_ID)
        )
        self.iface.final = True
        self.iface.duration = 0.0
        self.iface.write()

    def finalize(self) -> None:
        self.blackboard.close(self.iface)

    def loop(self) -> None:
        iface = self.iface
        while True:
            msg: Any = iface.msgq_pop()
            if msg is None:
                break
            if msg.type_name() == "SayMessage":
                self._queue.append((msg.id(), str(msg.text)))
        now = self.clock.now().to_float()
        changed = False
        if self._speaking and now >= self._until:
            self._speaking = False
            iface.final = True
            changed = True
        if not self._speaking and self._queue:
            msgid, text = self._queue.popleft()
            duration = max(self.minimum, self.per_char * len(text))
            self.logger.log_info(self.name, f'says: "{text}"')
            self.spoken.append(text)
            iface.text = text
            iface.msgid = msgid
            iface.final = False
            iface.duration = duration
            self._until = now + duration
            self._speaking = True
            changed = True
        if changed:
            iface.write()


class SpeechPlugin(Plugin):
    """Speech synthesis for the demo (logs what it says)."""

    description = "Speech: logs and shows the texts of SpeechSynthInterface::Speech SayMessages"

    def threads(self) -> list[Thread]:
        return [SpeechThread()]
