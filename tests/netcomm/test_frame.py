"""Framing (SPEC §15.1, PROTOCOL-NOTES §1): 8-byte big-endian header + payload, reassembly."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fawkes.netcomm import Frame, FrameDecoder, encode_frame

from ._recordings import SCENARIOS, load, require_recordings

require_recordings()


def test_header_layout_matches_the_recorded_open_failure() -> None:
    # bb_errors.json[1]: header 0002 0005 00000004, payload 00000003
    assert encode_frame(2, 5, bytes.fromhex("00000003")).hex() == "000200050000000400000003"


def test_zero_length_payload_is_a_bare_header() -> None:
    assert encode_frame(1, 10) == bytes.fromhex("0001000a00000000")
    assert FrameDecoder().feed(bytes.fromhex("0001000a00000000")) == [Frame(1, 10, b"")]


def test_encode_rejects_ids_that_do_not_fit() -> None:
    with pytest.raises(ValueError):
        encode_frame(70000, 1)
    with pytest.raises(ValueError):
        encode_frame(1, -1)


def test_oversized_announcement_is_malformed() -> None:
    dec = FrameDecoder(max_payload=100)
    with pytest.raises(ValueError, match="limit"):
        dec.feed(encode_frame(2, 1, b"x" * 101)[:8])


def _stream() -> tuple[bytes, list[Frame]]:
    frames = [Frame(f.cid, f.msgid, f.payload) for s in SCENARIOS for f in load(s)]
    return b"".join(f.encode() for f in frames), frames


STREAM, FRAMES = _stream()


def test_every_recorded_frame_in_one_piece() -> None:
    assert FrameDecoder().feed(STREAM) == FRAMES


def test_byte_by_byte_over_the_first_sixty_frames() -> None:
    dec = FrameDecoder()
    small = b"".join(f.encode() for f in FRAMES[:60])
    got: list[Frame] = []
    for i in range(len(small)):
        got += dec.feed(small[i : i + 1])
    assert got == FRAMES[:60]
    assert dec.buffered == 0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(min_value=1, max_value=70000), min_size=1, max_size=40))
def test_any_segmentation_gives_the_same_frames(cuts: list[int]) -> None:
    dec = FrameDecoder()
    got: list[Frame] = []
    pos = 0
    for c in cuts:
        got += dec.feed(STREAM[pos : pos + c])
        pos += c
    got += dec.feed(STREAM[pos:])
    assert got == FRAMES
    assert dec.buffered == 0


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=300))
def test_random_bytes_give_frames_or_a_clean_error(data: bytes) -> None:
    dec = FrameDecoder(max_payload=1000)
    try:
        frames = dec.feed(data)
    except ValueError:
        return
    assert sum(8 + len(f.payload) for f in frames) + dec.buffered == len(data)
