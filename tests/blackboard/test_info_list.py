"""Listing, names, type lookup, versions, destruction and open_multiple_for_reading
(SPEC §3)."""

from __future__ import annotations

import dataclasses

import pytest

from _shared import INTERFACES, require_interfaces
from fawkes.clock import Time
from fawkes.errors import (
    InterfaceNotFoundError,
    InterfaceVersionMismatchError,
    WriterActiveError,
)
from fawkes.interface import load_xml, registry

CORPUS = INTERFACES

# --------------------------------------------------------------------------- InterfaceInfo


def test_list_all_gives_interface_info_fields(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A", owner="W")
    bb.open_for_reading(test_cls, "A", owner="R1")
    bb.open_for_reading(test_cls, "A", owner="R2")
    w.test_int = 1
    w.write()
    [info] = bb.list_all()
    assert type(info).__name__ == "InterfaceInfo"
    assert info.type == "TestInterface"
    assert info.id == "A"
    assert info.uid == "TestInterface::A"
    assert info.hash == test_cls.hash()
    assert isinstance(info.hash, bytes) and len(info.hash) == 16
    assert info.hash_printable == test_cls.hash_printable()
    assert info.mem_serial == w.mem_serial()
    assert info.has_writer is True
    assert info.num_readers == 2
    assert info.writer == "W"
    assert isinstance(info.readers, tuple)
    assert sorted(info.readers) == ["R1", "R2"]
    assert isinstance(info.timestamp, Time)
    assert info.timestamp == w.timestamp()


def test_interface_info_without_writer(bb, test_cls) -> None:
    bb.open_for_reading(test_cls, "A", owner="R")
    [info] = bb.list_all()
    assert info.has_writer is False
    assert info.writer == ""
    assert info.readers == ("R",)
    assert info.num_readers == 1
    assert info.timestamp == Time(0, 0)


def test_interface_info_is_frozen(bb, test_cls) -> None:
    bb.open_for_reading(test_cls, "A")
    [info] = bb.list_all()
    with pytest.raises((AttributeError, TypeError, dataclasses.FrozenInstanceError)):
        info.num_readers = 5
    assert bb.list_all()[0].num_readers == 1


def test_interface_info_is_a_snapshot(bb, test_cls) -> None:
    r = bb.open_for_reading(test_cls, "A")
    [before] = bb.list_all()
    bb.open_for_writing(test_cls, "A", owner="W")
    assert before.has_writer is False and before.num_readers == 1
    r.close()
    [after] = bb.list_all()
    assert after.has_writer is True and after.num_readers == 0


def test_list_all_sorted_by_uid(bb, test_cls, pos_cls) -> None:
    bb.open_for_reading(test_cls, "b")
    bb.open_for_writing(pos_cls, "Z")
    bb.open_for_reading(test_cls, "A")
    bb.open_for_writing(pos_cls, "A")
    bb.open_for_reading(test_cls, "B")
    uids = [i.uid for i in bb.list_all()]
    assert uids == sorted(uids)
    assert set(uids) == {
        "TestInterface::b",
        "TestInterface::A",
        "TestInterface::B",
        "Position3DInterface::Z",
        "Position3DInterface::A",
    }


def test_list_order_is_kept_through_creation_and_destruction(bb, test_cls) -> None:
    # The sorted order is maintained incrementally: create out of order, destroy some in
    # the middle, create again; every listing must equal a fresh sort.
    ids = [f"x{(i * 37) % 101:03d}" for i in range(101)]
    opened = {ident: bb.open_for_reading(test_cls, ident) for ident in ids}
    for ident in ids[::3]:
        opened.pop(ident).close()
    for ident in ("x000", "a", "zz", "x050"):
        if ident not in opened:
            opened[ident] = bb.open_for_reading(test_cls, ident)
    expected = sorted(f"TestInterface::{ident}" for ident in opened)
    assert _uids(bb.list_all()) == expected
    assert _uids(bb.list("Test*", "*")) == expected
    assert _uids(bb.list("TestInterface", "x05?")) == [u for u in expected if u[-4:-1] == "x05"]


def test_list_patterns_agree_with_fnmatchcase(bb, test_cls, pos_cls) -> None:
    from fnmatch import fnmatchcase

    for ident in ("A", "a", "B1", "x_y", "x-y", "a.b", "Pose", "1/2", "x y"):
        bb.open_for_reading(test_cls, ident)
        bb.open_for_reading(pos_cls, ident)
    infos = bb.list_all()
    patterns = ("*", "A", "a", "x?y", "x[_-]y", "x*y", "?", "??", "[!A]", "*.*", "1/?", "[", "x y")
    for tp in ("*", "TestInterface", "Pos*", "*Interface", "T?st*", "[PT]*", "Nope"):
        for ip in patterns:
            want = [i.uid for i in infos if fnmatchcase(i.type, tp) and fnmatchcase(i.id, ip)]
            assert _uids(bb.list(tp, ip)) == want, (tp, ip)


def test_interface_info_is_a_named_record(bb, test_cls) -> None:
    # Built by keyword like the frozen record the SPEC names; equal by value.
    w = bb.open_for_writing(test_cls, "A", owner="W")
    [info] = bb.list_all()
    again = type(info)(
        type="TestInterface",
        id="A",
        uid="TestInterface::A",
        hash=test_cls.hash(),
        hash_printable=test_cls.hash_printable(),
        mem_serial=w.mem_serial(),
        has_writer=True,
        num_readers=0,
        writer="W",
        readers=(),
        timestamp=Time(0, 0),
    )
    assert again == info and hash(again) == hash(info)
    assert bb.list_all()[0] is info  # nothing changed: the cached record is handed out
    w.test_int = 3
    w.write()
    [after] = bb.list_all()
    assert after is not info and after.timestamp == w.timestamp() and info.timestamp == Time(0, 0)


def test_list_all_empty_blackboard(bb) -> None:
    assert bb.list_all() == []


# --------------------------------------------------------------------------- list patterns


@pytest.fixture
def populated(bb, test_cls, pos_cls):
    for ident in ("A", "B", "C1", "C2", "Laser/front"):
        bb.open_for_reading(test_cls, ident)
    for ident in ("A", "Pose"):
        bb.open_for_writing(pos_cls, ident)
    return bb


def _uids(infos) -> list[str]:
    return [i.uid for i in infos]


def test_list_star_matches_everything_sorted(populated) -> None:
    uids = _uids(populated.list("*", "*"))
    assert uids == _uids(populated.list_all())
    assert len(uids) == 7
    assert uids == sorted(uids)


def test_list_star_in_type_pattern(populated) -> None:
    assert _uids(populated.list("Test*", "*")) == [
        "TestInterface::A",
        "TestInterface::B",
        "TestInterface::C1",
        "TestInterface::C2",
        "TestInterface::Laser/front",
    ]
    assert _uids(populated.list("*3D*", "*")) == [
        "Position3DInterface::A",
        "Position3DInterface::Pose",
    ]


def test_list_star_in_id_pattern(populated) -> None:
    assert _uids(populated.list("TestInterface", "C*")) == [
        "TestInterface::C1",
        "TestInterface::C2",
    ]
    assert _uids(populated.list("*", "A")) == ["Position3DInterface::A", "TestInterface::A"]
    assert _uids(populated.list("*", "Laser/*")) == ["TestInterface::Laser/front"]


def test_list_question_mark_matches_one_char(populated) -> None:
    assert _uids(populated.list("TestInterface", "C?")) == [
        "TestInterface::C1",
        "TestInterface::C2",
    ]
    assert _uids(populated.list("TestInterface", "?")) == ["TestInterface::A", "TestInterface::B"]
    assert _uids(populated.list("TestInterfac?", "??")) == [
        "TestInterface::C1",
        "TestInterface::C2",
    ]


def test_list_brackets_match_char_sets(populated) -> None:
    assert _uids(populated.list("TestInterface", "[AC]*")) == [
        "TestInterface::A",
        "TestInterface::C1",
        "TestInterface::C2",
    ]
    assert _uids(populated.list("TestInterface", "C[!1]")) == ["TestInterface::C2"]
    assert _uids(populated.list("[PT]*", "[A-B]")) == [
        "Position3DInterface::A",
        "TestInterface::A",
        "TestInterface::B",
    ]


def test_list_patterns_match_whole_names(populated) -> None:
    assert _uids(populated.list("Test", "*")) == []
    assert _uids(populated.list("TestInterface", "C")) == []
    assert _uids(populated.list("NoSuch*", "*")) == []


def test_list_both_patterns_must_match(populated) -> None:
    assert _uids(populated.list("Position3DInterface", "[BC]*")) == []
    assert _uids(populated.list("Position3DInterface", "P*")) == ["Position3DInterface::Pose"]


# --------------------------------------------------------------------------- names


def _renamed_cls(name: str):
    require_interfaces()
    xml = (CORPUS / "TestInterface.xml").read_bytes()
    return load_xml(xml.replace(b'name="TestInterface"', f'name="{name}"'.encode()))


def test_type_name_of_maximal_length_works(bb) -> None:
    name = "T" * 47 + "9"
    cls = _renamed_cls(name)
    assert len(cls.type_name()) == 48
    w = bb.open_for_writing(cls, "A")
    w.test_int = 3
    w.write()
    r = bb.open_for_reading(cls, "A")
    assert r.test_int == 3
    assert _uids(bb.list_all()) == [f"{name}::A"]
    assert _uids(bb.list(name, "*")) == [f"{name}::A"]


def test_type_name_string_of_maximal_length_works(bb) -> None:
    name = "M" * 48
    cls = _renamed_cls(name)
    registry.register(cls, replace=True)
    try:
        r = bb.open_for_reading(name, "A")
        assert isinstance(r, cls)
    finally:
        registry.unregister(name)


def test_id_of_maximal_length_works(bb, test_cls) -> None:
    ident = "i" * 63 + "9"
    w = bb.open_for_writing(test_cls, ident)
    r = bb.open_for_reading(test_cls, ident)
    assert r.id() == ident and w.uid() == f"TestInterface::{ident}"
    assert _uids(bb.list("TestInterface", ident)) == [f"TestInterface::{ident}"]


def test_id_with_every_allowed_char_works(bb, test_cls) -> None:
    ident = "Az09 _/.-"
    w = bb.open_for_writing(test_cls, ident)
    assert w.id() == ident
    assert [i.id for i in bb.list_all()] == [ident]


@pytest.mark.parametrize(
    "bad", ["", "i" * 65, "a:b", "a*b", "a?b", "tab\there", "new\nline", "ümlaut", "a\\b", "a,b"]
)
def test_invalid_id_raises_value_error(bb, test_cls, bad: str) -> None:
    with pytest.raises(ValueError):
        bb.open_for_writing(test_cls, bad)
    with pytest.raises(ValueError):
        bb.open_for_reading(test_cls, bad)
    assert bb.list_all() == []


# --------------------------------------------------------------------------- type lookup


def test_unknown_type_name_raises_interface_not_found(bb) -> None:
    with pytest.raises(InterfaceNotFoundError):
        bb.open_for_writing("NoSuchBlackboardTestInterface", "A")
    with pytest.raises(InterfaceNotFoundError):
        bb.open_for_reading("NoSuchBlackboardTestInterface", "A")
    assert bb.list_all() == []


def test_type_name_string_resolves_registered_class(bb, small_cls, registered) -> None:
    w = bb.open_for_writing("SmallInterface", "S")
    assert isinstance(w, small_cls)
    w.value = 4
    w.write()
    r = bb.open_for_reading(small_cls, "S")
    assert r.value == 4


# --------------------------------------------------------------------------- versions


def test_version_mismatch_for_writer(bb, test_cls, test_v2_cls) -> None:
    assert test_cls.type_name() == test_v2_cls.type_name()
    assert test_cls.hash() != test_v2_cls.hash()
    bb.open_for_reading(test_cls, "A")
    with pytest.raises(InterfaceVersionMismatchError):
        bb.open_for_writing(test_v2_cls, "A")
    [info] = bb.list_all()
    assert info.has_writer is False and info.hash == test_cls.hash()


def test_version_mismatch_for_reader(bb, test_cls, test_v2_cls) -> None:
    bb.open_for_writing(test_cls, "A")
    with pytest.raises(InterfaceVersionMismatchError):
        bb.open_for_reading(test_v2_cls, "A")
    [info] = bb.list_all()
    assert info.num_readers == 0 and info.hash == test_cls.hash()


def test_version_mismatch_reader_before_reader(bb, test_cls, test_v2_cls) -> None:
    bb.open_for_reading(test_v2_cls, "A")
    with pytest.raises(InterfaceVersionMismatchError):
        bb.open_for_reading(test_cls, "A")
    assert bb.list_all()[0].hash == test_v2_cls.hash()


def test_version_mismatch_by_type_name_string(bb, test_cls, test_v2_cls, registered) -> None:
    bb.open_for_writing(test_v2_cls, "A")
    with pytest.raises(InterfaceVersionMismatchError):
        bb.open_for_reading("TestInterface", "A")  # registered: the corpus class


def test_other_version_fine_for_other_id_and_after_destruction(bb, test_cls, test_v2_cls) -> None:
    a = bb.open_for_writing(test_cls, "A")
    b = bb.open_for_writing(test_v2_cls, "B")
    assert isinstance(b, test_v2_cls)
    a.close()
    a2 = bb.open_for_writing(test_v2_cls, "A")
    assert isinstance(a2, test_v2_cls)
    assert bb.list("TestInterface", "A")[0].hash == test_v2_cls.hash()


# --------------------------------------------------------------------------- destruction


def test_destroyed_when_last_instance_closes(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    r = bb.open_for_reading(test_cls, "A")
    w.test_int = 9
    w.write()
    w.close()
    assert _uids(bb.list_all()) == ["TestInterface::A"]
    r.close()
    assert bb.list_all() == []
    r2 = bb.open_for_reading(test_cls, "A")
    assert r2.test_int == 0
    assert r2.to_bytes() == bytes(test_cls.data_size())
    assert r2.timestamp() == Time(0, 0)


def test_writer_allowed_again_after_destruction(bb, test_cls) -> None:
    bb.open_for_writing(test_cls, "A").close()
    w = bb.open_for_writing(test_cls, "A")
    with pytest.raises(WriterActiveError):
        bb.open_for_writing(test_cls, "A")
    assert w.is_valid()


# --------------------------------------------------------------------------- open_multiple


def test_open_multiple_for_reading_opens_one_reader_per_match(bb, test_cls, pos_cls) -> None:
    bb.open_for_writing(test_cls, "A")
    bb.open_for_writing(test_cls, "B")
    bb.open_for_reading(test_cls, "C")
    bb.open_for_writing(pos_cls, "A")
    readers = bb.open_multiple_for_reading("TestInterface", "*", owner="Multi")
    assert sorted(r.uid() for r in readers) == [
        "TestInterface::A",
        "TestInterface::B",
        "TestInterface::C",
    ]
    for r in readers:
        assert isinstance(r, test_cls)
        assert not r.is_writer() and r.is_valid()
        assert r.owner() == "Multi"
    assert {i.uid: i.num_readers for i in bb.list_all()} == {
        "Position3DInterface::A": 0,
        "TestInterface::A": 1,
        "TestInterface::B": 1,
        "TestInterface::C": 2,
    }


def test_open_multiple_for_reading_default_id_pattern(bb, test_cls, pos_cls) -> None:
    bb.open_for_writing(test_cls, "A")
    bb.open_for_writing(pos_cls, "A")
    readers = bb.open_multiple_for_reading("*")
    assert sorted(r.uid() for r in readers) == ["Position3DInterface::A", "TestInterface::A"]


def test_open_multiple_for_reading_glob_patterns(bb, test_cls, pos_cls) -> None:
    for ident in ("A1", "A2", "B1"):
        bb.open_for_writing(test_cls, ident)
    bb.open_for_writing(pos_cls, "A1")
    readers = bb.open_multiple_for_reading("T*", "A?")
    assert sorted(r.uid() for r in readers) == ["TestInterface::A1", "TestInterface::A2"]
    readers = bb.open_multiple_for_reading("[PT]*", "[!B]1")
    assert sorted(r.uid() for r in readers) == ["Position3DInterface::A1", "TestInterface::A1"]


def test_open_multiple_for_reading_opens_only_existing(bb, test_cls) -> None:
    assert bb.open_multiple_for_reading("TestInterface", "A") == []
    assert bb.list_all() == []
    bb.open_for_writing(test_cls, "A")
    assert bb.open_multiple_for_reading("TestInterface", "Z*") == []
    assert _uids(bb.list_all()) == ["TestInterface::A"]


def test_open_multiple_for_reading_readers_see_data(bb, test_cls) -> None:
    w = bb.open_for_writing(test_cls, "A")
    w.test_int = 17
    w.write()
    [r] = bb.open_multiple_for_reading("TestInterface", "A")
    assert r.test_int == 17
    w.test_int = 18
    w.write()
    r.read()
    assert r.test_int == 18


def test_open_multiple_for_reading_is_all_or_nothing(bb, test_cls, monkeypatch) -> None:
    for ident in ("A", "B", "C"):
        bb.open_for_writing(test_cls, ident)
    from fawkes.interface.binding import InstanceBinding

    original = InstanceBinding.open.__func__

    def failing_open(cls, iface, mediator, ident, writer, owner, serial=None):
        if ident == "B" and not writer:
            raise RuntimeError("opening TestInterface::B fails on purpose")
        return original(cls, iface, mediator, ident, writer, owner, serial)

    monkeypatch.setattr(InstanceBinding, "open", classmethod(failing_open))
    with pytest.raises(RuntimeError):
        bb.open_multiple_for_reading("TestInterface", "*")
    monkeypatch.undo()
    assert {i.uid: i.num_readers for i in bb.list_all()} == {
        "TestInterface::A": 0,
        "TestInterface::B": 0,
        "TestInterface::C": 0,
    }


def test_open_close_churn_without_listing_keeps_no_destroyed_record(bb, test_cls) -> None:
    # Creations between listings are remembered for the next listing; churn without any
    # listing must not keep the records of destroyed interfaces alive without bound.
    keep = bb.open_for_reading(test_cls, "keep")
    for i in range(500):
        bb.open_for_reading(test_cls, f"tmp{i % 7}").close()
    assert len(bb._added) <= 2 * 1 + 64 + 1
    assert _uids(bb.list_all()) == ["TestInterface::keep"]
    keep.close()
    bb.open_for_reading(test_cls, "again")
    assert _uids(bb.list_all()) == ["TestInterface::again"]


def test_interface_info_serialises_by_field_name(bb, test_cls) -> None:
    # The generic JSON helpers of the control protocol and the web view give an object.
    from fawkes.control.protocol import jsonable
    from fawkes.webview._plain import plain

    bb.open_for_writing(test_cls, "A", owner="W")
    [info] = bb.list_all()
    for as_json in (jsonable(info), plain(info)):
        assert isinstance(as_json, dict)
        assert as_json["uid"] == "TestInterface::A" and as_json["writer"] == "W"
        assert as_json["readers"] == [] and as_json["timestamp"] == 0.0
