"""A fawkes-py application set up like the recorded C++ Fawkes, with the ``fawkesnet`` plugin.

The plugins are named and described like the seven plugins of the recorded Fawkes
(``plugins.json[3]``); ``example`` behaves like the C++ example plugin where the recordings
show it: it writes and reads ``TestInterface::Test`` and its ``FinalizeNettlerThread`` refuses
the first unload. ``ballposlog`` reads ``ObjectPositionInterface::WM Ball``.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from fawkes.app import Application
from fawkes.aspect import BlackBoardAspect
from fawkes.config import Configuration
from fawkes.core import OpMode, Thread
from fawkes.netcomm.dialect import Dialect
from fawkes.plugin import Plugin
from fawkes.plugins.fawkesnet import LISTEN_KEY, FawkesNetThread


class ExampleBlackBoardThread(Thread, BlackBoardAspect):
    """Opens TestInterface::Test for writing and for reading."""

    def __init__(self) -> None:
        super().__init__("ExampleBlackBoardThread", OpMode.WAIT_FOR_WAKEUP)

    def init(self) -> None:
        self.writer = self.blackboard.open_for_writing("TestInterface", "Test")
        self.reader = self.blackboard.open_for_reading("TestInterface", "Test")

    def finalize(self) -> None:
        self.blackboard.close(self.reader)
        self.blackboard.close(self.writer)


class FinalizeNettlerThread(Thread):
    """Refuses to be finalised the first time it is asked."""

    def __init__(self) -> None:
        super().__init__("FinalizeNettlerThread", OpMode.WAIT_FOR_WAKEUP)
        self.asked = 0

    def prepare_finalize_user(self) -> bool:
        self.asked += 1
        return self.asked > 1


class ExamplePlugin(Plugin):
    description = "Example plugin demonstrating Fawkes basics"

    def threads(self) -> list[Thread]:
        return [ExampleBlackBoardThread(), FinalizeNettlerThread()]


class BallPosLogThread(Thread, BlackBoardAspect):
    def __init__(self) -> None:
        super().__init__("BallPosLogThread", OpMode.WAIT_FOR_WAKEUP)

    def init(self) -> None:
        self.ball = self.blackboard.open_for_reading("ObjectPositionInterface", "WM Ball")


class BallPosLogPlugin(Plugin):
    description = "Example that logs ball position"

    def threads(self) -> list[Thread]:
        return [BallPosLogThread()]


def _plain(desc: str) -> type[Plugin]:
    return type("RecordedPlugin", (Plugin,), {"description": desc})


RECORDED_PLUGINS: dict[str, type[Plugin]] = {
    "ballposlog": BallPosLogPlugin,
    "bblogger": _plain("Write BlackBoard interface data to files"),
    "bblogreplay": _plain("Replay BlackBoard log files"),
    "bbsync": _plain("Synchronize with remote Fawkes BlackBoards"),
    "example": ExamplePlugin,
    "tf_example": _plain("TF example plugin"),
    "webview": _plain("Web interface for Fawkes"),
}


@contextmanager
def fawkes_app(
    *plugins: str, config: Configuration | None = None, dialect: Dialect = Dialect.MASTER
) -> Iterator[tuple[Application, int]]:
    """An application with ``fawkesnet`` on a free loopback port and ``plugins`` loaded.

    With ``dialect`` 1.3 it listens on two ports, one per blackboard dialect (as an instance
    serving old and new clients at once would), and the port given is the 1.3 one.
    """
    cfg = config if config is not None else Configuration()
    if dialect is Dialect.MASTER:
        cfg.set_string(LISTEN_KEY, "127.0.0.1:0")
    else:
        cfg.set_strings(LISTEN_KEY, ["127.0.0.1:0", "127.0.0.1:0/1.3"])
    app = Application(cfg)
    try:
        for name, cls in RECORDED_PLUGINS.items():
            app.plugin_manager.register(name, cls)
        app.plugin_manager.load("fawkesnet")
        for p in plugins:
            app.plugin_manager.load(p)
        thread: Any = app.plugin_manager.threads_of("fawkesnet")[0]
        assert isinstance(thread, FawkesNetThread) and thread.server is not None
        ports = [ep.port for ep in thread.server.endpoints() if ep.dialect is dialect]
        yield app, ports[0]
    finally:
        app.stop()


def fawkesnet_server(app: Application) -> Any:
    """The running server of the app's ``fawkesnet`` plugin."""
    thread: Any = app.plugin_manager.threads_of("fawkesnet")[0]
    return thread.server
