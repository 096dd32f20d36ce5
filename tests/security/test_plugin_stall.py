"""Attack: a plugin that stalls the main loop (issue 10 items 6 and 7, SPEC §24).

Item 6: a plugin whose ``init()`` blocks stopped the main loop silently (one 60 s gap, no log
line, ``fawkes stats`` unanswered). Now the loop keeps running while a plugin loads, and a
load exceeding ``/fawkes/plugins/init_timeout`` fails and is rolled back (the thread is
abandoned and named in the log).

Item 7: unloading a plugin whose ``loop()`` hangs stalled the loop 5 s, reported success and
left the thread registered (loading again gave two threads of the same name). Now the unload
fails (CLI exit code 1, the web view shows it), the thread is detached from every hook and
the statistics name it as abandoned.

Every blocking call waits on an event that the test sets at its end (bounded by a timeout),
so no thread outlives the test.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes import Application
from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, WakeupHook
from fawkes.cli.main import main as cli_main
from fawkes.config import Configuration
from fawkes.control import ControlHandlers, UnixControlServer, runtime_dir, socket_path
from fawkes.core import Thread
from fawkes.errors import PluginLoadError, PluginUnloadError
from fawkes.interfaces import TestInterface as TI
from fawkes.plugin import Plugin
from fawkes.testing import wait_until

HANG = 30.0  # upper bound of every "hang": the tests release it long before


class Ticker(Thread, BlockedTimingAspect):
    """Counts its loops: the main loop is alive while the count grows."""

    wakeup_hook = WakeupHook.THINK

    def __init__(self) -> None:
        super().__init__("stall-ticker")
        self.loops = 0

    def loop(self) -> None:
        self.loops += 1


@pytest.fixture
def gate() -> Iterator[threading.Event]:
    """Released at the end of the test: every hang ends then."""
    g = threading.Event()
    yield g
    g.set()


@pytest.fixture
def app(gate: threading.Event) -> Iterator[tuple[Application, Ticker]]:
    cfg = Configuration()
    cfg.set_value("/fawkes/mainapp/desired_loop_time", 5_000)
    cfg.set_value("/fawkes/mainapp/max_thread_time", 50_000)
    cfg.set_value("/fawkes/plugins/init_timeout", 1.0)
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    a = Application(cfg, capture_log=True)
    ticker = Ticker()
    a.thread_manager.add(ticker)
    a.thread_manager.join_timeout = 0.5
    a.start()
    assert wait_until(lambda: ticker.loops >= 3)
    try:
        yield a, ticker
    finally:
        gate.set()
        a.stop()


def _logged(app: Application) -> str:
    cache = app.logger.cache_target
    assert cache is not None
    return "\n".join(r.message for r in cache.records())


def _advances(ticker: Ticker, during: Callable[[], Any]) -> tuple[int, Any]:
    """Run ``during`` in another thread; how far the ticker got meanwhile, and the outcome."""
    outcome: list[Any] = []

    def run() -> None:
        try:
            outcome.append(during())
        except BaseException as e:  # the outcome is checked by the caller
            outcome.append(e)

    before = ticker.loops
    t = threading.Thread(target=run, name="stall-caller")
    t.start()
    t.join(HANG)
    assert not t.is_alive(), "the operation did not return"
    return ticker.loops - before, outcome[0]


# ---------------------------------------------------------------------- item 6: init() blocks


def _blocking_init_plugin(gate: threading.Event, journal: list[str]) -> type[Plugin]:
    class Fine(Thread, BlockedTimingAspect, BlackBoardAspect):
        wakeup_hook = WakeupHook.ACT

        def __init__(self) -> None:
            super().__init__("stall-fine")

        def init(self) -> None:
            self.iface = self.blackboard.open_for_writing(TI, "stall-fine")
            journal.append("fine init")

        def finalize(self) -> None:
            self.blackboard.close(self.iface)
            journal.append("fine finalize")

    class Blocking(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.ACT

        def __init__(self) -> None:
            super().__init__("stall-blocking")

        def init(self) -> None:
            journal.append("blocking init")
            gate.wait(HANG)

    class BlockingPlugin(Plugin):
        description = "its second thread's init() blocks"

        def threads(self) -> list[Thread]:
            return [Fine(), Blocking()]

    return BlockingPlugin


def test_a_blocking_init_does_not_stop_the_loop_and_is_rolled_back(
    app: tuple[Application, Ticker], gate: threading.Event
) -> None:
    a, ticker = app
    journal: list[str] = []
    a.plugin_manager.register("blocker", _blocking_init_plugin(gate, journal))
    errors: list[BaseException] = []

    def load() -> None:
        try:
            a.plugin_manager.load("blocker")
        except BaseException as e:  # checked below
            errors.append(e)

    started = time.monotonic()
    loader = threading.Thread(target=load, name="stall-load")
    before = ticker.loops
    loader.start()
    assert wait_until(lambda: "blocking init" in journal)
    during = a.statistics()  # answered while init() blocks (`fawkes stats`)
    assert wait_until(lambda: ticker.loops > before + 3)  # the loop runs while it loads
    loader.join(HANG)
    assert not loader.is_alive()
    assert time.monotonic() - started < HANG
    assert during.mainloop.running and not a.plugin_manager.is_loaded("blocker")
    assert len(errors) == 1 and isinstance(errors[0], PluginLoadError)
    message = str(errors[0])
    assert "stall-blocking" in message and "did not return within 1 s" in message
    assert "/fawkes/plugins/init_timeout" in message
    assert not a.plugin_manager.is_loaded("blocker")
    assert journal == ["fine init", "blocking init", "fine finalize"]  # rolled back
    assert [i.id for i in a.blackboard.list_all() if i.id == "stall-fine"] == []
    abandoned = a.statistics().plugins.abandoned
    assert [(x.name, x.plugin) for x in abandoned] == [("stall-blocking", "blocker")]
    names = [t.name for t in a.statistics().mainloop.threads]
    assert names == ["stall-ticker"]  # neither thread is at a hook
    assert "stall-blocking" in _logged(a) and "abandoned" in _logged(a)
    loops = ticker.loops
    assert wait_until(lambda: ticker.loops > loops + 3)  # still running
    gate.set()  # the late init() returns: the thread is not started
    a.plugin_manager.load("blocker")  # loads now (the gate is open)
    assert a.plugin_manager.is_loaded("blocker")
    names = [t.name for t in a.statistics().mainloop.threads]
    assert sorted(names) == ["stall-blocking", "stall-fine", "stall-ticker"]


def test_threads_that_block_fail_the_load_within_the_timeout(
    app: tuple[Application, Ticker], gate: threading.Event
) -> None:
    a, ticker = app

    class SlowThreads(Plugin):
        def threads(self) -> list[Thread]:
            gate.wait(HANG)
            return []

    a.plugin_manager.register("slowthreads", SlowThreads)
    advanced, outcome = _advances(ticker, lambda: a.plugin_manager.load("slowthreads"))
    assert isinstance(outcome, PluginLoadError)
    assert "threads() did not return within 1 s" in str(outcome)
    assert "/fawkes/plugins/init_timeout" in str(outcome)
    assert advanced > 0
    assert not a.plugin_manager.is_loaded("slowthreads")


# ---------------------------------------------------------------------- item 7: loop() hangs


def _hanging_plugin(gate: threading.Event, hung: threading.Event) -> type[Plugin]:
    class Hanger(Thread, BlockedTimingAspect):
        wakeup_hook = WakeupHook.ACT
        instances = 0

        def __init__(self) -> None:
            super().__init__("stall-hanger")
            type(self).instances += 1
            self.first = type(self).instances == 1

        def loop(self) -> None:
            if self.first:  # only the first instance hangs
                hung.set()
                gate.wait(HANG)

    class HangingPlugin(Plugin):
        description = "its thread's loop() hangs"

        def threads(self) -> list[Thread]:
            return [Hanger()]

    return HangingPlugin


def test_unloading_a_hanging_thread_fails_detaches_and_names_it(
    app: tuple[Application, Ticker], gate: threading.Event, caplog: pytest.LogCaptureFixture
) -> None:
    a, ticker = app
    hung = threading.Event()
    a.plugin_manager.register("hanger", _hanging_plugin(gate, hung))
    a.plugin_manager.load("hanger")
    assert hung.wait(10.0)
    caplog.set_level(logging.ERROR)
    advanced, outcome = _advances(ticker, lambda: a.plugin_manager.unload("hanger"))
    assert isinstance(outcome, PluginUnloadError), outcome  # reported as failed
    assert "stall-hanger" in str(outcome) and "abandoned" in str(outcome)
    assert advanced > 0  # the loop did not stall during the unload
    assert not a.plugin_manager.is_loaded("hanger")
    st = a.statistics()
    assert [t.name for t in st.mainloop.threads] == ["stall-ticker"]  # detached
    assert [t.name for t in st.threads] == ["stall-ticker"]
    assert [(x.name, x.plugin) for x in st.plugins.abandoned] == [("stall-hanger", "hanger")]
    assert "loop() did not end" in st.plugins.abandoned[0].reason
    a.plugin_manager.load("hanger")  # loading again: one thread of that name
    st = a.statistics()
    assert sorted(t.name for t in st.mainloop.threads) == ["stall-hanger", "stall-ticker"]
    assert sorted(t.name for t in st.threads) == ["stall-hanger", "stall-ticker"]
    a.plugin_manager.unload("hanger")  # the second instance does not hang
    assert len(a.statistics().plugins.abandoned) == 1


@pytest.fixture
def xdg(monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    d = Path(tempfile.mkdtemp(prefix="fst", dir="/tmp"))
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(d))
    yield d
    shutil.rmtree(d, ignore_errors=True)


def test_the_cli_exits_1_when_an_unload_cannot_stop_a_thread(
    app: tuple[Application, Ticker],
    gate: threading.Event,
    xdg: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    a, _ticker = app
    hung = threading.Event()
    a.plugin_manager.register("hanger", _hanging_plugin(gate, hung))
    a.plugin_manager.load("hanger")
    assert hung.wait(10.0)
    server = UnixControlServer(
        ControlHandlers(a, "stallbot"), socket_path("stallbot", runtime_dir(create=True))
    )
    server.start()
    try:
        status = cli_main(["plugin", "unload", "hanger", "--name", "stallbot"])
        err = capsys.readouterr().err
        assert status == 1
        assert "stall-hanger" in err and "abandoned" in err
        assert cli_main(["stats", "--name", "stallbot"]) == 0
        out = capsys.readouterr().out
        assert "abandoned thread stall-hanger of plugin hanger" in " ".join(out.split())
    finally:
        server.stop()
    assert not a.plugin_manager.is_loaded("hanger")


def test_the_web_view_shows_an_unload_that_cannot_stop_a_thread(
    gate: threading.Event,
) -> None:
    from starlette.testclient import TestClient

    cfg = Configuration()
    cfg.set_value("/fawkes/mainapp/desired_loop_time", 5_000)
    cfg.set_value("/fawkes/mainapp/max_thread_time", 50_000)
    cfg.set_value("/webview/port", 0, "uint")
    cfg.set_value("/webview/token", "stall-test-token-0123456789", "string")
    a = Application(cfg)
    a.thread_manager.join_timeout = 0.5
    hung = threading.Event()
    a.plugin_manager.register("hanger", _hanging_plugin(gate, hung))
    a.start()
    try:
        a.plugin_manager.load("webview,hanger")
        assert hung.wait(10.0)
        thread: Any = a.plugin_manager.threads_of("webview")[0]
        auth = {"Authorization": "Bearer stall-test-token-0123456789"}
        with TestClient(thread.server.app, base_url=thread.url) as web:
            r = web.put("/api/plugins/hanger", json={"desired_state": "unloaded"}, headers=auth)
            assert r.status_code == 409
            assert "stall-hanger" in r.text and "abandoned" in r.text
            plugins = {p["name"]: p for p in web.get("/api/plugins").json()}
            assert plugins["hanger"]["loaded"] is False
    finally:
        gate.set()
        a.stop()
