"""Built-in skills of the demo robot on ``NavigatorInterface::Navigator``: goto, relgoto, stop.

Each sends one command, then watches the navigator's ``msgid`` / ``final`` / ``error_code``:
FINAL when it reports the command done without error, FAILED with an error naming the
navigator's error code otherwise (or when there is no navigator). A skill reset while the
robot still moves (a new skill string, StopExec) sends ``StopMessage`` for its command.
"""

from __future__ import annotations

import math
from typing import Any

from fawkes.errors import NoWritingInstanceError
from fawkes.interface.message import Message
from fawkes.skiller.hsm import Skill, T, on_exit, on_init, on_loop

__all__ = ["NAVIGATOR_ID", "Goto", "NavigatorSkill", "RelGoto", "Stop", "error_names"]

NAVIGATOR_ID = "Navigator"
"""The id of the navigator's interface."""


def error_names(code: int, cls: object) -> str:
    """The ``ERROR_*`` constants of ``cls`` or-ed into ``code``: ``"ERROR_OBSTRUCTION"``."""
    names = [
        n
        for n in dir(cls)
        if n.startswith("ERROR_")
        and n != "ERROR_NONE"
        and isinstance(getattr(cls, n), int)
        and getattr(cls, n) & code
    ]
    return "|".join(sorted(names)) or str(code)


class NavigatorSkill(Skill):
    """Common part: send :meth:`command` in SEND, then wait in MOVING for the outcome."""

    msgid = 0
    acked = False

    def nav(self) -> Any:
        """The navigator's interface, by type name (a registered C++ definition wins)."""
        return self.reader("NavigatorInterface", NAVIGATOR_ID)

    def command(self) -> Message:
        """The message to send (subclasses)."""
        msg: Message = self.nav().create_message("StopMessage")
        return msg

    def ours(self) -> bool:
        return bool(self.nav().msgid == self.msgid)

    @on_init("SEND")
    def send(self) -> None:
        try:
            self.msgid = self.nav().msgq_enqueue(self.command())
        except NoWritingInstanceError:
            self.fail(f"no navigator: NavigatorInterface::{NAVIGATOR_ID} has no writer")

    def arrived(self) -> bool:
        nav = self.nav()
        return self.ours() and bool(nav.final) and nav.error_code == 0

    def nav_failed(self) -> bool:
        nav = self.nav()
        if self.ours() and nav.final and nav.error_code != 0:
            code = int(nav.error_code)
            self.error = f"the navigator failed: {error_names(code, type(nav))} (error code {code})"
            return True
        return False

    def navigator_gone(self) -> bool:
        return not self.nav().has_writer()

    @on_loop("MOVING")
    def watch(self) -> None:
        if self.ours():
            self.acked = True

    def taken_over(self) -> bool:
        return self.acked and not self.ours()

    def not_taken(self) -> bool:
        return not self.acked and not self.ours() and self.time_in_state() >= 5.0

    @on_exit("MOVING")
    def stop_unfinished(self) -> None:
        nav = self.nav()
        if self.ours() and not nav.final and nav.has_writer():
            nav.msgq_enqueue(nav.create_message("StopMessage", msgid=self.msgid))

    transitions = [
        T("SEND", "MOVING", cond=True, desc="sent"),
        T("MOVING", "FINAL", cond=arrived, desc="arrived"),
        T("MOVING", "FAILED", cond=nav_failed, desc="navigator error"),
        T("MOVING", "FAILED", cond=navigator_gone, desc="the navigator is gone"),
        T("MOVING", "FAILED", cond=taken_over, desc="another command took over the navigator"),
        T("MOVING", "FAILED", cond=not_taken, desc="the navigator did not take the command in 5 s"),
    ]


class Goto(NavigatorSkill):
    """Drive to ``(x, y)`` with heading ``ori`` in the map frame, or to the map's ``place``.

    ``ori`` left out (NaN) means any heading.
    """

    name = "goto"
    states = ["SEND", "MOVING"]

    def setup(
        self, x: float = math.nan, y: float = math.nan, ori: float = math.nan, place: str = ""
    ) -> None:
        if not place and not (math.isfinite(x) and math.isfinite(y)):
            self.fail("goto needs finite x and y (map frame), or place")
        self.x, self.y, self.ori, self.place = x, y, ori, place

    def command(self) -> Message:
        if self.place:
            place: Message = self.nav().create_message("PlaceGotoMessage", place=self.place)
            return place
        goal: Message = self.nav().create_message(
            "CartesianGotoWithFrameMessage",
            x=self.x,
            y=self.y,
            orientation=self.ori,
            target_frame="map",
        )
        return goal


class RelGoto(NavigatorSkill):
    """Drive ``x`` metres forward and ``y`` metres to the left of the robot (its frame)."""

    name = "relgoto"
    states = ["SEND", "MOVING"]

    def setup(self, x: float, y: float, ori: float = math.nan) -> None:
        self.x, self.y, self.ori = x, y, ori

    def command(self) -> Message:
        goal: Message = self.nav().create_message(
            "CartesianGotoWithFrameMessage",
            x=self.x,
            y=self.y,
            orientation=self.ori,
            target_frame="base_link",
        )
        return goal


class Stop(NavigatorSkill):
    """Stop the robot (``StopMessage``); final when the navigator reports it."""

    name = "stop"
    states = ["SEND", "MOVING"]
