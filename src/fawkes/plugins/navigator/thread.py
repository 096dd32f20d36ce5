"""``NavigatorThread``: goals in, motor commands out, at the ACT hook.

It writes ``NavigatorInterface::Navigator`` and ``NavPathInterface::NavPath``, reads
``Position3DInterface::Pose`` and ``Laser360Interface::Laser``, and sends ``TransRotMessage``
to ``MotorInterface::Motor`` every cycle while a goal is active (one zero command when it
ends). A goal runs DRIVING (follow the planned path, see
:mod:`fawkes.plugins.navigator.follower`), then TURNING (to the wanted heading), and ends with
``final`` True and ``error_code`` ERROR_NONE, or an error:

- ERROR_PATH_GEN_FAIL: no path (goal outside the map, inside or too close to an obstacle,
  unreachable, an unknown frame), or no pose (no writer of the Pose, also while driving);
- ERROR_UNKNOWN_PLACE: a PlaceGoto names no place of the map;
- ERROR_OBSTRUCTION: no way around the obstacles the laser sees, or still no progress after
  ``max_replans`` re-plans around them (a re-plan follows ``blocked_time`` seconds of no
  admissible forward motion, or ``stuck_time`` seconds without getting closer to the goal);
- ERROR_MOTOR: the motor interface has no writer.

``StopMessage`` (msgid 0 or the running goal's) ends the goal at once: ``final`` True,
``error_code`` ERROR_NONE, ``msgid`` the StopMessage's id, and a zero motor command.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    WakeupHook,
)
from fawkes.core import Thread
from fawkes.errors import NoWritingInstanceError
from fawkes.plugins._demo.geometry import normalize_angle, quaternion_to_yaw
from fawkes.plugins._demo.map import MapData, map_from_config
from fawkes.plugins._demo.settings import (
    LASER_ID,
    MOTOR_ID,
    NAVIGATOR_ID,
    NAVPATH_ID,
    POSE_ID,
    cfg_float,
    cfg_int,
    cfg_str,
    open_reader,
    open_writer,
    resolve_types,
)
from fawkes.plugins.navigator.commands import (
    MOTION_MESSAGES,
    GoalCommand,
    NavDefaults,
    RejectedCommand,
    TurnCommand,
    apply_parameter,
    motion_command,
    reset_parameters,
    write_path,
)
from fawkes.plugins.navigator.follower import (
    DriveLimits,
    PathFollower,
    drive_command,
    laser_points,
    safe_command,
)
from fawkes.plugins.navigator.planner import GlobalPlanner, PlanResult
from fawkes.plugins.navigator.planning import PlanningThread

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = ["NavigatorThread", "planning_resolution", "warm_up"]


def planning_resolution(cfg: ConfigReader | None) -> float:
    """The cell size of the planner's grid (``/demo/navigator/resolution``, metres)."""
    return cfg_float(cfg, "/demo/navigator/resolution", 0.1)


def warm_up(cfg: ConfigReader | None) -> None:
    """Compute the map's distance grid that ``init()``'s planner is built on and resolve the
    interface types ``init()`` opens, ahead: the warm-up of an isolated worker
    (:mod:`fawkes.isolation.worker`); the map caches the grid, so ``init()`` finds it made."""
    resolve_types(
        "NavigatorInterface",
        "NavPathInterface",
        "Position3DInterface",
        "Laser360Interface",
        "MotorInterface",
    )
    map_from_config(cfg).distance_grid(planning_resolution(cfg))


IDLE, PLANNING, DRIVING, TURNING = "idle", "planning", "driving", "turning"


class NavigatorThread(
    Thread, BlockedTimingAspect, BlackBoardAspect, ConfigurableAspect, LoggingAspect, ClockAspect
):
    """Plans with A*, follows with laser-based avoidance, reports in NavigatorInterface.

    Args:
        planning: The plugin's :class:`PlanningThread` that runs the A* searches off the ACT
            hook (the robot waits, stopped, in state PLANNING until the path is there). None
            plans in this thread's own loop (a thread used on its own, e.g. in a test).
    """

    wakeup_hook = WakeupHook.ACT

    def __init__(self, planning: PlanningThread | None = None) -> None:
        super().__init__("NavigatorThread")
        self.planning = planning
        self._pending = 0  # serial of the plan asked for
        self._pending_code: int | None = None
        self._pending_new_goal = False
        self._now = 0.0
        self.state = IDLE
        self.follower: PathFollower | None = None
        self.world: MapData | None = None
        self._goal = (0.0, 0.0, math.nan)
        self._tol = (0.15, 0.1)
        self._turn_left: float | None = None  # relative turn (TurnMessage) still to do
        self._turn_velocity = 0.0
        self._prev_theta = 0.0
        self._best_remaining = math.inf
        self._last_progress = 0.0
        self._blocked_since = math.inf
        self._replans = 0
        self._turn_start = 0.0
        self._path_key: tuple[int, int] = (-1, -1)
        self._path_id = 0
        self._motor_warned = False
        self._goals = 0  # goals accepted so far: names a goal in the log ("goal #3")
        self._goal_origin = ""  # the message that started the goal, as (sender, id) text

    # ------------------------------------------------------------------ set-up

    def init(self) -> None:
        cfg = self.config
        self.world = map_from_config(cfg)
        self.robot_radius = cfg_float(cfg, "/demo/navigator/robot_radius", 0.25)
        self.planner = GlobalPlanner(
            self.world,
            robot_radius=self.robot_radius,
            resolution=planning_resolution(cfg),
            inflation=cfg_float(cfg, "/demo/navigator/inflation", 0.7),
        )
        if self.planning is not None:
            self.planning.attach(self.planner)
        d = NavDefaults()
        self.defaults = NavDefaults(
            max_velocity=cfg_float(cfg, "/demo/navigator/max_velocity", d.max_velocity),
            max_rotation=cfg_float(cfg, "/demo/navigator/max_rotation", d.max_rotation),
            security_distance=cfg_float(
                cfg, "/demo/navigator/security_distance", d.security_distance
            ),
            tolerance=(
                cfg_float(cfg, "/demo/navigator/translation_tolerance", d.tolerance[0]),
                cfg_float(cfg, "/demo/navigator/orientation_tolerance", d.tolerance[1]),
            ),
        )
        self.lookahead = cfg_float(cfg, "/demo/navigator/lookahead", 0.6)
        self.stuck_time = cfg_float(cfg, "/demo/navigator/stuck_time", 5.0)
        self.blocked_time = cfg_float(cfg, "/demo/navigator/blocked_time", 1.5)
        self.max_replans = cfg_int(cfg, "/demo/navigator/max_replans", 3)
        self.goto_frame = cfg_str(cfg, "/demo/navigator/goto_frame", "map")
        bb = self.blackboard
        self.nav = open_writer(bb, "NavigatorInterface", NAVIGATOR_ID)
        self.path_if = open_writer(bb, "NavPathInterface", NAVPATH_ID)
        self.pose = open_reader(bb, "Position3DInterface", POSE_ID)
        self.laser = open_reader(bb, "Laser360Interface", LASER_ID)
        self.motor = open_reader(bb, "MotorInterface", MOTOR_ID)
        nav = self.nav
        nav.flags = (
            nav.FLAG_CART_GOTO
            | nav.FLAG_POLAR_GOTO
            | nav.FLAG_PLACE_GOTO
            | nav.FLAG_UPDATES_DEST_DIST
            | nav.FLAG_SECURITY_DISTANCE
        )
        reset_parameters(nav, self.defaults)
        nav.target_frame = self.world.frame
        nav.final = True
        nav.error_code = nav.ERROR_NONE
        nav.write()
        self._publish_path([])

    # ------------------------------------------------------------------ loop

    def loop(self) -> None:
        now = self.clock.now().to_float()
        self._now = now
        pose = self.pose
        pose.read()
        have_pose = pose.visibility_history > 0 and pose.has_writer()
        tx, ty, _ = pose.translation
        x, y, theta = float(tx), float(ty), quaternion_to_yaw(pose.rotation)
        self._handle_messages(x, y, theta, have_pose, now)
        if self.state != IDLE and not have_pose:
            self._fail(self.nav.ERROR_PATH_GEN_FAIL, "lost the pose (no localization)")
        elif self.state == PLANNING:
            self._poll_plan()
        elif self.state == DRIVING:
            self._drive(x, y, theta, now)
        elif self.state == TURNING:
            self._turn(theta, now)
        self._prev_theta = theta
        nav = self.nav
        nav.x = x
        nav.y = y
        if self.state == DRIVING and self.follower is not None:
            nav.dest_dist = self.follower.remaining_distance(x, y)
            self._publish_path_progress()
        elif self.state == IDLE:
            nav.dest_dist = 0.0
        nav.write()

    # ------------------------------------------------------------------ messages

    def _handle_messages(
        self, x: float, y: float, theta: float, have_pose: bool, now: float
    ) -> None:
        nav = self.nav
        world = self.world
        assert world is not None
        while True:
            msg: Any = nav.msgq_pop()
            if msg is None:
                return
            kind = msg.type_name()
            if kind == "StopMessage":
                if msg.msgid == 0 or msg.msgid == nav.msgid:
                    self._stop(msg.id())
            elif kind in MOTION_MESSAGES:
                cmd = motion_command(msg, (x, y, theta), world, self.goto_frame, self.defaults)
                self._goal_origin = _origin(msg)
                if isinstance(cmd, TurnCommand):
                    self._begin(msg.id(), x, y, theta)
                    self._turn_left = cmd.angle
                    self._turn_velocity = cmd.velocity
                    self._tol = self.defaults.tolerance
                    self._turn_start = now
                    self.state = TURNING
                elif isinstance(cmd, RejectedCommand):
                    self._begin(msg.id(), x, y, math.nan)
                    code = nav.ERROR_UNKNOWN_PLACE if cmd.place_unknown else nav.ERROR_PATH_GEN_FAIL
                    self._fail(code, cmd.reason)
                else:
                    self._start_goal(cmd, msg.id(), x, y, have_pose, now)
            elif not apply_parameter(nav, msg, self.defaults):
                self.logger.log_debug(self.name, f"{kind} is not supported; ignored")

    # ------------------------------------------------------------------ goals

    def _begin(self, msgid: int, x: float, y: float, ori: float) -> None:
        self._goals += 1
        nav = self.nav
        nav.msgid = msgid
        nav.final = False
        nav.error_code = nav.ERROR_NONE
        nav.dest_x, nav.dest_y = x, y
        nav.dest_ori = 0.0 if math.isnan(ori) else ori
        self.follower = None
        self._turn_left = None
        self._replans = 0

    def _start_goal(
        self, cmd: GoalCommand, msgid: int, x: float, y: float, have_pose: bool, now: float
    ) -> None:
        gx, gy, ori = cmd.x, cmd.y, cmd.ori
        self._begin(msgid, gx, gy, ori)
        if not (math.isfinite(gx) and math.isfinite(gy)):
            self._fail(self.nav.ERROR_PATH_GEN_FAIL, f"goal ({gx}, {gy}) is not finite")
            return
        if not have_pose:
            self._fail(self.nav.ERROR_PATH_GEN_FAIL, "no pose from localization yet")
            return
        self._goal = (gx, gy, ori)
        self._tol = cmd.tolerance
        quick = self.planner.check_goal((x, y), (gx, gy))  # refusals need no search
        if quick is not None:
            self._fail(self.nav.ERROR_PATH_GEN_FAIL, quick.reason)
            return
        self._plan(x, y, new_goal=True, clear=True)

    def _plan(
        self,
        x: float,
        y: float,
        error_code: int | None = None,
        *,
        new_goal: bool = False,
        clear: bool = False,
        obstacles: Any = None,
    ) -> None:
        """Plan from ``(x, y)`` to the goal: in the planning thread (state PLANNING until the
        answer is there), or at once without one."""
        gx, gy, _ = self._goal
        planning = self.planning
        if planning is None:
            if clear:
                self.planner.clear_overlay()
            if obstacles is not None:
                self.planner.add_obstacles(obstacles)
            self._planned(self.planner.plan((x, y), (gx, gy)), error_code, new_goal)
            return
        self._pending = planning.request((x, y), (gx, gy), clear_overlay=clear, obstacles=obstacles)
        self._pending_code = error_code
        self._pending_new_goal = new_goal
        self.follower = None
        self.state = PLANNING
        self._send(0.0, 0.0)

    def _poll_plan(self) -> None:
        planning = self.planning
        assert planning is not None
        answer = planning.result(self._pending)
        if answer is None:
            self._send(0.0, 0.0)  # wait, stopped, for the path
            return
        self._planned(answer.result, self._pending_code, self._pending_new_goal)

    def _planned(self, result: PlanResult, error_code: int | None, new_goal: bool) -> None:
        if not result.ok:
            code = self.nav.ERROR_PATH_GEN_FAIL if error_code is None else error_code
            self._fail(code, result.reason)
            return
        self.follower = PathFollower(result.waypoints)
        self._goal = (result.goal[0], result.goal[1], self._goal[2])
        self._path_id += 1
        self.state = DRIVING
        self._best_remaining = math.inf
        self._last_progress = self._now
        self._blocked_since = math.inf
        self._publish_path_progress()
        if new_goal:
            gx, gy, _ = self._goal
            self.logger.log_info(
                self.name,
                f"goal #{self._goals} ({self._goal_origin}): ({gx:.2f}, {gy:.2f}), "
                f"{self._path_text()}",
            )

    def _path_text(self) -> str:
        f = self.follower
        n = 0 if f is None else len(f.points) - 1
        return f"path of {n} segments"

    def _finish(self) -> None:
        if self.state == PLANNING and self.planning is not None:
            self.planning.drop_request()
        self.state = IDLE
        self.follower = None
        self._turn_left = None
        self._publish_path([])
        self._send(0.0, 0.0)

    def _fail(self, code: int, reason: str) -> None:
        nav = self.nav
        nav.final = True
        nav.error_code = code
        self.logger.log_warn(
            self.name, f"goal #{self._goals} ({self._goal_origin}) failed: {reason}"
        )
        self._finish()

    def _succeed(self) -> None:
        nav = self.nav
        nav.final = True
        nav.error_code = nav.ERROR_NONE
        self.logger.log_info(self.name, f"goal #{self._goals} ({self._goal_origin}) reached")
        self._finish()

    def _stop(self, msgid: int) -> None:
        nav = self.nav
        nav.msgid = msgid
        nav.final = True
        nav.error_code = nav.ERROR_NONE
        if self.state != IDLE:
            self.logger.log_info(self.name, f"goal #{self._goals} ({self._goal_origin}) stopped")
        self._finish()

    # ------------------------------------------------------------------ control

    def _limits(self) -> DriveLimits:
        nav = self.nav
        return DriveLimits(
            max_velocity=float(nav.max_velocity),
            max_rotation=float(nav.max_rotation),
            robot_radius=self.robot_radius,
            margin=float(nav.security_distance),
        )

    def _drive(self, x: float, y: float, theta: float, now: float) -> None:
        f = self.follower
        assert f is not None
        gx, gy, ori = self._goal
        f.update(x, y)
        if math.hypot(gx - x, gy - y) < self._tol[0]:
            if math.isnan(ori):
                self._succeed()
            else:
                self.state = TURNING
                self._turn_start = now
                self._turn(theta, now)
            return
        remaining = f.remaining_distance(x, y)
        if remaining < self._best_remaining - 0.2:
            self._best_remaining = remaining
            self._last_progress = now
            self._blocked_since = math.inf
        elif now - self._last_progress > self.stuck_time:
            self._replan_around_obstacles(x, y, theta, now, "no progress")
            return
        if f.deviation(x, y) > 1.0:
            self._plan(x, y)
            return
        limits = self._limits()
        target = f.lookahead(x, y, self.lookahead)
        v, w = drive_command(x, y, theta, target, math.hypot(gx - x, gy - y), limits)
        laser = self.laser
        laser.read()
        points = laser_points(
            np.asarray(laser.distances, dtype=np.float64), bool(laser.clockwise_angle), 3.0
        )
        v, w, blocked = safe_command(v, w, points, limits, math.hypot(gx - x, gy - y) + 0.1)
        # blocked once since the last progress: re-plan unless progress comes soon
        if blocked and self._blocked_since == math.inf:
            self._blocked_since = now
        elif now - self._blocked_since > self.blocked_time:
            self._replan_around_obstacles(x, y, theta, now, "blocked")
            return
        if self.nav.drive_mode == self.nav.DriveMode.MovingNotAllowed:
            v = w = 0.0
        self._send(v, w)

    def _replan_around_obstacles(
        self, x: float, y: float, theta: float, now: float, why: str
    ) -> None:
        self._replans += 1
        if self._replans > self.max_replans:
            self._fail(
                self.nav.ERROR_OBSTRUCTION,
                f"{why} after {self.max_replans} re-plans around obstacles",
            )
            return
        laser = self.laser
        laser.read()
        local = laser_points(
            np.asarray(laser.distances, dtype=np.float64), bool(laser.clockwise_angle), 4.0
        )
        c, s = math.cos(theta), math.sin(theta)
        world = np.column_stack(
            [x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1]]
        )
        self.logger.log_info(
            self.name,
            f"goal #{self._goals}: {why}, re-planning around {len(world)} laser points "
            f"(attempt {self._replans} of {self.max_replans})",
        )
        self._plan(x, y, self.nav.ERROR_OBSTRUCTION, obstacles=world)

    def _turn(self, theta: float, now: float) -> None:
        nav = self.nav
        if self._turn_left is not None:
            self._turn_left -= normalize_angle(theta - self._prev_theta)
            err = self._turn_left
            limit = self._turn_velocity or float(nav.max_rotation)
        else:
            err = normalize_angle(self._goal[2] - theta)
            limit = float(nav.max_rotation)
        if abs(err) < self._tol[1]:
            self._succeed()
            return
        if now - self._turn_start > 10.0 + abs(err) / max(limit, 0.1):
            self._fail(nav.ERROR_OBSTRUCTION, "could not turn to the wanted heading")
            return
        w = max(-limit, min(limit, 1.5 * err))
        if abs(w) < 0.25:
            w = math.copysign(0.25, err)
        if nav.drive_mode == nav.DriveMode.MovingNotAllowed:
            w = 0.0
        self._send(0.0, w)

    def _send(self, v: float, w: float) -> None:
        motor = self.motor
        try:
            motor.msgq_enqueue(motor.create_message("TransRotMessage", vx=v, vy=0.0, omega=w))
        except NoWritingInstanceError:
            if self.state != IDLE:
                self._fail(self.nav.ERROR_MOTOR, f"no writer of {motor.uid()}")
            elif not self._motor_warned:
                self._motor_warned = True
                self.logger.log_warn(self.name, f"no writer of {motor.uid()}")

    # ------------------------------------------------------------------ path output

    def _publish_path_progress(self) -> None:
        f = self.follower
        if f is None:
            return
        key = (self._path_id, f.segment)
        if key != self._path_key:
            self._path_key = key
            self._publish_path(f.remaining_waypoints())

    def _publish_path(self, points: list[tuple[float, float]]) -> None:
        write_path(self.path_if, points)
        if not points:
            self._path_key = (-1, -1)


def _origin(msg: Any) -> str:
    """The ``(sender, id)`` pair that names a message uniquely, as log text.

    Message ids count per reader instance (SPEC §4), so the id alone does not tell two
    senders apart; the sender is the thread that made the message and its reader's serial.
    """
    sender = msg.sender_id()
    serial = str(sender)[:8] if sender is not None else "?"
    return f"message {msg.id()} from {msg.sender_thread_name()} {serial}"
