"""Helpers shared by the interface tests: the corpus, an independent XML reading, C layouts.

Everything here is derived from the XML text and the C rules directly (``xml.etree`` and
``ctypes``), never from the code under test, so the tests compare two independent readings.
"""

from __future__ import annotations

import ctypes
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from _shared import INTERFACES, corpus_params, require_interfaces

CORPUS = INTERFACES.resolve()
CORPUS_FILES = sorted(CORPUS.glob("*.xml"))
#: ``CORPUS_FILES`` as parameters (one clear skip when the corpus is absent).
CORPUS_PARAMS = corpus_params(CORPUS_FILES)

INT_TYPES = {
    "int8": ctypes.c_int8,
    "uint8": ctypes.c_uint8,
    "int16": ctypes.c_int16,
    "uint16": ctypes.c_uint16,
    "int32": ctypes.c_int32,
    "uint32": ctypes.c_uint32,
    "int64": ctypes.c_int64,
    "uint64": ctypes.c_uint64,
    "byte": ctypes.c_uint8,
}
C_TYPES: dict[str, Any] = {
    "bool": ctypes.c_bool,
    **INT_TYPES,
    "float": ctypes.c_float,
    "double": ctypes.c_double,
}
BASIC = {*C_TYPES, "string"}


def corpus_file(type_name: str) -> Path:
    """The corpus file of ``type_name``; skips the caller (test or module) without the corpus."""
    require_interfaces()
    return CORPUS / f"{type_name}.xml"


def clean(text: str | None) -> str:
    """Whitespace-normalised text, as comments are compared."""
    return " ".join((text or "").split())


@dataclass
class XField:
    """A field as the XML text states it."""

    name: str
    type: str
    length: int
    comment: str
    has_length: bool


@dataclass
class XMessage:
    """A message as the XML text states it (full name, own fields then refs)."""

    name: str
    fields: list[XField]


@dataclass
class XInterface:
    """An interface as the XML text states it."""

    name: str
    fields: list[XField]
    messages: list[XMessage]
    enums: dict[str, list[tuple[str, int]]]
    constants: dict[str, tuple[str, str]] = field(default_factory=dict)


def _xfield(e: ET.Element) -> XField:
    length = e.get("length")
    return XField(
        e.attrib["name"],
        e.attrib["type"],
        int(length) if length is not None else 1,
        clean(e.text),
        length is not None,
    )


def read_xml(path: Path) -> XInterface:
    """Parse an interface XML file with ElementTree, independently of fawkes."""
    root = ET.parse(path).getroot()
    data = root.find("data")
    assert data is not None
    fields = [_xfield(f) for f in data.findall("field")]
    by_name = {f.name: f for f in fields}
    enums: dict[str, list[tuple[str, int]]] = {}
    constants: dict[str, tuple[str, str]] = {}
    for consts in root.findall("constants"):
        for c in consts.findall("constant"):
            constants[c.attrib["name"]] = (c.attrib["type"], c.attrib["value"])
        for en in consts.findall("enum"):
            items: list[tuple[str, int]] = []
            nxt = 0
            for it in en.findall("item"):
                if it.get("value") is not None:
                    nxt = int(it.attrib["value"])
                items.append((it.attrib["name"], nxt))
                nxt += 1
            enums[en.attrib["name"]] = items
    messages = []
    for m in root.findall("message"):
        name = m.attrib["name"]
        if not name.endswith("Message"):
            name += "Message"
        own = [_xfield(f) for f in m.findall("field")]
        refs = [by_name[r.text.strip()] for r in m.findall("ref") if r.text]
        messages.append(XMessage(name, own + refs))
    return XInterface(root.attrib["name"], fields, messages, enums, constants)


def c_type(f: XField) -> Any:
    """The ctypes type of a field by the C rules."""
    if f.type == "string":
        return ctypes.c_char * f.length
    base = C_TYPES.get(f.type, ctypes.c_int32)  # anything else is an enum: int32
    return base * f.length if f.has_length else base


def c_struct(name: str, fields: list[XField]) -> type[ctypes.Structure]:
    """The C struct Fawkes generates: two int64 first, then the fields in order."""
    members = [("_ts_sec", ctypes.c_int64), ("_ts_usec", ctypes.c_int64)]
    members += [(f.name, c_type(f)) for f in fields]
    return type(name, (ctypes.Structure,), {"_fields_": members})


def sample_value(f: XField, seed: int, enums: dict[str, list[tuple[str, int]]]) -> Any:
    """A distinctive, valid value for a field (a list for arrays)."""

    def one(k: int) -> Any:
        t = f.type
        if t == "bool":
            return k % 2 == 0
        if t in INT_TYPES:
            bits = ctypes.sizeof(INT_TYPES[t]) * 8
            signed = not (t.startswith("u") or t == "byte")
            v = (seed * 131 + k * 17 + 3) % (1 << (bits - 1))
            return -v if signed and k % 2 else v
        if t in ("float", "double"):
            return (seed + 1) * 0.25 + k * 1.5
        if t in enums:
            vals = [v for _n, v in enums[t]]
            return vals[(seed + k) % len(vals)]
        raise AssertionError(t)

    if f.type == "string":
        return f"s{seed}-é"[: max(0, f.length - 3)]  # é is 2 bytes; stays below L-1 bytes
    if f.has_length:
        return [one(k) for k in range(f.length)]
    return one(0)


def c_value(f: XField, value: Any) -> Any:
    """``value`` in the form ctypes accepts for the field."""
    if f.type == "string":
        return value.encode("utf-8")
    if f.has_length:
        return c_type(f)(*value)
    return value
