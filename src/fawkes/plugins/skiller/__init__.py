"""``skiller``: executes skills (hybrid state machines) at the SKILL hook (SPEC §19).

Writes ``SkillerInterface::Skiller`` with the normative control semantics (skill strings
parsed with ``ast``, exclusive control, StopExec, last ExecSkill of a cycle wins) and
``SkillCatalogInterface::Skiller`` (the skills and the live state, for ``fawkes skill``);
adds the web view's "Skills" page. See :mod:`fawkes.plugins.skiller.thread` and
``docs/skiller.md``.

Config: ``/skiller/paths`` (list of directories with skill files, default none),
``/skiller/reload_interval`` (seconds between checks for changed skill files, 0 = never;
default 1).
"""

from __future__ import annotations

from fawkes.core import Thread
from fawkes.plugin import Plugin
from fawkes.plugins.skiller.thread import SKILLER_ID, SkillerThread

__all__ = ["SKILLER_ID", "SkillerPlugin", "SkillerThread"]


class SkillerPlugin(Plugin):
    """The skill execution engine."""

    description = "Skiller: runs skills (hybrid state machines) on SkillerInterface::Skiller"

    def threads(self) -> list[Thread]:
        return [SkillerThread()]
