"""Code run in spawned child processes by the shared-memory tests (importable by name)."""

from __future__ import annotations

import os
import struct
import sys
import time
from typing import Any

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


# ---------------------------------------------------------------- worker processes (blackboard)


def _connect(address: str) -> object:
    from fawkes.blackboard.shm import SharedMemoryBlackBoard

    return SharedMemoryBlackBoard.connect(address)


def write_pose(address: str, seconds: float, max_writes: int) -> None:
    """Write Position3DInterface::Pose at full speed: every double equals one random value."""
    import random

    from fawkes.interfaces import Position3DInterface

    bb: Any = _connect(address)
    w = bb.open_for_writing(Position3DInterface, "Pose", owner="pose-writer")
    print("open", flush=True)
    rng = random.Random(12345)
    deadline = time.monotonic() + seconds
    n = 0
    while n < max_writes and time.monotonic() < deadline:
        n += 1
        v = rng.uniform(-1e6, 1e6)
        w.rotation = (v,) * 4
        w.translation = (v,) * 3
        w.covariance = (v,) * 36
        w.visibility_history = n
        w.write()
    print(f"wrote {n}", flush=True)
    bb.shutdown()


def read_pose(address: str, seconds: float) -> None:
    """Read Position3DInterface::Pose (written in the main process) and check every block."""
    from fawkes.interfaces import Position3DInterface

    bb: Any = _connect(address)
    r = bb.open_for_reading(Position3DInterface, "Pose", owner="pose-reader")
    print("open", flush=True)
    seen = set()
    torn = 0
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and len(seen) < 100_000:
        r.read()
        values = {*r.rotation, *r.translation, *r.covariance}
        if len(values) != 1:
            torn += 1
        seen.add(r.visibility_history)
    print(f"seen {len(seen)} torn {torn}", flush=True)
    bb.shutdown()


def echo(address: str) -> None:
    """Own TestInterface::echo: answer each SetTestIntMessage by writing its value; until EOF."""
    from fawkes.interfaces import TestInterface

    bb: Any = _connect(address)
    w = bb.open_for_writing(TestInterface, "echo", owner="echo")
    r = bb.open_for_reading(TestInterface, "main", owner="echo-reader")
    print("open", flush=True)
    deadline = time.monotonic() + 50
    while time.monotonic() < deadline and bb.is_alive():
        for msg in w.messages():
            w.test_int = msg.test_int
            w.test_string = msg.sender_thread_name()[:29]
            w.write()
            if msg.test_int == 99:  # ask the main process's writer, through the reader
                r.msgq_enqueue(TestInterface.SetTestIntMessage(test_int=1234))
        time.sleep(0.001)


def hold(address: str) -> None:
    """Open a writer and a reader, then wait to be killed."""
    from fawkes.interfaces import Position3DInterface, TestInterface

    bb: Any = _connect(address)
    bb.open_for_writing(Position3DInterface, "held", owner="holder")
    bb.open_for_reading(TestInterface, "main", owner="holder-reader")
    print("open", flush=True)
    time.sleep(60)
