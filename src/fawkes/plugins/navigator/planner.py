"""``GlobalPlanner``: A* on an inflated grid of the map, with a smoothed result.

The map becomes a grid (``/demo/navigator/resolution``, 0.1 m by default) of the signed
distance to the nearest obstacle. Cells closer than the robot radius are *lethal* (the disc
would touch a wall); cells within ``inflation`` of an obstacle cost extra, growing towards the
wall, so paths keep to the middle of corridors and doors where there is room. Obstacles seen
by the laser but not on the map can be added as a temporary overlay (lethal discs).

Planning snaps a goal that lies just too close to a wall to the nearest free cell (within
``snap_radius``), refuses goals outside the map bounds or inside obstacles, checks that goal
and start lie in the same free component (precomputed, so unreachable goals fail at once),
runs A*, and straightens the cell path by line-of-sight shortcuts that keep at least the
clearance of the cells they replace (up to the inflation distance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from fawkes.plugins._demo.astar import astar, label_components
from fawkes.plugins._demo.geometry import FloatArray
from fawkes.plugins._demo.map import MapData

__all__ = ["GlobalPlanner", "PlanResult"]

Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class PlanResult:
    """The outcome of planning.

    Attributes:
        ok: True if a path was found.
        waypoints: The smoothed path from the start to the goal (world coordinates).
        goal: The goal actually planned to (after snapping).
        reason: Why planning failed (empty on success).
        outside: True if the goal lies outside the map or inside an obstacle.
    """

    ok: bool
    waypoints: list[Point] = field(default_factory=list)
    goal: Point = (0.0, 0.0)
    reason: str = ""
    outside: bool = False


class GlobalPlanner:
    """Plans collision-free paths on a map.

    Args:
        world: The map.
        robot_radius: Radius of the robot's disc in metres.
        resolution: Grid cell size in metres.
        inflation: Distance from obstacles within which cells cost extra.
        cost_weight: Extra cost factor right at the lethal border.
        snap_radius: How far a goal may be moved to reach a free cell.
    """

    def __init__(
        self,
        world: MapData,
        robot_radius: float = 0.25,
        resolution: float = 0.1,
        inflation: float = 0.7,
        cost_weight: float = 6.0,
        snap_radius: float = 0.5,
    ) -> None:
        self.world = world
        self.robot_radius = robot_radius
        self.grid = world.distance_grid(resolution)
        self.resolution = resolution
        self.snap_radius = snap_radius
        dist = self.grid.data
        self._static_lethal: NDArray[np.bool_] = dist < robot_radius
        self.labels = label_components(~self._static_lethal)
        span = max(inflation - robot_radius, 1e-6)
        self.inflation = max(inflation, robot_radius)
        closeness = np.clip((self.inflation - dist) / span, 0.0, 1.0)
        self.cost: FloatArray = cost_weight * closeness * closeness
        self.overlay: NDArray[np.bool_] = np.zeros(dist.shape, dtype=bool)
        self._refresh()

    # ------------------------------------------------------------------ overlay

    def _refresh(self) -> None:
        self.lethal = self._static_lethal | self.overlay
        eff = self.grid.data.copy()
        eff[self.overlay] = -1.0
        self.clearance: FloatArray = eff

    def clear_overlay(self) -> None:
        """Forget the obstacles added with :meth:`add_obstacles`."""
        if self.overlay.any():
            self.overlay[:] = False
            self._refresh()

    def add_obstacles(self, points: FloatArray, radius: float | None = None) -> int:
        """Mark discs around ``(P, 2)`` world points as lethal; returns the points used.

        Args:
            points: Obstacle points in the world frame.
            radius: Disc radius; default the robot radius plus 0.1 m.

        Points that lie on the map's own obstacles (within 1.5 cells) are skipped.
        """
        g = self.grid
        r = self.robot_radius + 0.1 if radius is None else radius
        used = 0
        k = math.ceil(r / self.resolution)
        offs = np.arange(-k, k + 1)
        orow, ocol = np.meshgrid(offs, offs, indexing="ij")
        disc = (orow * orow + ocol * ocol) * self.resolution**2 <= r * r
        orow, ocol = orow[disc], ocol[disc]
        for x, y in points.tolist():
            if g.value_at(x, y) < 1.5 * self.resolution:
                continue
            row, col = g.cell_of(x, y)
            rr = row + orow
            cc = col + ocol
            ok = (rr >= 0) & (rr < g.height) & (cc >= 0) & (cc < g.width)
            self.overlay[rr[ok], cc[ok]] = True
            used += 1
        if used:
            self._refresh()
        return used

    # ------------------------------------------------------------------ queries

    def is_free(self, x: float, y: float) -> bool:
        """True if the robot's disc fits at ``(x, y)`` (map and overlay)."""
        row, col = self.grid.cell_of(x, y)
        return self.grid.contains_cell(row, col) and not bool(self.lethal[row, col])

    def _nearest_free(self, row: int, col: int, radius: float) -> tuple[int, int] | None:
        g = self.grid
        if g.contains_cell(row, col) and not self.lethal[row, col]:
            return row, col
        k = max(1, math.ceil(radius / self.resolution))
        r0, r1 = max(0, row - k), min(g.height, row + k + 1)
        c0, c1 = max(0, col - k), min(g.width, col + k + 1)
        if r0 >= r1 or c0 >= c1:
            return None
        window = ~self.lethal[r0:r1, c0:c1]
        rows, cols = np.nonzero(window)
        if rows.size == 0:
            return None
        d2 = (rows + r0 - row) ** 2 + (cols + c0 - col) ** 2
        d2 = d2.astype(np.float64)
        d2[d2 > k * k] = np.inf
        best = int(np.argmin(d2 - 1e-3 * self.clearance[rows + r0, cols + c0]))
        if not np.isfinite(d2[best]):
            return None
        return int(rows[best] + r0), int(cols[best] + c0)

    def check_goal(self, start: Point, goal: Point) -> PlanResult | None:
        """The refusal of a goal that needs no search (outside the map, inside an obstacle,
        unreachable from ``start`` on the static map), or None. Cheap: for the caller's
        thread before it hands the search to another one."""
        gx, gy = goal
        g = self.grid
        if not self.world.in_bounds(gx, gy):
            return PlanResult(
                False, reason=f"goal ({gx:.2f}, {gy:.2f}) is outside the map", outside=True
            )
        if g.value_at(gx, gy) < 0.0:
            return PlanResult(
                False, reason=f"goal ({gx:.2f}, {gy:.2f}) is inside an obstacle", outside=True
            )
        goal_cell = self._nearest_free_static(*g.cell_of(gx, gy), self.snap_radius)
        start_cell = self._nearest_free_static(*g.cell_of(*start), 2.0 * self.snap_radius)
        if goal_cell is None or start_cell is None:
            return None  # plan() says why
        if self.labels[start_cell] != self.labels[goal_cell]:
            return PlanResult(False, reason=f"goal ({gx:.2f}, {gy:.2f}) cannot be reached")
        return None

    def _nearest_free_static(self, row: int, col: int, radius: float) -> tuple[int, int] | None:
        g = self.grid
        if g.contains_cell(row, col) and not self._static_lethal[row, col]:
            return row, col
        k = max(1, math.ceil(radius / self.resolution))
        r0, r1 = max(0, row - k), min(g.height, row + k + 1)
        c0, c1 = max(0, col - k), min(g.width, col + k + 1)
        if r0 >= r1 or c0 >= c1:
            return None
        rows, cols = np.nonzero(~self._static_lethal[r0:r1, c0:c1])
        if rows.size == 0:
            return None
        d2 = (rows + r0 - row) ** 2 + (cols + c0 - col) ** 2
        best = int(np.argmin(d2))
        if d2[best] > k * k:
            return None
        return int(rows[best] + r0), int(cols[best] + c0)

    def plan(self, start: Point, goal: Point) -> PlanResult:
        """A path from ``start`` to ``goal`` (see the module docstring)."""
        gx, gy = goal
        g = self.grid
        refused = self.check_goal(start, goal)
        if refused is not None and refused.outside:
            return refused
        goal_cell = self._nearest_free(*g.cell_of(gx, gy), self.snap_radius)
        if goal_cell is None:
            return PlanResult(False, reason=f"goal ({gx:.2f}, {gy:.2f}) is too close to obstacles")
        start_cell = self._nearest_free(*g.cell_of(*start), 2.0 * self.snap_radius)
        if start_cell is None:
            return PlanResult(False, reason="the robot is stuck: no free cell near its position")
        if self.labels[start_cell] != self.labels[goal_cell]:
            return PlanResult(False, reason=f"goal ({gx:.2f}, {gy:.2f}) cannot be reached")
        cells = astar(~self.lethal, self.cost, start_cell, goal_cell)
        if cells is None:
            return PlanResult(False, reason=f"no path to ({gx:.2f}, {gy:.2f})")
        snapped = goal_cell != g.cell_of(gx, gy) and not self.is_free(gx, gy)
        end = g.center_of(*goal_cell) if snapped else (gx, gy)
        points = [g.center_of(r, c) for r, c in cells]
        points[0] = start
        points[-1] = end
        return PlanResult(True, self.simplify(points, cells), end)

    # ------------------------------------------------------------------ smoothing

    def _line_clearance(self, a: Point, b: Point) -> float:
        g = self.grid
        n = max(2, math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / (0.5 * self.resolution)))
        t = np.linspace(0.0, 1.0, n)
        xs = a[0] + (b[0] - a[0]) * t
        ys = a[1] + (b[1] - a[1]) * t
        cols = np.floor((xs - g.origin_x) / self.resolution).astype(np.intp)
        rows = np.floor((ys - g.origin_y) / self.resolution).astype(np.intp)
        if (
            (cols < 0).any()
            or (rows < 0).any()
            or (cols >= g.width).any()
            or (rows >= g.height).any()
        ):
            return -math.inf
        return float(self.clearance[rows, cols].min())

    def simplify(self, points: list[Point], cells: list[tuple[int, int]]) -> list[Point]:
        """Shortcut the path where a straight line keeps the clearance of the cells it skips."""
        if len(points) <= 2:
            return list(points)
        cell_clear = [float(self.clearance[r, c]) for r, c in cells]
        out = [points[0]]
        i = 0
        n = len(points)
        while i < n - 1:
            best = i + 1
            need = math.inf
            for j in range(i + 1, n):
                need = min(need, cell_clear[j])
                threshold = min(self.inflation, need, cell_clear[i]) - 1e-6
                threshold = max(threshold, self.robot_radius)
                if self._line_clearance(points[i], points[j]) >= threshold:
                    best = j
                elif j - best > 15:
                    break
            out.append(points[best])
            i = best
        return out
