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


# ---------------------------------------------------------------------- item 5: lost robot


def test_reloading_the_sim_reinitialises_the_localization(app: Application) -> None:
    app.plugin_manager.load("sim,localization")
    bb = app.blackboard
    motor = bb.open_for_reading("MotorInterface", "Motor")
    pose = bb.open_for_reading("Position3DInterface", "Pose")
    truth = bb.open_for_reading("Position3DInterface", "SimPose")
    app.step(2)
    motor.msgq_enqueue(motor.TransRotMessage(vx=0.5, vy=0.0, omega=0.0))
    for _ in range(40):
        motor.msgq_enqueue(motor.TransRotMessage(vx=0.5, vy=0.0, omega=0.0))
        app.step()
    pose.read()
    moved = float(pose.translation[0])
    truth.read()
    start_x = 2.0  # the office map's start pose
    assert moved > start_x + 0.5  # it drove
    app.plugin_manager.unload("sim")
    app.plugin_manager.load("sim")  # a new robot at the start pose
    app.step(3)
    pose.read()
    truth.read()
    x, y = float(pose.translation[0]), float(pose.translation[1])
    tx, ty = float(truth.translation[0]), float(truth.translation[1])
    assert abs(x - tx) < 0.2 and abs(y - ty) < 0.2, ((x, y), (tx, ty))
    assert abs(x - start_x) < 0.2


def test_set_initial_pose_moves_the_estimate(app: Application) -> None:
    from fawkes.plugins._demo import yaw_to_quaternion

    app.plugin_manager.load("sim,localization")
    log = records(app)
    bb = app.blackboard
    loc = bb.open_for_reading("LocalizationInterface", "Localization")
    pose = bb.open_for_reading("Position3DInterface", "Pose")
    app.step(2)
    loc.read()
    assert loc.map == "office"
    msg = loc.SetInitialPoseMessage(
        frame="map", translation=(5.0, 7.25, 0.0), rotation=tuple(yaw_to_quaternion(1.0))
    )
    loc.msgq_enqueue(msg)
    app.step(1)
    pose.read()
    assert abs(float(pose.translation[0]) - 5.0) < 0.3
    assert any("re-initialised at (5.00, 7.25, 1.00)" in r.message for r in log)
    # a pose in another frame is refused with a warning naming the frame
    loc.msgq_enqueue(loc.SetInitialPoseMessage(frame="odom", rotation=(0.0, 0.0, 0.0, 1.0)))
    app.step(1)
    assert any("'odom' ignored" in r.message for r in log if r.level >= LogLevel.WARN)
