"""The demo's speech plugin: SayMessages are spoken (logged) in turn, each for its duration."""

from __future__ import annotations

from typing import Any

from fawkes.interfaces import SpeechSynthInterface
from fawkes.plugins.speech import SpeechPlugin
from fawkes.testing import Harness


def test_texts_are_spoken_in_order_for_their_duration() -> None:
    cfg = {"/speech/seconds_per_char": 0.1, "/speech/min_duration": 0.5}
    with Harness(SpeechPlugin, tick=0.1, config=cfg) as h:
        logged: list[str] = []
        h.app.logger.add_listener(lambda r: logged.append(r.message))
        speech: Any = h.reader("SpeechSynthInterface::Speech")
        first = h.send(speech, SpeechSynthInterface.SayMessage(text="hello there"))  # 1.1 s
        second = h.send(speech, SpeechSynthInterface.SayMessage(text="hi"))  # 0.5 s (minimum)
        h.step()
        speech.read()
        assert (speech.text, speech.msgid, speech.final) == ("hello there", first, False)
        assert abs(speech.duration - 1.1) < 1e-6
        h.step(10)
        speech.read()
        assert speech.msgid == first and not speech.final
        h.step(2)
        speech.read()
        assert (speech.text, speech.msgid, speech.final) == ("hi", second, False)
        h.step(5)
        speech.read()
        assert speech.final and speech.msgid == second
        assert h.thread("SpeechThread").spoken == ["hello there", "hi"]  # type: ignore[attr-defined]
        assert [m for m in logged if m.startswith("says")] == ['says: "hello there"', 'says: "hi"']
