"""Skills as hybrid state machines: :class:`Skill`, :class:`T` (a transition), :class:`SubSkill`.

A skill is a class whose body reads like the C++ Fawkes Lua skills' ``fsm:define_states`` and
``fsm:add_transitions{...}`` tables::

    class Wait(Skill):
        \"\"\"Wait until ``seconds`` of clock time passed.\"\"\"

        name = "wait"
        states = ["WAITING"]

        def setup(self, seconds: float) -> None:
            self.seconds = seconds

        def done(self) -> bool:
            return self.time_in_state() >= self.seconds

        transitions = [T("WAITING", "FINAL", cond=done, desc="time is up")]

- ``states`` lists the skill's own states (the first is the start state unless ``start`` says
  otherwise); ``FINAL`` and ``FAILED`` are added automatically. Every state is a *jump state*:
  its transitions are checked right after it is entered and after each of its loops.
- ``transitions`` lists :class:`T` entries in priority order: ``cond`` (a method, a function of
  the skill or ``True``) is checked after the state's loop and right after entering it;
  ``precond`` only right after entering it (before its first loop); ``timeout`` fires when the
  state has been active that many seconds of clock time (the ``ClockAspect`` clock, so fake
  clocks and simulated time work).
- ``@on_init("S")``, ``@on_loop("S")``, ``@on_exit("S")`` mark methods that run when ``S`` is
  entered, in each cycle while it is active, and when it is left (or the skill is reset).
- :class:`SubSkill` entries in ``states`` run another skill while active and leave to
  ``final_to`` / ``failed_to`` on its outcome (a failure's error text is taken over).
- ``setup(self, ...)`` receives the skill string's keyword arguments; its signature is the
  skill's parameter list (names, annotations, defaults) used to check arguments and shown by
  ``fawkes skill list``.

At most :data:`MAX_CHAINED_TRANSITIONS` transitions run in one cycle; one more fails the
skill with an error saying so (a state machine that loops without waiting). The last
:data:`TRACE_LENGTH` transitions are kept in :attr:`Skill.trace`.
"""

from __future__ import annotations

import inspect
import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, NoReturn, TypeVar, overload

from fawkes.errors import SkillDefinitionError, SkillStringError
from fawkes.interfaces.skiller import SkillerInterface

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.skiller.context import SkillContext

__all__ = [
    "FAILED",
    "FINAL",
    "MAX_CHAINED_TRANSITIONS",
    "TRACE_LENGTH",
    "Skill",
    "SkillStatus",
    "SubSkill",
    "T",
    "TraceEntry",
    "check_arguments",
    "on_exit",
    "on_init",
    "on_loop",
]

SkillStatus = SkillerInterface.SkillStatusEnum
"""The status of a skill: ``S_INACTIVE``, ``S_FINAL``, ``S_RUNNING``, ``S_FAILED`` (SPEC §19)."""

FINAL = "FINAL"
"""The success state every skill has."""
FAILED = "FAILED"
"""The failure state every skill has."""
MAX_CHAINED_TRANSITIONS = 10
"""Transitions one cycle may chain; one more fails the skill."""
TRACE_LENGTH = 40
"""Transitions a skill remembers in :attr:`Skill.trace`."""

IfaceT = TypeVar("IfaceT", bound="Interface")
Condition = Callable[[Any], Any]

#: A state hook: a method of a Skill subclass, returned unchanged by the decorators.
_Hook = TypeVar("_Hook", bound=Callable[..., None])
"""A condition: called with the skill, true-ish means "take the transition"."""

_HOOK_ATTR = "_fawkes_skill_hook"


@dataclass(frozen=True, slots=True)
class T:
    """One transition ``src → dst`` (the Lua ``{"SRC", "DST", cond=..., desc=...}`` entry).

    Exactly one of ``cond``, ``precond`` and ``timeout`` is given.

    Attributes:
        src: The state it leaves.
        dst: The state it enters.
        cond: Checked after each loop of ``src`` and right after entering it: a method or
            function taking the skill, or ``True`` (always).
        precond: Checked only right after entering ``src``, before its first loop.
        timeout: Seconds of clock time in ``src`` after which the transition is taken.
        desc: What the transition means (shown in the graph and trace; the error text when
            ``dst`` is FAILED and the skill set none).
    """

    src: str
    dst: str
    cond: Condition | bool | None = None
    precond: Condition | None = None
    timeout: float | None = None
    desc: str = ""

    @property
    def kind(self) -> str:
        """``"cond"``, ``"precond"`` or ``"timeout"``."""
        if self.precond is not None:
            return "precond"
        if self.timeout is not None:
            return "timeout"
        return "cond"

    def label(self) -> str:
        """A short label: the description, else the condition's name or the timeout."""
        if self.desc:
            return self.desc
        if self.timeout is not None:
            return f"timeout {self.timeout:g} s"
        fn = self.precond if self.precond is not None else self.cond
        if fn is True:
            return "always"
        name = getattr(fn, "__name__", "")
        return ("precond " if self.precond is not None else "") + (name or "cond")


@dataclass(frozen=True, slots=True)
class SubSkill:
    """A state that runs another skill while it is active (Lua ``SkillJumpState``).

    Attributes:
        name: The state's name.
        skill: The name of the skill to run.
        args: The skill's arguments: a mapping, or a function of the skill returning one
            (evaluated when the state is entered).
        final_to: The state entered when the sub-skill ends FINAL.
        failed_to: The state entered when it ends FAILED (its error becomes this skill's
            error unless this skill sets another).
    """

    name: str
    skill: str
    args: Mapping[str, object] | Callable[[object], Mapping[str, object]] = field(
        default_factory=dict
    )
    final_to: str = FINAL
    failed_to: str = FAILED


@dataclass(frozen=True, slots=True)
class TraceEntry:
    """One transition taken.

    Attributes:
        src: The state left.
        dst: The state entered.
        reason: What made it happen (the transition's label, ``"sub-skill final"`` ...).
        time: Clock time of the transition (seconds).
    """

    src: str
    dst: str
    reason: str
    time: float


def _hook(kind: str, state: str) -> Callable[[_Hook], _Hook]:
    def mark(fn: _Hook) -> _Hook:
        hooks: list[tuple[str, str]] = list(getattr(fn, _HOOK_ATTR, []))
        hooks.append((kind, state))
        setattr(fn, _HOOK_ATTR, hooks)
        return fn

    return mark


def on_init(state: str) -> Callable[[_Hook], _Hook]:
    """Decorator: run the method when ``state`` is entered."""
    return _hook("init", state)


def on_loop(state: str) -> Callable[[_Hook], _Hook]:
    """Decorator: run the method in each cycle while ``state`` is active."""
    return _hook("loop", state)


def on_exit(state: str) -> Callable[[_Hook], _Hook]:
    """Decorator: run the method when ``state`` is left (or the skill is reset in it)."""
    return _hook("exit", state)


class _Failure(Exception):
    """Internal: a skill failed in a hook, a condition or by its own ``fail()``."""


class Skill:
    """Base class of skills (hybrid state machines); see the module documentation.

    Class attributes (the definition):
        name: The skill's name in skill strings (``goto``).
        states: Its own states: names and :class:`SubSkill` entries.
        transitions: :class:`T` entries in priority order.
        start: The start state (default: the first of ``states``).

    Attributes (of a running instance):
        ctx: The :class:`~fawkes.skiller.SkillContext` (blackboard, clock, logger, skills).
        current: The active state.
        status: The :data:`SkillStatus`.
        error: Why it failed (``""`` otherwise).
        trace: The last :data:`TRACE_LENGTH` transitions.
    """

    name: ClassVar[str] = ""
    states: ClassVar[Sequence[str | SubSkill]] = ()
    transitions: ClassVar[Sequence[T]] = ()
    start: ClassVar[str] = ""

    _hooks: ClassVar[dict[tuple[str, str], list[Callable[[object], None]]]] = {}
    _subskills: ClassVar[dict[str, SubSkill]] = {}
    _state_names: ClassVar[tuple[str, ...]] = ()
    _by_src: ClassVar[dict[str, tuple[T, ...]]] = {}
    _params: ClassVar[tuple[inspect.Parameter, ...] | None] = None

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        cls._compile()

    @classmethod
    def _compile(cls) -> None:
        where = f"skill class {cls.__qualname__}"
        if not cls.states:
            # An abstract intermediate base: no definition to check yet.
            cls._hooks, cls._subskills, cls._state_names, cls._by_src = {}, {}, (), {}
            return
        if not cls.name or not cls.name.isidentifier():
            raise SkillDefinitionError(f"{where}: name must be an identifier, got {cls.name!r}")
        names: list[str] = []
        subs: dict[str, SubSkill] = {}
        for s in cls.states:
            n = s.name if isinstance(s, SubSkill) else s
            if not isinstance(n, str) or not n or n in names or n in (FINAL, FAILED):
                raise SkillDefinitionError(
                    f"{where}: bad or duplicate state {n!r} (FINAL and FAILED are added)",
                    skill=cls.name,
                )
            names.append(n)
            if isinstance(s, SubSkill):
                subs[n] = s
        known = {*names, FINAL, FAILED}
        start = cls.start or names[0]
        if start not in names:
            raise SkillDefinitionError(f"{where}: unknown start state {start!r}", skill=cls.name)
        for sub in subs.values():
            for target in (sub.final_to, sub.failed_to):
                if target not in known:
                    raise SkillDefinitionError(
                        f"{where}: sub-skill state {sub.name} leaves to unknown state {target!r}",
                        skill=cls.name,
                    )
        by_src: dict[str, list[T]] = {n: [] for n in names}
        for t in cls.transitions:
            if not isinstance(t, T):
                raise SkillDefinitionError(f"{where}: transitions must be T(...), got {t!r}")
            if t.src not in names or t.dst not in known:
                raise SkillDefinitionError(
                    f"{where}: transition {t.src} -> {t.dst} names an unknown state "
                    f"(states: {', '.join(sorted(known))})",
                    skill=cls.name,
                )
            given = [t.cond is not None, t.precond is not None, t.timeout is not None]
            if sum(given) != 1:
                raise SkillDefinitionError(
                    f"{where}: transition {t.src} -> {t.dst} needs exactly one of cond, "
                    "precond and timeout",
                    skill=cls.name,
                )
            if t.timeout is not None and not (t.timeout >= 0 and math.isfinite(t.timeout)):
                raise SkillDefinitionError(
                    f"{where}: transition {t.src} -> {t.dst}: timeout must be a finite number "
                    f">= 0, got {t.timeout!r}",
                    skill=cls.name,
                )
            by_src[t.src].append(t)
        hooks: dict[tuple[str, str], list[Callable[[object], None]]] = {}
        for klass in reversed(cls.__mro__):
            for attr in vars(klass).values():
                for kind, state in getattr(attr, _HOOK_ATTR, ()):
                    if state not in known:
                        raise SkillDefinitionError(
                            f"{where}: {kind} hook {attr.__name__} names unknown state {state!r}",
                            skill=cls.name,
                        )
                    hooks.setdefault((kind, state), []).append(attr)
        cls._hooks = hooks
        cls._subskills = subs
        cls._state_names = (start, *[n for n in names if n != start])
        cls._by_src = {k: tuple(v) for k, v in by_src.items()}

    # ------------------------------------------------------------------ description

    @classmethod
    def parameters(cls) -> list[inspect.Parameter]:
        """The keyword parameters of :meth:`setup` (the skill's arguments)."""
        cached = cls.__dict__.get("_params")
        if cached is None:
            sig = inspect.signature(cls.setup)
            cached = tuple(
                p
                for p in list(sig.parameters.values())[1:]
                if p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)
            )
            cls._params = cached
        return list(cached)

    @classmethod
    def describe(cls) -> dict[str, object]:
        """The skill for tools: name, doc, parameters, states and transitions (JSON-ready)."""
        params = []
        for p in cls.parameters():
            ann = p.annotation
            type_name = ann if isinstance(ann, str) else getattr(ann, "__name__", "")
            params.append(
                {
                    "name": p.name,
                    "type": type_name if p.annotation is not p.empty else "",
                    "default": None if p.default is p.empty else repr(p.default),
                    "required": p.default is p.empty,
                }
            )
        return {
            "name": cls.name,
            "doc": inspect.cleandoc(cls.__doc__ or ""),
            "parameters": params,
            "graph": cls.graph(),
        }

    @classmethod
    def graph(cls) -> dict[str, object]:
        """States (with kind and sub-skill) and transitions (src, dst, kind, label)."""
        states = [
            {
                "name": n,
                "kind": "subskill" if n in cls._subskills else "jump",
                "skill": cls._subskills[n].skill if n in cls._subskills else "",
            }
            for n in cls._state_names
        ]
        states += [
            {"name": FINAL, "kind": "final", "skill": ""},
            {"name": FAILED, "kind": "failed", "skill": ""},
        ]
        edges = [
            {"src": t.src, "dst": t.dst, "kind": t.kind, "label": t.label()}
            for ts in cls._by_src.values()
            for t in ts
        ]
        for sub in cls._subskills.values():
            edges.append(
                {
                    "src": sub.name,
                    "dst": sub.final_to,
                    "kind": "subskill",
                    "label": f"{sub.skill} final",
                }
            )
            edges.append(
                {
                    "src": sub.name,
                    "dst": sub.failed_to,
                    "kind": "subskill",
                    "label": f"{sub.skill} failed",
                }
            )
        return {
            "start": cls._state_names[0] if cls._state_names else "",
            "states": states,
            "transitions": edges,
        }

    # ------------------------------------------------------------------ running

    def __init__(self, ctx: SkillContext, **args: object) -> None:
        """Bind the arguments and enter the start state (runs its init hooks and checks).

        Raises:
            SkillStringError: If an argument is unknown, missing or of the wrong type.
            SkillDefinitionError: If the class has no states.
        """
        cls = type(self)
        if not cls._state_names:
            raise SkillDefinitionError(f"skill class {cls.__qualname__} has no states")
        self.ctx = ctx
        self.status = SkillStatus.S_RUNNING
        self.error = ""
        self.trace: deque[TraceEntry] = deque(maxlen=TRACE_LENGTH)
        self.current = cls._state_names[0]
        self.sub: Skill | None = None
        self._entered = 0.0
        self._in_state = False
        self._cycle_transitions = 0
        checked = check_arguments(cls, args)

        def begin() -> None:
            self.setup(**checked)
            self._enter(self.current, time=self.ctx.now())

        self._run(begin)

    def setup(self, *args: Any, **kwargs: Any) -> None:
        """Take the skill string's arguments (override with named, annotated parameters)."""

    # helpers for skill code ------------------------------------------------------

    @overload
    def reader(self, type: type[IfaceT], id: str) -> IfaceT: ...
    @overload
    def reader(self, type: str, id: str) -> Interface: ...
    def reader(self, type: type[Interface] | str, id: str) -> Interface:
        """A reader of ``type::id``, opened once per skiller and kept open (then ``read()``)."""
        iface = self.ctx.interface(type, id, writer=False)
        iface.read()
        return iface

    @overload
    def writer(self, type: type[IfaceT], id: str) -> IfaceT: ...
    @overload
    def writer(self, type: str, id: str) -> Interface: ...
    def writer(self, type: type[Interface] | str, id: str) -> Interface:
        """The writer of ``type::id``, opened once per skiller and kept open."""
        return self.ctx.interface(type, id, writer=True)

    def time_in_state(self) -> float:
        """Seconds of clock time since the active state was entered."""
        return self.ctx.now() - self._entered

    def fail(self, error: str) -> NoReturn:
        """Fail now with ``error`` (from a hook or condition; leaves to FAILED at once)."""
        raise _Failure(error)

    @property
    def running(self) -> bool:
        """True while the status is RUNNING."""
        return self.status is SkillStatus.S_RUNNING

    def step(self) -> SkillStatus:
        """Run one cycle: the active state's loop, then its transitions (chained, bounded).

        A skill that ended is not run again; the status is returned unchanged.
        """
        if self.status is not SkillStatus.S_RUNNING:
            return self.status
        self._cycle_transitions = 0
        self._run(self._cycle)
        return self.status

    def reset(self) -> None:
        """Stop the skill: run the exit hooks of the active state (and of a running sub-skill)."""
        if self.sub is not None:
            self.sub.reset()
            self.sub = None
        if self.status is SkillStatus.S_RUNNING:
            self.status = SkillStatus.S_INACTIVE
            if not self._in_state:
                return
            try:
                self._hooks_of("exit", self.current)
            except Exception as e:  # noqa: BLE001 - skill code: logged, the reset goes on
                self.ctx.log_warn(f"skill {self.name}: exit of {self.current} failed on reset: {e}")

    def active_path(self) -> list[str]:
        """The active state and those of running sub-skills: ``["goto:MOVING", ...]``."""
        path = [f"{self.name}:{self.current}"]
        if self.sub is not None:
            path += self.sub.active_path()
        return path

    # internals ----------------------------------------------------------------------

    def _run(self, fn: Callable[[], None]) -> None:
        try:
            fn()
        except _Failure as f:
            self._fail(str(f))
        except SkillStringError as e:
            self._fail(str(e))
        except Exception as e:  # noqa: BLE001 - skill code: the skill fails with the error
            self._fail(f"state {self.current}: {type(e).__name__}: {e}")

    def _fail(self, error: str) -> None:
        if self.sub is not None:
            self.sub.reset()
            self.sub = None
        if not self.error:
            self.error = error
        if self.current not in (FINAL, FAILED):
            src = self.current
            if self._in_state:
                self._in_state = False
                try:
                    self._hooks_of("exit", src)
                except Exception as e:  # noqa: BLE001 - skill code: logged, the skill still fails cleanly
                    self.ctx.log_warn(f"skill {self.name}: exit of {src} failed: {e}")
            self.current = FAILED
            self.trace.append(TraceEntry(src, FAILED, f"error: {self.error}", self.ctx.now()))
        self.status = SkillStatus.S_FAILED

    def _hooks_of(self, kind: str, state: str) -> None:
        for fn in type(self)._hooks.get((kind, state), ()):
            fn(self)

    def _cycle(self) -> None:
        state = self.current
        sub = self.sub
        if sub is not None:
            outcome = sub.step()
            if outcome is SkillStatus.S_FINAL:
                self.sub = None
                self._transition(type(self)._subskills[state].final_to, f"{sub.name} final")
                return
            if outcome is SkillStatus.S_FAILED:
                self.sub = None
                if not self.error and type(self)._subskills[state].failed_to == FAILED:
                    self.error = f"{sub.name}: {sub.error}" if sub.error else f"{sub.name} failed"
                self._transition(type(self)._subskills[state].failed_to, f"{sub.name} failed")
                return
        self._hooks_of("loop", state)
        if self.current == state:
            self._check(entering=False)

    def _check(self, entering: bool) -> None:
        now = self.ctx.now()
        for t in type(self)._by_src.get(self.current, ()):
            if t.precond is not None:
                if entering and t.precond(self):
                    self._transition(t.dst, t.label())
                    return
            elif t.timeout is not None:
                if now - self._entered >= t.timeout:
                    self._transition(t.dst, t.label())
                    return
            elif t.cond is True or (callable(t.cond) and t.cond(self)):
                self._transition(t.dst, t.label())
                return

    def _transition(self, dst: str, reason: str) -> None:
        self._cycle_transitions += 1
        src = self.current
        if self._cycle_transitions > MAX_CHAINED_TRANSITIONS:
            raise _Failure(
                f"more than {MAX_CHAINED_TRANSITIONS} chained transitions in one cycle "
                f"(last {src} -> {dst}): the state machine loops without waiting"
            )
        if self.sub is not None:  # left by a transition of its own while the sub-skill ran
            self.sub.reset()
            self.sub = None
        self._in_state = False
        self._hooks_of("exit", src)
        now = self.ctx.now()
        self.trace.append(TraceEntry(src, dst, reason, now))
        if dst == FAILED and not self.error:
            self.error = reason
        self._enter(dst, now)

    def _enter(self, state: str, time: float) -> None:
        self.current = state
        self._entered = time
        self._in_state = state not in (FINAL, FAILED)
        if state == FINAL:
            self._hooks_of("init", state)
            self.status = SkillStatus.S_FINAL
            return
        if state == FAILED:
            self._hooks_of("init", state)
            if not self.error:
                self.error = "failed"
            self.status = SkillStatus.S_FAILED
            return
        self._hooks_of("init", state)
        if self.current != state:
            return
        sub = type(self)._subskills.get(state)
        if sub is not None:
            args = sub.args(self) if callable(sub.args) else sub.args
            self.sub = self.ctx.create(sub.skill, dict(args))
            if self.sub.status is not SkillStatus.S_RUNNING:
                self._cycle()
                return
        self._check(entering=True)


def check_arguments(cls: type[Skill], args: Mapping[str, object]) -> dict[str, object]:
    """``args`` checked against the parameters of ``cls.setup``.

    Ints are accepted for ``float`` parameters (and converted). Annotations other than
    ``float``, ``int``, ``str`` and ``bool`` are not checked.

    Raises:
        SkillStringError: For an unknown, missing or mistyped argument.
    """
    params = {p.name: p for p in cls.parameters()}
    text = f"{cls.name}({', '.join(f'{k}={v!r}' for k, v in args.items())})"
    for key in args:
        if key not in params:
            known = ", ".join(params) or "none"
            raise SkillStringError(
                f"skill {cls.name}: unknown argument {key!r} (parameters: {known})",
                text=text,
                skill=cls.name,
            )
    out: dict[str, object] = {}
    for name, p in params.items():
        if name not in args:
            if p.default is p.empty:
                raise SkillStringError(
                    f"skill {cls.name}: missing argument {name!r}", text=text, skill=cls.name
                )
            continue
        out[name] = _check_type(cls, name, _annotation(cls, p), args[name], text)
    return out


def _annotation(cls: type[Skill], p: inspect.Parameter) -> object:
    ann = p.annotation
    if isinstance(ann, str):
        return {"float": float, "int": int, "str": str, "bool": bool}.get(ann.strip(), None)
    return ann if ann is not p.empty else None


def _check_type(cls: type[Skill], name: str, ann: object, value: object, text: str) -> object:
    if ann is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif ann is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif ann in (str, bool):
        if isinstance(value, ann):
            return value
    else:
        return value
    raise SkillStringError(
        f"skill {cls.name}: argument {name!r} must be {ann.__name__}, got {value!r}",
        text=text,
        skill=cls.name,
    )
