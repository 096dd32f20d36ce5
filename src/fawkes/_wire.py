"""Framing facts every local and network transport shares: frame caps and JSON documents.

The Zenoh frames (:mod:`fawkes.net.frames`) and the shared-memory blackboard's local channel
(:mod:`fawkes.blackboard`) both carry JSON control documents next to binary interface blocks;
the caps and the one strict JSON decoder live here, below both, so neither imports the other.
"""

from __future__ import annotations

import json
from typing import Any

from fawkes.errors import NetworkError
from fawkes.interface.definition import MAX_DATA_SIZE

__all__ = ["MAX_FRAME_SIZE", "MAX_JSON_SIZE", "decode_json", "encode_json"]

#: Largest binary frame accepted: the largest block plus room for the header and names.
MAX_FRAME_SIZE = MAX_DATA_SIZE + 1024
#: Largest JSON document accepted (requests, replies, events, log records).
MAX_JSON_SIZE = 4 << 20


def encode_json(obj: Any) -> bytes:
    """``obj`` as compact UTF-8 JSON."""
    return json.dumps(obj, separators=(",", ":"), ensure_ascii=False).encode("utf-8")


#: What a frame arrives as.
Buffer = bytes | bytearray | memoryview


def decode_json(buf: Buffer | None, what: str = "request") -> dict[str, Any]:
    """Decode a JSON object (requests, replies, events, log records).

    Raises:
        NetworkError: If ``buf`` is missing, oversized, not UTF-8 JSON, or not an object.
    """
    if buf is None:
        raise NetworkError(f"malformed {what}: no payload")
    if len(buf) > MAX_JSON_SIZE:
        raise NetworkError(f"oversized {what}: {len(buf)} bytes (at most {MAX_JSON_SIZE})")
    try:
        obj = json.loads(bytes(buf).decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as e:
        raise NetworkError(f"malformed {what}: {e}") from None
    if not isinstance(obj, dict):
        raise NetworkError(f"malformed {what}: expected a JSON object, got {type(obj).__name__}")
    return obj
