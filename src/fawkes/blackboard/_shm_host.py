"""``SharedMemoryHost``: the main process's side of the shared-memory blackboard.

The main process stays the owner of the blackboard. For each worker process the host serves
one channel (:mod:`fawkes.blackboard._shm_channel`) and opens, in the main blackboard, one
**proxy instance per instance the worker opens** (same role, same owner name). So every
interface a worker writes or reads is an ordinary interface of the main blackboard: local
readers, listeners, observers, the network servers, the web view and ``bbsync`` see the
worker's writer and readers exactly as local ones (``writer()``, ``readers()``,
``num_readers()``, the one-writer rule, *writer added* ...).

Data is **copied on the change event**, not shared with the main blackboard's own storage: a
worker's ``write()`` stores into the uid's shared-memory block (the worker's storage for that
uid) and posts a data event; the host then copies the block into its proxy writer and calls
``write()`` there, in its channel thread — so main-process listeners run as for a local write.
The other way round, a listener on the proxies copies every write made in the main process
(or another worker) into the block, synchronously in the writer's thread, before that
``write()`` returns, and posts a data event so the worker's listeners run; the worker's
``read()`` reads the block with no round trip. Why not make the main blackboard's storage the
shared memory itself: every interface of the main blackboard would need a segment (one file
descriptor and at least a page each, 10 000 interfaces in P10) and every local ``read()`` and
``write()`` the costlier seqlock path, to save one copy of a few hundred bytes per worker
write (the latency it costs: the ``ping_pong_us`` extra of P12 in ``bench/isolation.py``).

Entry point for the code that spawns workers::

    host = SharedMemoryHost(blackboard, runtime_dir)
    address = host.accept_worker("navigator")   # a string: hand it to the worker process
    # ... in the worker process:
    #     bb = SharedMemoryBlackBoard.connect(address)
    #     ... bb.close_all(); bb.disconnect()
    host.worker_gone("navigator")   # after the worker exited (idempotent; also automatic
                                    # when its channel reaches end of file, e.g. kill -9)
    host.close()                    # application stop: every worker's share is undone

When a worker is gone (its channel ends), every instance it had open is closed in the main
blackboard — its writers first, so readers see ``has_writer() == False`` at once — and its
segments are unlinked.
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import logging
import os
import secrets
import socket
import threading
import uuid
from pathlib import Path
from typing import Any, Final

from fawkes._service import Service
from fawkes._wire import decode_json, decode_message, encode_message_of
from fawkes.blackboard._shm_block import (
    FLAG_HAS_WRITER,
    TO_MAIN,
    TO_WORKER,
    ShmBlock,
    seqlock_supported,
    sweep_stale,
)
from fawkes.blackboard._shm_channel import (
    K_DATA,
    K_EVT,
    K_MSG,
    K_REQ,
    Channel,
    unpack_data,
)
from fawkes.blackboard._shm_wire import definition_from_json, error_reply, info_to_json
from fawkes.blackboard.blackboard import BlackBoard
from fawkes.blackboard.interface_listener import (
    BBIL_FLAG_DATA,
    BBIL_FLAG_MESSAGES,
    BBIL_FLAG_READER,
    BBIL_FLAG_WRITER,
    BlackBoardInterfaceListener,
)
from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
from fawkes.errors import (
    BlackBoardOutOfMemoryError,
    FawkesError,
    InterfaceInvalidError,
    InterfaceVersionMismatchError,
    NetworkError,
    SharedMemoryError,
)
from fawkes.interface.binding import forward_message, mark_relayed
from fawkes.interface.builder import build_interface_class
from fawkes.interface.interface import Interface
from fawkes.interface.message import Message

__all__ = ["SharedMemoryHost"]

_log = logging.getLogger("fawkes.blackboard.shm")
_HANDLE = 4  # bytes of the slot handle in front of a message frame
#: How long an accepted endpoint waits for its worker to connect.
ACCEPT_TIMEOUT: Final = 30.0
_WATCH_FLAGS: Final = BBIL_FLAG_DATA | BBIL_FLAG_READER | BBIL_FLAG_WRITER | BBIL_FLAG_MESSAGES
_FENCE = threading.Lock()  # acquiring a lock is a full memory fence
#: The most interface definitions workers may send (each one becomes a class here).
_MAX_CLASSES: Final = 1024
_NAME_OK = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-")


class _Slot:
    """One uid a worker has open: its block, the main-side proxies, the watch listener."""

    __slots__ = ("block", "buf", "cls", "handle", "lock", "proxies", "uid", "watch", "writer")

    def __init__(self, handle: int, cls: type[Interface], uid: str, block: ShmBlock) -> None:
        self.handle = handle
        self.cls = cls
        self.uid = uid
        self.block = block
        self.buf = bytearray(block.size)
        self.lock = threading.RLock()
        self.proxies: list[Interface] = []
        self.writer: Interface | None = None  # the worker's writer (its main-side proxy)
        self.watch: _Watch | None = None

    def anchor(self) -> Interface | None:
        """The proxy whose events the watch acts on (each event reaches every proxy)."""
        return self.proxies[0] if self.proxies else None


class _Watch(BlackBoardInterfaceListener):
    """Listens on a slot's proxies: copies foreign writes into the block, forwards events."""

    def __init__(self, session: _Session, slot: _Slot) -> None:
        super().__init__(f"shm:{session.name}:{slot.uid}")
        self.session = session
        self.slot = slot

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        slot = self.slot
        with slot.lock:
            if iface is not slot.anchor() or slot.writer is not None or slot.block.closed:
                return  # the worker wrote this itself (or the slot is going away)
            iface.read()
            data = iface._data
            buf = slot.buf
            changed = data[16:] != buf[16:]
            buf[:] = data
            slot.block.write(buf)
        # the lock release above is the fence the pending-flag protocol needs
        if slot.block.announce(TO_WORKER):
            self.session.channel.post_data(slot.handle, changed, defer=True)

    def bb_interface_message_received(self, iface: Interface, msg: Message) -> bool:
        slot = self.slot
        if iface is not slot.writer:
            return True
        frame = encode_message_of(iface, msg)
        self.session.channel.post(K_MSG, slot.handle.to_bytes(_HANDLE, "little") + frame)
        return False  # the worker's writer queues it; the proxy's queue stays empty

    def _member(self, iface: Interface, serial: uuid.UUID, ev: str) -> None:
        slot = self.slot
        with slot.lock:
            if iface is not slot.anchor() or slot.block.closed:
                return
            if ev.startswith("writer"):
                slot.block.set_flags(FLAG_HAS_WRITER if ev == "writer_added" else 0)
            s = self.session
            if serial in s.serials or (
                s.own == slot.uid and threading.current_thread() is s.serving
            ):
                return  # the worker's own instance: its blackboard told its listeners
        self.session.channel.post_json(K_EVT, {"ev": ev, "slot": slot.handle, "serial": serial.hex})

    def bb_interface_reader_added(self, iface: Interface, serial: uuid.UUID) -> None:
        self._member(iface, serial, "reader_added")

    def bb_interface_reader_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        self._member(iface, serial, "reader_removed")

    def bb_interface_writer_added(self, iface: Interface, serial: uuid.UUID) -> None:
        self._member(iface, serial, "writer_added")

    def bb_interface_writer_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        self._member(iface, serial, "writer_removed")


class _Observe(BlackBoardInterfaceObserver):
    """Forwards creation/destruction to a worker that has observers (not its own opens)."""

    def __init__(self, session: _Session) -> None:
        super().__init__()
        self.session = session
        self.bbio_add_observed_create("*", "*")
        self.bbio_add_observed_destroy("*", "*")

    def _event(self, ev: str, type_name: str, ident: str) -> None:
        s = self.session
        if threading.current_thread() is s.serving and s.own == f"{type_name}::{ident}":
            s.own_event = True  # told to the worker in the reply of its request
            return
        s.channel.post_json(K_EVT, {"ev": ev, "type": type_name, "id": ident})

    def bb_interface_created(self, type_name: str, ident: str) -> None:
        self._event("created", type_name, ident)

    def bb_interface_destroyed(self, type_name: str, ident: str) -> None:
        self._event("destroyed", type_name, ident)


class _Session:
    """One connected worker: its channel, slots and proxy instances."""

    def __init__(self, host: SharedMemoryHost, name: str, sock: socket.socket) -> None:
        self.host = host
        self.bb = host.blackboard
        self.name = name
        self.pid = 0
        self.hello = False
        self.token = ""
        self.slots: dict[int, _Slot] = {}
        self.by_uid: dict[str, _Slot] = {}
        self.instances: dict[int, tuple[_Slot, Interface]] = {}
        self.serials: set[uuid.UUID] = set()
        self.handles = itertools.count(1)
        self.lock = threading.RLock()
        self.gone = False
        self.observer: _Observe | None = None
        self.serving: threading.Thread | None = None
        self.own = ""
        self.own_event = False
        self.channel = Channel(sock, self._on_frame, self._on_close, f"shm-host-{name}")

    # ------------------------------------------------------------------ frames

    def _on_frame(self, kind: int, payload: memoryview) -> None:
        self.serving = threading.current_thread()
        if kind == K_REQ:
            req = decode_json(payload)
            rid = req.get("rid")
            if not self.hello:
                if req.get("op") != "hello" or req.get("token") != self.token:
                    raise NetworkError(f"worker {self.name}: bad hello")
                self.hello = True
                pid = req.get("pid")
                self.pid = pid if isinstance(pid, int) else 0
                self.channel.reply(rid, {"ok": True, "pid": os.getpid()})
                return
            try:
                with self.lock:
                    if self.gone:
                        raise SharedMemoryError(f"worker {self.name} is being disconnected")
                    reply = self._request(req)
            except (FawkesError, ValueError, TypeError) as exc:
                reply = error_reply(exc)
            except Exception as exc:  # noqa: BLE001 - a bug or a listener's fault: logged and answered, do not hang
                _log.exception("worker %s: request %r failed", self.name, req.get("op"))
                reply = error_reply(SharedMemoryError(f"{type(exc).__name__}: {exc}"))
            self.channel.reply(rid, reply)
        elif not self.hello:
            raise NetworkError(f"worker {self.name}: frame before hello")
        elif kind == K_DATA:
            handle, _ = unpack_data(payload)
            self._published(handle)
        elif kind == K_MSG:
            self._message(payload)

    def _request(self, req: dict[str, Any]) -> dict[str, Any]:
        op = req.get("op")
        if op == "open":
            return self._open(req)
        if op == "open_multiple":
            return self._open_multiple(req)
        if op == "close":
            return self._close(req)
        if op == "list":
            tp, ip = _pattern(req.get("type")), _pattern(req.get("id"))
            return {"ok": True, "items": [info_to_json(i) for i in self.bb.list(tp, ip)]}
        if op == "info":
            slot = self.slots.get(_int(req.get("slot")))
            if slot is None:
                raise SharedMemoryError(f"worker {self.name}: no such slot", segment=self.name)
            infos = self.bb.list(slot.cls.type_name(), slot.uid.split("::", 1)[1])
            return {"ok": True, "items": [info_to_json(i) for i in infos]}
        if op == "observe":
            return self._observe(bool(req.get("on")))
        raise SharedMemoryError(f"worker {self.name}: unknown request {op!r}", segment=self.name)

    # ------------------------------------------------------------------ open / close

    def _open(self, req: dict[str, Any]) -> dict[str, Any]:
        type_name, ident = _name(req.get("type")), _name(req.get("id"))
        writer = bool(req.get("writer"))
        owner = str(req.get("owner") or self.name)
        want = bytes.fromhex(str(req.get("hash") or ""))
        if len(self.instances) >= self.host.max_instances:
            raise BlackBoardOutOfMemoryError(
                f"worker {self.name} has {len(self.instances)} instances open (the cap)",
                uid=f"{type_name}::{ident}",
            )
        cls = self.host._class_for(type_name, want, req.get("definition"))
        return self._open_one(cls or type_name, ident, owner, writer, want)

    def _open_one(
        self,
        type_: type[Interface] | str,
        ident: str,
        owner: str,
        writer: bool,
        want: bytes,
    ) -> dict[str, Any]:
        type_name = type_ if isinstance(type_, str) else type_.type_name()
        uid = f"{type_name}::{ident}"
        self.own, self.own_event = uid, False
        try:
            if writer:
                iface = self.bb.open_for_writing(type_, ident, owner)
            else:
                iface = self.bb.open_for_reading(type_, ident, owner)
        finally:
            self.own = ""
        created = self.own_event
        if iface.hash() != want:
            self.bb.close(iface)
            raise InterfaceVersionMismatchError(
                f"interface {uid} has hash {iface.hash_printable()} in the main process, the "
                f"worker's {type_name} has hash {want.hex().upper()} (another definition)",
                uid=uid,
            )
        try:
            slot = self._slot_for(iface)
        except BaseException:
            self.bb.close(iface)
            raise
        handle = next(self.handles)
        self.instances[handle] = (slot, iface)
        self.serials.add(iface.serial())
        return {
            "ok": True,
            "inst": handle,
            "slot": slot.handle,
            "block": slot.block.name,
            "size": slot.block.size,
            "mem_serial": iface.mem_serial(),
            "serial": iface.serial().hex,
            "type": type_name,
            "id": ident,
            "hash": iface.hash().hex(),
            "created": created,
        }

    def _slot_for(self, iface: Interface) -> _Slot:
        """The slot of ``iface``'s uid (made on first use), with ``iface`` added."""
        uid = iface.uid()
        slot = self.by_uid.get(uid)
        if slot is None:
            block = ShmBlock.create(iface.data_size(), iface.hash())
            slot = _Slot(next(self.handles), type(iface), uid, block)
            self.slots[slot.handle] = slot
            self.by_uid[uid] = slot
        with slot.lock:
            if iface.is_writer():
                slot.writer = iface
            slot.proxies.append(iface)
            watch = slot.watch
            if watch is None:
                watch = slot.watch = _Watch(self, slot)
                fresh = True
            else:
                fresh = False
            watch.bbil_add_data_interface(iface)
            watch.bbil_add_reader_interface(iface)
            watch.bbil_add_writer_interface(iface)
            if iface.is_writer():
                watch.bbil_add_message_interface(iface)
            flags = _WATCH_FLAGS
            if fresh:
                self.bb.register_listener(watch, flags)
                # the current data (a write after the registration is copied by the watch)
                anchor = slot.proxies[0]
                anchor.read()
                slot.buf[:] = anchor._data
                slot.block.write(slot.buf)
            else:
                self.bb.update_listener(watch, flags)
            slot.block.set_flags(FLAG_HAS_WRITER if iface.has_writer() else 0)
        return slot

    def _open_multiple(self, req: dict[str, Any]) -> dict[str, Any]:
        tp, ip = _pattern(req.get("type")), _pattern(req.get("id"))
        owner = str(req.get("owner") or self.name)
        infos = self.bb.list(tp, ip)
        if len(self.instances) + len(infos) > self.host.max_instances:
            raise BlackBoardOutOfMemoryError(
                f"worker {self.name}: opening {len(infos)} more instances passes the cap"
            )
        items: list[dict[str, Any]] = []
        try:
            for info in infos:
                cls = self.host._class_for(info.type, info.hash, None)
                items.append(self._open_one(cls or info.type, info.id, owner, False, info.hash))
        except BaseException:
            for item in items:
                self._close_inst(item["inst"])
            raise
        return {"ok": True, "items": items}

    def _close(self, req: dict[str, Any]) -> dict[str, Any]:
        return {"ok": True, "destroyed": self._close_inst(_int(req.get("inst")))}

    def _close_inst(self, handle: int) -> bool:
        """Close the proxy ``handle``; True if that destroyed the interface."""
        entry = self.instances.pop(handle, None)
        if entry is None:
            return False
        slot, iface = entry
        uid = iface.uid()
        # Slot locks are never held while the main blackboard runs listeners (open/close
        # and write fire them): a listener of another worker's slot takes that slot's lock,
        # and two workers sharing an interface would otherwise wait for each other.
        with slot.lock:
            slot.proxies = [p for p in slot.proxies if p is not iface]
            if slot.writer is iface:
                slot.writer = None
            watch = slot.watch
            last = not slot.proxies
            if watch is not None:
                for remove in (
                    watch.bbil_remove_data_interface,
                    watch.bbil_remove_reader_interface,
                    watch.bbil_remove_writer_interface,
                    watch.bbil_remove_message_interface,
                ):
                    remove(iface)
                if last:
                    slot.watch = None
        if watch is not None:
            if last:
                self.bb.unregister_listener(watch)
            else:
                self.bb.update_listener(watch, _WATCH_FLAGS)
        self.own, self.own_event = uid, False
        try:
            self.bb.close(iface)
        finally:
            self.own = ""
        self.serials.discard(iface.serial())
        if last:
            del self.slots[slot.handle]
            del self.by_uid[uid]
            with slot.lock:  # a watch callback in flight sees the block closed
                slot.block.unlink()
                slot.block.close()
        else:
            with slot.lock:
                anchor = slot.anchor()
                if slot.writer is None and anchor is not None and not anchor.has_writer():
                    slot.block.set_flags(0)
        return self.own_event

    def _observe(self, on: bool) -> dict[str, Any]:
        if on and self.observer is None:
            self.observer = _Observe(self)
            self.bb.register_observer(self.observer)
        elif not on and self.observer is not None:
            self.bb.unregister_observer(self.observer)
            self.observer = None
        return {"ok": True}

    # ------------------------------------------------------------------ data and messages

    def _published(self, handle: int) -> None:
        """The worker's writer of slot ``handle`` wrote: publish the block in main."""
        slot = self.slots.get(handle)
        if slot is None:
            return  # closed meanwhile
        slot.block.clear_pending(TO_MAIN)
        with _FENCE:  # the flag is clear before the block is read
            pass
        w = slot.writer  # used by this thread only (closing it elsewhere: invalid below)
        if w is None or slot.block.closed:
            return
        try:
            slot.block.read_into(slot.buf)
            w.from_bytes(slot.buf)
            w.write()  # main listeners run here, with no slot lock held
        except (InterfaceInvalidError, SharedMemoryError):
            return  # the worker closed it, or went away, meanwhile

    def _message(self, payload: memoryview) -> None:
        """A worker's reader sent a message: enqueue it through its main-side proxy."""
        if len(payload) < _HANDLE:
            raise NetworkError(f"worker {self.name}: truncated message frame")
        handle = int.from_bytes(payload[:_HANDLE], "little")
        frame = decode_message(payload[_HANDLE:])
        entry = self.instances.get(handle)
        if entry is None:
            return
        _, iface = entry
        if iface.is_writer() or frame.type_name != iface.type_name() or frame.id != iface.id():
            raise NetworkError(f"worker {self.name}: message frame for the wrong instance")
        mcls = type(iface)._messages.get(frame.message_type)
        if mcls is None or len(frame.block) != mcls.data_size():
            raise NetworkError(
                f"worker {self.name}: bad message {frame.message_type} for {iface.uid()}"
            )
        msg = mcls()
        msg.from_bytes(frame.block)
        mark_relayed(msg, frame.hops, frame.sender_thread)
        if iface.is_valid():  # no slot lock: message listeners run in here
            try:  # the writer sees the id the worker's reader saw
                forward_message(iface, msg, frame.msgid)
            except FawkesError as exc:
                _log.debug("worker %s: message %s dropped: %s", self.name, mcls.__name__, exc)

    # ------------------------------------------------------------------ the end

    def _on_close(self) -> None:
        self.shutdown()
        self.host._forget(self)

    def shutdown(self) -> None:
        """Close every proxy (writers first), unlink every segment, close the channel."""
        with self.lock:
            if self.gone:
                return
            self.gone = True
            handles = sorted(self.instances, key=lambda h: not self.instances[h][1].is_writer())
            for h in handles:
                try:
                    self._close_inst(h)
                except Exception:  # noqa: BLE001 - cleanup of a worker: logged, the rest still close
                    _log.exception("worker %s: closing an instance failed", self.name)
            for slot in list(self.slots.values()):  # none left normally
                slot.block.unlink()
                slot.block.close()
            self.slots.clear()
            self.by_uid.clear()
            if self.observer is not None:
                self.bb.unregister_observer(self.observer)
                self.observer = None
        self.channel.close()

    def segments(self) -> list[str]:
        """Names of this worker's live segments."""
        with self.lock:
            return sorted(s.block.name for s in self.slots.values())


def _name(v: object) -> str:
    if not isinstance(v, str):
        raise ValueError(f"expected a name, got {v!r}")
    return v


def _pattern(v: object) -> str:
    if v is None:
        return "*"
    return _name(v)


def _int(v: object) -> int:
    if not isinstance(v, int) or isinstance(v, bool):
        raise ValueError(f"expected a handle, got {v!r}")
    return v


class SharedMemoryHost:
    """Serves the shared-memory blackboard of worker processes over a main blackboard.

    Args:
        blackboard: The main process's blackboard (the owner of every interface).
        runtime_dir: Where the per-worker sockets are made (owner-only); default
            :func:`fawkes._runtime.runtime_dir`.
        max_instances: The most instances one worker may have open at a time.

    Raises:
        SharedMemoryError: On a CPU where the seqlock is not safe (see ``seqlock_supported``).
    """

    def __init__(
        self,
        blackboard: BlackBoard,
        runtime_dir: str | os.PathLike[str] | None = None,
        *,
        max_instances: int = 4096,
    ) -> None:
        if not seqlock_supported():
            raise SharedMemoryError(
                "the shared-memory blackboard needs an x86-64 CPU (its seqlock relies on the "
                "order in which that CPU makes stores visible)"
            )
        if runtime_dir is None:
            from fawkes._runtime import runtime_dir as default_dir

            runtime_dir = default_dir(create=True)
        self.blackboard = blackboard
        self.runtime_dir = Path(runtime_dir)
        self.max_instances = max_instances
        self._lock = threading.Lock()
        self._sessions: dict[str, _Session] = {}
        self._listening: dict[str, tuple[socket.socket, Path, Service]] = {}
        self._counter = itertools.count(1)
        self._classes: dict[tuple[str, bytes], type[Interface]] = {}
        # segments a main process killed with kill -9 could not unlink: gone at the next start
        stale = sweep_stale()
        if stale:
            _log.info("removed %d shared-memory segment(s) of dead processes", len(stale))
        self._closed = False

    def _class_for(
        self, type_name: str, hash_: bytes, definition: object
    ) -> type[Interface] | None:
        """The class to open ``type_name`` with ``hash_`` by (None: open by name).

        A class registered under the name with that hash, else one built (once, then kept)
        from the definition a worker sent — plain data, validated like any definition.
        """
        key = (type_name, hash_)
        with self._lock:
            cls = self._classes.get(key)
        if cls is not None:
            return cls
        known = self.blackboard.interface_types.resolve(type_name)
        if known is not None and known.hash() == hash_:
            return known
        if definition is None:
            return None
        defn = definition_from_json(definition)
        if defn.type_name != type_name or defn.hash != hash_:
            raise ValueError(f"the definition sent for {type_name} names another type or hash")
        cls = build_interface_class(defn, module="fawkes.blackboard.shm.worker_types")
        with self._lock:
            if len(self._classes) >= _MAX_CLASSES:
                raise BlackBoardOutOfMemoryError(
                    f"workers sent {_MAX_CLASSES} interface definitions (the cap)"
                )
            return self._classes.setdefault(key, cls)

    def accept_worker(self, name: str, timeout: float = ACCEPT_TIMEOUT) -> str:
        """Prepare the channel of worker ``name``; return the address to hand to it.

        The worker connects with ``SharedMemoryBlackBoard.connect(address)`` within
        ``timeout`` seconds (else the endpoint is removed). The address names an owner-only
        Unix socket and a one-time token.

        Raises:
            ValueError: If ``name`` is not a plain name or a worker of that name exists.
            SharedMemoryError: If the host is closed or the socket cannot be made.
        """
        if not name or not set(name) <= _NAME_OK or len(name) > 64:
            raise ValueError(f"invalid worker name {name!r}: 1-64 of [A-Za-z0-9_.-]")
        with self._lock:
            if self._closed:
                raise SharedMemoryError("the shared-memory host is closed")
            if name in self._sessions or name in self._listening:
                raise ValueError(f"a worker named {name!r} is connected already")
            self.runtime_dir.mkdir(mode=0o700, parents=True, exist_ok=True)
            path = self.runtime_dir / f"shm-{os.getpid()}-{next(self._counter)}.sock"
            token = secrets.token_hex(16)
            srv = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            try:
                with contextlib.suppress(FileNotFoundError):
                    path.unlink()
                srv.bind(str(path))
                os.chmod(path, 0o600)
                srv.listen(1)
            except OSError as exc:
                srv.close()
                raise SharedMemoryError(
                    f"cannot listen on {path} for worker {name}: {exc.strerror}",
                    segment=str(path),
                ) from None
            t = Service(
                f"shm-accept-{name}",
                functools.partial(self._accept, name, srv, path, token, timeout),
            )
            self._listening[name] = (srv, path, t)
        t.start()
        return f"{path}#{token}"

    def _accept(
        self, name: str, srv: socket.socket, path: Path, token: str, timeout: float
    ) -> None:
        srv.settimeout(timeout)
        try:
            conn, _ = srv.accept()
        except OSError:
            conn = None
        finally:
            srv.close()
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
        with self._lock:
            self._listening.pop(name, None)
            if conn is None:
                _log.debug("worker %s did not connect within %.1f s", name, timeout)
                return
            if self._closed:
                conn.close()
                return
            session = _Session(self, name, conn)
            session.token = token
            self._sessions[name] = session
        session.channel.start()

    def _forget(self, session: _Session) -> None:
        with self._lock:
            if self._sessions.get(session.name) is session:
                del self._sessions[session.name]

    def worker_gone(self, name: str) -> None:
        """Undo everything worker ``name`` had open (idempotent; also runs on end of file)."""
        with self._lock:
            session = self._sessions.pop(name, None)
            listening = self._listening.pop(name, None)
        if listening is not None:
            srv, _, t = listening
            with contextlib.suppress(OSError):
                srv.shutdown(socket.SHUT_RDWR)
            srv.close()
            t.join(2.0)  # not from its own thread (Service.join returns then)
        if session is not None:
            session.shutdown()

    def workers(self) -> list[str]:
        """Names of the connected workers."""
        with self._lock:
            return sorted(self._sessions)

    def worker_pid(self, name: str) -> int:
        """The pid a connected worker reported (0 if unknown)."""
        with self._lock:
            s = self._sessions.get(name)
            return s.pid if s is not None else 0

    def segments(self, name: str | None = None) -> list[str]:
        """Live segment names (of worker ``name``, or of all workers)."""
        with self._lock:
            sessions = [s for n, s in self._sessions.items() if name is None or n == name]
        return sorted(seg for s in sessions for seg in s.segments())

    def close(self) -> None:
        """Disconnect every worker and undo their shares (the application's stop)."""
        with self._lock:
            self._closed = True
            names = list(self._sessions) + list(self._listening)
        for n in names:
            self.worker_gone(n)

    def __repr__(self) -> str:
        return f"<SharedMemoryHost {len(self._sessions)} workers>"
