"""The wire format: round trips, rejection of malformed input, and fuzzing of every decoder.

Decoders may only raise ``NetworkError`` (or ``ValueError`` for text specs) on bad input; the
receiving sides (hub and remote blackboard) log and drop what they cannot decode and keep
working.
"""

from __future__ import annotations

import logging
import struct
import time
import uuid
from collections.abc import Iterator

import pytest
import zenoh
from hypothesis import given, settings
from hypothesis import strategies as st

from fawkes.app import Application
from fawkes.errors import NetworkError
from fawkes.interfaces import TestInterface as TI
from fawkes.net import RemoteBlackBoard, parse_remote
from fawkes.net.frames import (
    MAX_FRAME_SIZE,
    MAX_JSON_SIZE,
    MESSAGE_ID,
    MESSAGE_ID_OFFSET,
    ZERO_SERIAL,
    DataMatcher,
    decode_data,
    decode_json,
    decode_message,
    encode_data,
    encode_json,
    encode_message,
    message_parts,
)
from fawkes.net.hub import local_endpoint
from fawkes.net.keys import Keys, decode_id, encode_id
from fawkes.net.session import close_session, open_session, zenoh_config

from ._support import endpoint, served_app, wait_until

SERIAL = uuid.UUID(int=0x1234)
HASH = bytes(range(16))


def _data_frame(block: bytes = bytes(64), **kw: object) -> bytes:
    return encode_data("TestInterface", "A b/c", HASH, SERIAL, block, **kw)  # type: ignore[arg-type]


def _msg_frame(block: bytes = bytes(24)) -> bytes:
    return encode_message(
        "TestInterface",
        "A",
        HASH,
        "SetTestIntMessage",
        SERIAL,
        SERIAL,
        uuid.UUID(int=7),
        3,
        1,
        "Thread ä",
        block,
    )


# ====================================================================== round trips


def test_data_frame_round_trip() -> None:
    block = bytes(range(64))
    f = decode_data(_data_frame(block, changed=False))
    assert (f.type_name, f.id, f.hash, f.serial, f.changed) == (
        "TestInterface",
        "A b/c",
        HASH,
        SERIAL,
        False,
    )
    assert bytes(f.block) == block
    assert decode_data(_data_frame()).changed is True


def test_data_frame_header_is_44_bytes_little_endian() -> None:
    raw = _data_frame(bytes(64))
    assert raw[:4] == b"FK\x01\x01"
    assert raw[5] == len("TestInterface") and raw[6] == len("A b/c")
    assert raw[8:24] == HASH and raw[24:40] == SERIAL.bytes
    assert struct.unpack_from("<I", raw, 40)[0] == 64
    assert len(raw) == 44 + len("TestInterface") + len("A b/c") + 64


def test_message_frame_round_trip() -> None:
    block = bytes(range(24))
    f = decode_message(_msg_frame(block))
    assert f.type_name == "TestInterface" and f.id == "A" and f.hash == HASH
    assert f.message_type == "SetTestIntMessage" and f.msgid == 3 and f.hops == 1
    assert f.target == SERIAL and f.sender == SERIAL and f.source == uuid.UUID(int=7)
    assert f.sender_thread == "Thread ä" and bytes(f.block) == block


@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, 0xFFFFFFFF),
    st.integers(-5, 300),
    st.text(max_size=300),
    st.binary(min_size=16, max_size=80),
    st.sampled_from([None, SERIAL, uuid.UUID(int=9)]),
)
def test_message_parts_join_to_the_encoded_frame(
    msgid: int, hops: int, thread: str, block: bytes, source: uuid.UUID | None
) -> None:
    """What senders cache (everything but id and block) joins to exactly encode_message."""
    args = ("TestInterface", "A b/c", HASH, "SetTestIntMessage", uuid.UUID(int=5), SERIAL)
    head, tail = message_parts(*args, source, hops, thread, len(block))
    frame = encode_message(*args, source, msgid, hops, thread, block)
    assert len(head) == MESSAGE_ID_OFFSET
    assert b"".join((head, MESSAGE_ID.pack(msgid), tail, block)) == frame
    f = decode_message(frame)
    assert f.msgid == msgid and bytes(f.block) == block


def test_json_round_trip_and_rejections() -> None:
    assert decode_json(encode_json({"a": [1, "x"]})) == {"a": [1, "x"]}
    for bad in (None, b"\xff", b"[1]", b"{", b"1"):
        with pytest.raises(NetworkError):
            decode_json(bad)
    with pytest.raises(NetworkError, match="oversized"):
        decode_json(b" " * (MAX_JSON_SIZE + 1))
    with pytest.raises(NetworkError):
        decode_json(b"[" * 100_000 + b"]" * 100_000)


def test_ids_are_encoded_into_one_key_chunk() -> None:
    for ident in ("A", "/tf/base_link", "a b", "x.y-z_1", "%", "."):
        chunk = encode_id(ident)
        assert "/" not in chunk and " " not in chunk
        assert decode_id(chunk) == ident
        zenoh.KeyExpr(f"fawkes/i/bb/data/T/{chunk}")
    assert encode_id("Pose") == "Pose"
    keys = Keys("robot1")
    key = keys.iface("data", "TestInterface", "/a b")
    assert keys.parse_iface(key, "data") == ("TestInterface", "/a b")
    with pytest.raises(ValueError):
        keys.parse_iface("fawkes/robot1/bb/data/T", "data")
    with pytest.raises(ValueError):
        Keys("bad/name")


# ====================================================================== rejections


@pytest.mark.parametrize(
    "mangle, problem",
    [
        (lambda b: b[:10], "truncated"),
        (lambda b: b[:-1], "announces"),
        (lambda b: b + b"x", "announces"),
        (lambda b: b"XX" + b[2:], "magic"),
        (lambda b: b[:2] + b"\x09" + b[3:], "version"),
        (lambda b: b[:3] + b"\x02" + b[4:], "kind"),
        (lambda b: b[:44] + b"Test*nterface" + b[57:], "type name"),
        (lambda b: b[:57] + b"A\x00b/c" + b[62:], "interface id"),
        (lambda b: b[:40] + struct.pack("<I", 8) + b[44:62] + bytes(8), "timestamp"),
        (lambda b: b[:40] + struct.pack("<I", 2**31) + b[44:], "oversized"),
    ],
)
def test_malformed_data_frames_are_rejected(mangle: object, problem: str) -> None:
    raw = _data_frame()
    with pytest.raises(NetworkError, match=problem):
        decode_data(mangle(raw))  # type: ignore[operator]


def test_oversized_frames_are_rejected_before_decoding() -> None:
    with pytest.raises(NetworkError, match="oversized"):
        decode_data(b"FK\x01\x01" + bytes(MAX_FRAME_SIZE))
    with pytest.raises(NetworkError, match="oversized"):
        decode_message(b"FK\x01\x02" + bytes(MAX_FRAME_SIZE))


def test_message_codec_caches_keep_names_apart_and_never_take_bad_ones() -> None:
    """The same name bytes split at other lengths are other names; a bad name stays bad."""
    a = encode_message("TestX", "Y", HASH, "AMessage", SERIAL, None, None, 1, 0, "t", bytes(16))
    b = encode_message("Test", "XY", HASH, "AMessage", SERIAL, None, None, 2, 0, "t", bytes(16))
    for _ in range(2):  # the second round decodes from the caches
        fa, fb = decode_message(a), decode_message(b)
        assert (fa.type_name, fa.id, fa.msgid) == ("TestX", "Y", 1)
        assert (fb.type_name, fb.id, fb.msgid) == ("Test", "XY", 2)
        assert fa.sender == fb.source == ZERO_SERIAL and fa.target == SERIAL
    bad = bytearray(a)
    bad[84] = ord("!")  # the first byte of the type name
    for _ in range(2):
        with pytest.raises(NetworkError, match="bad type name"):
            decode_message(bytes(bad))
    other = [uuid.UUID(int=1000 + i) for i in range(3)]
    f = decode_message(
        encode_message(
            "T", "I", HASH, "AMessage", other[0], other[1], other[2], 5, 9, "", b"x" * 16
        )
    )
    assert (f.target, f.sender, f.source, f.hops, f.sender_thread) == (*other, 9, "")


def test_malformed_message_frames_are_rejected() -> None:
    raw = _msg_frame()
    for bad in (raw[:83], raw[:-1], raw + b"\0", b"FK\x01\x01" + raw[4:]):
        with pytest.raises(NetworkError):
            decode_message(bad)
    bad_type = raw[: 84 + 14] + b"9" + raw[84 + 15 :]  # message type must start with a letter
    with pytest.raises(NetworkError, match="message type"):
        decode_message(bad_type)


def test_parse_remote() -> None:
    assert parse_remote("robot") == ("tcp/robot:7447", None)
    assert parse_remote("10.0.0.2:7450") == ("tcp/10.0.0.2:7450", None)
    assert parse_remote("10.0.0.2:7450/r1") == ("tcp/10.0.0.2:7450", "r1")
    assert parse_remote("tcp/127.0.0.1:7448/robot2") == ("tcp/127.0.0.1:7448", "robot2")
    assert parse_remote("tls/host:7449", "named") == ("tls/host:7449", "named")
    assert parse_remote("[::1]:7000/x") == ("tcp/[::1]:7000", "x")
    for bad in ("", "host:port", "host:0", ":7447", "host/bad/name", "[::1"):
        with pytest.raises(ValueError):
            parse_remote(bad)


# ====================================================================== fuzzing


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=300))
def test_fuzz_decoders_raise_only_network_errors(data: bytes) -> None:
    for decoder in (decode_data, decode_message, decode_json):
        try:
            decoder(data)
        except NetworkError:
            pass


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=200), st.integers(0, 120))
def test_fuzz_valid_headers_with_random_tails(tail: bytes, cut: int) -> None:
    for frame, decoder in ((_data_frame(), decode_data), (_msg_frame(), decode_message)):
        mangled = frame[:cut] + tail
        try:
            decoder(mangled)
        except NetworkError:
            pass


MATCHER = DataMatcher("TestInterface", "A b/c", HASH, 64)


def test_data_matcher_takes_exactly_the_frames_of_its_interface() -> None:
    block = bytes(range(64))
    hit = MATCHER.match(_data_frame(block, changed=False))
    assert hit is not None and hit[0] is False and hit[1] == SERIAL.bytes
    assert bytes(hit[2]) == block
    other = encode_data("TestInterface", "A b/d", HASH, SERIAL, block)
    assert MATCHER.match(other) is None
    assert MATCHER.match(_data_frame(bytes(63))) is None
    assert MATCHER.match(encode_data("TestInterface", "A b/c", bytes(16), SERIAL, block)) is None


def test_data_matcher_remembered_headers_keep_serial_flag_and_size_exact() -> None:
    """Headers seen before take the prefix fast path; each answer is still the frame's own."""
    m = DataMatcher("TestInterface", "A b/c", HASH, 64)
    serials = [uuid.UUID(int=i + 1) for i in range(DataMatcher.KEEP + 2)]
    for _ in range(2):  # the second pass finds (some) headers remembered
        for serial in serials:
            for changed in (True, False):
                block = bytes([serial.int]) * 64
                frame = encode_data("TestInterface", "A b/c", HASH, serial, block, changed)
                hit = m.match(frame)
                assert hit is not None
                assert (hit[0], hit[1], bytes(hit[2])) == (changed, serial.bytes, block)
                assert m.match(frame + b"x") is None  # a remembered header, a longer payload
                assert m.match(frame[:-1]) is None
    assert len(m.heads) == DataMatcher.KEEP
    bad = bytearray(encode_data("TestInterface", "A b/c", HASH, serials[-1], bytes(64)))
    bad[4] = 0x80  # unknown flag bits behind a remembered header's type and serial
    assert m.match(bytes(bad)) is None


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=200), st.integers(0, 130))
def test_fuzz_data_matcher_agrees_with_the_decoder(tail: bytes, cut: int) -> None:
    raw = _data_frame()[:cut] + tail
    hit = MATCHER.match(raw)
    if hit is not None:  # whatever the fast path takes, the full decoder takes too
        f = decode_data(raw)
        assert (f.changed, f.serial.bytes, bytes(f.block)) == (hit[0], hit[1], bytes(hit[2]))


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=80))
def test_fuzz_text_decoders(text: str) -> None:
    try:
        decode_id(text)
    except ValueError:
        pass
    try:
        parse_remote(text)
    except ValueError:
        pass


# ====================================================================== over the network


@pytest.fixture(scope="module")
def served() -> Iterator[tuple[Application, int]]:
    app, port = served_app("fuzztarget")
    yield app, port
    app.stop()


@pytest.fixture(scope="module")
def attacker(served: tuple[Application, int]) -> Iterator[zenoh.Session]:
    cfg = zenoh_config(mode="client", connect=[endpoint(served[1])], connect_timeout_ms=2000)
    s = open_session(cfg)

    def answers() -> bool:
        return any(r.ok is not None for r in s.get("fawkes/fuzztarget/bb/list", timeout=1.0))

    assert wait_until(answers)  # the hub's queryables are known to this session
    yield s
    close_session(s)


GARBAGE = [
    b"",
    b"\x00",
    b"FK",
    b"FK\x01\x01" + bytes(40),
    b"FK\x01\x02" + bytes(80),
    b"{}",
    b'{"client": 5}',
    bytes(range(256)),
    b"\xff" * 1000,
    _data_frame(),
    _msg_frame(),
]


def test_garbage_to_the_hub_is_logged_and_dropped(
    served: tuple[Application, int],
    attacker: zenoh.Session,
    caplog: pytest.LogCaptureFixture,
) -> None:
    app, port = served
    hub = app.network
    assert hub is not None
    keys = hub.keys
    w = app.blackboard.open_for_writing(TI, "Target", owner="w")
    before = hub.statistics()["errors"]
    with caplog.at_level(logging.ERROR, logger="fawkes.net"):
        for payload in GARBAGE:
            attacker.put(keys.iface("write", "TestInterface", "Target"), payload)
            attacker.put(keys.iface("msg", "TestInterface", "Target"), payload)
            for op in ("open", "close", "list"):
                replies = list(attacker.get(keys.bb(op), payload=payload, timeout=2.0))
                assert replies and replies[0].ok is not None
                reply = decode_json(replies[0].ok.payload.to_bytes())
                assert reply["ok"] is (op == "list" and payload in (b"{}", b'{"client": 5}'))
        assert wait_until(lambda: hub.statistics()["errors"] >= before + 2 * len(GARBAGE) - 2)
    assert any("rejected" in r.getMessage() for r in caplog.records)
    # Still serving: a remote reader works.
    with RemoteBlackBoard(endpoint(port), "fuzztarget", timeout=2.0) as bb:
        r = bb.open_for_reading(TI, "Target")
        w.test_int = 5
        w.write()
        assert wait_until(lambda: (r.read(), r.test_int)[1] == 5)
    w.close()


def test_garbage_to_a_remote_blackboard_is_logged_and_dropped(
    served: tuple[Application, int],
    attacker: zenoh.Session,
    caplog: pytest.LogCaptureFixture,
) -> None:
    """Garbage on the keys only the hub publishes: stopped by the network session's access
    control (TCP), dropped as not the hub's (local socket), and, when it even claims the hub's
    Zenoh id (a forger who knows it), rejected by the decoders and counted."""
    app, port = served
    assert app.network is not None
    keys = Keys("fuzztarget")
    w = app.blackboard.open_for_writing(TI, "Victim", owner="w")
    payloads = [
        *GARBAGE,
        encode_data("TestInterface", "Victim", HASH, SERIAL, bytes(64)),  # wrong hash
        encode_data("TestInterface", "Victim", TI.hash(), SERIAL, bytes(32)),  # wrong size
    ]
    local = open_session(zenoh_config(mode="client", connect=[local_endpoint("fuzztarget")]))
    hub_source = app.network._serving[0].server.source  # type: ignore[union-attr]
    try:
        with (
            # Zenoh's data path (the same-machine link is tested in test_local_fast_path.py)
            RemoteBlackBoard(endpoint(port), "fuzztarget", timeout=2.0, local_link=False) as tcp_bb,
            RemoteBlackBoard(
                local_endpoint("fuzztarget"), "fuzztarget", timeout=2.0, local_link=False
            ) as bb,
        ):
            tr = tcp_bb.open_for_reading(TI, "Victim")
            r = bb.open_for_reading(TI, "Victim")
            rw = bb.open_for_writing(TI, "VictimW")
            time.sleep(0.05)
            with caplog.at_level(logging.ERROR, logger="fawkes.net"):
                for payload in payloads:
                    for sender, source in ((attacker, None), (local, None), (local, hub_source)):
                        sender.put(
                            keys.iface("data", "TestInterface", "Victim"),
                            payload,
                            source_info=source,
                        )
                        sender.put(
                            keys.iface("event", "TestInterface", "Victim"),
                            payload,
                            source_info=source,
                        )
                        sender.put(keys.client_msg(bb.client_id), payload, source_info=source)
                assert wait_until(lambda: bb.errors >= 3 * len(GARBAGE))
                assert wait_until(lambda: bb.forged >= 3 * len(payloads))
            assert tcp_bb.errors == 0 and tcp_bb.forged == 0  # nothing got through
            assert any("wrong hash" in r.getMessage() for r in caplog.records)
            r.read()
            tr.read()
            assert r.test_int == 0 and r.is_valid() and rw.msgq_empty()
            assert tr.test_int == 0 and tr.is_valid()
            w.test_int = 6
            w.write()
            assert wait_until(lambda: (r.read(), r.test_int)[1] == 6)
            assert wait_until(lambda: (tr.read(), tr.test_int)[1] == 6)
    finally:
        close_session(local)
    w.close()
