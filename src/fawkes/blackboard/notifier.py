"""The notifier: listener bookkeeping every blackboard shares (Fawkes' ``BlackBoardNotifier``).

Two halves, used by the local, the Zenoh and the Fawkes-protocol blackboards alike:

* :class:`ListenerEntries` — the per-uid (or per-instance) lists of ``(listener, instance)``
  entries for data, message, reader and writer events, kept as immutable tuples so the data
  path reads them without a lock;
* :class:`ListenerRegistry` — the blackboard side: ``register_listener`` /
  ``update_listener`` / ``unregister_listener`` and the observers, distributing a listener's
  registered instances onto the entries of their records.

:func:`call_safely` runs one callback so that an exception is logged with its traceback and
breaks nothing else.
"""

from __future__ import annotations

import abc
import logging
import threading
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

from fawkes.blackboard.interface_listener import (
    BBIL_FLAG_ALL,
    BBIL_FLAG_DATA,
    BBIL_FLAG_MESSAGES,
    BBIL_FLAG_READER,
    BBIL_FLAG_WRITER,
    BlackBoardInterfaceListener,
)
from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface

__all__ = ["Entry", "ListenerEntries", "ListenerRegistry", "call_safely"]

_log = logging.getLogger("fawkes.blackboard")

Entry = tuple[BlackBoardInterfaceListener, "Interface"]

#: (flag, the listener's list of instances, the ListenerEntries attribute) per event kind.
_GROUPS = (
    (BBIL_FLAG_DATA, "_bbil_data", "data_listeners"),
    (BBIL_FLAG_MESSAGES, "_bbil_messages", "msg_listeners"),
    (BBIL_FLAG_READER, "_bbil_readers", "reader_listeners"),
    (BBIL_FLAG_WRITER, "_bbil_writers", "writer_listeners"),
)


def call_safely(what: str, listener: object, fn: Callable[..., object], *args: object) -> object:
    """Run a listener callback ``fn(*args)``; log (with traceback) and swallow what it raises."""
    try:
        return fn(*args)
    except Exception:  # noqa: BLE001 - listener dispatch: a listener's bug is logged, the others still run
        _failed(what, listener)
        return None


def _failed(what: str, listener: object) -> None:
    """Log the exception a listener callback just raised (what :func:`call_safely` logs)."""
    name = getattr(listener, "bbil_name", type(listener).__name__)
    _log.exception("%s of %s raised an exception (ignored)", what, name)


#: A data listener resolved: (data_refreshed, data_changed or None, instance, listener).
_DataCall = tuple[
    Callable[["Interface"], None], Callable[["Interface"], None] | None, "Interface", object
]
_NOOP_CHANGED = BlackBoardInterfaceListener.bb_interface_data_changed


class ListenerEntries:
    """The listener entries of one record, by event kind.

    Attributes:
        data_listeners: Entries for data refreshed/changed events.
        msg_listeners: Entries for message events (on writing instances).
        reader_listeners: Entries for reader added/removed events.
        writer_listeners: Entries for writer added/removed events.
        notify_writes: True if ``write()`` must call the record's ``notify_write``.
    """

    __slots__ = (
        "_data_calls",
        "_data_listeners",
        "msg_listeners",
        "notify_writes",
        "reader_listeners",
        "writer_listeners",
    )

    def __init__(self) -> None:
        self._data_listeners: tuple[Entry, ...] = ()
        self._data_calls: tuple[_DataCall, ...] = ()
        self.msg_listeners: tuple[Entry, ...] = ()
        self.reader_listeners: tuple[Entry, ...] = ()
        self.writer_listeners: tuple[Entry, ...] = ()
        self.notify_writes = False

    @property
    def data_listeners(self) -> tuple[Entry, ...]:
        """Entries for data refreshed/changed events."""
        return self._data_listeners

    @data_listeners.setter
    def data_listeners(self, entries: tuple[Entry, ...]) -> None:
        # Each write fires these: resolve the bound callbacks once per change of the entries
        # (a listener's *data changed* left out when it keeps the base class's no-op).
        calls: list[_DataCall] = []
        for listener, own in entries:
            changed: Callable[[Interface], None] | None = listener.bb_interface_data_changed
            if getattr(changed, "__func__", None) is _NOOP_CHANGED:
                changed = None
            calls.append((listener.bb_interface_data_refreshed, changed, own, listener))
        self._data_listeners = entries
        self._data_calls = tuple(calls)

    def add_entry(self, attr: str, listener: BlackBoardInterfaceListener, iface: Interface) -> None:
        """Append ``(listener, iface)`` to the entries named ``attr``."""
        setattr(self, attr, (*getattr(self, attr), (listener, iface)))
        self.refresh_flags()

    def refresh_flags(self) -> None:
        """Recompute derived state after a change (``notify_writes``: data listeners exist)."""
        self.notify_writes = bool(self.data_listeners)

    def _filter(self, keep: Callable[[Entry], bool]) -> None:
        self.data_listeners = tuple(e for e in self.data_listeners if keep(e))
        self.msg_listeners = tuple(e for e in self.msg_listeners if keep(e))
        self.reader_listeners = tuple(e for e in self.reader_listeners if keep(e))
        self.writer_listeners = tuple(e for e in self.writer_listeners if keep(e))
        self.refresh_flags()

    def drop_listener(self, listener: BlackBoardInterfaceListener) -> None:
        """Remove every entry of ``listener``."""
        self._filter(lambda e: e[0] is not listener)

    def drop_instance(self, iface: Interface) -> None:
        """Remove every entry registered on the (closing) instance ``iface``."""
        self._filter(lambda e: e[1] is not iface)

    def fire_data(self, changed: bool) -> None:
        """Data listeners: each gets *refreshed*, then *changed* if ``changed``, in order.

        A listener's exception is logged (as :func:`call_safely` does) and the others still
        run. The callbacks are the ones resolved when the entries last changed.
        """
        for refreshed, on_changed, own, listener in self._data_calls:
            try:
                refreshed(own)
            except Exception:  # noqa: BLE001 - listener dispatch: a listener's bug is logged, the others still run
                _failed("bb_interface_data_refreshed", listener)
            if changed and on_changed is not None:
                try:
                    on_changed(own)
                except Exception:  # noqa: BLE001 - listener dispatch: as above
                    _failed("bb_interface_data_changed", listener)

    def drop_all(self) -> None:
        """Remove every entry."""
        self._filter(lambda e: False)


class ListenerRegistry(abc.ABC):
    """The listener and observer registration of a blackboard.

    A blackboard mixing this in provides ``_lock`` (an ``RLock``), calls
    :meth:`_init_registry`, and implements :meth:`_entries_of` (the live record holding an
    instance's entries) and :meth:`_all_entries`.
    """

    _lock: threading.RLock

    def _init_registry(self) -> None:
        self._listeners: dict[int, tuple[BlackBoardInterfaceListener, int]] = {}
        # The records each listener has entries in (by listener id): detaching visits only
        # those, so closing many instances each with its own listener stays linear.
        self._attached: dict[int, dict[int, ListenerEntries]] = {}
        self._observers: list[BlackBoardInterfaceObserver] = []

    @abc.abstractmethod
    def _entries_of(self, iface: Interface) -> ListenerEntries | None:
        """The entries ``iface``'s events are delivered from, or None if it is not live here."""

    @abc.abstractmethod
    def _all_entries(self) -> Iterable[ListenerEntries]:
        """Every record with listener entries."""

    def _attach(self, listener: BlackBoardInterfaceListener, flags: int) -> None:
        attached = self._attached.setdefault(id(listener), {})
        for flag, source, attr in _GROUPS:
            if flags & flag:
                for iface in getattr(listener, source):
                    entries = self._entries_of(iface)
                    if entries is not None:
                        entries.add_entry(attr, listener, iface)
                        attached[id(entries)] = entries

    def _attach_instance(
        self, iface: Interface, entries: ListenerEntries, replaces: object = None
    ) -> None:
        """Give ``entries``, a new record of ``iface``, every registered listener of ``iface``.

        For a backend that binds a live instance to a new record (a remote instance re-opened
        after a reconnection): called before the record gets its first event, so no event of
        the new record finds the listeners missing. ``replaces`` is the record it had before;
        the listeners forget it.
        """
        with self._lock:
            for listener, flags in self._listeners.values():
                if replaces is not None:
                    self._attached.get(id(listener), {}).pop(id(replaces), None)
                hit = False
                for flag, source, attr in _GROUPS:
                    if flags & flag and any(i is iface for i in getattr(listener, source)):
                        entries.add_entry(attr, listener, iface)
                        hit = True
                if hit:
                    self._attached.setdefault(id(listener), {})[id(entries)] = entries

    def _detach(self, listener: BlackBoardInterfaceListener) -> None:
        for entries in self._attached.pop(id(listener), {}).values():
            entries.drop_listener(listener)

    def register_listener(
        self, listener: BlackBoardInterfaceListener, flags: int = BBIL_FLAG_ALL
    ) -> None:
        """Register ``listener`` for the event kinds in ``flags`` (``BBIL_FLAG_*``).

        Raises:
            ValueError: If the listener is registered already.
        """
        with self._lock:
            if id(listener) in self._listeners:
                raise ValueError(f"listener {listener.bbil_name!r} is registered already")
            self._listeners[id(listener)] = (listener, flags)
            self._attach(listener, flags)

    def update_listener(self, listener: BlackBoardInterfaceListener, flags: int) -> None:
        """Re-read the listener's interface lists and apply ``flags``."""
        with self._lock:
            self._detach(listener)
            self._listeners[id(listener)] = (listener, flags)
            self._attach(listener, flags)

    def unregister_listener(self, listener: BlackBoardInterfaceListener) -> None:
        """Stop delivering events to ``listener`` (a no-op if not registered)."""
        with self._lock:
            if self._listeners.pop(id(listener), None) is not None:
                self._detach(listener)

    def register_observer(self, observer: BlackBoardInterfaceObserver) -> None:
        """Register ``observer`` (a no-op if registered already)."""
        with self._lock:
            if all(o is not observer for o in self._observers):
                self._observers.append(observer)

    def unregister_observer(self, observer: BlackBoardInterfaceObserver) -> None:
        """Stop delivering events to ``observer``."""
        with self._lock:
            self._observers = [o for o in self._observers if o is not observer]

    def _observers_matching(
        self, created: bool, type_name: str, ident: str
    ) -> list[BlackBoardInterfaceObserver]:
        """The observers of creation (or destruction) of ``type_name::ident``."""
        with self._lock:
            return [o for o in self._observers if o._bbio_matches(created, type_name, ident)]
