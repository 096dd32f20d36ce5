"""Test plugins for the web view tests: a small stand-in for the demo robot, and a broken one.

``fakedemo`` writes ``Position3DInterface::Pose`` (driving a circle), ``Laser360Interface::
Laser``, ``NavPathInterface::NavPath`` and ``NavigatorInterface::Navigator``; a
``CartesianGotoMessage`` sets ``dest_x``/``dest_y`` and is logged. ``broken`` fails in
``init()`` with a reason the plugins page must show.
"""

from __future__ import annotations

import math
import time

from fawkes.aspect import BlackBoardAspect, BlockedTimingAspect, LoggingAspect, WakeupHook
from fawkes.aspect.webview import WebviewAspect, WebviewNavEntry
from fawkes.core import Thread
from fawkes.interfaces import (
    Laser360Interface,
    NavigatorInterface,
    NavPathInterface,
    Position3DInterface,
)
from fawkes.plugin import Plugin

BROKEN_REASON = "the flux capacitor is missing"


class FakeDemoThread(Thread, BlockedTimingAspect, BlackBoardAspect, LoggingAspect):
    """Moves a pose on a circle and answers navigator goals."""

    wakeup_hook = WakeupHook.WORLDSTATE

    def __init__(self) -> None:
        super().__init__("FakeDemoThread")
        self.t0 = time.monotonic()

    def init(self) -> None:
        bb = self.blackboard
        self.pose = bb.open_for_writing(Position3DInterface, "Pose")
        self.laser = bb.open_for_writing(Laser360Interface, "Laser")
        self.path = bb.open_for_writing(NavPathInterface, "NavPath")
        self.nav = bb.open_for_writing(NavigatorInterface, "Navigator")
        self.nav.final = True
        self.nav.write()

    def loop(self) -> None:
        t = time.monotonic() - self.t0
        x, y, yaw = 5.0 + 2.0 * math.cos(t), 5.0 + 2.0 * math.sin(t), t + math.pi / 2
        self.pose.frame = "map"
        self.pose.translation = (x, y, 0.0)
        self.pose.rotation = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        self.pose.write()
        self.laser.distances = tuple(1.0 + 0.5 * math.sin(i * math.pi / 30) for i in range(360))
        self.laser.write()
        for msg in self.nav.messages():
            if isinstance(msg, NavigatorInterface.CartesianGotoMessage):
                self.nav.dest_x = msg.x
                self.nav.dest_y = msg.y
                self.nav.final = False
                self.nav.msgid = msg.id()
                self.path.path_node_1 = f"{(x + msg.x) / 2:.2f},{(y + msg.y) / 2:.2f}"
                self.path.path_node_2 = f"{msg.x:.2f},{msg.y:.2f}"
                self.path.path_length = 2
                self.path.write()
                self.logger.log_info(self.name, f"fake navigator: goal ({msg.x:.2f}, {msg.y:.2f})")
        self.nav.x, self.nav.y = x, y
        self.nav.write()


class FakeDemoPlugin(Plugin):
    """Stand-in for the demo robot: pose, laser, path and a navigator."""

    description = "Test stand-in for the demo robot"

    def threads(self) -> list[Thread]:
        return [FakeDemoThread()]


class BrokenThread(Thread, LoggingAspect):
    """Fails to initialise."""

    def init(self) -> None:
        raise RuntimeError(BROKEN_REASON)


class BrokenPlugin(Plugin):
    """A plugin whose only thread fails in init()."""

    description = "Test plugin that always fails to load"

    def threads(self) -> list[Thread]:
        return [BrokenThread()]


class QuietThread(Thread, LoggingAspect):
    """Does nothing (a plugin to unload and load again)."""

    def init(self) -> None:
        self.logger.log_info(self.name, "quiet plugin says hello")


class QuietPlugin(Plugin):
    """A plugin with one idle thread."""

    description = "Test plugin that does nothing"

    def threads(self) -> list[Thread]:
        return [QuietThread()]


async def hello_endpoint(request: object) -> object:
    from starlette.responses import HTMLResponse

    return HTMLResponse("<!DOCTYPE html><title>hello</title><p id='hello'>hello from a plugin</p>")


class PageThread(Thread, WebviewAspect):
    """Adds a page and a route to the web view."""

    def __init__(self) -> None:
        from starlette.routing import Route

        super().__init__("PageThread")
        self.webview_routes = [Route("/ext/hello", hello_endpoint)]
        self.webview_nav = [WebviewNavEntry("Hello", "/ext/hello")]


class PagePlugin(Plugin):
    """A plugin that adds a page through WebviewAspect."""

    description = "Test plugin with a web view page"

    def threads(self) -> list[Thread]:
        return [PageThread()]


TEST_PLUGINS: dict[str, type[Plugin]] = {
    "fakedemo": FakeDemoPlugin,
    "broken": BrokenPlugin,
    "quiet": QuietPlugin,
    "page": PagePlugin,
}
