"""Isolated-plugin figures on the shared-memory blackboard: P12 and P12read (SPEC §23).

P12 / P12read time ``set one field + write()`` and ``read() + one field get`` of
Position3DInterface **in a worker process** (spawned as a fresh interpreter, connected to a
:class:`~fawkes.blackboard.SharedMemoryHost` over this process's ``LocalBlackBoard``), on the
shared-memory block. The baseline is the same loop on a ``LocalBlackBoard`` in the same worker
process (the P1/P2 operation), interleaved round by round with the subject, so the ratio is
the cost of isolation.

Extras of P12:

- ``seqlock_write_us`` / ``seqlock_read_us`` vs ``flock_write_us`` / ``flock_read_us``: a
  400-byte block written/read under the seqlock the backend uses, and under the cross-process
  lock considered instead (``fcntl.flock`` on the segment), uncontended, in this process.
- ``ping_pong_us``: median round trip worker ``write()`` → main-process listener →
  main-process ``write()`` → worker ``read()`` sees it (two data events through the channel);
  what "copied on the change event" costs in latency.
"""

from __future__ import annotations

import fcntl
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from bench.harness import Benchmark, Context, Measurement, Target, compare, time_each

__all__ = ["BENCHMARKS"]

REPO = Path(__file__).resolve().parents[1]


# ====================================================================== worker side


def _poke_offset(cls: Any) -> int:
    probe = cls()
    before = probe.to_bytes()
    probe.visibility_history = 1
    after = probe.to_bytes()
    return next(i for i, (a, b) in enumerate(zip(before, after, strict=True)) if a != b)


def worker_main(address: str, quick: bool) -> None:
    """Run in the worker process: time the loops, print one JSON line of results."""
    from fawkes.blackboard import LocalBlackBoard, SharedMemoryBlackBoard
    from fawkes.interfaces import Position3DInterface as Pos

    ctx = Context(quick=quick)
    bb = SharedMemoryBlackBoard.connect(address)
    local = LocalBlackBoard()
    out: dict[str, Any] = {}
    try:
        w: Any = bb.open_for_writing(Pos, "bench-w", owner="bench")
        lw: Any = local.open_for_writing(Pos, "bench-w", owner="bench")

        def subject_w(n: int) -> None:
            for i in range(n):
                w.visibility_history = i
                w.write()

        def base_w(n: int) -> None:
            for i in range(n):
                lw.visibility_history = i
                lw.write()

        c = compare(ctx, subject_w, base_w)
        out["write"] = [c.value, c.baseline, c.n, min(c.rounds), c.spread()]

        # read: the block of an interface written in the main process; each operation
        # changes one byte of it first (as P2 does), so every read() takes the full path
        r: Any = bb.open_for_reading(Pos, "bench-r", owner="bench")
        lr: Any = local.open_for_reading(Pos, "bench-r", owner="bench")
        off = _poke_offset(Pos)
        seg = r._m.store.block.data
        shared = lr._m.data

        def subject_r(n: int) -> None:
            for i in range(n):
                seg[off] = i & 0xFF
                r.read()
                r.visibility_history  # noqa: B018 - the field get is the measured operation

        def base_r(n: int) -> None:
            for i in range(n):
                shared[off] = i & 0xFF
                lr.read()
                lr.visibility_history  # noqa: B018

        c = compare(ctx, subject_r, base_r)
        out["read"] = [c.value, c.baseline, c.n, min(c.rounds), c.spread()]

        # ping-pong with the main process: write ping n, wait until pong reads n
        ping: Any = bb.open_for_writing(Pos, "ping", owner="bench")
        pong: Any = bb.open_for_reading(Pos, "pong", owner="bench")
        print("ready", flush=True)
        if sys.stdin.readline().strip() != "go":
            return
        k = 0

        def round_trip() -> None:
            nonlocal k
            k += 1
            ping.visibility_history = k
            ping.write()
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline:
                pong.read()
                if pong.visibility_history == k:
                    return
                time.sleep(0)
            raise RuntimeError(f"no pong for ping {k}")

        for _ in range(50):
            round_trip()
        rtt = time_each(round_trip, ctx.scale(2000, 200))
        out["ping_pong"] = statistics.median(rtt)
    finally:
        local.close_all()
        bb.shutdown()
        print(json.dumps(out), flush=True)


# ====================================================================== main side


def _guards(ctx: Context) -> dict[str, float]:
    """Seqlock vs flock on a 400-byte segment, uncontended, per operation (us)."""
    from fawkes.blackboard._shm_block import _SHM_DIR, ShmBlock

    block = ShmBlock.create(400, b"\x01" * 16)
    fd = os.open(_SHM_DIR / block.name, os.O_RDWR)
    src = bytearray(400)
    dst = bytearray(400)
    data = block.data
    try:

        def seq_w(n: int) -> None:
            for _ in range(n):
                block.write(src)

        def seq_r(n: int) -> None:
            for _ in range(n):
                block.read_into(dst)

        def flock_w(n: int) -> None:
            for _ in range(n):
                fcntl.flock(fd, fcntl.LOCK_EX)
                data[:] = src
                fcntl.flock(fd, fcntl.LOCK_UN)

        def flock_r(n: int) -> None:
            for _ in range(n):
                fcntl.flock(fd, fcntl.LOCK_SH)
                dst[:] = data
                fcntl.flock(fd, fcntl.LOCK_UN)

        cw = compare(ctx, seq_w, flock_w)
        cr = compare(ctx, seq_r, flock_r)
    finally:
        os.close(fd)
        block.close()
        block.unlink()
    return {
        "seqlock_write_us": cw.value,
        "flock_write_us": cw.baseline,
        "seqlock_read_us": cr.value,
        "flock_read_us": cr.baseline,
    }


class _Pong:
    """Main side of the ping-pong: a listener on ping that writes pong."""

    def __init__(self, bb: Any) -> None:
        from fawkes.blackboard import BlackBoardInterfaceListener
        from fawkes.interfaces import Position3DInterface as Pos

        self.bb = bb
        self.ping: Any = bb.open_for_reading(Pos, "ping", owner="bench-main")
        self.pong: Any = bb.open_for_writing(Pos, "pong", owner="bench-main")
        outer = self

        class L(BlackBoardInterfaceListener):
            def bb_interface_data_changed(self, iface: Any) -> None:
                outer.ping.read()
                outer.pong.visibility_history = outer.ping.visibility_history
                outer.pong.write()

        self.listener = L("bench-pong")
        self.listener.bbil_add_data_interface(self.ping)
        bb.register_listener(self.listener)

    def close(self) -> None:
        self.bb.unregister_listener(self.listener)
        self.ping.close()
        self.pong.close()


def _run(ctx: Context) -> dict[str, Any]:
    from fawkes.blackboard import LocalBlackBoard, SharedMemoryHost
    from fawkes.blackboard._shm_block import list_segments

    main = LocalBlackBoard()
    runtime = Path(os.environ.get("TMPDIR", "/tmp")) / f"fawkes-bench-{os.getpid()}"
    host = SharedMemoryHost(main, runtime)
    pong = _Pong(main)
    code = (
        f"import sys; sys.path.insert(0, {str(REPO)!r}); "
        f"from bench.isolation import worker_main; "
        f"worker_main({host.accept_worker('bench')!r}, {ctx.quick!r})"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None and proc.stdin is not None
        line = proc.stdout.readline().strip()
        if line != "ready":
            raise RuntimeError(
                f"P12 worker failed: {line} {proc.stderr.read() if proc.stderr else ''}"
            )
        proc.stdin.write("go\n")
        proc.stdin.flush()
        out, err = proc.communicate(timeout=600)
        if proc.returncode != 0:
            raise RuntimeError(f"P12 worker exited with {proc.returncode}: {err[-2000:]}")
        result: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=30)
        pong.close()
        host.close()
        main.close_all()
        runtime.rmdir() if runtime.exists() else None
    leaked = list_segments(os.getpid())
    if leaked:
        raise RuntimeError(f"P12 leaked shared-memory segments: {leaked}")
    return result


def _results(ctx: Context) -> dict[str, Any]:
    return ctx.fixture("isolation", lambda: iter([_run(ctx)]))


def _p12(ctx: Context) -> Measurement:
    res = _results(ctx)
    value, baseline, n, best, spread = res["write"]
    return Measurement(
        value=value,
        baseline=baseline,
        baseline_name="P1: the same set + write() on a LocalBlackBoard in the worker process",
        extra={
            "n": n,
            "best": best,
            "spread": round(spread, 3),
            "ping_pong_us": res["ping_pong"],
            **_guards(ctx),
        },
    )


def _p12read(ctx: Context) -> Measurement:
    res = _results(ctx)
    value, baseline, n, best, spread = res["read"]
    return Measurement(
        value=value,
        baseline=baseline,
        baseline_name="P2: the same read() + get on a LocalBlackBoard in the worker process",
        extra={"n": n, "best": best, "spread": round(spread, 3)},
    )


BENCHMARKS = [
    Benchmark(
        id="P12",
        figure="isolated worker: set one field + write() on the shared-memory block",
        unit="us",
        target=Target(max_value=3.0),
        run=_p12,
    ),
    Benchmark(
        id="P12read",
        figure="isolated worker: read() + one field get on the shared-memory block",
        unit="us",
        target=Target(max_value=3.0),
        run=_p12read,
    ),
]
