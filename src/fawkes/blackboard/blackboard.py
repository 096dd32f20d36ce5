"""``BlackBoard``: the API every blackboard offers (local and remote).

The abstract base names the operations of SPEC §3-§5 once; the backends built on
:class:`~fawkes.blackboard.core.BlackBoardCore` (:class:`LocalBlackBoard`, the Zenoh
``RemoteBlackBoard``, the Fawkes-protocol ``FawkesRemoteBlackBoard``) implement them, and
:class:`OwnedBlackBoard` is the view that ``BlackBoardAspect`` hands to a thread (the same
API, with the thread's name as default owner).
"""

from __future__ import annotations

import abc
import re
from typing import TYPE_CHECKING, TypeVar, overload

from fawkes.blackboard.interface_listener import BBIL_FLAG_ALL
from fawkes.interface.registry import InterfaceRegistry, default

if TYPE_CHECKING:
    from fawkes.blackboard.interface_info import BlackBoardStatistics, InterfaceInfo
    from fawkes.blackboard.interface_listener import BlackBoardInterfaceListener
    from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
    from fawkes.interface.interface import Interface

__all__ = ["BlackBoard", "OwnedBlackBoard", "check_names"]

I = TypeVar("I", bound="Interface")  # noqa: E741

_TYPE_RE = re.compile(r"[A-Za-z0-9]{1,48}")
_ID_RE = re.compile(r"[A-Za-z0-9 _/.\-]{1,64}")


def check_names(type_name: str, ident: str) -> None:
    """Check a type name (1-48 of ``[A-Za-z0-9]``) and id (1-64 of ``[A-Za-z0-9 _/.-]``).

    Raises:
        ValueError: Naming the bad name.
    """
    if not isinstance(type_name, str) or not _TYPE_RE.fullmatch(type_name):
        raise ValueError(
            f"invalid interface type name {type_name!r}: 1 to 48 characters of [A-Za-z0-9]"
        )
    if not isinstance(ident, str) or not _ID_RE.fullmatch(ident):
        raise ValueError(f"invalid interface id {ident!r}: 1 to 64 characters of [A-Za-z0-9 _/.-]")


class BlackBoard(abc.ABC):
    """The blackboard API: open, close, list, listeners and observers.

    Type arguments accept an interface class or a type name (looked up in
    :attr:`interface_types`; unknown names raise ``InterfaceNotFoundError``).

    Attributes:
        interface_types: The interface types that type names are resolved with: the
            process-wide registry unless set (an Application sets its own layer, with the
            XML directories of its configuration).
    """

    interface_types: InterfaceRegistry = default()

    @overload
    def open_for_writing(self, type: type[I], id: str, owner: str | None = None) -> I: ...
    @overload
    def open_for_writing(self, type: str, id: str, owner: str | None = None) -> Interface: ...
    @abc.abstractmethod
    def open_for_writing(
        self, type: type[Interface] | str, id: str, owner: str | None = None
    ) -> Interface:
        """Open the writing instance of ``type::id``, creating the interface if needed."""

    @overload
    def open_for_reading(self, type: type[I], id: str, owner: str | None = None) -> I: ...
    @overload
    def open_for_reading(self, type: str, id: str, owner: str | None = None) -> Interface: ...
    @abc.abstractmethod
    def open_for_reading(
        self, type: type[Interface] | str, id: str, owner: str | None = None
    ) -> Interface:
        """Open a reading instance of ``type::id``, creating the interface if needed."""

    @abc.abstractmethod
    def open_multiple_for_reading(
        self, type_pattern: str, id_pattern: str = "*", owner: str | None = None
    ) -> list[Interface]:
        """Open a reader for every existing interface matching both glob patterns."""

    @abc.abstractmethod
    def close(self, iface: Interface) -> None:
        """Close an instance (the writer's pending messages are dropped)."""

    @abc.abstractmethod
    def list_all(self) -> list[InterfaceInfo]:
        """Every interface, sorted by uid."""

    @abc.abstractmethod
    def list(self, type_pattern: str = "*", id_pattern: str = "*") -> list[InterfaceInfo]:
        """The interfaces whose type and id match the glob patterns, sorted by uid."""

    @abc.abstractmethod
    def register_listener(
        self, listener: BlackBoardInterfaceListener, flags: int = BBIL_FLAG_ALL
    ) -> None:
        """Register a listener for the event kinds in ``flags``."""

    @abc.abstractmethod
    def update_listener(self, listener: BlackBoardInterfaceListener, flags: int) -> None:
        """Re-read the listener's interface lists and use the new ``flags``."""

    @abc.abstractmethod
    def unregister_listener(self, listener: BlackBoardInterfaceListener) -> None:
        """Stop delivering events to ``listener``."""

    @abc.abstractmethod
    def register_observer(self, observer: BlackBoardInterfaceObserver) -> None:
        """Register an observer of interface creation and destruction."""

    @abc.abstractmethod
    def unregister_observer(self, observer: BlackBoardInterfaceObserver) -> None:
        """Stop delivering events to ``observer``."""

    @abc.abstractmethod
    def statistics(self) -> BlackBoardStatistics:
        """Counts of interfaces, instances, listeners and observers."""

    def is_alive(self) -> bool:
        """True while the blackboard can be used (always, for a local blackboard)."""
        return True

    def close_all(self) -> None:  # noqa: B027  # a real default (a view owns nothing), not a stub
        """Close every instance opened through this blackboard (the application's shutdown).

        The default closes nothing: a view (:class:`OwnedBlackBoard`) owns no instances.
        """

    def shutdown(self) -> None:  # noqa: B027  # a real default (nothing to release), not a stub
        """End the blackboard's connection: its instances become invalid (remote blackboards).

        The default does nothing: a local blackboard has no connection, and its instances
        belong to their openers (:meth:`close_all` closes them).
        """

    def with_owner(self, owner: str) -> OwnedBlackBoard:
        """A view of this blackboard that opens instances owned by ``owner`` by default."""
        return OwnedBlackBoard(self, owner)


class OwnedBlackBoard(BlackBoard):
    """A blackboard view with a default owner name (what ``BlackBoardAspect`` provides).

    Args:
        blackboard: The blackboard to delegate to.
        owner: The owner name used when an open call gives none.
    """

    def __init__(self, blackboard: BlackBoard, owner: str) -> None:
        self._bb = blackboard
        self.owner = owner

    @property
    def blackboard(self) -> BlackBoard:
        """The blackboard behind this view."""
        return self._bb

    @property
    def interface_types(self) -> InterfaceRegistry:
        """The interface types of the blackboard behind this view."""
        return self._bb.interface_types

    @interface_types.setter
    def interface_types(self, value: InterfaceRegistry) -> None:
        self._bb.interface_types = value

    @overload
    def open_for_writing(self, type: type[I], id: str, owner: str | None = None) -> I: ...
    @overload
    def open_for_writing(self, type: str, id: str, owner: str | None = None) -> Interface: ...
    def open_for_writing(
        self, type: type[Interface] | str, id: str, owner: str | None = None
    ) -> Interface:
        """Open the writing instance of ``type::id`` (owner: this view's owner)."""
        return self._bb.open_for_writing(type, id, owner or self.owner)

    @overload
    def open_for_reading(self, type: type[I], id: str, owner: str | None = None) -> I: ...
    @overload
    def open_for_reading(self, type: str, id: str, owner: str | None = None) -> Interface: ...
    def open_for_reading(
        self, type: type[Interface] | str, id: str, owner: str | None = None
    ) -> Interface:
        """Open a reading instance of ``type::id`` (owner: this view's owner)."""
        return self._bb.open_for_reading(type, id, owner or self.owner)

    def open_multiple_for_reading(
        self, type_pattern: str, id_pattern: str = "*", owner: str | None = None
    ) -> list[Interface]:
        """Open readers for every matching existing interface (owner: this view's)."""
        return self._bb.open_multiple_for_reading(type_pattern, id_pattern, owner or self.owner)

    def close(self, iface: Interface) -> None:
        """Close an instance."""
        self._bb.close(iface)

    def list_all(self) -> list[InterfaceInfo]:
        """Every interface, sorted by uid."""
        return self._bb.list_all()

    def list(self, type_pattern: str = "*", id_pattern: str = "*") -> list[InterfaceInfo]:
        """Matching interfaces, sorted by uid."""
        return self._bb.list(type_pattern, id_pattern)

    def register_listener(
        self, listener: BlackBoardInterfaceListener, flags: int = BBIL_FLAG_ALL
    ) -> None:
        """Register a listener."""
        self._bb.register_listener(listener, flags)

    def update_listener(self, listener: BlackBoardInterfaceListener, flags: int) -> None:
        """Update a listener."""
        self._bb.update_listener(listener, flags)

    def unregister_listener(self, listener: BlackBoardInterfaceListener) -> None:
        """Unregister a listener."""
        self._bb.unregister_listener(listener)

    def register_observer(self, observer: BlackBoardInterfaceObserver) -> None:
        """Register an observer."""
        self._bb.register_observer(observer)

    def unregister_observer(self, observer: BlackBoardInterfaceObserver) -> None:
        """Unregister an observer."""
        self._bb.unregister_observer(observer)

    def statistics(self) -> BlackBoardStatistics:
        """The statistics of the blackboard behind this view."""
        return self._bb.statistics()

    def is_alive(self) -> bool:
        """True while the blackboard behind this view can be used."""
        return self._bb.is_alive()
