"""``SkillCatalogInterface``: the skiller's list of skills and its live state, for remote tools.

The skiller writes ``SkillCatalogInterface::Skiller``: ``catalog`` is the JSON list of
:meth:`SkillRegistry.describe` (name, doc, parameters, graph, source), ``state`` the JSON
snapshot of the running skill string (active states, trace). ``fawkes skill list`` and
``fawkes skill status`` read it, and ``fawkes skill stop`` sends its StopMessage, through the
ordinary blackboard operations of a running instance (locally or with ``-r``), so no tool
needs a skiller-specific protocol.
"""

from __future__ import annotations

from fawkes.interface import Interface, Message, field, registry

__all__ = ["CATALOG_ID", "SkillCatalogInterface", "register_catalog_type"]

CATALOG_ID = "Skiller"
"""The id the skiller writes the catalogue under."""


class SkillCatalogInterface(Interface):
    """The skills a skiller knows (JSON) and the state of its running skill string (JSON)."""

    catalog: str = field(
        "string", "JSON list of the skills: name, doc, parameters, graph.", length=65536
    )
    state: str = field("string", "JSON snapshot of the running skill string.", length=16384)
    generation: int = field("uint32", "Grows whenever the catalogue changes (reload).")

    class StopMessage(Message):
        """Stop the running skill string if no reader holds exclusive control (for tools whose
        requests each use a reader of their own: acquire, StopExec and release in one)."""


def register_catalog_type() -> None:
    """Make ``SkillCatalogInterface`` known to the interface registry by name (if it is not).

    It is not a C++ Fawkes type, so it is not in :mod:`fawkes.interfaces`; registering it lets
    name-based users (``bb.show``, recorders and their replay in this process) find it.
    """
    if registry.resolve(SkillCatalogInterface.type_name()) is None:
        registry.register(SkillCatalogInterface)


register_catalog_type()
