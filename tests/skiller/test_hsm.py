"""The hybrid state machine library: every transition kind, timeouts on a fake clock, the
recursion limit, the trace, sub-skills, errors."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from fawkes.errors import SkillDefinitionError, SkillStringError
from fawkes.skiller import (
    MAX_CHAINED_TRANSITIONS,
    TRACE_LENGTH,
    Skill,
    SkillContext,
    SkillRegistry,
    SkillStatus,
    SubSkill,
    T,
    on_exit,
    on_init,
    on_loop,
)
from fawkes.testing import Harness

S = SkillStatus


class Counter(Skill):
    """Counts loops in COUNTING; FINAL after ``n`` loops; logs hook calls."""

    name = "counter"
    states = ["START", "COUNTING"]

    def setup(self, n: int = 3, fail_at: int = -1) -> None:
        self.n = n
        self.fail_at = fail_at
        self.loops = 0
        self.log: list[str] = []

    @on_init("COUNTING")
    def begin(self) -> None:
        self.log.append("init")

    @on_loop("COUNTING")
    def count(self) -> None:
        self.loops += 1
        self.log.append(f"loop{self.loops}")
        if self.loops == self.fail_at:
            raise RuntimeError("boom")

    @on_exit("COUNTING")
    def end(self) -> None:
        self.log.append("exit")

    def enough(self) -> bool:
        return self.loops >= self.n

    def negative(self) -> bool:
        return self.n < 0

    transitions = [
        T("START", "FAILED", precond=negative, desc="n must not be negative"),
        T("START", "COUNTING", cond=True),
        T("COUNTING", "FINAL", cond=enough, desc="counted"),
    ]


class Patience(Skill):
    """FAILED after ``limit`` seconds unless ``ok`` is set."""

    name = "patience"
    states = ["WAIT"]

    def setup(self, limit: float) -> None:
        self.limit = limit
        self.ok = False

    def done(self) -> bool:
        return self.ok

    transitions = [
        T("WAIT", "FINAL", cond=done),
        T("WAIT", "FAILED", timeout=2.0, desc="gave up after 2 s"),
    ]


class PingPong(Skill):
    """Loops between two states without waiting: hits the recursion limit."""

    name = "pingpong"
    states = ["PING", "PONG"]
    transitions = [T("PING", "PONG", cond=True), T("PONG", "PING", cond=True)]


class Toggle(Skill):
    """Toggles A -> B -> A once per cycle (a long trace without hitting the limit)."""

    name = "toggle"
    states = ["A", "B"]

    def setup(self) -> None:
        self.entered = 0

    @on_init("A")
    @on_init("B")
    def mark(self) -> None:
        self.entered += 1

    def after_loop(self) -> bool:
        return self.time_in_state() > 0

    transitions = [T("A", "B", cond=after_loop), T("B", "A", cond=after_loop)]


class Parent(Skill):
    """Runs counter(n) as a sub-skill, then DONE; counter failing goes to RECOVER."""

    name = "parent"
    states = [
        SubSkill(
            "COUNT",
            "counter",
            args=lambda s: {"n": s.n, "fail_at": s.fail_at},
            final_to="DONE",
            failed_to="RECOVER",
        ),
        "DONE",
        "RECOVER",
        SubSkill("STRICT", "counter", args={"n": -1}),
    ]

    def setup(self, n: int, fail_at: int = -1, strict: bool = False) -> None:
        self.n, self.fail_at, self.strict = n, fail_at, strict

    def is_strict(self) -> bool:
        return self.strict

    transitions = [
        T("DONE", "FINAL", cond=True),
        T("RECOVER", "STRICT", cond=is_strict),
        T("RECOVER", "FINAL", cond=True, desc="recovered"),
    ]


@pytest.fixture
def ctx() -> Iterator[tuple[Harness, SkillContext]]:
    reg = SkillRegistry()
    for cls in (Counter, Patience, PingPong, Toggle, Parent):
        reg.add(cls)
    with Harness(tick=0.1) as h:
        c = SkillContext(h.blackboard, h.app.clock, reg)
        yield h, c
        c.close()


def test_cond_transitions_and_hooks_in_order(ctx: Any) -> None:
    _, c = ctx
    sk = c.create("counter", {"n": 2})
    assert sk.current == "COUNTING"  # START jumped at once (cond=True)
    assert sk.status is S.S_RUNNING
    assert sk.step() is S.S_RUNNING
    assert sk.step() is S.S_FINAL
    assert sk.log == ["init", "loop1", "loop2", "exit"]
    assert [(t.src, t.dst, t.reason) for t in sk.trace] == [
        ("START", "COUNTING", "always"),
        ("COUNTING", "FINAL", "counted"),
    ]
    # a finished skill is not run again
    assert sk.step() is S.S_FINAL
    assert sk.loops == 2


def test_precond_fails_on_entry_with_its_description(ctx: Any) -> None:
    _, c = ctx
    sk = c.create("counter", {"n": -1})
    assert sk.status is S.S_FAILED
    assert sk.error == "n must not be negative"
    assert sk.loops == 0


def test_timeout_on_the_fake_clock(ctx: Any) -> None:
    h, c = ctx
    sk = c.create("patience", {"limit": 2.0})
    for _ in range(19):
        h.clock.advance(0.1)
        assert sk.step() is S.S_RUNNING
    h.clock.advance(0.1)
    assert sk.step() is S.S_FAILED
    assert sk.error == "gave up after 2 s"
    sk2 = c.create("patience", {"limit": 2.0})
    h.clock.advance(1.0)
    sk2.ok = True
    assert sk2.step() is S.S_FINAL
    assert sk2.error == ""


def test_more_than_ten_chained_transitions_fail(ctx: Any) -> None:
    _, c = ctx
    sk = c.create("pingpong", {})
    assert sk.status is S.S_FAILED
    assert f"more than {MAX_CHAINED_TRANSITIONS} chained transitions" in sk.error
    assert len([t for t in sk.trace if t.dst != "FAILED"]) == MAX_CHAINED_TRANSITIONS


def test_trace_keeps_the_last_forty(ctx: Any) -> None:
    h, c = ctx
    sk = c.create("toggle", {})
    for _ in range(100):
        h.clock.advance(0.1)
        sk.step()
    assert sk.status is S.S_RUNNING
    assert sk.entered == 101
    assert len(sk.trace) == TRACE_LENGTH
    assert sk.trace[-1].time == pytest.approx(h.clock.now().to_float())


def test_sub_skill_success(ctx: Any) -> None:
    _, c = ctx
    sk = c.create("parent", {"n": 2})
    assert sk.current == "COUNT" and sk.sub is not None
    assert sk.active_path() == ["parent:COUNT", "counter:COUNTING"]
    sk.step()
    assert sk.step() is S.S_FINAL
    assert [(t.src, t.dst) for t in sk.trace] == [("COUNT", "DONE"), ("DONE", "FINAL")]


def test_sub_skill_failure_goes_to_failed_to_or_fails_with_its_error(ctx: Any) -> None:
    _, c = ctx
    sk = c.create("parent", {"n": 5, "fail_at": 1})
    assert sk.step() is S.S_FINAL  # counter raised -> RECOVER -> FINAL
    assert [t.dst for t in sk.trace] == ["RECOVER", "FINAL"]
    strict = c.create("parent", {"n": 5, "fail_at": 1, "strict": True})
    assert strict.step() is S.S_FAILED
    assert strict.error == "counter: n must not be negative"


def test_exception_in_a_hook_fails_with_the_state_and_error(ctx: Any) -> None:
    _, c = ctx
    sk = c.create("counter", {"n": 5, "fail_at": 2})
    sk.step()
    assert sk.step() is S.S_FAILED
    assert sk.error == "state COUNTING: RuntimeError: boom"
    assert sk.log[-1] == "exit"


def test_reset_runs_the_exit_hook_and_stops(ctx: Any) -> None:
    _, c = ctx
    sk = c.create("counter", {"n": 5})
    sk.step()
    sk.reset()
    assert sk.status is S.S_INACTIVE
    assert sk.log == ["init", "loop1", "exit"]
    assert sk.step() is S.S_INACTIVE


def test_bad_arguments_are_refused(ctx: Any) -> None:
    _, c = ctx
    with pytest.raises(SkillStringError, match="unknown argument 'm'"):
        c.create("counter", {"m": 1})
    with pytest.raises(SkillStringError, match="missing argument 'limit'"):
        c.create("patience", {})
    with pytest.raises(SkillStringError, match="argument 'limit' must be float"):
        c.create("patience", {"limit": "soon"})
    with pytest.raises(SkillStringError, match="unknown skill 'nope'"):
        c.create("nope", {})


def test_malformed_skill_classes_are_refused() -> None:
    with pytest.raises(SkillDefinitionError, match="unknown state"):

        class Bad(Skill):
            name = "bad"
            states = ["A"]
            transitions = [T("A", "B", cond=True)]

    with pytest.raises(SkillDefinitionError, match="exactly one of"):

        class Bad2(Skill):
            name = "bad2"
            states = ["A"]
            transitions = [T("A", "FINAL", cond=True, timeout=1.0)]


def test_describe_lists_parameters_and_graph() -> None:
    d = Patience.describe()
    assert d["name"] == "patience"
    assert d["parameters"] == [
        {"name": "limit", "type": "float", "default": None, "required": True}
    ]
    names = [s["name"] for s in d["graph"]["states"]]
    assert names == ["WAIT", "FINAL", "FAILED"]
    kinds = {(e["src"], e["dst"], e["kind"]) for e in d["graph"]["transitions"]}
    assert ("WAIT", "FAILED", "timeout") in kinds


class Impatient(Skill):
    """Runs patience(limit) as a sub-skill but leaves after 1 s on its own timeout."""

    name = "impatient"
    states = [SubSkill("INNER", "patience", args={"limit": 10.0}), "GAVE_UP"]
    transitions = [
        T("INNER", "GAVE_UP", timeout=1.0, desc="too slow"),
        T("GAVE_UP", "FINAL", cond=True),
    ]


def test_leaving_a_sub_skill_state_by_timeout_resets_the_sub_skill(ctx: Any) -> None:
    h, c = ctx
    c.registry.add(Impatient)
    sk = c.create("impatient", {})
    inner = sk.sub
    assert inner is not None and inner.name == "patience"
    h.clock.advance(0.5)
    assert sk.step() is S.S_RUNNING
    h.clock.advance(0.5)
    assert sk.step() is S.S_FINAL
    assert inner.status is S.S_INACTIVE and sk.sub is None
    assert [t.reason for t in sk.trace] == ["too slow", "always"]
