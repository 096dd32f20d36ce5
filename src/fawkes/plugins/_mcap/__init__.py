"""MCAP helpers shared by ``bblogger`` and ``bblogreplay`` (SPEC §18).

What a recording holds (see ``docs/record_replay.md``):

- one channel per interface, topic ``"Type::id"``, metadata ``type``, ``id`` and ``hash``
  (32 hex digits of the definition hash);
- one schema per interface type and encoding: for ``json`` a JSON Schema (schema encoding
  ``jsonschema``) derived from the interface's fields, for ``raw`` the schema encoding
  ``fawkes-c-struct`` whose data is a small JSON document naming the type, its hash and data
  size (message encoding ``fawkes-raw``: the C-layout block, time header included);
- one message per published change, ``log_time`` = the interface timestamp in ns;
- with ``schemas: foxglove`` also views for Foxglove (metadata ``fawkes_view``): a typed
  channel with the uid as topic (the interface's own channel then has topic
  ``"Type::id/fields"``), ``/tf`` and ``/map``. :func:`read_flushed` skips the views.

:func:`read_flushed` reads what a recorder flushed, also from a file whose recorder crashed
(no summary, no footer, possibly a torn last record).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from fawkes.clock import Time
from fawkes.interface.interface import Interface

__all__ = [
    "ENCODINGS",
    "FIELDS_SUFFIX",
    "JSON_MESSAGE_ENCODING",
    "JSON_SCHEMA_ENCODING",
    "RAW_MESSAGE_ENCODING",
    "RAW_SCHEMA_ENCODING",
    "VIEW_METADATA",
    "RecordedMessage",
    "json_schema",
    "ns_to_time",
    "raw_schema",
    "read_flushed",
    "time_to_ns",
]

JSON_SCHEMA_ENCODING = "jsonschema"
JSON_MESSAGE_ENCODING = "json"
RAW_SCHEMA_ENCODING = "fawkes-c-struct"
RAW_MESSAGE_ENCODING = "fawkes-raw"
ENCODINGS = ("json", "raw")
"""The values of ``/fawkes/bblogger/encoding``."""
VIEW_METADATA = "fawkes_view"
"""Channel metadata key of channels that are a view for viewers (``schemas: foxglove``),
not interface data: replay skips them."""
FIELDS_SUFFIX = "/fields"
"""Topic suffix of an interface's own channel when its Foxglove-typed view has the uid."""

_INT_RANGES: dict[str, tuple[int, int]] = {
    "int8": (-(2**7), 2**7 - 1),
    "uint8": (0, 2**8 - 1),
    "byte": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}


def time_to_ns(t: Time) -> int:
    """A :class:`~fawkes.clock.Time` as integer nanoseconds."""
    return t.sec * 1_000_000_000 + t.usec * 1000


def ns_to_time(ns: int) -> Time:
    """Integer nanoseconds as a :class:`~fawkes.clock.Time` (microsecond resolution)."""
    return Time(ns // 1_000_000_000, (ns // 1000) % 1_000_000)


def _scalar_schema(ftype: str, enums: dict[str, list[str]], comment: str) -> dict[str, object]:
    if ftype in enums:
        return {"type": "string", "enum": enums[ftype], "description": comment}
    if ftype == "bool":
        return {"type": "boolean", "description": comment}
    if ftype in ("float", "double"):
        return {"type": "number", "description": comment}
    if ftype == "string":
        return {"type": "string", "description": comment}
    lo, hi = _INT_RANGES.get(ftype, (None, None))
    out: dict[str, object] = {"type": "integer", "description": comment}
    if lo is not None:
        out["minimum"] = lo
        out["maximum"] = hi
    return out


def json_schema(cls: type[Interface]) -> dict[str, object]:
    """The JSON Schema of ``cls``'s data as :meth:`~Interface.to_dict` gives it.

    Numbers are ``integer`` (with the C range) or ``number``, strings ``string`` (with
    ``maxLength`` = buffer size - 1), booleans ``boolean``, arrays ``array`` with a fixed
    length, enums ``string`` restricted to their item names.
    """
    enums = {e.name: [i.name for i in e.items] for e in cls.definition().enums}
    props: dict[str, object] = {}
    for f in cls.fields():
        if f.type == "string":
            s = _scalar_schema(f.type, enums, f.comment)
            s["maxLength"] = max(f.length - 1, 0)
        elif f.length > 1:
            item = _scalar_schema(f.type, enums, "")
            del item["description"]
            s = {
                "type": "array",
                "items": item,
                "minItems": f.length,
                "maxItems": f.length,
                "description": f.comment,
            }
        else:
            s = _scalar_schema(f.type, enums, f.comment)
        props[f.name] = s
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": cls.type_name(),
        "description": cls.definition().comment,
        "type": "object",
        "properties": props,
        "required": list(props),
        "additionalProperties": False,
    }


def raw_schema(cls: type[Interface]) -> dict[str, object]:
    """The schema document of the ``fawkes-raw`` encoding: type name, hash, data size."""
    return {
        "type": cls.type_name(),
        "hash": cls.hash_printable(),
        "data_size": cls.data_size(),
        "layout": "Fawkes C struct: 8-byte sec + 8-byte usec (int64, native), then fields",
    }


@dataclass(frozen=True)
class RecordedMessage:
    """One message of a recording.

    Attributes:
        topic: The channel topic, ``"Type::id"``.
        type_name: The interface type (channel metadata ``type``).
        ident: The interface id (channel metadata ``id``).
        hash: The recorded definition hash, 32 hex digits (channel metadata ``hash``).
        encoding: The message encoding (``json`` or ``fawkes-raw``).
        log_time: The interface timestamp, ns.
        publish_time: The recorder's clock when it recorded the message, ns.
        data: The message payload.
    """

    topic: str
    type_name: str
    ident: str
    hash: str
    encoding: str
    log_time: int
    publish_time: int
    data: bytes

    def values(self) -> dict[str, object]:
        """The field values of a ``json`` message (decoded payload)."""
        out = json.loads(self.data)
        if not isinstance(out, dict):
            raise ValueError(f"{self.topic}: JSON message is not an object")
        return out


def read_flushed(path: str | Path, views: bool = False) -> Iterator[RecordedMessage]:
    """The messages of an MCAP recording in file order, tolerating an unfinished file.

    Only interface data unless ``views``: channels marked ``fawkes_view`` (Foxglove-typed
    views of ``schemas: foxglove``) are skipped.

    Reads records sequentially (``mcap.stream_reader.StreamReader``) and stops silently at
    the end of what was written: a file whose recorder crashed has no summary or footer and
    may end in a torn record; everything before it is returned.

    Raises:
        mcap.exceptions.McapError: If the file is not MCAP at all (bad magic) or corrupt
            before its end.
    """
    from mcap.exceptions import EndOfFile
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    channels: dict[int, Channel] = {}
    with open(path, "rb") as fh:
        reader = StreamReader(fh)
        records = reader.records
        while True:
            try:
                rec = next(records)
            except (StopIteration, EndOfFile):
                return
            if isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Message):
                ch = channels.get(rec.channel_id)
                if ch is None:
                    continue
                md = ch.metadata
                if VIEW_METADATA in md and not views:
                    continue
                type_name, _, ident = ch.topic.partition("::")
                yield RecordedMessage(
                    topic=ch.topic,
                    type_name=md.get("type", type_name),
                    ident=md.get("id", ident),
                    hash=md.get("hash", ""),
                    encoding=ch.message_encoding,
                    log_time=rec.log_time,
                    publish_time=rec.publish_time,
                    data=bytes(rec.data),
                )
