"""The two small state machines of an interface instance (its lifecycle and its private copy).

Each replaces a handful of booleans whose combinations meant nothing (``_valid``,
``_ts_dirty``, ``_ts_foreign``, ``_r_new``): an instance is in exactly one :class:`Lifecycle`
state and its private copy in exactly one :class:`CopyState`. Only
:class:`~fawkes.interface.binding.InstanceBinding` moves an instance through its lifecycle;
the copy state is changed by the instance's own ``read()``/``write()``/setters.
"""

from __future__ import annotations

from enum import Enum

__all__ = ["CopyState", "Lifecycle"]


class Lifecycle(Enum):
    """Where an instance is in its life on a blackboard.

    ``UNBOUND`` (made by calling the class) → ``OPEN`` (bound by a blackboard) → ``CLOSED``
    (final). A remote instance whose connection died is ``INVALID`` until its blackboard
    restores it (``OPEN`` again) or it is closed. ``read()``/``write()``/``msgq_enqueue()``
    work only while ``OPEN``.
    """

    UNBOUND = "unbound"
    OPEN = "open"
    INVALID = "invalid"
    CLOSED = "closed"


class CopyState(Enum):
    """What the private copy holds, relative to the shared block (decides the next step).

    Writer states (what the next ``write()`` does with the timestamp):

    * ``CLOCK`` — stamp the clock's time if a setter was called since the last ``write()``
      (and auto time-stamping is on); else publish the private timestamp as it is.
    * ``GIVEN`` — a timestamp was given (``set_timestamp()``, ``from_bytes()``): publish it
      as it is; *data changed* compares the fields only.
    * ``BUFFER`` — a buffer was loaded (``read_from_buffer()``): its old timestamp is
      replaced by the shared block's, then as ``CLOCK``.

    Reader states (what the last ``read()`` found):

    * ``CURRENT`` — nothing new: ``refreshed()`` and ``changed()`` are False.
    * ``NEW`` — a new block: ``refreshed()``/``changed()`` compare it with the one before.

    Every ``write()`` returns a writer to ``CLOCK``; a writer is never in a reader state and
    a reader (or an unbound instance) never in a writer state.
    """

    CLOCK = "clock"
    GIVEN = "given"
    BUFFER = "buffer"
    CURRENT = "current"
    NEW = "new"
