"""``BBSyncThread``: keeps the configured interfaces of one peer in sync.

The thread owns the peer connection (any :class:`~fawkes.blackboard.BlackBoard`: a
:class:`~fawkes.net.RemoteBlackBoard` for ``zenoh`` peers, a
:class:`~fawkes.netcomm.FawkesRemoteBlackBoard` for ``fawkes`` peers). Updates are mirrored as
they happen, from listener callbacks; every ``interval`` the thread also re-reads each pair
(so a transport without listeners, or a change missed during an outage, is caught up),
writes the heartbeats and checks the connection. A peer that is down is retried every
interval; the local mirrors stay open meanwhile (their data is then stale, and the local
``HeartbeatInterface::bbsync/<peer>`` says ``alive = False``).

Timestamps are kept: a mirror's writer publishes the original block, timestamp included.

Types, the heartbeat's included, are resolved through the interface registry (XML in
``/fawkes/interfaces/paths`` first), so against C++ Fawkes the XML it was built with gives
the same hashes (C++ bbsync's ``HeartbeatInterface.xml`` is not the bundled definition).
One interface that cannot be opened on the peer (hash mismatch, a writer there already...)
does not stop the others: it is retried on its own with a growing delay (from ``interval``
doubling up to :data:`MAX_BACKOFF`), as is a peer that cannot be reached.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from fawkes.aspect.blackboard import BlackBoardAspect
from fawkes.aspect.logging import LoggingAspect
from fawkes.blackboard.blackboard import BlackBoard
from fawkes.blackboard.interface_listener import (
    BBIL_FLAG_DATA,
    BBIL_FLAG_MESSAGES,
    BlackBoardInterfaceListener,
)
from fawkes.core.opmode import OpMode
from fawkes.core.thread import Thread
from fawkes.errors import FawkesError
from fawkes.plugins.bbsync.config import PeerConfig, SyncSpec

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message

__all__ = ["MAX_BACKOFF", "BBSyncThread", "Connector", "connect_peer"]

#: Makes the peer's blackboard (raises NetworkError if it cannot be reached).
Connector = Callable[[PeerConfig], BlackBoard]

#: A peer that is down this long (seconds) is disconnected and connected anew.
RECONNECT_AFTER = 3.0
#: The longest wait (seconds) before retrying a peer or an interface that failed.
MAX_BACKOFF = 30.0


class _Backoff:
    """When to try again after failures: ``interval``, doubling per failure, capped."""

    def __init__(self) -> None:
        self.failures = 0
        self.next_try = 0.0

    def due(self, now: float) -> bool:
        return now >= self.next_try

    def failed(self, now: float, interval: float) -> None:
        self.failures += 1
        self.next_try = now + min(MAX_BACKOFF, interval * 2 ** min(self.failures - 1, 16))

    def reset(self) -> None:
        self.failures = 0
        self.next_try = 0.0


def connect_peer(peer: PeerConfig) -> BlackBoard:
    """The blackboard of ``peer`` over its transport."""
    if peer.transport == "fawkes":
        from fawkes.netcomm import FawkesRemoteBlackBoard
        from fawkes.netcomm.server import parse_address

        host, port = parse_address(peer.endpoint)
        return FawkesRemoteBlackBoard(host, port, timeout=peer.timeout)
    from fawkes.net.remote import RemoteBlackBoard

    return RemoteBlackBoard(peer.endpoint, peer.instance, timeout=peer.timeout)


def _disconnect(bb: BlackBoard) -> None:
    """End a connection made by a connector (``shutdown()`` where the blackboard has one)."""
    shutdown = getattr(bb, "shutdown", None)
    if callable(shutdown):
        shutdown()


class _Pair:
    """One mirrored interface: ``source`` (reader of the writer's side) → ``mirror`` (writer)."""

    def __init__(self, spec: SyncSpec, cls: type[Interface], reading: bool) -> None:
        self.spec = spec
        self.reading = reading  # True: the peer writes, we mirror locally
        self.cls = cls
        self.local: Interface | None = None
        self.remote: Interface | None = None
        self.lock = threading.Lock()
        self.dirty = True
        self.backoff = _Backoff()  # of opening the peer side

    @property
    def source(self) -> Interface | None:
        return self.remote if self.reading else self.local

    @property
    def mirror(self) -> Interface | None:
        return self.local if self.reading else self.remote

    def sync(self, force: bool = False) -> bool:
        """Copy the source's block into the mirror if it is newer (or ``force``); True if so."""
        with self.lock:
            src, dst = self.source, self.mirror
            if src is None or dst is None or not src.is_valid() or not dst.is_valid():
                self.dirty = True
                return False
            src.read()
            if not (force or self.dirty or src.refreshed() or src.changed()):
                return False
            dst.from_bytes(src.to_bytes())
            dst.write()
            self.dirty = False
            return True


class _Listener(BlackBoardInterfaceListener):
    """Mirrors on data events and forwards messages from a mirror to the original."""

    def __init__(self, owner: BBSyncThread, side: str) -> None:
        super().__init__(f"{owner.name}-{side}")
        self.owner = owner
        self.by_source: dict[int, _Pair] = {}
        self.by_mirror: dict[int, _Pair] = {}

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        pair = self.by_source.get(id(iface))
        if pair is not None:
            try:
                pair.sync()
            except FawkesError as e:
                pair.dirty = True
                self.owner.note(f"mirroring {pair.spec} failed: {e}")

    def bb_interface_message_received(self, iface: Interface, msg: Message) -> bool:
        pair = self.by_mirror.get(id(iface))
        if pair is None:
            return True
        src = pair.source
        try:
            if src is None:
                raise FawkesError("the original is not connected")
            src.msgq_enqueue_copy(msg)
        except FawkesError as e:
            self.owner.note(f"forwarding {msg.type_name()} for {pair.spec} failed: {e}")
        return False  # handled by the original's writer, not by the mirror


class BBSyncThread(Thread, BlackBoardAspect, LoggingAspect):
    """Synchronises the interfaces of one peer (see the module documentation).

    Args:
        peer: The peer's settings.
        local_instance: This instance's name (the id of the peer-side heartbeat).
        interval: Seconds between checks and heartbeats.
        connector: Makes the peer's blackboard (default: :func:`connect_peer`).
    """

    def __init__(
        self,
        peer: PeerConfig,
        local_instance: str,
        interval: float = 0.5,
        connector: Connector = connect_peer,
    ) -> None:
        super().__init__(f"bbsync-{peer.name}", OpMode.CONTINUOUS)
        self.peer = peer
        self.local_instance = local_instance
        self.interval = interval
        self.connector = connector
        self.pairs: list[_Pair] = []
        self.remote_bb: BlackBoard | None = None
        self.connected_since: float | None = None
        self.connects = 0
        self._down_since: float | None = None
        self._wake = threading.Event()
        self._local_listener = _Listener(self, "local")
        self._remote_listener: _Listener | None = None
        self._heartbeat: Any = None
        self._remote_heartbeat: Any = None
        self._hb_cls: type[Interface] | None = None
        self._hb_backoff = _Backoff()
        self._peer_backoff = _Backoff()
        self._last_note = ""

    # ------------------------------------------------------------------ life cycle

    def init(self) -> None:
        """Open the local side of every pair and the local heartbeat."""
        bb = self.blackboard
        types = bb.interface_types  # the application's types (its XML directories first)
        self.pairs = [_Pair(s, types.get(s.type_name), True) for s in self.peer.reading] + [
            _Pair(s, types.get(s.type_name), False) for s in self.peer.writing
        ]
        for pair in self.pairs:
            if pair.reading:
                pair.local = bb.open_for_writing(pair.cls, pair.spec.target_id)
                pair.local.set_auto_timestamping(False)
                self._local_listener.by_mirror[id(pair.local)] = pair
                self._local_listener.bbil_add_message_interface(pair.local)
            else:
                pair.local = bb.open_for_reading(pair.cls, pair.spec.source_id)
                self._local_listener.by_source[id(pair.local)] = pair
                self._local_listener.bbil_add_data_interface(pair.local)
        bb.register_listener(self._local_listener, BBIL_FLAG_DATA | BBIL_FLAG_MESSAGES)
        if self.peer.heartbeat:
            self._hb_cls = bb.interface_types.get("HeartbeatInterface")
            self._heartbeat = bb.open_for_writing(self._hb_cls, f"bbsync/{self.peer.name}")
            self._beat(False)

    def cancel(self) -> None:
        """Ask the thread to stop (also ends a wait between checks at once)."""
        super().cancel()
        self._wake.set()

    def loop(self) -> None:
        """Connect or check the peer, catch up every pair, beat; then wait an interval."""
        try:
            self._check()
        finally:
            self._wake.wait(self.interval)

    def finalize(self) -> None:
        """Disconnect from the peer (local instances are closed by the blackboard aspect)."""
        self._disconnect()
        self.blackboard.unregister_listener(self._local_listener)

    # ------------------------------------------------------------------ the work

    def note(self, text: str) -> None:
        """Log a problem once (repeats of the same text stay quiet)."""
        if text != self._last_note:
            self._last_note = text
            self.logger.log_warn(self.name, text)

    def _check(self) -> None:
        if self.stop_requested():
            return
        if self.remote_bb is None and self._peer_backoff.due(time.monotonic()):
            self._connect()
        bb = self.remote_bb
        alive = bb is not None and bb.is_alive()
        if bb is not None and not alive:
            now = time.monotonic()
            if self._down_since is None:
                self._down_since = now
                self.note(f"peer {self.peer.name} is down")
            elif now - self._down_since > RECONNECT_AFTER:
                self._disconnect()
        elif alive:
            if self._down_since is not None:
                self.logger.log_info(self.name, f"peer {self.peer.name} is back")
                self._last_note = ""
            self._down_since = None
            if bb is not None:
                self._open_due(bb)
            for pair in self.pairs:
                try:
                    pair.sync()
                except FawkesError as e:
                    pair.dirty = True
                    self.note(f"mirroring {pair.spec} failed: {e}")
        self._beat(alive)

    def _connect(self) -> None:
        try:
            bb = self.connector(self.peer)
        except FawkesError as e:
            self._peer_backoff.failed(time.monotonic(), self.interval)
            self.note(f"peer {self.peer.name} at {self.peer.endpoint} not reachable: {e}")
            return
        self._peer_backoff.reset()
        listener = _Listener(self, "remote")
        self.remote_bb = bb
        self._remote_listener = listener
        for pair in self.pairs:
            pair.backoff.reset()
        self._hb_backoff.reset()
        self._open_due(bb, register=False)
        try:
            bb.register_listener(listener, BBIL_FLAG_DATA | BBIL_FLAG_MESSAGES)
        except FawkesError as e:
            self.note(f"listening to peer {self.peer.name} failed: {e}")
            self._disconnect()
            return
        self.connects += 1
        self.connected_since = time.monotonic()
        self._down_since = None
        self.logger.log_info(self.name, f"connected to peer {self.peer.name}")
        for pair in self.pairs:
            try:
                pair.sync(force=True)
            except FawkesError as e:
                self.note(f"mirroring {pair.spec} failed: {e}")

    def _open_due(self, bb: BlackBoard, register: bool = True) -> None:
        """Open the peer side of each pair (and the heartbeat) not open yet whose time came.

        Each is tried on its own: one failure is logged and retried later with backoff, the
        others go on.
        """
        now = time.monotonic()
        listener = self._remote_listener
        if listener is None:
            return
        added = False
        for pair in self.pairs:
            if pair.remote is not None or not pair.backoff.due(now):
                continue
            try:
                if pair.reading:
                    remote = bb.open_for_reading(pair.cls, pair.spec.source_id, self.name)
                    listener.by_source[id(remote)] = pair
                    listener.bbil_add_data_interface(remote)
                else:
                    remote = bb.open_for_writing(pair.cls, pair.spec.target_id, self.name)
                    remote.set_auto_timestamping(False)
                    listener.by_mirror[id(remote)] = pair
                    listener.bbil_add_message_interface(remote)
            except FawkesError as e:
                pair.backoff.failed(now, self.interval)
                self.note(
                    f"opening {pair.spec} on peer {self.peer.name} failed (retried with "
                    f"backoff; the other interfaces are synced): {e}"
                )
                continue
            with pair.lock:
                pair.remote = remote
                pair.dirty = True
            pair.backoff.reset()
            added = True
        hb_cls = self._hb_cls
        if hb_cls is not None and self._remote_heartbeat is None and self._hb_backoff.due(now):
            try:
                self._remote_heartbeat = bb.open_for_writing(
                    hb_cls, f"bbsync/{self.local_instance}", self.name
                )
                self._hb_backoff.reset()
            except FawkesError as e:
                self._hb_backoff.failed(now, self.interval)
                self.note(
                    f"opening the heartbeat {hb_cls.type_name()}::bbsync/{self.local_instance} "
                    f"on peer {self.peer.name} failed (the other interfaces are synced): {e}"
                )
        if added and register:
            bb.update_listener(listener, BBIL_FLAG_DATA | BBIL_FLAG_MESSAGES)

    def _forget_remote(self, bb: BlackBoard | None = None) -> None:
        """Drop (and with ``bb``: close) the peer-side instances."""
        remote = [p.remote for p in self.pairs] + [self._remote_heartbeat]
        for pair in self.pairs:
            with pair.lock:
                pair.remote = None
                pair.dirty = True
        self._remote_heartbeat = None
        if bb is None:
            return
        for iface in remote:
            if iface is not None and iface.is_valid():
                try:
                    bb.close(iface)
                except FawkesError as e:
                    self.note(f"closing {iface.uid()} on peer {self.peer.name}: {e}")

    def _disconnect(self) -> None:
        bb, self.remote_bb = self.remote_bb, None
        listener, self._remote_listener = self._remote_listener, None
        self.connected_since = None
        if bb is None:
            return
        try:
            if listener is not None:
                bb.unregister_listener(listener)
            self._forget_remote(bb if bb.is_alive() else None)
            _disconnect(bb)
        except FawkesError as e:
            self.note(f"disconnecting from peer {self.peer.name}: {e}")
        self._forget_remote()
        self._down_since = None

    def _beat(self, alive: bool) -> None:
        hb = self._heartbeat
        if hb is not None:
            hb.alive = alive
            hb.write()
        rhb = self._remote_heartbeat
        if alive and rhb is not None and rhb.is_valid():
            try:
                rhb.alive = True
                rhb.write()
            except FawkesError as e:
                self.note(f"heartbeat to peer {self.peer.name} failed: {e}")
