"""``SyncPointManager``: hands out the syncpoints of one Application and keeps their tree.

C++ Fawkes' ``fawkes::SyncPointManager``: every thread with the SyncPointManagerAspect shares
one manager. ``get_syncpoint(component, "/a/b")`` creates ``/a/b`` if needed, together with
its parents ``/a`` and ``/``, and makes ``component`` hold ``/a/b`` (and watch the parents);
``release_syncpoint`` gives it back.
"""

from __future__ import annotations

import threading

from fawkes.core.syncpoint import SyncPoint, SyncPointStatistics, validate_identifier
from fawkes.errors import (
    SyncPointAlreadyRegisteredError,
    SyncPointInvalidComponentError,
    SyncPointReleasedByOwnerError,
)

__all__ = ["SyncPointManager"]


def _parent_identifier(identifier: str) -> str:
    """``/a/b`` -> ``/a``, ``/a`` -> ``/``."""
    pos = identifier.rfind("/")
    return identifier[:pos] if pos > 0 else "/"


class SyncPointManager:
    """Creates, shares and releases the syncpoints of one Application (thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._syncpoints: dict[str, SyncPoint] = {}

    def get_syncpoint(self, component: str, identifier: str) -> SyncPoint:
        """Get (creating if needed) the syncpoint ``identifier``, held by ``component``.

        The parents are created and linked too; ``component`` then watches them (it may wait
        on or emit them). Every call must be matched by one :meth:`release_syncpoint`.

        Raises:
            SyncPointInvalidIdentifierError: ``identifier`` is empty, does not start with
                ``/``, or ends with ``/`` (other than ``/`` itself).
            SyncPointInvalidComponentError: ``component`` is empty or not a str.
            SyncPointAlreadyRegisteredError: ``component`` holds this syncpoint already.
        """
        validate_identifier(identifier)
        if not isinstance(component, str) or not component:
            raise SyncPointInvalidComponentError(
                f"invalid component name {component!r} for syncpoint {identifier!r}: "
                "must be a non-empty str",
                syncpoint=identifier,
                component=str(component),
            )
        with self._lock:
            sp = self._get_or_create(identifier)
            if component in sp._holders:
                raise SyncPointAlreadyRegisteredError(
                    f"component {component!r} already holds syncpoint {identifier!r}",
                    syncpoint=identifier,
                    component=component,
                )
            sp._holders.add(component)
            node: SyncPoint | None = sp
            while node is not None:
                node._add_watcher(component)
                node = node.parent
            return sp

    def release_syncpoint(self, component: str, syncpoint: SyncPoint) -> None:
        """Give back a syncpoint ``component`` got from :meth:`get_syncpoint`.

        If ``component`` is still a registered emitter of it, it is unregistered first (so no
        waiter waits for it any longer). The syncpoint itself stays known to the manager.

        Raises:
            SyncPointReleasedByOwnerError: ``component`` does not hold ``syncpoint`` (never
                got it, released it already, or it belongs to another manager).
        """
        with self._lock:
            identifier = syncpoint.get_identifier()
            if (
                self._syncpoints.get(identifier) is not syncpoint
                or component not in syncpoint._holders
            ):
                raise SyncPointReleasedByOwnerError(
                    f"component {component!r} released syncpoint {identifier!r} which it "
                    "does not hold",
                    syncpoint=identifier,
                    component=component,
                )
            if component in syncpoint._direct_emitters:
                syncpoint.unregister_emitter(component)
            syncpoint._holders.discard(component)
            node: SyncPoint | None = syncpoint
            while node is not None:
                node._drop_watcher(component)
                node = node.parent

    def get_syncpoints(self) -> list[SyncPoint]:
        """All syncpoints known, sorted by identifier."""
        with self._lock:
            return [self._syncpoints[k] for k in sorted(self._syncpoints)]

    def statistics(self) -> list[SyncPointStatistics]:
        """The statistics of every syncpoint, sorted by identifier."""
        return [sp.statistics() for sp in self.get_syncpoints()]

    def _get_or_create(self, identifier: str) -> SyncPoint:
        sp = self._syncpoints.get(identifier)
        if sp is None:
            parent = (
                None if identifier == "/" else self._get_or_create(_parent_identifier(identifier))
            )
            sp = SyncPoint(identifier, parent)
            self._syncpoints[identifier] = sp
        return sp
