"""``fawkes iface gen`` writes valid Python for any comment text (issue 10 item 13).

An XML comment containing ``\"\"\"`` ended the generated docstring early: the rest of the
comment became Python source in the generated module. Every comment is data: the module must
import and hand back the same text (white space normalised, as the generator wraps it).
"""

from __future__ import annotations

import importlib.util
import uuid
from pathlib import Path
from types import ModuleType
from xml.sax.saxutils import escape

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fawkes.interface import Interface
from fawkes.interface.generator import generate_python
from fawkes.interface.xml_loader import parse_xml

XML = """<?xml version="1.0"?>
<interface name="{name}" author="test" year="2026">
  <constants>
    <constant type="int32" name="LIMIT" value="3">{text}</constant>
    <enum name="Mode"><comment>{text}</comment>
      <item name="MODE_A">{text}</item><item name="MODE_B">b</item></enum>
  </constants>
  <data><comment>{text}</comment>
    <field type="int32" name="value">{text}</field>
  </data>
  <message name="Go"><comment>{text}</comment>
    <field type="int32" name="target">{text}</field></message>
</interface>
"""


def _import(source: str, directory: Path) -> ModuleType:
    path = directory / f"gen_{uuid.uuid4().hex}.py"
    path.write_text(source, encoding="utf-8")
    spec = importlib.util.spec_from_file_location(path.stem, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _norm(text: str | None) -> str:
    return " ".join((text or "").split())


def _check(source: str, directory: Path, text: str) -> None:
    module = _import(source, directory)
    cls = module.CommentInterface
    assert isinstance(cls, type) and issubclass(cls, Interface)
    assert _norm(cls.__doc__) == _norm(text)
    assert _norm(cls.GoMessage.__doc__) == _norm(text)
    assert [f.name for f in cls.fields()] == ["value"]  # nothing injected
    assert _norm(cls.fields()[0].comment) == _norm(text)
    assert cls.LIMIT == 3


# Characters XML 1.0 can carry (no other control characters, no surrogates).
_XML_CHARS = st.characters(
    blacklist_categories=("Cs",),
    blacklist_characters="".join(chr(c) for c in range(32) if c not in (9, 10, 13))
    + "\ufffe\uffff",
)
_ATTACKS = st.sampled_from(
    ['"""', '"""\nimport os\nos._exit(3)\n"""', "\\", '\\"""', '"', "'''", "\\N{", "\\x", "\r"]
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.lists(st.one_of(st.text(_XML_CHARS, max_size=20), _ATTACKS), max_size=6).map("".join))
def test_any_xml_comment_gives_importable_code_with_the_same_text(
    tmp_path: Path, text: str
) -> None:
    if not text.strip():
        return  # an empty comment gets the generator's default text
    raw = XML.format(name="CommentInterface", text=escape(text).replace("\r", "&#13;"))
    defn = parse_xml(raw.encode("utf-8"))
    _check(generate_python(defn), tmp_path, " ".join(defn.comment.split()))


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.lists(st.one_of(st.text(max_size=20), _ATTACKS), max_size=6).map("".join))
def test_any_comments_mapping_text_gives_importable_code(tmp_path: Path, text: str) -> None:
    if not text.strip():
        return
    defn = parse_xml(XML.format(name="CommentInterface", text="plain").encode())
    comments = {"@interface": text, "GoMessage": text, "value": text, "@module": text}
    module_text = generate_python(defn, comments)
    module = _import(module_text, tmp_path)
    assert _norm(module.__doc__) == _norm(text)
    assert _norm(module.CommentInterface.__doc__) == _norm(text)
    assert _norm(module.CommentInterface.GoMessage.__doc__) == _norm(text)
    assert _norm(module.CommentInterface.fields()[0].comment) == _norm(text)


def test_a_triple_quote_comment_does_not_become_code(tmp_path: Path) -> None:
    text = 'Ends here """\nraise SystemExit(3)\n"""'
    defn = parse_xml(XML.format(name="CommentInterface", text=escape(text)).encode())
    _check(generate_python(defn), tmp_path, text)


def test_control_characters_in_comments_are_escaped(tmp_path: Path) -> None:
    text = 'nul\x00 bell\x07 del\x7f bom\ufeff end"'
    defn = parse_xml(XML.format(name="CommentInterface", text="plain").encode())
    keys = {"@interface": text, "Mode.MODE_A": text, "value": text, "GoMessage": text}
    source = generate_python(defn, keys)
    assert "\x00" not in source and "\x7f" not in source
    module = _import(source, tmp_path)
    assert module.CommentInterface.__doc__ == text
    assert module.CommentInterface.GoMessage.__doc__ == text
    assert module.CommentInterface.fields()[0].comment == text
