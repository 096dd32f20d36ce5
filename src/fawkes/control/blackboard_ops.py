"""Blackboard operations of the control endpoint: list, show, send (on any ``BlackBoard``).

Every operation that looks into an interface opens a reader for it (owner
:data:`READER_OWNER`), and closes it again before it returns. Messages are the exception: they
go through one long-lived reader per interface and tool (:class:`MessageSender`), because a
message id counts per reader instance (SPEC §4, as in C++ Fawkes): with a fresh reader per
request every message would have id 1, and the ``(sender_id, id)`` pair that names a message
would not tell two requests apart. Field values for messages may be given as text (``"5"``,
``"true"``, ``"TEST_ENUM_2"``, ``"1,2,3"``) and are parsed by the field's type, or as JSON
values, which go to the field's setter as they are.
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

from fawkes.errors import InterfaceNotFoundError, NoWritingInstanceError, UnknownTypeError
from fawkes.interface.field_types import basic_type

if TYPE_CHECKING:
    from fawkes.blackboard.blackboard import BlackBoard
    from fawkes.blackboard.interface_info import InterfaceInfo
    from fawkes.interface.definition import FieldDef
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message

__all__ = [
    "READER_OWNER",
    "MessageSender",
    "close_message_sender",
    "info_dict",
    "list_interfaces",
    "message_sender",
    "open_existing",
    "parse_field_value",
    "parse_uid",
    "send_message",
    "show_interface",
    "snapshot",
]

#: Owner name of the readers the control endpoint opens.
READER_OWNER = "fawkes-control"

_TRUE = {"true", "yes", "on", "1"}
_FALSE = {"false", "no", "off", "0"}


def parse_uid(uid: object) -> tuple[str, str]:
    """Split ``"Type::id"`` into type and id.

    Raises:
        ValueError: If it is not of that form.
    """
    if not isinstance(uid, str) or "::" not in uid:
        raise ValueError(f"expected an interface as TYPE::ID (e.g. TestInterface::A), got {uid!r}")
    type_name, ident = uid.split("::", 1)
    if not type_name or not ident:
        raise ValueError(f"expected an interface as TYPE::ID (e.g. TestInterface::A), got {uid!r}")
    return type_name, ident


def info_dict(info: InterfaceInfo) -> dict[str, object]:
    """An ``InterfaceInfo`` as JSON-ready data (the control endpoint's own readers hidden)."""
    readers = [r for r in info.readers if r != READER_OWNER]
    return {
        "uid": info.uid,
        "type": info.type,
        "id": info.id,
        "hash": info.hash_printable,
        "has_writer": info.has_writer,
        "writer": info.writer,
        "num_readers": info.num_readers - (len(info.readers) - len(readers)),
        "readers": readers,
        "timestamp": info.timestamp.to_float(),
    }


def list_interfaces(
    bb: BlackBoard, type_pattern: str = "*", id_pattern: str = "*"
) -> list[dict[str, object]]:
    """Every interface whose type and id match the glob patterns, sorted by uid.

    Readers the control endpoint keeps for messages to interfaces that lost their writer are
    closed first, so an interface nobody else uses is not kept alive by them.
    """
    message_sender(bb).prune()
    return [info_dict(i) for i in bb.list(type_pattern, id_pattern)]


def _find(bb: BlackBoard, uid: str) -> InterfaceInfo:
    type_name, _ident = parse_uid(uid)
    for info in bb.list_all():
        if info.uid == uid:
            return info
    raise InterfaceNotFoundError(
        f"no interface {uid} on the blackboard (see 'fawkes bb list')",
        uid=uid,
        type_name=type_name,
    )


def open_existing(bb: BlackBoard, uid: str) -> Interface:
    """Open a reader for an interface that exists on ``bb`` (close it when done).

    Raises:
        ValueError: If ``uid`` is not ``TYPE::ID``.
        InterfaceNotFoundError: If no such interface exists (nothing is created).
    """
    info = _find(bb, uid)
    return bb.open_for_reading(info.type, info.id, owner=READER_OWNER)


def snapshot(iface: Interface) -> dict[str, object]:
    """What a reader sees: the interface's data and who uses it, as JSON-ready data."""
    cls = type(iface)
    values = iface.to_dict()
    fields = [
        {"name": f.name, "type": f.type, "length": f.length, "value": values.get(f.name)}
        for f in cls.fields()
    ]
    return {
        "uid": iface.uid(),
        "type": cls.type_name(),
        "id": iface.id(),
        "hash": cls.hash_printable(),
        "timestamp": iface.timestamp().to_float(),
        "has_writer": iface.has_writer(),
        "writer": iface.writer(),
        "readers": [r for r in iface.readers() if r != READER_OWNER],
        "fields": fields,
        "messages": [m.__name__ for m in cls.message_types()],
    }


def show_interface(bb: BlackBoard, uid: str) -> dict[str, object]:
    """The current data of the interface ``uid`` (see :func:`snapshot`).

    Raises:
        ValueError: If ``uid`` is not ``TYPE::ID``.
        InterfaceNotFoundError: If no such interface exists.
    """
    iface = open_existing(bb, uid)
    try:
        iface.read()
        return snapshot(iface)
    finally:
        bb.close(iface)


# ---------------------------------------------------------------------------- messages


def _message_class(iface: Interface, name: str) -> type[Message]:
    known = {m.__name__: m for m in type(iface).message_types()}
    for candidate in (name, f"{name}Message"):
        if candidate in known:
            return known[candidate]
    raise UnknownTypeError(
        f"interface type {type(iface).type_name()} has no message type {name!r} "
        f"(known: {', '.join(known) or 'none'})",
        uid=iface.uid(),
    )


def _field_defs(iface: Interface, mcls: type[Message]) -> dict[str, FieldDef]:
    for md in type(iface).definition().messages:
        if md.name == mcls.__name__:
            return {f.name: f for f in md.fields}
    return {}


def _enum_items(iface: Interface, enum_name: str) -> dict[str, int] | None:
    for e in type(iface).definition().enums:
        if e.name == enum_name:
            return {i.name: i.value for i in e.items}
    return None


def _parse_scalar(fd: FieldDef, text: str, enum: dict[str, int] | None) -> object:
    where = f"field '{fd.name}' ({fd.type})"
    s = text.strip()
    if enum is not None:
        if s in enum:
            return enum[s]
        try:
            return int(s, 0)
        except ValueError:
            raise ValueError(
                f"{where}: {text!r} is not one of {', '.join(enum)} (or an integer)"
            ) from None
    ft = basic_type(fd.type)
    kind = ft.kind if ft is not None else "int"
    if kind == "bool":
        if s.lower() in _TRUE:
            return True
        if s.lower() in _FALSE:
            return False
        raise ValueError(f"{where}: {text!r} is not a bool (true/false)")
    if kind == "float":
        try:
            return float(s)
        except ValueError:
            raise ValueError(f"{where}: {text!r} is not a number") from None
    try:
        return int(s)
    except ValueError:
        try:
            return int(s, 0)
        except ValueError:
            raise ValueError(f"{where}: {text!r} is not an integer") from None


def parse_field_value(fd: FieldDef, text: str, enum: dict[str, int] | None = None) -> object:
    """Parse the text of a value for the field ``fd`` (a message field).

    ``bool``: ``true/false/yes/no/on/off/1/0``; integers in decimal or with ``0x``/``0o``/``0b``;
    floats as Python reads them; strings as they are; enums by item name or number (``enum``
    maps item names to values); arrays as ``1,2,3`` or ``[1, 2, 3]``. Range checks are left to
    the field's setter.

    Raises:
        ValueError: If the text does not parse; the message names the field and the text.
    """
    ft = basic_type(fd.type)
    if ft is not None and ft.kind == "string":
        return text
    if fd.is_array or fd.length > 1:
        inner = text.strip()
        if inner.startswith("[") and inner.endswith("]"):
            inner = inner[1:-1]
        parts = [p for p in (q.strip() for q in inner.split(",")) if p]
        return [_parse_scalar(fd, p, enum) for p in parts]
    return _parse_scalar(fd, text, enum)


def _set_fields(iface: Interface, msg: Message, values: Mapping[str, object]) -> None:
    mcls = type(msg)
    defs = _field_defs(iface, mcls)
    names = [f.name for f in mcls.fields()]
    for name, raw in values.items():
        if name not in names:
            raise ValueError(
                f"message {mcls.__name__} has no field {name!r} "
                f"(fields: {', '.join(names) or 'none'})"
            )
        fd = defs.get(name)
        value = raw
        if isinstance(raw, str) and fd is not None:
            enum = _enum_items(iface, fd.type)
            value = parse_field_value(fd, raw, enum)
        elif isinstance(raw, str) and fd is None:  # pragma: no cover - defs always complete
            value = raw
        msg.set(name, value)


class MessageSender:
    """The long-lived readers through which one tool sends messages: one per interface.

    Message ids count per reader instance, so keeping the reader makes the ids of successive
    requests count up (1, 2, 3, ...) and ``(sender_id, id)`` name each message uniquely. A
    reader is dropped (closed) when its interface has lost its writer (checked on each send
    and by :meth:`prune`), so it never keeps an unused interface alive; a new writer gets a
    new reader, with a new ``sender_id``.

    Args:
        bb: The blackboard.
        owner: The owner name of the readers (hidden from reader counts by the tools).
    """

    def __init__(self, bb: BlackBoard, owner: str = READER_OWNER) -> None:
        self.bb = bb
        self.owner = owner
        self._lock = threading.Lock()
        self._readers: dict[str, Interface] = {}

    def _reader(self, uid: str) -> Interface:
        iface = self._readers.get(uid)
        if iface is not None and iface.is_valid() and iface.has_writer():
            return iface
        if iface is not None:
            self._drop(uid)
        info = _find(self.bb, uid)
        iface = self.bb.open_for_reading(info.type, info.id, owner=self.owner)
        self._readers[uid] = iface
        return iface

    def _drop(self, uid: str) -> None:
        iface = self._readers.pop(uid, None)
        if iface is not None and iface.is_valid():
            self.bb.close(iface)

    def send(
        self, uid: str, build: Callable[[Interface], Message]
    ) -> tuple[Interface, Message, int]:
        """Enqueue ``build(reader)`` through the kept reader of ``uid``.

        Returns:
            The reader (its ``serial()`` is the message's ``sender_id``), the enqueued message
            and its id.

        Raises:
            ValueError: If ``uid`` is not ``TYPE::ID``.
            InterfaceNotFoundError: If no such interface exists.
            NoWritingInstanceError: If the interface has no writer (the reader is closed).
        """
        with self._lock:
            iface = self._reader(uid)
            try:
                msg = build(iface)
                msgid = iface.msgq_enqueue(msg)
            except NoWritingInstanceError:
                self._drop(uid)
                raise
            return iface, msg, msgid

    def prune(self) -> int:
        """Close the kept readers whose interface has no writer; returns how many."""
        with self._lock:
            stale = [u for u, i in self._readers.items() if not i.is_valid() or not i.has_writer()]
            for uid in stale:
                self._drop(uid)
            return len(stale)

    def close(self) -> None:
        """Close every kept reader."""
        with self._lock:
            for uid in list(self._readers):
                self._drop(uid)

    def uids(self) -> list[str]:
        """The uids of the interfaces a reader is kept for."""
        with self._lock:
            return sorted(self._readers)


_senders: weakref.WeakKeyDictionary[BlackBoard, dict[str, MessageSender]] = (
    weakref.WeakKeyDictionary()
)
_senders_lock = threading.Lock()


def message_sender(bb: BlackBoard, owner: str = READER_OWNER) -> MessageSender:
    """The :class:`MessageSender` of ``owner`` on ``bb`` (made on first use, then kept).

    Every control connection of an instance (CLI over the Unix socket or the network) shares
    the one of :data:`READER_OWNER`; the web view has its own.
    """
    with _senders_lock:
        per_bb = _senders.get(bb)
        if per_bb is None:
            per_bb = _senders[bb] = {}
        sender = per_bb.get(owner)
        if sender is None:
            sender = per_bb[owner] = MessageSender(bb, owner)
        return sender


def close_message_sender(bb: BlackBoard, owner: str = READER_OWNER) -> None:
    """Close and forget the :class:`MessageSender` of ``owner`` on ``bb`` (if any)."""
    with _senders_lock:
        per_bb = _senders.get(bb)
        sender = per_bb.pop(owner, None) if per_bb is not None else None
    if sender is not None:
        sender.close()


def send_message(
    bb: BlackBoard, uid: str, message: str, fields: Mapping[str, object] | None = None
) -> dict[str, object]:
    """Send a message to the writer of ``uid`` through the control endpoint's kept reader.

    Args:
        bb: The blackboard.
        uid: ``TYPE::ID`` of an existing interface.
        message: The message type (``SetTestIntMessage``; the ``Message`` suffix may be left
            out).
        fields: Field values by name: text (parsed by the field's type) or JSON values.

    Returns:
        ``{"uid": ..., "message": <type>, "msgid": <id>, "sender": <owner>,
        "sender_id": <the reader's serial>}``; ``msgid`` counts up over requests.

    Raises:
        ValueError: For a malformed uid, an unknown field or a value that does not parse.
        TypeError: For a value of the wrong type (from the field's setter).
        InterfaceNotFoundError: If the interface does not exist.
        UnknownTypeError: For an unknown message type.
        NoWritingInstanceError: If the interface has no writer.
    """

    def build(iface: Interface) -> Message:
        mcls = _message_class(iface, message)
        msg = mcls()
        _set_fields(iface, msg, fields or {})
        return msg

    sender = message_sender(bb)
    iface, msg, msgid = sender.send(uid, build)
    return {
        "uid": iface.uid(),
        "message": type(msg).__name__,
        "msgid": msgid,
        "sender": sender.owner,
        "sender_id": str(iface.serial()),
    }
