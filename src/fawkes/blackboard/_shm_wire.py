"""What the two ends of a shared-memory blackboard channel agree on besides the framing.

Errors travel as ``{"error": <class name>, "message": ..., "uid": ..., "writer": ...}`` and are
rebuilt from a fixed table (never by looking a peer-sent name up in a module); interface
listings travel as JSON objects with the fields of
:class:`~fawkes.blackboard.interface_info.InterfaceInfo`.
"""

from __future__ import annotations

from typing import Any

from fawkes.blackboard.interface_info import InterfaceInfo
from fawkes.clock.time import Time
from fawkes.errors import (
    BlackBoardOutOfMemoryError,
    FawkesError,
    InterfaceNotFoundError,
    InterfaceVersionMismatchError,
    NetworkError,
    NoWritingInstanceError,
    SharedMemoryError,
    WriterActiveError,
)
from fawkes.interface.definition import (
    ConstantDef,
    EnumDef,
    EnumItemDef,
    FieldDef,
    InterfaceDef,
    MessageDef,
    PseudoMapDef,
)

__all__ = [
    "definition_from_json",
    "definition_to_json",
    "error_from_reply",
    "error_reply",
    "info_from_json",
    "info_to_json",
]

_BY_NAME: dict[str, type[Exception]] = {
    c.__name__: c
    for c in (
        BlackBoardOutOfMemoryError,
        InterfaceNotFoundError,
        InterfaceVersionMismatchError,
        NoWritingInstanceError,
        SharedMemoryError,
        ValueError,
        TypeError,
    )
}


def error_reply(exc: BaseException) -> dict[str, Any]:
    """The reply describing ``exc`` (``ok`` False)."""
    out: dict[str, Any] = {"ok": False, "error": type(exc).__name__, "message": str(exc)}
    uid = getattr(exc, "uid", None)
    if isinstance(uid, str):
        out["uid"] = uid
    if isinstance(exc, WriterActiveError):
        out["writer"] = exc.writer
    return out


def error_from_reply(reply: dict[str, Any], what: str) -> Exception:
    """The exception a failed reply describes (``what`` names the request in fallbacks)."""
    name = reply.get("error")
    message = str(reply.get("message") or f"{what} failed in the main process")
    uid = reply.get("uid") if isinstance(reply.get("uid"), str) else None
    if name == "WriterActiveError":
        return WriterActiveError(message, uid=uid, writer=str(reply.get("writer") or ""))
    cls = _BY_NAME.get(name) if isinstance(name, str) else None
    if cls is None:
        return SharedMemoryError(f"{what} failed in the main process: {message}", uid=uid)
    if issubclass(cls, FawkesError):
        return cls(message, uid=uid)  # type: ignore[call-arg]
    return cls(message)


def info_to_json(info: InterfaceInfo) -> dict[str, Any]:
    """An :class:`InterfaceInfo` as a JSON object."""
    return {
        "type": info.type,
        "id": info.id,
        "hash": info.hash.hex(),
        "mem_serial": info.mem_serial,
        "has_writer": info.has_writer,
        "num_readers": info.num_readers,
        "writer": info.writer,
        "readers": list(info.readers),
        "ts": [info.timestamp.sec, info.timestamp.usec],
    }


def info_from_json(obj: Any) -> InterfaceInfo:
    """The :class:`InterfaceInfo` of a JSON object from :func:`info_to_json`.

    Raises:
        NetworkError: If a field is missing or has the wrong type.
    """
    try:
        t, i = obj["type"], obj["id"]
        h = bytes.fromhex(obj["hash"])
        readers = tuple(str(r) for r in obj["readers"])
        sec, usec = (int(v) for v in obj["ts"])
        if not isinstance(t, str) or not isinstance(i, str) or len(h) != 16:
            raise ValueError("bad names or hash")
        return InterfaceInfo(
            type=t,
            id=i,
            uid=f"{t}::{i}",
            hash=h,
            hash_printable=h.hex().upper(),
            mem_serial=int(obj["mem_serial"]),
            has_writer=bool(obj["has_writer"]),
            num_readers=int(obj["num_readers"]),
            writer=str(obj["writer"]),
            readers=readers,
            timestamp=Time(sec, usec),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise NetworkError(f"malformed interface listing entry: {exc}") from None


# ====================================================================== definitions


def _field_json(f: FieldDef) -> list[Any]:
    return [f.name, f.type, f.length, f.comment, f.is_array]


def _field_from(v: Any) -> FieldDef:
    name, type_, length, comment, is_array = v
    return FieldDef(str(name), str(type_), int(length), str(comment), bool(is_array))


def definition_to_json(d: InterfaceDef) -> dict[str, Any]:
    """An interface definition as plain JSON data (what the main process rebuilds it from)."""
    return {
        "type_name": d.type_name,
        "fields": [_field_json(f) for f in d.fields],
        "messages": [[m.name, [_field_json(f) for f in m.fields], m.comment] for m in d.messages],
        "constants": [[c.name, c.type, c.value, c.comment] for c in d.constants],
        "enums": [
            [e.name, [[i.name, i.value, i.comment] for i in e.items], e.comment] for e in d.enums
        ],
        "pseudomaps": [
            [p.name, p.type, p.keytype, [list(r) for r in p.refs], p.comment] for p in d.pseudomaps
        ],
        "hash": d.hash.hex(),
        "source": d.source,
        "comment": d.comment,
        "author": d.author,
        "year": d.year,
    }


def definition_from_json(obj: Any) -> InterfaceDef:
    """The :class:`InterfaceDef` of :func:`definition_to_json` data (not yet validated).

    Raises:
        NetworkError: If the data is malformed.
    """
    try:
        return InterfaceDef(
            type_name=str(obj["type_name"]),
            fields=tuple(_field_from(f) for f in obj["fields"]),
            messages=tuple(
                MessageDef(str(n), tuple(_field_from(f) for f in fs), str(c))
                for n, fs, c in obj["messages"]
            ),
            constants=tuple(
                ConstantDef(str(n), str(t), _constant(v), str(c)) for n, t, v, c in obj["constants"]
            ),
            enums=tuple(
                EnumDef(
                    str(n), tuple(EnumItemDef(str(a), int(b), str(k)) for a, b, k in items), str(c)
                )
                for n, items, c in obj["enums"]
            ),
            pseudomaps=tuple(
                PseudoMapDef(
                    str(n), str(t), str(k), tuple((str(a), str(b)) for a, b in refs), str(c)
                )
                for n, t, k, refs, c in obj["pseudomaps"]
            ),
            hash=bytes.fromhex(obj["hash"]),
            source=f"worker:{obj['source']}",
            comment=str(obj["comment"]),
            author=str(obj["author"]),
            year=str(obj["year"]),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise NetworkError(f"malformed interface definition from a worker: {exc}") from None


def _constant(v: Any) -> int | float | str:
    if isinstance(v, bool) or not isinstance(v, int | float | str):
        raise ValueError(f"bad constant value {v!r}")
    return v
