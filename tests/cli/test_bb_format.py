"""Issue 17 item 15: ``bb watch``/``bb show`` print floats with the digits of the field's type."""

from __future__ import annotations

import struct

import pytest

from fawkes.cli.bb import _watch_line, format_number
from fawkes.cli.main import main


def f32(x: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", x))[0])


@pytest.mark.parametrize("x", [0.1, 1.0 / 3.0, 123456.789, -2.5e-7, 3.4e38])
def test_float32_values_print_shortest_and_read_back_exactly(x: float) -> None:
    v = f32(x)
    text = format_number(v, "float")
    assert f32(float(text)) == v
    assert len(text.replace("-", "").replace(".", "").split("e")[0]) <= 9  # float32 digits


def test_examples_of_each_type_and_precision() -> None:
    assert repr(f32(0.1)) == "0.10000000149011612"  # what was printed before
    assert format_number(f32(0.1), "float") == "0.1"
    assert format_number(0.1, "double") == "0.1"
    assert format_number(2.0 / 3.0, "double") == repr(2.0 / 3.0)
    assert format_number(f32(0.1), "float", precision=3) == "0.100"
    assert format_number([f32(0.1), f32(2.5)], "float") == "[0.1, 2.5]"
    assert format_number([1, 2], "int32") == "[1, 2]"
    assert format_number("x", "string") == '"x"'
    assert format_number(float("inf"), "float") == "inf"


def test_watch_line_uses_each_fields_type() -> None:
    data = {
        "timestamp": 0,
        "has_writer": True,
        "fields": [
            {"name": "a", "type": "float", "length": 1, "value": f32(0.1)},
            {"name": "b", "type": "double", "length": 1, "value": 0.25},
            {"name": "c", "type": "float", "length": 2, "value": [f32(0.2), f32(0.3)]},
            {"name": "n", "type": "int32", "length": 1, "value": 7},
        ],
    }
    assert _watch_line(data) == "-  a=0.1 b=0.25 c=[0.2, 0.3] n=7"
    assert _watch_line(data, 2) == "-  a=0.10 b=0.25 c=[0.20, 0.30] n=7"


def test_bad_precision_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bb", "watch", "TestInterface::A", "--precision", "40"]) == 1
    err = capsys.readouterr().err
    assert "--precision must be 0..17, got 40" in err
