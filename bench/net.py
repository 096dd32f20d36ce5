"""Zenoh network figures P7, P8, P9 (SPEC §23), each against raw Zenoh between the same processes.

Two processes on loopback, multicast scouting off. A child process runs a fawkes-py
application with its network hub (the serving instance: local writers) and a raw Zenoh echo;
this process connects a :class:`~fawkes.net.RemoteBlackBoard` to it, and uses the remote
blackboard's own Zenoh session for the raw baselines, so subject and baseline go through the
very same two sessions. Times are ``time.perf_counter`` (CLOCK_MONOTONIC, one clock for both
processes), so one-way latencies are measured directly.

- ``P7`` — remote update latency: the child's writer sets a field to its ``perf_counter()``
  and calls ``write()``; this process's data listener on a remote reader takes the time on
  entry (Position3DInterface, 400 B block). Baseline: a raw ``put`` of a payload of the same
  size (the data frame's size) from the child's session to a raw subscriber here. Subject and
  baseline alternate sample by sample, paced so nothing queues. p50 of each, ratio = p50 /
  raw p50.
- ``P7local`` — the same, connected to the hub's local endpoint (its Unix socket): the data
  frames come over the same-machine link (``fawkes.net._local_link``), chosen automatically.
  Baseline: the raw put on the hub's local Zenoh session (the Unix socket). Extra
  ``unix_p50``/``unix_p99``: the floor, frame-sized records over a plain Unix socket between
  the same two processes, paced the same. P7, P8 and P9 keep measuring the Zenoh path
  (``local_link=False``).
- ``P8`` — remote message round trip: here a remote reader enqueues ``SetTestIntMessage``;
  the child's writer thread (woken by a message listener) pops it, sets ``test_int`` and
  writes; here a data listener sees the value. Baseline: a raw Zenoh ping-pong with the child
  (put → its subscriber puts back → subscriber here). Alternating; p50 of each.
- ``P9`` — remote update throughput: the child's writer writes as fast as it can; here a data
  listener counts updates. updates/s = received / (last - first arrival). Baseline: raw puts of
  the same size as fast as the child can, counted here. Rounds alternate; medians.

C++ Fawkes: about 2 500 remote updates/s and a ~91 ms message round trip.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import statistics
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script (the child process)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.harness import Benchmark, Context, Measurement, Target, percentile
from fawkes.net.session import undeclare

__all__ = ["BENCHMARKS"]

REPO = Path(__file__).resolve().parents[1]
INSTANCE = "benchnet"
RAW_P7 = "bench/raw/p7"
RAW_PING = "bench/raw/ping"
RAW_PONG = "bench/raw/pong"
RAW_P9 = "bench/raw/p9"
_perf = time.perf_counter
_T0 = struct.Struct("<d")


def _frame_size() -> int:
    from fawkes.interfaces import Position3DInterface
    from fawkes.net.frames import ZERO_SERIAL, encode_data

    return len(
        encode_data(
            "Position3DInterface",
            "Bench",
            Position3DInterface.hash(),
            ZERO_SERIAL,
            bytes(Position3DInterface.data_size()),
        )
    )


# ====================================================================== child process


def serve(port: int) -> None:
    """The child: a served application with writers; commands on stdin, answers on stdout."""
    import zenoh

    from fawkes.app import Application
    from fawkes.blackboard import BlackBoardInterfaceListener
    from fawkes.config import Configuration
    from fawkes.interfaces import Position3DInterface, TestInterface

    cfg = Configuration()
    cfg.set_value("/fawkes/instance_name", INSTANCE)
    cfg.set_value("/fawkes/network/enable", True)
    cfg.set_value("/fawkes/network/listen", ["local", f"tcp/127.0.0.1:{port}"])
    cfg.set_value("/fawkes/logging/targets", ["cache"])
    app = Application(cfg)
    app.start()
    hub = app.network
    assert hub is not None and hub.is_running()
    session = hub.session
    bb = app.blackboard
    pose: Any = bb.open_for_writing(Position3DInterface, "Bench", owner="bench-writer")
    test: Any = bb.open_for_writing(TestInterface, "Bench", owner="bench-writer")
    size = _frame_size()
    raw = bytearray(size)
    # The raw publishers have the options of the hub's data publications.
    drop = zenoh.CongestionControl.DROP
    p7_pub = session.declare_publisher(RAW_P7, congestion_control=drop, express=False)
    # P7local: the same raw put on the hub's local session (its Unix socket; bench-only access)
    local_session = hub._serving[0].session
    p7l_pub = local_session.declare_publisher(RAW_P7, congestion_control=drop, express=False)
    p9_pub = session.declare_publisher(RAW_P9, congestion_control=drop, express=False)
    pong_pub = session.declare_publisher(RAW_PONG, express=True)
    echo = session.declare_subscriber(RAW_PING, lambda s: pong_pub.put(s.payload))

    wake = threading.Event()
    stop = threading.Event()

    class Wake(BlackBoardInterfaceListener):
        def bb_interface_message_received(self, iface: Any, msg: Any) -> bool:
            wake.set()
            return True

    listener = Wake("bench-wake")
    listener.bbil_add_message_interface(test)
    bb.register_listener(listener)

    def writer_thread() -> None:  # an event-driven writer: woken by messages
        while not stop.is_set():
            if not wake.wait(0.1):
                continue
            wake.clear()
            for _ in range(1000):  # the listener runs just before the message is queued
                msg = test.msgq_pop()
                if msg is not None:
                    break
                time.sleep(0)
            while msg is not None:
                test.test_int = msg.test_int
                test.write()
                msg = test.msgq_pop()

    wt = threading.Thread(target=writer_thread, daemon=True)
    wt.start()
    multi: list[Any] = []
    print(json.dumps({"ready": True, "frame": size}), flush=True)
    for line in sys.stdin:
        words = line.split()
        if not words or words[0] == "quit":
            break
        cmd, n = words[0], int(words[1]) if len(words) > 1 else 0
        if cmd == "p7":  # alternate: one update, one raw put, paced
            gap = float(words[2]) if len(words) > 2 else 0.0005
            raw_pub = p7l_pub if len(words) > 3 and words[3] == "local" else p7_pub
            for _ in range(n):
                pose.set_element("translation", 0, _perf())
                pose.write()
                time.sleep(gap)
                _T0.pack_into(raw, 0, _perf())
                raw_pub.put(bytes(raw))
                time.sleep(gap)
        elif cmd == "unix":  # unix N GAP PATH: the floor, a plain Unix socket to the parent
            gap = float(words[2])
            with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
                s.connect(words[3])
                for _ in range(n):
                    _T0.pack_into(raw, 0, _perf())
                    s.sendall(raw)
                    time.sleep(2 * gap)
        elif cmd == "p9":
            t0 = _perf()
            for i in range(n):
                pose.visibility_history = i & 0x7FFFFFFF
                pose.write()
            print(json.dumps({"sent": n, "seconds": _perf() - t0}), flush=True)
            continue
        elif cmd == "open":  # open N writers Multi0.. (scaling: many interfaces)
            for i in range(len(multi), n):
                multi.append(bb.open_for_writing(Position3DInterface, f"Multi{i}", owner="bench"))
        elif cmd == "multi":  # multi N SECONDS: the first N of them written at 100 Hz each
            ws = multi[:n]
            due = _perf()
            end = due + float(words[2])
            while due < end:
                for w in ws:
                    w.set_element("translation", 0, _perf())
                    w.write()
                due += 0.01
                delay = due - _perf()
                if delay > 0:
                    time.sleep(delay)
        elif cmd == "p9raw":
            payload = bytes(raw)
            t0 = _perf()
            for _ in range(n):
                p9_pub.put(payload)
            print(json.dumps({"sent": n, "seconds": _perf() - t0}), flush=True)
            continue
        print(json.dumps({"done": cmd}), flush=True)
    stop.set()
    wt.join(5)
    undeclare(echo, p7l_pub)
    app.stop()


# ====================================================================== this side


class _Pair:
    """The child process and this side's remote blackboard and raw subscriptions."""

    def __init__(self, quick: bool, local: bool = False) -> None:
        from fawkes.net import RemoteBlackBoard, local_endpoint

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        # A private runtime directory for the child's local socket (P7local).
        self.runtime = tempfile.mkdtemp(prefix="fawkes-bench-")
        self.port = port
        env = dict(os.environ, PYTHONPATH=str(REPO / "src"), XDG_RUNTIME_DIR=self.runtime)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "bench.net", "--serve", str(port)],
            cwd=REPO,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            env=env,
        )
        self.answers: list[dict[str, Any]] = []
        self._answer = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()
        first = self.wait_answer(20.0)
        self.frame = int(first["frame"])
        self.local = local
        if local:  # the hub's owner-only Unix socket: data over the same-machine link
            self.bb = RemoteBlackBoard(
                local_endpoint(INSTANCE, Path(self.runtime) / "fawkes"), INSTANCE, timeout=10.0
            )
            if self.bb.data_path != "local":
                raise RuntimeError("P7local: the remote blackboard got no same-machine link")
        else:  # P7, P8, P9 measure the Zenoh path: no same-machine link
            self.bb = RemoteBlackBoard(
                f"tcp/127.0.0.1:{port}", INSTANCE, timeout=10.0, local_link=False
            )

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            try:
                obj = json.loads(line)
            except ValueError:
                continue
            with self._answer:
                self.answers.append(obj)
                self._answer.notify_all()

    def wait_answer(self, timeout: float = 60.0) -> dict[str, Any]:
        with self._answer:
            if not self._answer.wait_for(lambda: bool(self.answers), timeout):
                raise RuntimeError("the benchmark child process did not answer")
            return self.answers.pop(0)

    def command(self, *words: object, timeout: float = 120.0) -> dict[str, Any]:
        assert self.proc.stdin is not None
        self.proc.stdin.write(" ".join(str(w) for w in words) + "\n")
        self.proc.stdin.flush()
        return self.wait_answer(timeout)

    def close(self) -> None:
        try:
            self.bb.close()
        finally:
            if self.proc.poll() is None and self.proc.stdin is not None:
                try:
                    self.proc.stdin.write("quit\n")
                    self.proc.stdin.close()
                    self.proc.wait(10)
                except (OSError, subprocess.TimeoutExpired):
                    pass
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait(10)
            if self.proc.stdout is not None:
                self.proc.stdout.close()
            shutil.rmtree(self.runtime, ignore_errors=True)


def _pair(ctx: Context, local: bool = False) -> _Pair:
    def factory() -> Iterator[_Pair]:
        pair = _Pair(ctx.quick, local)
        try:
            yield pair
        finally:
            pair.close()

    return ctx.fixture("net-pair-local" if local else "net-pair", factory)


def _listener(on_refreshed: Any) -> Any:
    from fawkes.blackboard import BlackBoardInterfaceListener

    class L(BlackBoardInterfaceListener):
        def bb_interface_data_refreshed(self, iface: Any) -> None:
            on_refreshed(iface)

    return L("bench")


def _ratio_note(value: float, reference: float, unit: str) -> str:
    return f"{value / reference:,.0f}x C++ Fawkes' {reference:,.0f} {unit}"


# ====================================================================== P7


def _p7(ctx: Context) -> Measurement:
    return _one_way(ctx, _pair(ctx))


def _p7local(ctx: Context) -> Measurement:
    pair = _pair(ctx, local=True)
    m = _one_way(ctx, pair, "same machine: the local link; baseline over the Unix socket: ")
    floor = _unix_floor(ctx, pair)  # what a plain Unix socket between the two costs
    m.extra["unix_p50"] = round(statistics.median(floor), 1)
    m.extra["unix_p99"] = round(percentile(floor, 99), 1)
    return m


def _unix_floor(ctx: Context, pair: _Pair) -> list[float]:
    """One-way latencies of frame-sized records over a plain Unix socket, child -> here,
    paced like P7's updates (the floor under the same-machine link)."""
    path = os.path.join(pair.runtime, "floor.sock")
    size = pair.frame
    lat: list[float] = []
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as listener:
        listener.bind(path)
        listener.listen(1)
        listener.settimeout(30.0)
        box: dict[str, socket.socket] = {}

        def receive() -> None:
            conn, _ = listener.accept()
            box["conn"] = conn
            buf = bytearray(size * 64)
            view = memoryview(buf)
            have = 0
            while True:
                got = conn.recv_into(view[have:])
                t1 = _perf()
                if not got:
                    return
                have += got
                while have >= size:  # paced: one record per recv but split if not
                    lat.append((t1 - _T0.unpack_from(buf, 0)[0]) * 1e6)
                    buf[: have - size] = buf[size:have]
                    have -= size

        t = threading.Thread(target=receive, daemon=True)
        t.start()
        pair.command("unix", ctx.scale(1000, 20), 0.0005, path)
        t.join(10.0)
        if "conn" in box:
            box["conn"].close()
    return lat


def _one_way(ctx: Context, pair: _Pair, what: str = "") -> Measurement:
    """P7 and P7local: a remote update's one-way latency against a raw Zenoh put."""
    from fawkes.interfaces import Position3DInterface

    bb = pair.bb
    n = ctx.scale(3000, 100)
    subject: list[float] = []
    baseline: list[float] = []
    r: Any = bb.open_for_reading(Position3DInterface, "Bench", owner="bench-p7")

    def on_update(iface: Any) -> None:
        t1 = _perf()
        iface.read()
        subject.append((t1 - iface.get_element("translation", 0)) * 1e6)

    def on_raw(sample: Any) -> None:
        t1 = _perf()
        baseline.append((t1 - _T0.unpack_from(sample.payload.to_bytes(), 0)[0]) * 1e6)

    lst = _listener(on_update)
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    sub = bb.session.declare_subscriber(RAW_P7, on_raw)
    try:
        time.sleep(0.2)  # the subscriptions reach the child
        which = "local" if pair.local else "net"
        pair.command("p7", ctx.scale(200, 20), 0.0005, which)  # warm-up
        subject.clear()
        baseline.clear()
        pair.command("p7", n, 0.0005, which)
        time.sleep(0.05)
    finally:
        bb.unregister_listener(lst)
        undeclare(sub)
        bb.close(r)
    value = statistics.median(subject)
    base = statistics.median(baseline)
    return Measurement(
        value=value,
        baseline=base,
        baseline_name=f"{what}raw Zenoh one-way, {pair.frame} B",
        p99=percentile(subject, 99),
        extra={
            "n": len(subject),
            "raw_n": len(baseline),
            "raw_p99": round(percentile(baseline, 99), 1),
        },
    )


# ====================================================================== P8


def _p8(ctx: Context) -> Measurement:
    from fawkes.interfaces import TestInterface

    pair = _pair(ctx)
    bb = pair.bb
    n = ctx.scale(2000, 50)
    r: Any = bb.open_for_reading(TestInterface, "Bench", owner="bench-p8")
    seen = threading.Event()
    want = [0]

    def on_update(iface: Any) -> None:
        iface.read()
        if iface.test_int == want[0]:
            seen.set()

    pong = threading.Event()
    lst = _listener(on_update)
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    sub = bb.session.declare_subscriber(RAW_PONG, lambda s: pong.set())
    ping = bb.session.declare_publisher(RAW_PING, express=True)
    payload = bytes(TestInterface.SetTestIntMessage.data_size() + 84)
    subject: list[float] = []
    baseline: list[float] = []
    try:
        time.sleep(0.2)
        for i in range(1, n + ctx.scale(100, 5) + 1):
            want[0] = i
            seen.clear()
            t0 = _perf()
            r.msgq_enqueue(TestInterface.SetTestIntMessage(test_int=i))
            if not seen.wait(2.0):
                raise RuntimeError(f"P8: the writer did not answer message {i}")
            t1 = _perf()
            pong.clear()
            t2 = _perf()
            ping.put(payload)
            if not pong.wait(2.0):
                raise RuntimeError("P8: no raw pong")
            t3 = _perf()
            if i > ctx.scale(100, 5):  # after the warm-up
                subject.append((t1 - t0) * 1e3)
                baseline.append((t3 - t2) * 1e3)
    finally:
        bb.unregister_listener(lst)
        undeclare(sub)
        undeclare(ping)
        bb.close(r)
    value = statistics.median(subject)
    return Measurement(
        value=value,
        baseline=statistics.median(baseline),
        baseline_name="raw Zenoh ping-pong",
        p99=percentile(subject, 99),
        extra={"n": len(subject), "vs_cxx": f"{91 / value:,.0f}x faster than C++ Fawkes' 91 ms"},
    )


# ====================================================================== P9


def _p9(ctx: Context) -> Measurement:
    from fawkes.interfaces import Position3DInterface

    pair = _pair(ctx)
    bb = pair.bb
    n = ctx.scale(30_000, 2_000)
    rounds = ctx.scale(3, 1)
    r: Any = bb.open_for_reading(Position3DInterface, "Bench", owner="bench-p9")
    stamps: list[float] = []

    def on_update(iface: Any) -> None:
        stamps.append(_perf())

    def on_raw(sample: Any) -> None:
        stamps.append(_perf())

    def rate(cmd: str) -> tuple[float, int]:
        stamps.clear()
        sent = pair.command(cmd, n)["sent"]
        last = -1
        deadline = time.monotonic() + 10.0
        while len(stamps) != last and time.monotonic() < deadline:  # until arrivals stop
            last = len(stamps)
            time.sleep(0.1)
        got = list(stamps)
        if len(got) < 2:
            raise RuntimeError(f"P9: only {len(got)} of {sent} updates arrived")
        return (len(got) - 1) / (got[-1] - got[0]), len(got)

    lst = _listener(on_update)
    lst.bbil_add_data_interface(r)
    bb.register_listener(lst)
    sub = bb.session.declare_subscriber(RAW_P9, on_raw)
    ours: list[float] = []
    raws: list[float] = []
    received: list[int] = []
    try:
        time.sleep(0.2)
        pair.command("p9", ctx.scale(2000, 200))  # warm-up
        time.sleep(0.2)
        for k in range(rounds):  # alternate the order; only one kind flows per round
            for cmd in ("p9", "p9raw") if k % 2 == 0 else ("p9raw", "p9"):
                v, got = rate(cmd)
                if cmd == "p9":
                    ours.append(v)
                    received.append(got)
                else:
                    raws.append(v)
    finally:
        bb.unregister_listener(lst)
        undeclare(sub)
        bb.close(r)
    value = statistics.median(ours)
    return Measurement(
        value=value,
        baseline=statistics.median(raws),
        baseline_name=f"raw Zenoh puts, {pair.frame} B",
        extra={
            "sent": n,
            "received": int(statistics.median(received)),
            "vs_cxx": _ratio_note(value, 2500, "updates/s"),
        },
    )


BENCHMARKS = [
    Benchmark(
        "P7",
        "remote update: write -> remote listener (Zenoh, loopback)",
        "us",
        Target(max_ratio=1.2),
        _p7,
    ),
    Benchmark(
        "P7local",
        "remote update between two processes on one machine (same-machine link)",
        "us",
        Target(max_value=60.0, max_p99=400.0),
        _p7local,
    ),
    Benchmark(
        "P8",
        "remote message round trip: enqueue -> writer writes -> reader sees",
        "ms",
        Target(max_value=0.5, max_ratio=1.5, reference="C++ Fawkes: ~91 ms"),
        _p8,
    ),
    Benchmark(
        "P9",
        "remote update throughput, one writer -> one remote reader",
        "updates/s",
        Target(min_value=20_000, min_ratio=0.3, reference="C++ Fawkes: ~2 500/s"),
        _p9,
    ),
]


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--serve":
        serve(int(sys.argv[2]))
    else:
        print(__doc__)
