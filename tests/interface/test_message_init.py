"""The generated message constructors (``install_init``) behave as the generic one.

Every message class of a finished interface gets an ``__init__`` made for its fields (one
keyword-only parameter each, a direct pack for scalar numbers). These tests hold it to the
generic :meth:`Message.__init__` it replaces: the same block for the same values, the same
errors for bad ones, the same identity fields, and the generic path where the generated one
does not apply.
"""

from __future__ import annotations

import math
import threading
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fawkes.interface import Interface, Message, load_xml
from fawkes.interface import field as ifield
from fawkes.interface import ref as iref
from fawkes.interface.codec import FieldCodec

from ._support import CORPUS_PARAMS, corpus_file


class InitInterface(Interface):
    """Fields of most kinds, and messages with none, one and several of them."""

    count: int = ifield("int32", "A count.")
    ratio: float = ifield("float", "A ratio.")
    name: str = ifield("string", "A name.", length=8)
    flag: bool = ifield("bool", "A flag.")
    big: int = ifield("uint64", "A big number.")
    pair: list[float] = ifield("double", "Two numbers.", length=2)

    class EmptyMessage(Message):
        """No fields."""

    class SetCountMessage(Message):
        count: int = iref()

    class SetAllMessage(Message):
        count: int = iref()
        ratio: float = iref()
        name: str = iref()
        flag: bool = iref()
        big: int = iref()
        pair: list[float] = iref()


def _generic(cls: type[Message], **values: Any) -> Message:
    """``cls(**values)`` through the generic ``Message.__init__``."""
    msg = cls.__new__(cls)
    Message.__init__(msg, **values)
    return msg


def _outcome(make: Any) -> tuple[str, Any]:
    try:
        msg = make()
    except (TypeError, ValueError) as e:
        return type(e).__name__, str(e)
    return "ok", (
        msg.to_bytes(),
        msg.id(),
        msg.enqueued(),
        msg.sender_id(),
        msg.source_id(),
        msg.hops(),
        msg.sender_thread_name(),
        msg._set_called,
    )


def _same(cls: type[Message], **values: Any) -> tuple[str, Any]:
    fast = _outcome(lambda: cls(**values))
    assert fast == _outcome(lambda: _generic(cls, **values)), values
    return fast


def test_every_message_class_gets_its_own_init() -> None:
    for mcls in InitInterface.message_types():
        assert "__init__" in vars(mcls), mcls
        assert vars(mcls)["__init__"] is not Message.__init__


def test_values_give_the_generic_block() -> None:
    m = InitInterface.SetAllMessage
    kind, _ = _same(m, count=-7, ratio=0.25, name="abc", flag=True, big=2**63, pair=[1.0, 2])
    assert kind == "ok"
    msg: Any = m(count=-7, ratio=0.25, name="abc", flag=True, big=2**63, pair=[1.0, 2])
    assert (msg.count, msg.ratio, msg.name, msg.flag, msg.big, msg.pair) == (
        -7,
        0.25,
        "abc",
        True,
        2**63,
        (1.0, 2.0),
    )
    assert _same(m)[0] == "ok"  # nothing given: all zero
    assert m().to_bytes() == bytes(m.data_size())


@pytest.mark.parametrize(
    "values",
    [
        {"nosuch": 1},
        {"count": 1, "nosuch": 1},
        {"count": "1"},
        {"count": 2**31},
        {"count": True},
        {"count": 1.0},
        {"ratio": "x"},
        {"ratio": 1e39},
        {"name": "far too long"},
        {"name": 5},
        {"flag": 2},
        {"big": -1},
        {"pair": [1.0]},
        {"pair": "ab"},
    ],
)
def test_bad_values_raise_what_the_generic_init_raises(values: dict[str, Any]) -> None:
    kind, _ = _same(InitInterface.SetAllMessage, **values)
    assert kind in ("TypeError", "ValueError")


def test_the_fast_path_only_takes_exact_types_in_range() -> None:
    """Values the scalar fast path must hand to the checking codec: same result as generic."""

    class Index:
        def __index__(self) -> int:
            return 3

    for v in (Index(), 2**31 - 1, -(2**31), math.nan, math.inf):
        field = "count" if not isinstance(v, float) else "ratio"
        _same(InitInterface.SetAllMessage, **{field: v})
    msg: Any = InitInterface.SetCountMessage(count=Index())
    assert msg.count == 3


def test_positional_arguments_and_unknown_fields_are_type_errors() -> None:
    with pytest.raises(TypeError):
        InitInterface.SetCountMessage(5)  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="EmptyMessage has no field 'count'"):
        InitInterface.EmptyMessage(count=1)
    with pytest.raises(TypeError, match="SetCountMessage has no field 'ratio'"):
        InitInterface.SetCountMessage(ratio=1.0)


def test_sender_thread_is_the_constructing_fawkes_thread() -> None:
    names: list[str] = []

    def run() -> None:
        names.append(InitInterface.SetCountMessage(count=1).sender_thread_name())

    t = threading.Thread(target=run)
    t.fawkes_thread_name = "FawkesWorker"  # type: ignore[attr-defined]  # what core.Thread sets
    t.start()
    t.join(5)
    assert names == ["FawkesWorker"]
    assert InitInterface.SetCountMessage().sender_thread_name() == "Unknown"


def test_a_subclass_takes_the_generic_init() -> None:
    class Sub(InitInterface.SetCountMessage):
        pass

    with pytest.raises(TypeError, match="not part of a finished interface class"):
        Sub(count=1)


def test_a_class_with_its_own_init_keeps_it() -> None:
    class OwnInit(Interface):
        value: int = ifield("int32", "A value.")

        class SetValueMessage(Message):
            value: int = iref()

            def __init__(self, **values: Any) -> None:
                super().__init__(**values)
                self._hops = 9

    msg = OwnInit.SetValueMessage(value=2)
    assert msg.hops() == 9
    assert msg.to_bytes() == _generic(OwnInit.SetValueMessage, value=2).to_bytes()


@settings(max_examples=200, deadline=None)
@given(
    count=st.integers(-(2**40), 2**40) | st.none(),
    ratio=st.floats(allow_nan=False, width=64) | st.none(),
    big=st.integers(-5, 2**65) | st.none(),
    flag=st.booleans() | st.integers(-1, 2) | st.none(),
)
def test_random_values_match_the_generic_init(
    count: int | None, ratio: float | None, big: int | None, flag: Any
) -> None:
    given_values = {"count": count, "ratio": ratio, "big": big, "flag": flag}
    values = {k: v for k, v in given_values.items() if v is not None}
    m = InitInterface.SetAllMessage
    bad = [
        k for k, v in values.items() if _outcome(lambda k=k, v=v: _generic(m, **{k: v}))[0] != "ok"
    ]
    if len(bad) <= 1:
        _same(m, **values)
    else:  # several bad values: the first in definition order is reported (documented)
        first = next(n for n in m._codecs if n in bad)
        assert _outcome(lambda: m(**values)) == _outcome(
            lambda: _generic(m, **{first: values[first]})
        )


def _sample(codec: FieldCodec) -> Any:
    """A valid, non-zero value for ``codec``'s field."""
    kind = codec.ftype.kind
    if codec.enum is not None:
        one: Any = list(codec.enum)[-1]
    elif kind == "string":
        return "x" * min(3, codec.length - 1)
    elif kind == "bool":
        one = True
    elif kind == "float":
        one = 1.5
    else:
        one = int(min(codec.ftype.max, 100))
    return [one] * codec.length if codec.is_array else one


@pytest.mark.parametrize("path", CORPUS_PARAMS)
def test_corpus_messages_match_the_generic_init(path: Path) -> None:
    cls = load_xml(path)
    for mcls in cls.message_types():
        values = {name: _sample(c) for name, c in mcls._codecs.items()}
        kind, _ = _same(mcls, **values)
        assert kind == "ok", (mcls, values)
        assert mcls(**values).to_dict() == _generic(mcls, **values).to_dict()


def test_corpus_test_interface_message_is_generated() -> None:
    cls: Any = load_xml(corpus_file("TestInterface"))
    assert "__init__" in vars(cls.SetTestIntMessage)
    assert cls.SetTestIntMessage(test_int=5).test_int == 5
