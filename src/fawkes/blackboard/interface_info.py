"""``InterfaceInfo``: what a blackboard listing says about one interface."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from fawkes.clock.time import Time

__all__ = ["BlackBoardStatistics", "InterfaceInfo"]


class InterfaceInfo(NamedTuple):
    """A snapshot of one interface on a blackboard (immutable).

    A named tuple rather than a dataclass because listings build one per interface:
    ``list_all()`` of 100 000 interfaces must stay near 100 ms, and a tuple is built in one
    C call where a frozen dataclass needs one ``object.__setattr__`` per field. Read it by
    attribute name; construct it by keyword.

    Attributes:
        type: The type name (``"TestInterface"``).
        id: The instance id (``"A"``).
        uid: ``"type::id"``.
        hash: The definition hash (16 bytes).
        hash_printable: The hash as 32 upper-case hex digits.
        mem_serial: Identifies the shared block.
        has_writer: True if a writer is open.
        num_readers: Number of open readers.
        writer: The writer's owner name, or ``""``.
        readers: The readers' owner names.
        timestamp: The timestamp of the shared data (zero if never written).
    """

    type: str
    id: str
    uid: str
    hash: bytes
    hash_printable: str
    mem_serial: int
    has_writer: bool
    num_readers: int
    writer: str
    readers: tuple[str, ...]
    timestamp: Time


@dataclass(frozen=True, slots=True)
class BlackBoardStatistics:
    """Counts of a blackboard, for tools and the web view.

    Attributes:
        interfaces: Number of interfaces (uids) that exist.
        writers: Number of open writing instances.
        readers: Number of open reading instances.
        listeners: Number of registered listeners.
        observers: Number of registered observers.
    """

    interfaces: int
    writers: int
    readers: int
    listeners: int
    observers: int
