"""Errors across the wire: a failed request's reply names the error class; raise it here."""

from __future__ import annotations

from typing import Any

from fawkes import errors
from fawkes.errors import NetworkError

__all__ = ["remote_error"]


def remote_error(reply: dict[str, Any], what: str) -> Exception:
    """The exception a failed reply (``{"ok": false, "error": ..., "message": ...}``) stands for.

    Known fawkes error classes are rebuilt with their details (``uid``, ``writer``, ...), plain
    ``ValueError``/``TypeError``/``KeyError`` stay what they were, anything else becomes a
    :class:`~fawkes.errors.NetworkError` carrying the remote message.
    """
    name = reply.get("error")
    message = str(reply.get("message", "")) or f"{what} failed remotely"
    uid = reply.get("uid") if isinstance(reply.get("uid"), str) else None
    if name == "WriterActiveError":
        return errors.WriterActiveError(message, uid=uid, writer=str(reply.get("writer", "")))
    if name == "InterfaceNotFoundError":
        tn = reply.get("type_name")
        return errors.InterfaceNotFoundError(
            message, type_name=tn if isinstance(tn, str) else None, uid=uid
        )
    if name in ("ValueError", "TypeError", "KeyError"):
        return {"ValueError": ValueError, "TypeError": TypeError, "KeyError": KeyError}[name](
            message
        )
    cls = getattr(errors, name, None) if isinstance(name, str) else None
    if isinstance(cls, type) and issubclass(cls, errors.FawkesError):
        for kwargs in ({"uid": uid}, {"plugin": reply.get("plugin")}, {"path": reply.get("path")}):
            try:
                return cls(message, **kwargs)
            except TypeError:
                continue
        try:
            return cls(message)
        except TypeError:
            pass
    return NetworkError(f"{what}: {name}: {message}" if name else message)
