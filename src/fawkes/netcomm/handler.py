"""Handler base classes: who receives the frames of one component.

A server dispatches every frame to the :class:`FawkesNetworkHandler` registered for the
frame's component id (as C++ ``FawkesNetworkHandler``); a client dispatches to
:class:`FawkesNetworkClientHandler` objects. Handlers run in the network thread and must not
block: work that takes long (loading a plugin) goes to a thread of the handler's own.

A handler signals a malformed payload by raising ``ValueError``: the server (or client) then
closes that connection and logs the reason.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fawkes.netcomm.frame import Frame

__all__ = ["FawkesNetworkClientHandler", "FawkesNetworkHandler"]


class FawkesNetworkHandler:
    """Server side: handles the frames of one component for all clients.

    Attributes:
        component_id: The component whose frames this handler receives.
        fast_msgids: Wire message ids the server offers to :meth:`handle_frames` first
            (streams such as a remote writer's data frames); empty: none. While one handler
            has them, frames of other components are not offered to any.
    """

    component_id: int = 0
    fast_msgids: frozenset[int] = frozenset()

    def handle_frame(self, client_id: int, frame: Frame) -> None:
        """A frame of this component arrived from ``client_id`` (network thread)."""

    def handle_frames(
        self, client_id: int, chunk: bytes, pos: int, end: int, limit: int
    ) -> tuple[int, int]:
        """Frames of :attr:`fast_msgids` straight from the received bytes (network thread).

        The frame at ``chunk[pos:]`` is one of them: handle it and those following it in
        ``chunk[:end]`` as long as they are (complete frames, payloads of at most ``limit``
        bytes), and return the position after the last one handled and how many were
        handled. 0: the frame at ``pos`` goes to :meth:`handle_frame` as a :class:`Frame`
        (anything unusual: a malformed payload is reported from there).
        """
        return pos, 0

    def client_connected(self, client_id: int) -> None:
        """A client connected (network thread)."""

    def client_disconnected(self, client_id: int) -> None:
        """A client's connection closed; forget what belongs to it (network thread)."""

    def shutdown(self) -> None:
        """The server stops: release what the handler holds (caller's thread)."""


class FawkesNetworkClientHandler:
    """Client side: handles the frames of one component from the server.

    Attributes:
        fast_msgids: Wire message ids the client offers to :meth:`inbound_frames` first
            (while this is the only handler of its component and the only one with fast
            ids, and no :meth:`FawkesNetworkClient.request` waits); empty: none.
    """

    fast_msgids: frozenset[int] = frozenset()

    def inbound_received(self, frame: Frame) -> None:
        """A frame of the handler's component arrived (network thread)."""

    def inbound_frames(self, chunk: bytes, pos: int, end: int, limit: int) -> tuple[int, int]:
        """Frames of :attr:`fast_msgids` straight from the received bytes (network thread).

        As :meth:`FawkesNetworkHandler.handle_frames`: handle the frame at ``chunk[pos:]``
        and those following it as long as they are of the fast ids; return the position after
        the last one handled and how many. 0: the frame at ``pos`` goes to
        :meth:`inbound_received` as a :class:`Frame`.
        """
        return pos, 0

    def inbound_batch_done(self) -> None:
        """The frames of one read were all handed to :meth:`inbound_received` (network thread).

        A handler that hands work to another thread can collect it per frame and pass it on
        here, once per read instead of once per frame.
        """

    def connection_established(self) -> None:
        """The client connected or reconnected."""

    def connection_died(self) -> None:
        """The connection was lost or closed (network thread or the closing thread)."""
