"""Code run in spawned child processes by the shared-memory tests (importable by name)."""

from __future__ import annotations

import os
import struct
import sys
import time

from fawkes.blackboard._shm_block import ShmBlock

WORDS = 128  # a 1 KiB block of uint64 words, all equal to the write counter


def hammer(name: str, seconds: float, max_writes: int) -> None:
    """Attach to ``name`` and write blocks whose words all equal a counter, at full speed."""
    block = ShmBlock.attach(name, WORDS * 8)
    pack = struct.Struct(f"={WORDS}Q").pack
    deadline = time.monotonic() + seconds
    n = 0
    while n < max_writes and time.monotonic() < deadline:
        n += 1
        block.write(pack(*([n] * WORDS)))
    block.close()


def attach_and_exit(name: str) -> None:
    """Attach, read, and exit normally (the resource tracker must not unlink the segment)."""
    block = ShmBlock.attach(name)
    block.snapshot()
    block.close()


def attach_and_hang(name: str) -> None:
    """Attach and wait to be killed."""
    block = ShmBlock.attach(name)
    print("attached", flush=True)
    time.sleep(60)
    block.close()


def create_and_die() -> None:
    """Create a block, print its name, and die without unlinking (as under kill -9)."""
    block = ShmBlock.create(64, b"\x01" * 16)
    sys.stdout.write(block.name + "\n")
    sys.stdout.flush()
    os._exit(0)
