"""Python source for an interface definition: the generator behind ``fawkes iface gen``.

:func:`generate_python` turns an :class:`~fawkes.interface.definition.InterfaceDef` (usually
from :func:`~fawkes.interface.xml_loader.parse_xml`) into a module in the declarative Python
form of :mod:`fawkes.interface.declarative`. Imported, the module's class has the same fields,
message types, enums, constants and C layout as the class loaded from the XML; only the hash
differs (Python definitions hash their canonical form, see
:func:`~fawkes.interface.definition.canonical_hash`).

The output is formatted as ``ruff format`` would format it, is clean under ``ruff check`` and
``mypy --strict``, and keeps every line within 100 characters.

Documentation comes from the definition, or from a ``comments`` mapping that replaces any of
it; :func:`comment_keys` lists the keys such a mapping may have:

- ``"@module"``: the module docstring; ``"@interface"``: the class docstring;
- a constant, enum, data field or message name (messages with their ``Message`` suffix);
- ``"Enum.ITEM"`` for an enum item, ``"FooMessage.field"`` for a message's own field.

A ``<ref>``-ed message field keeps the comment of the data field it refers to.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping
from pathlib import PurePath

from fawkes.errors import InterfaceDefinitionError
from fawkes.interface.definition import (
    ConstantDef,
    EnumDef,
    FieldDef,
    InterfaceDef,
    MessageDef,
    check_constant_value,
    validate_definition,
)

__all__ = ["LINE_LENGTH", "comment_keys", "generate_python"]

#: The longest line the generator writes (the project's ruff line length).
LINE_LENGTH = 100

_INDENT = "    "

# Names the generated module refers to, and the names a definition could shadow them with.
_HELPERS = ("field", "ref", "constant", "Interface", "Message", "IntEnum", "ClassVar")
_BUILTINS = ("bool", "int", "float", "str", "tuple")

_PY_TYPES = {
    "bool": "bool",
    "float": "float",
    "double": "float",
    "string": "str",
}


def comment_keys(defn: InterfaceDef) -> list[str]:
    """Every key a ``comments`` mapping for ``defn`` may have, in the order of the output."""
    keys = ["@module", "@interface"]
    keys += [c.name for c in defn.constants]
    for e in defn.enums:
        keys.append(e.name)
        keys += [f"{e.name}.{i.name}" for i in e.items]
    keys += [f.name for f in defn.fields]
    for m in defn.messages:
        keys.append(m.name)
        keys += [f"{m.name}.{f.name}" for f in _own_fields(defn, m)]
    return keys


def generate_python(defn: InterfaceDef, comments: Mapping[str, str] | None = None) -> str:
    """Python source of the declarative form of ``defn``.

    Args:
        defn: The definition, e.g. from :func:`~fawkes.interface.xml_loader.parse_xml`.
        comments: Documentation replacing the definition's own, by the keys of
            :func:`comment_keys`; keys it lacks keep the definition's text.

    Returns:
        The source of a module defining one ``Interface`` subclass named ``defn.type_name``.

    Raises:
        InterfaceDefinitionError: If the definition is invalid, or uses pseudo maps (the
            declarative form has none).
        ValueError: If ``comments`` has a key that is not one of :func:`comment_keys`.
    """
    validate_definition(defn)
    if defn.pseudomaps:
        raise InterfaceDefinitionError(
            defn.source,
            f"interface {defn.type_name} has pseudo maps "
            f"({', '.join(p.name for p in defn.pseudomaps)}); the Python form cannot express them",
        )
    docs = dict(comments or {})
    unknown = sorted(set(docs) - set(comment_keys(defn)))
    if unknown:
        raise ValueError(f"comments for {defn.type_name} has unknown keys: {', '.join(unknown)}")
    return _Generator(defn, docs).module()


class _Generator:
    """Writes one module; holds the definition, the comments and the names to use."""

    def __init__(self, defn: InterfaceDef, docs: dict[str, str]) -> None:
        self.defn = defn
        self.docs = docs
        self.enum_names = {e.name for e in defn.enums}
        taken = {defn.type_name, *self.enum_names}
        taken |= {c.name for c in defn.constants} | {f.name for f in defn.fields}
        for m in defn.messages:
            taken.add(m.name)
            taken |= {f.name for f in m.fields}
        # A name the definition uses cannot also name a helper: import that helper as _name.
        # (Definitions never use names starting with "_", so the aliases are always free.)
        self.alias = {n: (f"_{n}" if n in taken else n) for n in _HELPERS + _BUILTINS}

    # ------------------------------------------------------------------ text

    def doc(self, key: str, default: str) -> str:
        text = self.docs.get(key)
        return (text if text is not None else default).strip()

    def line_doc(self, key: str, default: str) -> str:
        """A comment that is written as one string or comment: whitespace collapsed."""
        return " ".join(self.doc(key, default).split())

    # ------------------------------------------------------------------ module

    def module(self) -> str:
        d = self.defn
        out: list[str] = _docstring("", self.doc("@module", _default_module_doc(d)))
        out += ["", "from __future__ import annotations", ""]
        out += self.imports()
        out += ["", f"__all__ = [{_pystr(d.type_name)}]", "", ""]
        out += self.interface_class()
        return "\n".join(out) + "\n"

    def imports(self) -> list[str]:
        d = self.defn
        has_refs = any(self.ref_fields(m) for m in d.messages)
        used_fawkes = ["Interface"]
        if d.messages:
            used_fawkes.append("Message")
        if d.constants:
            used_fawkes.append("constant")
        if d.fields:
            used_fawkes.append("field")
        if has_refs:
            used_fawkes.append("ref")
        lines: list[str] = []
        builtins = [n for n in _BUILTINS if self.alias[n] != n]
        if builtins:
            lines += self.from_import("builtins", builtins)
        if d.enums:
            lines += self.from_import("enum", ["IntEnum"])
        if d.constants:
            lines += self.from_import("typing", ["ClassVar"])
        if lines:
            lines.append("")
        lines += self.from_import("fawkes.interface", used_fawkes)
        return lines

    def from_import(self, module: str, names: list[str]) -> list[str]:
        """Import statements as ruff's isort writes them: aliases one per statement."""
        plain = _isort([n for n in names if self.alias[n] == n])
        statements: list[tuple[tuple[int, str], str]] = []
        if plain:
            statements.append((_isort_key(plain[0]), ", ".join(plain)))
        statements += [
            (_isort_key(n), f"{n} as {self.alias[n]}") for n in names if self.alias[n] != n
        ]
        return [f"from {module} import {what}" for _key, what in sorted(statements)]

    # ------------------------------------------------------------------ interface class

    def interface_class(self) -> list[str]:
        d = self.defn
        a = self.alias
        out = [f"class {d.type_name}({a['Interface']}):"]
        out += _docstring(_INDENT, self.doc("@interface", d.comment or f"The {d.type_name}."))
        blocks: list[list[str]] = []
        if d.constants:
            blocks.append([ln for c in d.constants for ln in self.constant(c)])
        blocks += [self.enum(e) for e in d.enums]
        blocks.append([ln for f in d.fields for ln in self.data_field(f)])
        blocks += [self.message(m) for m in d.messages]
        for block in blocks:
            out.append("")
            out += block
        return out

    def constant(self, c: ConstantDef) -> list[str]:
        value = check_constant_value(self.defn.source, c.name, c.type, c.value, c.line)
        if isinstance(value, str):
            py, literal = "str", _pystr(value)
        elif c.type == "bool":
            py, literal = "bool", str(bool(value))
        elif isinstance(value, float):
            py, literal = "float", _float_literal(value, self.alias["float"])
        else:
            py = "int"
            raw = c.value.strip().lower() if isinstance(c.value, str) else ""
            literal = hex(value) if raw.startswith(("0x", "-0x")) else str(value)
        lhs = f"{c.name}: {self.alias['ClassVar']}[{self.alias[py]}]"
        args = [_pystr(c.type), literal]
        text = self.line_doc(c.name, c.comment)
        return _call(_INDENT, lhs, self.alias["constant"], args, text)

    def enum(self, e: EnumDef) -> list[str]:
        ind = _INDENT * 2
        out = [f"{_INDENT}class {e.name}({self.alias['IntEnum']}):"]
        out += _docstring(ind, self.doc(e.name, e.comment or f"The items of {e.name}."))
        out.append("")
        for item in e.items:
            text = self.line_doc(f"{e.name}.{item.name}", item.comment)
            if text:
                width = LINE_LENGTH - len(ind) - 3
                out += [
                    f"{ind}#: {ln}"
                    for ln in textwrap.wrap(_comment_text(text), width, break_on_hyphens=False)
                ]
            out.append(f"{ind}{item.name} = {item.value}")
        return out

    def py_type(self, fd: FieldDef, qualify: bool) -> str:
        if fd.type in self.enum_names:
            base = f"{self.defn.type_name}.{fd.type}" if qualify else fd.type
        else:
            base = self.alias[_PY_TYPES.get(fd.type, "int")]
        return f"{self.alias['tuple']}[{base}, ...]" if fd.is_array else base

    def field_call(self, ind: str, fd: FieldDef, qualify: bool, text: str) -> list[str]:
        lhs = f"{fd.name}: {self.py_type(fd, qualify)}"
        kwargs = [f"length={fd.length}"] if fd.is_array or fd.type == "string" else []
        return _call(ind, lhs, self.alias["field"], [_pystr(fd.type)], text, kwargs)

    def data_field(self, fd: FieldDef) -> list[str]:
        return self.field_call(_INDENT, fd, False, self.line_doc(fd.name, fd.comment))

    def ref_fields(self, m: MessageDef) -> tuple[FieldDef, ...]:
        return m.fields[len(_own_fields(self.defn, m)) :]

    def message(self, m: MessageDef) -> list[str]:
        ind = _INDENT * 2
        out = [f"{_INDENT}class {m.name}({self.alias['Message']}):"]
        default = m.comment or f"The {m.name} of {self.defn.type_name}."
        out += _docstring(ind, self.doc(m.name, default))
        body: list[str] = []
        for fd in _own_fields(self.defn, m):
            body += self.field_call(ind, fd, True, self.line_doc(f"{m.name}.{fd.name}", fd.comment))
        for fd in self.ref_fields(m):
            body.append(f"{ind}{fd.name}: {self.py_type(fd, True)} = {self.alias['ref']}()")
        if body:
            out.append("")
            out += body
        return out


def _own_fields(defn: InterfaceDef, m: MessageDef) -> tuple[FieldDef, ...]:
    """A message's own fields: those before the trailing run of its ``<ref>``-ed data fields.

    A ref copies the data field's :class:`FieldDef` (same object), so the refs are the longest
    suffix of fields that are data fields of the interface.
    """
    data = {id(f) for f in defn.fields}
    n = len(m.fields)
    while n > 0 and id(m.fields[n - 1]) in data:
        n -= 1
    return m.fields[:n]


def _float_literal(value: float, float_name: str) -> str:
    """Source for a float; ``repr`` except for the non-finite values."""
    if math.isnan(value):
        return f'{float_name}("nan")'
    if math.isinf(value):
        return f'{"-" if value < 0 else ""}{float_name}("inf")'
    return repr(value)


def _default_module_doc(d: InterfaceDef) -> str:
    if d.source.startswith("<"):
        return f"The {d.type_name} interface, generated from its Fawkes XML definition."
    return f"The {d.type_name} interface, generated from {PurePath(d.source).name}."


def _isort_key(name: str) -> tuple[int, str]:
    """Order of ruff's isort within a module: CONSTANTS, then Classes, then the rest."""
    if name.isupper() and len(name) > 1:
        return (0, name)
    return (1, name) if name[:1].isupper() else (2, name)


def _isort(names: list[str]) -> list[str]:
    return sorted(names, key=_isort_key)


def _pystr(s: str) -> str:
    """A Python string literal for ``s``, quoted as ruff format prefers.

    Double quotes, unless ``s`` has more double than single quotes (fewer escapes then).
    """
    q = "'" if s.count('"') > s.count("'") else '"'
    out = [q]
    for ch in s:
        if ch == "\\":
            out.append("\\\\")
        elif ch == q:
            out.append("\\" + q)
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif not ch.isprintable():
            out.append(f"\\u{ord(ch):04x}" if ord(ch) < 0x10000 else f"\\U{ord(ch):08x}")
        else:
            out.append(ch)
    out.append(q)
    return "".join(out)


def _docstring(indent: str, text: str) -> list[str]:
    """A docstring at ``indent``: one line if it fits, else wrapped paragraphs."""
    paragraphs = [_escape_doc(" ".join(p.split())) for p in text.split("\n\n") if p.strip()]
    paragraphs = paragraphs or [""]
    if len(paragraphs) == 1:
        one = f'{indent}"""{paragraphs[0]}"""'
        if len(one) <= LINE_LENGTH:
            return [one]
    width = LINE_LENGTH - len(indent)
    lines = _wrap_paragraphs(paragraphs, width)
    if len(lines) == 1:
        # ruff format joins a one-line docstring with its closing quotes: make it two lines.
        lines = _wrap_paragraphs(paragraphs, width - 3)
    out = [f'{indent}"""{lines[0]}']
    out += [f"{indent}{ln}" if ln else "" for ln in lines[1:]]
    out.append(f'{indent}"""')
    return out


def _escape_doc(text: str) -> str:
    """``text`` as the body of a ``\"\"\"`` docstring whose value is ``text`` again.

    Backslashes are doubled, every quote of a run of three or more and a final quote are
    escaped (so no comment can close the docstring early and turn into code), and characters
    a source file cannot hold or show (NUL, other controls, lone surrogates) become escapes.
    White space is left alone: the caller wraps it.
    """
    out: list[str] = []
    n = len(text)
    i = 0
    while i < n:
        ch = text[i]
        if ch == '"':
            j = i
            while j < n and text[j] == '"':
                j += 1
            run = j - i
            escape = run >= 3 or j == n
            out.append('\\"' * run if escape else '"' * run)
            i = j
            continue
        if ch == "\\":
            out.append("\\\\")
        elif ch.isspace() or ch.isprintable():
            out.append(ch)
        elif ord(ch) < 0x100:
            out.append(f"\\x{ord(ch):02x}")
        elif ord(ch) < 0x10000:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(f"\\U{ord(ch):08x}")
        i += 1
    return "".join(out)


def _comment_text(text: str) -> str:
    """``text`` for a ``#:`` comment: one line, unprintable characters as escapes."""
    return "".join(
        ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii")
        for ch in " ".join(text.split())
    )


def _wrap_paragraphs(paragraphs: list[str], width: int) -> list[str]:
    """Paragraphs wrapped to ``width``, blank lines between; room for the opening quotes."""
    lines: list[str] = []
    for i, p in enumerate(paragraphs):
        if i:
            lines.append("")
        first = 3 if i == 0 else 0
        wrapped = textwrap.wrap(
            "x" * first + p, width, break_long_words=False, break_on_hyphens=False
        )
        if first:
            wrapped[0] = wrapped[0][first:]
        lines += wrapped
    return lines


def _call(
    indent: str,
    lhs: str,
    func: str,
    args: list[str],
    text: str,
    kwargs: list[str] | None = None,
) -> list[str]:
    """``lhs = func(args..., "text", kwargs...)`` laid out the way ruff format does it."""
    parts = list(args)
    if text:
        parts.append(_pystr(text))
    parts += kwargs or []
    one = f"{indent}{lhs} = {func}({', '.join(parts)})"
    if len(one) <= LINE_LENGTH:
        return [one]
    inner = indent + _INDENT
    hugged = f"{inner}{', '.join(parts)}"
    if len(hugged) <= LINE_LENGTH:
        return [f"{indent}{lhs} = {func}(", hugged, f"{indent})"]
    out = [f"{indent}{lhs} = {func}("]
    for p in parts:
        if p[:1] in "'\"" and len(inner) + len(p) + 1 > LINE_LENGTH and p == _pystr(text):
            out += [f"{inner}{chunk}" for chunk in _split_string(text, LINE_LENGTH - len(inner))]
            out[-1] += ","
        else:
            out.append(f"{inner}{p},")
    out.append(f"{indent})")
    return out


def _split_string(text: str, width: int) -> list[str]:
    """``text`` as implicitly concatenated literals, each at most ``width`` characters."""
    words = text.split(" ")
    chunks: list[str] = []
    cur = ""
    for w in words:
        cand = f"{cur} {w}" if cur else w
        # Room for the trailing space every chunk but the last keeps, and the comma.
        if cur and len(_pystr(cand)) + 2 > width:
            chunks.append(cur + " ")
            cur = w
        else:
            cur = cand
    chunks.append(cur)
    return [_pystr(c) for c in chunks]
