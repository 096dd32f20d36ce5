"""Planar geometry for the demo robot: angles, quaternions, ray casting and distances.

Everything that touches many rays, points or segments is vectorised with numpy. Segments are
arrays of shape ``(N, 4)`` holding ``x1, y1, x2, y2`` per row; points are ``(P, 2)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "FloatArray",
    "normalize_angle",
    "points_in_polygons",
    "points_segments_distance",
    "quaternion_to_yaw",
    "raycast",
    "segments_near",
    "yaw_to_quaternion",
]

FloatArray = NDArray[np.float64]
"""A float64 numpy array."""

_TWO_PI = 2.0 * math.pi


def normalize_angle(angle: float) -> float:
    """The angle mapped into ``(-pi, pi]``."""
    a = math.fmod(angle + math.pi, _TWO_PI)
    if a <= 0.0:
        a += _TWO_PI
    return a - math.pi


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """The unit quaternion ``(x, y, z, w)`` of a rotation by ``yaw`` about Z."""
    half = 0.5 * yaw
    return (0.0, 0.0, math.sin(half), math.cos(half))


def quaternion_to_yaw(q: Sequence[float]) -> float:
    """The rotation about Z of a quaternion ``(x, y, z, w)`` (0 for the zero quaternion)."""
    x, y, z, w = q[0], q[1], q[2], q[3]
    if x == 0.0 and y == 0.0 and z == 0.0 and w == 0.0:
        return 0.0
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def raycast(
    segments: FloatArray,
    x: float,
    y: float,
    angles: FloatArray,
    max_range: float,
) -> FloatArray:
    """Distances from ``(x, y)`` along each world angle to the first segment hit.

    Args:
        segments: ``(N, 4)`` wall segments.
        x: Ray origin X.
        y: Ray origin Y.
        angles: World angles of the rays in radians, shape ``(M,)``.
        max_range: Rays that hit nothing closer give ``inf``.

    Returns:
        ``(M,)`` distances; ``inf`` where nothing is hit within ``max_range``.
    """
    segs = segments_near(segments, x, y, max_range)
    m = angles.shape[0]
    if segs.shape[0] == 0:
        return np.full(m, np.inf)
    dx = np.cos(angles)[:, None]
    dy = np.sin(angles)[:, None]
    ax = segs[:, 0] - x
    ay = segs[:, 1] - y
    ex = segs[:, 2] - segs[:, 0]
    ey = segs[:, 3] - segs[:, 1]
    denom = dx * ey - dy * ex  # (M, N)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / denom
        t = (ax * ey - ay * ex) * inv
        s = (ax * dy - ay * dx) * inv
    ok = (np.abs(denom) > 1e-12) & (t > 0.0) & (s >= 0.0) & (s <= 1.0) & (t <= max_range)
    t = np.where(ok, t, np.inf)
    result: FloatArray = t.min(axis=1)
    return result


def segments_near(segments: FloatArray, x: float, y: float, radius: float) -> FloatArray:
    """The segments whose bounding box comes within ``radius`` of ``(x, y)``."""
    if segments.shape[0] == 0:
        return segments
    lo_x = np.minimum(segments[:, 0], segments[:, 2])
    hi_x = np.maximum(segments[:, 0], segments[:, 2])
    lo_y = np.minimum(segments[:, 1], segments[:, 3])
    hi_y = np.maximum(segments[:, 1], segments[:, 3])
    keep = (lo_x <= x + radius) & (hi_x >= x - radius) & (lo_y <= y + radius) & (hi_y >= y - radius)
    near: FloatArray = segments[keep]
    return near


def points_segments_distance(
    points: FloatArray, segments: FloatArray, chunk: int = 4096
) -> FloatArray:
    """For each point, the distance to the nearest segment (``inf`` without segments).

    Args:
        points: ``(P, 2)`` points.
        segments: ``(N, 4)`` segments.
        chunk: Points processed at once (bounds the temporary memory to chunk x N).
    """
    n_points = points.shape[0]
    out = np.full(n_points, np.inf)
    if segments.shape[0] == 0 or n_points == 0:
        return out
    ax = segments[:, 0]
    ay = segments[:, 1]
    ex = segments[:, 2] - ax
    ey = segments[:, 3] - ay
    len2 = ex * ex + ey * ey
    safe = np.where(len2 > 0.0, len2, 1.0)
    for lo in range(0, n_points, chunk):
        px = points[lo : lo + chunk, 0:1]
        py = points[lo : lo + chunk, 1:2]
        wx = px - ax
        wy = py - ay
        u = np.clip((wx * ex + wy * ey) / safe, 0.0, 1.0)
        u = np.where(len2 > 0.0, u, 0.0)
        qx = wx - u * ex
        qy = wy - u * ey
        out[lo : lo + chunk] = np.sqrt((qx * qx + qy * qy).min(axis=1))
    return out


def points_in_polygons(points: FloatArray, polygons: Sequence[FloatArray]) -> NDArray[np.bool_]:
    """For each point, whether it lies inside any of the polygons (even-odd rule per polygon).

    Args:
        points: ``(P, 2)`` points.
        polygons: Polygons as ``(K, 2)`` vertex arrays (implicitly closed).
    """
    px = points[:, 0]
    py = points[:, 1]
    inside_any = np.zeros(points.shape[0], dtype=bool)
    for poly in polygons:
        lo = poly.min(axis=0)
        hi = poly.max(axis=0)
        cand = (px >= lo[0]) & (px <= hi[0]) & (py >= lo[1]) & (py <= hi[1])
        if not cand.any():
            continue
        cx = px[cand]
        cy = py[cand]
        inside = np.zeros(cx.shape[0], dtype=bool)
        xs = poly[:, 0]
        ys = poly[:, 1]
        xs2 = np.roll(xs, -1)
        ys2 = np.roll(ys, -1)
        for x1, y1, x2, y2 in zip(
            xs.tolist(), ys.tolist(), xs2.tolist(), ys2.tolist(), strict=True
        ):
            if y1 == y2:
                continue
            crosses = (y1 > cy) != (y2 > cy)
            x_at = x1 + (cy - y1) * (x2 - x1) / (y2 - y1)
            inside ^= crosses & (cx < x_at)
        inside_any[np.flatnonzero(cand)[inside]] = True
    return inside_any
