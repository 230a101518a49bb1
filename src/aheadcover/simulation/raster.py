"""Rasterise a corridor into square cells with their expiry times (thesis ch. 3.5).

A cell belongs to the corridor when its centre does; it carries the centre's
sweep parameter ``s*``, lateral offset and expiry time ``t_exp``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import ParameterError, check_positive
from aheadcover.geometry.corridor import Corridor, _reduce_first
from aheadcover.geometry.grid import Grid
from aheadcover.geometry.sweep import RASTER_MAX_TURN_RAD, solve_deadline_sweep, sweep_polygons

FloatArray = NDArray[np.float64]

#: Default memory budget for a raster [bytes]; see :func:`estimate_raster_bytes`.
DEFAULT_MEMORY_BUDGET = 4 * 1024**3
#: Bytes per corridor cell held by the raster and a simulation of it.
BYTES_PER_CELL = 8 * 8
#: Bytes per grid cell (the lookup table from grid to corridor cell).
BYTES_PER_GRID_CELL = 4


@dataclass(frozen=True, eq=False)
class CorridorRaster:
    """The corridor's cells.

    Attributes
    ----------
    corridor : Corridor
    grid : Grid
        The grid the cells live on.
    flat : (n,) int64
        Grid flat index of each corridor cell (ascending).
    x, y : (n,) float
        Cell centres [m].
    s_m : (n,) float
        Sweep parameter ``s*`` of each centre [m].
    lateral_m : (n,) float
        Signed lateral offset of each centre from the route at ``s*`` [m] (left +).
    expiry_s : (n,) float
        Expiry time ``t_exp`` [s].
    lookup : (ny*nx,) int32
        Corridor-cell index of each grid cell, -1 outside the corridor.
    """

    corridor: Corridor
    grid: Grid
    flat: NDArray[np.int64]
    x: FloatArray
    y: FloatArray
    s_m: FloatArray
    lateral_m: FloatArray
    expiry_s: FloatArray
    lookup: NDArray[np.int32]

    @property
    def n_cells(self) -> int:
        return int(self.flat.size)

    @property
    def cell_m(self) -> float:
        return self.grid.cell_m

    @property
    def cell_area_m2(self) -> float:
        return self.grid.cell_m**2


def estimate_raster_bytes(corridor: Corridor, cell_m: float) -> tuple[int, Grid]:
    """Memory a raster of ``corridor`` at ``cell_m`` would take, before allocating it."""
    bounds = corridor.route.path.bounds(pad_m=0.5 * corridor.width_m + cell_m)
    grid = Grid.covering(bounds, cell_m)
    n_corr = corridor.length_m * corridor.width_m / cell_m**2 * 1.05 + grid.nx + grid.ny
    return int(grid.size * BYTES_PER_GRID_CELL + n_corr * BYTES_PER_CELL), grid


def rasterize(corridor: Corridor, cell_m: float = 1.0,
              memory_budget_bytes: int = DEFAULT_MEMORY_BUDGET) -> CorridorRaster:
    """Cells of ``corridor`` of side ``cell_m`` [m] with their expiry times.

    Raises
    ------
    ParameterError
        If the estimated memory exceeds ``memory_budget_bytes`` (checked before
        any large allocation).
    """
    cell_m = check_positive("cell size", cell_m)
    need, grid = estimate_raster_bytes(corridor, cell_m)
    if need > memory_budget_bytes:
        raise ParameterError(
            f"a {cell_m:g} m raster of this corridor needs about {need / 1024**2:,.0f} MiB "
            f"({grid.nx}×{grid.ny} grid), over the budget of "
            f"{memory_budget_bytes / 1024**2:,.0f} MiB; use a larger cell size")
    hw = 0.5 * corridor.width_m
    path = corridor.route.path.split_for_raster(RASTER_MAX_TURN_RAD, max(corridor.width_m, 10.0))
    polys = sweep_polygons(path, hw)
    s_grid = np.full(grid.size, np.inf)
    l_grid = np.full(grid.size, np.nan)
    # process pieces in chunks to bound the candidate arrays' memory (~3M candidates)
    per_piece = (corridor.width_m / cell_m + 2) * (float(np.mean(path.length)) / cell_m + 2)
    chunk = max(1, int(3e6 / per_piece))
    for a in range(0, path.n_pieces, chunk):
        pid, flat = grid.cells_in_polygons(polys[a:a + chunk])
        pid = pid + a
        cx, cy = grid.centres(flat)
        s, lat = solve_deadline_sweep(cx, cy, path, pid, hw)
        ok = np.isfinite(s)
        _reduce_first(s_grid, l_grid, flat[ok], s[ok], lat[ok])
    flat = np.flatnonzero(np.isfinite(s_grid))
    if flat.size == 0:  # an empty problem is an error, never a 100 % result
        raise ParameterError(
            f"no cell centre of a {cell_m:g} m grid lies in this corridor ({corridor.width_m:g} m "
            f"wide, {corridor.length_m:.3g} m long): nothing to cover; use a smaller cell size")
    lookup = np.full(grid.size, -1, dtype=np.int32)
    lookup[flat] = np.arange(flat.size, dtype=np.int32)
    x, y = grid.centres(flat)
    s_m = s_grid[flat]
    return CorridorRaster(corridor, grid, flat, x, y, s_m, l_grid[flat],
                          corridor.time_of_deadline_at(s_m), lookup)
