"""Coverage simulation: which corridor cells the UAV sees before they expire.

For every cell the simulator computes the first time the UAV's square footprint
contains the cell's centre (:mod:`aheadcover.simulation.footprint`) and compares
it with the cell's expiry time. It works per plan piece over the cells near that
piece only (scan-converted enclosing polygons), never by stepping time over all
cells.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import check_choice, check_positive
from aheadcover.geometry.sweep import RASTER_MAX_TURN_RAD, square_caps, sweep_polygons
from aheadcover.plans.plan import Plan
from aheadcover.simulation.footprint import ORIENTATIONS, first_contact
from aheadcover.simulation.raster import CorridorRaster

FloatArray = NDArray[np.float64]

#: Candidate (cell, piece) pairs processed per batch.
BATCH = 2_000_000


@dataclass(frozen=True, eq=False)
class CoverageResult:
    """Outcome of a simulation.

    Attributes
    ----------
    raster : CorridorRaster
    plan : Plan
    footprint_m : float
    orientation : str
    cover_time_s : (n,) array
        First time each cell's centre is inside the footprint [s] (``inf`` never).
    """

    raster: CorridorRaster
    plan: Plan
    footprint_m: float
    orientation: str
    cover_time_s: FloatArray

    @property
    def covered(self) -> NDArray[np.bool_]:
        """Cells seen no later than their expiry time."""
        return self.cover_time_s <= self.raster.expiry_s + 1e-9

    @property
    def expired(self) -> NDArray[np.bool_]:
        """Cells seen, but only after they expired."""
        return np.isfinite(self.cover_time_s) & ~self.covered

    @property
    def unseen(self) -> NDArray[np.bool_]:
        """Cells never seen."""
        return ~np.isfinite(self.cover_time_s)

    @property
    def coverage_fraction(self) -> float:
        n = self.raster.n_cells
        return float(np.count_nonzero(self.covered) / n) if n else 1.0

    @property
    def slack_s(self) -> FloatArray:
        """Expiry time minus cover time per cell [s] (negative: late; ``-inf``: never)."""
        return self.raster.expiry_s - self.cover_time_s

    def summary(self) -> dict[str, Any]:
        """The figures the CLI prints (SI units)."""
        return {
            "planner": self.plan.planner,
            "coverage_fraction": self.coverage_fraction,
            "cells_total": self.raster.n_cells,
            "cells_covered": int(np.count_nonzero(self.covered)),
            "cells_expired": int(np.count_nonzero(self.expired)),
            "cells_unseen": int(np.count_nonzero(self.unseen)),
            "cell_m": self.raster.cell_m,
            "uav_speed_mps": self.plan.speed_mps,
            "uav_distance_m": self.plan.distance_m,
            "uav_wait_s": self.plan.wait_s,
            "gv_distance_m": self.raster.corridor.length_m,
            "gv_speed_mps": self.raster.corridor.gv_speed_mps,
            "width_m": self.raster.corridor.width_m,
            "footprint_m": self.footprint_m,
            "footprint_orientation": self.orientation,
            "deadline_end_time_s": self.raster.corridor.end_time_s,
            "plan_end_time_s": self.plan.end_time_s,
        }


def simulate(
    plan: Plan,
    raster: CorridorRaster,
    footprint_m: float | None = None,
    orientation: str = "heading",
    progress: Callable[[float], None] | None = None,
) -> CoverageResult:
    """Simulate ``plan`` over ``raster``.

    Parameters
    ----------
    plan : Plan
    raster : CorridorRaster
    footprint_m : float, optional
        Footprint side ``f`` [m]; default the corridor's.
    orientation : {'heading', 'north'}
        Footprint aligned with the UAV's heading (default) or fixed north-up.
    """
    f = check_positive("footprint", footprint_m if footprint_m is not None
                       else raster.corridor.footprint_m)
    check_choice("footprint orientation", orientation, ORIENTATIONS)
    half = 0.5 * f
    reach = half * np.sqrt(2.0) * (1.0 + 1e-9) + 1e-9  # circumradius: any orientation
    # Scan-convert short sub-pieces (bands) plus squares at each piece's ends; the
    # union over a piece's sub-pieces contains its whole footprint sweep (every point
    # within f/√2 of a curve is on a normal of an interior point or near an end).
    # Contact times are then solved on the original piece, so duplicates agree.
    full = plan.path
    path, parent = full.split_with_parent(RASTER_MAX_TURN_RAD, max(4.0 * f, 10.0))
    bands = sweep_polygons(path, reach)
    ends = full.piece_ends()
    caps_start = square_caps(np.stack([full.x0, full.y0], -1), reach)
    caps_end = square_caps(ends[:, :2], reach)
    polys = np.concatenate([bands, caps_start, caps_end])
    owner = np.concatenate([parent, np.arange(full.n_pieces), np.arange(full.n_pieces)])
    cover = np.full(raster.n_cells, np.inf)
    grid = raster.grid
    # batches of polygons sized to bound the candidate arrays
    est = (np.ptp(polys[:, :, 0], axis=1) * np.ptp(polys[:, :, 1], axis=1)) / grid.cell_m**2 + 1
    bounds = np.searchsorted(np.cumsum(est), np.arange(BATCH, est.sum() + BATCH, BATCH))
    edges = np.unique(np.concatenate([[0], np.minimum(bounds + 1, len(polys)), [len(polys)]]))
    for bi, (a, b) in enumerate(itertools.pairwise(edges)):
        pid, flat = grid.cells_in_polygons(polys[a:b])
        ci = raster.lookup[flat]
        keep = ci >= 0
        ci = ci[keep]
        k = owner[a + pid[keep]]
        tau = first_contact(raster.x[ci], raster.y[ci], full.x0[k], full.y0[k], full.heading0[k],
                            full.curvature[k], full.length[k], half, plan.speed_mps, orientation)
        hit = np.isfinite(tau)
        np.minimum.at(cover, ci[hit], plan.start_time_s[k[hit]] + tau[hit])
        if progress is not None:
            progress((bi + 1) / (len(edges) - 1))
    return CoverageResult(raster, plan, f, orientation, cover)
