"""The shared-memory data block: seqlock consistency across processes, ownership, no leaks."""

from __future__ import annotations

import os
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fawkes.blackboard._shm_block import (
    FLAG_HAS_WRITER,
    ShmBlock,
    list_segments,
    seqlock_supported,
    sweep_stale,
)
from fawkes.errors import SharedMemoryError

from ._shm_child import WORDS

ROOT = Path(__file__).resolve().parents[2]
HASH = bytes(range(16))


def _child(call: str, **kw: object) -> subprocess.Popen[str]:
    """Start ``tests.blackboard._shm_child.<call>`` in a fresh interpreter (spawned, not forked)."""
    code = (
        f"import sys; sys.path.insert(0, {str(ROOT)!r}); "
        f"from tests.blackboard._shm_child import {call.split('(')[0]}; {call}"
    )
    return subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,  # type: ignore[call-overload]
    )


@pytest.fixture
def block() -> object:
    b = ShmBlock.create(WORDS * 8, HASH)
    yield b
    b.close()
    b.unlink()
    assert b.name not in list_segments()


def test_create_attach_roundtrip_and_header(block: ShmBlock) -> None:
    other = ShmBlock.attach(block.name, WORDS * 8, HASH)
    try:
        payload = bytes(range(256)) * 4
        block.write(payload)
        assert other.snapshot() == payload
        assert other.generation() == block.generation() == 2
        block.set_flags(FLAG_HAS_WRITER)
        block.set_writer_pid(4242)
        assert other.flags == FLAG_HAS_WRITER and other.writer_pid == 4242
        assert other.creator_pid == os.getpid() and not other.owner
        with pytest.raises(SharedMemoryError, match="only the creating process"):
            other.unlink()
    finally:
        other.close()
    assert other.closed
    with pytest.raises(SharedMemoryError, match="closed"):
        other.snapshot()


def test_attach_checks_size_hash_and_name(block: ShmBlock) -> None:
    with pytest.raises(SharedMemoryError, match="expected 8"):
        ShmBlock.attach(block.name, 8)
    with pytest.raises(SharedMemoryError, match="another interface definition"):
        ShmBlock.attach(block.name, WORDS * 8, b"\x00" * 16)
    with pytest.raises(SharedMemoryError, match="not a fawkes shared-memory segment name"):
        ShmBlock.attach("../etc/passwd")
    with pytest.raises(SharedMemoryError, match="does not exist"):
        ShmBlock.attach("fawkes-1-1-00000000")


def test_a_block_left_mid_write_is_a_bounded_error_and_the_next_write_heals_it(
    block: ShmBlock,
) -> None:
    seq = block._seq
    assert seq is not None
    seq.value = 7  # as if a writer died between its two counter stores
    from fawkes.blackboard import _shm_block

    old = _shm_block._BUSY_SECONDS
    _shm_block._BUSY_SECONDS = 0.05  # keep the bounded wait short
    t0 = time.monotonic()
    try:
        with pytest.raises(SharedMemoryError, match="stayed busy"):
            block.snapshot()
    finally:
        _shm_block._BUSY_SECONDS = old
    assert time.monotonic() - t0 < 5.0
    block.write(bytes(WORDS * 8))  # a new writer continues from the next even value
    assert block.generation() == 10
    assert block.snapshot() == bytes(WORDS * 8)


@pytest.mark.slow
@pytest.mark.skipif(not seqlock_supported(), reason="the seqlock needs x86-64 memory ordering")
def test_reader_never_sees_a_torn_block_while_a_process_writes(block: ShmBlock) -> None:
    """A spawned process writes at full speed; every word of a consistent copy is equal."""
    proc = _child(f"hammer({block.name!r}, 20.0, 5_000_000)")
    unpack = struct.Struct(f"={WORDS}Q").unpack
    buf = bytearray(WORDS * 8)
    seen: set[int] = set()
    reads = 0
    try:
        deadline = time.monotonic() + 30.0
        # wait for the writer to start, then read while it writes
        while block.generation() == 0 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.001)
        stop = time.monotonic() + 5.0
        while reads < 300_000 and len(seen) < 2000 and time.monotonic() < stop:
            block.read_into(buf)
            words = unpack(buf)
            first = words[0]
            assert all(w == first for w in words), f"torn block: {set(words)}"
            seen.add(first)
            reads += 1
    finally:
        proc.kill()
        proc.wait(10)
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.close()
        proc.stderr.close()
    assert reads > 1000
    assert len(seen) > 20, "the writer barely ran: the check proved nothing"


@pytest.mark.slow
def test_attaching_process_exit_does_not_unlink_or_warn(block: ShmBlock) -> None:
    proc = _child(f"attach_and_exit({block.name!r})")
    _out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert err == "", err  # no resource_tracker warning
    time.sleep(0.2)  # a resource tracker would unlink right after the child's exit
    assert block.name in list_segments()
    ShmBlock.attach(block.name).close()


@pytest.mark.slow
def test_kill_9_of_an_attached_worker_leaks_nothing() -> None:
    before = set(list_segments(os.getpid()))
    b = ShmBlock.create(64, HASH)
    proc = _child(f"attach_and_hang({b.name!r})")
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "attached"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)
    proc.stdout.close()
    assert proc.stderr is not None
    proc.stderr.close()
    assert b.name in list_segments()  # the owner's block survives its worker
    b.close()
    b.unlink()
    assert set(list_segments(os.getpid())) == before


@pytest.mark.slow
def test_attach_after_the_creator_died_is_a_clear_error() -> None:
    proc = _child("create_and_die()")
    out, _ = proc.communicate(timeout=30)
    name = out.strip()
    assert name in list_segments(proc.pid)
    with pytest.raises(SharedMemoryError, match=f"created by process {proc.pid}, which is gone"):
        ShmBlock.attach(name)
    assert name in sweep_stale()
    assert list_segments(proc.pid) == []
