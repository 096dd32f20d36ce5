"""The built-in skills against a fake navigator and the speech plugin; skill discovery
(entry points, paths) and reload of changed skill files."""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes.interfaces import NavigatorInterface, SkillerInterface
from fawkes.interfaces import TestInterface as ProbeIface
from fawkes.plugins.skiller import SkillerPlugin
from fawkes.plugins.speech import SpeechPlugin
from fawkes.skiller import SkillCatalogInterface, SkillRegistry
from fawkes.testing import Harness

S = SkillerInterface.SkillStatusEnum


def run(h: Harness, text: str) -> Any:
    r = h.reader("SkillerInterface::Skiller")
    r.msgq_enqueue(SkillerInterface.ExecSkillMessage(skill_string=text))
    h.step()
    return r


def status(r: Any) -> tuple[S, str]:
    r.read()
    return S(r.status), r.error


@pytest.fixture
def h() -> Iterator[Harness]:
    with Harness(SkillerPlugin, tick=0.1, config={"/skiller/reload_interval": 0.0}) as harness:
        yield harness


def test_say_speaks_through_the_speech_plugin(h: Harness) -> None:
    h.load(SpeechPlugin)
    r = run(h, "say(text='hello robot')")
    assert status(r) == (S.S_RUNNING, "")
    speech = h.thread("SpeechThread")
    for _ in range(30):
        h.step()
        if status(r)[0] is not S.S_RUNNING:
            break
    assert status(r) == (S.S_FINAL, "")
    assert speech.spoken == ["hello robot"]  # type: ignore[attr-defined]
    assert h.read("SpeechSynthInterface::Speech").text == "hello robot"  # type: ignore[attr-defined]


def test_say_without_speech_fails(h: Harness) -> None:
    r = run(h, "say(text='anyone?')")
    assert status(r)[0] is S.S_RUNNING  # accepted: RUNNING in the cycle it was taken
    h.step()
    st, err = status(r)
    assert st is S.S_FAILED and "has no writer" in err


def nav_writer(h: Harness) -> Any:
    nav = h.open_writer(NavigatorInterface, "Navigator")
    nav.final = True
    nav.write()
    return nav


def take(nav: Any) -> Any:
    msg = nav.msgq_pop()
    assert msg is not None
    return msg


def test_goto_reaches_the_goal(h: Harness) -> None:
    nav = nav_writer(h)
    r = run(h, "goto(x=3, y=2, ori=1.5)")
    msg = take(nav)
    assert msg.type_name() == "CartesianGotoWithFrameMessage"
    assert (msg.x, msg.y, msg.orientation, msg.target_frame) == (3.0, 2.0, 1.5, "map")
    nav.msgid, nav.final = msg.id(), False
    nav.write()
    h.step(3)
    assert status(r)[0] is S.S_RUNNING
    nav.final, nav.error_code = True, 0
    nav.write()
    h.step()
    assert status(r) == (S.S_FINAL, "")


def test_goto_fails_with_the_navigators_error(h: Harness) -> None:
    nav = nav_writer(h)
    r = run(h, "goto(place='kitchen')")
    msg = take(nav)
    assert msg.type_name() == "PlaceGotoMessage" and msg.place == "kitchen"
    nav.msgid, nav.final, nav.error_code = msg.id(), True, NavigatorInterface.ERROR_OBSTRUCTION
    nav.write()
    h.step()
    st, err = status(r)
    assert st is S.S_FAILED
    assert "ERROR_OBSTRUCTION" in err


def test_replacing_a_moving_goto_stops_the_robot(h: Harness) -> None:
    nav = nav_writer(h)
    run(h, "relgoto(x=1, y=0)")
    msg = take(nav)
    assert msg.target_frame == "base_link"
    nav.msgid, nav.final = msg.id(), False
    nav.write()
    h.step()
    run(h, "wait(seconds=1)")
    stop = take(nav)
    assert stop.type_name() == "StopMessage" and stop.msgid == msg.id()


def test_goto_without_navigator_and_with_bad_arguments(h: Harness) -> None:
    r = run(h, "goto(x=1, y=1)")
    h.step()
    st, err = status(r)
    assert st is S.S_FAILED and "no navigator" in err
    r = run(h, "goto(y=1)")
    h.step()
    st, err = status(r)
    assert st is S.S_FAILED and "finite x and y" in err


def test_stop_skill(h: Harness) -> None:
    nav = nav_writer(h)
    r = run(h, "stop()")
    msg = take(nav)
    assert msg.type_name() == "StopMessage"
    nav.msgid, nav.final = msg.id(), True
    nav.write()
    h.step()
    assert status(r) == (S.S_FINAL, "")


SKILL_V1 = '''
from fawkes.interfaces import TestInterface
from fawkes.skiller import Skill, T, on_init


class Probe(Skill):
    """Version one."""

    name = "probe"
    states = ["LOOK"]

    @on_init("LOOK")
    def look(self) -> None:
        self.reader(TestInterface, "probe")

    transitions = [T("LOOK", "FINAL", cond=True)]
'''

SKILL_V2 = '''
from fawkes.interfaces import TestInterface
from fawkes.skiller import Skill, T, on_init


class Probe(Skill):
    """Version two, with a level."""

    name = "probe"
    states = ["LOOK"]

    def setup(self, level: int) -> None:
        self.level = level

    @on_init("LOOK")
    def look(self) -> None:
        self.reader(TestInterface, "probe")

    def high(self) -> bool:
        return self.level > 1

    transitions = [T("LOOK", "FINAL", cond=high), T("LOOK", "FAILED", cond=True, desc="low")]
'''


def test_changed_skill_file_is_reloaded_and_interfaces_stay_open(tmp_path: Path) -> None:
    skill_file = tmp_path / "probe.py"
    skill_file.write_text(SKILL_V1)
    cfg = {"/skiller/paths": [str(tmp_path)], "/skiller/reload_interval": 1e-6}
    with Harness(SkillerPlugin, tick=0.1, config=cfg) as h:
        t: Any = h.thread("SkillerThread")
        probe_writer = h.open_writer(ProbeIface, "probe")
        r = run(h, "probe()")
        h.step()
        assert status(r) == (S.S_FINAL, "")
        opened = [i for i in t.ctx._interfaces.values() if i.uid() == "TestInterface::probe"]
        assert len(opened) == 1
        cat = h.reader("SkillCatalogInterface::Skiller")
        cat.read()
        gen = cat.generation
        skill_file.write_text(SKILL_V2)
        st = skill_file.stat()
        os.utime(skill_file, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))
        h.step()
        cat.read()
        assert cat.generation > gen
        probe = next(s for s in json.loads(cat.catalog) if s["name"] == "probe")
        assert probe["doc"] == "Version two, with a level."
        assert [p["name"] for p in probe["parameters"]] == ["level"]
        r = run(h, "probe(level=2)")
        h.step()
        assert status(r) == (S.S_FINAL, "")
        r = run(h, "probe(level=1)")
        h.step()
        assert status(r) == (S.S_FAILED, "probe: low")
        again = [i for i in t.ctx._interfaces.values() if i.uid() == "TestInterface::probe"]
        assert again[0] is opened[0] and again[0].is_valid()
        assert probe_writer.num_readers() >= 1
        skill_file.write_text("this is not python(")
        h.step()
        assert "probe.py" in " ".join(t.registry.errors)
        skill_file.unlink()
        h.step()
        assert t.registry.get("probe") is None


def test_skills_from_entry_points(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "extra_skills_mod.py").write_text(SKILL_V1.replace('"probe"', '"probe_ep"'))
    dist = tmp_path / "extra_skills-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: extra-skills\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[fawkes.skills]\nprobe_ep = extra_skills_mod:Probe\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        reg = SkillRegistry()
        assert reg.discover() == {}
        cls = reg.get("probe_ep")
        assert cls is not None and reg.sources["probe_ep"].kind == "entry_point"
        assert reg.get("goto") is not None
    finally:
        sys.modules.pop("extra_skills_mod", None)


def test_catalogue_interface_describes_state(h: Harness) -> None:
    run(h, "wait(seconds=5)")
    cat = h.read("SkillCatalogInterface::Skiller")
    assert isinstance(cat, SkillCatalogInterface)
    state = json.loads(cat.state)
    assert state["status"] == "S_RUNNING"
    assert state["active"] == [["wait:WAITING"]]


def test_a_path_skill_replaces_a_builtin_until_its_file_is_gone(tmp_path: Path) -> None:
    f = tmp_path / "mywait.py"
    f.write_text(SKILL_V1.replace('"probe"', '"wait"'))
    reg = SkillRegistry()
    assert reg.discover([str(tmp_path)]) == {}
    assert reg.sources["wait"].kind == "path"
    f.unlink()
    assert reg.check_reload() == [str(f)]
    assert reg.sources["wait"].kind == "builtin"
    assert reg.get("wait") is not None and reg.get("wait").__module__.endswith("basic")  # type: ignore[union-attr]
