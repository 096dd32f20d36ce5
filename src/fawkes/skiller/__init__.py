"""The behaviour engine: skills as hybrid state machines, their registry and skill strings.

``fawkes.skiller`` is the library the ``skiller`` plugin (SPEC §19) runs skills with; see
``docs/skiller.md``. A skill is a :class:`Skill` subclass with ``states`` and ``transitions``
(:class:`T`), :class:`SubSkill` states and ``@on_init/@on_loop/@on_exit`` hooks;
:class:`SkillContext` runs skill strings (:func:`parse_skill_string`) as
:class:`SkillExecution`\\ s; :class:`SkillRegistry` finds skills in the package, the
``fawkes.skills`` entry points and the ``/skiller/paths`` directories.
"""

from fawkes.skiller.catalog import CATALOG_ID, SkillCatalogInterface
from fawkes.skiller.context import SkillContext, SkillExecution
from fawkes.skiller.hsm import (
    FAILED,
    FINAL,
    MAX_CHAINED_TRANSITIONS,
    TRACE_LENGTH,
    Skill,
    SkillStatus,
    SubSkill,
    T,
    TraceEntry,
    check_arguments,
    on_exit,
    on_init,
    on_loop,
)
from fawkes.skiller.parser import SkillCall, parse_skill_string
from fawkes.skiller.registry import ENTRY_POINT_GROUP, SkillRegistry, SkillSource

__all__ = [
    "CATALOG_ID",
    "ENTRY_POINT_GROUP",
    "FAILED",
    "FINAL",
    "MAX_CHAINED_TRANSITIONS",
    "TRACE_LENGTH",
    "Skill",
    "SkillCall",
    "SkillCatalogInterface",
    "SkillContext",
    "SkillExecution",
    "SkillRegistry",
    "SkillSource",
    "SkillStatus",
    "SubSkill",
    "T",
    "TraceEntry",
    "check_arguments",
    "on_exit",
    "on_init",
    "on_loop",
    "parse_skill_string",
]
