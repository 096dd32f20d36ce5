"""``AgentThread``: a patrol at the THINK hook, a state machine that calls skills (SPEC §19, §21).

Waypoints come from ``/demo/agent/waypoints``, a list of strings, each either ``"x,y"`` /
``"x,y,ori"`` (map frame, metres and radians) or the name of a place of the map
(``"kitchen"``). The agent does not talk to the navigator: it takes exclusive control of
``SkillerInterface::Skiller`` and sends skill strings — ``goto(...)`` for the current
waypoint, ``say(...)`` and ``wait(...)`` at each stop — and reacts to their outcome:

- FINAL: the arrival is logged and recorded, the robot says so (if the ``speech`` plugin runs)
  and dwells ``/demo/agent/dwell`` seconds, then goes on with the next waypoint, starting over
  after the last one if ``/demo/agent/loop`` is true;
- FAILED because there is no navigator: the same waypoint again a second later;
- FAILED because another command took over the navigator (a goal from the web view), or
  another reader took control of the skiller: the agent steps back until that is over, waits
  ``/demo/agent/resume_after`` seconds and sends its waypoint again;
- FAILED otherwise: retried up to ``/demo/agent/retries`` times, then the waypoint is skipped
  (recorded in :attr:`AgentThread.failures` with the navigator's error code, and said).

The behaviour itself is :class:`Patrol`, a :class:`~fawkes.skiller.Skill` state machine the
thread steps once per iteration. ``SwitchInterface::Agent`` (``enabled``) shows whether the
agent patrols; Enable/Disable switch messages start and pause it (pausing stops the running
skill and releases control of the skiller).
"""

from __future__ import annotations

import re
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
    cfg_int,
    open_writer,
    parse_pose,
)
from fawkes.skiller import Skill, SkillContext, SkillRegistry, SkillStatus, T, on_init, on_loop

__all__ = ["DEFAULT_WAYPOINTS", "AgentThread", "Patrol", "Waypoint", "parse_waypoints"]

DEFAULT_WAYPOINTS = ("kitchen", "workshop", "office_south", "meeting_room", "lab", "office_north")
"""The patrol when ``/demo/agent/waypoints`` is not set (places of the office map)."""

S = SkillStatus
_ERROR_CODE = re.compile(r"error code (\d+)")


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

    def skill_string(self) -> str:
        """The ``goto`` call that drives there."""
        if self.place:
            return f"goto(place={self.place!r})"
        return f"goto(x={self.x!r}, y={self.y!r}, ori={self.ori!r})"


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
        elif not text.isidentifier():
            raise ValueError(f"/demo/agent/waypoints: {text!r} is neither 'x,y[,ori]' nor a place")
        else:
            out.append(Waypoint(text, place=text))
    return out


class Patrol(Skill):
    """The agent's behaviour: patrol the waypoints through the skiller (never ends if looping)."""

    name = "patrol"
    states = [
        "ACQUIRE",
        "GOTO",
        "ARRIVED",
        "NEXT",
        "WP_FAILED",
        "RETRY",
        "SKIP",
        "WAIT_NAVIGATOR",
        "STEP_BACK",
        "RESUME",
    ]

    def setup(self, agent: AgentThread) -> None:
        self.agent = agent
        self.sent = 0
        self.text = ""
        self.retries = 0
        self.last_acquire = -1e9

    # ------------------------------------------------------------------ helpers

    def skiller(self) -> Any:
        return self.reader("SkillerInterface", "Skiller")

    def in_control(self) -> bool:
        sk = self.skiller()
        return bool(sk.exclusive_controller == str(sk.serial()))

    def lost_control(self) -> bool:
        return not self.in_control()

    def execute(self, text: str) -> None:
        """Send ``text`` to the skiller (remembering its message id)."""
        self.text = text
        try:
            sk = self.skiller()
            self.sent = sk.msgq_enqueue(sk.create_message("ExecSkillMessage", skill_string=text))
        except NoWritingInstanceError:
            self.sent = 0

    def outcome(self) -> SkillStatus:
        """The skiller's status for our last skill string (RUNNING until it reports it)."""
        sk = self.skiller()
        if not self.sent or sk.msgid != self.sent or sk.skill_string != self.text:
            return S.S_RUNNING
        return S(sk.status)

    def succeeded(self) -> bool:
        return self.outcome() is S.S_FINAL

    def failed_wp(self) -> bool:
        return self.outcome() is S.S_FAILED

    def ended(self) -> bool:
        return self.outcome() in (S.S_FINAL, S.S_FAILED)

    def waypoint(self) -> Waypoint:
        return self.agent.waypoints[self.agent.index]

    def skill_error(self) -> str:
        return str(self.skiller().error)

    # ------------------------------------------------------------------ states

    @on_loop("ACQUIRE")
    def acquire(self) -> None:
        now = self.ctx.now()
        if now - self.last_acquire >= 1.0:
            self.last_acquire = now
            try:
                sk = self.skiller()
                sk.msgq_enqueue(sk.create_message("AcquireControlMessage", steal_control=False))
            except NoWritingInstanceError:
                pass

    @on_init("GOTO")
    def drive(self) -> None:
        self.execute(self.waypoint().skill_string())

    @on_init("ARRIVED")
    def arrived(self) -> None:
        self.retries = 0
        self.agent.arrived()
        self.execute(self.agent.stop_skills(f"reached {self.waypoint().text}"))

    @on_init("NEXT")
    def next_waypoint(self) -> None:
        self.agent.advance()

    def patrol_done(self) -> bool:
        return self.agent.done

    def navigator_missing(self) -> bool:
        err = self.skill_error()
        return "no navigator" in err or "navigator is gone" in err

    def taken_over(self) -> bool:
        return "took over" in self.skill_error() or self.lost_control()

    def can_retry(self) -> bool:
        return self.retries < self.agent.retries

    @on_init("WAIT_NAVIGATOR")
    def warn_navigator(self) -> None:
        self.agent.logger.log_warn(
            self.agent.name, f"{self.skill_error()}; sending the goal again in a second"
        )

    @on_init("RETRY")
    def retry(self) -> None:
        self.retries += 1
        self.agent.logger.log_info(
            self.agent.name,
            f"{self.waypoint().text!r}: {self.skill_error()}; "
            f"retry {self.retries}/{self.agent.retries}",
        )

    @on_init("SKIP")
    def skip(self) -> None:
        error = self.skill_error()
        m = _ERROR_CODE.search(error)
        self.retries = 0
        self.agent.failed(error, int(m.group(1)) if m else 0)
        self.execute(self.agent.stop_skills(f"giving up on {self.waypoint().text}", dwell=False))

    @on_init("STEP_BACK")
    def step_back(self) -> None:
        self.agent.logger.log_info(
            self.agent.name, "another command took over; waiting until it is over"
        )

    def others_done(self) -> bool:
        nav: Any = self.reader("NavigatorInterface", NAVIGATOR_ID)
        sk = self.skiller()
        free = not sk.exclusive_controller or self.in_control()
        return free and (bool(nav.final) or not nav.has_writer())

    def others_busy(self) -> bool:
        return not self.others_done()

    def resume_time(self) -> bool:
        return self.time_in_state() >= self.agent.resume_after

    transitions = [
        T("ACQUIRE", "GOTO", cond=in_control, desc="in control of the skiller"),
        T("GOTO", "ARRIVED", cond=succeeded, desc="goto final"),
        T("GOTO", "WP_FAILED", cond=failed_wp, desc="goto failed"),
        T("GOTO", "STEP_BACK", cond=lost_control, desc="lost control of the skiller"),
        T("ARRIVED", "NEXT", cond=ended, desc="dwelled"),
        T("NEXT", "FINAL", precond=patrol_done, desc="patrol complete"),
        T("NEXT", "GOTO", cond=True),
        T("WP_FAILED", "WAIT_NAVIGATOR", precond=navigator_missing, desc="no navigator"),
        T("WP_FAILED", "STEP_BACK", precond=taken_over, desc="taken over"),
        T("WP_FAILED", "RETRY", precond=can_retry, desc="retry"),
        T("WP_FAILED", "SKIP", cond=True, desc="skip the waypoint"),
        T("WAIT_NAVIGATOR", "GOTO", timeout=1.0, desc="try again"),
        T("RETRY", "GOTO", timeout=1.0, desc="try again"),
        T("SKIP", "NEXT", cond=ended, desc="said so"),
        T("STEP_BACK", "RESUME", cond=others_done, desc="the other command is over"),
        T("RESUME", "STEP_BACK", cond=others_busy, desc="busy again"),
        T("RESUME", "ACQUIRE", cond=resume_time, desc="resume the patrol"),
    ]


class AgentThread(
    Thread, BlockedTimingAspect, BlackBoardAspect, ConfigurableAspect, LoggingAspect, ClockAspect
):
    """Patrols waypoints; records arrivals in :attr:`arrivals` and failures in :attr:`failures`.

    Attributes:
        waypoints: The patrol.
        index: The current waypoint's index.
        arrivals: ``(index, text)`` of each waypoint reached.
        failures: ``(index, text, navigator error code)`` of each waypoint given up.
        patrol: The running :class:`Patrol` state machine (None while paused).
    """

    wakeup_hook = WakeupHook.THINK

    def __init__(self) -> None:
        super().__init__("AgentThread")
        self.waypoints: list[Waypoint] = []
        self.index = 0
        self.arrivals: list[tuple[int, str]] = []
        self.failures: list[tuple[int, str, int]] = []
        self.patrol: Patrol | None = None
        self.done = False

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
        self.retries = max(0, cfg_int(cfg, "/demo/agent/retries", 1))
        self.speak = cfg_bool(cfg, "/demo/agent/speak", True)
        registry = SkillRegistry()
        registry.add(Patrol)
        self.ctx = SkillContext(self.blackboard, self.clock, registry, self.logger, self.name)
        self.switch = open_writer(self.blackboard, "SwitchInterface", AGENT_ID)
        self.switch.enabled = cfg_bool(cfg, "/demo/agent/enabled", True)
        self.switch.write()
        if self.switch.enabled:
            self._start()
        names = ", ".join(w.text for w in self.waypoints)
        self.logger.log_info(self.name, f"patrolling {len(self.waypoints)} waypoints: {names}")

    def finalize(self) -> None:
        self._pause()
        self.ctx.close()
        self.blackboard.close(self.switch)

    # ------------------------------------------------------------------ loop

    def loop(self) -> None:
        self._handle_switch()
        patrol = self.patrol
        if patrol is not None and patrol.running:
            patrol.step()
            if patrol.status is S.S_FAILED:
                self.logger.log_error(self.name, f"the patrol failed: {patrol.error}")

    # ------------------------------------------------------------------ called by Patrol

    def stop_skills(self, text: str, dwell: bool = True) -> str:
        """The skill string at a stop: ``say`` (if a speech synthesis runs) and ``wait``."""
        parts = []
        speech = self.ctx.interface("SpeechSynthInterface", "Speech", writer=False)
        if self.speak and speech.has_writer():
            parts.append(f"say(text={text!r}, wait=False)")
        parts.append(f"wait(seconds={self.dwell if dwell else 0.0!r})")
        return "; ".join(parts)

    def arrived(self) -> None:
        wp = self.waypoints[self.index]
        self.arrivals.append((self.index, wp.text))
        self.logger.log_info(
            self.name, f"reached waypoint {self.index + 1}/{len(self.waypoints)} {wp.text!r}"
        )

    def failed(self, error: str, code: int) -> None:
        wp = self.waypoints[self.index]
        self.failures.append((self.index, wp.text, code))
        self.logger.log_warn(
            self.name,
            f"waypoint {self.index + 1}/{len(self.waypoints)} {wp.text!r} failed ({error}); "
            "going on to the next one",
        )

    def advance(self) -> None:
        self.index += 1
        if self.index >= len(self.waypoints):
            self.index = 0
            if not self.loop_patrol:
                self.done = True
                self.logger.log_info(self.name, "patrol complete")

    # ------------------------------------------------------------------ switch

    def _start(self) -> None:
        self.done = False
        patrol = self.ctx.create("patrol", {"agent": self})
        assert isinstance(patrol, Patrol)
        self.patrol = patrol

    def _pause(self) -> None:
        patrol = self.patrol
        if patrol is None:
            return
        patrol.reset()
        self.patrol = None
        sk: Any = self.ctx.interface("SkillerInterface", "Skiller", writer=False)
        sk.read()
        if sk.has_writer() and sk.exclusive_controller == str(sk.serial()):
            sk.msgq_enqueue(sk.create_message("StopExecMessage"))
            sk.msgq_enqueue(sk.create_message("ReleaseControlMessage"))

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
            self._start()
            self.logger.log_info(self.name, "patrol resumed")
        else:
            self._pause()
            self.logger.log_info(self.name, "patrol paused")
