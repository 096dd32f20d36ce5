"""``BlackBoardInterfaceObserver``: callbacks for interfaces being created and destroyed.

An observer names glob patterns of type and id (``*``, ``?``, ``[...]``); the blackboard calls
``bb_interface_created`` once per new uid (the first opening) and ``bb_interface_destroyed``
once when the last instance of a uid closes.
"""

from __future__ import annotations

from fnmatch import fnmatchcase

__all__ = ["BlackBoardInterfaceObserver"]


class BlackBoardInterfaceObserver:
    """Base class of blackboard interface observers."""

    def __init__(self) -> None:
        self._bbio_create: list[tuple[str, str]] = []
        self._bbio_destroy: list[tuple[str, str]] = []

    def bbio_add_observed_create(self, type_pattern: str, id_pattern: str = "*") -> None:
        """Observe creation of interfaces whose type and id match the glob patterns."""
        self._bbio_create.append((type_pattern, id_pattern))

    def bbio_add_observed_destroy(self, type_pattern: str, id_pattern: str = "*") -> None:
        """Observe destruction of interfaces whose type and id match the glob patterns."""
        self._bbio_destroy.append((type_pattern, id_pattern))

    def _bbio_matches(self, created: bool, type_name: str, ident: str) -> bool:
        pats = self._bbio_create if created else self._bbio_destroy
        return any(fnmatchcase(type_name, t) and fnmatchcase(ident, i) for t, i in pats)

    def bb_interface_created(self, type: str, id: str) -> None:
        """An interface ``type::id`` was created (its first instance was opened)."""

    def bb_interface_destroyed(self, type: str, id: str) -> None:
        """The last instance of ``type::id`` was closed; the interface is gone."""
