"""``FawkesRemoteBlackBoard``: the blackboard of a (C++ or fawkes-py) Fawkes over its protocol.

The SPEC §3-§5 API against the blackboard component of a Fawkes network server, as C++
``RemoteBlackBoard`` provides it: open returns proxy instances of the same interface classes
(so the XML must be the one the server uses: same hash), ``read()``/``write()`` work on a local
mirror kept up to date by the server's data frames, messages go to the writer wherever it
lives, listeners hear data, message and reader/writer events, observers hear interfaces being
created and destroyed. Listener and observer callbacks run in one event thread of this
blackboard, in arrival order.

If the connection dies every instance becomes invalid (``read()``/``write()`` raise
``InterfaceInvalidError``, ``is_valid()`` is False) and pending calls raise ``NetworkError``.
As C++ ``RemoteBlackBoard::try_aliveness_restore()`` does, the invalid instances are opened
again once the connection is back — with ``auto_reconnect`` as soon as the client has
reconnected, otherwise when :meth:`FawkesRemoteBlackBoard.try_aliveness_restore` is called:
the same ``Interface`` objects become valid again with new serials, their listeners are
attached again before the first event of the new instance (none is lost), a writer keeps
its private data (its next ``write()`` publishes it), a reader gets the server's current
data. An instance that cannot be re-opened (e.g. another writer
took the interface meanwhile) stays invalid and is tried again at the next reconnection.

Both blackboard dialects are spoken: release 1.3.0 and the newer one (``dialect="1.3"``,
``"master"`` or ``"auto"``, the default: detected from the server's first ``OPEN_SUCCESS`` —
its size relative to the data size — or interface event; until then ``list()`` with patterns
is answered from ``LIST_ALL``, which both dialects share).

    with FawkesRemoteBlackBoard("127.0.0.1", 1910) as bb:
        pose = bb.open_for_reading("Position3DInterface", "Pose")
        pose.read()
"""

from __future__ import annotations

import builtins
import fnmatch
import logging
import threading
import uuid
from typing import TYPE_CHECKING

from fawkes.blackboard.core import BlackBoardCore, EventList
from fawkes.blackboard.interface_info import BlackBoardStatistics, InterfaceInfo
from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
from fawkes.clock.clock import Clock
from fawkes.clock.time import Time
from fawkes.errors import (
    InterfaceInvalidError,
    InterfaceVersionMismatchError,
    NetworkError,
)
from fawkes.interface.binding import InstanceBinding, mediator_of
from fawkes.interface.interface import Interface
from fawkes.netcomm._event_thread import EventThread
from fawkes.netcomm._remote_inbound import PendingCalls, PendingList, PendingOpen, RemoteInbound
from fawkes.netcomm._remote_instance import REMOTE_OWNER, InstanceTable, RemoteInstance
from fawkes.netcomm.bb_messages import (
    InterfaceInfoEntry,
    InterfaceMessageMessage,
    ListRequestMessage,
    OpenMessage,
    SerialMessage,
)
from fawkes.netcomm.client import FawkesNetworkClient
from fawkes.netcomm.dialect import Dialect, bb_msgid_to_wire, parse_dialect
from fawkes.netcomm.ids import BBMsg, ComponentId
from fawkes.netcomm.server import DEFAULT_PORT

if TYPE_CHECKING:
    from collections.abc import Iterable

    from fawkes.interface.message import Message

__all__ = ["FawkesRemoteBlackBoard"]

_log = logging.getLogger("fawkes.netcomm")
_CID = ComponentId.BLACKBOARD


class FawkesRemoteBlackBoard(BlackBoardCore):
    """A remote blackboard over the Fawkes network protocol (C++ ``RemoteBlackBoard``).

    Args:
        host: The Fawkes network server (C++ Fawkes, or fawkes-py with ``fawkesnet``).
        port: Its port (1910 by default).
        timeout: Seconds to wait for the connection and for each reply.
        clock: Time-stamps writes and messages (default: system time).
        auto_reconnect: Reconnect after the connection was lost (and re-open the
            instances that became invalid).
        reconnect_interval: Seconds between reconnection attempts.
        dialect: The server's blackboard dialect: ``"1.3"`` (release 1.3.0), ``"master"``
            (newer upstream, fawkes-py's default endpoint) or ``"auto"`` (detect it).

    Raises:
        NetworkError: If the server cannot be reached within ``timeout``.
        ValueError: If ``dialect`` is none of the three.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        *,
        timeout: float = 5.0,
        clock: Clock | None = None,
        auto_reconnect: bool = True,
        reconnect_interval: float = 1.0,
        dialect: str | Dialect = "auto",
    ) -> None:
        self._fixed_dialect = (
            None if dialect == "auto" else parse_dialect(dialect, "remote blackboard dialect")
        )
        #: The dialect in use; None while ``auto`` has not detected it yet.
        self._dialect: Dialect | None = self._fixed_dialect
        super().__init__(clock)
        self.timeout = timeout
        self._mem_serials: dict[str, int] = {}
        self._pending = PendingCalls()
        # The open proxies by serial, and the instances lost with the connection.
        self._table = InstanceTable(self._lock)
        self._restore_lock = threading.Lock()
        self._closed = False
        self._events = EventThread(f"fawkesnet-rbb-events:{host}:{port}")
        self._client = FawkesNetworkClient(
            host, port, auto_reconnect=auto_reconnect, reconnect_interval=reconnect_interval
        )
        self._inbound = RemoteInbound(self, self._pending, self._table)
        self._client.register_handler(_CID, self._inbound)
        try:
            self._client.connect(timeout)
        except BaseException:
            self._client.disconnect()
            self._events.stop()
            raise

    @property
    def client(self) -> FawkesNetworkClient:
        """The network client underneath."""
        return self._client

    @property
    def dialect(self) -> Dialect | None:
        """The server's blackboard dialect (None while ``auto`` has not detected it)."""
        return self._dialect

    def _wire(self, msgid: int) -> int:
        return bb_msgid_to_wire(msgid, self._dialect or Dialect.MASTER)

    def __repr__(self) -> str:
        state = "alive" if self.is_alive() else "disconnected"
        return (
            f"<FawkesRemoteBlackBoard {self._client.host}:{self._client.port} {state}, "
            f"{len(self._table.by_serial)} instances>"
        )

    # ================================================================== life cycle

    def is_alive(self) -> bool:
        """True while connected to the server."""
        return not self._closed and self._client.connected()

    def try_aliveness_restore(self) -> bool:
        """Reconnect if needed and re-open the invalid instances (C++'s method of this name).

        Returns:
            True if connected afterwards (instances that could not be re-opened stay invalid
            and are listed by :meth:`invalid_instances`).
        """
        if self._closed:
            return False
        if not self._client.connected():
            try:
                self._client.connect(self.timeout)
            except NetworkError:
                return False
        self._reopen()
        return self._client.connected()

    def invalid_instances(self) -> builtins.list[Interface]:
        """Instances that became invalid with the connection and are not re-opened yet."""
        with self._lock:
            return list(self._table.lost)

    def _reopen(self) -> None:
        """Open every lost instance again (any thread but the network thread)."""
        with self._restore_lock:
            lost = self._table.take_lost()
            failed: list[Interface] = []
            for iface in lost:
                if self._closed:
                    return
                try:
                    self._request_open(
                        type(iface), iface.id(), iface.owner(), iface.is_writer(), reuse=iface
                    )
                except Exception as e:  # noqa: BLE001 - re-open after a reconnect: logged, retried later
                    _log.info("re-opening %s after reconnecting failed: %s", iface.uid(), e)
                    failed.append(iface)
            # A re-opened instance got its listeners in the network thread, before its first
            # event (_attach_instance); the failed ones are tried again at the next chance.
            self._table.put_back(failed)

    def close_all(self) -> None:
        """Close every open instance (and forget the invalid ones)."""
        with self._lock:
            instances = [m.iface for m in self._table.all()]
            self._table.take_lost()
        for iface in instances:
            self.close(iface)

    def shutdown(self) -> None:
        """Disconnect and stop the network and event threads (idempotent).

        Every instance becomes invalid; the server closes them.
        """
        if self._closed:
            return
        self._closed = True
        self._client.auto_reconnect = False
        self._client.disconnect()
        self._events.stop()

    def __enter__(self) -> FawkesRemoteBlackBoard:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    def _check_call(self) -> None:
        if self._closed:
            raise NetworkError("this FawkesRemoteBlackBoard was shut down")
        if self._client.in_network_thread():
            raise RuntimeError("blocking remote blackboard call from the network thread")

    # ================================================================== sending (proxies)

    def _send_message(self, serial: uuid.UUID, msg: Message) -> None:
        source = msg.source_id() or serial
        payload = InterfaceMessageMessage(
            serial, source, msg.type_name(), msg.id(), msg.hops(), msg.to_bytes()
        ).encode(self._dialect or Dialect.MASTER)
        self._client.enqueue(_CID, self._wire(BBMsg.INTERFACE_MESSAGE), payload)

    # ================================================================== opening

    def mem_serial_of(self, uid: str) -> int:
        """The local memory serial of ``uid`` (one number per uid, from 1)."""
        with self._lock:
            n = self._mem_serials.get(uid)
            if n is None:
                n = len(self._mem_serials) + 1
                self._mem_serials[uid] = n
            return n

    def _open(
        self, cls: type[Interface], ident: str, owner: str, writer: bool, events: EventList
    ) -> Interface:
        """Open ``cls::ident`` on the server (its events come back as frames).

        Raises:
            WriterActiveError: If the interface has a writer already.
            InterfaceVersionMismatchError: If the server's definition has another hash.
            InterfaceNotFoundError: If the type is unknown on the server.
            NetworkError: If the connection fails or no reply comes in time.
        """
        return self._request_open(cls, ident, owner, writer)

    def _request_open(
        self,
        cls: type[Interface],
        ident: str,
        owner_name: str,
        writer: bool,
        reuse: Interface | None = None,
    ) -> Interface:
        self._check_call()
        payload = OpenMessage(cls.type_name(), ident, cls.hash()).encode()
        msgid = BBMsg.OPEN_FOR_WRITING if writer else BBMsg.OPEN_FOR_READING
        pend = self._pending.call(
            self._pending.opens,
            PendingOpen(cls, ident, writer, owner_name, reuse),
            lambda: self._client.enqueue(_CID, msgid, payload),
            self.timeout,
            f"no reply to opening {cls.type_name()}::{ident} within {self.timeout} s",
        )
        assert pend.iface is not None
        return pend.iface

    def _open_targets(
        self, type_pattern: str, id_pattern: str
    ) -> builtins.list[tuple[type[Interface], str]]:
        """Every remote interface matching the patterns (its hash checked against ours)."""
        targets: builtins.list[tuple[type[Interface], str]] = []
        for info in self.list(type_pattern, id_pattern):
            cls = self.interface_types.get(info.type)
            if cls.hash() != info.hash:
                raise InterfaceVersionMismatchError(
                    f"{info.uid} has hash {info.hash_printable} on the server, "
                    f"{cls.hash_printable()} here",
                    uid=info.uid,
                )
            targets.append((cls, info.id))
        return targets

    # ================================================================== closing

    def close(self, iface: Interface | None = None) -> None:
        """Close ``iface`` (a no-op if it is closed or invalid already).

        Without an argument, close the remote blackboard itself (:meth:`shutdown`).

        Raises:
            InterfaceInvalidError: If ``iface`` belongs to another blackboard.
        """
        if iface is None:
            self.shutdown()
            return
        m = mediator_of(iface)
        if not iface.is_valid():
            with self._lock:  # closed while lost: not re-opened either
                self._table.forget_lost(iface)
            return
        if not isinstance(m, RemoteInstance) or m.bb is not self:
            raise InterfaceInvalidError(
                f"{iface.uid()} is not an instance of this blackboard", uid=iface.uid()
            )
        with self._lock:
            self._table.remove(m.key)
            m.drop_all()
            binding = InstanceBinding.find(iface)
            if binding is not None:
                binding.close()
        try:
            payload = SerialMessage(m.serial).encode(self._dialect or Dialect.MASTER)
            self._client.enqueue(_CID, self._wire(BBMsg.CLOSE), payload)
        except NetworkError:
            pass  # the server closes it when it notices the connection is gone

    # ================================================================== listing

    def _list(self, msgid: int, payload: bytes) -> list[InterfaceInfo]:
        self._check_call()
        pend = self._pending.call(
            self._pending.lists,
            PendingList(),
            lambda: self._client.enqueue(_CID, msgid, payload),
            self.timeout,
            f"no interface list within {self.timeout} s",
        )
        infos = [self._info(e) for e in pend.entries]
        infos.sort(key=lambda i: i.uid)
        return infos

    def _info(self, e: InterfaceInfoEntry) -> InterfaceInfo:
        uid = f"{e.type}::{e.id}"
        with self._lock:
            mine = [m for m in self._table.all() if m.uid == uid and m.iface is not None]
        my_writer = next((m.iface.owner() for m in mine if m.writer), None)
        my_readers = [m.iface.owner() for m in mine if not m.writer]
        writer = my_writer if my_writer is not None else (REMOTE_OWNER if e.has_writer else "")
        others = max(0, e.num_readers - len(my_readers))
        return InterfaceInfo(
            type=e.type,
            id=e.id,
            uid=uid,
            hash=e.hash,
            hash_printable=e.hash.hex().upper(),
            mem_serial=e.mem_serial,
            has_writer=e.has_writer,
            num_readers=e.num_readers,
            writer=writer,
            readers=(*my_readers, *([REMOTE_OWNER] * others)),
            timestamp=Time(e.timestamp_sec, e.timestamp_usec),
        )

    def list_all(self) -> list[InterfaceInfo]:
        """Every interface of the remote blackboard, sorted by uid."""
        return self._list(BBMsg.LIST_ALL, b"")

    def list(self, type_pattern: str = "*", id_pattern: str = "*") -> list[InterfaceInfo]:
        """The remote interfaces matching the glob patterns, sorted by uid."""
        if self._dialect is None:  # LIST has another id in each dialect: filter LIST_ALL
            return [
                i
                for i in self._list(BBMsg.LIST_ALL, b"")
                if fnmatch.fnmatchcase(i.type, type_pattern)
                and fnmatch.fnmatchcase(i.id, id_pattern)
            ]
        payload = ListRequestMessage(type_pattern, id_pattern).encode()
        return self._list(self._wire(BBMsg.LIST), payload)

    def statistics(self) -> BlackBoardStatistics:
        """Counts of this blackboard's open instances, listeners and observers."""
        with self._lock:
            ms = self._table.all()
            return BlackBoardStatistics(
                interfaces=len({m.uid for m in ms}),
                writers=sum(1 for m in ms if m.writer),
                readers=sum(1 for m in ms if not m.writer),
                listeners=len(self._listeners),
                observers=len(self._observers),
            )

    # ================================================================== listeners

    def _entries_of(self, iface: Interface) -> RemoteInstance | None:
        m = mediator_of(iface)
        if isinstance(m, RemoteInstance) and m.bb is self and iface.is_valid():
            return m
        return None

    def _all_entries(self) -> Iterable[RemoteInstance]:
        return self._table.all()

    def _observers_of(
        self, created: bool, type_name: str, ident: str
    ) -> builtins.list[BlackBoardInterfaceObserver]:
        """The observers of creation (or destruction) of ``type_name::ident``."""
        return self._observers_matching(created, type_name, ident)
