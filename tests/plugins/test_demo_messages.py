"""Issue 17 (items 1, 6): goals sent by the tools are told apart; the navigator's log texts.

The demo runs inline (desired_loop_time 0), the messages go through the control endpoint's
handlers, as ``fawkes bb send`` sends them.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from fawkes import Application
from fawkes.config import Configuration
from fawkes.control import ControlHandlers
from fawkes.logging import LogLevel
from fawkes.plugins.navigator import PlanningThread


def make_config() -> Configuration:
    cfg = Configuration()
    cfg.set_string("/fawkes/mainapp/executor", "inline")
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 0)
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    cfg.set_float("/demo/sim/step", 0.05)
    return cfg


@pytest.fixture
def app() -> Iterator[Application]:
    a = Application(make_config())
    step = a.step

    def stepping(n: int = 1) -> None:  # paths arrive in the next cycle (see test_demo.py)
        for _ in range(n):
            step(1)
            for t in a.thread_manager.threads():
                if isinstance(t, PlanningThread):
                    assert t.wait_idle(10.0)

    a.step = stepping  # type: ignore[method-assign]
    yield a
    a.stop()


def records(app: Application) -> list[Any]:
    got: list[Any] = []
    app.logger.add_listener(got.append)
    return got


def send_goto(h: ControlHandlers, x: float, y: float) -> dict[str, Any]:
    resp = h.handle(
        {
            "op": "bb.send",
            "args": {
                "uid": "NavigatorInterface::Navigator",
                "message": "CartesianGoto",
                "fields": {"x": str(x), "y": str(y)},
            },
        }
    )
    assert resp["ok"] is True, resp
    return dict(resp["result"])


def test_two_goals_from_the_cli_get_ids_1_and_2_and_distinct_names(app: Application) -> None:
    app.plugin_manager.load("sim,localization,navigator")
    log = records(app)
    h = ControlHandlers(app, "unit")
    app.step(3)
    first = send_goto(h, 5.0, 7.25)
    app.step(3)
    second = send_goto(ControlHandlers(app, "unit"), 4.0, 7.25)  # another connection
    app.step(3)
    assert (first["msgid"], second["msgid"]) == (1, 2)
    assert first["sender_id"] == second["sender_id"]
    nav = app.blackboard.open_for_reading("NavigatorInterface", "Navigator")
    nav.read()
    assert nav.msgid == 2 and nav.final is False, [r.message for r in log]
    started = [r.message for r in log if r.component == "NavigatorThread" and "):" in r.message]
    assert len(started) == 2, started
    assert started[0].startswith("goal #1 (message 1 from ")
    assert started[1].startswith("goal #2 (message 2 from ")
    assert first["sender_id"][:8] in started[0] and first["sender_id"][:8] in started[1]


def test_no_motor_writer_is_named_by_its_uid(app: Application) -> None:
    app.plugin_manager.load("navigator")  # no sim: nobody writes the Motor, nor the Pose
    log = records(app)
    app.step(2)
    send_goto(ControlHandlers(app, "unit"), 5.0, 7.25)
    app.step(2)
    warnings = [r.message for r in log if r.level >= LogLevel.WARN]
    assert "no writer of MotorInterface::Motor" in warnings, warnings
    assert not any("bound method" in w for w in warnings)
