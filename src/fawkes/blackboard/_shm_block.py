"""One interface's data block in POSIX shared memory, guarded by a seqlock.

A block is a shared-memory segment (``/dev/shm/fawkes-<pid>-<n>-<random>`` on Linux) with a
64-byte header followed by the interface's C-layout data (timestamps included)::

    offset size  field
    0      8     seq: generation counter (odd while a write is in progress)
    8      4     magic b"FKSM"
    12     4     layout version (1)
    16     4     data size in bytes
    20     4     flags (bit 0: the interface has a writer somewhere; kept by the creator)
    24     8     pid of the creating process (the owner: it alone unlinks the segment)
    32     8     pid of the process whose instance writes the block (0: none)
    40     16    definition hash of the interface type
    56     4     "worker wrote, main not told yet" flag (set by the worker, cleared by main)
    60     4     "main wrote, worker not told yet" flag (set by main, cleared by the worker)
    64     ...   the data block

The two flags keep at most one data event per direction and block in flight: a writer posts
an event only when it finds the flag clear (and sets it); the receiver clears it *before* it
reads the block. Each side has a full fence (a lock operation) between its store and its
load, so either the writer sees the flag cleared (and posts again) or the receiver's read
sees the new block — a write is never left unannounced, and a writer costs one flag load
instead of a system call per ``write()`` while the receiver is busy.

**Why a seqlock** (measured in ``bench/isolation.py``): a reader never blocks the writer and a
consistent copy costs two 8-byte loads around one slice copy; a lock that works across
processes (``fcntl.flock`` on the segment) costs two system calls per read and per write and
lets a reader that dies holding it stall the writer. The writer makes ``seq`` odd, copies, and
makes it even again; a reader copies between two loads of ``seq`` and retries while it was odd
or changed, a bounded number of times. ``seq`` is read and written as one aligned 8-byte word
through :mod:`ctypes` (one machine load or store); x86-64 keeps stores and loads in program
order, which the protocol relies on (other architectures need fences Python cannot issue, so
:func:`seqlock_supported` is False there and the blackboard refuses to start isolation).

**Ownership**: the main process creates (:meth:`ShmBlock.create`) and unlinks; a worker only
attaches (:meth:`ShmBlock.attach`) and closes. The segment is a file in ``/dev/shm`` (what
``shm_open`` does on Linux), opened directly instead of through
:mod:`multiprocessing.shared_memory`, so it is never registered with
``multiprocessing.resource_tracker``: in Python 3.11 an attaching process's tracker would
unlink the segment (and warn) when that process exits, destroying the owner's block. Segments
of a dead creator (a main process killed with ``kill -9``) are removed by :func:`sweep_stale`.
"""

from __future__ import annotations

import ctypes
import itertools
import mmap
import os
import platform
import re
import secrets
import struct
import threading
import time
from pathlib import Path
from typing import Final

from fawkes.errors import SharedMemoryError

__all__ = [
    "FLAG_HAS_WRITER",
    "HEADER_SIZE",
    "SEGMENT_PREFIX",
    "TO_MAIN",
    "TO_WORKER",
    "ShmBlock",
    "list_segments",
    "seqlock_supported",
    "sweep_stale",
]

HEADER_SIZE: Final = 64
SEGMENT_PREFIX: Final = "fawkes-"
FLAG_HAS_WRITER: Final = 1
#: Index of the pending flag a worker's write sets (main clears it) — see the module doc.
TO_MAIN: Final = 0
#: Index of the pending flag a main-process write sets (the worker clears it).
TO_WORKER: Final = 1
_MAGIC: Final = b"FKSM"
_VERSION: Final = 1
_HDR = struct.Struct("=Q4sIIIqq16sII")
_FLAGS = struct.Struct("=I")
_PID = struct.Struct("=q")
_OFF_FLAGS: Final = 20
_OFF_WRITER_PID: Final = 32
# A reader retries while a write is in progress: _SPIN times at once, then yielding its time
# slice up to the _YIELD-th try, then sleeping briefly — the writer may be descheduled
# mid-copy on a busy machine — until _BUSY_SECONDS passed (or _TRIES tries) without a
# consistent copy.
_TRIES: Final = 100_000
_SPIN: Final = 64
_YIELD: Final = 1000
_BUSY_SECONDS: Final = 2.0
_SHM_DIR: Final = Path("/dev/shm")
_NAME_RE = re.compile(r"fawkes-(\d+)-\d+-[0-9a-f]{8}")
_counter = itertools.count(1)
_counter_lock = threading.Lock()


def seqlock_supported() -> bool:
    """True on a CPU that keeps stores and loads in order (x86-64), as the seqlock needs."""
    return platform.machine().lower() in ("x86_64", "amd64")


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, another user's
        return True
    return True


class ShmBlock:
    """A mapped shared-memory data block (see the module docstring for the layout).

    Build one with :meth:`create` (owner) or :meth:`attach` (worker). Writes must come from
    one thread at a time (the blackboard's one-writer rule); reads may run concurrently
    from any thread of any process.
    """

    __slots__ = ("_map", "_pending", "_seq", "data", "hash", "name", "owner", "size")

    def __init__(self, name: str, mem: mmap.mmap, size: int, hash_: bytes, owner: bool) -> None:
        self.name = name
        self.size = size
        self.hash = hash_
        self.owner = owner
        self._map: mmap.mmap | None = mem
        self._seq: ctypes.c_uint64 | None = ctypes.c_uint64.from_buffer(mem)
        self._pending: ctypes.Array[ctypes.c_uint32] | None = (ctypes.c_uint32 * 2).from_buffer(
            mem, 56
        )
        #: The data bytes (a view into the segment; read it only through :meth:`read_into`).
        self.data: memoryview = memoryview(mem)[HEADER_SIZE : HEADER_SIZE + size]

    # ------------------------------------------------------------------ life cycle

    @classmethod
    def create(cls, size: int, hash_: bytes) -> ShmBlock:
        """Create a zeroed block of ``size`` data bytes for a type with hash ``hash_``.

        Raises:
            SharedMemoryError: If the segment cannot be created (e.g. /dev/shm is full).
        """
        if size <= 0 or len(hash_) != 16:
            raise ValueError(f"bad block size {size} or hash length {len(hash_)}")
        with _counter_lock:
            n = next(_counter)
        name = f"{SEGMENT_PREFIX}{os.getpid()}-{n}-{secrets.token_hex(4)}"
        total = HEADER_SIZE + size
        try:
            fd = os.open(_SHM_DIR / name, os.O_CREAT | os.O_EXCL | os.O_RDWR | os.O_CLOEXEC, 0o600)
        except OSError as exc:
            raise SharedMemoryError(
                f"cannot create shared-memory segment {name}: {exc.strerror}", segment=name
            ) from None
        try:
            os.ftruncate(fd, total)
            mem = mmap.mmap(fd, total)
        except OSError as exc:
            os.close(fd)
            os.unlink(_SHM_DIR / name)
            raise SharedMemoryError(
                f"cannot size shared-memory segment {name} to {total} bytes: {exc.strerror}",
                segment=name,
            ) from None
        os.close(fd)
        _HDR.pack_into(mem, 0, 0, _MAGIC, _VERSION, size, 0, os.getpid(), 0, hash_, 0, 0)
        return cls(name, mem, size, hash_, True)

    @classmethod
    def attach(cls, name: str, size: int | None = None, hash_: bytes | None = None) -> ShmBlock:
        """Map the existing block ``name`` (a worker's side; it never unlinks it).

        Args:
            name: The segment name as the creator reported it.
            size: The expected data size (checked if given).
            hash_: The expected definition hash (checked if given).

        Raises:
            SharedMemoryError: If the segment does not exist, is not a fawkes block, does
                not match ``size``/``hash_``, or its creating process is gone.
        """
        if not isinstance(name, str) or _NAME_RE.fullmatch(name) is None:
            raise SharedMemoryError(f"not a fawkes shared-memory segment name: {name!r}")
        try:
            fd = os.open(_SHM_DIR / name, os.O_RDWR | os.O_CLOEXEC)
        except FileNotFoundError:
            raise SharedMemoryError(
                f"shared-memory segment {name} does not exist (its owner removed it or died)",
                segment=name,
            ) from None
        except OSError as exc:
            raise SharedMemoryError(
                f"cannot open shared-memory segment {name}: {exc.strerror}", segment=name
            ) from None
        try:
            total = os.fstat(fd).st_size
            if total < HEADER_SIZE:
                raise SharedMemoryError(
                    f"shared-memory segment {name} is too small ({total} bytes) for a block",
                    segment=name,
                )
            mem = mmap.mmap(fd, total)
        finally:
            os.close(fd)
        _, magic, version, dsize, _, creator, _, h, _, _ = _HDR.unpack_from(mem, 0)
        problem = ""
        if magic != _MAGIC or version != _VERSION:
            problem = "is not a fawkes data block (bad magic or version)"
        elif HEADER_SIZE + dsize > total:
            problem = f"is truncated ({total} bytes for {dsize} data bytes)"
        elif size is not None and dsize != size:
            problem = f"holds {dsize} data bytes, expected {size}"
        elif hash_ is not None and h != hash_:
            problem = f"holds another interface definition (hash {h.hex().upper()})"
        elif not _pid_alive(creator):
            problem = f"was created by process {creator}, which is gone"
        if problem:
            mem.close()
            raise SharedMemoryError(f"shared-memory segment {name} {problem}", segment=name)
        return cls(name, mem, dsize, h, False)

    def close(self) -> None:
        """Unmap the block (idempotent). The owner also calls :meth:`unlink`."""
        mem = self._map
        if mem is None:
            return
        self._map = None
        self._seq = None
        self._pending = None
        try:
            self.data.release()
            mem.close()
        except BufferError:
            # a view is still referenced (e.g. by a traceback's frame): the mapping goes
            # when that view does; the segment's name is the owner's to unlink either way
            pass

    def unlink(self) -> None:
        """Remove the segment name (owner only; idempotent). Mappings stay valid."""
        if not self.owner:
            raise SharedMemoryError(
                f"only the creating process unlinks segment {self.name}", segment=self.name
            )
        try:
            os.unlink(_SHM_DIR / self.name)
        except FileNotFoundError:
            pass

    @property
    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._map is None

    # ------------------------------------------------------------------ data

    def _seqword(self) -> ctypes.c_uint64:
        seq = self._seq
        if seq is None:
            raise SharedMemoryError(f"block {self.name} is closed", segment=self.name)
        return seq

    def write(self, src: bytes | bytearray | memoryview) -> None:
        """Copy ``src`` (exactly the data size) into the block under the seqlock."""
        seq = self._seq
        if seq is None:
            seq = self._seqword()
        v = seq.value
        if v & 1:  # a writer died mid-write: continue from the next even value
            v += 1
        seq.value = v + 1
        self.data[:] = src
        seq.value = v + 2

    def begin_write(self) -> int:
        """Open a write section (counter odd); return the token for :meth:`end_write`.

        For a writer that stores into :attr:`data` itself (the worker's blackboard record,
        whose ``write()`` copies straight into the segment) instead of calling :meth:`write`.
        """
        seq = self._seq
        if seq is None:
            seq = self._seqword()
        v = seq.value
        if v & 1:
            v += 1
        seq.value = v + 1
        return v + 2

    def end_write(self, token: int) -> None:
        """Close the write section :meth:`begin_write` opened (counter even again)."""
        seq = self._seq
        if seq is not None:
            seq.value = token

    def read_into(self, dst: bytearray | memoryview) -> None:
        """Copy a consistent (never torn) block into ``dst`` (exactly the data size).

        Raises:
            SharedMemoryError: If no consistent copy could be taken in a bounded number of
                tries (a writer died mid-write; its segment goes away with its worker).
        """
        seq = self._seq
        if seq is None:
            seq = self._seqword()
        v = seq.value
        if not v & 1:  # the common case: no write in progress
            dst[:] = self.data
            if seq.value == v:
                return
        data = self.data
        deadline = 0.0
        for i in range(_TRIES):
            v = seq.value
            if not v & 1:
                dst[:] = data
                if seq.value == v:
                    return
            if i < _SPIN:
                continue
            if i < _YIELD:
                os.sched_yield()
                continue
            # the writer was descheduled mid-write (a busy machine): wait, bounded in time
            now = time.monotonic()
            if not deadline:
                deadline = now + _BUSY_SECONDS
            elif now > deadline:
                break
            time.sleep(0.0002)
        raise SharedMemoryError(
            f"block {self.name} stayed busy for {_BUSY_SECONDS} s (its writer died mid-write?)",
            segment=self.name,
        )

    def snapshot(self) -> bytes:
        """A consistent copy of the block as ``bytes``."""
        buf = bytearray(self.size)
        self.read_into(buf)
        return bytes(buf)

    def announce(self, direction: int) -> bool:
        """Set the pending flag ``direction``; True if it was clear (post a data event then).

        Call it after the write, behind a fence (a lock operation), as the blackboard does.
        """
        p = self._pending
        if p is None or p[direction]:
            return False
        p[direction] = 1
        return True

    def clear_pending(self, direction: int) -> None:
        """Clear the pending flag ``direction`` (the receiver, before it reads the block)."""
        p = self._pending
        if p is not None:
            p[direction] = 0

    def generation(self) -> int:
        """The seqlock counter (even when idle; grows by 2 per write)."""
        return int(self._seqword().value)

    # ------------------------------------------------------------------ header fields

    @property
    def flags(self) -> int:
        """Header flags (bit 0: :data:`FLAG_HAS_WRITER`)."""
        mem = self._map
        if mem is None:
            return 0
        return int(_FLAGS.unpack_from(mem, _OFF_FLAGS)[0])

    def set_flags(self, flags: int) -> None:
        """Store the header flags (the owner keeps the writer flag up to date)."""
        mem = self._map
        if mem is not None:
            _FLAGS.pack_into(mem, _OFF_FLAGS, flags)

    @property
    def writer_pid(self) -> int:
        """Pid of the process writing the block, 0 if none."""
        mem = self._map
        if mem is None:
            return 0
        return int(_PID.unpack_from(mem, _OFF_WRITER_PID)[0])

    def set_writer_pid(self, pid: int) -> None:
        """Record which process writes the block (0: none)."""
        mem = self._map
        if mem is not None:
            _PID.pack_into(mem, _OFF_WRITER_PID, pid)

    @property
    def creator_pid(self) -> int:
        """Pid of the process that created (owns) the segment."""
        mem = self._map
        if mem is None:
            return 0
        return int(_PID.unpack_from(mem, 24)[0])

    def __repr__(self) -> str:
        state = "closed" if self._map is None else f"{self.size} bytes"
        return f"<ShmBlock {self.name} {state}{' owner' if self.owner else ''}>"


def list_segments(pid: int | None = None) -> list[str]:
    """Names of fawkes segments in /dev/shm (of creator ``pid`` if given), sorted."""
    try:
        names = os.listdir(_SHM_DIR)
    except OSError:
        return []
    out = []
    for n in names:
        m = _NAME_RE.fullmatch(n)
        if m is not None and (pid is None or int(m.group(1)) == pid):
            out.append(n)
    return sorted(out)


def sweep_stale() -> list[str]:
    """Unlink fawkes segments whose creating process is gone; return their names."""
    removed = []
    for n in list_segments():
        m = _NAME_RE.fullmatch(n)
        if m is not None and not _pid_alive(int(m.group(1))):
            try:
                os.unlink(_SHM_DIR / n)
            except OSError:
                continue
            removed.append(n)
    return removed
