"""``TrackingBlackBoard``: an owner-tagged view that cleans up after its user.

``BlackBoardAspect`` hands one to every thread. It opens interfaces with the thread's name as
default owner and remembers the instances, listeners and observers it handled, so that
:meth:`TrackingBlackBoard.release_all` (run when the thread is finalised) closes and
unregisters whatever the thread left behind.
"""

from __future__ import annotations

import logging
import threading
from typing import TYPE_CHECKING, TypeVar, overload

from fawkes.blackboard.blackboard import BlackBoard, OwnedBlackBoard
from fawkes.blackboard.interface_listener import BBIL_FLAG_ALL

if TYPE_CHECKING:
    from fawkes.blackboard.interface_listener import BlackBoardInterfaceListener
    from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
    from fawkes.interface.interface import Interface

__all__ = ["TrackingBlackBoard"]

I = TypeVar("I", bound="Interface")  # noqa: E741

_log = logging.getLogger("fawkes.blackboard")


class TrackingBlackBoard(OwnedBlackBoard):
    """An :class:`OwnedBlackBoard` that remembers what it opened and registered."""

    def __init__(self, blackboard: BlackBoard, owner: str) -> None:
        super().__init__(blackboard, owner)
        self._track_lock = threading.Lock()
        self._opened: list[Interface] = []
        self._listeners: list[BlackBoardInterfaceListener] = []
        self._observers: list[BlackBoardInterfaceObserver] = []

    def _keep(self, iface: Interface) -> Interface:
        with self._track_lock:
            self._opened = [i for i in self._opened if i.is_valid()]
            self._opened.append(iface)
        return iface

    @overload
    def open_for_writing(self, type: type[I], id: str, owner: str | None = None) -> I: ...
    @overload
    def open_for_writing(self, type: str, id: str, owner: str | None = None) -> Interface: ...
    def open_for_writing(
        self, type: type[Interface] | str, id: str, owner: str | None = None
    ) -> Interface:
        """Open the writing instance of ``type::id`` (tracked)."""
        return self._keep(super().open_for_writing(type, id, owner))

    @overload
    def open_for_reading(self, type: type[I], id: str, owner: str | None = None) -> I: ...
    @overload
    def open_for_reading(self, type: str, id: str, owner: str | None = None) -> Interface: ...
    def open_for_reading(
        self, type: type[Interface] | str, id: str, owner: str | None = None
    ) -> Interface:
        """Open a reading instance of ``type::id`` (tracked)."""
        return self._keep(super().open_for_reading(type, id, owner))

    def open_multiple_for_reading(
        self, type_pattern: str, id_pattern: str = "*", owner: str | None = None
    ) -> list[Interface]:
        """Open readers for every matching existing interface (tracked)."""
        opened = super().open_multiple_for_reading(type_pattern, id_pattern, owner)
        for iface in opened:
            self._keep(iface)
        return opened

    def register_listener(
        self, listener: BlackBoardInterfaceListener, flags: int = BBIL_FLAG_ALL
    ) -> None:
        """Register a listener (tracked)."""
        super().register_listener(listener, flags)
        with self._track_lock:
            self._listeners.append(listener)

    def unregister_listener(self, listener: BlackBoardInterfaceListener) -> None:
        """Unregister a listener."""
        super().unregister_listener(listener)
        with self._track_lock:
            self._listeners = [li for li in self._listeners if li is not listener]

    def register_observer(self, observer: BlackBoardInterfaceObserver) -> None:
        """Register an observer (tracked)."""
        super().register_observer(observer)
        with self._track_lock:
            self._observers.append(observer)

    def unregister_observer(self, observer: BlackBoardInterfaceObserver) -> None:
        """Unregister an observer."""
        super().unregister_observer(observer)
        with self._track_lock:
            self._observers = [o for o in self._observers if o is not observer]

    def open_instances(self) -> list[Interface]:
        """The instances opened through this view that are still open."""
        with self._track_lock:
            return [i for i in self._opened if i.is_valid()]

    def release_all(self) -> int:
        """Unregister tracked listeners/observers and close tracked open instances.

        Returns:
            How many instances were still open and got closed.
        """
        with self._track_lock:
            listeners, self._listeners = self._listeners, []
            observers, self._observers = self._observers, []
            opened, self._opened = self._opened, []
        for li in listeners:
            self.blackboard.unregister_listener(li)
        for o in observers:
            self.blackboard.unregister_observer(o)
        closed = 0
        for iface in opened:
            was_open = iface.is_valid()
            try:
                self.blackboard.close(iface)  # invalid remote ones too: no re-open later
            except Exception:  # noqa: BLE001 - cleanup of a thread's instances: logged, the rest still close
                _log.exception("closing %s for %s failed", iface.uid(), self.owner)
                continue
            closed += was_open
        return closed
