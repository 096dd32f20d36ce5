"""``SkillContext``: what running skills use — blackboard, clock, logger and the skill registry.

The skiller plugin makes one from its thread's aspects; a test makes one from a
:class:`~fawkes.testing.Harness` (``SkillContext(h.blackboard, h.app.clock)``) and steps
executions itself. Interfaces skills open through :meth:`SkillContext.interface` are opened
once and stay open until :meth:`SkillContext.close`, across skill runs and reloads.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from fawkes.errors import SkillStringError
from fawkes.skiller.hsm import Skill, SkillStatus, check_arguments
from fawkes.skiller.parser import SkillCall, parse_skill_string
from fawkes.skiller.registry import SkillRegistry

if TYPE_CHECKING:
    from fawkes.blackboard.blackboard import BlackBoard
    from fawkes.clock.clock import Clock
    from fawkes.interface.interface import Interface
    from fawkes.logging.logger import ComponentLogger, Logger

__all__ = ["SkillContext", "SkillExecution"]


class SkillContext:
    """The environment of skills.

    Args:
        blackboard: Where skills open interfaces (e.g. the thread's owner-tagged view).
        clock: The clock (``now().to_float()``): the application's, so a fake clock or
            simulated time drives timeouts.
        registry: The skills (default: a registry with the built-in skills).
        logger: A ``fawkes.logging`` logger (``log_info``/``log_warn``), or None.
        component: The component name used in log lines.
    """

    def __init__(
        self,
        blackboard: BlackBoard,
        clock: Clock,
        registry: SkillRegistry | None = None,
        logger: Logger | ComponentLogger | None = None,
        component: str = "skiller",
    ) -> None:
        self.blackboard = blackboard
        self.clock = clock
        self.registry = registry if registry is not None else SkillRegistry.with_builtins()
        self.logger = logger
        self.component = component
        self._interfaces: dict[tuple[str, str, bool], Interface] = {}

    def now(self) -> float:
        """The clock's time in seconds."""
        return float(self.clock.now().to_float())

    def interface(self, type: str | type[Interface], id: str, writer: bool) -> Interface:
        """The cached reader (or writer) of ``type::id``, opened on first use."""
        type_name = type if isinstance(type, str) else type.type_name()
        key = (type_name, id, writer)
        iface = self._interfaces.get(key)
        if iface is None or not iface.is_valid():
            if writer:
                iface = self.blackboard.open_for_writing(type, id)
            else:
                iface = self.blackboard.open_for_reading(type, id)
            self._interfaces[key] = iface
        return iface

    def opened(self) -> list[str]:
        """Uids of the interfaces skills opened (readers and writers)."""
        return [f"{t}::{i}" for (t, i, _w) in self._interfaces]

    def create(self, name: str, args: dict[str, object]) -> Skill:
        """A new running instance of skill ``name`` with ``args``.

        Raises:
            SkillStringError: If there is no such skill or an argument is bad.
        """
        cls = self.registry.get(name)
        if cls is None:
            known = ", ".join(self.registry.names()) or "none"
            raise SkillStringError(
                f"unknown skill {name!r} (known skills: {known})", text=name, skill=name
            )
        return cls(self, **args)

    def execute(self, text: str) -> SkillExecution:
        """Parse ``text`` and start its calls (each one's start state is entered).

        Raises:
            SkillStringError: For a syntax error, an unknown skill or a bad argument (nothing
                is started then).
        """
        calls = parse_skill_string(text)
        for c in calls:
            cls = self.registry.get(c.name)
            if cls is None:
                known = ", ".join(self.registry.names()) or "none"
                raise SkillStringError(
                    f"unknown skill {c.name!r} (known skills: {known})", text=text, skill=c.name
                )
            try:
                check_arguments(cls, c.args)
            except SkillStringError as e:
                raise SkillStringError(str(e), text=text, skill=c.name) from None
        return SkillExecution(self, text, calls)

    def log_info(self, text: str) -> None:
        """Log an info line (if there is a logger)."""
        if self.logger is not None:
            self.logger.log_info(self.component, text)

    def log_warn(self, text: str) -> None:
        """Log a warning (if there is a logger)."""
        if self.logger is not None:
            self.logger.log_warn(self.component, text)

    def close(self) -> None:
        """Close every interface skills opened."""
        for iface in self._interfaces.values():
            try:
                self.blackboard.close(iface)
            except Exception as e:  # noqa: BLE001 - cleanup: logged, the rest still close
                self.log_warn(f"closing {iface.uid()} failed: {e}")
        self._interfaces.clear()


class SkillExecution:
    """One skill string being run: its calls run side by side, each a :class:`Skill`.

    The status is FAILED as soon as one call fails (the others are reset), FINAL when all
    are final, RUNNING otherwise. Once ended, :meth:`step` does nothing.

    Attributes:
        text: The skill string.
        calls: Its parsed calls.
        skills: The running instances, one per call.
        status: The combined status.
        error: The first failure's error text (prefixed with the skill name).
    """

    def __init__(self, ctx: SkillContext, text: str, calls: list[SkillCall]) -> None:
        self.ctx = ctx
        self.text = text
        self.calls = calls
        self.skills: list[Skill] = []
        self.status = SkillStatus.S_RUNNING
        self.error = ""
        for c in calls:
            self.skills.append(ctx.create(c.name, dict(c.args)))
        self._update()

    def step(self) -> SkillStatus:
        """Run one cycle of every running call; the combined status."""
        if self.status is not SkillStatus.S_RUNNING:
            return self.status
        for s in self.skills:
            s.step()
            if s.status is SkillStatus.S_FAILED:
                break
        self._update()
        return self.status

    def _update(self) -> None:
        for s in self.skills:
            if s.status is SkillStatus.S_FAILED:
                self.status = SkillStatus.S_FAILED
                self.error = s.error if s.error.startswith(s.name) else f"{s.name}: {s.error}"
                for other in self.skills:
                    if other is not s:
                        other.reset()
                return
        if all(s.status is SkillStatus.S_FINAL for s in self.skills):
            self.status = SkillStatus.S_FINAL

    def reset(self) -> None:
        """Stop every call (exit hooks of their active states); status INACTIVE."""
        for s in self.skills:
            s.reset()
        if self.status is SkillStatus.S_RUNNING:
            self.status = SkillStatus.S_INACTIVE

    def snapshot(self) -> dict[str, object]:
        """What tools show: per call the skill, active state, status, error, trace, graph."""
        out = []
        for s in self.skills:
            out.append(
                {
                    "skill": s.name,
                    "state": s.current,
                    "active": s.active_path(),
                    "status": s.status.name,
                    "error": s.error,
                    "trace": [
                        {"src": t.src, "dst": t.dst, "reason": t.reason, "time": t.time}
                        for t in s.trace
                    ],
                    "graph": type(s).graph(),
                    "sub": _sub_snapshot(s.sub),
                }
            )
        return {"text": self.text, "status": self.status.name, "error": self.error, "calls": out}


def _sub_snapshot(s: Skill | None) -> dict[str, object] | None:
    if s is None:
        return None
    return {
        "skill": s.name,
        "state": s.current,
        "status": s.status.name,
        "graph": type(s).graph(),
        "sub": _sub_snapshot(s.sub),
    }
