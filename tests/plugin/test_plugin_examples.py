"""The bundled ``examples`` plugin: writer, reader, message round trip, one thread per hook."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from fawkes import Application, interfaces
from fawkes.aspect import WakeupHook
from fawkes.config import Configuration

from ._support import read_field, wait_for


def _examples_app(make_app: Callable[..., Application], interval: int = 30) -> Application:
    config = Configuration()
    config.set_uint("/examples/calculate_interval", interval)
    app = make_app(config)
    app.plugin_manager.load("examples")
    return app


def _thread(app: Application, name: str) -> Any:
    return next(t for t in app.plugin_manager.threads_of("examples") if t.name == name)


def test_one_thread_per_hook(make_app: Callable[..., Application]) -> None:
    app = _examples_app(make_app)
    threads: list[Any] = app.plugin_manager.threads_of("examples")
    assert sorted(t.wakeup_hook for t in threads) == list(WakeupHook)
    names = {t.wakeup_hook: t.name for t in threads}
    assert names[WakeupHook.WORLDSTATE] == "ExampleWriterThread"
    assert names[WakeupHook.THINK] == "ExampleReaderThread"
    assert names[WakeupHook.ACT] == "ExampleHookThread[ACT]"
    app.step(3)
    for t in threads:
        assert t.statistics().loops == 3, t.name


def test_hook_threads_log_their_hook_at_debug(make_app: Callable[..., Application]) -> None:
    app = _examples_app(make_app)
    records: list[Any] = []
    app.logger.set_loglevel("DEBUG")
    app.logger.add_listener(records.append)
    app.step(1)
    logged = {(r.component, r.level.name) for r in records}
    for hook in WakeupHook:
        if hook not in (WakeupHook.WORLDSTATE, WakeupHook.THINK):
            assert (f"ExampleHookThread[{hook.name}]", "DEBUG") in logged


def test_writer_counts_test_uint_and_handles_messages(
    make_app: Callable[..., Application],
) -> None:
    app = _examples_app(make_app, interval=0)
    app.step(4)
    reader = app.blackboard.open_for_reading(interfaces.TestInterface, "Example")
    reader.read()
    assert reader.test_uint == 4
    assert reader.test_string == "hello from examples"
    reader.msgq_enqueue(interfaces.TestInterface.SetTestIntMessage(test_int=5))
    reader.msgq_enqueue(interfaces.TestInterface.SetTestStringMessage(test_string="set by a test"))
    reader.msgq_enqueue(interfaces.TestInterface.CalculateMessage(summand=40, addend=2))
    app.step(1)
    reader.read()
    assert (reader.test_int, reader.test_string, reader.result) == (5, "set by a test", 42)
    app.step(3)
    reader.read()
    assert reader.test_int == 5  # kept, not overwritten by a counter
    assert reader.test_uint == 8
    assert _thread(app, "ExampleWriterThread").messages_handled == 3
    app.blackboard.close(reader)


def test_reader_message_round_trip(make_app: Callable[..., Application]) -> None:
    app = _examples_app(make_app, interval=3)
    reader_thread = _thread(app, "ExampleReaderThread")
    app.step(3)  # the reader asks at its 3rd iteration ...
    assert reader_thread.round_trips == 0
    app.step(1)  # ... the writer answers in the next WORLDSTATE, the reader sees it at THINK
    assert reader_thread.round_trips == 1
    assert read_field(app, "Example", "result") == 3 + 1000
    app.step(9)
    assert reader_thread.round_trips == 4


def test_round_trips_in_a_running_application(make_app: Callable[..., Application]) -> None:
    config = Configuration()
    config.set_uint("/examples/calculate_interval", 2)
    config.set_uint("/fawkes/mainapp/desired_loop_time", 2000)
    app = make_app(config)
    app.start()
    app.plugin_manager.load("examples")
    reader_thread = _thread(app, "ExampleReaderThread")
    assert wait_for(lambda: reader_thread.round_trips >= 3)
    assert read_field(app, "Example", "test_uint") > 0


def test_unload_leaves_nothing_open(make_app: Callable[..., Application]) -> None:
    app = _examples_app(make_app)
    app.step(2)
    assert [i.uid for i in app.blackboard.list_all()] == ["TestInterface::Example"]
    app.plugin_manager.unload("examples")
    assert app.blackboard.list_all() == []
    assert app.thread_manager.threads() == []
