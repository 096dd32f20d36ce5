"""Loading Fawkes interface XML (the format of C++ Fawkes' ``interfaces/*.xml``).

The loader is lenient like the C++ generator — it does not validate against the DTD, unknown
elements and attributes such as ``default=`` and ``validfor=`` are ignored — but it rejects
every definition the generator would turn into broken code, with an
:class:`~fawkes.errors.InterfaceDefinitionError` naming the file, the line and the problem.
The class's hash is the MD5 of the file's bytes, exactly as C++ Fawkes computes it.
"""

from __future__ import annotations

import hashlib
import os
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from fawkes.errors import InterfaceDefinitionError
from fawkes.interface.definition import (
    ConstantDef,
    EnumDef,
    EnumItemDef,
    FieldDef,
    InterfaceDef,
    MessageDef,
    PseudoMapDef,
    parse_int,
)

if TYPE_CHECKING:
    from fawkes.interface.interface import Interface

__all__ = ["XmlSource", "load_xml", "parse_xml"]

#: What :func:`load_xml` reads: a path, or the XML itself as bytes.
XmlSource = str | os.PathLike[str] | bytes | bytearray | memoryview


@dataclass
class _Node:
    tag: str
    attrs: dict[str, str]
    line: int
    children: list[_Node] = field(default_factory=list)
    text: str = ""
    parts: list[str] = field(default_factory=list)  # character data until the end tag

    def child(self, tag: str) -> _Node | None:
        for c in self.children:
            if c.tag == tag:
                return c
        return None

    def comment(self) -> str:
        c = self.child("comment")
        return _clean(c.text) if c is not None else ""


def _clean(text: str) -> str:
    return " ".join(text.split())


def _parse_tree(raw: bytes, src: str) -> _Node:
    parser = xml.parsers.expat.ParserCreate()
    root: list[_Node] = []
    stack: list[_Node] = []

    def start(tag: str, attrs: dict[str, str]) -> None:
        node = _Node(tag, attrs, parser.CurrentLineNumber)
        if stack:
            stack[-1].children.append(node)
        else:
            root.append(node)
        stack.append(node)

    def end(tag: str) -> None:
        node = stack.pop()
        node.text = "".join(node.parts)
        node.parts.clear()

    def chars(data: str) -> None:
        if stack:
            stack[-1].parts.append(data)

    def entity_decl(name: str, *_: object) -> None:
        # Interface files have no use for entities; refusing them rules out entity
        # expansion bombs ("billion laughs") and silently skipped external entities.
        raise InterfaceDefinitionError(
            src,
            f"entity declarations are not supported (entity {name!r})",
            parser.CurrentLineNumber,
        )

    parser.buffer_text = True
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = chars
    parser.EntityDeclHandler = entity_decl
    try:
        parser.Parse(raw, True)
    except xml.parsers.expat.ExpatError as e:
        raise InterfaceDefinitionError(
            src, f"XML is not well-formed: {xml.parsers.expat.ErrorString(e.code)}", e.lineno
        ) from None
    except LookupError as e:  # an unknown encoding="..." in the XML declaration
        raise InterfaceDefinitionError(
            src, f"XML is not readable: {e}", parser.CurrentLineNumber
        ) from None
    if not root:
        raise InterfaceDefinitionError(src, "no root element")
    return root[0]


def _attr(node: _Node, name: str, src: str, what: str) -> str:
    v = node.attrs.get(name)
    if v is None or not v.strip():
        raise InterfaceDefinitionError(src, f"{what} has no '{name}' attribute", node.line)
    return v.strip()


def _int_attr(node: _Node, name: str, src: str, what: str) -> int:
    raw = _attr(node, name, src, what)
    value = parse_int(raw)
    if value is None:
        raise InterfaceDefinitionError(
            src, f"{what}: bad {name} {raw!r} (not an integer)", node.line
        )
    return value


def _field(node: _Node, src: str, what: str) -> FieldDef:
    name = _attr(node, "name", src, what)
    ftype = _attr(node, "type", src, f"{what} '{name}'")
    comment = _clean(node.text)
    if "length" in node.attrs:
        length = _int_attr(node, "length", src, f"{what} '{name}'")
        if length < 1:
            raise InterfaceDefinitionError(
                src, f"{what} '{name}': bad length {length} (must be >= 1)", node.line
            )
        return FieldDef(name, ftype, length, comment, is_array=ftype != "string", line=node.line)
    if ftype == "string":
        raise InterfaceDefinitionError(
            src, f"{what} '{name}': a string field needs a length attribute", node.line
        )
    return FieldDef(name, ftype, 1, comment, line=node.line)


def parse_xml(raw: bytes, source: str = "<bytes>") -> InterfaceDef:
    """Parse interface XML into a definition (not yet validated as a whole).

    Raises:
        InterfaceDefinitionError: If the XML is malformed or lacks required parts.
    """
    src = source
    root = _parse_tree(raw, src)
    if root.tag != "interface":
        raise InterfaceDefinitionError(
            src, f"root element is <{root.tag}>, expected <interface>", root.line
        )
    type_name = _attr(root, "name", src, "<interface>")

    constants: list[ConstantDef] = []
    enums: list[EnumDef] = []
    for cnode in root.children:
        if cnode.tag != "constants":
            continue
        for c in cnode.children:
            if c.tag == "constant":
                name = _attr(c, "name", src, "<constant>")
                ctype = _attr(c, "type", src, f"constant '{name}'")
                if "value" not in c.attrs:
                    raise InterfaceDefinitionError(
                        src, f"constant '{name}' has no 'value' attribute", c.line
                    )
                constants.append(ConstantDef(name, ctype, c.attrs["value"], _clean(c.text), c.line))
            elif c.tag == "enum":
                ename = _attr(c, "name", src, "<enum>")
                items: list[EnumItemDef] = []
                nxt = 0
                for it in c.children:
                    if it.tag != "item":
                        continue
                    iname = _attr(it, "name", src, f"item of enum '{ename}'")
                    if "value" in it.attrs:
                        nxt = _int_attr(it, "value", src, f"enum item '{ename}.{iname}'")
                    items.append(EnumItemDef(iname, nxt, _clean(it.text), it.line))
                    nxt += 1
                enums.append(EnumDef(ename, tuple(items), c.comment(), c.line))

    data = root.child("data")
    if data is None:
        raise InterfaceDefinitionError(
            src, f"interface {type_name} has no <data> element", root.line
        )
    fields: list[FieldDef] = []
    pseudomaps: list[PseudoMapDef] = []
    for f in data.children:
        if f.tag == "field":
            fields.append(_field(f, src, "data field"))
        elif f.tag == "pseudomap":
            pname = _attr(f, "name", src, "<pseudomap>")
            refs = tuple(
                (_attr(r, "key", src, f"mapref of '{pname}'"), r.text.strip())
                for r in f.children
                if r.tag == "mapref"
            )
            pseudomaps.append(
                PseudoMapDef(
                    pname,
                    _attr(f, "type", src, f"pseudomap '{pname}'"),
                    _attr(f, "keytype", src, f"pseudomap '{pname}'"),
                    refs,
                    f.comment(),
                )
            )
    by_name = {f.name: f for f in fields}

    messages: list[MessageDef] = []
    for m in root.children:
        if m.tag != "message":
            continue
        mname = _attr(m, "name", src, "<message>")
        if not mname.endswith("Message"):
            mname += "Message"
        own: list[FieldDef] = []
        refs_: list[FieldDef] = []
        for c in m.children:
            if c.tag == "field":
                own.append(_field(c, src, f"field of {mname}"))
            elif c.tag == "ref":
                target = c.text.strip()
                df = by_name.get(target)
                if df is None:
                    raise InterfaceDefinitionError(
                        src, f"message {mname}: <ref> to unknown data field {target!r}", c.line
                    )
                if any(f.name == target for f in own + refs_):
                    raise InterfaceDefinitionError(
                        src, f"duplicate field of {mname} name {target!r} (<ref>)", c.line
                    )
                refs_.append(df)  # the data field's own FieldDef: refs are recognisable
        messages.append(MessageDef(mname, tuple(own + refs_), m.comment(), m.line))

    return InterfaceDef(
        type_name=type_name,
        fields=tuple(fields),
        messages=tuple(messages),
        constants=tuple(constants),
        enums=tuple(enums),
        pseudomaps=tuple(pseudomaps),
        hash=hashlib.md5(raw).digest(),
        source=src,
        comment=data.comment(),
        author=root.attrs.get("author", ""),
        year=root.attrs.get("year", ""),
        line=root.line,
    )


def _read_source(source: XmlSource) -> tuple[bytes, str]:
    if isinstance(source, (bytes, bytearray, memoryview)):
        return bytes(source), "<bytes>"
    if not isinstance(source, (str, os.PathLike)):
        raise TypeError(
            f"load_xml() expects a path or the XML as bytes, got {type(source).__name__}"
        )
    path = Path(source)
    try:
        return path.read_bytes(), str(path)
    except OSError as e:
        raise InterfaceDefinitionError(str(path), f"cannot read file: {e.strerror}") from None


def load_xml(source: XmlSource) -> type[Interface]:
    """Load a Fawkes interface XML definition into a new (unregistered) class.

    Args:
        source: A path (``str`` or path-like) or the XML itself (``bytes``, ``bytearray``,
            ``memoryview``).

    Returns:
        A new :class:`~fawkes.interface.Interface` subclass; two loads give two classes.

    Raises:
        InterfaceDefinitionError: Naming the source, line and problem.
        TypeError: If ``source`` is neither a path nor bytes.
    """
    from fawkes.interface.builder import build_interface_class

    raw, src = _read_source(source)
    defn = parse_xml(raw, src)
    return build_interface_class(defn)
