"""Property tests: hostile XML and hostile values never break the type system (SPEC §2).

(a) Corpus files mutated at random (truncated, bit-flipped, junk inserted, attribute values
swapped or replaced, lines dropped or doubled) either load or raise
:class:`InterfaceDefinitionError` -- never anything else -- and what loads has a consistent
layout. (b) Values of every Python type fed to every field of a few interfaces either raise
``TypeError``/``ValueError`` and leave the block unchanged, or read back as given.
"""

from __future__ import annotations

import ctypes
import math
import re
import struct
from decimal import Decimal
from enum import IntEnum
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fawkes.errors import InterfaceDefinitionError
from fawkes.interface import FieldInfo, Interface, Message, load_xml

from ._support import C_TYPES, CORPUS_FILES, corpus_file

FUZZ = settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

CORPUS_BYTES = [p.read_bytes() for p in CORPUS_FILES]
_ATTR_VALUE = re.compile(rb'="([^"]*)"')
INTERESTING = [
    b"", b"0", b"-1", b"1", b"2", b"abc", b"99999999999", b"0x10", b"1e9", b"1.5", b"string",
    b"int32", b"uint64", b"float", b"bool", b"byte", b"double", b"id", b"type", b"timestamp",
    b"msgq_x", b"_x_", b"mro", b"class", b"__init__", b"Message", b"&amp;", b"&#x41;",
    "é".encode(), b" ", b"TestEnum", b"TEST_ENUM_1", b"true", b"inf", b"nan",
]  # fmt: skip


# --------------------------------------------------------------------------- (a) XML


@st.composite
def mutated_xml(draw: st.DrawFn) -> bytes:
    raw = bytearray(draw(st.sampled_from(CORPUS_BYTES)))
    for op in draw(st.lists(st.integers(0, 6), min_size=1, max_size=4)):
        n = len(raw)
        if op == 0:  # truncate
            del raw[draw(st.integers(0, n)) :]
        elif op == 1 and n:  # flip one bit
            i = draw(st.integers(0, n - 1))
            raw[i] ^= 1 << draw(st.integers(0, 7))
        elif op == 2:  # insert junk
            i = draw(st.integers(0, n))
            raw[i:i] = draw(st.binary(min_size=1, max_size=12))
        elif op in (3, 4):
            spans = [m.span(1) for m in _ATTR_VALUE.finditer(bytes(raw))]
            if len(spans) < 2:
                continue
            if op == 3:  # swap two attribute values
                first, second = sorted(
                    draw(st.lists(st.sampled_from(spans), min_size=2, max_size=2))
                )
                if first == second or first[1] > second[0]:
                    continue
                a, b = bytes(raw[first[0] : first[1]]), bytes(raw[second[0] : second[1]])
                raw[second[0] : second[1]] = a
                raw[first[0] : first[1]] = b
            else:  # replace an attribute value
                s, e = draw(st.sampled_from(spans))
                raw[s:e] = draw(st.sampled_from(INTERESTING))
        else:  # drop or double a line
            lines = bytes(raw).split(b"\n")
            i = draw(st.integers(0, len(lines) - 1))
            if op == 5:
                del lines[i]
            else:
                lines.insert(i, lines[i])
            raw = bytearray(b"\n".join(lines))
    return bytes(raw)


def _c_size(fields: list[FieldInfo]) -> int:
    members: list[tuple[str, Any]] = [("_s", ctypes.c_int64), ("_u", ctypes.c_int64)]
    for f in fields:
        if f.type == "string":
            t: Any = ctypes.c_char * f.length
        else:
            t = C_TYPES.get(f.type, ctypes.c_int32) * f.length
        members.append((f.name, t))
    return ctypes.sizeof(type("S", (ctypes.Structure,), {"_fields_": members}))


def _check_loaded(cls: type[Interface]) -> None:
    assert cls.data_size() == _c_size(cls.fields())
    inst = cls()
    assert len(inst.to_bytes()) == cls.data_size()
    assert set(inst.to_dict()) == {f.name for f in cls.fields()}
    for mcls in cls.message_types():
        assert mcls.data_size() == _c_size(mcls.fields())
        assert len(mcls().to_bytes()) == mcls.data_size()


def _load_or_reject(raw: bytes) -> None:
    try:
        cls = load_xml(raw)
    except InterfaceDefinitionError as e:
        assert e.source == "<bytes>"
        assert e.problem and str(e).startswith("<bytes>")
        return
    _check_loaded(cls)


@FUZZ
@given(mutated_xml())
def test_mutated_corpus_xml(raw: bytes) -> None:
    _load_or_reject(raw)


@FUZZ
@given(st.binary(max_size=300))
def test_random_bytes(raw: bytes) -> None:
    _load_or_reject(raw)


@FUZZ
@given(
    st.sampled_from(CORPUS_BYTES),
    st.text(max_size=20),
    st.sampled_from([b'name="', b'type="', b'length="', b'value="', b"<ref>", b"<comment>"]),
)
def test_text_injected_at_markup(raw: bytes, text: str, marker: bytes) -> None:
    i = raw.find(marker)
    if i >= 0:
        j = i + len(marker)
        raw = raw[:j] + text.encode("utf-8", "surrogatepass") + raw[j:]
    _load_or_reject(raw)


# --------------------------------------------------------------------------- (b) values

VALUE_INTERFACES = [
    "TestInterface",
    "Position3DInterface",
    "MotorInterface",
    "NavigatorInterface",
    "JoystickInterface",
    "Roomba500Interface",
    "SkillerInterface",
]
CLASSES: dict[str, type[Interface]] = {n: load_xml(corpus_file(n)) for n in VALUE_INTERFACES}


class Idx:
    """Not an int, but usable as one (``__index__``)."""

    def __init__(self, v: int) -> None:
        self.v = v

    def __index__(self) -> int:
        return self.v

    def __repr__(self) -> str:
        return f"Idx({self.v})"


class Color(IntEnum):
    RED = 0
    BLUE = 7


SCALARS: st.SearchStrategy[Any] = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.integers(min_value=-(1 << 70), max_value=1 << 70),
    st.integers(min_value=-300, max_value=300),
    st.floats(),
    st.floats(width=32),
    st.text(max_size=40),
    st.binary(max_size=12),
    st.complex_numbers(max_magnitude=1e6),
    st.fractions(max_denominator=1000),
    st.decimals(),
    st.integers(min_value=-(1 << 65), max_value=1 << 65).map(Idx),
    st.sampled_from(list(Color)),
    st.builds(bytearray, st.binary(max_size=4)),
    st.just(object()),
)


def values_for(info: FieldInfo) -> st.SearchStrategy[Any]:
    n = info.length
    sizes = st.sampled_from([n, n, n, 0, max(0, n - 1), n + 1])
    seqs = sizes.flatmap(lambda k: st.lists(SCALARS, min_size=k, max_size=k))
    return st.one_of(
        SCALARS,
        seqs,
        seqs.map(tuple),
        st.binary(min_size=n, max_size=n),
        st.dictionaries(st.integers(), st.integers(), max_size=3),
    )


def _kind(cls: type[Interface] | type[Message], info: FieldInfo) -> str:
    if info.type in ("float", "double", "string", "bool"):
        return info.type
    if info.type in C_TYPES:
        return "int"
    return "enum"


def _f32(x: float) -> float:
    return float(struct.unpack("=f", struct.pack("=f", x))[0])


def _same(kind: str, given_: Any, got: Any) -> bool:
    if kind == "bool":
        return type(got) is bool and got == bool(given_)
    if kind in ("float", "double"):
        want = float(given_)
        if kind == "float":
            want = _f32(want)
        return type(got) is float and (got == want or (math.isnan(got) and math.isnan(want)))
    if kind == "string":
        return type(got) is str and got == given_
    return isinstance(got, int) and not isinstance(got, bool) and got == int(given_)


def _values_equal(a: Any, b: Any) -> bool:
    """Equality with NaN equal to NaN, element by element for tuples."""
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_values_equal(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b) and type(a) is type(b)


def _fields_and_targets(name: str) -> list[tuple[Any, FieldInfo]]:
    cls = CLASSES[name]
    out: list[tuple[Any, FieldInfo]] = [(cls, f) for f in cls.fields()]
    for mcls in cls.message_types():
        out += [(mcls, f) for f in mcls.fields()]
    return out


@pytest.mark.parametrize("name", VALUE_INTERFACES)
@FUZZ
@given(data=st.data())
def test_random_values(name: str, data: st.DataObject) -> None:
    targets = _fields_and_targets(name)
    objs: dict[Any, Any] = {}
    for _ in range(data.draw(st.integers(1, 6), label="sets")):
        owner, info = data.draw(st.sampled_from(targets), label="field")
        obj = objs.setdefault(owner, owner())
        value = data.draw(values_for(info), label="value")
        codec = owner.__dict__[info.name]
        before = obj.to_bytes()
        try:
            obj.set(info.name, value)
        except (TypeError, ValueError) as e:
            assert info.name in str(e)
            assert obj.to_bytes() == before
            continue
        after = obj.to_bytes()
        lo, hi = codec.offset, codec.offset + codec.size
        assert after[:lo] == before[:lo] and after[hi:] == before[hi:]
        kind = _kind(owner, info)
        got = obj.get(info.name)
        if kind != "string" and codec.is_array:
            assert type(got) is tuple
            items = list(value)
            assert len(got) == len(items) == info.length
            assert all(_same(kind, v, g) for v, g in zip(items, got, strict=True)), (value, got)
        else:
            assert _same(kind, value, got), (value, got)
        assert _values_equal(getattr(obj, info.name), got)  # attribute path agrees


@pytest.mark.parametrize("name", VALUE_INTERFACES)
@FUZZ
@given(data=st.data())
def test_random_elements(name: str, data: st.DataObject) -> None:
    targets = [(o, f) for o, f in _fields_and_targets(name) if f.type != "string"]
    owner, info = data.draw(st.sampled_from(targets), label="field")
    obj = owner()
    index = data.draw(st.one_of(st.integers(-2, info.length + 1), SCALARS), label="index")
    value = data.draw(SCALARS, label="value")
    before = obj.to_bytes()
    try:
        obj.set_element(info.name, index, value)
    except (TypeError, ValueError, IndexError):
        assert obj.to_bytes() == before
        return
    got = obj.get_element(info.name, index)
    assert _same(_kind(owner, info), value, got), (value, got)


@FUZZ
@given(st.sampled_from(VALUE_INTERFACES), st.data())
def test_decoded_values_can_be_stored_again(name: str, data: st.DataObject) -> None:
    cls = CLASSES[name]
    raw = data.draw(st.binary(min_size=cls.data_size(), max_size=cls.data_size()))
    t = cls()
    t.from_bytes(raw)
    u = cls()
    for f in cls.fields():
        v = t.get(f.name)
        if f.type == "string":
            # a foreign string may lack its NUL or hold bytes that decode to wider U+FFFD
            assert isinstance(v, str)
            if "\0" in v or len(v.encode("utf-8")) > f.length - 1:
                continue
        u.set(f.name, v)  # anything a block decodes to is a valid value again
        assert _values_equal(u.get(f.name), v)


@FUZZ
@given(st.sampled_from(VALUE_INTERFACES), st.data())
def test_random_blocks_decode_everywhere(name: str, data: st.DataObject) -> None:
    cls = CLASSES[name]
    raw = data.draw(st.binary(min_size=cls.data_size(), max_size=cls.data_size()))
    t = cls()
    t.from_bytes(raw)
    assert t.to_bytes() == raw
    values = t.to_dict()
    assert list(values) == [f.name for f in cls.fields()]
    for mcls in cls.message_types():
        m = mcls()
        mraw = data.draw(st.binary(min_size=mcls.data_size(), max_size=mcls.data_size()))
        m.from_bytes(mraw)
        assert m.clone().to_bytes() == mraw
        assert list(m.to_dict()) == [f.name for f in mcls.fields()]


def test_decimal_specials_are_handled() -> None:
    t: Any = CLASSES["Position3DInterface"]()
    with pytest.raises(TypeError):
        t.set_element("translation", 0, Decimal("sNaN"))
    t.set_element("translation", 0, Decimal("NaN"))
    assert math.isnan(t.translation[0])
