"""The robot view draws the laser from its frame through the transform tree (Chromium).

The laser is mounted (static transform) 1 m in front of the robot, turned by 90°: the view
must place the scan's origin there — where ``Transformer.lookup("map", "laser")`` puts it —
not at the robot's pose.
"""

from __future__ import annotations

import math
import os
import threading
from collections.abc import Iterator
from typing import Any

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.testing import wait_until
from fawkes.tf import TransformListener

from .conftest import TOKEN

pytestmark = pytest.mark.browser

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(autouse=True)
def _no_thread_left() -> Iterator[None]:
    """Threads are checked after the module (the app and browser live for all of it)."""
    yield


@pytest.fixture(scope="module")
def robot() -> Iterator[tuple[Application, str]]:
    before = set(threading.enumerate())
    cfg = Configuration()
    cfg.set_value("/webview/port", 0, "uint")
    cfg.set_value("/webview/token", TOKEN, "string")
    cfg.set_value("/fawkes/tf/static/laser/frame", "base_link")
    cfg.set_value("/fawkes/tf/static/laser/child_frame", "laser")
    cfg.set_value("/fawkes/tf/static/laser/translation", [1.0, 0.0, 0.3])
    cfg.set_value("/fawkes/tf/static/laser/yaw", math.pi / 2)
    cfg.set_value("/demo/localization/scan_matching", False)
    app = Application(cfg)
    app.start()
    try:
        app.plugin_manager.load("sim,static_transforms,localization,webview")
        url = app.plugin_manager.threads_of("webview")[0].url  # type: ignore[attr-defined]
        yield app, url
    finally:
        app.stop()
    assert wait_until(
        lambda: not [t for t in threading.enumerate() if t not in before and t.is_alive()], 10.0
    )


def test_laser_origin_comes_from_the_tree(robot: tuple[Application, str]) -> None:
    app, url = robot
    if not os.access(CHROMIUM, os.X_OK):
        pytest.fail(f"{CHROMIUM} is missing: run `make test`, which installs Debian's chromium")
    from playwright.sync_api import sync_playwright

    with TransformListener(app.blackboard) as listener:
        assert wait_until(lambda: listener.transformer.can_transform("map", "laser"), 10.0)
        expect = listener.transformer.lookup("map", "laser")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 1000, "height": 700})
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(f"{url}/#token={TOKEN}")
            page.goto(f"{url}/#/robot")
            page.wait_for_function(
                "() => { const o = Robot.laser && Robot.frameIn(Robot.laser.frame, 'map');"
                " return !!o; }",
                timeout=20_000,
            )
            got: Any = page.evaluate(
                "() => { const o = Robot.laserOrigin(); const p = Robot.pose;"
                " return [o.x, o.y, o.yaw, p.x, p.y, p.yaw]; }"
            )
            assert errors == []
        finally:
            browser.close()
    lx, ly, lyaw, px, py, pyaw = got
    # the robot stands still (no navigator): the origin the view uses is the tree's
    assert math.hypot(lx - expect.translation[0], ly - expect.translation[1]) < 1e-3
    assert abs(math.remainder(lyaw - expect.transform.yaw, 2 * math.pi)) < 1e-3
    # ... 1 m ahead of the robot and turned by 90°, not the pose
    assert math.isclose(math.hypot(lx - px, ly - py), 1.0, abs_tol=1e-3)
    assert abs(math.remainder(lyaw - pyaw - math.pi / 2, 2 * math.pi)) < 1e-3
