"""The control protocol: JSON objects, one per line (UTF-8, ``\\n``-terminated).

Request::

    {"op": "plugin.load", "args": {"names": "examples"}, "id": 7}

``op`` names the operation (see :data:`fawkes.control.handlers.OPERATIONS`), ``args`` (an
object, optional) its arguments, ``id`` (optional, any JSON value) is echoed in the response.

Response::

    {"ok": true, "result": ..., "id": 7}
    {"ok": false, "error": {"kind": "PluginNotFoundError", "message": "...", "detail": ""}}

A streaming operation (``bb.watch``, ``config.watch``, ``log.follow``) answers first with
``{"ok": true, "stream": true, "result": ...}`` and then sends ``{"event": ...}`` lines until
the client closes the connection; if the instance ends the stream (it stops, the interface
went away) it sends ``{"end": true, "reason": "..."}`` last. A request line may be at most
:data:`MAX_REQUEST_BYTES` long; a longer one, invalid JSON or a request that is not an object
with a string ``op`` is answered with an error of kind ``BadRequest``.

Values are plain JSON: times are float seconds, hashes hex strings, non-finite floats the
strings ``"inf"``, ``"-inf"``, ``"nan"``.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import socket
from collections.abc import Mapping
from typing import Any

from fawkes.clock.time import Time
from fawkes.errors import ControlError, NetworkError

__all__ = [
    "BAD_REQUEST",
    "MAX_REQUEST_BYTES",
    "MAX_RESPONSE_BYTES",
    "PROTOCOL_VERSION",
    "LineReader",
    "Request",
    "encode",
    "error_response",
    "jsonable",
    "ok_response",
    "parse_request",
    "result_of",
]

#: Version of this protocol (reported by the ``ping`` operation).
PROTOCOL_VERSION = 1
#: Longest request line the server reads (bytes, without the newline).
MAX_REQUEST_BYTES = 64 * 1024
#: Longest response line a client reads (bytes, without the newline).
MAX_RESPONSE_BYTES = 32 * 1024 * 1024
#: Error kind of a request the server could not understand.
BAD_REQUEST = "BadRequest"


def jsonable(obj: Any) -> Any:
    """``obj`` as plain JSON data (dicts, lists, str, int, finite float, bool, None).

    Dataclasses become objects, tuples and sets lists, ``Time`` float seconds, bytes hex,
    enums their names, non-finite floats strings; anything else its ``str()``.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, enum.Enum):
        return obj.name
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        if math.isfinite(obj):
            return obj
        return "nan" if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if isinstance(obj, Time):
        return obj.to_float()
    if isinstance(obj, (bytes, bytearray, memoryview)):
        return bytes(obj).hex()
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, tuple) and hasattr(obj, "_asdict"):  # a NamedTuple (InterfaceInfo)
        return {str(k): jsonable(v) for k, v in obj._asdict().items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [jsonable(v) for v in obj]
    return str(obj)


def encode(obj: Mapping[str, object]) -> bytes:
    """One protocol line: ``obj`` as compact JSON plus ``\\n``."""
    text = json.dumps(jsonable(obj), separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    return text.encode("utf-8") + b"\n"


@dataclasses.dataclass(frozen=True, slots=True)
class Request:
    """A parsed request: operation, arguments and the id to echo."""

    op: str
    args: dict[str, object]
    id: object = None


def parse_request(data: bytes | str | Mapping[str, object]) -> Request:
    """Check a request (a line or an already decoded object).

    Raises:
        ValueError: If it is not valid JSON, not an object, has no string ``op`` or ``args``
            is not an object; the message says which.
    """
    obj: object
    if isinstance(data, (bytes, str)):
        try:
            obj = json.loads(data)
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise ValueError(f"request is not valid JSON: {e}") from None
        except RecursionError:
            raise ValueError("request is nested too deeply") from None
    else:
        obj = data
    if not isinstance(obj, Mapping):
        raise ValueError(f"request must be a JSON object, got {type(obj).__name__}")
    op = obj.get("op")
    if not isinstance(op, str) or not op:
        raise ValueError("request has no 'op' string")
    args = obj.get("args", {})
    if args is None:
        args = {}
    if not isinstance(args, Mapping):
        raise ValueError(f"request 'args' must be an object, got {type(args).__name__}")
    return Request(op, dict(args), obj.get("id"))


def ok_response(
    result: object, request_id: object = None, *, stream: bool = False
) -> dict[str, object]:
    """A success response."""
    resp: dict[str, object] = {"ok": True, "result": result}
    if stream:
        resp["stream"] = True
    if request_id is not None:
        resp["id"] = request_id
    return resp


def error_response(kind: str, message: str, request_id: object = None) -> dict[str, object]:
    """An error response: ``kind`` (an error class name) and a message.

    ``message`` in the response is its first line; the whole text is ``detail`` when it has
    more lines (a traceback of a failed plugin import).
    """
    lines = str(message).strip().splitlines() or [kind]
    err = {"kind": kind, "message": lines[0], "detail": str(message) if len(lines) > 1 else ""}
    resp: dict[str, object] = {"ok": False, "error": err}
    if request_id is not None:
        resp["id"] = request_id
    return resp


class LineReader:
    """Reads ``\\n``-terminated lines from a socket, at most ``limit`` bytes each.

    Args:
        sock: A connected stream socket (its timeout decides how long ``readline`` blocks).
        limit: Longest line accepted (bytes, without the newline).
    """

    def __init__(self, sock: socket.socket, limit: int) -> None:
        self._sock = sock
        self._limit = limit
        self._buf = bytearray()
        self.eof = False

    def readline(self) -> bytes | None:
        """The next line without its newline; None at end of stream.

        Raises:
            TimeoutError: If the socket's timeout passed before a whole line arrived (what
                arrived so far is kept for the next call).
            ValueError: If the line exceeds the limit.
            OSError: If the connection failed.
        """
        while True:
            nl = self._buf.find(b"\n")
            if nl >= 0:
                if nl > self._limit:
                    raise ValueError(f"line longer than {self._limit} bytes")
                line = bytes(self._buf[:nl])
                del self._buf[: nl + 1]
                return line
            if len(self._buf) > self._limit:
                raise ValueError(f"line longer than {self._limit} bytes")
            if self.eof:
                return None
            chunk = self._sock.recv(65536)
            if not chunk:
                self.eof = True
                if self._buf:
                    line = bytes(self._buf)
                    self._buf.clear()
                    return line
                return None
            self._buf += chunk


def result_of(resp: Mapping[str, Any]) -> Any:
    """The result of a response (the ``ok_response`` / ``error_response`` pair's other end).

    Every control client (the local socket's and the Zenoh one) reads responses this way.

    Raises:
        ControlError: If the operation failed in the instance (its message, kind, detail).
        NetworkError: If the response carries neither ``ok`` nor ``error``.
    """
    if resp.get("ok") is True:
        return resp.get("result")
    err = resp.get("error")
    if not isinstance(err, dict):
        raise NetworkError("the instance sent a response without 'ok' or 'error'")
    raise ControlError(
        str(err.get("message", "request failed")),
        kind=str(err.get("kind", "ControlError")),
        detail=str(err.get("detail", "") or ""),
    )
