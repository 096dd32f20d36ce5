"""The skiller plugin's control semantics on SkillerInterface::Skiller (SPEC §19)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from fawkes.interfaces import SkillerInterface
from fawkes.plugins.skiller import SkillerPlugin
from fawkes.testing import Harness

S = SkillerInterface.SkillStatusEnum
Exec = SkillerInterface.ExecSkillMessage
Stop = SkillerInterface.StopExecMessage
Acquire = SkillerInterface.AcquireControlMessage
Release = SkillerInterface.ReleaseControlMessage


@pytest.fixture
def h() -> Iterator[Harness]:
    with Harness(SkillerPlugin, tick=0.1, config={"/skiller/reload_interval": 0.0}) as harness:
        yield harness


def readers(h: Harness, n: int) -> list[Any]:
    return [h.open_reader(SkillerInterface, "Skiller") for _ in range(n)]


def state(r: Any) -> tuple[str, int, S, str]:
    r.read()
    return r.skill_string, r.msgid, S(r.status), r.error


def test_exec_runs_wait_to_final_and_not_again(h: Harness) -> None:
    (a,) = readers(h, 1)
    assert state(a)[2] is S.S_INACTIVE
    mid = a.msgq_enqueue(Exec(skill_string="wait(seconds=0.5)"))
    h.step()
    assert state(a) == ("wait(seconds=0.5)", mid, S.S_RUNNING, "")
    h.step(3)
    assert state(a)[2] is S.S_RUNNING
    h.step(2)
    assert state(a) == ("wait(seconds=0.5)", mid, S.S_FINAL, "")
    ex = h.thread("SkillerThread").execution  # type: ignore[attr-defined]
    trace_len = len(ex.skills[0].trace)
    h.step(5)
    assert state(a)[2] is S.S_FINAL and len(ex.skills[0].trace) == trace_len


def test_an_accepted_skill_is_running_for_one_cycle_even_if_it_ends_at_once(h: Harness) -> None:
    (a,) = readers(h, 1)
    mid = a.msgq_enqueue(Exec(skill_string="wait(seconds=0)"))
    h.step()
    assert state(a) == ("wait(seconds=0)", mid, S.S_RUNNING, "")
    h.step()
    assert state(a) == ("wait(seconds=0)", mid, S.S_FINAL, "")


def test_last_exec_of_a_cycle_wins_and_replaces_the_running_one(h: Harness) -> None:
    a, b = readers(h, 2)
    a.msgq_enqueue(Exec(skill_string="wait(seconds=5)"))
    h.step()
    first = h.thread("SkillerThread").execution  # type: ignore[attr-defined]
    a.msgq_enqueue(Exec(skill_string="wait(seconds=1)"))
    mid = b.msgq_enqueue(Exec(skill_string="wait(seconds=2)"))
    h.step()
    assert state(a) == ("wait(seconds=2)", mid, S.S_RUNNING, "")
    assert first.status is S.S_INACTIVE  # the old one was reset


def test_exclusive_control_steal_release(h: Harness) -> None:
    a, b = readers(h, 2)
    a.msgq_enqueue(Acquire(steal_control=False))
    h.step()
    a.read()
    assert a.exclusive_controller == str(a.serial())
    b.msgq_enqueue(Exec(skill_string="wait(seconds=1)"))  # ignored: b is not in control
    b.msgq_enqueue(Acquire(steal_control=False))  # ignored: no stealing
    h.step()
    assert state(a)[2] is S.S_INACTIVE
    assert a.exclusive_controller == str(a.serial())
    mid = a.msgq_enqueue(Exec(skill_string="wait(seconds=10)"))
    h.step()
    assert state(a)[1:3] == (mid, S.S_RUNNING)
    b.msgq_enqueue(Stop())  # StopExec from a non-controller: ignored
    b.msgq_enqueue(Release())  # release from a non-controller: ignored
    h.step()
    assert state(a)[2] is S.S_RUNNING and a.exclusive_controller == str(a.serial())
    b.msgq_enqueue(Acquire(steal_control=True))
    h.step()
    a.read()
    assert a.exclusive_controller == str(b.serial())
    b.msgq_enqueue(Stop())
    h.step()
    assert state(a) == ("", 0, S.S_INACTIVE, "")
    b.msgq_enqueue(Release())
    h.step()
    a.read()
    assert a.exclusive_controller == ""


def test_without_controller_stop_is_ignored_and_anyone_may_exec(h: Harness) -> None:
    a, b = readers(h, 2)
    a.msgq_enqueue(Exec(skill_string="wait(seconds=10)"))
    h.step()
    b.msgq_enqueue(Stop())
    h.step()
    assert state(a)[2] is S.S_RUNNING
    mid = b.msgq_enqueue(Exec(skill_string="wait(seconds=3)"))
    h.step()
    assert state(a)[:3] == ("wait(seconds=3)", mid, S.S_RUNNING)


def test_closing_the_controllers_reader_releases_control(h: Harness) -> None:
    a, b = readers(h, 2)
    b.msgq_enqueue(Acquire(steal_control=False))
    h.step()
    a.read()
    assert a.exclusive_controller == str(b.serial())
    h.blackboard.close(b)
    h.step()
    a.read()
    assert a.exclusive_controller == ""
    mid = a.msgq_enqueue(Exec(skill_string="wait(seconds=3)"))
    h.step()
    assert state(a)[1:3] == (mid, S.S_RUNNING)


def test_stop_in_the_same_cycle_after_exec_wins(h: Harness) -> None:
    (a,) = readers(h, 1)
    a.msgq_enqueue(Acquire(steal_control=False))
    a.msgq_enqueue(Exec(skill_string="wait(seconds=3)"))
    a.msgq_enqueue(Stop())
    h.step()
    assert state(a) == ("", 0, S.S_INACTIVE, "")


@pytest.mark.parametrize(
    ("text", "error"),
    [
        ("fly(to='moon')", "unknown skill 'fly'"),
        ("wait(secs=1)", "unknown argument 'secs'"),
        ("wait(seconds='long')", "must be float"),
        ("wait(seconds=1", "syntax error"),
        ("wait()", "missing argument 'seconds'"),
        ("wait(1)", "keyword arguments only"),
    ],
)
def test_bad_skill_strings_fail_with_an_error(h: Harness, text: str, error: str) -> None:
    (a,) = readers(h, 1)
    mid = a.msgq_enqueue(Exec(skill_string=text))
    h.step()
    got = state(a)
    assert got[:3] == (text, mid, S.S_FAILED)
    assert error in got[3]


def test_a_skill_string_that_would_run_code_runs_nothing(h: Harness, tmp_path: Any) -> None:
    marker = tmp_path / "pwned"
    payloads = [
        f"wait(seconds=__import__('pathlib').Path({str(marker)!r}).touch() or 1)",
        f"__import__('pathlib').Path({str(marker)!r}).touch()",
        f"open({str(marker)!r}, 'w')",
        f"wait(seconds=1); exec('open({str(marker)!r}, \"w\")')",
        f"import os; os.system('touch {marker}')",
    ]
    (a,) = readers(h, 1)
    for text in payloads:
        a.msgq_enqueue(Exec(skill_string=text))
        h.step()
        _, _, status, error = state(a)
        assert status is S.S_FAILED, text
        assert error, text
        assert not marker.exists(), text


def test_two_calls_run_side_by_side(h: Harness) -> None:
    (a,) = readers(h, 1)
    a.msgq_enqueue(Exec(skill_string="wait(seconds=0.2); wait(seconds=0.6)"))
    h.step()
    h.step(2)
    assert state(a)[2] is S.S_RUNNING
    h.step(4)
    assert state(a)[2] is S.S_FINAL


def test_catalog_lists_the_builtin_skills(h: Harness) -> None:
    import json

    from fawkes.skiller import SkillCatalogInterface

    cat = h.open_reader(SkillCatalogInterface, "Skiller")
    skills = {s["name"]: s for s in json.loads(cat.catalog)}
    assert {"wait", "say", "goto", "relgoto", "stop"} <= set(skills)
    params = [p["name"] for p in skills["goto"]["parameters"]]
    assert params == ["x", "y", "ori", "place"]
    assert skills["wait"]["doc"].startswith("Wait until")


def test_debug_interface_draws_the_running_skill_as_dot(h: Harness) -> None:
    from fawkes.interfaces import SkillerDebugInterface

    (a,) = readers(h, 1)
    a.msgq_enqueue(Exec(skill_string="wait(seconds=1)"))
    h.step()
    dbg: Any = h.read("SkillerDebugInterface::Skiller")
    assert dbg.graph_fsm == "wait"
    assert dbg.graph.startswith('digraph "wait" {')
    assert '"WAITING" [style="rounded,filled,bold", fillcolor=gold' in dbg.graph
    assert '"WAITING" -> "FINAL" [label="time is up"];' in dbg.graph
    h.send(dbg, SkillerDebugInterface.SetGraphColoredMessage(graph_colored=False))
    h.send(dbg, SkillerDebugInterface.SetGraphMessage(graph_fsm="goto"))
    h.step()
    dbg.read()
    assert dbg.graph_fsm == "goto" and "fillcolor" not in dbg.graph
    assert '"SEND" -> "MOVING"' in dbg.graph
