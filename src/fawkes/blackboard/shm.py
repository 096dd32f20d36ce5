"""``SharedMemoryBlackBoard``: the blackboard of a worker process (SPEC §16).

A worker process (an isolated plugin) gets this blackboard instead of the main process's
``LocalBlackBoard``. It has the full blackboard API and is built on the same core
(:class:`~fawkes.blackboard.core.BlackBoardCore`); what differs is where a uid's shared block
lives — in a shared-memory segment owned by the main process
(:mod:`fawkes.blackboard._shm_block`) — and that opening, closing, listing, messages to or from
instances in other processes, and events caused there go through a channel to the main
process (:mod:`fawkes.blackboard._shm_channel`, served by
:class:`~fawkes.blackboard._shm_host.SharedMemoryHost`).

``write()`` and ``read()`` make **no round trip**: a ``write()`` stores into the segment
under its seqlock and posts a non-blocking data event (the main process then publishes the
block to its own listeners and readers); a ``read()`` of an interface written elsewhere takes
a consistent copy of the segment. Each instance opened here has an instance of the same
role, owner and serial in the main blackboard, so the main process (and its network servers
and web view) sees it as a local one; ``has_writer()`` reads a flag the main process keeps in
the segment's header; ``num_readers()``, ``writer()`` and ``readers()`` ask the main process.

Listeners here are told of events caused here synchronously (as on a local blackboard) and of
events caused in other processes (their writes, their readers and writers coming and going,
messages for a writer here, interfaces created or destroyed) from a dispatcher thread, in the
order the main process saw them. If the main process goes away, every instance becomes
invalid and :meth:`SharedMemoryBlackBoard.is_alive` turns False.

Entry point (what the code that spawns worker processes uses)::

    # main process, once:
    host = SharedMemoryHost(app_blackboard, runtime_dir)     # runtime_dir: owner-only dir
    # per worker, before spawning it:
    address = host.accept_worker("navigator")                # a str; pass it to the worker
    # in the worker process (spawned, not forked):
    bb = SharedMemoryBlackBoard.connect(address)             # the plugin's BlackBoardAspect
    pos = bb.open_for_writing(Position3DInterface, "Pose")   # ... unchanged plugin code
    bb.shutdown()                                            # on unload: close all, disconnect
    # main process, after the worker exited (or was killed):
    host.worker_gone("navigator")   # idempotent; runs by itself on the channel's end of file
    host.worker_pid("navigator"), host.workers(), host.segments("navigator")  # for reports
    host.close()                    # application stop

Interface types travel by name and definition hash; a type the main process's registry does
not have (e.g. a plugin's own XML) is rebuilt there from the definition the worker sends
(plain data, validated like any definition — never code).
"""

from __future__ import annotations

import builtins
import logging
import os
import queue
import socket
import struct
import threading
import uuid
from typing import TYPE_CHECKING, Any, cast

from fawkes._service import Service
from fawkes._wire import decode_json, decode_message, encode_message
from fawkes.blackboard._shared import SharedInterface
from fawkes.blackboard._shm_block import (
    FLAG_HAS_WRITER,
    TO_MAIN,
    TO_WORKER,
    ShmBlock,
    seqlock_supported,
)
from fawkes.blackboard._shm_channel import K_DATA, K_EVT, K_MSG, K_REQ, Channel, unpack_data
from fawkes.blackboard._shm_host import SharedMemoryHost
from fawkes.blackboard._shm_wire import definition_to_json, error_from_reply, info_from_json
from fawkes.blackboard.core import BlackBoardCore, EventList, resolve_type
from fawkes.blackboard.interface_info import BlackBoardStatistics, InterfaceInfo
from fawkes.blackboard.notifier import call_safely
from fawkes.clock.clock import Clock
from fawkes.errors import InterfaceInvalidError, NetworkError, SharedMemoryError
from fawkes.interface.binding import InstanceBinding, mark_enqueued, mark_relayed
from fawkes.interface.interface import Interface

if TYPE_CHECKING:
    from collections.abc import Iterable

    from fawkes.blackboard.core import Block
    from fawkes.interface.message import Message

__all__ = ["SharedMemoryBlackBoard", "SharedMemoryHost"]

_log = logging.getLogger("fawkes.blackboard.shm")
_TS = struct.Struct("=qq")
_HANDLE = 4
_STOP = object()
_FENCE = threading.Lock()  # acquiring a lock is a full memory fence


class _Guard:
    """The lock of a worker-side record that reads the segment: a thread lock plus a refresh.

    The record's ``data`` is always a private mirror of the segment. While the writer of the
    uid is elsewhere, ``acquire`` fills the mirror with a consistent copy of the segment
    (under the segment's seqlock), so ``read()`` never sees a block torn by the writing
    process. While the writer is in this process the record's lock is the plain thread lock
    inside (:meth:`_ShmRecord.set_writing`): ``write()`` stores into the mirror like into a
    local block, and :meth:`_ShmRecord.notify_write` copies the mirror into the segment
    under the seqlock afterwards. Then ``acquire`` here (a caller holding the guard itself)
    only takes the lock.
    """

    __slots__ = ("_block", "_data", "_lock", "_mirror", "_seq", "writing")

    def __init__(self, block: ShmBlock, mirror: bytearray) -> None:
        self._lock = threading.Lock()
        self._block = block
        self._mirror = mirror
        self._seq = block._seq
        self._data = block.data
        self.writing = False

    def acquire(self, blocking: bool = True, timeout: float = -1) -> bool:
        """Take the lock and (writer elsewhere) refresh the mirror from the segment."""
        if not self._lock.acquire(blocking, timeout):
            return False
        if self.writing:
            return True
        try:
            seq = self._seq
            if seq is not None:  # the common case inline: no write in progress
                v = seq.value
                if not v & 1:
                    self._mirror[:] = self._data
                    if seq.value == v:
                        return True
            self._block.read_into(self._mirror)
        except BaseException:
            self._lock.release()
            raise
        return True

    def release(self) -> None:
        """Release the lock."""
        self._lock.release()

    def locked(self) -> bool:
        """True while held."""
        return self._lock.locked()

    def __enter__(self) -> bool:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


class _Store:
    """The :class:`~fawkes.blackboard.core.Block` of a worker-side record."""

    __slots__ = ("block", "data", "guard", "lock", "mirror")

    def __init__(self, block: ShmBlock) -> None:
        self.block = block
        self.mirror = bytearray(block.size)
        block.read_into(self.mirror)
        self.guard = _Guard(block, self.mirror)
        self.data: bytearray = self.mirror
        self.lock = cast("threading.Lock", self.guard)

    def close(self) -> None:
        """Drop the guard's views of the segment, then unmap it."""
        with self.guard._lock:
            self.guard._seq = None
            self.guard._data = memoryview(self.mirror)
            self.guard.writing = False
        self.block.close()


class _ShmRecord(SharedInterface):
    """A uid as seen from the worker: the local instances, the segment, the main's slot."""

    __slots__ = ("bb", "handles", "notified", "scratch", "slot", "store")

    def __init__(
        self,
        bb: SharedMemoryBlackBoard,
        cls: type[Interface],
        ident: str,
        mem_serial: int,
        store: _Store,
        slot: int,
    ) -> None:
        super().__init__(bb.messages, bb.close, cls, ident, mem_serial, cast("Block", store))
        self.bb = bb
        self.store = store
        self.slot = slot
        self.handles: dict[int, int] = {}  # id(instance) -> its handle in the main process
        self.notify_writes = True
        # what the data listeners were last told of a write elsewhere (for *data changed*)
        self.notified = bytearray(store.mirror)
        self.scratch = bytearray(len(store.mirror))

    def refresh_flags(self) -> None:
        """Every write is posted to the main process, listeners here or not."""
        self.notify_writes = True

    def set_writing(self, writing: bool) -> None:
        """Switch the record's lock: the plain lock (writer here) or the refreshing guard.

        ``data`` stays the mirror either way; a writer here starts from the segment's block.
        """
        store = self.store
        guard = store.guard
        with guard._lock:
            if writing and not guard.writing and not store.block.closed:
                store.block.read_into(store.mirror)
            guard.writing = writing
            self.data = store.mirror
            self.lock = cast("threading.Lock", guard._lock if writing else guard)

    # ------------------------------------------------------------------ mediator protocol

    def notify_write(self, iface: Interface, changed: bool) -> None:
        """Publish the block to the segment, tell the main process, then listeners here.

        ``write()`` stored into the mirror under the plain lock; the copy into the segment
        takes that lock again and brackets the copy with the seqlock (counter odd, copy,
        even: :meth:`ShmBlock.write` inline). Releasing the lock is the fence between those
        stores and the load of the pending flag, as the flag protocol of
        :mod:`fawkes.blackboard._shm_block` requires; the main process is told once per
        pending event (non-blocking). Keeping the seqlock out of ``write()``'s own lock
        section lets ``write()`` take a plain C lock instead of two Python calls (SPEC §23
        P12).
        """
        store = self.store
        guard = store.guard
        lock = guard._lock
        lock.acquire()
        try:
            seq = guard._seq
            if seq is not None and guard.writing:  # (a writer closing meanwhile: nothing)
                v = seq.value
                if v & 1:  # a writer died mid-write: continue from the next even value
                    v += 1
                seq.value = v + 1
                guard._data[:] = store.mirror
                seq.value = v + 2
        finally:
            lock.release()
        pending = store.block._pending  # ShmBlock.announce(TO_MAIN), inline
        if pending is not None and not pending[TO_MAIN]:
            pending[TO_MAIN] = 1
            self.bb._channel.post_data(self.slot, changed, defer=True)
        if self._data_calls:  # the slot, not the data_listeners property: the write path
            self.fire_data(changed)

    def transmit(self, iface: Interface, msg: Message) -> int:
        """A writer here: as locally. Elsewhere: stamp here, send through the main process."""
        if self.writer is not None:
            return super().transmit(iface, msg)
        mm = self.messages
        mm.check(self.cls, self.uid, msg)
        if not self.store.block.flags & FLAG_HAS_WRITER:
            raise mm.no_writer(self.uid, msg)
        handle = self.handles.get(id(iface))
        if handle is None:
            raise InterfaceInvalidError(f"{self.uid}: the instance is not open", uid=self.uid)
        msgid = mm.stamp(iface, msg)
        frame = encode_message(
            self.type_name,
            self.id,
            self.hash,
            msg.type_name(),
            iface.serial(),
            msg.sender_id(),
            msg.source_id(),
            msgid,
            msg.hops(),
            msg.sender_thread_name(),
            msg.to_bytes(),
        )
        self.bb._channel.post(K_MSG, handle.to_bytes(_HANDLE, "little") + frame)
        return msgid

    def has_writer(self) -> bool:
        """True if a writer is open here or anywhere else (the segment's header flag)."""
        return self.writer is not None or bool(self.store.block.flags & FLAG_HAS_WRITER)

    def _info(self) -> InterfaceInfo | None:
        reply = self.bb._request({"op": "info", "slot": self.slot}, "info")
        items = reply.get("items")
        if not isinstance(items, builtins.list) or not items:
            return None
        return info_from_json(items[0])

    def num_readers(self) -> int:
        """Readers in every process (asks the main process)."""
        info = self._info()
        return info.num_readers if info is not None else len(self.readers)

    def writer_name(self) -> str:
        """The writer's owner wherever it is (asks the main process if not here)."""
        if self.writer is not None:
            return self.writer.owner()
        info = self._info()
        return info.writer if info is not None else ""

    def reader_names(self) -> list[str]:
        """The readers' owners in every process (asks the main process)."""
        info = self._info()
        return builtins.list(info.readers) if info is not None else super().reader_names()


class SharedMemoryBlackBoard(BlackBoardCore):
    """The blackboard of a worker process; build it with :meth:`connect`.

    Args:
        sock: A connected socket to the main process's host (see :meth:`connect`).
        token: The one-time token of the address.
        clock: The clock that time-stamps writes and messages here.

    Raises:
        SharedMemoryError: If the host refuses the connection or does not answer.
    """

    def __init__(self, sock: socket.socket, token: str, clock: Clock | None = None) -> None:
        super().__init__(clock)
        self._recs: dict[str, _ShmRecord] = {}
        self._by_slot: dict[int, _ShmRecord] = {}
        self._alive = True
        self._events: queue.SimpleQueue[tuple[int, bytes] | object] = queue.SimpleQueue()
        self._observing = False
        self._sent: set[tuple[str, bytes]] = set()  # definitions the host has
        self._channel = Channel(sock, self._on_frame, self._on_close, f"shm-worker-{os.getpid()}")
        self._dispatcher = Service("shm-worker-events", self._dispatch_loop)
        self._dispatcher.start()
        self._channel.start()
        try:
            reply = self._channel.request({"op": "hello", "token": token, "pid": os.getpid()})
        except SharedMemoryError:
            self.disconnect()
            raise SharedMemoryError(
                "the main process refused the worker's connection (or closed it)"
            ) from None
        if not reply.get("ok"):
            self.disconnect()
            raise SharedMemoryError("the main process refused the worker's connection")
        self.host_pid = int(reply.get("pid") or 0)

    @classmethod
    def connect(
        cls, address: str, clock: Clock | None = None, timeout: float = 10.0
    ) -> SharedMemoryBlackBoard:
        """Connect to the host at ``address`` (what ``SharedMemoryHost.accept_worker`` gave).

        Raises:
            SharedMemoryError: If the address is malformed, nobody listens there, or the host
                refuses the connection.
        """
        if not seqlock_supported():
            raise SharedMemoryError("the shared-memory blackboard needs an x86-64 CPU")
        path, sep, token = address.rpartition("#")
        if not sep or not path or not token:
            raise SharedMemoryError(
                f"malformed shared-memory blackboard address {address!r} (expected PATH#TOKEN)",
                segment=address,
            )
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        sock.settimeout(timeout)
        try:
            sock.connect(path)
        except OSError as exc:
            sock.close()
            raise SharedMemoryError(
                f"cannot connect to the main process at {path}: {exc.strerror or exc}",
                segment=path,
            ) from None
        sock.settimeout(None)
        return cls(sock, token, clock)

    # ================================================================== requests

    def _request(self, req: dict[str, Any], what: str) -> dict[str, Any]:
        if not self._alive:
            raise SharedMemoryError(
                f"{what}: the connection to the main process is closed", segment="channel"
            )
        reply = self._channel.request(req)
        if not reply.get("ok"):
            raise error_from_reply(reply, what)
        return reply

    # ================================================================== opening

    def _resolve(self, type_: type[Interface] | str, ident: str) -> type[Interface]:
        if isinstance(type_, str) and self.interface_types.resolve(type_) is None:
            rec = self._recs.get(f"{type_}::{ident}")
            if rec is not None:
                return rec.cls
        return super()._resolve(type_, ident)

    def _open(
        self, cls: type[Interface], ident: str, owner: str, writer: bool, events: EventList
    ) -> Interface:
        tname = cls.type_name()
        req: dict[str, Any] = {
            "op": "open",
            "type": tname,
            "id": ident,
            "owner": owner,
            "writer": writer,
            "hash": cls.hash().hex(),
        }
        with self._lock:
            key = (tname, cls.hash())
            if key not in self._sent:
                req["definition"] = definition_to_json(cls.definition())
            reply = self._request(req, f"open {tname}::{ident}")
            self._sent.add(key)
            try:
                return self._bind(cls, ident, owner, writer, reply, events)
            except BaseException:
                self._channel.post_json(K_REQ, {"op": "close", "inst": reply.get("inst"), "rid": 0})
                raise

    def _bind(
        self,
        cls: type[Interface],
        ident: str,
        owner: str,
        writer: bool,
        reply: dict[str, Any],
        events: EventList,
    ) -> Interface:
        uid = f"{cls.type_name()}::{ident}"
        rec = self._recs.get(uid)
        if rec is None:
            block = ShmBlock.attach(str(reply["block"]), cls.data_size(), cls.hash())
            rec = _ShmRecord(
                self, cls, ident, int(reply["mem_serial"]), _Store(block), int(reply["slot"])
            )
            self._recs[uid] = rec
            self._by_slot[rec.slot] = rec
        if reply.get("created"):
            for obs in self._observers:
                if obs._bbio_matches(True, rec.type_name, ident):
                    events.append(
                        (
                            "bb_interface_created",
                            obs.bb_interface_created,
                            obs,
                            (rec.type_name, ident),
                        )
                    )
        if writer:
            rec.set_writing(True)
        iface = cls()
        binding = InstanceBinding.open(
            iface, rec, ident, writer, owner, serial=uuid.UUID(reply["serial"])
        )
        rec.handles[id(iface)] = int(reply["inst"])
        if writer:
            rec.writer = iface
            rec.writer_binding = binding
            kind = "bb_interface_writer_added"
            entries = rec.writer_listeners
        else:
            rec.readers.append(iface)
            kind = "bb_interface_reader_added"
            entries = rec.reader_listeners
        serial = iface.serial()
        for listener, own in entries:
            events.append((kind, getattr(listener, kind), listener, (own, serial)))
        return iface

    def _open_targets(
        self, type_pattern: str, id_pattern: str
    ) -> builtins.list[tuple[type[Interface], str]]:
        out = []
        for info in self.list(type_pattern, id_pattern):
            rec = self._recs.get(info.uid)
            cls = rec.cls if rec is not None else resolve_type(info.type, self.interface_types)
            out.append((cls, info.id))
        return out

    # ================================================================== closing

    def close(self, iface: Interface) -> None:
        """Close ``iface`` here and its counterpart in the main process.

        Raises:
            InterfaceInvalidError: If ``iface`` belongs to another blackboard.
        """
        events: EventList = []
        destroyed: tuple[str, str] | None = None
        with self._lock:
            b = iface._binding
            if b is None:
                return
            rec = self._recs.get(iface.uid())
            if rec is None or iface._m is not rec:
                raise InterfaceInvalidError(
                    f"{iface.uid()} is not an instance of this blackboard", uid=iface.uid()
                )
            serial = iface.serial()
            handle = rec.handles.pop(id(iface), None)
            rec.drop_instance(iface)
            if rec.writer is iface:
                with rec.store.guard:
                    rec.writer = None
                    rec.writer_binding = None
                    b.close()
                rec.set_writing(False)
                kind = "bb_interface_writer_removed"
                entries = rec.writer_listeners
            else:
                rec.readers = [r for r in rec.readers if r is not iface]
                b.close()
                kind = "bb_interface_reader_removed"
                entries = rec.reader_listeners
            for listener, own in entries:
                events.append((kind, getattr(listener, kind), listener, (own, serial)))
            if handle is not None and self._alive:
                try:
                    reply = self._request({"op": "close", "inst": handle}, f"close {rec.uid}")
                    if reply.get("destroyed"):
                        destroyed = (rec.type_name, rec.id)
                except SharedMemoryError:
                    pass  # the main process is gone: it closed everything itself
            if rec.writer is None and not rec.readers:
                del self._recs[rec.uid]
                self._by_slot.pop(rec.slot, None)
                rec.store.close()
        if destroyed is not None:
            for obs in self._observers_matching(False, *destroyed):
                events.append(
                    ("bb_interface_destroyed", obs.bb_interface_destroyed, obs, destroyed)
                )
        self._fire(events)

    def close_all(self) -> None:
        """Close every open instance here."""
        with self._lock:
            instances = [i for r in builtins.list(self._recs.values()) for i in r.instances()]
        for iface in instances:
            self.close(iface)

    def shutdown(self) -> None:
        """Close every instance and the channel to the main process."""
        self.close_all()
        self.disconnect()

    def disconnect(self) -> None:
        """Close the channel (the main process closes what is still open) and join threads."""
        self._channel.close()
        self._events.put(_STOP)
        self._dispatcher.join(2.0)  # not from its own thread (Service.join returns then)

    def is_alive(self) -> bool:
        """False once the main process is gone or the channel was closed."""
        return self._alive

    # ================================================================== listing

    def list_all(self) -> builtins.list[InterfaceInfo]:
        """Every interface of the main blackboard, sorted by uid."""
        return self.list("*", "*")

    def list(self, type_pattern: str = "*", id_pattern: str = "*") -> builtins.list[InterfaceInfo]:
        """The main blackboard's interfaces matching both glob patterns, sorted by uid."""
        reply = self._request({"op": "list", "type": type_pattern, "id": id_pattern}, "list")
        items = reply.get("items")
        if not isinstance(items, builtins.list):
            raise SharedMemoryError("malformed listing from the main process")
        return [info_from_json(i) for i in items]

    def statistics(self) -> BlackBoardStatistics:
        """Counts of this process's interfaces, instances, listeners and observers."""
        with self._lock:
            return self._statistics_of(self._recs.values())

    # ================================================================== listeners

    def _entries_of(self, iface: Interface) -> _ShmRecord | None:
        rec = self._recs.get(iface.uid())
        if rec is None or iface._m is not rec or iface._binding is None:
            return None
        return rec

    def _all_entries(self) -> Iterable[_ShmRecord]:
        return builtins.list(self._recs.values())

    def register_observer(self, observer: Any) -> None:
        """Register an observer; the main process then forwards creations/destructions."""
        super().register_observer(observer)
        with self._lock:
            if not self._observing:
                self._request({"op": "observe", "on": True}, "register_observer")
                self._observing = True

    # ================================================================== events

    def _on_frame(self, kind: int, payload: memoryview) -> None:
        self._events.put((kind, bytes(payload)))

    def _on_close(self) -> None:
        self._alive = False
        with self._lock:
            recs = builtins.list(self._recs.values())
        for rec in recs:
            for iface in rec.instances():
                b = iface._binding
                if b is not None:
                    b.lose(drop_queue=False)
        self._events.put(_STOP)

    def _dispatch_loop(self) -> None:
        while True:
            item = self._events.get()
            if item is _STOP:
                return
            kind, payload = cast("tuple[int, bytes]", item)
            try:
                if kind == K_DATA:
                    self._on_data(*unpack_data(payload))
                elif kind == K_EVT:
                    self._on_event(decode_json(payload, "event"))
                elif kind == K_MSG:
                    self._on_message(payload)
            except NetworkError as exc:
                _log.error("shared-memory blackboard: bad frame from the main process: %s", exc)
            except Exception:  # noqa: BLE001 - event handler boundary: logged, the worker goes on
                _log.exception("shared-memory blackboard: handling an event failed")

    def _on_data(self, slot: int, changed: bool) -> None:
        """A write elsewhere (one event may stand for several): tell the data listeners.

        *Data changed* compares the block with what the listeners were last told of, so it
        is exact however many writes one event stands for.
        """
        rec = self._by_slot.get(slot)
        if rec is None:
            return
        block = rec.store.block
        block.clear_pending(TO_WORKER)
        with _FENCE:  # the flag store above is visible before the block load below
            pass
        if rec.writer is not None or not rec.data_listeners:
            return
        seen = rec.scratch
        block.read_into(seen)
        changed = seen[16:] != rec.notified[16:]
        rec.scratch, rec.notified = rec.notified, seen
        rec.fire_data(changed)

    def _on_event(self, ev: dict[str, Any]) -> None:
        name = ev.get("ev")
        if name in ("created", "destroyed"):
            t, i = ev.get("type"), ev.get("id")
            if not isinstance(t, str) or not isinstance(i, str):
                raise NetworkError("malformed observer event")
            created = name == "created"
            what = "bb_interface_created" if created else "bb_interface_destroyed"
            for obs in self._observers_matching(created, t, i):
                call_safely(what, obs, getattr(obs, what), t, i)
            return
        rec = self._by_slot.get(ev.get("slot"))  # type: ignore[arg-type]
        if rec is None:
            return
        try:
            serial = uuid.UUID(hex=str(ev.get("serial")))
        except ValueError:
            raise NetworkError("malformed member event serial") from None
        if name in ("reader_added", "reader_removed"):
            entries = rec.reader_listeners
        elif name in ("writer_added", "writer_removed"):
            entries = rec.writer_listeners
        else:
            raise NetworkError(f"unknown event {name!r}")
        what = f"bb_interface_{name}"
        for listener, own in entries:
            call_safely(what, listener, getattr(listener, what), own, serial)

    def _on_message(self, payload: bytes) -> None:
        if len(payload) < _HANDLE:
            raise NetworkError("truncated message frame")
        rec = self._by_slot.get(int.from_bytes(payload[:_HANDLE], "little"))
        frame = decode_message(payload[_HANDLE:])
        if rec is None:
            return
        writer = rec.writer
        if writer is None:
            return
        if frame.type_name != rec.type_name or frame.id != rec.id or frame.hash != rec.hash:
            raise NetworkError(f"message frame for another interface than {rec.uid}")
        mcls = rec.cls._messages.get(frame.message_type)
        if mcls is None or len(frame.block) != mcls.data_size():
            raise NetworkError(f"bad message {frame.message_type} for {rec.uid}")
        msg = mcls()
        msg.from_bytes(frame.block)
        sec, usec = _TS.unpack_from(frame.block, 0)
        mark_enqueued(msg, frame.msgid, frame.sender, sec, usec, frame.source)
        mark_relayed(msg, frame.hops, frame.sender_thread)
        if rec.msg_listeners and not rec.messages.dispatch(rec.msg_listeners, msg):
            return
        b = writer._binding
        if b is not None:
            b.deliver(msg)

    def __repr__(self) -> str:
        return f"<SharedMemoryBlackBoard {len(self._recs)} interfaces, alive={self._alive}>"
