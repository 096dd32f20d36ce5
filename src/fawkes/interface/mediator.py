"""``InterfaceMediator``: what an interface instance needs from the blackboard behind it.

An :class:`~fawkes.interface.Interface` instance owns its private copy; everything shared by
the instances of one uid — the shared block, its lock, the writer's message queue, the
listeners — is kept by the blackboard in one object per uid that satisfies this protocol.
The local blackboard and the two remote blackboards each provide their own, so an instance
works the same whatever blackboard it came from. Mediators change an instance's state only
through its :class:`~fawkes.interface.binding.InstanceBinding`.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Protocol

from fawkes.clock.clock import Clock

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message

__all__ = ["InterfaceMediator"]


class InterfaceMediator(Protocol):
    """The per-uid shared state of a blackboard, as seen by its instances.

    Attributes:
        data: The shared C-layout block (``bytearray`` or a ``memoryview`` of shared memory).
        lock: Guards ``data``: every ``read()``/``write()`` holds it for one slice copy.
        mem_serial: Identifies the shared block (the same for every instance of the uid).
        notify_writes: True if ``write()`` must call :meth:`notify_write` (listeners exist);
            ``write()`` compares the old and the new block (*changed*) only then.
        clock: The clock that time-stamps writes (``clock.source`` None: system time).
    """

    data: bytearray
    lock: threading.Lock
    mem_serial: int
    notify_writes: bool
    clock: Clock

    def notify_write(self, iface: Interface, changed: bool) -> None:
        """Run the data listeners after a ``write()`` (refreshed, then changed)."""
        ...

    def transmit(self, iface: Interface, msg: Message) -> int:
        """Enqueue ``msg`` from the reader ``iface`` to the writer; return the message id."""
        ...

    def close_instance(self, iface: Interface) -> None:
        """Close ``iface`` (the blackboard's ``close``)."""
        ...

    def has_writer(self) -> bool:
        """True if the uid has a writing instance."""
        ...

    def num_readers(self) -> int:
        """Number of reading instances of the uid."""
        ...

    def writer_name(self) -> str:
        """Owner name of the writer, or ``""``."""
        ...

    def reader_names(self) -> list[str]:
        """Owner names of the readers."""
        ...
