"""``AgentThread``: a patrol at the THINK hook.

Waypoints come from ``/demo/agent/waypoints``, a list of strings, each either ``"x,y"`` /
``"x,y,ori"`` (map frame, metres and radians) or the name of a place of the map
(``"kitchen"``). The agent sends the current waypoint to ``NavigatorInterface::Navigator``
(``CartesianGotoWithFrameMessage`` in frame ``map``, or ``PlaceGotoMessage``), waits until the
navigator reports that command ``final``, logs the arrival (or the failure and its error
code), waits ``/demo/agent/dwell`` seconds and goes on with the next waypoint, starting over
after the last one if ``/demo/agent/loop`` is true.

If someone else commands the navigator meanwhile (another ``msgid``, e.g. a goal clicked in
the web view or a StopMessage), the agent steps back: it waits until that command is final,
then ``/demo/agent/resume_after`` seconds more, and sends its current waypoint again.
``SwitchInterface::Agent`` (``enabled``) shows whether the agent patrols; Enable/Disable
switch messages start and pause it (pausing stops the running goal).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    WakeupHook,
)
from fawkes.core import Thread
from fawkes.errors import NoWritingInstanceError
from fawkes.plugins._demo.settings import (
    AGENT_ID,
    NAVIGATOR_ID,
    cfg_bool,
    cfg_float,
    open_reader,
    open_writer,
    parse_pose,
)

__all__ = ["DEFAULT_WAYPOINTS", "AgentThread", "Waypoint", "parse_waypoints"]

DEFAULT_WAYPOINTS = ("kitchen", "workshop", "office_south", "meeting_room", "lab", "office_north")
"""The patrol when ``/demo/agent/waypoints`` is not set (places of the office map)."""


@dataclass(frozen=True, slots=True)
class Waypoint:
    """One patrol stop: a pose in the map frame or a named place.

    Attributes:
        text: The config entry it came from.
        place: The place name, or ``""`` for a pose.
        x: Goal X (pose waypoints).
        y: Goal Y (pose waypoints).
        ori: Heading at the goal (pose waypoints).
    """

    text: str
    place: str = ""
    x: float = 0.0
    y: float = 0.0
    ori: float = 0.0


def parse_waypoints(entries: list[str]) -> list[Waypoint]:
    """Parse config entries ``"x,y[,ori]"`` or place names.

    Raises:
        ValueError: For an empty entry or malformed numbers.
    """
    out: list[Waypoint] = []
    for raw in entries:
        text = str(raw).strip()
        if not text:
            raise ValueError("/demo/agent/waypoints: empty entry")
        if "," in text:
            x, y, ori = parse_pose(text)
            out.append(Waypoint(text, "", x, y, ori))
        else:
            out.append(Waypoint(text, place=text))
    return out


class AgentThread(
    Thread, BlockedTimingAspect, BlackBoardAspect, ConfigurableAspect, LoggingAspect, ClockAspect
):
    """Patrols waypoints; records arrivals in :attr:`arrivals` and failures in :attr:`failures`."""

    wakeup_hook = WakeupHook.THINK

    def __init__(self) -> None:
        super().__init__("AgentThread")
        self.waypoints: list[Waypoint] = []
        self.index = 0
        self.arrivals: list[tuple[int, str]] = []
        self.failures: list[tuple[int, str, int]] = []
        self._sent = 0  # msgid of our running command, 0 if none
        self._acked = False
        self._sent_at = 0.0
        self._next_at = 0.0
        self._waiting_foreign = False
        self._done = False

    def init(self) -> None:
        cfg = self.config
        entries = (
            cfg.get_strings("/demo/agent/waypoints", list(DEFAULT_WAYPOINTS))
            if cfg is not None
            else list(DEFAULT_WAYPOINTS)
        )
        self.waypoints = parse_waypoints(list(entries))
        if not self.waypoints:
            raise ValueError("/demo/agent/waypoints is empty: nothing to patrol")
        self.loop_patrol = cfg_bool(cfg, "/demo/agent/loop", True)
        self.dwell = max(0.0, cfg_float(cfg, "/demo/agent/dwell", 1.0))
        self.resume_after = max(0.0, cfg_float(cfg, "/demo/agent/resume_after", 10.0))
        self.nav = open_reader(self.blackboard, "NavigatorInterface", NAVIGATOR_ID)
        self.switch = open_writer(self.blackboard, "SwitchInterface", AGENT_ID)
        self.switch.enabled = cfg_bool(cfg, "/demo/agent/enabled", True)
        self.switch.write()
        self._next_at = self.clock.now().to_float()
        names = ", ".join(w.text for w in self.waypoints)
        self.logger.log_info(self.name, f"patrolling {len(self.waypoints)} waypoints: {names}")

    # ------------------------------------------------------------------ loop

    def loop(self) -> None:
        now = self.clock.now().to_float()
        self._handle_switch()
        nav = self.nav
        nav.read()
        if not self.switch.enabled or self._done:
            return
        if self._sent and not nav.has_writer():
            self.logger.log_warn(self.name, "the navigator is gone; sending the goal again later")
            self._sent = 0
            self._next_at = now + 1.0
            return
        if self._sent == 0:
            if self._waiting_foreign:
                if not nav.final:
                    self._next_at = now + self.resume_after
                    return
                self._waiting_foreign = False
            if now >= self._next_at:
                self._send(now)
            return
        ours = nav.msgid == self._sent and self._matches_dest()
        if not self._acked:
            if ours:
                self._acked = True
            elif now - self._sent_at > 5.0:
                self.logger.log_warn(
                    self.name, "the navigator did not take the goal; sending again"
                )
                self._sent = 0
            return
        if not ours:
            self.logger.log_info(self.name, "another command took over the navigator; waiting")
            self._sent = 0
            self._waiting_foreign = True
            return
        if nav.final:
            self._finished(int(nav.error_code), now)

    def _matches_dest(self) -> bool:
        wp = self.waypoints[self.index]
        if wp.place:
            return True
        nav = self.nav
        return bool(abs(nav.dest_x - wp.x) < 1e-3 and abs(nav.dest_y - wp.y) < 1e-3)

    def _finished(self, error_code: int, now: float) -> None:
        wp = self.waypoints[self.index]
        n = len(self.waypoints)
        if error_code == 0:
            self.arrivals.append((self.index, wp.text))
            nav = self.nav
            self.logger.log_info(
                self.name,
                f"reached waypoint {self.index + 1}/{n} {wp.text!r} at ({nav.x:.2f}, {nav.y:.2f})",
            )
        else:
            self.failures.append((self.index, wp.text, error_code))
            self.logger.log_warn(
                self.name,
                f"waypoint {self.index + 1}/{n} {wp.text!r} failed (error code {error_code}); "
                "going on to the next one",
            )
        self._sent = 0
        self._next_at = now + self.dwell
        self.index += 1
        if self.index >= n:
            self.index = 0
            if not self.loop_patrol:
                self._done = True
                self.logger.log_info(self.name, "patrol complete")

    def _send(self, now: float) -> None:
        nav = self.nav
        wp = self.waypoints[self.index]
        if wp.place:
            msg = nav.create_message("PlaceGotoMessage", place=wp.place)
        else:
            msg = nav.create_message(
                "CartesianGotoWithFrameMessage",
                x=wp.x,
                y=wp.y,
                orientation=wp.ori,
                target_frame="map",
            )
        try:
            self._sent = nav.msgq_enqueue(msg)
        except NoWritingInstanceError:
            self._next_at = now + 1.0  # no navigator yet: try again in a second
            return
        self._acked = False
        self._sent_at = now

    def _handle_switch(self) -> None:
        sw: Any = self.switch
        changed = False
        while True:
            msg: Any = sw.msgq_pop()
            if msg is None:
                break
            kind = msg.type_name()
            if kind in ("EnableSwitchMessage", "DisableSwitchMessage", "SetMessage"):
                enabled = (
                    bool(msg.enabled) if kind == "SetMessage" else kind == "EnableSwitchMessage"
                )
                if enabled != sw.enabled:
                    sw.enabled = enabled
                    changed = True
        if not changed:
            return
        sw.write()
        if sw.enabled:
            self._done = False
            self.logger.log_info(self.name, "patrol resumed")
        else:
            self.logger.log_info(self.name, "patrol paused")
            if self._sent and self._acked:
                try:
                    self.nav.msgq_enqueue(self.nav.create_message("StopMessage", msgid=self._sent))
                except NoWritingInstanceError:
                    pass
            self._sent = 0
        self._waiting_foreign = False
        self._next_at = self.clock.now().to_float()
