"""The neutral model of an interface definition, shared by the XML and the Python forms.

Both :func:`fawkes.interface.load_xml` and the declarative Python classes first produce an
:class:`InterfaceDef`; :mod:`fawkes.interface.builder` turns it into an ``Interface`` class.
The definition is checked here, once, whichever form it came from, so both forms reject the
same mistakes with the same :class:`~fawkes.errors.InterfaceDefinitionError`.
"""

from __future__ import annotations

import hashlib
import json
import keyword
import math
import re
from dataclasses import dataclass, field

from fawkes.errors import InterfaceDefinitionError
from fawkes.interface.field_types import BASIC_TYPES

__all__ = [
    "MAX_DATA_SIZE",
    "MAX_TYPE_NAME_LENGTH",
    "RESERVED_FIELD_NAMES",
    "RESERVED_MESSAGE_FIELD_NAMES",
    "ConstantDef",
    "EnumDef",
    "EnumItemDef",
    "FieldDef",
    "InterfaceDef",
    "MessageDef",
    "PseudoMapDef",
    "canonical_hash",
    "check_constant_value",
    "parse_int",
    "validate_definition",
]

MAX_TYPE_NAME_LENGTH = 48
#: Largest data block (or message block) in bytes, header included. C++ Fawkes keeps every
#: interface in one shared-memory segment of a few megabytes; a bigger block is a mistake
#: (usually a typo in a ``length``), and it is refused before memory is allocated for it.
MAX_DATA_SIZE = 1 << 20
_TYPE_NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9]*")
_F32_ROUND_MAX = 3.4028235677973366e38  # finite values below round to a finite float32
_IDENT_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_INT_RE = re.compile(
    r"(?P<sign>[+-]?)(?:(?P<prefixed>0[xX][0-9a-fA-F]+|0[oO][0-7]+|0[bB][01]+)|(?P<dec>[0-9]+))"
)

#: Names a ``<data>`` field may not have: they are methods of interface instances.
RESERVED_FIELD_NAMES: frozenset[str] = frozenset(
    {
        "id",
        "type",
        "uid",
        "serial",
        "mem_serial",
        "hash",
        "hash_printable",
        "read",
        "write",
        "changed",
        "refreshed",
        "timestamp",
        "owner",
        "fields",
        "type_name",
        "data_size",
        "definition",
        "message_types",
        "create_message",
        "enum_tostring",
        "get",
        "set",
        "get_element",
        "set_element",
        "to_dict",
        "to_bytes",
        "from_bytes",
        "is_writer",
        "is_valid",
        "has_writer",
        "num_readers",
        "writer",
        "readers",
        "close",
        "messages",
        "set_auto_timestamping",
        "set_timestamp",
        "resize_buffers",
        "num_buffers",
        "copy_shared_to_buffer",
        "copy_private_to_buffer",
        "read_from_buffer",
        "compare_buffers",
        "buffer_timestamp",
        "set_from_chunk",
        "datachunk",
    }
)

#: Names a message field may not have: they are methods of messages.
RESERVED_MESSAGE_FIELD_NAMES: frozenset[str] = frozenset(
    {
        "id",
        "type",
        "type_name",
        "enqueued",
        "hops",
        "clone",
        "fields",
        "get",
        "set",
        "get_element",
        "set_element",
        "to_dict",
        "to_bytes",
        "from_bytes",
        "data_size",
        "sender_id",
        "source_id",
        "sender_thread_name",
        "time_enqueued",
        "interface_type",
    }
)


@dataclass(frozen=True, slots=True)
class FieldDef:
    """One field of the data block or of a message.

    Attributes:
        name: The field name (a Python identifier).
        type: The Fawkes type name, or the name of an enum of the interface.
        length: Number of elements (1 for scalars); for ``string`` the buffer size in bytes.
        comment: The field's documentation.
        is_array: True if ``length`` was given for a non-string type.
        line: Line in the XML source, if it came from XML.
    """

    name: str
    type: str
    length: int = 1
    comment: str = ""
    is_array: bool = False
    line: int | None = None


@dataclass(frozen=True, slots=True)
class EnumItemDef:
    """One item of an enum: name, integer value, comment and line in the XML source."""

    name: str
    value: int
    comment: str = ""
    line: int | None = None


@dataclass(frozen=True, slots=True)
class EnumDef:
    """An enum of an interface; its items numbered as in C unless given."""

    name: str
    items: tuple[EnumItemDef, ...]
    comment: str = ""
    line: int | None = None


@dataclass(frozen=True, slots=True)
class ConstantDef:
    """A typed constant of an interface (an integer, float or string)."""

    name: str
    type: str
    value: int | float | str
    comment: str = ""
    line: int | None = None


@dataclass(frozen=True, slots=True)
class MessageDef:
    """A message type: its full name (with the ``Message`` suffix) and fields in layout order.

    ``fields`` are the message's own fields in order, then its ``<ref>``-ed data fields in
    order, which is the order of the C struct.
    """

    name: str
    fields: tuple[FieldDef, ...]
    comment: str = ""
    line: int | None = None


@dataclass(frozen=True, slots=True)
class PseudoMapDef:
    """A pseudo map: named access to several fields by a key (Fawkes' ``<pseudomap>``)."""

    name: str
    type: str
    keytype: str
    refs: tuple[tuple[str, str], ...]  # (key, field name)
    comment: str = ""


@dataclass(frozen=True, slots=True)
class InterfaceDef:
    """A whole interface definition.

    Attributes:
        type_name: The interface type name (``"TestInterface"``).
        fields: The data fields in definition order.
        messages: The message types in definition order.
        constants: The constants in definition order.
        enums: The enums in definition order.
        pseudomaps: The pseudo maps in definition order.
        hash: 16 bytes: MD5 of the XML bytes, or of the canonical form of a Python definition.
        source: Where the definition came from (a file name, ``"<bytes>"`` or a class name).
        comment: The interface's documentation.
        author: The author attribute of the XML, if any.
        year: The year attribute of the XML, if any.
        line: Line of the ``<interface>`` element in the XML source, if any.
    """

    type_name: str
    fields: tuple[FieldDef, ...]
    messages: tuple[MessageDef, ...] = ()
    constants: tuple[ConstantDef, ...] = ()
    enums: tuple[EnumDef, ...] = ()
    pseudomaps: tuple[PseudoMapDef, ...] = ()
    hash: bytes = b""
    source: str = "<python>"
    comment: str = ""
    author: str = ""
    year: str = ""
    extra: dict[str, str] = field(default_factory=dict)
    line: int | None = None


def _fail(defn_source: str, problem: str, line: int | None = None) -> InterfaceDefinitionError:
    return InterfaceDefinitionError(defn_source, problem, line)


def check_constant_value(
    source: str, name: str, ctype: str, value: object, line: int | None
) -> int | float | str | bool:
    """Return a constant's value converted to its type, or raise if it does not fit.

    Integer constants accept Python integers or their text (decimal, ``0x``/``0o``/``0b``,
    leading zeros as decimal); ``bool`` constants also ``true``/``false``; float constants a
    number or its text, finite unless the text says ``inf``/``nan``, and for ``float`` within
    the float32 range.
    """
    ft = BASIC_TYPES.get(ctype)
    if ft is None:
        raise _fail(source, f"constant '{name}' has unknown type '{ctype}'", line)
    if ft.kind in ("int", "byte", "bool"):
        ivalue = _constant_int(value, ctype)
        if ivalue is None:
            raise _fail(source, f"constant '{name}' value {value!r} is not a valid {ctype}", line)
        if not ft.min <= ivalue <= ft.max:
            raise _fail(
                source,
                f"constant '{name}' value {ivalue} does not fit type {ctype} ({ft.min}..{ft.max})",
                line,
            )
        return bool(ivalue) if ft.kind == "bool" else ivalue
    if ft.kind == "float":
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            raise _fail(source, f"constant '{name}' value {value!r} is not a valid {ctype}", line)
        try:
            fvalue = float(value.strip() if isinstance(value, str) else value)
        except (OverflowError, ValueError):
            raise _fail(
                source, f"constant '{name}' value {value!r} is not a valid {ctype}", line
            ) from None
        explicit = isinstance(value, float) or (
            isinstance(value, str) and any(w in value.lower() for w in ("inf", "nan"))
        )
        too_big = ft.size == 4 and math.isfinite(fvalue) and abs(fvalue) >= _F32_ROUND_MAX
        if (math.isinf(fvalue) and not explicit) or too_big:
            raise _fail(
                source, f"constant '{name}' value {value!r} does not fit type {ctype}", line
            )
        return fvalue
    if not isinstance(value, str):
        raise _fail(source, f"constant '{name}' value {value!r} is not a str", line)
    return value


def _constant_int(value: object, ctype: str) -> int | None:
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, int):
        return value
    if not isinstance(value, str):
        return None
    text = value.strip()
    if ctype == "bool" and text.lower() in ("true", "false"):
        return int(text.lower() == "true")
    return parse_int(text)


def parse_int(text: str) -> int | None:
    """An integer written in XML: decimal (leading zeros allowed, as ``atoi``) or with a
    ``0x``/``0o``/``0b`` prefix; None if ``text`` is no integer."""
    m = _INT_RE.fullmatch(text.strip())
    if m is None:
        return None
    sign = -1 if m["sign"] == "-" else 1
    if m["dec"] is not None:
        return sign * int(m["dec"], 10)
    return sign * int(m["prefixed"], 0)


def validate_definition(d: InterfaceDef) -> None:
    """Check a definition for every mistake both forms must reject.

    Interface classes hold data fields, constants, enums and message classes in one
    namespace, so their names must all differ, and none may be the name of an interface
    method or start with ``_``.

    Raises:
        InterfaceDefinitionError: Naming the source, line (if known) and the problem.
    """
    src = d.source
    if not d.type_name or len(d.type_name) > MAX_TYPE_NAME_LENGTH:
        raise _fail(
            src,
            f"interface type name {d.type_name!r} must have 1 to {MAX_TYPE_NAME_LENGTH} "
            f"characters (has {len(d.type_name)})",
            d.line,
        )
    if not _TYPE_NAME_RE.fullmatch(d.type_name):
        raise _fail(
            src,
            f"interface type name {d.type_name!r} must be a letter followed by [A-Za-z0-9]",
            d.line,
        )
    if not d.fields:
        raise _fail(src, f"interface {d.type_name} has no data fields", d.line)

    # Every name that becomes an attribute of the interface class: kind by name.
    taken: dict[str, str] = {}

    def claim(name: str, kind: str, line: int | None) -> None:
        if name in RESERVED_FIELD_NAMES or name.startswith(("_", "msgq_")):
            raise _fail(src, f"{kind} name '{name}' is reserved", line)
        other = taken.get(name)
        if other == kind:
            raise _fail(src, f"duplicate {kind} name '{name}'", line)
        if other is not None:
            raise _fail(src, f"{kind} name '{name}' clashes with the {other} '{name}'", line)
        taken[name] = kind

    enum_names: set[str] = set()
    for e in d.enums:
        _check_ident(src, "enum", e.name, e.line)
        if e.name in BASIC_TYPES:
            raise _fail(src, f"enum name '{e.name}' is a basic type name", e.line)
        claim(e.name, "enum", e.line)
        enum_names.add(e.name)
        if not e.items:
            raise _fail(src, f"enum '{e.name}' has no items", e.line)
        seen: set[str] = set()
        for it in e.items:
            iline = it.line if it.line is not None else e.line
            _check_ident(src, f"item of enum '{e.name}'", it.name, iline)
            if it.name.startswith("_") or it.name == "mro":
                raise _fail(src, f"item name '{it.name}' of enum '{e.name}' is reserved", iline)
            if it.name in seen:
                raise _fail(src, f"duplicate item '{it.name}' in enum '{e.name}'", iline)
            seen.add(it.name)
            if isinstance(it.value, bool) or not isinstance(it.value, int):
                raise _fail(
                    src, f"enum item '{e.name}.{it.name}' value {it.value!r} is no int", iline
                )
            if not -(1 << 31) <= it.value < (1 << 31):
                raise _fail(
                    src, f"enum item '{e.name}.{it.name}' value {it.value} is not an int32", iline
                )

    for c in d.constants:
        _check_ident(src, "constant", c.name, c.line)
        claim(c.name, "constant", c.line)
        check_constant_value(src, c.name, c.type, c.value, c.line)

    _check_fields(src, d.fields, enum_names, RESERVED_FIELD_NAMES, "data field")
    for f in d.fields:
        claim(f.name, "data field", f.line)
    _check_size(src, d.fields, d.enums, d.type_name)

    for m in d.messages:
        _check_ident(src, "message", m.name, m.line)
        if not m.name.endswith("Message"):
            raise _fail(src, f"message name '{m.name}' must end with 'Message'", m.line)
        claim(m.name, "message", m.line)
        _check_fields(src, m.fields, enum_names, RESERVED_MESSAGE_FIELD_NAMES, f"field of {m.name}")
        _check_size(src, m.fields, d.enums, m.name)

    field_names = {f.name for f in d.fields}
    for pm in d.pseudomaps:
        for _key, ref in pm.refs:
            if ref not in field_names:
                raise _fail(src, f"pseudomap '{pm.name}' refers to unknown field '{ref}'")


def _check_ident(src: str, what: str, name: str, line: int | None) -> None:
    if not isinstance(name, str) or not _IDENT_RE.fullmatch(name) or keyword.iskeyword(name):
        raise _fail(src, f"{what} name {name!r} is not a valid identifier", line)


def _check_fields(
    src: str,
    fields: tuple[FieldDef, ...],
    enum_names: set[str],
    reserved: frozenset[str],
    what: str,
) -> None:
    names: set[str] = set()
    for f in fields:
        _check_ident(src, what, f.name, f.line)
        if f.name in reserved or f.name.startswith("msgq_") or f.name.startswith("_"):
            raise _fail(src, f"{what} name '{f.name}' is reserved", f.line)
        if f.name in names:
            raise _fail(src, f"duplicate {what} name '{f.name}'", f.line)
        names.add(f.name)
        if f.type not in BASIC_TYPES and f.type not in enum_names:
            raise _fail(src, f"{what} '{f.name}' has unknown type '{f.type}'", f.line)
        if isinstance(f.length, bool) or not isinstance(f.length, int):
            raise _fail(src, f"{what} '{f.name}' has bad length {f.length!r} (not an int)", f.line)
        if f.length < 1:
            raise _fail(src, f"{what} '{f.name}' has bad length {f.length} (must be >= 1)", f.line)
        if f.type == "string" and f.length < 2 and not f.is_array:
            raise _fail(
                src, f"{what} '{f.name}': a string needs length >= 2 (got {f.length})", f.line
            )


def _check_size(
    src: str, fields: tuple[FieldDef, ...], enums: tuple[EnumDef, ...], what: str
) -> None:
    from fawkes.interface.layout import compute_layout

    layout, size = compute_layout(fields, enums)
    if size > MAX_DATA_SIZE:
        big = next((fl for fl in layout if fl.offset + fl.size > MAX_DATA_SIZE), layout[-1])
        raise _fail(
            src,
            f"{what} needs {size} bytes, more than the limit of {MAX_DATA_SIZE} "
            f"(field '{big.field.name}' of length {big.field.length})",
            big.field.line,
        )


def canonical_hash(d: InterfaceDef) -> bytes:
    """MD5 of a canonical serialisation of a definition (for Python-defined interfaces).

    It covers the type name, every field (name, type, length), enum (items and values),
    constant and message, but no comments: documentation edits keep the hash, any change of
    the data layout or the vocabulary changes it.
    """

    def fields(fs: tuple[FieldDef, ...]) -> list[list[object]]:
        return [[f.name, f.type, f.length, f.is_array] for f in fs]

    doc = {
        "type": d.type_name,
        "fields": fields(d.fields),
        "enums": [[e.name, [[i.name, i.value] for i in e.items]] for e in d.enums],
        "constants": [[c.name, c.type, c.value] for c in d.constants],
        "messages": [[m.name, fields(m.fields)] for m in d.messages],
        "pseudomaps": [[p.name, p.type, p.keytype, list(p.refs)] for p in d.pseudomaps],
    }
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return hashlib.md5(text.encode("utf-8")).digest()
