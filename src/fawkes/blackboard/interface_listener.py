"""``BlackBoardInterfaceListener``: callbacks for data, message and reader/writer events.

As in C++ Fawkes, a listener names the interface instances it is interested in
(``bbil_add_*_interface``) and is then registered with the blackboard, together with flags
that choose the kinds of events. Callbacks run synchronously in the thread that caused the
event: the writer's thread for data events, the sender's thread for messages, the opening or
closing thread for reader/writer events. Override only the callbacks you need.
"""

from __future__ import annotations

import uuid
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message

__all__ = [
    "BBIL_FLAG_ALL",
    "BBIL_FLAG_DATA",
    "BBIL_FLAG_MESSAGES",
    "BBIL_FLAG_READER",
    "BBIL_FLAG_WRITER",
    "BlackBoardInterfaceListener",
]

#: Data refreshed / data changed events.
BBIL_FLAG_DATA = 1
#: Message received events (the listener may veto a message).
BBIL_FLAG_MESSAGES = 2
#: Reader added / removed events.
BBIL_FLAG_READER = 4
#: Writer added / removed events.
BBIL_FLAG_WRITER = 8
#: Every kind of event.
BBIL_FLAG_ALL = 15


class BlackBoardInterfaceListener:
    """Base class of blackboard interface listeners.

    Args:
        name: A name for log messages (e.g. the owning thread's name).
    """

    def __init__(self, name: str = "") -> None:
        self.bbil_name = name or type(self).__name__
        self._bbil_data: list[Interface] = []
        self._bbil_messages: list[Interface] = []
        self._bbil_readers: list[Interface] = []
        self._bbil_writers: list[Interface] = []

    # ------------------------------------------------------------------ registration lists

    @staticmethod
    def _add(lst: list[Interface], iface: Interface) -> None:
        if all(i is not iface for i in lst):
            lst.append(iface)

    @staticmethod
    def _remove(lst: list[Interface], iface: Interface) -> None:
        lst[:] = [i for i in lst if i is not iface]

    def bbil_add_data_interface(self, iface: Interface) -> None:
        """Get data refreshed/changed events of ``iface``'s interface."""
        self._add(self._bbil_data, iface)

    def bbil_add_message_interface(self, iface: Interface) -> None:
        """Get message events of ``iface``, which must be the writing instance.

        Raises:
            ValueError: If ``iface`` is a reading instance.
        """
        if not iface.is_writer():
            raise ValueError(
                f"bbil_add_message_interface: {iface.uid()} is a reading instance "
                "(messages are delivered to the writer)"
            )
        self._add(self._bbil_messages, iface)

    def bbil_add_reader_interface(self, iface: Interface) -> None:
        """Get reader added/removed events of ``iface``'s interface."""
        self._add(self._bbil_readers, iface)

    def bbil_add_writer_interface(self, iface: Interface) -> None:
        """Get writer added/removed events of ``iface``'s interface."""
        self._add(self._bbil_writers, iface)

    def bbil_remove_data_interface(self, iface: Interface) -> None:
        """Stop listening for data events of ``iface`` (re-register to take effect)."""
        self._remove(self._bbil_data, iface)

    def bbil_remove_message_interface(self, iface: Interface) -> None:
        """Stop listening for message events of ``iface`` (re-register to take effect)."""
        self._remove(self._bbil_messages, iface)

    def bbil_remove_reader_interface(self, iface: Interface) -> None:
        """Stop listening for reader events of ``iface`` (re-register to take effect)."""
        self._remove(self._bbil_readers, iface)

    def bbil_remove_writer_interface(self, iface: Interface) -> None:
        """Stop listening for writer events of ``iface`` (re-register to take effect)."""
        self._remove(self._bbil_writers, iface)

    # ------------------------------------------------------------------ callbacks

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        """The writer of ``iface``'s interface called ``write()``."""

    def bb_interface_data_changed(self, iface: Interface) -> None:
        """A ``write()`` published values different from the previous one."""

    def bb_interface_message_received(self, iface: Interface, msg: Message) -> bool:
        """A reader enqueued ``msg`` for the writer ``iface``; return False to veto it."""
        return True

    def bb_interface_reader_added(self, iface: Interface, serial: uuid.UUID) -> None:
        """A reader (``serial``) opened ``iface``'s interface."""

    def bb_interface_reader_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        """A reader (``serial``) closed ``iface``'s interface."""

    def bb_interface_writer_added(self, iface: Interface, serial: uuid.UUID) -> None:
        """A writer (``serial``) opened ``iface``'s interface."""

    def bb_interface_writer_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        """The writer (``serial``) closed ``iface``'s interface."""
