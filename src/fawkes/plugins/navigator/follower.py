"""Following a planned path with local obstacle avoidance from the laser.

:class:`PathFollower` tracks progress along the waypoint polyline and yields a look-ahead
point. :func:`drive_command` turns the heading error towards that point into a forward speed
and turn rate (turn on the spot first when the error is large, slow down towards the goal),
and :func:`safe_command` checks that command against the laser: the next half metre of the
arc it drives (more when fast) must keep ``margin`` from every laser end point. If it does not,
the admissible command closest to the wanted one is taken from a fan of slower and more
strongly turning arcs; if none moves the robot forward, it only turns (a disc can always turn
on the spot) and reports itself blocked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fawkes.plugins._demo.geometry import FloatArray, normalize_angle

__all__ = ["DriveLimits", "PathFollower", "drive_command", "laser_points", "safe_command"]

Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class DriveLimits:
    """Speed limits and safety parameters for one control cycle.

    Attributes:
        max_velocity: Forward speed limit in m/s.
        max_rotation: Turn rate limit in rad/s.
        deceleration: Braking the controller plans with, in m/s².
        robot_radius: Radius of the robot's disc in metres.
        margin: Clearance to keep from laser end points in metres.
    """

    max_velocity: float = 0.8
    max_rotation: float = 1.5
    deceleration: float = 1.5
    robot_radius: float = 0.25
    margin: float = 0.05


class PathFollower:
    """Progress along a polyline of waypoints.

    Args:
        waypoints: The path, at least one point (the goal).
    """

    def __init__(self, waypoints: list[Point]) -> None:
        if not waypoints:
            raise ValueError("a path needs at least one waypoint")
        self.points = np.asarray(waypoints, dtype=np.float64)
        self.segment = 0  # index of the segment (points[i] -> points[i+1]) being followed

    @property
    def goal(self) -> Point:
        """The last waypoint."""
        return float(self.points[-1, 0]), float(self.points[-1, 1])

    def remaining_waypoints(self) -> list[Point]:
        """The waypoints still ahead (the end of the current segment onwards)."""
        return [(float(x), float(y)) for x, y in self.points[self.segment + 1 :].tolist()] or [
            self.goal
        ]

    def _project(self, i: int, x: float, y: float) -> tuple[float, float, float]:
        """Projection of ``(x, y)`` on segment ``i``: (t in [0, 1], distance, segment length)."""
        ax, ay = self.points[i]
        bx, by = self.points[i + 1]
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, ((x - ax) * ex + (y - ay) * ey) / length2))
        px, py = ax + t * ex, ay + t * ey
        return t, math.hypot(x - px, y - py), math.sqrt(length2)

    def update(self, x: float, y: float) -> None:
        """Advance the current segment to the nearest of the next few ahead."""
        n_seg = len(self.points) - 1
        if n_seg <= 0:
            return
        best = self.segment
        best_d = math.inf
        for i in range(self.segment, min(n_seg, self.segment + 4)):
            t, d, _ = self._project(i, x, y)
            if d < best_d - 1e-9 or (i > best and d <= best_d + 0.05 and t > 0.0):
                best, best_d = i, d
        self.segment = best
        # a segment whose end we are close to is done
        while self.segment < n_seg - 1:
            t, _, _ = self._project(self.segment, x, y)
            bx, by = self.points[self.segment + 1]
            if t >= 1.0 or math.hypot(bx - x, by - y) < 0.2:
                self.segment += 1
            else:
                break

    def deviation(self, x: float, y: float) -> float:
        """Distance from ``(x, y)`` to the current segment."""
        if len(self.points) < 2:
            return math.hypot(x - self.points[0, 0], y - self.points[0, 1])
        return self._project(self.segment, x, y)[1]

    def remaining_distance(self, x: float, y: float) -> float:
        """Distance along the path from ``(x, y)`` to the goal."""
        rest = self.points[self.segment + 1 :]
        if rest.shape[0] == 0:
            return math.hypot(x - self.points[-1, 0], y - self.points[-1, 1])
        d = math.hypot(rest[0, 0] - x, rest[0, 1] - y)
        if rest.shape[0] > 1:
            d += float(np.hypot(*np.diff(rest, axis=0).T).sum())
        return d

    def lookahead(self, x: float, y: float, distance: float) -> Point:
        """The point ``distance`` ahead along the path from the projection of ``(x, y)``."""
        n_seg = len(self.points) - 1
        if n_seg <= 0:
            return self.goal
        i = self.segment
        t, _, length = self._project(i, x, y)
        left = distance + t * length
        while i < n_seg:
            ax, ay = self.points[i]
            bx, by = self.points[i + 1]
            seg = math.hypot(bx - ax, by - ay)
            if left <= seg and seg > 0.0:
                f = left / seg
                return float(ax + f * (bx - ax)), float(ay + f * (by - ay))
            left -= seg
            i += 1
        return self.goal


def drive_command(
    x: float,
    y: float,
    theta: float,
    target: Point,
    goal_distance: float,
    limits: DriveLimits,
) -> tuple[float, float]:
    """Forward speed and turn rate that steer ``(x, y, theta)`` towards ``target``."""
    alpha = normalize_angle(math.atan2(target[1] - y, target[0] - x) - theta)
    omega = max(-limits.max_rotation, min(limits.max_rotation, 2.0 * alpha))
    if abs(alpha) > 0.9:
        return 0.0, omega
    v = limits.max_velocity * (1.0 - abs(alpha) / 0.9)
    v = min(v, 0.9 * goal_distance + 0.05)
    return max(0.0, v), omega


def laser_points(ranges: FloatArray, clockwise: bool, max_distance: float) -> FloatArray:
    """End points ``(P, 2)`` in the robot frame of the beams with a return within reach."""
    angles = np.deg2rad(np.arange(ranges.shape[0], dtype=np.float64))
    if clockwise:
        angles = -angles
    ok = (ranges > 0.0) & (ranges < max_distance)
    r = ranges[ok]
    a = angles[ok]
    return np.column_stack([r * np.cos(a), r * np.sin(a)])


def _arc_clearance(
    v: FloatArray, omega: FloatArray, length: float, points: FloatArray, radius: float
) -> FloatArray:
    """Smallest clearance of the disc along each arc ``(v[k], omega[k])`` up to ``length``."""
    steps = 8
    s = np.linspace(length / steps, length, steps)  # arc length of the samples
    kappa = omega / np.maximum(v, 1e-6)
    straight = np.abs(kappa) < 1e-6
    safe_k = np.where(straight, 1.0, kappa)[:, None]
    th = kappa[:, None] * s[None, :]
    px = np.where(straight[:, None], s[None, :], np.sin(th) / safe_k)
    py = np.where(straight[:, None], 0.0, (1.0 - np.cos(th)) / safe_k)
    dx = px[:, :, None] - points[None, None, :, 0]
    dy = py[:, :, None] - points[None, None, :, 1]
    d = np.sqrt(dx * dx + dy * dy).min(axis=(1, 2))
    result: FloatArray = d - radius
    return result


def safe_command(
    v: float,
    omega: float,
    points: FloatArray,
    limits: DriveLimits,
    max_length: float = math.inf,
) -> tuple[float, float, bool]:
    """The admissible command closest to ``(v, omega)`` given laser end points.

    A command is admissible if the disc keeps ``margin`` from every point along its arc for
    at least 0.5 m, or the braking distance plus 0.3 s of travel if that is longer (but not
    beyond ``max_length``, the distance to the goal). Slowing down alone does not make a
    blocked arc admissible, so the fallback steers around a small obstacle.

    Returns:
        ``(v, omega, blocked)``; blocked means no forward motion is admissible.
    """
    if v <= 0.0 or points.shape[0] == 0:
        return v, omega, False
    reach = limits.robot_radius + 1.5
    near = points[(np.abs(points[:, 0]) < reach) & (np.abs(points[:, 1]) < reach)]
    if near.shape[0] == 0:
        return v, omega, False

    def length(speed: float) -> float:
        need = max(0.5, speed * speed / (2.0 * limits.deceleration) + 0.3 * speed + 0.1)
        return max(0.05, min(need, max_length))

    r = limits.robot_radius
    if _arc_clearance(np.array([v]), np.array([omega]), length(v), near, r)[0] >= limits.margin:
        return v, omega, False
    wmax = limits.max_rotation
    vs = np.array([v, 0.75 * v, 0.5 * v, 0.3 * v, min(v, 0.1)])
    ws = np.append(np.linspace(-wmax, wmax, 13), omega)
    cv, cw = np.meshgrid(vs, ws, indexing="ij")
    cv = cv.ravel()
    cw = cw.ravel()
    ok = np.zeros(cv.shape[0], dtype=bool)
    for speed in np.unique(cv):
        sel = cv == speed
        clear = _arc_clearance(cv[sel], cw[sel], length(float(speed)), near, r)
        ok[np.flatnonzero(sel)] = clear >= limits.margin
    if not ok.any():
        return 0.0, omega, True
    cost = np.abs(cw - omega) + 2.0 * np.abs(cv - v) / max(limits.max_velocity, 1e-6)
    cost[~ok] = np.inf
    k = int(np.argmin(cost))
    return float(cv[k]), float(cw[k]), False
