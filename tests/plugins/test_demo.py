"""The demo robot end to end: sim, localization, navigator and agent in one Application.

Every test runs the inline executor with desired_loop_time 0, so the sim advances a fixed
step per iteration: deterministic (fixed seeds) and much faster than real time. Loops are
bounded in iterations.
"""

from __future__ import annotations

import importlib
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from fawkes import Application
from fawkes.config import Configuration, default_config_dir
from fawkes.logging import LogLevel
from fawkes.plugins._demo import quaternion_to_yaw
from fawkes.plugins.agent import AgentThread
from fawkes.plugins.navigator import PlanningThread

STEP = 0.05


def make_config(**values: Any) -> Configuration:
    cfg = Configuration()
    cfg.set_string("/fawkes/mainapp/executor", "inline")
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 0)
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    cfg.set_float("/demo/sim/step", STEP)
    for path, value in values.items():
        cfg.set_value("/" + path.replace("__", "/"), value)
    return cfg


@pytest.fixture
def run() -> Iterator[Any]:
    apps: list[Application] = []

    def start(plugins: str, **values: Any) -> Application:
        app = Application(make_config(**values))
        apps.append(app)
        app.plugin_manager.load(plugins)
        return settle_planning(app)

    yield start
    for app in apps:
        app.stop()


def settle_planning(app: Application) -> Application:
    """Make each ``app.step()`` wait for the navigator's planning thread to be idle.

    A* runs in a continuous thread of the navigator (off the ACT hook), in real time, while
    the inline steps here are far faster than real time: waiting after each step makes a
    path arrive in the cycle after it was asked for, as deterministically as before.
    """
    step = app.step

    def stepping(n: int = 1) -> None:
        for _ in range(n):
            step(1)
            for t in app.thread_manager.threads():
                if isinstance(t, current(PlanningThread)):
                    assert t.wait_idle(10.0), "the planning thread did not finish in 10 s"

    app.step = stepping  # type: ignore[method-assign]
    return app


def current(cls: type[Any]) -> type[Any]:
    """The class as its module defines it now (a plugin reload in an earlier test re-imports
    the module, and the threads of a newly loaded plugin are instances of the new class)."""
    found: type[Any] = getattr(importlib.import_module(cls.__module__), cls.__qualname__)
    return found


def pose_of(iface: Any) -> tuple[float, float, float]:
    iface.read()
    t = iface.translation
    return float(t[0]), float(t[1]), quaternion_to_yaw(iface.rotation)


def agent_of(app: Application) -> AgentThread:
    for t in app.thread_manager.threads():
        if isinstance(t, current(AgentThread)):
            return t
    raise AssertionError("no AgentThread")


def step_until(app: Application, cond: Any, max_iterations: int) -> int:
    for i in range(max_iterations):
        app.step()
        if cond():
            return i + 1
    raise AssertionError(f"condition not met within {max_iterations} iterations")


# ---------------------------------------------------------------------- the patrol


@pytest.mark.slow
def test_robot_patrols_three_waypoints_without_collision(run: Any) -> None:
    waypoints = ["kitchen", "9.0,9.8,1.5708", "lab"]
    app = run(
        "sim,localization,navigator,agent",
        demo__agent__waypoints=waypoints,
        demo__agent__loop=False,
        demo__agent__dwell=0.5,
    )
    bb = app.blackboard
    nav = bb.open_for_reading("NavigatorInterface", "Navigator")
    truth = bb.open_for_reading("Position3DInterface", "SimPose")
    estimate = bb.open_for_reading("Position3DInterface", "Pose")
    bumper = bb.open_for_reading("SwitchInterface", "Bumper")
    agent = agent_of(app)
    arrivals: list[tuple[float, float, float, float, float, float]] = []
    worst_estimate = 0.0
    was_final = True
    for _ in range(4000):  # 200 s of simulated time at most
        app.step()
        nav.read()
        x, y, ori = pose_of(truth)
        ex, ey, _ = pose_of(estimate)
        worst_estimate = max(worst_estimate, math.hypot(ex - x, ey - y))
        if nav.final and not was_final:
            assert nav.error_code == nav.ERROR_NONE
            arrivals.append((x, y, ori, nav.dest_x, nav.dest_y, nav.dest_ori))
        was_final = nav.final
        if len(agent.arrivals) == 3:
            break
    assert [text for _, text in agent.arrivals] == waypoints
    assert agent.failures == []
    assert len(arrivals) == 3
    places = {"kitchen": (10.0, 2.0), "lab": (16.5, 2.5)}
    expected = [places["kitchen"], (9.0, 9.8), places["lab"]]
    for (x, y, ori, dx, dy, dori), (wx, wy) in zip(arrivals, expected, strict=True):
        assert (dx, dy) == pytest.approx((wx, wy), abs=1e-4)
        assert math.hypot(x - wx, y - wy) < 0.3
        assert abs(math.remainder(ori - dori, math.tau)) < 0.25
    bumper.read()
    assert bumper.activation_count == 0
    assert worst_estimate < 0.15


def test_agent_goes_on_after_a_failed_waypoint(run: Any) -> None:
    app = run(
        "sim,localization,navigator,agent",
        demo__agent__waypoints=["0.0,3.0", "3.5,7.25"],
        demo__agent__loop=False,
        demo__agent__dwell=0.0,
    )
    agent = agent_of(app)
    step_until(app, lambda: len(agent.arrivals) == 1, 600)
    assert [(i, text) for i, text, _ in agent.failures] == [(0, "0.0,3.0")]
    assert agent.failures[0][2] == 8  # ERROR_PATH_GEN_FAIL
    assert agent.arrivals == [(1, "3.5,7.25")]


def test_pausing_the_agent_stops_the_robot(run: Any) -> None:
    app = run("sim,localization,navigator,agent", demo__agent__waypoints=["18.5,7.25"])
    bb = app.blackboard
    motor = bb.open_for_reading("MotorInterface", "Motor")
    switch = bb.open_for_reading("SwitchInterface", "Agent")
    nav = bb.open_for_reading("NavigatorInterface", "Navigator")
    step_until(app, lambda: (motor.read(), motor.vx > 0.5)[1], 200)
    switch.msgq_enqueue(switch.DisableSwitchMessage())
    step_until(app, lambda: (motor.read(), abs(motor.vx) < 0.01)[1], 30)
    switch.read()
    nav.read()
    assert switch.enabled is False
    assert nav.final is True
    app.step(40)
    motor.read()
    assert abs(motor.vx) < 0.01 and abs(motor.omega) < 0.01


def test_agent_sends_its_goal_again_when_the_navigator_comes_back(run: Any) -> None:
    app = run("sim,localization,navigator,agent", demo__agent__waypoints=["5.0,7.25"])
    agent = agent_of(app)
    warnings: list[str] = []
    app.logger.add_listener(
        lambda r: warnings.append(r.message) if r.level >= LogLevel.WARN else None
    )
    app.step(10)
    app.plugin_manager.unload("navigator")
    app.step(5)  # no navigator: the agent waits
    assert any("navigator is gone" in w for w in warnings)
    app.plugin_manager.load("navigator")
    step_until(app, lambda: len(agent.arrivals) == 1, 400)
    assert agent.failures == []


def test_navigator_gives_up_when_the_pose_is_lost(run: Any) -> None:
    app = run("sim,localization,navigator")
    bb = app.blackboard
    nav = bb.open_for_reading("NavigatorInterface", "Navigator")
    motor = bb.open_for_reading("MotorInterface", "Motor")
    goto(nav, 18.5, 7.25)
    step_until(app, lambda: (motor.read(), motor.vx > 0.5)[1], 200)
    app.plugin_manager.unload("localization")
    app.step(1)
    nav.read()
    assert (nav.final, nav.error_code) == (True, nav.ERROR_PATH_GEN_FAIL)
    step_until(app, lambda: (motor.read(), abs(motor.vx) < 0.01)[1], 20)


# ---------------------------------------------------------------------- navigator errors


def goto(nav: Any, x: float, y: float, ori: float = 0.0) -> int:
    return int(nav.msgq_enqueue(nav.CartesianGotoMessage(x=x, y=y, orientation=ori)))


@pytest.mark.parametrize(
    ("x", "y", "what"),
    [(0.0, 3.0, "inside the outer wall"), (10.0, 3.4, "inside the table"), (30.0, -4.0, "off map")],
)
def test_unreachable_goal_is_final_with_an_error(run: Any, x: float, y: float, what: str) -> None:
    app = run("sim,localization,navigator")
    nav = app.blackboard.open_for_reading("NavigatorInterface", "Navigator")
    msgid = goto(nav, x, y)
    app.step(2)
    nav.read()
    assert nav.msgid == msgid, what
    assert nav.final is True
    assert nav.error_code == nav.ERROR_PATH_GEN_FAIL
    assert (nav.dest_x, nav.dest_y) == pytest.approx((x, y))


def test_goal_in_an_enclosed_room_fails_at_once(run: Any, tmp_path: Path) -> None:
    world = tmp_path / "closed.yaml"
    world.write_text(
        "bounds: [0, 0, 10, 6]\n"
        "walls: [[0, 0, 10, 0], [10, 0, 10, 6], [10, 6, 0, 6], [0, 6, 0, 0],\n"
        "        [6, 0, 6, 6]]\n"
        "start: [2, 3, 0]\n",
        encoding="utf-8",
    )
    app = run("sim,localization,navigator", demo__map=str(world))
    nav = app.blackboard.open_for_reading("NavigatorInterface", "Navigator")
    msgid = goto(nav, 8.0, 3.0)
    app.step(2)
    nav.read()
    assert (nav.msgid, nav.final, nav.error_code) == (msgid, True, nav.ERROR_PATH_GEN_FAIL)


def test_obstacle_not_on_the_map_blocking_the_way_gives_error_obstruction(
    run: Any, tmp_path: Path
) -> None:
    world = tmp_path / "blocked.yaml"
    world.write_text(
        "bounds: [0, 0, 10, 4]\n"
        "walls: [[0, 0, 10, 0], [10, 0, 10, 4], [10, 4, 0, 4], [0, 4, 0, 0]]\n"
        "unmapped_obstacles: [[[5, 0], [5.3, 0], [5.3, 4], [5, 4]]]\n"
        "start: [1, 2, 0]\n",
        encoding="utf-8",
    )
    app = run("sim,localization,navigator", demo__map=str(world))
    nav = app.blackboard.open_for_reading("NavigatorInterface", "Navigator")
    bumper = app.blackboard.open_for_reading("SwitchInterface", "Bumper")
    msgid = goto(nav, 8.0, 2.0)
    step_until(app, lambda: (nav.read(), nav.final)[1], 600)
    assert (nav.msgid, nav.error_code) == (msgid, nav.ERROR_OBSTRUCTION)
    bumper.read()
    assert bumper.activation_count == 0


def test_unknown_place_reports_error_unknown_place(run: Any) -> None:
    app = run("sim,localization,navigator")
    nav = app.blackboard.open_for_reading("NavigatorInterface", "Navigator")
    msgid = nav.msgq_enqueue(nav.PlaceGotoMessage(place="attic"))
    app.step(2)
    nav.read()
    assert (nav.msgid, nav.final, nav.error_code) == (msgid, True, nav.ERROR_UNKNOWN_PLACE)


def test_stop_message_stops_the_base_within_a_few_cycles(run: Any) -> None:
    app = run("sim,localization,navigator")
    bb = app.blackboard
    nav = bb.open_for_reading("NavigatorInterface", "Navigator")
    motor = bb.open_for_reading("MotorInterface", "Motor")
    truth = bb.open_for_reading("Position3DInterface", "SimPose")
    goto(nav, 18.5, 7.25)
    step_until(app, lambda: (motor.read(), motor.vx > 0.6)[1], 200)
    nav.read()
    assert nav.final is False
    stop_id = nav.msgq_enqueue(nav.StopMessage(msgid=0))
    cycles = step_until(app, lambda: (motor.read(), abs(motor.vx) < 0.01)[1], 20)
    assert cycles * STEP <= 0.6
    nav.read()
    assert (nav.final, nav.error_code, nav.msgid) == (True, nav.ERROR_NONE, stop_id)
    before = pose_of(truth)
    app.step(40)
    after = pose_of(truth)
    assert math.hypot(after[0] - before[0], after[1] - before[1]) < 0.01
    path = bb.open_for_reading("NavPathInterface", "NavPath")
    path.read()
    assert path.path_length == 0


def test_goal_with_orientation_and_path_published(run: Any) -> None:
    app = run("sim,localization,navigator")
    bb = app.blackboard
    nav = bb.open_for_reading("NavigatorInterface", "Navigator")
    path = bb.open_for_reading("NavPathInterface", "NavPath")
    truth = bb.open_for_reading("Position3DInterface", "SimPose")
    goto(nav, 3.0, 3.0, -1.0)
    app.step(2)
    path.read()
    assert path.path_length >= 2
    nodes = [path.get(f"path_node_{i + 1}") for i in range(path.path_length)]
    last = tuple(float(v) for v in nodes[-1].split(","))
    assert last == pytest.approx((3.0, 3.0))
    step_until(app, lambda: (nav.read(), nav.final)[1], 800)
    assert nav.error_code == nav.ERROR_NONE
    x, y, ori = pose_of(truth)
    assert math.hypot(x - 3.0, y - 3.0) < 0.3
    assert abs(math.remainder(ori + 1.0, math.tau)) < 0.2


def test_robot_frame_goals_and_speed_limit(run: Any) -> None:
    app = run("sim,localization,navigator", demo__navigator__goto_frame="robot")
    bb = app.blackboard
    nav = bb.open_for_reading("NavigatorInterface", "Navigator")
    motor = bb.open_for_reading("MotorInterface", "Motor")
    nav.msgq_enqueue(nav.SetMaxVelocityMessage(max_velocity=0.3))
    goto(nav, 3.0, 0.0)  # 3 m ahead of the start pose (2, 7.25, 0)
    fastest = 0.0
    for _ in range(60):
        app.step()
        motor.read()
        fastest = max(fastest, motor.vx)
    nav.read()
    assert (nav.dest_x, nav.dest_y) == pytest.approx((5.0, 7.25), abs=0.05)
    assert nav.max_velocity == pytest.approx(0.3)
    assert 0.2 < fastest <= 0.3 + 1e-6


def test_turn_and_polar_goto(run: Any) -> None:
    app = run("sim,localization,navigator")
    bb = app.blackboard
    nav = bb.open_for_reading("NavigatorInterface", "Navigator")
    truth = bb.open_for_reading("Position3DInterface", "SimPose")
    nav.msgq_enqueue(nav.TurnMessage(angle=math.pi / 2, velocity=0.0))
    step_until(app, lambda: (nav.read(), nav.final)[1], 200)
    x, y, ori = pose_of(truth)
    assert nav.error_code == nav.ERROR_NONE
    assert abs(math.remainder(ori - math.pi / 2, math.tau)) < 0.15
    assert math.hypot(x - 2.0, y - 7.25) < 0.05
    # 2 m to the robot's right (it faces north now): east along the corridor
    ex, ey, eo = pose_of(bb.open_for_reading("Position3DInterface", "Pose"))
    nav.msgq_enqueue(nav.PolarGotoMessage(phi=-math.pi / 2, dist=2.0, orientation=0.0))
    app.step(1)
    nav.read()
    want = (ex + 2.0 * math.cos(eo - math.pi / 2), ey + 2.0 * math.sin(eo - math.pi / 2))
    assert (nav.dest_x, nav.dest_y) == pytest.approx(want, abs=0.05)  # (still settling)
    assert nav.dest_x == pytest.approx(4.0, abs=0.05)
    step_until(app, lambda: (nav.read(), nav.final)[1], 300)
    x, y, ori = pose_of(truth)
    assert nav.error_code == nav.ERROR_NONE
    assert math.hypot(x - nav.dest_x, y - nav.dest_y) < 0.3


# ---------------------------------------------------------------------- the sim


def test_driving_into_a_wall_stops_the_base_and_reports_it(run: Any) -> None:
    app = run("sim", demo__sim__start_pose="4.5,7.25,1.5708")  # facing the corridor wall
    bb = app.blackboard
    motor = bb.open_for_reading("MotorInterface", "Motor")
    bumper = bb.open_for_reading("SwitchInterface", "Bumper")
    truth = bb.open_for_reading("Position3DInterface", "SimPose")
    warnings: list[str] = []
    app.logger.add_listener(
        lambda r: warnings.append(r.message) if r.level >= LogLevel.WARN else None
    )
    for _ in range(60):
        motor.msgq_enqueue(motor.TransRotMessage(vx=0.8, vy=0.0, omega=0.0))
        app.step()
    motor.read()
    bumper.read()
    _, y, _ = pose_of(truth)
    assert bumper.enabled is True
    assert bumper.activation_count == 1
    assert motor.vx == 0.0
    # the disc (radius 0.22) touches the wall face at y = 8.425 and is not inside it
    assert 8.425 - 0.22 - 0.03 < y <= 8.425 - 0.22 + 1e-6
    assert any("collision" in w for w in warnings)
    # backing off releases the bumper
    for _ in range(10):
        motor.msgq_enqueue(motor.TransRotMessage(vx=-0.3, vy=0.0, omega=0.0))
        app.step()
    bumper.read()
    assert bumper.enabled is False


def test_sim_acceleration_limit_odometry_and_laser(run: Any) -> None:
    app = run("sim", demo__sim__laser__noise=0.0, demo__sim__start_pose="4.5,7.25,3.14159265")
    bb = app.blackboard
    motor = bb.open_for_reading("MotorInterface", "Motor")
    laser = bb.open_for_reading("Laser360Interface", "Laser")
    laser.read()
    # at (4.5, 7.25) facing west: the outer wall ahead, the corridor walls' faces 1.175 m
    # left (south) and right (north), a pillar behind
    assert laser.distances[0] == pytest.approx(4.5 - 0.075, abs=1e-3)
    assert laser.distances[90] == pytest.approx(7.25 - 6.075, abs=1e-3)
    assert laser.distances[270] == pytest.approx(8.425 - 7.25, abs=1e-3)
    assert laser.distances[180] == pytest.approx(5.85 - 4.5, abs=1e-3)
    assert laser.clockwise_angle is False
    motor.msgq_enqueue(motor.TransRotMessage(vx=1.0, vy=0.0, omega=0.0))
    app.step(2)  # the command is taken after the first step's physics
    motor.read()
    assert motor.des_vx == pytest.approx(1.0)
    assert motor.vx == pytest.approx(1.0 * STEP, abs=1e-6)  # 1 m/s² for one step
    for _ in range(20):
        motor.msgq_enqueue(motor.TransRotMessage(vx=1.0, vy=0.0, omega=0.0))
        app.step()
    motor.read()
    assert motor.vx == pytest.approx(1.0)
    # 20 steps of ramping up by 0.05 m/s, then one at 1 m/s
    assert motor.odometry_position_x == pytest.approx(0.05 * 0.05 * 210 + 0.05, abs=1e-4)
    x, _, _ = pose_of(bb.open_for_reading("Position3DInterface", "SimPose"))
    assert x == pytest.approx(4.5 - motor.odometry_position_x, abs=1e-4)
    assert motor.odometry_position_y == pytest.approx(0.0, abs=1e-6)
    motor.msgq_enqueue(motor.ResetOdometryMessage())
    app.step()
    motor.read()
    assert motor.odometry_path_length < 0.1
    motor.msgq_enqueue(motor.SetMotorStateMessage(motor_state=motor.MOTOR_DISABLED))
    app.step(2)
    motor.msgq_enqueue(motor.TransRotMessage(vx=1.0, vy=0.0, omega=0.0))
    app.step(10)
    motor.read()
    assert motor.motor_state == motor.MOTOR_DISABLED
    assert motor.vx == 0.0 and motor.des_vx == 0.0


def test_sim_clock_steps_the_application_clock(run: Any) -> None:
    app = run("sim")
    t0 = app.clock.now()
    app.step(20)
    assert app.clock.now() - t0 == pytest.approx(20 * STEP, abs=1e-6)
    motor = app.blackboard.open_for_reading("MotorInterface", "Motor")
    motor.read()
    assert motor.timestamp() == app.clock.now()


def test_threaded_executor_runs_in_real_time_mode() -> None:
    cfg = make_config()
    cfg.set_string("/fawkes/mainapp/executor", "threaded")
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 20000)
    cfg.set_float("/demo/sim/real_time_factor", 4.0)
    app = Application(cfg)
    try:
        app.plugin_manager.load("sim,localization,navigator")
        app.start()
        nav = app.blackboard.open_for_reading("NavigatorInterface", "Navigator")
        truth = app.blackboard.open_for_reading("Position3DInterface", "SimPose")
        t0 = app.clock.now()
        goto(nav, 4.0, 7.25)
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline:
            nav.read()
            if nav.final and nav.msgid != 0:
                break
            time.sleep(0.02)
        assert nav.final and nav.error_code == nav.ERROR_NONE
        x, y, _ = pose_of(truth)
        assert math.hypot(x - 4.0, y - 7.25) < 0.3
        assert app.clock.now() - t0 > 1.0  # simulated seconds passed
    finally:
        app.stop()


# ---------------------------------------------------------------------- localization


@pytest.mark.parametrize("matching", [True, False])
def test_scan_matching_corrects_a_wrong_initial_pose(run: Any, matching: bool) -> None:
    app = run(
        "sim,localization",
        demo__localization__initial_pose="2.25,7.1,0.08",
        demo__localization__scan_matching=matching,
    )
    estimate = app.blackboard.open_for_reading("Position3DInterface", "Pose")
    truth = app.blackboard.open_for_reading("Position3DInterface", "SimPose")
    app.step(30)
    ex, ey, eo = pose_of(estimate)
    x, y, o = pose_of(truth)
    error = math.hypot(ex - x, ey - y)
    if matching:
        assert error < 0.05
        assert abs(eo - o) < 0.03
    else:
        assert error == pytest.approx(math.hypot(0.25, 0.15), abs=1e-6)


def test_noisy_odometry_drifts_without_scan_matching(run: Any) -> None:
    def drive(matching: bool) -> float:
        app = run(
            "sim,localization",
            demo__localization__noise=0.3,
            demo__localization__scan_matching=matching,
        )
        motor = app.blackboard.open_for_reading("MotorInterface", "Motor")
        estimate = app.blackboard.open_for_reading("Position3DInterface", "Pose")
        truth = app.blackboard.open_for_reading("Position3DInterface", "SimPose")
        worst = 0.0
        for i in range(300):
            omega = 0.6 if (i // 60) % 2 else -0.6
            motor.msgq_enqueue(motor.TransRotMessage(vx=0.4, vy=0.0, omega=omega))
            app.step()
            ex, ey, _ = pose_of(estimate)
            x, y, _ = pose_of(truth)
            worst = max(worst, math.hypot(ex - x, ey - y))
        return worst

    assert drive(True) < 0.1
    assert drive(False) > 0.1


# ---------------------------------------------------------------------- config


def test_shipped_demo_config_runs_the_demo() -> None:
    cfg = Configuration(default_config_dir())
    assert cfg.get_string("/demo/map") == "office"
    assert cfg.get_float("/demo/sim/real_time_factor") == 1.0
    assert cfg.get_string("/demo/sim/time_mode") == "auto"
    assert len(cfg.get_strings("/demo/agent/waypoints")) >= 3
    cfg.set_string("/fawkes/mainapp/executor", "inline")
    cfg.set_uint("/fawkes/mainapp/desired_loop_time", 0)
    cfg.set_strings("/fawkes/logging/targets", ["cache"])
    app = settle_planning(Application(cfg))
    try:
        app.plugin_manager.load("sim,localization,navigator,agent")
        loaded = app.plugin_manager.loaded()
        assert loaded == ["sim", "localization", "navigator", "skiller", "agent"]
        t0 = app.clock.now()
        app.step(40)
        assert app.clock.now() - t0 == pytest.approx(40 * 0.05, abs=1e-6)
        nav = app.blackboard.open_for_reading("NavigatorInterface", "Navigator")
        nav.read()
        assert nav.final is False and nav.msgid != 0  # patrolling
    finally:
        app.stop()


def test_loading_the_sim_again_keeps_simulated_time_monotonic(run: Any) -> None:
    app = run("sim,localization", demo__sim__step=10.0)  # far ahead of the wall clock
    motor = app.blackboard.open_for_reading("MotorInterface", "Motor")
    app.step(100)
    motor.read()
    before = motor.timestamp()
    app.plugin_manager.unload("sim")  # (reload would also re-import the modules)
    app.plugin_manager.load("sim")
    app.step(1)
    motor.read()
    assert motor.refreshed()
    assert motor.timestamp() > before
    assert app.clock.now() > before


def test_unloading_the_demo_closes_its_interfaces(run: Any) -> None:
    app = run("sim,localization,navigator,agent")
    app.step(5)
    for name in ("agent", "skiller", "navigator", "localization", "sim"):
        app.plugin_manager.unload(name)
    assert app.blackboard.list_all() == []
    assert app.clock.source is None
