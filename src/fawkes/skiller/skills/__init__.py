"""The built-in skills: ``wait`` and ``say`` (:mod:`.basic`); ``goto``, ``relgoto`` and ``stop``
for the demo robot's navigator (:mod:`.navigation`)."""

from fawkes.skiller.skills.basic import Say, Wait
from fawkes.skiller.skills.navigation import Goto, RelGoto, Stop

__all__ = ["Goto", "RelGoto", "Say", "Stop", "Wait"]
