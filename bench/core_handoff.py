"""Cost of the thread hand-off the threaded main loop is built on (prints only, not a test).

Measures, interleaved in rounds so that every figure sees the same machine load:

- ``condition``: one ``threading.Condition`` ping-pong round trip between two threads (the
  SPEC §23 P4 baseline unit: an iteration needs at least 15 of them);
- ``wakeup``: one ``Thread.wakeup(done)`` -> ``loop()`` -> ``done`` round trip to a
  WAIT_FOR_WAKEUP fawkes thread with a no-op loop, the caller waiting on a Lock semaphore;
- ``p4 main-driven``: 10 hooks x 2 no-op threads woken with ``wakeup_if_idle(done)``, the
  caller waiting per hook until both called back (a lower bound for a P4 executor that
  drives every hook from its own thread);
- ``p4 chained``: the same, but the last done callback of a hook wakes the next hook itself
  (in the fawkes thread), so the caller starts the iteration and waits once;
- ``15 x condition``: 15 Condition round trips, the P4 baseline.

Run: ``.venv/bin/python bench/core_handoff.py [rounds]``.
"""

from __future__ import annotations

import statistics
import sys
import threading
import time
from collections.abc import Callable

from fawkes.core import OpMode, Thread

_perf = time.perf_counter


class _NoOp(Thread):
    def loop(self) -> None:
        pass


def _start_group(prefix: str, hooks: int, per_hook: int) -> list[list[Thread]]:
    groups: list[list[Thread]] = [
        [_NoOp(f"{prefix}-h{h}-t{i}", OpMode.WAIT_FOR_WAKEUP) for i in range(per_hook)]
        for h in range(hooks)
    ]
    for g in groups:
        for t in g:
            t.start()
    return groups


def _stop_group(groups: list[list[Thread]]) -> None:
    for g in groups:
        for t in g:
            t.stop()
    for g in groups:
        for t in g:
            t.join()


class ConditionPingPong:
    """A worker thread answering each ping (turn=1) with a pong (turn=0) on one Condition."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.turn = 0
        self.stopping = False
        self.worker = threading.Thread(target=self._serve, daemon=True)
        self.worker.start()

    def _serve(self) -> None:
        cond = self.cond
        with cond:
            while True:
                while self.turn != 1 and not self.stopping:
                    cond.wait()
                if self.stopping:
                    return
                self.turn = 0
                cond.notify()

    def round_trip(self) -> None:
        cond = self.cond
        with cond:
            self.turn = 1
            cond.notify()
            while self.turn != 0:
                cond.wait()

    def close(self) -> None:
        with self.cond:
            self.stopping = True
            self.cond.notify()
        self.worker.join()


class WakeupRoundTrip:
    """``wakeup(done)`` to one no-op WAIT_FOR_WAKEUP thread, waiting on a Lock semaphore."""

    def __init__(self) -> None:
        self.thread = _NoOp("bench-noop", OpMode.WAIT_FOR_WAKEUP)
        self.thread.start()
        self.sem = threading.Lock()
        self.sem.acquire()

    def _done(self, _t: Thread) -> None:
        self.sem.release()

    def round_trip(self) -> None:
        self.thread.wakeup(self._done)
        self.sem.acquire()

    def close(self) -> None:
        self.thread.stop()
        self.thread.join()


class MainDriven:
    """Hooks woken one after another by the caller, which waits for each hook's callbacks."""

    def __init__(self, hooks: int = 10, per_hook: int = 2) -> None:
        self.groups = _start_group("bench-md", hooks, per_hook)
        self.sem = threading.Lock()
        self.sem.acquire()
        self.count_lock = threading.Lock()
        self.remaining = 0

    def _done(self, _t: Thread) -> None:
        with self.count_lock:
            self.remaining -= 1
            last = self.remaining == 0
        if last:
            self.sem.release()

    def iteration(self) -> None:
        for g in self.groups:
            self.remaining = len(g)
            for t in g:
                t.wakeup_if_idle(self._done)
            self.sem.acquire()

    def close(self) -> None:
        _stop_group(self.groups)


class Chained:
    """Hooks woken by the last done callback of the previous hook; the caller waits once."""

    def __init__(self, hooks: int = 10, per_hook: int = 2) -> None:
        self.groups = _start_group("bench-ch", hooks, per_hook)
        self.sem = threading.Lock()
        self.sem.acquire()
        self.count_lock = threading.Lock()
        self.remaining = 0
        self.hook = 0

    def _wake_hook(self, h: int) -> None:
        group = self.groups[h]
        self.remaining = len(group)
        self.hook = h
        for t in group:
            t.wakeup_if_idle(self._done)

    def _done(self, _t: Thread) -> None:
        with self.count_lock:
            self.remaining -= 1
            last = self.remaining == 0
        if last:
            nxt = self.hook + 1
            if nxt < len(self.groups):
                self._wake_hook(nxt)
            else:
                self.sem.release()

    def iteration(self) -> None:
        self._wake_hook(0)
        self.sem.acquire()

    def close(self) -> None:
        _stop_group(self.groups)


def _measure(fn: Callable[[], None], n: int, out: list[float]) -> None:
    for _ in range(n):
        start = _perf()
        fn()
        out.append(_perf() - start)


def _row(label: str, samples: list[float]) -> str:
    s = sorted(samples)
    p99 = s[min(len(s) - 1, int(len(s) * 0.99))]
    med, mean = statistics.median(s) * 1e6, statistics.fmean(s) * 1e6
    return f"{label:<36}{med:>10.2f}{mean:>10.2f}{p99 * 1e6:>10.2f}"


def main() -> None:
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    cond, wake, md, ch = ConditionPingPong(), WakeupRoundTrip(), MainDriven(), Chained()
    s_cond: list[float] = []
    s_wake: list[float] = []
    s_md: list[float] = []
    s_ch: list[float] = []
    s_15: list[float] = []

    def fifteen() -> None:
        for _ in range(15):
            cond.round_trip()

    try:
        for fn in (cond.round_trip, wake.round_trip, md.iteration, ch.iteration):
            _measure(fn, 200, [])  # warm up
        for _ in range(rounds):
            _measure(cond.round_trip, 1000, s_cond)
            _measure(wake.round_trip, 1000, s_wake)
            _measure(md.iteration, 100, s_md)
            _measure(ch.iteration, 100, s_ch)
            _measure(fifteen, 100, s_15)
    finally:
        for b in (cond, wake, md, ch):
            b.close()
    med = statistics.median
    print(f"{'figure (us)':<36}{'median':>10}{'mean':>10}{'p99':>10}")
    print(_row("Condition ping-pong round trip", s_cond))
    print(_row("wakeup(done) -> loop -> done", s_wake))
    print(f"{'  ratio to Condition round trip':<36}{med(s_wake) / med(s_cond):>10.2f}")
    print(_row("15 Condition round trips (P4 base)", s_15))
    print(_row("10 hooks x 2 threads, main-driven", s_md))
    print(f"{'  ratio to 15 round trips':<36}{med(s_md) / med(s_15):>10.2f}")
    print(_row("10 hooks x 2 threads, chained", s_ch))
    print(f"{'  ratio to 15 round trips':<36}{med(s_ch) / med(s_15):>10.2f}")


if __name__ == "__main__":
    main()
