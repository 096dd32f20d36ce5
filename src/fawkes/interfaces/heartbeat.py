"""HeartbeatInterface: a liveness signal of a connected client."""

from __future__ import annotations

from fawkes.interface import Interface, field

__all__ = ["HeartbeatInterface"]


class HeartbeatInterface(Interface):
    """A sign of life: a client sets alive to show it is still connected."""

    alive: bool = field("bool", "True while the client is alive.")
