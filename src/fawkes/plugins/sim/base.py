"""``DiffDriveBase``: a round differential-drive robot moving among wall segments.

Kinematics only (no dynamics beyond acceleration limits): the commanded forward speed and
turn rate are approached at the configured accelerations (braking may be harder), the pose is
integrated in sub-steps of at most 5 cm, and a sub-step that would take the robot's disc
further into an obstacle than it already is is refused: the robot stops there (speed 0) and
the contact is counted. Turning on the spot is always possible for a disc, and so is backing
away from a wall.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fawkes.plugins._demo.geometry import (
    FloatArray,
    normalize_angle,
    points_segments_distance,
    segments_near,
)

__all__ = ["BaseParams", "DiffDriveBase"]

_MAX_SUBSTEP = 0.05  # metres per integration sub-step


@dataclass(frozen=True, slots=True)
class BaseParams:
    """Physical limits of the simulated base.

    Attributes:
        radius: Radius of the robot's disc in metres.
        max_velocity: Largest forward/backward speed in m/s.
        max_rotation: Largest turn rate in rad/s.
        acceleration: Forward acceleration limit in m/s².
        deceleration: Braking limit in m/s² (when the speed magnitude goes down).
        rot_acceleration: Turn rate acceleration limit in rad/s².
        command_timeout: Seconds of simulated time after the last motion command after
            which the base stops by itself (a watchdog; 0 disables it).
        wheel_base: Distance between the wheels in metres (for the reported RPMs).
        wheel_radius: Wheel radius in metres (for the reported RPMs).
    """

    radius: float = 0.22
    max_velocity: float = 1.0
    max_rotation: float = 2.5
    acceleration: float = 1.0
    deceleration: float = 2.5
    rot_acceleration: float = 4.0
    command_timeout: float = 1.0
    wheel_base: float = 0.36
    wheel_radius: float = 0.05


def _ramp(current: float, target: float, up: float, down: float, dt: float) -> float:
    """Move ``current`` toward ``target`` by at most the allowed change in ``dt``."""
    slowing = target * current < 0.0 or abs(target) < abs(current)
    limit = (down if slowing else up) * dt
    delta = target - current
    if delta > limit:
        return current + limit
    if delta < -limit:
        return current - limit
    return target


class DiffDriveBase:
    """State of the simulated base: true pose, speeds, commands, odometry and contacts.

    Args:
        params: The physical limits.
        x: Start X in the world.
        y: Start Y in the world.
        theta: Start heading in the world.
    """

    def __init__(self, params: BaseParams, x: float, y: float, theta: float) -> None:
        self.params = params
        self.x = x
        self.y = y
        self.theta = normalize_angle(theta)
        self.v = 0.0
        self.omega = 0.0
        self.des_v = 0.0
        self.des_omega = 0.0
        self.enabled = True
        self.last_command = -math.inf
        # odometry: the true motion accumulated in the odometry frame
        self.odo_x = 0.0
        self.odo_y = 0.0
        self.odo_theta = 0.0
        self.path_length = 0.0
        self.in_contact = False
        self.contacts = 0

    # ------------------------------------------------------------------ commands

    def command(self, v: float, omega: float, now: float) -> None:
        """Set the desired forward speed and turn rate (clipped to the limits)."""
        if not (math.isfinite(v) and math.isfinite(omega)):
            v = omega = 0.0
        p = self.params
        if not self.enabled:
            v = omega = 0.0
        self.des_v = max(-p.max_velocity, min(p.max_velocity, v))
        self.des_omega = max(-p.max_rotation, min(p.max_rotation, omega))
        self.last_command = now

    def set_enabled(self, enabled: bool) -> None:
        """Switch the drive on or off (off: the base brakes and ignores commands)."""
        self.enabled = enabled
        if not enabled:
            self.des_v = self.des_omega = 0.0

    def reset_odometry(self, x: float = 0.0, y: float = 0.0, theta: float = 0.0) -> None:
        """Set the odometry pose (and the path length to zero)."""
        self.odo_x, self.odo_y, self.odo_theta = x, y, normalize_angle(theta)
        self.path_length = 0.0

    # ------------------------------------------------------------------ physics

    def clearance(self, segments: FloatArray, x: float, y: float) -> float:
        """Distance from the disc's edge at ``(x, y)`` to the nearest segment."""
        r = self.params.radius
        near = segments_near(segments, x, y, r + 1.0)
        if near.shape[0] == 0:
            return math.inf
        d = points_segments_distance(np.array([[x, y]]), near)
        return float(d[0]) - r

    def step(self, dt: float, segments: FloatArray, now: float) -> bool:
        """Advance the simulation by ``dt`` seconds.

        Args:
            dt: Simulated seconds to integrate.
            segments: The world's obstacle segments.
            now: The simulated time at the end of the step (for the command watchdog).

        Returns:
            True if the robot ran into an obstacle during this step (a new contact).
        """
        if dt <= 0.0:
            return False
        p = self.params
        if p.command_timeout > 0.0 and now - self.last_command > p.command_timeout:
            self.des_v = self.des_omega = 0.0
        new_contact = False
        travel = max(abs(self.v), abs(self.des_v)) * dt
        n = max(1, math.ceil(travel / _MAX_SUBSTEP))
        h = dt / n
        touching = False
        for _ in range(n):
            self.v = _ramp(self.v, self.des_v, p.acceleration, p.deceleration, h)
            self.omega = _ramp(
                self.omega, self.des_omega, p.rot_acceleration, p.rot_acceleration, h
            )
            mid = self.theta + 0.5 * self.omega * h
            dx = self.v * h * math.cos(mid)
            dy = self.v * h * math.sin(mid)
            dtheta = self.omega * h
            if dx != 0.0 or dy != 0.0:
                before = self.clearance(segments, self.x, self.y)
                after = self.clearance(segments, self.x + dx, self.y + dy)
                if after < 0.0 and after < before:
                    touching = True
                    f = self._allowed_fraction(segments, dx, dy, min(before, 0.0))
                    dx *= f
                    dy *= f
                    self.v = 0.0
                    self.des_v = 0.0
            self._move(dx, dy, dtheta)
        if touching and not self.in_contact:
            self.contacts += 1
            new_contact = True
        self.in_contact = touching
        return new_contact

    def _allowed_fraction(self, segments: FloatArray, dx: float, dy: float, floor: float) -> float:
        """The largest fraction (found by bisection) of a move that keeps clearance >= floor."""
        lo, hi = 0.0, 1.0
        for _ in range(6):
            mid = 0.5 * (lo + hi)
            if self.clearance(segments, self.x + mid * dx, self.y + mid * dy) >= floor:
                lo = mid
            else:
                hi = mid
        return lo

    def _move(self, dx: float, dy: float, dtheta: float) -> None:
        # world pose
        self.x += dx
        self.y += dy
        old_theta = self.theta
        self.theta = normalize_angle(self.theta + dtheta)
        # the same motion, seen in the odometry frame
        c = math.cos(old_theta)
        s = math.sin(old_theta)
        fwd = c * dx + s * dy
        side = -s * dx + c * dy
        oc = math.cos(self.odo_theta)
        os_ = math.sin(self.odo_theta)
        self.odo_x += oc * fwd - os_ * side
        self.odo_y += os_ * fwd + oc * side
        self.odo_theta = normalize_angle(self.odo_theta + dtheta)
        self.path_length += math.hypot(dx, dy)

    def wheel_rpm(self) -> tuple[float, float]:
        """Left and right wheel speeds in RPM for the current motion."""
        p = self.params
        half = 0.5 * p.wheel_base * self.omega
        to_rpm = 60.0 / (2.0 * math.pi * p.wheel_radius)
        return (self.v - half) * to_rpm, (self.v + half) * to_rpm
