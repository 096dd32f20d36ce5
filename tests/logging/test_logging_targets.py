"""Tests of the log targets (console, file, cache, network) and the record format."""

from __future__ import annotations

import io
import logging
import threading
import time
from pathlib import Path

import pytest

from fawkes.clock import Clock, Time
from fawkes.logging import (
    CacheLogTarget,
    ConsoleLogTarget,
    FileLogTarget,
    Logger,
    LogLevel,
    LogRecord,
    NetworkLogTarget,
    format_record,
    format_time,
)

T = Time(1_700_000_000, 123_456)
HMS = time.strftime("%H:%M:%S", time.localtime(T.sec))


class FixedTime:
    def __init__(self, time: Time) -> None:
        self.time = time

    def get_time(self) -> Time:
        return self.time


class TtyStream(io.StringIO):
    def isatty(self) -> bool:
        return True


def fixed_clock(t: Time = T) -> Clock:
    clock = Clock()
    clock.set_time_source(FixedTime(t))
    return clock


# ---------------------------------------------------------------------- format


def test_format_record_layout() -> None:
    record = LogRecord(T, LogLevel.WARN, "Nav", "blocked")
    assert format_time(T) == f"{HMS}.123456"
    assert format_record(record) == f"{HMS}.123456 WARN Nav: blocked"
    with_exc = LogRecord(T, LogLevel.ERROR, "Nav", "failed", "Traceback ...\nKeyError: 'x'")
    assert (
        format_record(with_exc) == f"{HMS}.123456 ERROR Nav: failed\nTraceback ...\nKeyError: 'x'"
    )
    assert format_record(with_exc, colour=True).startswith("\033[0;31m")


def test_record_round_trips_through_dict() -> None:
    record = LogRecord(T, LogLevel.DEBUG, "c", "m", None)
    data = record.to_dict()
    assert data["level"] == "DEBUG" and data["time"] == pytest.approx(T.to_float())
    assert LogRecord.from_dict(data) == record
    with pytest.raises(ValueError, match="component"):
        LogRecord.from_dict({k: v for k, v in data.items() if k != "component"})
    with pytest.raises(ValueError):
        LogRecord.from_dict({**data, "level": "loud"})
    with pytest.raises(ValueError):
        LogRecord.from_dict({**data, "sec": "now"})


def test_records_are_frozen() -> None:
    record = LogRecord(T, LogLevel.INFO, "c", "m")
    with pytest.raises(AttributeError):
        record.message = "changed"  # type: ignore[misc]


# ---------------------------------------------------------------------- console


def test_console_format_without_colour_when_not_a_tty() -> None:
    stream = io.StringIO()
    console = ConsoleLogTarget(stream)
    assert not console.uses_colour()
    with Logger(fixed_clock(), level="debug", targets=[console]) as log:
        log.log_info("MotorThread", "speed %d", 3)
        log.for_component("Laser").debug("scan")
    assert stream.getvalue() == (
        f"{HMS}.123456 INFO MotorThread: speed 3\n{HMS}.123456 DEBUG Laser: scan\n"
    )
    assert "\033" not in stream.getvalue()


def test_console_colours_on_a_tty(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("NO_COLOR", raising=False)
    stream = TtyStream()
    console = ConsoleLogTarget(stream)
    assert console.uses_colour()
    with Logger(fixed_clock(), level="debug", targets=[console]) as log:
        log.log_debug("c", "d")
        log.log_info("c", "i")
        log.log_warn("c", "w")
        log.log_error("c", "e")
    lines = stream.getvalue().splitlines()
    assert lines[0] == f"\033[2;37m{HMS}.123456 DEBUG c: d\033[0;39m"
    assert lines[1] == f"{HMS}.123456 INFO c: i"  # normal colour, as in Fawkes
    assert lines[2] == f"\033[0;33m{HMS}.123456 WARN c: w\033[0;39m"
    assert lines[3] == f"\033[0;31m{HMS}.123456 ERROR c: e\033[0;39m"


def test_console_colour_overrides(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("NO_COLOR", "1")
    assert not ConsoleLogTarget(TtyStream()).uses_colour()
    assert ConsoleLogTarget(io.StringIO(), colour=True).uses_colour()
    monkeypatch.delenv("NO_COLOR")
    assert not ConsoleLogTarget(TtyStream(), colour=False).uses_colour()


def test_console_defaults_to_the_current_stderr(capsys: pytest.CaptureFixture[str]) -> None:
    with Logger(fixed_clock(), targets=[ConsoleLogTarget()]) as log:
        log.log_warn("c", "to stderr")
    captured = capsys.readouterr()
    assert captured.err == f"{HMS}.123456 WARN c: to stderr\n"
    assert captured.out == ""


def test_console_shows_the_traceback() -> None:
    stream = io.StringIO()
    with Logger(fixed_clock(), targets=[ConsoleLogTarget(stream)]) as log:
        try:
            raise KeyError("missing")
        except KeyError:
            log.exception("lookup failed")
    lines = stream.getvalue().splitlines()
    assert lines[0] == f"{HMS}.123456 ERROR fawkes: lookup failed"
    assert lines[1] == "Traceback (most recent call last):"
    assert lines[-1] == "KeyError: 'missing'"


# ---------------------------------------------------------------------- file


def test_file_target_writes_plain_lines(tmp_path: Path) -> None:
    path = tmp_path / "logs" / "fawkes.log"  # directory created
    target = FileLogTarget(path)
    assert target.path == path
    with Logger(fixed_clock(), targets=[target]) as log:
        log.log_error("c", "written")
        log.info("ünïcode")
    assert path.read_text(encoding="utf-8") == (
        f"{HMS}.123456 ERROR c: written\n{HMS}.123456 INFO fawkes: ünïcode\n"
    )


def test_file_target_rotates(tmp_path: Path) -> None:
    path = tmp_path / "fawkes.log"
    target = FileLogTarget(path, max_bytes=300, backup_count=2)
    with Logger(fixed_clock(), targets=[target]) as log:
        for i in range(40):
            log.log_info("Rotator", "message number %03d", i)
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["fawkes.log", "fawkes.log.1", "fawkes.log.2"]
    for name in files:
        size = (tmp_path / name).stat().st_size
        assert 0 < size <= 300
    current = path.read_text(encoding="utf-8").splitlines()
    previous = (tmp_path / "fawkes.log.1").read_text(encoding="utf-8").splitlines()
    assert current[-1].endswith("message number 039")
    assert int(previous[-1][-3:]) < int(current[0][-3:])  # .1 holds older records


def test_file_target_rejects_bad_sizes(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        FileLogTarget(tmp_path / "x.log", max_bytes=-1)
    with pytest.raises(TypeError):
        FileLogTarget(tmp_path / "x.log", backup_count="3")  # type: ignore[arg-type]


# ---------------------------------------------------------------------- cache


def test_cache_is_newest_first_and_bounded() -> None:
    cache = CacheLogTarget(5)
    assert cache.size == 5
    with Logger(level="debug", targets=[cache]) as log:
        for i in range(12):
            log.log(LogLevel.DEBUG if i % 2 else LogLevel.WARN, "c", f"m{i}")
    assert len(cache) == 5
    assert [r.message for r in cache.records()] == ["m11", "m10", "m9", "m8", "m7"]
    assert [r.message for r in cache.records(2)] == ["m11", "m10"]
    assert cache.records(0) == []
    assert [r.message for r in cache.records(min_level="warn")] == ["m10", "m8"]
    assert [r.message for r in cache.records(1, min_level=LogLevel.WARN)] == ["m10"]
    cache.clear()
    assert cache.records() == [] and len(cache) == 0


def test_cache_size_must_be_positive() -> None:
    with pytest.raises(ValueError):
        CacheLogTarget(0)


def test_cache_is_thread_safe() -> None:
    cache = CacheLogTarget(50)
    stop = threading.Event()
    reads: list[int] = []

    def reader() -> None:
        for _ in range(10_000):
            if stop.is_set():
                break
            records = cache.records()
            assert len(records) <= 50
            reads.append(len(records))

    with Logger(targets=[cache]) as log:

        def writer(n: int) -> None:
            for i in range(200):
                log.log_info(f"W{n}", "%d", i)

        reading = threading.Thread(target=reader)
        writers = [threading.Thread(target=writer, args=(n,)) for n in range(4)]
        reading.start()
        for w in writers:
            w.start()
        for w in writers:
            w.join(timeout=20)
            assert not w.is_alive()
        stop.set()
        reading.join(timeout=20)
        assert not reading.is_alive()
    assert len(cache) == 50 and reads


# ---------------------------------------------------------------------- network


def test_network_target_listeners() -> None:
    target = NetworkLogTarget()
    first: list[LogRecord] = []
    second: list[LogRecord] = []

    def broken(record: LogRecord) -> None:
        raise OSError("peer gone")

    target.add_listener(first.append)
    target.add_listener(broken)
    target.add_listener(second.append)
    target.add_listener(first.append)  # once
    assert len(target.listeners()) == 3
    with Logger(fixed_clock(), targets=[target]) as log:
        log.log_info("c", "hello")
        target.remove_listener(first.append)
        target.remove_listener(print)  # never added: ignored
        log.log_info("c", "again")
    assert [r.message for r in first] == ["hello"]
    assert [r.message for r in second] == ["hello", "again"]
    assert second[0] == LogRecord(T, LogLevel.INFO, "c", "hello", None)
    assert target.listener_errors == 2
    with pytest.raises(TypeError):
        target.add_listener("not callable")  # type: ignore[arg-type]


def test_stdlib_records_from_elsewhere_are_converted() -> None:
    # A fawkes target attached to a plain stdlib logger still works (component = logger name).
    cache = CacheLogTarget(5)
    lib = logging.getLogger("fawkes_tests.plain")
    lib.propagate = False
    lib.addHandler(cache)
    try:
        lib.warning("plain %s", "stdlib")
    finally:
        lib.removeHandler(cache)
        lib.propagate = True
    record = cache.records()[0]
    assert (record.component, record.level, record.message) == (
        "fawkes_tests.plain",
        LogLevel.WARN,
        "plain stdlib",
    )
    assert abs(record.time.to_float() - time.time()) < 60
