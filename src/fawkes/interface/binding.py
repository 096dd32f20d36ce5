"""``InstanceBinding``: a blackboard's hold on one instance it opened.

An :class:`~fawkes.interface.Interface` instance has blackboard state next to its values: its
id and owner, its serial, whether it is the writer, its lifecycle, the writer's message queue,
the counter that numbers the messages it sends. A blackboard (any backend) changes that state
only through the instance's binding, and nothing else changes it at all. The rules:

1. A blackboard makes the binding when it opens an instance (:meth:`InstanceBinding.open`):
   the instance goes ``UNBOUND`` → ``OPEN`` with its id, owner, serial and role fixed, its
   private copy taken from the shared block, and (writer) a new empty message queue.
2. ``OPEN`` → ``INVALID`` (:meth:`lose`) only when the blackboard's connection died; back to
   ``OPEN`` (:meth:`restore`, or :meth:`rebind` onto a new mediator) only when the instance
   was opened again there — with a new serial. An ``INVALID`` instance raises
   ``InterfaceInvalidError`` on ``read()``/``write()``/``msgq_enqueue()``.
3. ``OPEN``/``INVALID`` → ``CLOSED`` (:meth:`close`) once, final: the writer's pending
   messages are dropped, the queue is closed (a message delivered afterwards is refused)
   and goes away, the binding lets go of the instance.
4. Message ids: the binding's counter numbers the messages an instance sends, from 1; only
   the blackboard's message path advances it (:meth:`next_msgid`, inlined in
   ``MessageManager.stamp`` and in the local blackboard's ``transmit``), and a relay that
   must keep another sender's id uses :func:`forward_message`.
5. Messages reach a writer only through :meth:`deliver` (which refuses them unless the
   writer is ``OPEN`` and its queue is not closed; the local blackboard's ``transmit``
   inlines it).

The module's functions are the message-side half of the same rule: the blackboard stamps a
message it enqueues (:func:`mark_enqueued`) and a relay copies where a message came from
(:func:`mark_relayed`); nothing else sets a message's id, sender, source or hops (the local
blackboard's ``transmit`` inlines :func:`mark_enqueued` on its hot path).
"""

from __future__ import annotations

import uuid
from typing import TYPE_CHECKING

from fawkes.errors import InterfaceInvalidError
from fawkes.interface.message import Message
from fawkes.interface.message_queue import MessageQueue
from fawkes.interface.state import CopyState, Lifecycle

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.interface.mediator import InterfaceMediator

__all__ = [
    "InstanceBinding",
    "forward_message",
    "mark_enqueued",
    "mark_relayed",
    "mediator_of",
    "shared_block",
]

# Enum members as module constants: a class attribute lookup of a 3.11 Enum is slow.
_UNBOUND = Lifecycle.UNBOUND
_OPEN = Lifecycle.OPEN
_INVALID = Lifecycle.INVALID
_CLOSED = Lifecycle.CLOSED
_CLOCK = CopyState.CLOCK
_CURRENT = CopyState.CURRENT


class InstanceBinding:
    """What a blackboard may do to one instance it opened (the rules: module docstring).

    Attributes:
        iface: The instance (None once closed).
        msgid: The id of the last message the instance sent (0: none yet).
    """

    __slots__ = ("iface", "msgid")

    def __init__(self, iface: Interface) -> None:
        self.iface: Interface | None = iface
        self.msgid = 0

    @classmethod
    def open(
        cls,
        iface: Interface,
        mediator: InterfaceMediator,
        ident: str,
        writer: bool,
        owner: str,
        serial: uuid.UUID | None = None,
    ) -> InstanceBinding:
        """Bind the unbound ``iface`` to ``mediator`` (rule 1) and return its binding."""
        if iface._life is not _UNBOUND:
            raise InterfaceInvalidError(f"{iface.uid()} is bound already", uid=iface.uid())
        b = cls(iface)
        iface._binding = b
        iface._id = ident
        iface._uid = f"{type(iface).type_name()}::{ident}"
        iface._writer = writer
        iface._owner = owner
        if serial is not None:
            iface._serial = serial
        b._attach(mediator, keep_data=False)
        return b

    @staticmethod
    def of(iface: Interface) -> InstanceBinding:
        """The binding of a bound instance.

        Raises:
            InterfaceInvalidError: If ``iface`` is unbound or closed.
        """
        b = iface._binding
        if b is None:
            raise InterfaceInvalidError(
                f"{iface.uid() or type(iface).type_name()} is not open on a blackboard",
                uid=iface.uid(),
            )
        return b

    @staticmethod
    def find(iface: Interface) -> InstanceBinding | None:
        """The binding of ``iface``, or None if it is unbound or closed."""
        return iface._binding

    def _attach(self, mediator: InterfaceMediator, keep_data: bool) -> None:
        iface = self.iface
        if iface is None:
            iface = self._live()  # raises: closed
        iface._m = mediator
        iface._mem_serial = mediator.mem_serial
        writer = iface._writer
        iface._msgq = MessageQueue() if writer else None
        # A reader starts with its own private copy and a separate last-read block; its
        # first read() makes the block it finds the private copy (see Interface.read).
        data = iface._data
        if data is iface._last:  # a reader re-opened: its private copy is its own again
            data = iface._unshare()
        if not keep_data:
            with mediator.lock:
                data[:] = mediator.data
        iface._last = None if writer else bytearray(data)
        iface._prev = None if writer else bytearray(len(data))
        iface._lcv = None
        iface._copy = _CLOCK if writer else _CURRENT
        iface._life = _OPEN
        iface._live = mediator

    def _live(self) -> Interface:
        iface = self.iface
        if iface is None:
            raise InterfaceInvalidError("the instance of this binding is closed")
        return iface

    # ------------------------------------------------------------------ state

    @property
    def mediator(self) -> InterfaceMediator | None:
        """The shared state the instance is bound to."""
        iface = self.iface
        return iface._m if iface is not None else None

    @property
    def queue(self) -> MessageQueue | None:
        """The writer's message queue (None for a reader, or once closed)."""
        iface = self.iface
        return iface._msgq if iface is not None else None

    def is_open(self) -> bool:
        """True while the instance is ``OPEN``."""
        iface = self.iface
        return iface is not None and iface._life is _OPEN

    def is_closed(self) -> bool:
        """True once the instance is ``CLOSED``."""
        return self.iface is None

    # ------------------------------------------------------------------ transitions

    def lose(self, drop_queue: bool = False) -> None:
        """``OPEN`` → ``INVALID``: the connection died (rule 2).

        Args:
            drop_queue: Also drop the writer's queue (pending messages are lost); a new one
                comes with :meth:`rebind`.
        """
        iface = self.iface
        if iface is None:
            return
        iface._life = _INVALID
        iface._live = None
        if drop_queue and iface._msgq is not None:
            iface._msgq.close()
            iface._msgq = None

    def restore(self, serial: uuid.UUID, mem_serial: int) -> None:
        """``INVALID`` → ``OPEN`` on the same mediator, with the new serial (rule 2)."""
        iface = self._live()
        iface._serial = serial
        iface._mem_serial = mem_serial
        iface._life = _OPEN
        iface._live = iface._m

    def rebind(self, mediator: InterfaceMediator, serial: uuid.UUID) -> None:
        """``INVALID`` → ``OPEN`` on a new mediator, with the new serial (rule 2).

        A writer keeps its private copy (its next ``write()`` publishes it); a reader takes
        the mediator's data.
        """
        iface = self._live()
        iface._serial = serial
        self._attach(mediator, keep_data=iface._writer)

    def close(self) -> None:
        """``OPEN``/``INVALID`` → ``CLOSED`` (rule 3); a no-op if closed already."""
        iface = self.iface
        if iface is None:
            return
        q = iface._msgq
        if q is not None:
            q.close()  # a message racing with the close is refused, not lost in it
        iface._msgq = None
        iface._life = _CLOSED
        iface._live = None
        iface._binding = None
        self.iface = None

    # ------------------------------------------------------------------ messages

    def next_msgid(self) -> int:
        """The id of the next message the instance sends (rule 4)."""
        n = self.msgid + 1
        self.msgid = n
        return n

    def deliver(self, msg: Message) -> bool:
        """Append ``msg`` to the writer's queue if it is ``OPEN``; True if queued (rule 5)."""
        iface = self.iface
        if iface is None or iface._life is not _OPEN:
            return False
        q = iface._msgq
        if q is None:
            return False
        lock = q._lock  # MessageQueue.put(), inlined: the hot path of msgq_enqueue
        lock.acquire()
        try:
            if q._closed:
                return False  # closed meanwhile (rule 3)
            q._q.append(msg)
        finally:
            lock.release()
        return True

    def __repr__(self) -> str:
        return f"<InstanceBinding {self.iface!r}>"


#: Stamp a message as enqueued: ``mark_enqueued(msg, msgid, sender, sec, usec, source=None)``
#: sets its id, sender, source (the sender unless given) and time enqueued.
mark_enqueued = Message._mark_enqueued


def mark_relayed(msg: Message, hops: int, sender_thread: str | None = None) -> None:
    """Record where a message that came over a link came from: its hops and sender thread.

    Args:
        msg: The message (just decoded).
        hops: Its hop count (the caller adds its own hop).
        sender_thread: The sending thread's name (``""``: ``"Unknown"``); None keeps it.
    """
    msg._hops = hops
    if sender_thread is not None:
        msg._sender_thread = sender_thread or "Unknown"


def forward_message(iface: Interface, msg: Message, msgid: int) -> int:
    """Enqueue ``msg`` through the reader ``iface`` keeping the original sender's id.

    What a network server does with a message a remote reader sent through its local proxy
    reader: the writer sees the id the remote sender saw. The caller serialises the calls of
    one ``iface`` (the id is set, then the message numbered from it).
    """
    b = InstanceBinding.of(iface)
    b.msgid = msgid - 1
    return iface.msgq_enqueue(msg)


def shared_block(iface: Interface) -> tuple[bytes, uuid.UUID | None]:
    """A copy of the shared block of ``iface``'s uid, and the serial of its writer (if known).

    Raises:
        InterfaceInvalidError: If ``iface`` is not open.
    """
    m = iface._mediator()
    with m.lock:
        block = bytes(m.data)
    w = getattr(m, "writer", None)
    serial = w.serial() if w is not None and hasattr(w, "serial") else None
    return block, serial if isinstance(serial, uuid.UUID) else None


def mediator_of(iface: Interface) -> InterfaceMediator | None:
    """The mediator ``iface`` is bound to (kept while invalid or closed), or None if unbound."""
    return iface._m
