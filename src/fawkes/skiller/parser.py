"""Skill strings: one or more skill calls in Python call syntax, parsed with :mod:`ast`.

``goto(x=1.0, y=2.0)`` or ``say(text="hello"); wait(seconds=2)``: each call names a skill
and gives literal keyword arguments (numbers, strings, booleans, None, and lists, tuples or
dicts of them). The text is **parsed**, never evaluated: anything else (attribute access,
names as values, nested calls, operators other than a sign on a number, positional
arguments) is refused with a :class:`~fawkes.errors.SkillStringError` that says what and
where, so a skill string cannot run code.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field

from fawkes.errors import SkillStringError

__all__ = ["MAX_SKILL_STRING", "SkillCall", "parse_skill_string"]

MAX_SKILL_STRING = 4096
"""Longest skill string accepted (characters)."""


@dataclass(frozen=True, slots=True)
class SkillCall:
    """One parsed call ``name(key=value, ...)``.

    Attributes:
        name: The skill's name.
        args: The keyword arguments (literal values).
    """

    name: str
    args: dict[str, object] = field(default_factory=dict)

    def __str__(self) -> str:
        return f"{self.name}({', '.join(f'{k}={v!r}' for k, v in self.args.items())})"


def _where(node: ast.AST) -> str:
    return f"column {getattr(node, 'col_offset', 0) + 1}"


def parse_skill_string(text: str) -> list[SkillCall]:
    """The calls of a skill string, in order.

    Raises:
        SkillStringError: For a syntax error, an empty string, or anything but skill calls
            with literal keyword arguments.
    """
    if not isinstance(text, str):
        raise SkillStringError(f"a skill string must be text, got {text!r}", text=str(text))
    if len(text) > MAX_SKILL_STRING:
        raise SkillStringError(
            f"skill string of {len(text)} characters exceeds {MAX_SKILL_STRING}", text=text[:80]
        )
    try:
        tree = ast.parse(text, mode="exec")
    except SyntaxError as e:
        raise SkillStringError(
            f"syntax error in skill string {text!r} at column {e.offset or 0}: {e.msg}", text=text
        ) from None
    except ValueError as e:  # e.g. NUL characters
        raise SkillStringError(f"skill string {text!r} cannot be parsed: {e}", text=text) from None
    calls: list[SkillCall] = []
    for stmt in tree.body:
        if not isinstance(stmt, ast.Expr) or not isinstance(stmt.value, ast.Call):
            raise SkillStringError(
                f"skill string {text!r}: expected skill calls like goto(x=1.0, y=2.0), "
                f"got a {type(stmt).__name__} at {_where(stmt)}",
                text=text,
            )
        call = stmt.value
        if not isinstance(call.func, ast.Name):
            raise SkillStringError(
                f"skill string {text!r}: a skill is called by its plain name, "
                f"not {ast.unparse(call.func)!r}",
                text=text,
            )
        name = call.func.id
        if call.args:
            raise SkillStringError(
                f"skill string {text!r}: skill {name} takes keyword arguments only "
                f"(name=value), got a positional argument at {_where(call.args[0])}",
                text=text,
                skill=name,
            )
        args: dict[str, object] = {}
        for kw in call.keywords:
            if kw.arg is None:
                raise SkillStringError(
                    f"skill string {text!r}: **-arguments are not allowed", text=text, skill=name
                )
            if kw.arg in args:
                raise SkillStringError(
                    f"skill string {text!r}: argument {kw.arg!r} given twice", text=text, skill=name
                )
            args[kw.arg] = _literal(text, name, kw.arg, kw.value)
        calls.append(SkillCall(name, args))
    if not calls:
        raise SkillStringError("the skill string is empty", text=text)
    return calls


def _literal(text: str, skill: str, key: str, node: ast.expr) -> object:
    try:
        return ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        raise SkillStringError(
            f"skill string {text!r}: argument {key}={ast.unparse(node)} of skill {skill} is "
            "not a literal (numbers, strings, True/False/None, lists, tuples, dicts)",
            text=text,
            skill=skill,
        ) from None
