"""A* search and connected components on a 2-D grid of passable cells.

Moves go to the 8 neighbours; a diagonal move needs both orthogonal neighbours passable (no
cutting corners), so 4-connected components are exactly the sets of mutually reachable cells.
A step costs its length times ``1 + (cost[a] + cost[b]) / 2``; the octile distance is an
admissible heuristic for that. Pure Python on flat lists (numpy element access is slower).
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["astar", "label_components"]

Cell = tuple[int, int]

_SQRT2 = math.sqrt(2.0)


def label_components(passable: NDArray[np.bool_]) -> NDArray[np.int32]:
    """Label the 4-connected components of passable cells 1, 2, …; blocked cells get 0.

    Components are numbered in the order of their first cell (row by row). The work is on
    runs of passable cells within a row, not on cells: two runs of neighbouring rows that
    overlap are joined (union-find), so a map of ~30 000 free cells is labelled in a few
    milliseconds instead of a flood fill cell by cell.
    """
    free = np.asarray(passable, dtype=bool)
    h, w = int(free.shape[0]), int(free.shape[1])
    out = np.zeros((h, w), dtype=np.int32)
    if h == 0 or w == 0:
        return out
    padded = np.zeros((h, w + 2), dtype=np.int8)
    padded[:, 1:-1] = free
    edges = np.diff(padded, axis=1)
    rows_s, starts = np.nonzero(edges == 1)  # a run starts at starts, ends before ends
    _rows_e, ends = np.nonzero(edges == -1)
    n = int(starts.shape[0])
    if n == 0:
        return out
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    s_list = starts.tolist()
    e_list = ends.tolist()
    first = np.searchsorted(rows_s, np.arange(h + 1)).tolist()  # runs of row r: first[r]:first[r+1]
    for r in range(1, h):
        a, a_end = first[r - 1], first[r]
        b, b_end = first[r], first[r + 1]
        while a < a_end and b < b_end:
            if s_list[a] < e_list[b] and s_list[b] < e_list[a]:  # the runs share a column
                ra, rb = root(a), root(b)
                if ra != rb:
                    if ra < rb:
                        parent[rb] = ra
                    else:
                        parent[ra] = rb
            if e_list[a] <= e_list[b]:
                a += 1
            else:
                b += 1
    label_of: dict[int, int] = {}
    labels = [0] * n
    for i in range(n):  # runs in row-major order: a component's first run comes first
        labels[i] = label_of.setdefault(root(i), len(label_of) + 1)
    lengths = ends - starts
    out[free] = np.repeat(np.asarray(labels, dtype=np.int32), lengths)
    return out


def astar(
    passable: NDArray[np.bool_],
    cost: NDArray[np.float64],
    start: Cell,
    goal: Cell,
    max_expansions: int | None = None,
) -> list[Cell] | None:
    """The cheapest 8-connected path of cells from ``start`` to ``goal``, both included.

    Args:
        passable: ``(H, W)`` True where the robot may be.
        cost: ``(H, W)`` extra cost factor per cell (>= 0).
        start: ``(row, col)`` start cell (searched from even if not passable).
        goal: ``(row, col)`` goal cell (must be passable).
        max_expansions: Give up after expanding this many cells (default: every cell once).

    Returns:
        The path as ``(row, col)`` cells, or None if the goal cannot be reached.
    """
    h, w = int(passable.shape[0]), int(passable.shape[1])
    n = h * w
    sr, sc = start
    gr, gc = goal
    if not (0 <= sr < h and 0 <= sc < w and 0 <= gr < h and 0 <= gc < w):
        return None
    free = passable.ravel().tolist()
    cst = cost.ravel().tolist()
    s = sr * w + sc
    g = gr * w + gc
    if not free[g]:
        return None
    free[s] = True
    limit = n if max_expansions is None else max_expansions
    inf = math.inf
    best = [inf] * n
    came = [-1] * n
    closed = bytearray(n)
    best[s] = 0.0

    def heuristic(i: int) -> float:
        dr = abs(i // w - gr)
        dc = abs(i % w - gc)
        return (dr + dc) + (_SQRT2 - 2.0) * min(dr, dc)

    heap: list[tuple[float, float, int]] = [(heuristic(s), 0.0, s)]
    pop = heapq.heappop
    push = heapq.heappush
    expansions = 0
    while heap:
        _, gi, i = pop(heap)
        if closed[i]:
            continue
        if i == g:
            path: list[Cell] = []
            while i != -1:
                path.append(divmod(i, w))
                i = came[i]
            path.reverse()
            return path
        closed[i] = 1
        expansions += 1
        if expansions > limit:
            return None
        r, c = divmod(i, w)
        ci = cst[i]
        up = r + 1 < h
        down = r > 0
        left = c > 0
        right = c + 1 < w
        fl = left and free[i - 1]
        fr = right and free[i + 1]
        fd = down and free[i - w]
        fu = up and free[i + w]
        for j, ok, length in (
            (i - 1, fl, 1.0),
            (i + 1, fr, 1.0),
            (i - w, fd, 1.0),
            (i + w, fu, 1.0),
            (i - w - 1, fd and fl, _SQRT2),
            (i - w + 1, fd and fr, _SQRT2),
            (i + w - 1, fu and fl, _SQRT2),
            (i + w + 1, fu and fr, _SQRT2),
        ):
            if not ok or not free[j] or closed[j]:
                continue
            ng = gi + length * (1.0 + 0.5 * (ci + cst[j]))
            if ng < best[j]:
                best[j] = ng
                came[j] = i
                push(heap, (ng + heuristic(j), ng, j))
    return None
