"""REST routes of the blackboard: list interfaces, read their data, send them messages.

Every request that looks into an interface opens a reader of the existing interface (never
creating one) and closes it before the response is sent.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from enum import IntEnum
from typing import TYPE_CHECKING

from starlette.requests import Request
from starlette.responses import Response
from starlette.routing import Route

from fawkes.control.blackboard_ops import message_sender
from fawkes.errors import FawkesError, InterfaceNotFoundError, NoWritingInstanceError
from fawkes.interface.field_types import basic_type
from fawkes.webview.rest import BadRequest, check_token, json_object, ok, services_of

if TYPE_CHECKING:
    from fawkes.blackboard.interface_info import InterfaceInfo
    from fawkes.interface.field_info import FieldInfo
    from fawkes.interface.interface import Interface
    from fawkes.interface.message import Message
    from fawkes.webview.services import WebviewServices

__all__ = [
    "field_schema",
    "info_dict",
    "interface_schema",
    "open_existing",
    "routes",
    "to_field_value",
]

_TYPE_RE = re.compile(r"[A-Za-z0-9]{1,48}")
_ID_RE = re.compile(r"[A-Za-z0-9 _/.\-]{1,64}")


def info_dict(info: InterfaceInfo, hide_owner: str | None = None) -> dict[str, object]:
    """An ``InterfaceInfo`` as the JSON object the API returns.

    Readers owned by ``hide_owner`` (the web view's own: its WebSocket hub and the reader of
    the request itself) are left out of ``readers`` and ``num_readers``, so the interface
    list and an interface's detail agree, and looking does not change what is shown.
    """
    readers = [r for r in info.readers if hide_owner is None or r != hide_owner]
    hidden = len(info.readers) - len(readers)
    return {
        "uid": info.uid,
        "type": info.type,
        "id": info.id,
        "hash": info.hash_printable,
        "writer": info.writer,
        "has_writer": info.has_writer,
        "readers": readers,
        "num_readers": max(0, info.num_readers - hidden),
        "timestamp": info.timestamp.to_float(),
        "mem_serial": info.mem_serial,
    }


def _enum_of(iface_cls: type[Interface], type_name: str) -> type[IntEnum] | None:
    candidate = getattr(iface_cls, type_name, None)
    if isinstance(candidate, type) and issubclass(candidate, IntEnum):
        return candidate
    return None


def field_schema(iface_cls: type[Interface], f: FieldInfo) -> dict[str, object]:
    """One field as JSON: name, type, length, kind, array flag, enum items, comment."""
    enum = _enum_of(iface_cls, f.type)
    basic = basic_type(f.type)
    kind = "enum" if enum is not None else (basic.kind if basic is not None else "unknown")
    return {
        "name": f.name,
        "type": f.type,
        "length": f.length,
        "kind": kind,
        "array": kind != "string" and f.length > 1,
        "enum": [m.name for m in enum] if enum is not None else None,
        "comment": f.comment,
    }


def interface_schema(iface_cls: type[Interface]) -> dict[str, object]:
    """The fields and message types of an interface type as JSON."""
    return {
        "fields": [field_schema(iface_cls, f) for f in iface_cls.fields()],
        "messages": [
            {
                "name": m.type_name(),
                "fields": [field_schema(iface_cls, f) for f in m.fields()],
            }
            for m in iface_cls.message_types()
        ],
    }


def _check_names(type_name: str, ident: str) -> None:
    if not _TYPE_RE.fullmatch(type_name):
        raise BadRequest(
            400, f"invalid interface type name {type_name!r}: 1 to 48 characters of [A-Za-z0-9]"
        )
    if not _ID_RE.fullmatch(ident):
        raise BadRequest(
            400, f"invalid interface id {ident!r}: 1 to 64 characters of [A-Za-z0-9 _/.-]"
        )


@contextmanager
def open_existing(services: WebviewServices, type_name: str, ident: str) -> Iterator[Interface]:
    """A reader of the existing interface ``type_name::ident``, closed afterwards.

    Raises:
        BadRequest: 400 for malformed names, 404 if there is no such interface.
    """
    _check_names(type_name, ident)
    bb = services.blackboard
    try:
        opened = bb.open_multiple_for_reading(type_name, ident, services.owner)
    except FawkesError as e:
        raise BadRequest(409, f"cannot open {type_name}::{ident}: {e}") from None
    if not opened:
        raise BadRequest(404, f"no interface {type_name}::{ident} on the blackboard")
    reader, extra = opened[0], opened[1:]
    for other in extra:  # patterns are exact names; more than one cannot match, but be safe
        bb.close(other)
    try:
        yield reader
    finally:
        bb.close(reader)


def to_field_value(iface_cls: type[Interface], f: FieldInfo, value: object) -> object:
    """A JSON value prepared for a field's setter: enum item names become members.

    Other values are passed on unchanged; the setter checks them.

    Raises:
        BadRequest: 400 for an unknown enum item name.
    """
    enum = _enum_of(iface_cls, f.type)
    if enum is None:
        return value

    def one(v: object) -> object:
        if isinstance(v, str):
            try:
                return enum[v]
            except KeyError:
                raise BadRequest(
                    400,
                    f"field {f.name!r}: {v!r} is not an item of {f.type} "
                    f"({', '.join(m.name for m in enum)})",
                    field=f.name,
                ) from None
        return v

    if isinstance(value, list):
        return [one(v) for v in value]
    return one(value)


def _message_class(iface: Interface, name: str) -> type[Message]:
    types = {m.type_name(): m for m in type(iface).message_types()}
    for candidate in (name, f"{name}Message"):
        if candidate in types:
            return types[candidate]
    raise BadRequest(
        404,
        f"interface type {type(iface).type_name()} has no message type {name!r} "
        f"(known: {', '.join(types) or 'none'})",
        message_types=list(types),
    )


def build_message(iface: Interface, message_type: str, values: dict[str, object]) -> Message:
    """A message of ``message_type`` for ``iface`` with the given field values.

    Raises:
        BadRequest: 404 for an unknown message type, 400 naming a bad or unknown field.
    """
    iface_cls = type(iface)
    mcls = _message_class(iface, message_type)
    msg = iface_cls.create_message(mcls.type_name())
    fields = {f.name: f for f in mcls.fields()}
    for name, value in values.items():
        f = fields.get(name)
        if f is None:
            raise BadRequest(
                400,
                f"message type {mcls.type_name()} has no field {name!r} "
                f"(fields: {', '.join(fields) or 'none'})",
                field=name,
            )
        try:
            msg.set(name, to_field_value(iface_cls, f, value))
        except (TypeError, ValueError, OverflowError) as e:
            text = str(e) if name in str(e) else f"field {name!r}: {e}"
            raise BadRequest(400, text, field=name) from None
    return msg


# ---------------------------------------------------------------------- endpoints


async def list_interfaces(request: Request) -> Response:
    """``GET /api/blackboard/interfaces``: every interface (``?type=&id=`` glob filters)."""
    services = services_of(request)
    type_pattern = request.query_params.get("type", "*") or "*"
    id_pattern = request.query_params.get("id", "*") or "*"
    infos = services.blackboard.list(type_pattern, id_pattern)
    return ok([info_dict(i, services.owner) for i in infos])


def _path_names(request: Request) -> tuple[str, str]:
    return str(request.path_params["type"]), str(request.path_params["id"])


async def interface_data(request: Request) -> Response:
    """``GET …/{type}/{id}/data``: field name → value (timestamp in ``X-Fawkes-Timestamp``)."""
    type_name, ident = _path_names(request)
    with open_existing(services_of(request), type_name, ident) as reader:
        data = reader.to_dict()
        ts = reader.timestamp().to_float()
    return ok(data, headers={"X-Fawkes-Timestamp": repr(ts)})


async def interface_detail(request: Request) -> Response:
    """``GET …/{type}/{id}``: the info, the schema, the data and its timestamp."""
    services = services_of(request)
    type_name, ident = _path_names(request)
    with open_existing(services, type_name, ident) as reader:
        data = reader.to_dict()
        ts = reader.timestamp().to_float()
        schema = interface_schema(type(reader))
    infos = services.blackboard.list(type_name, ident)
    info = info_dict(infos[0], services.owner) if infos else {"uid": f"{type_name}::{ident}"}
    return ok({**info, **schema, "timestamp": ts, "data": data})


async def send_message(request: Request) -> Response:
    """``POST …/{type}/{id}/messages/{message_type}``: enqueue a message, return its id."""
    check_token(request)
    services = services_of(request)
    type_name, ident = _path_names(request)
    message_type = str(request.path_params["message_type"])
    values = await json_object(request)
    _check_names(type_name, ident)
    uid = f"{type_name}::{ident}"
    sender = message_sender(services.blackboard, services.owner)
    try:
        _reader, msg, msgid = sender.send(
            uid, lambda reader: build_message(reader, message_type, values)
        )
    except InterfaceNotFoundError:
        raise BadRequest(404, f"no interface {uid} on the blackboard") from None
    except NoWritingInstanceError:
        raise BadRequest(409, f"interface {uid} has no writer to receive the message") from None
    except BadRequest:
        raise
    except FawkesError as e:
        raise BadRequest(409, f"cannot send {message_type} to {uid}: {e}") from None
    return ok(
        {
            "msgid": msgid,
            "uid": uid,
            "message_type": msg.type_name(),
            "sender": services.owner,
            "sender_id": str(_reader.serial()),
        }
    )


def routes() -> list[Route]:
    """The blackboard routes (more specific paths first: ids may contain ``/``)."""
    base = "/api/blackboard/interfaces"
    return [
        Route(base, list_interfaces, methods=["GET"]),
        Route(base + "/{type}/{id:path}/data", interface_data, methods=["GET"]),
        Route(base + "/{type}/{id:path}/messages/{message_type}", send_message, methods=["POST"]),
        Route(base + "/{type}/{id:path}", interface_detail, methods=["GET"]),
    ]
