"""Concurrent use of the local blackboard (SPEC §3 atomic read/write and thread safety).

Every loop is bounded in count and time; every thread is joined.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from fawkes.errors import WriterActiveError

RUN_SECONDS = 1.5
JOIN_SECONDS = 10.0


def _start(name: str, target: Callable[[], None], errors: list[BaseException]) -> threading.Thread:
    def run() -> None:
        try:
            target()
        except BaseException as e:  # reported by the test thread
            errors.append(e)

    t = threading.Thread(target=run, name=name, daemon=True)
    t.start()
    return t


def _join_all(threads: list[threading.Thread]) -> None:
    deadline = time.monotonic() + JOIN_SECONDS
    for t in threads:
        t.join(max(0.0, deadline - time.monotonic()))
    assert not [t.name for t in threads if t.is_alive()]


def _fill(w, n: int) -> None:
    """Set every field of a Position3DInterface writer to the counter ``n``."""
    v = float(n)
    w.frame = str(n)
    w.visibility_history = n
    w.rotation = (v, v, v, v)
    w.translation = (v, v, v)
    w.covariance = (v,) * 36


def _value_of(r) -> int:
    """The counter all fields of the private copy hold; AssertionError on a torn block."""
    n = r.visibility_history
    v = float(n)
    frame = r.frame
    assert frame == (str(n) if n else ""), f"frame {frame!r} vs history {n}"
    assert r.rotation == (v,) * 4, f"rotation {r.rotation} vs {n}"
    assert r.translation == (v,) * 3, f"translation {r.translation} vs {n}"
    assert r.covariance == (v,) * 36, f"covariance vs {n}"
    return n


def test_readers_never_see_a_torn_block(bb, pos_cls) -> None:
    errors: list[BaseException] = []
    stop = threading.Event()
    writer_ready = threading.Event()
    seen: dict[str, set[int]] = {}
    written = [0]

    def writer() -> None:
        w = bb.open_for_writing(pos_cls, "Pose")
        writer_ready.set()
        try:
            n = 0
            while not stop.is_set() and n < 2_000_000:
                n += 1
                _fill(w, n)
                w.write()
            written[0] = n
        finally:
            w.close()

    def reader(name: str) -> Callable[[], None]:
        def run() -> None:
            writer_ready.wait(JOIN_SECONDS)
            r = bb.open_for_reading(pos_cls, "Pose")
            values: set[int] = set()
            seen[name] = values
            try:
                for _ in range(2_000_000):
                    if stop.is_set():
                        break
                    r.read()
                    values.add(_value_of(r))
            finally:
                r.close()

        return run

    threads = [_start("PoseWriter", writer, errors)]
    threads += [_start(f"PoseReader{i}", reader(f"PoseReader{i}"), errors) for i in range(3)]
    deadline = time.monotonic() + RUN_SECONDS
    while time.monotonic() < deadline and not errors:
        time.sleep(0.02)
    stop.set()
    _join_all(threads)
    assert errors == []
    assert written[0] > 1
    assert len(seen) == 3
    for values in seen.values():
        assert len(values) > 1  # the readers really raced with the writer
    assert bb.list_all() == []


def test_reader_opened_during_writes_starts_with_whole_block(bb, pos_cls) -> None:
    errors: list[BaseException] = []
    stop = threading.Event()
    w = bb.open_for_writing(pos_cls, "Pose")

    def writer() -> None:
        n = 0
        while not stop.is_set() and n < 2_000_000:
            n += 1
            _fill(w, n)
            w.write()

    t = _start("PoseWriter", writer, errors)
    try:
        deadline = time.monotonic() + RUN_SECONDS / 3
        opened = 0
        while time.monotonic() < deadline and opened < 100_000 and not errors:
            r = bb.open_for_reading(pos_cls, "Pose")
            _value_of(r)  # the copy taken at open is one whole published block
            r.close()
            opened += 1
    finally:
        stop.set()
        _join_all([t])
    assert errors == []
    assert opened > 0


def test_concurrent_enqueue_keeps_per_reader_order_and_ids(bb, test_cls) -> None:
    errors: list[BaseException] = []
    per_sender = 200
    senders = 4
    w = bb.open_for_writing(test_cls, "Cmd")
    start = threading.Barrier(senders)

    def sender() -> None:
        r = bb.open_for_reading(test_cls, "Cmd")
        start.wait(JOIN_SECONDS)
        ids = [r.msgq_enqueue(test_cls.SetTestIntMessage(test_int=i)) for i in range(per_sender)]
        assert ids == list(range(1, per_sender + 1))

    threads = [_start(f"Sender{i}", sender, errors) for i in range(senders)]
    received = []
    deadline = time.monotonic() + RUN_SECONDS * 4
    while len(received) < senders * per_sender and time.monotonic() < deadline and not errors:
        m = w.msgq_pop()
        if m is None:
            time.sleep(0.0005)
        else:
            received.append(m)
    _join_all(threads)
    received.extend(w.messages())
    assert errors == []
    assert len(received) == senders * per_sender
    by_sender: dict[object, list[tuple[int, int]]] = {}
    for m in received:
        by_sender.setdefault(m.sender_id(), []).append((m.id(), m.test_int))
    assert len(by_sender) == senders
    for seq in by_sender.values():
        assert seq == [(i + 1, i) for i in range(per_sender)]


def test_concurrent_open_close_leaves_consistent_list(bb, test_cls, observer_cls) -> None:
    errors: list[BaseException] = []
    workers = 6
    rounds = 150
    obs = observer_cls("O")
    obs.bbio_add_observed_create("TestInterface", "*")
    obs.bbio_add_observed_destroy("TestInterface", "*")
    bb.register_observer(obs)
    active_writers = [0]
    max_writers = [0]
    count_lock = threading.Lock()
    barrier = threading.Barrier(workers)
    kept: list[object] = []

    def worker(k: int) -> Callable[[], None]:
        def run() -> None:
            barrier.wait(JOIN_SECONDS)
            for i in range(rounds):
                shared = bb.open_for_reading(test_cls, "Shared")
                own = bb.open_for_writing(test_cls, f"Own{k}")
                try:
                    contested = bb.open_for_writing(test_cls, "Contested")
                except WriterActiveError:
                    contested = None
                if contested is not None:
                    with count_lock:
                        active_writers[0] += 1
                        max_writers[0] = max(max_writers[0], active_writers[0])
                    contested.test_int = i
                    contested.write()
                    with count_lock:
                        active_writers[0] -= 1
                    contested.close()
                own.test_int = i
                own.write()
                own.close()
                shared.close()
            with count_lock:
                kept.append(bb.open_for_reading(test_cls, "Shared", owner=f"Keeper{k}"))

        return run

    threads = [_start(f"OpenClose{k}", worker(k), errors) for k in range(workers)]
    _join_all(threads)
    assert errors == []
    assert max_writers[0] == 1
    [info] = bb.list_all()
    assert info.uid == "TestInterface::Shared"
    assert info.num_readers == workers
    assert info.has_writer is False
    assert sorted(info.readers) == sorted(f"Keeper{k}" for k in range(workers))
    for inst in kept:
        inst.close()
    assert bb.list_all() == []
    created = obs.log.of("created")
    destroyed = obs.log.of("destroyed")
    assert len(created) == len(destroyed)
    per_uid: dict[str, int] = {}
    for e in obs.log.events:
        per_uid[e.arg] = per_uid.get(e.arg, 0) + (1 if e.kind == "created" else -1)
    assert set(per_uid) == {"Shared", "Contested"} | {f"Own{k}" for k in range(workers)}
    assert set(per_uid.values()) == {0}  # every creation was followed by one destruction
