"""The demo agent patrols through the skiller: a fake navigator, the inline executor and a
fake clock (Harness), and the full simulated robot."""

from __future__ import annotations

import importlib
from typing import Any

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.interfaces import NavigatorInterface, SkillerInterface
from fawkes.plugins.agent import AgentPlugin, AgentThread
from fawkes.plugins.skiller import SkillerPlugin
from fawkes.plugins.speech import SpeechPlugin
from fawkes.testing import Harness

S = SkillerInterface.SkillStatusEnum


class FakeNavigator:
    """Answers goals: reached after ``steps`` iterations, or failed with ``fail_with``."""

    def __init__(self, h: Harness, steps: int = 3) -> None:
        self.nav: Any = h.open_writer(NavigatorInterface, "Navigator")
        self.nav.final = True
        self.nav.write()
        self.steps = steps
        self.goals: list[str] = []
        self.fail: dict[str, int] = {}
        self.left = 0

    def tick(self) -> None:
        nav = self.nav
        while (msg := nav.msgq_pop()) is not None:
            kind = msg.type_name()
            if kind == "StopMessage":
                nav.msgid, nav.final, nav.error_code = msg.id(), True, 0
                self.left = 0
                continue
            goal = msg.place if kind == "PlaceGotoMessage" else f"{msg.x:g},{msg.y:g}"
            self.goals.append(goal)
            nav.msgid, nav.final, nav.error_code = msg.id(), False, 0
            self.left = self.steps
            self.current = goal
        if self.left > 0:
            self.left -= 1
            if self.left == 0:
                nav.final = True
                nav.error_code = self.fail.get(self.current, 0)
        nav.write()


def agent_of(h: Harness) -> AgentThread:
    t = h.thread("AgentThread")
    assert isinstance(t, AgentThread)
    return t


def test_agent_reaches_its_waypoints_through_the_skiller() -> None:
    cfg = {
        "/demo/agent/waypoints": ["1,2", "kitchen", "3,4"],
        "/demo/agent/loop": False,
        "/demo/agent/dwell": 0.5,
        "/skiller/reload_interval": 0.0,
    }
    with Harness(tick=0.1, config=cfg) as h:
        fake = FakeNavigator(h)
        h.load(SkillerPlugin, "skiller")
        h.load(SpeechPlugin, "speech")
        h.load(AgentPlugin, "agent")
        agent = agent_of(h)
        skiller = h.reader("SkillerInterface::Skiller")
        strings: list[str] = []
        for _ in range(200):
            fake.tick()
            h.step()
            skiller.read()
            if not strings or strings[-1] != skiller.skill_string:
                strings.append(skiller.skill_string)
            if agent.done:
                break
        assert agent.arrivals == [(0, "1,2"), (1, "kitchen"), (2, "3,4")]
        assert agent.failures == []
        assert fake.goals == ["1,2", "kitchen", "3,4"]
        gotos = [s for s in strings if s.startswith("goto")]
        assert gotos == [
            "goto(x=1.0, y=2.0, ori=0.0)",
            "goto(place='kitchen')",
            "goto(x=3.0, y=4.0, ori=0.0)",
        ]
        assert "say(text='reached kitchen', wait=False); wait(seconds=0.5)" in strings
        assert h.thread("SpeechThread").spoken[:2] == [  # type: ignore[attr-defined]
            "reached 1,2",
            "reached kitchen",
        ]
        skiller.read()
        assert skiller.exclusive_controller != ""  # the agent holds control


def test_agent_retries_then_skips_a_failing_waypoint() -> None:
    cfg = {
        "/demo/agent/waypoints": ["5,5", "6,6"],
        "/demo/agent/loop": False,
        "/demo/agent/dwell": 0.0,
        "/demo/agent/retries": 1,
        "/skiller/reload_interval": 0.0,
    }
    with Harness(tick=0.1, config=cfg) as h:
        fake = FakeNavigator(h)
        fake.fail["5,5"] = NavigatorInterface.ERROR_OBSTRUCTION
        h.load(SkillerPlugin, "skiller")
        h.load(AgentPlugin, "agent")
        agent = agent_of(h)
        for _ in range(200):
            fake.tick()
            h.step()
            if agent.done:
                break
        assert fake.goals == ["5,5", "5,5", "6,6"]  # tried, retried, skipped
        assert agent.failures == [(0, "5,5", NavigatorInterface.ERROR_OBSTRUCTION)]
        assert agent.arrivals == [(1, "6,6")]


def test_agent_steps_back_when_someone_steals_control() -> None:
    cfg = {
        "/demo/agent/waypoints": ["5,5"],
        "/demo/agent/resume_after": 1.0,
        "/skiller/reload_interval": 0.0,
    }
    with Harness(tick=0.1, config=cfg) as h:
        fake = FakeNavigator(h, steps=1000)
        h.load(SkillerPlugin, "skiller")
        h.load(AgentPlugin, "agent")
        for _ in range(5):
            fake.tick()
            h.step()
        me: Any = h.open_reader(SkillerInterface, "Skiller")
        me.msgq_enqueue(SkillerInterface.AcquireControlMessage(steal_control=True))
        me.msgq_enqueue(SkillerInterface.ExecSkillMessage(skill_string="wait(seconds=0.5)"))
        fake.tick()
        h.step()
        patrol = agent_of(h).patrol
        assert patrol is not None
        h.step()
        assert patrol.current in ("STEP_BACK", "RESUME")
        me.msgq_enqueue(SkillerInterface.ReleaseControlMessage())
        for _ in range(30):
            fake.tick()
            h.step()
        me.read()
        assert me.exclusive_controller not in ("", str(me.serial()))  # the agent took it back
        assert me.skill_string == "goto(x=5.0, y=5.0, ori=0.0)"
        assert [t.dst for t in patrol.trace][-3:] == ["RESUME", "ACQUIRE", "GOTO"]


@pytest.mark.slow
def test_shipped_demo_runs_speech_skiller_and_agent() -> None:
    from fawkes.config import default_config_dir

    cfg = Configuration(default_config_dir())
    assert "skiller" in cfg.get_string("/fawkes/meta_plugins/demo")
    assert "speech" in cfg.get_string("/fawkes/meta_plugins/demo")
    cfg.set_string("/fawkes/mainapp/executor", "inline")
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 0)
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    app = Application(cfg)
    try:
        app.plugin_manager.load("sim,localization,navigator,speech,skiller,agent")
        skiller = app.blackboard.open_for_reading("SkillerInterface", "Skiller")
        # By the class its module defines now: a web view test may have reloaded the plugin.
        current = importlib.import_module(AgentThread.__module__).AgentThread
        agent = next(t for t in app.thread_manager.threads() if isinstance(t, current))
        for _ in range(3000):
            app.step()
            if agent.arrivals:
                break
        skiller.read()
        assert agent.arrivals == [(0, "kitchen")]
        assert skiller.skill_string.startswith(("say(", "wait(", "goto("))
    finally:
        app.stop()
