"""``SimThread``: the simulated world, base and laser, run at SENSOR_ACQUIRE.

Each iteration it integrates the base over the simulated time since the previous iteration
(with the commands received so far), takes the motor commands queued since then (effective
from now on), ray-casts the laser at the new pose, and publishes:

- ``MotorInterface::Motor``: motor state, drive mode, wheel RPMs, odometry, actual (``vx``,
  ``omega``) and commanded (``des_vx``, ``des_omega``) speeds;
- ``Laser360Interface::Laser``: 360 beams, 1° apart, counter-clockwise from the front
  (``clockwise_angle`` False), 0.0 for beams without a return within the range;
- ``Position3DInterface::Odometry`` (frame ``odom``) and ``Position3DInterface::SimPose``
  (ground truth, frame ``map``);
- ``SwitchInterface::Bumper``: ``enabled`` while the robot presses against an obstacle,
  ``activation_count`` the number of collisions so far;
- the transform ``odom -> base_link`` (``TransformInterface::/tf/base_link``) from odometry.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fawkes.aspect import (
    BlackBoardAspect,
    BlockedTimingAspect,
    ClockAspect,
    ConfigurableAspect,
    LoggingAspect,
    TransformAspect,
    TransformAspectMode,
    WakeupHook,
)
from fawkes.core import Thread
from fawkes.plugins._demo.geometry import FloatArray, raycast, yaw_to_quaternion
from fawkes.plugins._demo.map import MapData, map_from_config
from fawkes.plugins._demo.settings import (
    BUMPER_ID,
    LASER_ID,
    MOTOR_ID,
    ODOMETRY_ID,
    SIM_POSE_ID,
    cfg_float,
    cfg_int,
    cfg_pose,
    cfg_str,
    open_writer,
)
from fawkes.plugins.sim.base import BaseParams, DiffDriveBase
from fawkes.plugins.sim.clock import SimClock

__all__ = ["SimThread"]

_MAX_DT = 1.0  # longest simulated interval integrated at once (a stalled loop loses time)
_INT32_MAX = 2**31 - 1


class SimThread(
    Thread,
    BlockedTimingAspect,
    BlackBoardAspect,
    ConfigurableAspect,
    LoggingAspect,
    ClockAspect,
    TransformAspect,
):
    """Integrates the base, handles motor messages, ray-casts the laser, publishes."""

    wakeup_hook = WakeupHook.SENSOR_ACQUIRE
    tf_mode = TransformAspectMode.ONLY_PUBLISHER
    tf_frame_id = "base_link"  # odom -> base_link, from odometry

    def __init__(self, sim_clock: SimClock | None = None) -> None:
        super().__init__("SimThread")
        self.sim_clock = sim_clock
        self.world: MapData | None = None
        self.base: DiffDriveBase | None = None
        self._warned: set[str] = set()

    # ------------------------------------------------------------------ set-up

    def init(self) -> None:
        cfg = self.config
        self.world = map_from_config(cfg)
        d = BaseParams()
        params = BaseParams(
            radius=cfg_float(cfg, "/demo/sim/robot_radius", d.radius),
            max_velocity=cfg_float(cfg, "/demo/sim/max_velocity", d.max_velocity),
            max_rotation=cfg_float(cfg, "/demo/sim/max_rotation", d.max_rotation),
            acceleration=cfg_float(cfg, "/demo/sim/acceleration", d.acceleration),
            deceleration=cfg_float(cfg, "/demo/sim/deceleration", d.deceleration),
            rot_acceleration=cfg_float(cfg, "/demo/sim/rot_acceleration", d.rot_acceleration),
            command_timeout=cfg_float(cfg, "/demo/sim/command_timeout", d.command_timeout),
        )
        for name in ("radius", "max_velocity", "max_rotation", "acceleration", "deceleration"):
            if not getattr(params, name) > 0.0:
                raise ValueError(f"/demo/sim: {name} must be > 0, got {getattr(params, name)}")
        start = cfg_pose(cfg, "/demo/sim/start_pose") or self.world.start
        self.base = DiffDriveBase(params, *start)
        self.max_range = cfg_float(cfg, "/demo/sim/laser/max_range", 8.0)
        self.laser_noise = max(0.0, cfg_float(cfg, "/demo/sim/laser/noise", 0.01))
        self.rng = np.random.default_rng(cfg_int(cfg, "/demo/sim/seed", 1))
        self.beam_angles = np.deg2rad(np.arange(360, dtype=np.float64))
        self._segments = self.world.world_segments

        self.motor = open_writer(self.blackboard, "MotorInterface", MOTOR_ID)
        self.laser = open_writer(self.blackboard, "Laser360Interface", LASER_ID)
        self.odometry = open_writer(self.blackboard, "Position3DInterface", ODOMETRY_ID)
        self.sim_pose = open_writer(self.blackboard, "Position3DInterface", SIM_POSE_ID)
        self.bumper = open_writer(self.blackboard, "SwitchInterface", BUMPER_ID)
        self.motor.motor_state = self.motor.MOTOR_ENABLED
        self.motor.drive_mode = self.motor.DRIVE_MODE_TRANS_ROT
        self.laser.frame = cfg_str(cfg, "/demo/sim/laser/frame", "laser")
        self.laser.clockwise_angle = False
        self.odometry.frame = "odom"
        self.sim_pose.frame = self.world.frame
        self._keep_time_monotonic()
        self._last = self.clock.now()
        self._publish()
        self.logger.log_info(
            self.name,
            f"world {self.world.name!r} from {self.world.source}, robot at "
            f"({start[0]:.2f}, {start[1]:.2f}, {start[2]:.2f})",
        )

    def _keep_time_monotonic(self) -> None:
        """After a reload, continue the time where the previous sim left its interfaces.

        Readers keep the interfaces (and their last timestamps) alive across an unload; a
        new clock behind them would make every reader miss updates until it catches up.
        """
        if self.sim_clock is None:
            return
        latest = max(
            iface.timestamp().in_usec()
            for iface in (self.motor, self.laser, self.odometry, self.sim_pose, self.bumper)
        )
        self.sim_clock.catch_up(latest + 1)

    # ------------------------------------------------------------------ loop

    def loop(self) -> None:
        base = self.base
        assert base is not None
        now = self.clock.now()
        dt = min(float(now - self._last), _MAX_DT)
        self._last = now
        t = now.to_float()
        if base.step(dt, self._segments, t):
            self.logger.log_warn(
                self.name,
                f"collision at ({base.x:.2f}, {base.y:.2f}): the base stopped "
                f"(collision #{base.contacts})",
            )
        self._handle_messages(t)
        self._publish()

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.logger.log_warn(self.name, text)

    def _handle_messages(self, now: float) -> None:
        base = self.base
        assert base is not None
        motor = self.motor
        while True:
            msg: Any = motor.msgq_pop()
            if msg is None:
                return
            kind = msg.type_name()
            if kind in ("TransRotMessage", "LinTransRotMessage"):
                if msg.vy != 0.0:
                    self._warn_once("vy", "differential drive: ignoring sideways speeds (vy)")
                base.command(msg.vx, msg.omega, now)
                motor.drive_mode = (
                    motor.DRIVE_MODE_TRANS_ROT
                    if kind == "TransRotMessage"
                    else motor.DRIVE_MODE_LINE_TRANS_ROT
                )
            elif kind == "TransMessage":
                if msg.vy != 0.0:
                    self._warn_once("vy", "differential drive: ignoring sideways speeds (vy)")
                base.command(msg.vx, 0.0, now)
                motor.drive_mode = motor.DRIVE_MODE_TRANS
            elif kind == "RotMessage":
                base.command(0.0, msg.omega, now)
                motor.drive_mode = motor.DRIVE_MODE_ROT
            elif kind == "DriveRPMMessage":
                p = base.params
                to_ms = 2.0 * math.pi * p.wheel_radius / 60.0
                left = msg.front_left * to_ms
                right = msg.front_right * to_ms
                base.command(0.5 * (left + right), (right - left) / p.wheel_base, now)
                motor.drive_mode = motor.DRIVE_MODE_RPM
            elif kind == "SetMotorStateMessage":
                enabled = msg.motor_state == motor.MOTOR_ENABLED
                base.set_enabled(enabled)
                motor.motor_state = motor.MOTOR_ENABLED if enabled else motor.MOTOR_DISABLED
                self.logger.log_info(self.name, f"motor {'enabled' if enabled else 'disabled'}")
            elif kind == "ResetOdometryMessage":
                base.reset_odometry()
            elif kind == "SetOdometryMessage":
                base.reset_odometry(msg.x, msg.y, msg.odometry_orientation)
            elif kind == "AcquireControlMessage":
                motor.controller = msg.controller
                motor.controller_thread_name = msg.controller_thread_name
            else:
                self._warn_once(kind, f"{kind} is not supported by the simulated base; ignored")

    # ------------------------------------------------------------------ output

    def _publish(self) -> None:
        base = self.base
        assert base is not None
        motor = self.motor
        left, right = base.wheel_rpm()
        motor.left_rpm = round(left)
        motor.right_rpm = round(right)
        motor.rear_rpm = 0
        motor.odometry_position_x = base.odo_x
        motor.odometry_position_y = base.odo_y
        motor.odometry_orientation = base.odo_theta
        motor.odometry_path_length = base.path_length
        motor.vx = base.v
        motor.vy = 0.0
        motor.omega = base.omega
        motor.des_vx = base.des_v
        motor.des_vy = 0.0
        motor.des_omega = base.des_omega
        motor.write()

        self._write_pose(self.odometry, base.odo_x, base.odo_y, base.odo_theta)
        self.tf_publisher.send(
            "odom",
            "base_link",
            (base.odo_x, base.odo_y, 0.0),
            yaw_to_quaternion(base.odo_theta),
            self.odometry.timestamp(),
        )
        self._write_pose(self.sim_pose, base.x, base.y, base.theta)

        bumper = self.bumper
        bumper.enabled = base.in_contact
        bumper.value = 1.0 if base.in_contact else 0.0
        bumper.activation_count = base.contacts
        bumper.write()

        self.laser.distances = self.scan().tolist()
        self.laser.write()

    @staticmethod
    def _write_pose(iface: Any, x: float, y: float, theta: float) -> None:
        iface.translation = (x, y, 0.0)
        iface.rotation = yaw_to_quaternion(theta)
        iface.visibility_history = min(iface.visibility_history + 1, _INT32_MAX)
        iface.write()

    def scan(self) -> FloatArray:
        """The 360 laser ranges at the current pose (0.0 where nothing is in range)."""
        base = self.base
        assert base is not None
        r = raycast(self._segments, base.x, base.y, base.theta + self.beam_angles, self.max_range)
        hit = np.isfinite(r)
        if self.laser_noise > 0.0:
            r = r + self.rng.normal(0.0, self.laser_noise, r.shape[0])
        out: FloatArray = np.where(hit, np.clip(r, 0.001, self.max_range), 0.0)
        return out
