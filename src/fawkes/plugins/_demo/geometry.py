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
    "grid_in_polygons",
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


def _pairs_min_distance(
    points: FloatArray, segments: FloatArray, chunk: int, out: FloatArray
) -> None:
    """``out[i]`` = distance of ``points[i]`` to its nearest segment, testing every pair.

    The pair arrays are laid out segments x points, so the minimum runs across rows (one
    vectorised pass) instead of along each short row.
    """
    ax = segments[:, 0:1]
    ay = segments[:, 1:2]
    ex = segments[:, 2:3] - ax
    ey = segments[:, 3:4] - ay
    len2 = ex * ex + ey * ey
    safe = np.where(len2 > 0.0, len2, 1.0)
    for lo in range(0, points.shape[0], chunk):
        px = points[lo : lo + chunk, 0]
        py = points[lo : lo + chunk, 1]
        wx = px - ax
        wy = py - ay
        u = np.clip((wx * ex + wy * ey) / safe, 0.0, 1.0)
        u = np.where(len2 > 0.0, u, 0.0)
        qx = wx - u * ex
        qy = wy - u * ey
        out[lo : lo + chunk] = np.sqrt((qx * qx + qy * qy).min(axis=0))


#: Points per tile of :func:`points_segments_distance` (about; the tiles are square).
_TILE_POINTS = 1024


def points_segments_distance(
    points: FloatArray, segments: FloatArray, chunk: int = 4096
) -> FloatArray:
    """For each point, the distance to the nearest segment (``inf`` without segments).

    Many points against many segments (a map's distance grid) are split into square tiles,
    and each tile is tested only against the segments that can be nearest to one of its
    points: those whose bounding box comes within ``d + r`` of the tile, where ``d`` is the
    nearest segment's distance from the tile's centre and ``r`` the tile's half diagonal (a
    point of the tile is at most ``d + r`` from that segment, so its nearest one is no
    farther). The result is the same as testing every pair (the same arithmetic on a subset
    that holds each point's nearest segment), an order of magnitude faster on a map.

    Args:
        points: ``(P, 2)`` points.
        segments: ``(N, 4)`` segments.
        chunk: Points processed at once (bounds the temporary memory to chunk x N).
    """
    n_points = points.shape[0]
    out = np.full(n_points, np.inf)
    if segments.shape[0] == 0 or n_points == 0:
        return out
    x0, y0 = (float(v) for v in points.min(axis=0))
    x1, y1 = (float(v) for v in points.max(axis=0))
    if (
        segments.shape[0] <= 8
        or n_points <= 2 * _TILE_POINTS
        or not math.isfinite(x0 + y0 + x1 + y1)
    ):
        _pairs_min_distance(points, segments, chunk, out)
        return out
    area = max((x1 - x0) * (y1 - y0), 1e-12)
    side = max(math.sqrt(area * _TILE_POINTS / n_points), 1e-9)
    cols = min(int((x1 - x0) / side) + 1, 4096)
    rows = min(int((y1 - y0) / side) + 1, 4096)
    tx = np.minimum(((points[:, 0] - x0) / side).astype(np.int64), cols - 1)
    ty = np.minimum(((points[:, 1] - y0) / side).astype(np.int64), rows - 1)
    key = ty * cols + tx
    order = np.argsort(key, kind="stable")
    keys = key[order]
    bounds = np.flatnonzero(np.diff(keys)) + 1
    starts = np.concatenate(([0], bounds)).tolist()
    ends = np.concatenate((bounds, [n_points])).tolist()
    tiles = keys[starts].tolist()
    seg_lo_x = np.minimum(segments[:, 0], segments[:, 2])
    seg_hi_x = np.maximum(segments[:, 0], segments[:, 2])
    seg_lo_y = np.minimum(segments[:, 1], segments[:, 3])
    seg_hi_y = np.maximum(segments[:, 1], segments[:, 3])
    # the tile's box (a cell of the tiling; the last row and column hold the points up to
    # the maximum) and its centre; the centres' nearest segments in one pass
    half_diag = 0.5 * math.hypot(side, side)
    n_tiles = len(tiles)
    lo_x = np.empty(n_tiles)
    lo_y = np.empty(n_tiles)
    hi_x = np.empty(n_tiles)
    hi_y = np.empty(n_tiles)
    reach = np.empty(n_tiles)
    for t, k in enumerate(tiles):
        r, c = divmod(k, cols)
        bx = x0 + c * side
        by = y0 + r * side
        lo_x[t] = bx
        lo_y[t] = by
        hi_x[t] = max(bx + side, x1) if c == cols - 1 else bx + side
        hi_y[t] = max(by + side, y1) if r == rows - 1 else by + side
    centres = np.column_stack((0.5 * (lo_x + hi_x), 0.5 * (lo_y + hi_y)))
    nearest = np.empty(n_tiles)
    _pairs_min_distance(centres, segments, chunk, nearest)
    for t, (nd, ax, ay, bx, by) in enumerate(
        zip(
            nearest.tolist(),
            lo_x.tolist(),
            lo_y.tolist(),
            hi_x.tolist(),
            hi_y.tolist(),
            strict=True,
        )
    ):
        reach[t] = nd + max(half_diag, 0.5 * math.hypot(bx - ax, by - ay))
    # distance between each tile's box and each segment's box (tiles x segments): a lower
    # bound of the distance of any point of the tile to that segment
    gx = np.maximum(
        np.maximum(seg_lo_x[None, :] - hi_x[:, None], lo_x[:, None] - seg_hi_x[None, :]), 0.0
    )
    gy = np.maximum(
        np.maximum(seg_lo_y[None, :] - hi_y[:, None], lo_y[:, None] - seg_hi_y[None, :]), 0.0
    )
    candidate = gx * gx + gy * gy <= (reach * reach * (1.0 + 1e-9) + 1e-12)[:, None]
    for t, (a, b) in enumerate(zip(starts, ends, strict=True)):
        near = segments[candidate[t]]
        idx = order[a:b]
        part = np.empty(idx.shape[0])
        _pairs_min_distance(points[idx], near, chunk, part)
        out[idx] = part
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


#: Most booleans :func:`grid_in_polygons` compares at once (rows x columns x edges).
_GRID_BLOCK = 1 << 20


def grid_in_polygons(
    xs: FloatArray, ys: FloatArray, polygons: Sequence[FloatArray]
) -> NDArray[np.bool_]:
    """For each point of the grid ``xs`` x ``ys``, whether it lies inside any of the polygons.

    The same answer as :func:`points_in_polygons` of the grid's points in row-major order
    (``[(x, y) for y in ys for x in xs]``), reshaped to ``(len(ys), len(xs))``, with the same
    arithmetic: an edge's crossing of a row is computed once per row instead of once per
    point, and each point counts the crossings to its right (even-odd rule per polygon).
    That is what makes a map's distance grid (~10^5 cells) several times faster.

    Args:
        xs: ``(W,)`` X coordinates of the columns.
        ys: ``(H,)`` Y coordinates of the rows.
        polygons: Polygons as ``(K, 2)`` vertex arrays (implicitly closed).
    """
    inside_any = np.zeros((ys.shape[0], xs.shape[0]), dtype=bool)
    for poly in polygons:
        lo = poly.min(axis=0)
        hi = poly.max(axis=0)
        cols = np.flatnonzero((xs >= lo[0]) & (xs <= hi[0]))
        rows = np.flatnonzero((ys >= lo[1]) & (ys <= hi[1]))
        if cols.size == 0 or rows.size == 0:
            continue
        x1 = poly[:, 0]
        y1 = poly[:, 1]
        x2 = np.roll(x1, -1)
        y2 = np.roll(y1, -1)
        slanted = y1 != y2  # a horizontal edge never crosses a row
        x1, y1, x2, y2 = x1[slanted], y1[slanted], x2[slanted], y2[slanted]
        if x1.size == 0:
            continue
        cx = xs[cols]
        cy = ys[rows][:, None]
        crosses = (y1 > cy) != (y2 > cy)  # rows x edges
        x_at = np.where(crosses, x1 + (cy - y1) * (x2 - x1) / (y2 - y1), -np.inf)
        step = max(1, _GRID_BLOCK // max(1, cx.size * x1.size))
        for a in range(0, rows.size, step):
            right = cx[None, :, None] < x_at[a : a + step, None, :]  # rows x cols x edges
            odd = (np.count_nonzero(right, axis=2) & 1).astype(bool)
            inside_any[np.ix_(rows[a : a + step], cols)] |= odd
    return inside_any
