"""``BlackBoardNetworkHandler``: the blackboard over the network (component 2).

What a C++ ``RemoteBlackBoard`` (or a :class:`~fawkes.netcomm.FawkesRemoteBlackBoard`) needs,
as recorded from Fawkes 1.3 (PROTOCOL-NOTES §7):

- ``LIST_ALL`` / ``LIST`` (glob patterns) → ``INTERFACE_LIST``.
- ``OPEN_FOR_READING`` / ``OPEN_FOR_WRITING`` → ``OPEN_SUCCESS`` (the instance serial, writer
  and reader counts including the new instance, the current data) or ``OPEN_FAILURE`` with
  ``UNKNOWN_TYPE``, ``HASH_MISMATCH``, ``WRITER_EXISTS`` or ``UNKNOWN_ERR``. Each remote
  instance is a real instance on the local blackboard, owned by ``remote@host:port``.
- ``DATA_CHANGED`` / ``DATA_REFRESHED`` from a remote writer → ``write()``; every write then
  sends ``DATA_REFRESHED`` (and ``DATA_CHANGED`` if values changed) to the connection of every
  instance of the interface, the writer's own included, each with that instance's serial.
- ``INTERFACE_MESSAGE`` from a remote reader → enqueued through its instance (message id and
  hops kept); a message for a remote writer is forwarded to its connection with the serial
  rewritten to the writer's instance (and kept out of the local queue).
- ``READER_ADDED``/``_REMOVED`` and ``WRITER_ADDED``/``_REMOVED`` to the connections holding
  other instances; ``INTERFACE_CREATED``/``_DESTROYED`` broadcast to every client.
- ``CLOSE``; a disconnect closes every instance of that client.

**Fixed upstream behaviour:** Fawkes 1.3 opens the interface *before* comparing hashes and
never closes it on a mismatch (the leaked instance outlives the client, and a leaked writer
blocks the uid for good); fawkes-py compares first and opens nothing. Unknown serials, data of
the wrong size and unknown message types are ignored with a log message, as in C++.
"""

from __future__ import annotations

import logging
import threading
import uuid
from typing import TYPE_CHECKING, Any

from fawkes.blackboard.interface_listener import BBIL_FLAG_ALL, BlackBoardInterfaceListener
from fawkes.blackboard.interface_observer import BlackBoardInterfaceObserver
from fawkes.errors import (
    FawkesError,
    InterfaceNotFoundError,
    InterfaceVersionMismatchError,
    NoWritingInstanceError,
    UnknownTypeError,
    WriterActiveError,
)
from fawkes.interface import registry
from fawkes.netcomm.bb_messages import (
    DataMessage,
    EventSerialMessage,
    InterfaceEventMessage,
    InterfaceInfoEntry,
    InterfaceListMessage,
    InterfaceMessageMessage,
    ListRequestMessage,
    OpenFailureMessage,
    OpenMessage,
    OpenSuccessMessage,
    SerialMessage,
    data_frame_prefix,
)
from fawkes.netcomm.frame import Frame
from fawkes.netcomm.handler import FawkesNetworkHandler
from fawkes.netcomm.ids import BBError, BBMsg, ComponentId

if TYPE_CHECKING:
    from fawkes.blackboard.blackboard import BlackBoard
    from fawkes.blackboard.interface_info import InterfaceInfo
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message
    from fawkes.netcomm.server import FawkesNetworkServer

__all__ = ["DEFAULT_MAX_INTERFACES_PER_CLIENT", "BlackBoardNetworkHandler"]

#: How many instances one client may hold open at a time (``OPEN_FAILURE`` beyond).
DEFAULT_MAX_INTERFACES_PER_CLIENT = 1000

_log = logging.getLogger("fawkes.netcomm")
_CID = ComponentId.BLACKBOARD


class _Served:
    """One instance opened for a client, with its listener."""

    __slots__ = (
        "announced",
        "changed_prefix",
        "client",
        "iface",
        "key",
        "listener",
        "lock",
        "refreshed_prefix",
        "serial",
        "shared",
    )

    def __init__(self, client: int, iface: Interface) -> None:
        self.client = client
        self.iface = iface
        self.serial = iface.serial()
        self.key = self.serial.bytes
        self.lock = threading.Lock()
        self.announced = False
        self.listener: _ServedListener | None = None
        size = iface.data_size()
        self.refreshed_prefix = data_frame_prefix(BBMsg.DATA_REFRESHED, self.serial, size)
        self.changed_prefix = data_frame_prefix(BBMsg.DATA_CHANGED, self.serial, size)
        # The blackboard's shared block of the uid (the InterfaceMediator's ``data`` and
        # ``lock``): data frames carry a snapshot of it, taken once per frame.
        self.shared: Any = iface._m


class _ServedListener(BlackBoardInterfaceListener):
    """Sends the events of one served instance to its client."""

    def __init__(self, server: FawkesNetworkServer, served: _Served) -> None:
        super().__init__(f"NetIL/{served.iface.uid()}")
        self._server = server
        self._served = served
        iface = served.iface
        self.bbil_add_data_interface(iface)
        self.bbil_add_reader_interface(iface)
        self.bbil_add_writer_interface(iface)
        if iface.is_writer():
            self.bbil_add_message_interface(iface)

    def _send_data(self, prefix: bytes) -> None:
        served = self._served
        shared = served.shared
        with served.lock:
            if not served.announced:
                return  # the data goes out with OPEN_SUCCESS
            with shared.lock:
                data = bytes(shared.data)
            self._server.send_raw(served.client, prefix + data)

    def bb_interface_data_refreshed(self, iface: Interface) -> None:
        """Send ``DATA_REFRESHED``."""
        self._send_data(self._served.refreshed_prefix)

    def bb_interface_data_changed(self, iface: Interface) -> None:
        """Send ``DATA_CHANGED``."""
        self._send_data(self._served.changed_prefix)

    def bb_interface_message_received(self, iface: Interface, msg: Message) -> bool:
        """Forward the message to the remote writer; keep it out of the local queue."""
        served = self._served
        source = msg.source_id() or msg.sender_id() or uuid.UUID(int=0)
        payload = InterfaceMessageMessage(
            served.serial, source, msg.type_name(), msg.id(), msg.hops(), msg.to_bytes()
        ).encode()
        self._server.send(served.client, _CID, BBMsg.INTERFACE_MESSAGE, payload)
        return False

    def _event(self, msgid: int, serial: uuid.UUID) -> None:
        served = self._served
        if served.announced:
            payload = EventSerialMessage(served.serial, serial).encode()
            self._server.send(served.client, _CID, msgid, payload)

    def bb_interface_reader_added(self, iface: Interface, serial: uuid.UUID) -> None:
        """Send ``READER_ADDED``."""
        self._event(BBMsg.READER_ADDED, serial)

    def bb_interface_reader_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        """Send ``READER_REMOVED``."""
        self._event(BBMsg.READER_REMOVED, serial)

    def bb_interface_writer_added(self, iface: Interface, serial: uuid.UUID) -> None:
        """Send ``WRITER_ADDED``."""
        self._event(BBMsg.WRITER_ADDED, serial)

    def bb_interface_writer_removed(self, iface: Interface, serial: uuid.UUID) -> None:
        """Send ``WRITER_REMOVED``."""
        self._event(BBMsg.WRITER_REMOVED, serial)


class _Observer(BlackBoardInterfaceObserver):
    """Broadcasts interface creation and destruction to every client."""

    def __init__(self, server: FawkesNetworkServer) -> None:
        super().__init__()
        self._server = server
        self.bbio_add_observed_create("*", "*")
        self.bbio_add_observed_destroy("*", "*")

    def _broadcast(self, msgid: int, type_name: str, ident: str) -> None:
        try:
            payload = InterfaceEventMessage(type_name, ident).encode()
        except ValueError:
            return
        self._server.broadcast(_CID, msgid, payload)

    def bb_interface_created(self, type: str, id: str) -> None:
        """Broadcast ``INTERFACE_CREATED``."""
        self._broadcast(BBMsg.INTERFACE_CREATED, type, id)

    def bb_interface_destroyed(self, type: str, id: str) -> None:
        """Broadcast ``INTERFACE_DESTROYED``."""
        self._broadcast(BBMsg.INTERFACE_DESTROYED, type, id)


def info_entry(info: InterfaceInfo) -> InterfaceInfoEntry:
    """The ``INTERFACE_LIST`` element of an :class:`~fawkes.blackboard.InterfaceInfo`."""
    return InterfaceInfoEntry(
        info.type,
        info.id,
        info.hash,
        info.mem_serial,
        info.has_writer,
        info.num_readers,
        info.timestamp.sec,
        info.timestamp.usec,
    )


class BlackBoardNetworkHandler(FawkesNetworkHandler):
    """Serves a blackboard to network clients (C++ ``BlackBoardNetworkHandler``).

    Args:
        blackboard: The blackboard (usually the ``fawkesnet`` thread's view of it).
        server: The server to send through.
        max_interfaces_per_client: Instances one client may hold open at a time; one more
            open request is answered with ``OPEN_FAILURE`` (``UNKNOWN_ERR``, the protocol's
            generic error) and opens nothing.

    Raises:
        ValueError: If ``max_interfaces_per_client`` is not positive.
    """

    component_id = _CID

    def __init__(
        self,
        blackboard: BlackBoard,
        server: FawkesNetworkServer,
        *,
        max_interfaces_per_client: int = DEFAULT_MAX_INTERFACES_PER_CLIENT,
    ) -> None:
        if max_interfaces_per_client < 1:
            raise ValueError(
                f"max_interfaces_per_client must be at least 1, got {max_interfaces_per_client}"
            )
        self._bb = blackboard
        self._server = server
        self._max_per_client = max_interfaces_per_client
        self._lock = threading.Lock()
        self._served: dict[bytes, _Served] = {}
        # The same instances by client: a disconnect closes them in one pass.
        self._by_client: dict[int, dict[bytes, _Served]] = {}
        self._cap_logged: set[int] = set()
        self._observer = _Observer(server)
        blackboard.register_observer(self._observer)

    def served_instances(self) -> list[Interface]:
        """The instances currently open for clients."""
        with self._lock:
            return [s.iface for s in self._served.values()]

    # ------------------------------------------------------------------ frames

    def handle_frame(self, client_id: int, frame: Frame) -> None:
        """Serve one blackboard request."""
        m = frame.msgid
        if m == BBMsg.LIST_ALL:
            self._send_list(client_id, self._bb.list_all())
        elif m == BBMsg.LIST:
            req = ListRequestMessage.decode(frame.payload)
            self._send_list(client_id, self._bb.list(req.type_pattern, req.id_pattern))
        elif m in (BBMsg.OPEN_FOR_READING, BBMsg.OPEN_FOR_WRITING):
            self._open(client_id, OpenMessage.decode(frame.payload), m == BBMsg.OPEN_FOR_WRITING)
        elif m == BBMsg.CLOSE:
            self._close(client_id, SerialMessage.decode(frame.payload).serial.bytes)
        elif m == BBMsg.DATA_CHANGED or m == BBMsg.DATA_REFRESHED:
            self._data(client_id, frame.payload)
        elif m == BBMsg.INTERFACE_MESSAGE:
            self._message(client_id, InterfaceMessageMessage.decode(frame.payload))
        else:
            _log.debug("blackboard handler: ignoring message %d from client %d", m, client_id)

    def _send_list(self, client_id: int, infos: list[InterfaceInfo]) -> None:
        payload = InterfaceListMessage(tuple(info_entry(i) for i in infos)).encode()
        self._server.send(client_id, _CID, BBMsg.INTERFACE_LIST, payload)

    def _fail(self, client_id: int, code: BBError) -> None:
        self._server.send(client_id, _CID, BBMsg.OPEN_FAILURE, OpenFailureMessage(code).encode())

    def _open(self, client_id: int, req: OpenMessage, writer: bool) -> None:
        uid = f"{req.type}::{req.id}"
        if len(self._by_client.get(client_id, ())) >= self._max_per_client:
            if client_id not in self._cap_logged:  # once per client: an attack is not news
                self._cap_logged.add(client_id)
                _log.warning(
                    "client %d (%s) holds %d instances, the limit "
                    "(/fawkes/fawkesnet/max_interfaces_per_client): further opens fail",
                    client_id,
                    self._server.client_address(client_id),
                    self._max_per_client,
                )
            self._fail(client_id, BBError.UNKNOWN_ERR)
            return
        cls = registry.resolve(req.type) if req.type.isalnum() else None
        if cls is None:
            _log.warning("remote open of %s failed: interface type unknown", uid)
            self._fail(client_id, BBError.UNKNOWN_TYPE)
            return
        if cls.hash() != req.hash:
            _log.warning(
                "remote open of %s failed: hash mismatch (remote %s, local %s)",
                uid,
                req.hash.hex().upper(),
                cls.hash_printable(),
            )
            self._fail(client_id, BBError.HASH_MISMATCH)
            return
        owner = f"remote@{self._server.client_address(client_id) or client_id}"
        try:
            if writer:
                iface = self._bb.open_for_writing(cls, req.id, owner)
            else:
                iface = self._bb.open_for_reading(cls, req.id, owner)
        except WriterActiveError:
            _log.warning("remote open of %s for writing failed: it has a writer", uid)
            self._fail(client_id, BBError.WRITER_EXISTS)
            return
        except InterfaceVersionMismatchError:
            _log.warning("remote open of %s failed: it exists with another hash", uid)
            self._fail(client_id, BBError.HASH_MISMATCH)
            return
        except InterfaceNotFoundError:
            self._fail(client_id, BBError.UNKNOWN_TYPE)
            return
        except (ValueError, FawkesError) as e:
            _log.warning("remote open of %s failed: %s", uid, e)
            self._fail(client_id, BBError.UNKNOWN_ERR)
            return
        served = _Served(client_id, iface)
        listener = _ServedListener(self._server, served)
        served.listener = listener
        self._bb.register_listener(listener, BBIL_FLAG_ALL)
        with self._lock:
            self._served[served.key] = served
            self._by_client.setdefault(client_id, {})[served.key] = served
        with served.lock:
            if not writer:
                iface.read()
            payload = OpenSuccessMessage(
                served.serial, iface.has_writer(), iface.num_readers(), iface.to_bytes()
            ).encode()
            self._server.send(client_id, _CID, BBMsg.OPEN_SUCCESS, payload)
            served.announced = True
        if not self._server.client_address(client_id):
            self._close(client_id, served.key)  # the client left meanwhile

    def _own(self, client_id: int, key: bytes, what: str) -> _Served | None:
        served = self._served.get(key)
        if served is None or served.client != client_id:
            _log.debug(
                "blackboard handler: %s from client %d for unknown serial %s ignored",
                what,
                client_id,
                key.hex(),
            )
            return None
        return served

    def _close(self, client_id: int, key: bytes) -> None:
        served = self._own(client_id, key, "CLOSE")
        if served is None:
            return
        with self._lock:
            self._served.pop(key, None)
            mine = self._by_client.get(client_id)
            if mine is not None:
                mine.pop(key, None)
        self._release(served)

    def _release(self, served: _Served) -> None:
        if served.listener is not None:
            self._bb.unregister_listener(served.listener)
        try:
            self._bb.close(served.iface)
        except Exception:
            _log.exception("closing %s for a remote client failed", served.iface.uid())

    def _data(self, client_id: int, payload: bytes) -> None:
        # The hot path of a remote writer: decoded in place (DataMessage's layout).
        if len(payload) < 20 or int.from_bytes(payload[16:20], "big") != len(payload) - 20:
            DataMessage.decode(payload)  # raises the ValueError that names the problem
        served = self._own(client_id, payload[:16], "interface data")
        if served is None:
            return
        iface = served.iface
        if not iface.is_writer():
            _log.warning("client %d sent data for the reading instance %s", client_id, iface.uid())
            return
        data = payload[20:]
        if len(data) != iface.data_size():
            _log.warning(
                "client %d sent %d data bytes for %s, which has %d; ignored",
                client_id,
                len(data),
                iface.uid(),
                iface.data_size(),
            )
            return
        iface.from_bytes(data)
        iface.write()

    def _message(self, client_id: int, mm: InterfaceMessageMessage) -> None:
        served = self._own(client_id, mm.serial.bytes, "interface message")
        if served is None:
            return
        iface: Any = served.iface
        if iface.is_writer():
            _log.warning(
                "client %d sent a message to the writing instance %s", client_id, iface.uid()
            )
            return
        try:
            msg = type(iface).create_message(mm.msg_type)
            msg.from_bytes(mm.data)
        except (UnknownTypeError, ValueError) as e:
            _log.warning("message from client %d for %s ignored: %s", client_id, iface.uid(), e)
            return
        msg._hops = mm.hops
        if mm.msgid > 0:
            iface._msgid = mm.msgid - 1  # the id the remote reader gave it is kept
        try:
            iface.msgq_enqueue(msg)
        except NoWritingInstanceError:
            _log.info("message %s for %s dropped: no writer", mm.msg_type, iface.uid())
        except FawkesError as e:
            _log.warning("message %s for %s dropped: %s", mm.msg_type, iface.uid(), e)

    # ------------------------------------------------------------------ clients

    def client_disconnected(self, client_id: int) -> None:
        """Close every instance the client had open."""
        with self._lock:
            mine = list(self._by_client.pop(client_id, {}).values())
            for s in mine:
                self._served.pop(s.key, None)
            self._cap_logged.discard(client_id)
        for s in mine:
            self._release(s)

    def shutdown(self) -> None:
        """Close every served instance and stop observing."""
        with self._lock:
            everything = list(self._served.values())
            self._served.clear()
            self._by_client.clear()
        for s in everything:
            self._release(s)
        self._bb.unregister_observer(self._observer)
