"""Payload codecs against every recorded frame (PROTOCOL-NOTES §2-§7).

Each recorded payload decodes, and encoding the decoded object gives the recorded bytes back.
The one exception: the elements of a config ``LIST`` carry uninitialised heap bytes in the
``reserved`` half of each string header (C++ ``malloc``s them), which fawkes-py writes as
zeros; there the re-encoded list must decode to the same values.
"""

from __future__ import annotations

import uuid

import pytest

from fawkes.logging import LogLevel
from fawkes.netcomm import EmptyMessage, Frame, decode_frame, is_known
from fawkes.netcomm.bb_messages import (
    InterfaceInfoEntry,
    InterfaceListMessage,
    InterfaceMessageMessage,
    OpenMessage,
    OpenSuccessMessage,
)
from fawkes.netcomm.config_messages import (
    ConfigDescriptorMessage,
    ConfigListMessage,
    ConfigValueMessage,
    check_representable,
)
from fawkes.netcomm.log_messages import LogMessage, level_from_wire, level_to_wire
from fawkes.netcomm.plugin_messages import (
    PluginAvailListMessage,
    PluginListMessage,
    PluginNameMessage,
)

from ._recordings import SCENARIOS, load, require_recordings

require_recordings()

TEST_HASH = bytes.fromhex("e4e201a9c8878d3da3abc9cdf30f5a33")


def _decode(scenario: str, index: int) -> object:
    f = load(scenario)[index]
    return decode_frame(Frame(f.cid, f.msgid, f.payload))


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_recorded_payload_round_trips(scenario: str) -> None:
    for f in load(scenario):
        msg = decode_frame(Frame(f.cid, f.msgid, f.payload))
        if msg is None:
            # Only the crafted blackboard message id 99 (bb_errors.json[24]) is unknown.
            assert (scenario, f.index) == ("bb_errors", 24)
            assert not is_known(f.cid, f.msgid)
            continue
        if isinstance(msg, EmptyMessage):
            encoded = b""
        elif isinstance(msg, ConfigValueMessage):
            encoded = msg.encode(string_nul=f.dir == "s2c")  # ffconfig sends no NUL
        else:
            encoded = msg.encode()  # type: ignore[attr-defined]
        if isinstance(msg, ConfigListMessage):
            assert ConfigListMessage.decode(encoded) == msg
            assert len(encoded) == len(f.payload)
        else:
            assert encoded == f.payload, f"{scenario}[{f.index}] {f.note}"


def test_plugin_payloads_present_the_recorded_values() -> None:
    assert _decode("plugins", 5) == PluginNameMessage("example")
    assert _decode("plugins", 1) == PluginListMessage(())
    assert _decode("plugins", 11) == PluginListMessage(("example",))
    avail = _decode("plugins", 3)
    assert isinstance(avail, PluginAvailListMessage)
    assert len(avail.entries) == 7
    assert avail.entries[0] == ("ballposlog", "Example that logs ball position")
    assert ("example", "Example plugin demonstrating Fawkes basics") in avail.entries


def test_blackboard_payloads_present_the_recorded_values() -> None:
    op = _decode("bb_rw", 2)
    assert op == OpenMessage("TestInterface", "Wire", TEST_HASH)
    succ = _decode("bb_rw", 21)
    assert isinstance(succ, OpenSuccessMessage)
    assert succ.serial == uuid.UUID("5cb80348-8ee2-451b-a4bf-b1d035a66354")
    assert (succ.has_writer, succ.num_readers, len(succ.data)) == (True, 1, 64)
    assert succ.data[25:31] == b"wire-3"
    msg = _decode("bb_rw", 33)
    assert isinstance(msg, InterfaceMessageMessage)
    assert msg.serial == uuid.UUID("ca90478d-75c9-45c0-b23f-66ae1cafc8a1")
    assert msg.source == uuid.UUID("5cb80348-8ee2-451b-a4bf-b1d035a66354")
    assert (msg.msg_type, msg.msgid, msg.hops) == ("SetTestIntMessage", 1, 0)
    assert int.from_bytes(msg.data[16:20], "little") == 42
    lst = _decode("bb_rw", 18)
    assert isinstance(lst, InterfaceListMessage)
    wire = lst.entries[1]
    assert wire == InterfaceInfoEntry(
        "TestInterface", "Wire", TEST_HASH, wire.mem_serial, True, 0, 1797267497, 420003
    )
    assert _decode("bb_list", 7) == InterfaceListMessage(())
    errs = _decode("bb_errors", 26)
    assert isinstance(errs, InterfaceListMessage)
    assert [e.mem_serial for e in errs.entries] == [1, 2, 3]


def test_config_payloads_present_the_recorded_values() -> None:
    def value(i: int) -> object:
        m = _decode("config", i)
        assert isinstance(m, ConfigValueMessage)
        return m.value

    assert value(1) == 2097152
    assert value(3) == -1
    assert value(5) == pytest.approx(0.05)
    assert value(7) is True
    assert value(9) == "fawkes-robot"
    assert value(11) == ("@BASEDIR@/src/clips-agents", "@BASEDIR@/testagent")
    assert len(value(13)) == 9  # type: ignore[arg-type]
    assert _decode("config", 15) == ConfigDescriptorMessage("/wiretest/does/not/exist")
    big = _decode("config", 17)
    assert isinstance(big, ConfigListMessage)
    assert len(big.entries) == 1146
    empty = [e for e in big.entries if e.path == "/gazsim/comm/addresses"]
    assert empty and empty[0].is_list and empty[0].value == ()
    assert _decode("config", 45) == ConfigValueMessage("/wiretest/string", "string", "hello wire")


def test_logger_payloads_present_the_recorded_values() -> None:
    info = _decode("logger", 2)
    assert info == LogMessage(
        1, False, 1797267294, 661469, "PluginNetworkHandler", "Loading plugin ballposlog"
    )
    exc = _decode("logger", 16)
    assert isinstance(exc, LogMessage)
    assert exc.exception and exc.level == 4 and exc.log_level() is LogLevel.ERROR
    assert level_to_wire(LogLevel.WARN) == 2
    assert level_from_wire(3) is LogLevel.WARN


def test_unrepresentable_config_values_are_named() -> None:
    assert check_representable("uint", 2**32) is not None
    assert check_representable("int", -(2**31) - 1) is not None
    assert check_representable("int[]", []) is None
    assert check_representable("float", 1e300) is not None
    with pytest.raises(ValueError, match="32 bits"):
        ConfigValueMessage("/a", "uint", 2**40).encode()


def test_names_longer_than_their_field_cannot_be_encoded() -> None:
    with pytest.raises(ValueError):
        PluginNameMessage("x" * 32).encode()
    with pytest.raises(ValueError):
        OpenMessage("T" * 49, "id", TEST_HASH).encode()
    # a name filling the whole field goes without terminator (C++ reads SIZE chars)
    full = OpenMessage("T" * 48, "i" * 64, TEST_HASH)
    assert OpenMessage.decode(full.encode()) == full


@pytest.mark.parametrize(
    "cls_payload",
    [
        (OpenSuccessMessage.decode, bytes(24 + 3)),
        (InterfaceMessageMessage.decode, bytes(107)),
        (ConfigListMessage.decode, bytes.fromhex("0000000500000001")),
        (LogMessage.decode, bytes(16) + b"comp"),
    ],
)
def test_inconsistent_payloads_are_value_errors(cls_payload: tuple[object, bytes]) -> None:
    fn, payload = cls_payload
    with pytest.raises(ValueError):
        fn(payload)  # type: ignore[operator]
