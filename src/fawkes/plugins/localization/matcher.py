"""``ScanMatcher``: aligns a laser scan with the map's distance field (Gauss-Newton).

The map is turned once into a grid of the signed distance to the nearest wall. A scan's end
points, placed at a pose guess, should lie on walls (distance 0); the matcher moves the pose
(x, y, heading) to minimise the squared distances of the end points, with Huber weights
against outliers (people, furniture not on the map) and a prior that keeps the pose near the
guess in directions the scan cannot tell (a long corridor). This is local tracking: it
corrects small drift, it cannot find a robot that is lost by more than about half a metre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fawkes.plugins._demo.geometry import FloatArray, normalize_angle
from fawkes.plugins._demo.grid import Grid

__all__ = ["MatchResult", "ScanMatcher"]


@dataclass(frozen=True, slots=True)
class MatchResult:
    """The outcome of one scan match.

    Attributes:
        x: Matched X.
        y: Matched Y.
        theta: Matched heading.
        ok: True if enough end points fit the map well and the correction is plausible.
        inliers: Number of end points that fit the map (within the outlier distance).
        rms: Root mean square distance of the inliers to the map in metres.
        covariance: 3x3 covariance of (x, y, theta) from the information matrix.
    """

    x: float
    y: float
    theta: float
    ok: bool
    inliers: int
    rms: float
    covariance: FloatArray


class ScanMatcher:
    """Matches 360° scans against a signed-distance grid of the map.

    Args:
        grid: Signed distance to the nearest obstacle per cell.
        beams: Number of beams used (evenly spread over the scan).
        max_range: Ranges at or above this (and 0.0) are no returns.
        sigma: Expected end point noise in metres.
        outlier: End points further than this from any wall are ignored.
        prior_xy: Standard deviation of the guess in X and Y (metres).
        prior_theta: Standard deviation of the guess's heading (radians).
        iterations: Gauss-Newton iterations at most.
        max_correction: Corrections larger than this (metres) count as failed matches.
    """

    def __init__(
        self,
        grid: Grid,
        beams: int = 90,
        max_range: float = 8.0,
        sigma: float = 0.05,
        outlier: float = 0.4,
        prior_xy: float = 0.15,
        prior_theta: float = 0.1,
        iterations: int = 6,
        max_correction: float = 0.5,
    ) -> None:
        self.grid = grid
        self.step = max(1, 360 // max(1, beams))
        self.max_range = max_range
        self.sigma = sigma
        self.outlier = outlier
        self.prior = np.diag([1.0 / prior_xy**2, 1.0 / prior_xy**2, 1.0 / prior_theta**2])
        self.iterations = iterations
        self.max_correction = max_correction
        idx = np.arange(0, 360, self.step)
        self._idx = idx
        angles = np.deg2rad(idx.astype(np.float64))
        self._cos = np.cos(angles)
        self._sin = np.sin(angles)

    def match(
        self, x: float, y: float, theta: float, ranges: FloatArray, clockwise: bool = False
    ) -> MatchResult:
        """Align ``ranges`` (360 beams from the front) starting at the guess ``(x, y, theta)``."""
        r = ranges[self._idx]
        valid = (r > 0.02) & (r < self.max_range * 0.999)
        sin = -self._sin if clockwise else self._sin
        lx = (r * self._cos)[valid]
        ly = (r * sin)[valid]
        guess = np.array([x, y, theta])
        p = guess.copy()
        info = self.prior.copy()
        inliers = 0
        rms = math.inf
        w_laser = 1.0 / self.sigma**2
        for _ in range(self.iterations):
            c, s = math.cos(p[2]), math.sin(p[2])
            qx = c * lx - s * ly + p[0]
            qy = s * lx + c * ly + p[1]
            d, gx, gy = self.grid.sample_with_gradient(qx, qy)
            ad = np.abs(d)
            keep = ad < self.outlier
            inliers = int(keep.sum())
            if inliers < 3:
                break
            dk, gxk, gyk = d[keep], gx[keep], gy[keep]
            # Huber weights (quadratic within 2 sigma)
            delta = 2.0 * self.sigma
            w = np.where(ad[keep] <= delta, 1.0, delta / np.maximum(ad[keep], 1e-9)) * w_laser
            jt = gxk * (-s * lx[keep] - c * ly[keep]) + gyk * (c * lx[keep] - s * ly[keep])
            jac = np.column_stack([gxk, gyk, jt])
            h = (jac * w[:, None]).T @ jac + self.prior
            diff = p - guess
            diff[2] = normalize_angle(float(diff[2]))
            g = (jac * w[:, None]).T @ dk + self.prior @ diff
            try:
                delta_p = -np.linalg.solve(h, g)
            except np.linalg.LinAlgError:
                break
            p = p + delta_p
            info = h
            rms = float(np.sqrt(np.mean(dk * dk)))
            if abs(delta_p[0]) + abs(delta_p[1]) < 1e-4 and abs(delta_p[2]) < 1e-4:
                break
        correction = math.hypot(p[0] - x, p[1] - y)
        ok = (
            inliers >= max(10, lx.shape[0] // 3)
            and rms < 3.0 * self.sigma
            and correction < self.max_correction
            and abs(normalize_angle(float(p[2]) - theta)) < 0.35
        )
        try:
            cov = np.linalg.inv(info)
        except np.linalg.LinAlgError:
            cov = np.linalg.inv(self.prior)
        return MatchResult(
            float(p[0]), float(p[1]), normalize_angle(float(p[2])), ok, inliers, rms, cov
        )
