"""``LocalizationThread``: dead reckoning from odometry, corrected by scan matching.

At SENSOR_PROCESS it reads ``MotorInterface::Motor``'s odometry, turns the change since the
previous iteration into a motion in the robot frame, adds noise (``/demo/localization/noise``:
standard deviation per metre driven and per radian turned; a deterministic generator seeded
from ``/demo/localization/seed``) and applies it to the pose estimate. Then, if enabled, it
matches the latest ``Laser360Interface::Laser`` scan against the map
(:class:`~fawkes.plugins.localization.matcher.ScanMatcher`) and takes the matched pose when
the match is good. The result goes to ``Position3DInterface::Pose`` (frame ``map``) with a
covariance (x, y, yaw entries); ``visibility_history`` counts the published estimates. The
correction of odometry, ``map -> odom`` (pose ∘ odometry⁻¹), is published as a transform
(``TransformInterface::/tf/odom``), stamped with the odometry's time.
"""

from __future__ import annotations

import math
import uuid
from typing import TYPE_CHECKING, Any

import numpy as np

# numpy imports its random module at first use; imported here, an isolated localization's
# worker pays for it while it imports the plugin ahead of its load, not in init()
from numpy.random import default_rng

from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ConfigurableAspect,
    LoggingAspect,
    TransformAspect,
    TransformAspectMode,
    WakeupHook,
)
from fawkes.blackboard import BBIL_FLAG_WRITER, BlackBoardInterfaceListener
from fawkes.core import Thread
from fawkes.plugins._demo.geometry import normalize_angle, quaternion_to_yaw, yaw_to_quaternion
from fawkes.plugins._demo.grid import Grid
from fawkes.plugins._demo.map import MapData, map_from_config
from fawkes.plugins._demo.settings import (
    LASER_ID,
    LOCALIZATION_ID,
    MOTOR_ID,
    POSE_ID,
    cfg_bool,
    cfg_float,
    cfg_int,
    cfg_pose,
    open_reader,
    open_writer,
)
from fawkes.plugins.localization.matcher import MatchResult, ScanMatcher
from fawkes.tf import Transform

if TYPE_CHECKING:
    from fawkes.config.reader import ConfigReader

__all__ = ["LocalizationThread", "matching_grid"]

_INT32_MAX = 2**31 - 1
# covariance slots of (x, y, yaw) in the 6x6 row-major matrix over x, y, z, rx, ry, rz
_COV_INDEX = (0, 1, 5)


def matching_grid(cfg: ConfigReader | None, world: MapData | None = None) -> Grid | None:
    """The map's distance grid the scan matcher works on (None: scan matching is off).

    ``init()`` takes it from here; the plugin's warm-up (an isolated worker computes it
    while the main process loads the plugins before) calls it too: the map caches the grid,
    so ``init()`` finds it made.
    """
    if not cfg_bool(cfg, "/demo/localization/scan_matching", True):
        return None
    if world is None:
        world = map_from_config(cfg)
    return world.distance_grid(cfg_float(cfg, "/demo/localization/resolution", 0.05))


class LocalizationThread(
    Thread,
    BlockedTimingAspect,
    BlackBoardAspect,
    ConfigurableAspect,
    LoggingAspect,
    TransformAspect,
):
    """Publishes the robot's estimated pose and the map -> odom transform."""

    wakeup_hook = WakeupHook.SENSOR_PROCESS
    tf_mode = TransformAspectMode.ONLY_PUBLISHER
    tf_frame_id = "odom"

    def __init__(self) -> None:
        super().__init__("LocalizationThread")
        self.x = self.y = self.theta = 0.0
        self._odo: tuple[float, float, float, float] | None = None
        self.matcher: ScanMatcher | None = None
        self.last_match: MatchResult | None = None
        self.matches = 0
        self._iteration = 0
        self.cov = np.diag([0.1**2, 0.1**2, 0.05**2])
        self.reinits = 0  # re-initialisations (a new odometry source or a SetInitialPose)
        self._watch = _WriterWatch()
        self._seen_writers = 0

    def init(self) -> None:
        cfg = self.config
        world = map_from_config(cfg)
        start = (
            cfg_pose(cfg, "/demo/localization/initial_pose")
            or cfg_pose(cfg, "/demo/sim/start_pose")
            or world.start
        )
        self.x, self.y, self.theta = start
        self.start_pose = start
        self.frame = world.frame
        self.noise = max(0.0, cfg_float(cfg, "/demo/localization/noise", 0.05))
        self.rng = default_rng(cfg_int(cfg, "/demo/localization/seed", 2))
        self.scan_matching = cfg_bool(cfg, "/demo/localization/scan_matching", True)
        self.match_every = max(1, cfg_int(cfg, "/demo/localization/match_every", 1))
        grid = matching_grid(cfg, world)
        if grid is not None:
            self.matcher = ScanMatcher(
                grid,
                beams=cfg_int(cfg, "/demo/localization/beams", 90),
                max_range=cfg_float(cfg, "/demo/sim/laser/max_range", 8.0),
            )
        bb = self.blackboard
        self.motor = open_reader(bb, "MotorInterface", MOTOR_ID)
        self.laser = open_reader(bb, "Laser360Interface", LASER_ID)
        self.pose = open_writer(bb, "Position3DInterface", POSE_ID)
        self.pose.frame = self.frame
        self.loc = open_writer(bb, "LocalizationInterface", LOCALIZATION_ID)
        self.loc.map = world.name[:63]
        self.loc.write()
        # a new writer of the odometry (the sim reloaded) means a robot back at its start
        self._watch.bbil_add_writer_interface(self.motor)
        bb.register_listener(self._watch, BBIL_FLAG_WRITER)
        self._seen_writers = self._watch.writers_added
        self._publish()

    def finalize(self) -> None:
        """Stop listening for the odometry's writers."""
        self.blackboard.unregister_listener(self._watch)

    def loop(self) -> None:
        self._iteration += 1
        self._check_source()
        self._handle_messages()
        self._dead_reckoning()
        matcher = self.matcher
        if matcher is not None and self._iteration % self.match_every == 0:
            laser = self.laser
            laser.read()
            if laser.refreshed():
                ranges = np.asarray(laser.distances, dtype=np.float64)
                result = matcher.match(
                    self.x, self.y, self.theta, ranges, bool(laser.clockwise_angle)
                )
                self.last_match = result
                if result.ok:
                    self.matches += 1
                    self.x, self.y, self.theta = result.x, result.y, result.theta
                    self.cov = result.covariance
        self._publish()

    def _check_source(self) -> None:
        """Re-initialise when the odometry got a new writer since the last cycle.

        A new writer of ``MotorInterface::Motor`` (the sim was reloaded) starts a new robot
        at its start pose with fresh odometry: the old estimate would leave the robot lost
        for good, so the estimate goes back to the initial pose.
        """
        added = self._watch.writers_added
        if added == self._seen_writers:
            return
        self._seen_writers = added
        self._reinit(self.start_pose, "the odometry has a new writer (the sim was restarted)")

    def _reinit(self, pose: tuple[float, float, float], why: str, cov: Any = None) -> None:
        self.x, self.y, self.theta = pose
        self._odo = None  # the next odometry reading is the new reference
        self.cov = np.diag([0.1**2, 0.1**2, 0.05**2]) if cov is None else cov
        self.reinits += 1
        self.logger.log_info(
            self.name,
            f"re-initialised at ({pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.2f}): {why}",
        )

    def _handle_messages(self) -> None:
        """SetInitialPoseMessage (as RViz' "2D Pose Estimate"): the estimate jumps there."""
        loc = self.loc
        while True:
            msg: Any = loc.msgq_pop()
            if msg is None:
                return
            if msg.type_name() != "SetInitialPoseMessage":
                continue
            frame = str(msg.frame)
            if frame not in ("", self.frame):
                self.logger.log_warn(
                    self.name,
                    f"SetInitialPoseMessage in frame {frame!r} ignored: poses are in "
                    f"{self.frame!r}",
                )
                continue
            tx, ty, _ = msg.translation
            q = msg.rotation
            if not all(math.isfinite(v) for v in (tx, ty, *q)) or not any(q):
                self.logger.log_warn(self.name, "SetInitialPoseMessage ignored: not a finite pose")
                continue
            full = msg.covariance
            cov = np.array([[full[a * 6 + b] for b in _COV_INDEX] for a in _COV_INDEX])
            use = cov if np.all(np.isfinite(cov)) and np.any(cov) else None
            origin = msg.sender_thread_name()
            pose = (float(tx), float(ty), quaternion_to_yaw(q))
            self._reinit(pose, f"initial pose from {origin} (message {msg.id()})", use)

    def _dead_reckoning(self) -> None:
        motor = self.motor
        motor.read()
        ox = float(motor.odometry_position_x)
        oy = float(motor.odometry_position_y)
        ot = float(motor.odometry_orientation)
        length = float(motor.odometry_path_length)
        last = self._odo
        self._odo = (ox, oy, ot, length)
        if last is None or length < last[3] - 1e-6:
            return  # first reading, or the odometry was reset: no motion to apply
        lx, ly, lt, _ = last
        c, s = math.cos(lt), math.sin(lt)
        dx, dy = ox - lx, oy - ly
        fwd = c * dx + s * dy
        side = -s * dx + c * dy
        dtheta = normalize_angle(ot - lt)
        if fwd == 0.0 and side == 0.0 and dtheta == 0.0:
            return
        if self.noise > 0.0:
            dist = math.hypot(fwd, side)
            n_t, n_s, n_r = self.rng.normal(0.0, 1.0, 3)
            fwd += n_t * self.noise * dist
            side += n_s * 0.5 * self.noise * dist
            dtheta += n_r * self.noise * (abs(dtheta) + 0.5 * dist)
            var_t = (self.noise * dist) ** 2
            var_r = (self.noise * (abs(dtheta) + 0.5 * dist)) ** 2
            self.cov = self.cov + np.diag([var_t, var_t, var_r])
        c, s = math.cos(self.theta), math.sin(self.theta)
        self.x += c * fwd - s * side
        self.y += s * fwd + c * side
        self.theta = normalize_angle(self.theta + dtheta)

    def _publish(self) -> None:
        pose = self.pose
        pose.translation = (self.x, self.y, 0.0)
        pose.rotation = yaw_to_quaternion(self.theta)
        cov = [0.0] * 36
        for a, ia in enumerate(_COV_INDEX):
            for b, ib in enumerate(_COV_INDEX):
                cov[ia * 6 + ib] = float(self.cov[a, b])
        pose.covariance = cov
        pose.visibility_history = min(pose.visibility_history + 1, _INT32_MAX)
        pose.write()
        if self._odo is not None:  # map -> odom = (map -> base_link) * (odom -> base_link)^-1
            ox, oy, ot, _ = self._odo
            correction = Transform.from_2d(self.x, self.y, self.theta) * (
                Transform.from_2d(ox, oy, ot).inverse()
            )
            stamp = self.motor.timestamp()
            self.tf_publisher.send_transform(correction, stamp, "map", "odom")


class _WriterWatch(BlackBoardInterfaceListener):
    """Counts the writers added to the watched interfaces (events come from other threads;
    an int increment is atomic enough for a counter compared in the owner's loop)."""

    def __init__(self) -> None:
        super().__init__("LocalizationOdometryWatch")
        self.writers_added = 0

    def bb_interface_writer_added(self, iface: object, serial: uuid.UUID) -> None:
        self.writers_added += 1
