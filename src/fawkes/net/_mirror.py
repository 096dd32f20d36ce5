"""The per-uid record of a remote blackboard: a local mirror of the served shared block.

:class:`RemoteShared` is the :class:`~fawkes.interface.InterfaceMediator` of the instances a
:class:`~fawkes.net.RemoteBlackBoard` opens, so they are ordinary instances of the ordinary
interface classes: ``read()`` copies the mirror (kept current by the data subscription),
``write()`` copies into the mirror and then, through :meth:`RemoteShared.notify_write`,
publishes the block to the serving hub; ``msgq_enqueue`` publishes a message frame.
"""

from __future__ import annotations

import logging
import threading
import time as _time
import uuid
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import zenoh

from fawkes.blackboard.core import MessageManager
from fawkes.blackboard.notifier import ListenerEntries, _failed, call_safely
from fawkes.clock.clock import Clock
from fawkes.errors import (
    NetworkError,
)
from fawkes.interface.binding import InstanceBinding, mark_enqueued
from fawkes.interface.layout import TIMESTAMP
from fawkes.net.frames import (
    MESSAGE_ID,
    DataFrame,
    DataMatcher,
    MessageFrame,
    decode_data,
    encode_data,
    message_from_frame,
    message_parts,
)
from fawkes.net.session import undeclare, zenoh_message

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message

__all__ = ["HubIdentity", "RemoteShared"]

_log = logging.getLogger("fawkes.net")
_TS = TIMESTAMP
_time_ns = _time.time_ns
_MSG_ID = MESSAGE_ID
#: Most cached message frame parts per mirror (cleared when full).
_PARTS_MAX = 64


def _log_error(sample: zenoh.Sample, e: Exception) -> None:
    """Log a rejected frame (the remote blackboard counts it too, see ``on_error``)."""
    _log.error("network: rejected frame on %s: %s", sample.key_expr, str(e))


class HubIdentity:
    """The serving hub's Zenoh session id as Zenoh hands it over (a ``ZenohId``), or None.

    One per :class:`~fawkes.net.RemoteBlackBoard`, shared with its mirrors: a data frame whose
    ``SourceInfo`` names this id goes the mirror's fast path (:meth:`RemoteShared.on_sample`).
    The remote blackboard sets it from the first frame that passed its full check (the
    string compare with the hub id of its replies) and clears it when the hub goes or changes.
    """

    __slots__ = ("id",)

    def __init__(self) -> None:
        self.id: object = None


def _not_checked(sample: zenoh.Sample) -> None:
    """The full check of a mirror that has no subscription yet (drops the sample)."""


class RemoteShared(ListenerEntries):
    """Mirror of one served uid: block, lock, known writer/readers, listeners, publishers."""

    __slots__ = (
        "checked",
        "clock",
        "closer",
        "cls",
        "data",
        "end",
        "fast",
        "hash",
        "hub",
        "id",
        "lock",
        "matcher",
        "mem_serial",
        "messages",
        "msg_parts",
        "msg_pub",
        "msg_source",
        "off",
        "on_error",
        "readers",
        "seq",
        "session",
        "state",
        "subs",
        "type_name",
        "uid",
        "write_pub",
        "write_source",
        "writer",
        "writer_serial",
    )

    def __init__(
        self,
        cls: type[Interface],
        ident: str,
        clock: Clock,
        session: zenoh.Session,
        closer: Callable[[Interface], None],
    ) -> None:
        super().__init__()
        self.notify_writes = True
        self.cls = cls
        self.type_name = cls.type_name()
        self.id = ident
        self.uid = f"{self.type_name}::{ident}"
        self.hash = cls.hash()
        self.data = bytearray(cls.data_size())
        self.lock = threading.Lock()
        self.mem_serial = 0
        self.clock = clock
        self.messages = MessageManager(clock)
        self.session = session
        self.closer = closer
        self.writer: Interface | None = None
        self.writer_serial = b""  # serial bytes of this client's writer (its echoes)
        self.matcher = DataMatcher(self.type_name, ident, self.hash, cls.data_size())
        self.off = self.matcher.off  # where the block starts in a data frame
        self.end = self.matcher.end  # a data frame's size
        # Set by the remote blackboard when it subscribes (see on_sample): the hub's id, the
        # full check of a sample from anybody else, and the handler of a rejected frame.
        self.hub = HubIdentity()
        self.checked: Callable[[zenoh.Sample], None] = _not_checked
        self.on_error: Callable[[zenoh.Sample, Exception], None] = _log_error
        # (header, changed, writer serial) of the last frame recognised (see on_payload);
        # at first a "header" longer than any frame of this uid, so that none matches it.
        self.fast: tuple[bytes, bool, bytes] = (bytes(self.matcher.end + 1), False, b"")
        self.readers: list[Interface] = []
        self.state: dict[str, Any] = {"has_writer": False, "writer": "", "readers": []}
        self.seq = 0
        self.subs: list[object] = []
        self.write_pub: zenoh.Publisher | None = None
        self.msg_pub: zenoh.Publisher | None = None
        # (message class, id of the reader's serial) -> (serial, source, hops, thread, head,
        # tail): the parts of its message frames but id and block (see transmit).
        self.msg_parts: dict[tuple[type, int], tuple[object, object, int, str, bytes, bytes]] = {}
        # This session as the source of its frames (the hub takes only the opener's frames).
        self.write_source: zenoh.SourceInfo | None = None
        self.msg_source: zenoh.SourceInfo | None = None

    # ------------------------------------------------------------------ mediator protocol

    def notify_write(self, iface: Interface, changed: bool) -> None:
        """Publish a remote writer's block (listeners run when the hub's echo arrives)."""
        pub = self.write_pub
        if pub is None or iface is not self.writer:
            return
        frame = encode_data(
            self.type_name, self.id, self.hash, iface.serial(), iface.to_bytes(), changed
        )
        try:
            pub.put(frame, source_info=self.write_source)
        except zenoh.ZError as e:
            raise NetworkError(f"publishing {self.uid} failed: {zenoh_message(e)}") from None

    def transmit(self, iface: Interface, msg: Message) -> int:
        """Send ``msg`` from the reader ``iface`` to the (served) writer; returns its id.

        The hot path of a remote ``msgq_enqueue`` (SPEC §23 P8): ``MessageManager.check``
        inlined as the local blackboard's record does it; the frame is joined from
        the parts cached per message type and reader, the message id and the block.
        """
        mm = self.messages
        mcls = type(msg)
        if mcls._interface_cls is not self.cls or msg._enqueued:
            mm.check(self.cls, self.uid, msg)  # raises: wrong type or queued already
        if not self.state.get("has_writer"):
            raise mm.no_writer(self.uid, msg)
        pub = self.msg_pub
        if pub is None:
            raise NetworkError(f"{self.uid}: not connected")
        msgid = mm.stamp(iface, msg)  # one implementation of numbering and stamping
        serial = iface._serial
        hops = msg._hops
        thread = msg._sender_thread
        # The frame's parts but id and block, per message type and reader (SPEC §23 P8);
        # the reader's serial is checked by identity (the key holds only its id()). The
        # source is the sender: this reader (stamp).
        key = (mcls, id(serial))
        parts = self.msg_parts.get(key)
        if parts is None or parts[0] is not serial or parts[2] != hops or parts[3] != thread:
            head, tail = message_parts(
                self.type_name,
                self.id,
                self.hash,
                mcls.__name__,
                serial,
                serial,
                serial,
                hops,
                thread,
                len(msg._data),
            )
            parts = (serial, serial, hops, thread, head, tail)
            if len(self.msg_parts) >= _PARTS_MAX:
                self.msg_parts.clear()
            self.msg_parts[key] = parts
        frame = b"".join((parts[4], _MSG_ID.pack(msgid & 0xFFFFFFFF), parts[5], msg._data))
        try:
            pub.put(frame, source_info=self.msg_source)
        except zenoh.ZError as e:
            raise NetworkError(
                f"sending {mcls.__name__} to {self.uid} failed: {zenoh_message(e)}"
            ) from None
        return msgid

    def close_instance(self, iface: Interface) -> None:
        """Close ``iface`` through its remote blackboard."""
        self.closer(iface)

    def has_writer(self) -> bool:
        """True if the served interface has a writer (local or remote)."""
        return bool(self.state.get("has_writer"))

    def num_readers(self) -> int:
        """Number of readers of the served interface."""
        return len(self.state.get("readers", ()))

    def writer_name(self) -> str:
        """Owner of the served interface's writer, or ``""``."""
        return str(self.state.get("writer", ""))

    def reader_names(self) -> list[str]:
        """Owners of the served interface's readers."""
        return [str(r) for r in self.state.get("readers", ())]

    # ------------------------------------------------------------------ bookkeeping

    def instances(self) -> list[Interface]:
        """Every instance of this client (writer first)."""
        w = self.writer
        return ([w] if w is not None else []) + list(self.readers)

    def set_state(self, seq: int, state: Any) -> bool:
        """Take a state snapshot if it is newer than the one held; True if taken."""
        if not isinstance(state, dict) or seq <= self.seq:
            return False
        readers = state.get("readers")
        writer = state.get("writer")
        if not isinstance(readers, list) or not isinstance(writer, str):
            return False
        self.seq = seq
        self.state = {
            "has_writer": bool(state.get("has_writer")),
            "writer": writer,
            "readers": [str(r) for r in readers],
        }
        return True

    def refresh_flags(self) -> None:
        """Every write is published, listeners or not: ``notify_writes`` stays True."""
        self.notify_writes = True

    def undeclare(self) -> None:
        """Undeclare the subscriptions and publishers of this record."""
        undeclare(*self.subs, self.write_pub, self.msg_pub)
        self.subs = []
        self.write_pub = self.msg_pub = None

    # ------------------------------------------------------------------ incoming

    def on_sample(self, sample: zenoh.Sample) -> None:
        """The Zenoh data subscription's callback: the hot path of every remote update.

        SPEC §23 P7, P9: one Python frame from the sample to the listeners. A sample whose
        ``SourceInfo`` names the hub's session (:attr:`hub`, compared with ``==``, cheaper in
        Zenoh's binding than ``!=``) with the header of the last frame recognised (see
        :meth:`on_payload`) is copied into the mirror and its data listeners run here, as
        :meth:`~fawkes.blackboard.notifier.ListenerEntries.fire_data` runs them; any other
        sample takes :attr:`checked` (the remote blackboard's full owner check, which learns
        the hub's id or drops and counts the frame), any other payload :meth:`on_payload`.
        """
        info = sample.source_info
        if info is None or not info.source_id.zid == self.hub.id:
            self.checked(sample)
            return
        buf = sample.payload.to_bytes()
        head, changed, serial = self.fast
        if len(buf) != self.end or not buf.startswith(head):
            try:
                self.on_payload(buf)
            except Exception as e:  # noqa: BLE001 - network callback boundary: counted, logged
                self.on_error(sample, e)
            return
        lock = self.lock
        lock.acquire()
        try:
            if self.writer is None:  # the received bytes become the block: no copy
                self.data = memoryview(buf)[self.off :]  # type: ignore[assignment]  # see store
            elif serial != self.writer_serial:  # not this client's own write coming back
                self.data[:] = buf[self.off :]
        finally:
            lock.release()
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

    def on_payload(self, buf: bytes) -> None:
        """A data payload for this uid: the fast check, else a full decode (and its error).

        The hot path of every remote update (SPEC §23 P7, P9), in the thread that received
        the frame: a frame with the header of the last one recognised (the same writer, the
        same *changed* flag: the common case) is taken after one prefix compare; any other
        goes through :meth:`DataMatcher.match` (which checks it, or hands it to the decoder
        for a precise error). The block is copied into the mirror once, under its lock.
        """
        head, changed, serial = self.fast
        matcher = self.matcher
        if len(buf) != matcher.end or not buf.startswith(head):
            hit = matcher.match(buf)
            if hit is None:
                self.on_data(decode_data(buf))
                return
            changed, serial, _ = hit
            self.fast = (buf[: matcher.off], changed, serial)
        if serial != self.writer_serial:  # not this client's own write coming back
            lock = self.lock
            lock.acquire()
            try:
                self.store(buf[matcher.off :])
            finally:
                lock.release()
        self.fire_data(changed)

    def on_data(self, frame: DataFrame) -> None:
        """A decoded data frame of the served interface: check it, then :meth:`apply`."""
        if frame.type_name != self.type_name or frame.id != self.id:
            raise NetworkError(f"data frame for {frame.type_name}::{frame.id} on {self.uid}")
        if frame.hash != self.hash:
            raise NetworkError(f"data frame for {self.uid} has a wrong hash")
        if len(frame.block) != len(self.data):
            raise NetworkError(
                f"data frame for {self.uid} has {len(frame.block)} bytes, expected {len(self.data)}"
            )
        self.apply(frame.changed, frame.serial.bytes, frame.block)

    def apply(self, changed: bool, serial: bytes, block: memoryview) -> None:
        """Update the mirror (unless it is this client's own write coming back), notify."""
        if serial != self.writer_serial:
            with self.lock:
                try:  # store(), inlined: the local link's hot path (P7local)
                    self.data[:] = block
                except TypeError:  # a received frame's read-only bytes: a copy takes its place
                    self.data = bytearray(block)
        self.fire_data(changed)

    def store(self, block: bytes | bytearray | memoryview) -> None:
        """Copy ``block`` into the mirror (caller holds :attr:`lock`).

        Without a writer here, :attr:`data` may be a read-only ``memoryview`` of the last
        received frame (:meth:`on_sample` takes it without a copy; the mediator protocol
        allows a ``memoryview``, and readers only copy out of it); then a new ``bytearray``
        takes its place. A writer here always has a ``bytearray`` (:meth:`writable`).
        """
        try:
            self.data[:] = block
        except TypeError:  # a read-only memoryview (see above)
            self.data = bytearray(block)

    def writable(self) -> None:
        """Make :attr:`data` a ``bytearray`` (caller holds :attr:`lock`; a writer opens)."""
        if type(self.data) is not bytearray:
            self.data = bytearray(self.data)

    def on_event(self, doc: dict[str, Any]) -> None:
        """A reader/writer event of the served interface: new state, listeners."""
        kind = doc.get("kind")
        seq = doc.get("seq")
        serial_hex = doc.get("serial")
        if not isinstance(seq, int) or not isinstance(serial_hex, str):
            raise NetworkError(f"malformed event for {self.uid}: {doc!r:.200}")
        try:
            serial = uuid.UUID(hex=serial_hex)
        except ValueError:
            raise NetworkError(f"malformed event for {self.uid}: bad serial") from None
        self.set_state(seq, doc.get("state"))
        if kind in ("reader_added", "reader_removed"):
            entries = self.reader_listeners
        elif kind in ("writer_added", "writer_removed"):
            entries = self.writer_listeners
        else:
            raise NetworkError(f"unknown event kind {kind!r} for {self.uid}")
        name = f"bb_interface_{kind}"
        for listener, own in entries:
            call_safely(name, listener, getattr(listener, name), own, serial)

    def on_message(self, frame: MessageFrame) -> None:
        """A message for this client's writer: listeners (veto), then its queue."""
        w = self.writer
        if w is None or w.serial() != frame.target:
            raise NetworkError(f"message for {self.uid} writer {frame.target}, not open here")
        msg = message_from_frame(self.cls, self.uid, frame)
        sec, usec = _TS.unpack_from(frame.block, 0)
        mark_enqueued(msg, frame.msgid, frame.sender, sec, usec, frame.source)
        if self.msg_listeners and not self.messages.dispatch(self.msg_listeners, msg):
            return
        with self.lock:
            if self.writer is w:
                InstanceBinding.of(w).deliver(msg)
