"""A regular square grid and vectorised polygon scan conversion.

The simulator and the corridor raster never loop over cells in Python: every
swept region (a route piece's deadline sweep, a UAV segment's footprint sweep)
is a small polygon, and :meth:`Grid.cells_in_polygons` turns many polygons at
once into the flat indices of the cells they contain, row by row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import ParameterError

IntArray = NDArray[np.int64]
FA = NDArray[np.float64]


@dataclass(frozen=True)
class Grid:
    """Square cells of side ``cell_m`` [m], ``nx`` by ``ny``, from the corner ``(x0, y0)``.

    Cell ``(i, j)`` has centre ``(x0 + (i + 0.5)·cell_m, y0 + (j + 0.5)·cell_m)``; flat index
    ``j·nx + i``.
    """

    x0: float
    y0: float
    cell_m: float
    nx: int
    ny: int

    @classmethod
    def covering(cls, bounds: tuple[float, float, float, float], cell_m: float) -> Grid:
        """The grid aligned to multiples of ``cell_m`` that covers ``(xmin, ymin, xmax, ymax)``."""
        xmin, ymin, xmax, ymax = bounds
        x0 = np.floor(xmin / cell_m) * cell_m
        y0 = np.floor(ymin / cell_m) * cell_m
        nx = int(np.ceil((xmax - x0) / cell_m)) + 1
        ny = int(np.ceil((ymax - y0) / cell_m)) + 1
        return cls(float(x0), float(y0), float(cell_m), nx, ny)

    @property
    def size(self) -> int:
        """Number of cells, ``nx·ny``."""
        return self.nx * self.ny

    def centres(self, flat: IntArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Cell-centre coordinates [m] of flat indices."""
        j, i = np.divmod(flat, self.nx)
        return self.x0 + (i + 0.5) * self.cell_m, self.y0 + (j + 0.5) * self.cell_m

    def cells_in_polygons(self, polys: NDArray[np.float64],
                          conservative: bool = False) -> tuple[IntArray, IntArray]:
        """Cells covered by each polygon.

        Parameters
        ----------
        polys : (P, K, 2) array
            Closed polygons of K vertices each (vertex K-1 joins vertex 0). They may
            be non-convex or self-intersecting: every row takes the span from the
            leftmost to the rightmost edge crossing, which contains the polygon's
            part of that row (a superset for non-convex shapes).
        conservative : bool
            False: cells whose *centre* lies in the row span at the centre line.
            True: every cell the polygon touches (spans over the whole row band).

        Returns
        -------
        poly_id, flat : (M,) int arrays
            For every (polygon, cell) pair, the polygon index and the cell's flat index.
            Within one polygon the cells are unique.
        """
        polys = np.asarray(polys, dtype=float)
        if polys.ndim != 3 or polys.shape[2] != 2:
            raise ParameterError("polygons must have shape (P, K, 2)")
        P, _K, _ = polys.shape
        empty = (np.empty(0, np.int64), np.empty(0, np.int64))
        if P == 0:
            return empty
        c = self.cell_m
        ys = polys[:, :, 1]
        ymin = ys.min(axis=1)
        ymax = ys.max(axis=1)
        if conservative:
            j0 = np.floor((ymin - self.y0) / c).astype(np.int64)
            j1 = np.floor((ymax - self.y0) / c).astype(np.int64)
        else:
            j0 = np.ceil((ymin - self.y0) / c - 0.5).astype(np.int64)
            j1 = np.floor((ymax - self.y0) / c - 0.5).astype(np.int64)
        j0 = np.maximum(j0, 0)
        j1 = np.minimum(j1, self.ny - 1)
        nrow = np.maximum(j1 - j0 + 1, 0)
        total = int(nrow.sum())
        if total == 0:
            return empty
        pid = np.repeat(np.arange(P), nrow)
        row = np.arange(total) - np.repeat(np.cumsum(nrow) - nrow, nrow) + j0[pid]
        ax = polys[pid, :, 0]
        ay = polys[pid, :, 1]
        bx = np.roll(ax, -1, axis=1)
        by = np.roll(ay, -1, axis=1)
        if conservative:
            lo = (self.y0 + row * c)[:, None]
            hi = lo + c
            xl, xr = _band_span(ax, ay, bx, by, lo, hi)
            with np.errstate(invalid="ignore"):
                f0 = np.floor((xl - self.x0) / c)
                f1 = np.floor((xr - self.x0) / c)
        else:
            yc = (self.y0 + (row + 0.5) * c)[:, None]
            xl, xr = _line_span(ax, ay, bx, by, yc)
            with np.errstate(invalid="ignore"):
                f0 = np.ceil((xl - self.x0) / c - 0.5 - 1e-9)
                f1 = np.floor((xr - self.x0) / c - 0.5 + 1e-9)
        ok = np.isfinite(f0) & np.isfinite(f1)
        i0 = np.where(ok, np.clip(f0, -1, self.nx), 1).astype(np.int64)
        i1 = np.where(ok, np.clip(f1, -1, self.nx), 0).astype(np.int64)
        i0 = np.maximum(i0, 0)
        i1 = np.minimum(i1, self.nx - 1)
        ncol = np.maximum(i1 - i0 + 1, 0)
        m = int(ncol.sum())
        if m == 0:
            return empty
        rep = np.repeat(np.arange(total), ncol)
        col = np.arange(m) - np.repeat(np.cumsum(ncol) - ncol, ncol) + i0[rep]
        return pid[rep], row[rep] * self.nx + col


def _line_span(ax: FA, ay: FA, bx: FA, by: FA, yc: FA) -> tuple[FA, FA]:
    """Leftmost and rightmost crossing of the horizontal line ``y = yc`` with each polygon."""
    dy = by - ay
    cross = ((ay <= yc) & (yc <= by)) | ((by <= yc) & (yc <= ay))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dy != 0, (yc - ay) / dy, 0.0)
    x = ax + t * (bx - ax)
    # horizontal edges on the line contribute both ends
    horiz = cross & (dy == 0)
    xl = np.where(cross, np.where(horiz, np.minimum(ax, bx), x), np.inf).min(axis=1)
    xr = np.where(cross, np.where(horiz, np.maximum(ax, bx), x), -np.inf).max(axis=1)
    return xl, xr


def _band_span(ax: FA, ay: FA, bx: FA, by: FA, lo: FA, hi: FA) -> tuple[FA, FA]:
    """x-extent of each polygon's edges within the band ``lo <= y <= hi``."""
    inf = np.inf
    # vertices inside the band
    vin = (ay >= lo) & (ay <= hi)
    xl = np.where(vin, ax, inf).min(axis=1)
    xr = np.where(vin, ax, -inf).max(axis=1)
    for yb in (lo, hi):
        a, b = _line_span(ax, ay, bx, by, yb)
        xl = np.minimum(xl, a)
        xr = np.maximum(xr, b)
    return xl, xr
