"""Shared fixtures of the local blackboard tests (SPEC §3 to §5).

Interface classes come from the XML corpus beside the repository (``<repo>/../shared``, see
``tests/_shared.py``; a fixture that needs it skips the test when it is absent) and from a
small declarative class; helper listener/observer classes that record every callback
are handed out as fixtures so each test module stays self-contained.
"""

from __future__ import annotations

import functools
import threading
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest

from _shared import INTERFACES, require_interfaces
from fawkes.blackboard import (
    BlackBoardInterfaceListener,
    BlackBoardInterfaceObserver,
    LocalBlackBoard,
)
from fawkes.interface import Interface, Message, load_xml, registry
from fawkes.interface import field as ifield
from fawkes.interface import ref as iref

CORPUS = INTERFACES


@functools.cache
def _load(name: str, suffix: bytes = b"") -> type[Interface]:
    """The corpus class ``name`` (loaded once); skips the asking test without the corpus."""
    require_interfaces()
    return load_xml((CORPUS / f"{name}.xml").read_bytes() + suffix)


def _test_v2_cls() -> type[Interface]:
    """Same type name as TestInterface, other bytes → other hash (another "version")."""
    return _load("TestInterface", b"\n<!-- version 2 -->\n")


class SmallInterface(Interface):
    """A small declarative interface for the blackboard tests."""

    value: int = ifield("int32", "A value")
    label: str = ifield("string", "A label", length=16)

    class SetValueMessage(Message):
        """Set the value."""

        value: int = iref()


@pytest.fixture
def bb() -> Iterator[LocalBlackBoard]:
    """A fresh local blackboard, shut down afterwards if it offers that."""
    board = LocalBlackBoard()
    yield board
    for name in ("shutdown", "close_all"):
        fn = getattr(board, name, None)
        if callable(fn):
            fn()
            break


@pytest.fixture
def test_cls() -> type[Interface]:
    """``TestInterface`` loaded from the corpus XML."""
    return _load("TestInterface")


@pytest.fixture
def test_v2_cls() -> type[Interface]:
    """A second ``TestInterface`` class with the same name but another hash."""
    return _test_v2_cls()


@pytest.fixture
def pos_cls() -> type[Interface]:
    """``Position3DInterface`` loaded from the corpus XML."""
    return _load("Position3DInterface")


@pytest.fixture
def switch_cls() -> type[Interface]:
    """``SwitchInterface`` loaded from the corpus XML."""
    return _load("SwitchInterface")


@pytest.fixture
def small_cls() -> type[Interface]:
    """The declarative :class:`SmallInterface`."""
    return SmallInterface


@pytest.fixture
def registered() -> Iterator[None]:
    """Register the test classes by type name; restore the registry afterwards."""
    classes = [
        _load("TestInterface"),
        _load("Position3DInterface"),
        _load("SwitchInterface"),
        SmallInterface,
    ]
    previous: dict[str, Any] = {
        c.type_name(): registry._registered.get(c.type_name()) for c in classes
    }
    for c in classes:
        registry.register(c, replace=True)
    yield
    for name, old in previous.items():
        if old is None:
            registry.unregister(name)
        else:
            registry.register(old, replace=True)


# --------------------------------------------------------------------------- recorders


@dataclass
class Event:
    """One recorded callback."""

    who: str
    kind: str
    iface: Any = None
    arg: Any = None
    thread: str = ""


@dataclass
class EventLog:
    """A thread-safe list of events shared by recorders."""

    events: list[Event] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def add(self, ev: Event) -> None:
        with self.lock:
            self.events.append(ev)

    def kinds(self, who: str | None = None) -> list[str]:
        with self.lock:
            return [e.kind for e in self.events if who is None or e.who == who]

    def of(self, kind: str) -> list[Event]:
        with self.lock:
            return [e for e in self.events if e.kind == kind]

    def clear(self) -> None:
        with self.lock:
            self.events.clear()


class RecordingListener(BlackBoardInterfaceListener):
    """Records every callback; ``accept`` is what message_received returns; ``raise_on``
    names the callbacks that raise after recording."""

    def __init__(
        self,
        name: str,
        log: EventLog | None = None,
        accept: bool = True,
        raise_on: frozenset[str] = frozenset(),
    ) -> None:
        super().__init__(name)
        self.rec_name = name
        self.log = log if log is not None else EventLog()
        self.accept = accept
        self.raise_on = raise_on

    def _rec(self, kind: str, iface: Any, arg: Any = None) -> None:
        self.log.add(Event(self.rec_name, kind, iface, arg, threading.current_thread().name))
        if kind in self.raise_on:
            raise RuntimeError(f"listener {self.rec_name} fails in {kind} on purpose")

    def bb_interface_data_refreshed(self, iface: Any) -> None:
        self._rec("data_refreshed", iface)

    def bb_interface_data_changed(self, iface: Any) -> None:
        self._rec("data_changed", iface)

    def bb_interface_message_received(self, iface: Any, msg: Any) -> bool:
        self._rec("message_received", iface, msg)
        return self.accept

    def bb_interface_reader_added(self, iface: Any, serial: uuid.UUID) -> None:
        self._rec("reader_added", iface, serial)

    def bb_interface_reader_removed(self, iface: Any, serial: uuid.UUID) -> None:
        self._rec("reader_removed", iface, serial)

    def bb_interface_writer_added(self, iface: Any, serial: uuid.UUID) -> None:
        self._rec("writer_added", iface, serial)

    def bb_interface_writer_removed(self, iface: Any, serial: uuid.UUID) -> None:
        self._rec("writer_removed", iface, serial)


class RecordingObserver(BlackBoardInterfaceObserver):
    """Records created/destroyed callbacks as ``Event(kind, iface=type, arg=id)``."""

    def __init__(
        self, name: str, log: EventLog | None = None, raise_on: frozenset[str] = frozenset()
    ) -> None:
        super().__init__()
        self.rec_name = name
        self.log = log if log is not None else EventLog()
        self.raise_on = raise_on

    def _rec(self, kind: str, type_name: str, ident: str) -> None:
        self.log.add(Event(self.rec_name, kind, type_name, ident, threading.current_thread().name))
        if kind in self.raise_on:
            raise RuntimeError(f"observer {self.rec_name} fails in {kind} on purpose")

    def bb_interface_created(self, type_name: str, ident: str) -> None:
        self._rec("created", type_name, ident)

    def bb_interface_destroyed(self, type_name: str, ident: str) -> None:
        self._rec("destroyed", type_name, ident)


@pytest.fixture
def listener_cls() -> type[RecordingListener]:
    """The recording listener class."""
    return RecordingListener


@pytest.fixture
def observer_cls() -> type[RecordingObserver]:
    """The recording observer class."""
    return RecordingObserver


@pytest.fixture
def event_log() -> EventLog:
    """A fresh shared event log."""
    return EventLog()
