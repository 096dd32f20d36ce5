"""``Grid``: a scalar field on a regular 2-D grid, e.g. the distance to the nearest wall.

Cell ``(row, col)`` covers ``[ox + col*res, ox + (col+1)*res) x [oy + row*res, ...)``; its
value belongs to the cell centre. Bilinear sampling interpolates between centres and clamps
at the border, so sampling outside the grid gives the border values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fawkes.plugins._demo.geometry import FloatArray

__all__ = ["Grid"]


@dataclass(frozen=True, eq=False)
class Grid:
    """A scalar field on a regular grid.

    Attributes:
        origin_x: World X of the grid's lower-left corner.
        origin_y: World Y of the grid's lower-left corner.
        resolution: Cell edge length in metres.
        data: Values, shape ``(height, width)``; row index grows with Y, column with X.
    """

    origin_x: float
    origin_y: float
    resolution: float
    data: FloatArray

    @property
    def width(self) -> int:
        """Number of columns."""
        return int(self.data.shape[1])

    @property
    def height(self) -> int:
        """Number of rows."""
        return int(self.data.shape[0])

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """The ``(row, col)`` containing ``(x, y)`` (may lie outside the grid)."""
        col = int(np.floor((x - self.origin_x) / self.resolution))
        row = int(np.floor((y - self.origin_y) / self.resolution))
        return row, col

    def contains_cell(self, row: int, col: int) -> bool:
        """True if ``(row, col)`` is a cell of the grid."""
        return 0 <= row < self.height and 0 <= col < self.width

    def center_of(self, row: int, col: int) -> tuple[float, float]:
        """World coordinates of the centre of cell ``(row, col)``."""
        return (
            self.origin_x + (col + 0.5) * self.resolution,
            self.origin_y + (row + 0.5) * self.resolution,
        )

    def cell_axes(self) -> tuple[FloatArray, FloatArray]:
        """World X of every column's centres and world Y of every row's: ``(W,)``, ``(H,)``."""
        cols = self.origin_x + (np.arange(self.width) + 0.5) * self.resolution
        rows = self.origin_y + (np.arange(self.height) + 0.5) * self.resolution
        return cols, rows

    def cell_centers(self) -> FloatArray:
        """World coordinates of every cell centre, shape ``(height * width, 2)``, row-major."""
        cols, rows = self.cell_axes()
        gx, gy = np.meshgrid(cols, rows)
        return np.column_stack([gx.ravel(), gy.ravel()])

    def value_at(self, x: float, y: float) -> float:
        """The value of the cell containing ``(x, y)`` (nearest border cell outside)."""
        row, col = self.cell_of(x, y)
        row = min(max(row, 0), self.height - 1)
        col = min(max(col, 0), self.width - 1)
        return float(self.data[row, col])

    def _weights(
        self, xs: FloatArray, ys: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        fx = (xs - self.origin_x) / self.resolution - 0.5
        fy = (ys - self.origin_y) / self.resolution - 0.5
        fx = np.clip(fx, 0.0, self.width - 1.000001)
        fy = np.clip(fy, 0.0, self.height - 1.000001)
        c0 = np.floor(fx)
        r0 = np.floor(fy)
        return fx - c0, fy - r0, c0, r0, fx, fy

    def sample(self, xs: FloatArray, ys: FloatArray) -> FloatArray:
        """Bilinearly interpolated values at the points ``(xs[i], ys[i])``."""
        v, _, _ = self.sample_with_gradient(xs, ys)
        return v

    def sample_with_gradient(
        self, xs: FloatArray, ys: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Bilinear values and their gradient (d/dx, d/dy in world units) at the points."""
        tx, ty, c0f, r0f, _, _ = self._weights(xs, ys)
        c0 = c0f.astype(np.intp)
        r0 = r0f.astype(np.intp)
        c1 = np.minimum(c0 + 1, self.width - 1)
        r1 = np.minimum(r0 + 1, self.height - 1)
        d = self.data
        v00 = d[r0, c0]
        v01 = d[r0, c1]
        v10 = d[r1, c0]
        v11 = d[r1, c1]
        top = v00 + (v01 - v00) * tx
        bottom = v10 + (v11 - v10) * tx
        value = top + (bottom - top) * ty
        gx = ((v01 - v00) * (1.0 - ty) + (v11 - v10) * ty) / self.resolution
        gy = (bottom - top) / self.resolution
        return value, gx, gy
