"""Fawkes network protocol figures: remote update throughput and message round trip.

Two processes, as in a mixed C++/Python system: a child process runs a fawkes-py application
with the ``fawkesnet`` plugin (SPEC §15.1), and a raw TCP echo server; this process connects
:class:`~fawkes.netcomm.FawkesRemoteBlackBoard` instances to it. Interface classes come from the
XML corpus beside the repository, so the hashes are those of C++ Fawkes.

- ``P9fawkes`` — updates/s, one remote writer → one remote reader through the server
  (``write()`` → ``DATA_CHANGED`` → server ``write()`` → ``DATA_CHANGED`` to the reader's
  connection → its data listener). Baseline: raw TCP throughput of frames of the same size
  sent one ``send`` each through the child's echo server (the same path: here → child →
  here).
- ``P8fawkes`` — message round trip: the reader enqueues ``SetTestIntMessage``, the writer's
  message listener writes the value, the reader's data listener sees it (four one-way trips
  through the server). Baseline: raw TCP ping-pong of a frame-sized message with the child's
  echo server (one round trip).

C++ Fawkes reaches about 2 500 updates/s and a ~91 ms message round trip here (Nagle and
delayed ACKs: it writes header and payload in two calls).

``P9fawkes`` also reports the CPU time per update of each process (medians of the rounds):
``client_cpu_us`` (this process: the writer, both clients' network threads and the reader's
event thread) and ``server_cpu_us`` (the child). On a shared machine the rate of a round
swings with what else runs; the CPU per update does not, so it is the figure to compare.
"""

from __future__ import annotations

import json
import socket
import statistics
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

if __package__ in (None, ""):  # run as a script (the child process)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.harness import Benchmark, Context, Measurement, Target, percentile

__all__ = ["BENCHMARKS"]

REPO = Path(__file__).resolve().parents[1]
CORPUS = REPO / ".." / "shared" / "fawkes-interfaces"
FRAME = 84  # a DATA_CHANGED frame of TestInterface: 8 header + 16 serial + 4 size + 64 data


# ====================================================================== child process


def _echo_server(stop: threading.Event) -> tuple[socket.socket, threading.Thread]:
    srv = socket.create_server(("127.0.0.1", 0))
    srv.settimeout(0.1)

    def serve_one(conn: socket.socket) -> None:
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        with conn:
            while data := conn.recv(65536):
                conn.sendall(data)

    def accept() -> None:
        while not stop.is_set():
            try:
                conn, _ = srv.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            conn.settimeout(None)
            threading.Thread(target=serve_one, args=(conn,), daemon=True).start()

    t = threading.Thread(target=accept, daemon=True)
    t.start()
    return srv, t


def serve() -> None:
    """The child: fawkesnet + echo server; ports on stdout; runs until stdin closes."""
    from fawkes.app import Application
    from fawkes.config import Configuration
    from fawkes.interface import registry
    from fawkes.plugins.fawkesnet import LISTEN_KEY

    registry.add_path(CORPUS)
    cfg = Configuration()
    cfg.set_string(LISTEN_KEY, "127.0.0.1:0")
    # the server's start-up INFO line would land in the bench table; warnings still show
    cfg.set_string("/fawkes/logging/level", "warn")
    app = Application(cfg)
    app.plugin_manager.load("fawkesnet")
    thread: Any = app.plugin_manager.threads_of("fawkesnet")[0]
    stop = threading.Event()
    echo, echo_thread = _echo_server(stop)
    print(json.dumps({"fawkesnet": thread.server.port, "echo": echo.getsockname()[1]}), flush=True)
    for line in sys.stdin:  # "cpu": this process's CPU seconds so far; EOF: stop
        if line.strip() == "cpu":
            print(json.dumps(time.process_time()), flush=True)
    stop.set()
    echo_thread.join()
    echo.close()
    app.stop()


# ====================================================================== fixture


class _Child:
    """The running child: its ports, and its CPU time on request."""

    def __init__(self, proc: subprocess.Popen[str], ports: dict[str, int]) -> None:
        self._proc = proc
        self.ports = ports

    def cpu(self) -> float:
        """The child's CPU seconds so far (all its threads)."""
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._proc.stdin.write("cpu\n")
        self._proc.stdin.flush()
        seconds: float = json.loads(self._proc.stdout.readline())
        return seconds


def _child() -> Iterator[_Child]:
    proc = subprocess.Popen(
        [sys.executable, str(Path(__file__).resolve()), "--serve"],
        cwd=REPO,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None and proc.stdin is not None
    try:
        ports: dict[str, int] = json.loads(proc.stdout.readline())
        yield _Child(proc, ports)
    finally:
        proc.stdin.close()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _server(ctx: Context) -> _Child:
    from fawkes.interface import registry

    registry.add_path(CORPUS)
    return ctx.fixture("netcomm_child", _child)


def _echo_conn(port: int) -> socket.socket:
    s = socket.create_connection(("127.0.0.1", port))
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s


def _recv_exactly(s: socket.socket, n: int) -> None:
    got = 0
    while got < n:
        data = s.recv(min(65536, n - got))
        if not data:
            raise RuntimeError("echo server closed the connection")
        got += len(data)


# ====================================================================== P9fawkes


def _raw_throughput(port: int, n: int) -> float:
    """Frames/s of ``n`` 84-byte sends through the echo server, counted on return."""
    s = _echo_conn(port)
    try:
        chunk = bytes(FRAME)
        done = threading.Event()

        def reader() -> None:
            _recv_exactly(s, n * FRAME)
            done.set()

        t = threading.Thread(target=reader)
        t0 = time.perf_counter()
        t.start()
        for _ in range(n):
            s.send(chunk)
        done.wait(60)
        elapsed = time.perf_counter() - t0
        t.join()
        return n / elapsed
    finally:
        s.close()


def _p9(ctx: Context) -> Measurement:
    from fawkes.blackboard import BBIL_FLAG_DATA, BlackBoardInterfaceListener
    from fawkes.netcomm import FawkesRemoteBlackBoard

    child = _server(ctx)
    ports = child.ports
    n = ctx.scale(20_000, 1_000)
    rounds = ctx.scale(5, 2)

    class Counter(BlackBoardInterfaceListener):
        def __init__(self) -> None:
            super().__init__("bench")
            self.count = 0
            self.target = 0
            self.done = threading.Event()

        def bb_interface_data_changed(self, iface: Any) -> None:
            self.count += 1
            if self.count >= self.target:
                self.done.set()

    wbb = FawkesRemoteBlackBoard("127.0.0.1", ports["fawkesnet"])
    rbb = FawkesRemoteBlackBoard("127.0.0.1", ports["fawkesnet"])
    rates: list[float] = []
    base: list[float] = []
    client_cpu: list[float] = []
    server_cpu: list[float] = []
    try:
        w: Any = wbb.open_for_writing("TestInterface", "bench-p9")
        r: Any = rbb.open_for_reading("TestInterface", "bench-p9")
        counter = Counter()
        counter.bbil_add_data_interface(r)
        rbb.register_listener(counter, BBIL_FLAG_DATA)
        value = 0
        for k in range(rounds + 1):  # the first round warms up
            counter.count, counter.target = 0, n
            counter.done.clear()
            s0 = child.cpu()
            c0 = time.process_time()
            t0 = time.perf_counter()
            for _ in range(n):
                value += 1
                w.test_int = value
                w.write()
            if not counter.done.wait(120):
                raise RuntimeError(f"P9fawkes: {counter.count} of {n} updates arrived")
            rate = n / (time.perf_counter() - t0)
            c1 = time.process_time()
            s1 = child.cpu()
            raw = _raw_throughput(ports["echo"], n)
            if k:
                rates.append(rate)
                base.append(raw)
                client_cpu.append((c1 - c0) * 1e6 / n)
                server_cpu.append((s1 - s0) * 1e6 / n)
        r.read()
        if r.test_int != value:
            raise RuntimeError("P9fawkes: the reader does not have the last value")
    finally:
        wbb.shutdown()
        rbb.shutdown()
    med = statistics.median(rates)
    raw_med = statistics.median(base)
    return Measurement(
        value=med,
        baseline=raw_med,
        baseline_name=f"raw TCP: {FRAME} B frames through the same two processes",
        ratio=raw_med / med,
        extra={
            "n": n,
            "best": max(rates),
            "rounds": rounds,
            "client_cpu_us": statistics.median(client_cpu),
            "server_cpu_us": statistics.median(server_cpu),
        },
    )


# ====================================================================== P8fawkes


def _raw_rtt(port: int, n: int, size: int) -> list[float]:
    s = _echo_conn(port)
    try:
        msg = bytes(size)
        out: list[float] = []
        for _ in range(n):
            t0 = time.perf_counter()
            s.sendall(msg)
            _recv_exactly(s, size)
            out.append((time.perf_counter() - t0) * 1e3)
        return out
    finally:
        s.close()


def _p8(ctx: Context) -> Measurement:
    from fawkes.blackboard import BlackBoardInterfaceListener
    from fawkes.netcomm import FawkesRemoteBlackBoard

    ports = _server(ctx).ports
    n = ctx.scale(500, 30)

    class Answer(BlackBoardInterfaceListener):
        """The writer: writes the value of each SetTestIntMessage at once."""

        def bb_interface_message_received(self, iface: Any, msg: Any) -> bool:
            iface.test_int = msg.test_int
            iface.write()
            return False

    class Seen(BlackBoardInterfaceListener):
        def __init__(self) -> None:
            super().__init__("bench-seen")
            self.want = -1
            self.event = threading.Event()

        def bb_interface_data_changed(self, iface: Any) -> None:
            iface.read()
            if iface.test_int == self.want:
                self.event.set()

    wbb = FawkesRemoteBlackBoard("127.0.0.1", ports["fawkesnet"])
    rbb = FawkesRemoteBlackBoard("127.0.0.1", ports["fawkesnet"])
    times: list[float] = []
    try:
        w: Any = wbb.open_for_writing("TestInterface", "bench-p8")
        r: Any = rbb.open_for_reading("TestInterface", "bench-p8")
        answer = Answer("bench-answer")
        answer.bbil_add_message_interface(w)
        wbb.register_listener(answer)
        seen = Seen()
        seen.bbil_add_data_interface(r)
        rbb.register_listener(seen)
        msg_cls = r.SetTestIntMessage
        for i in range(1, n + ctx.scale(50, 5) + 1):
            seen.want = i
            seen.event.clear()
            t0 = time.perf_counter()
            r.msgq_enqueue(msg_cls(test_int=i))
            if not seen.event.wait(10):
                raise RuntimeError(f"P8fawkes: no answer to message {i}")
            if i > ctx.scale(50, 5):
                times.append((time.perf_counter() - t0) * 1e3)
    finally:
        wbb.shutdown()
        rbb.shutdown()
    base = _raw_rtt(ports["echo"], n, 140)
    return Measurement(
        value=statistics.median(times),
        baseline=statistics.median(base),
        baseline_name="raw TCP ping-pong of 140 B with the same two processes",
        p99=percentile(times, 99),
        extra={"n": n, "best": min(times), "raw_p99": percentile(base, 99)},
    )


BENCHMARKS = [
    Benchmark(
        id="P8fawkes",
        figure="Fawkes protocol: message round trip (enqueue -> writer writes -> reader sees)",
        unit="ms",
        target=Target(max_value=1.0, reference="C++ Fawkes: ~91 ms"),
        run=_p8,
    ),
    Benchmark(
        id="P9fawkes",
        figure="Fawkes protocol: remote update throughput, remote writer -> remote reader",
        unit="updates/s",
        target=Target(min_value=60_000.0, reference="C++ Fawkes: ~2 500/s"),
        run=_p9,
    ),
]


if __name__ == "__main__" and "--serve" in sys.argv:
    serve()
