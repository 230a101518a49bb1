"""Coverage simulation: which corridor cells the UAV sees before they expire.

For every cell the simulator computes the first time the UAV's square footprint
contains the cell's centre (:mod:`aheadcover.geometry.footprint`) and compares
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

from aheadcover.errors import ParameterError, check_choice, check_positive
from aheadcover.geometry.footprint import ORIENTATIONS, first_contact
from aheadcover.geometry.path import ArcPath, advance
from aheadcover.geometry.sweep import RASTER_MAX_TURN_RAD, sweep_polygons
from aheadcover.plans.plan import Plan, TeamPlan
from aheadcover.simulation import kernels
from aheadcover.simulation.raster import CorridorRaster

FloatArray = NDArray[np.float64]

ENGINES = ("auto", "numba", "numpy")

#: Candidate (cell, piece) pairs processed per batch.
BATCH = 2_000_000
#: A cell first seen no later than its expiry plus this counts as seen in time [s].
IN_TIME_TOLERANCE_S = 1e-9


def cell_states_at(cover_time_s: NDArray[np.float64], expiry_s: NDArray[np.float64],
                   t: float) -> NDArray[np.int8]:
    """State of every cell at time ``t``: 0 seen in time by then, 1 expired unseen, 2 neither.

    The one rule of the animations, the viewer and its tests: a cell is seen in time once its
    first-seen time has passed and lies no later than its expiry (:attr:`CoverageResult.covered`),
    expired once its expiry has passed without that.
    """
    seen = cover_time_s <= np.minimum(t, expiry_s + IN_TIME_TOLERANCE_S)
    expired = (expiry_s <= t) & ~seen
    return np.where(seen, 0, np.where(expired, 1, 2)).astype(np.int8)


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
    plan: Plan | TeamPlan
    footprint_m: float
    orientation: str
    cover_time_s: FloatArray

    @property
    def covered(self) -> NDArray[np.bool_]:
        """Cells seen no later than their expiry time."""
        return self.cover_time_s <= self.raster.expiry_s + IN_TIME_TOLERANCE_S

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
        """Fraction of the corridor cells seen no later than their expiry (1 with no cells)."""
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
            **({"uavs": len(self.plan.plans), "uav_total_distance_m": self.plan.total_distance_m}
               if isinstance(self.plan, TeamPlan) else {}),
        }


def footprint_candidate_polygons(path: ArcPath, footprint_m: float, orientation: str
                                 ) -> tuple[FloatArray, NDArray[np.intp]]:
    """Polygons containing the footprint sweep of every piece, and the piece each belongs to.

    Each piece is extended at both ends by the footprint's reach along the path (a line:
    f/2 heading-aligned; an arc: the angle the square subtends from the centre) and cut
    into sub-pieces that turn at most 5°; the band of each sub-piece, of half-width the
    square's largest lateral extent, contains everything the footprint touches while the
    UAV flies the piece. Tight arcs (radius <= f) get one square around their centre.
    """
    f = footprint_m
    half = 0.5 * f
    diag = half * np.sqrt(2.0)
    eps = 1e-9 * max(1.0, f)
    k = path.curvature
    line = k == 0
    R = 1.0 / np.abs(np.where(line, 1.0, k))  # (lines: a dummy radius, never used)
    tight = ~line & (R <= f)
    h = path.heading0
    if orientation == "heading":
        hw = np.where(line, half, np.sqrt((R + half) ** 2 + half**2) - R)
        ext = np.where(line, half, R * np.arctan(half / np.maximum(R - half, eps)))
    else:
        hw = np.where(line, half * (np.abs(np.cos(h)) + np.abs(np.sin(h))), diag)
        ext = np.where(line, hw, R * np.arcsin(np.minimum(1.0, diag / np.where(line, 1.0, R))))
    hw = hw + eps
    ext = np.where(tight, 0.0, ext + eps)
    smooth = np.flatnonzero(~tight)
    polys: list[FloatArray] = [np.zeros((0, 6, 2))]  # (a path of tight arcs only has no smooth piece)
    owner: list[NDArray[np.intp]] = [np.zeros(0, dtype=np.intp)]
    if smooth.size:
        x0, y0, h0 = advance(path.x0[smooth], path.y0[smooth], h[smooth], k[smooth], -ext[smooth])
        extended = ArcPath(x0, y0, h0, k[smooth], path.length[smooth] + 2 * ext[smooth])
        sub, parent = extended.split_with_parent(RASTER_MAX_TURN_RAD, max(4.0 * f, 10.0))
        polys = [sweep_polygons(sub, hw[smooth][parent])]
        owner = [smooth[parent]]
    if tight.any():
        t = np.flatnonzero(tight)
        hulls = [_tight_arc_hull(path, int(i), half, orientation) for i in t]
        kmax = max(max(len(hh) for hh in hulls), 6)
        polys.append(np.stack([np.concatenate([hh, np.repeat(hh[-1:], kmax - len(hh), 0)])
                               for hh in hulls]))
        owner.append(t)
        polys[0] = np.concatenate([polys[0], np.repeat(polys[0][:, -1:], kmax - 6, 1)], axis=1)
    return np.concatenate(polys), np.concatenate(owner)


def _tight_arc_hull(path: ArcPath, i: int, half: float, orientation: str) -> FloatArray:
    """A rectangle around the footprint squares along a tight arc (sampled every <= 5°).

    The squares are padded by twice the corners' sagitta between samples, so their
    bounding rectangle — aligned with the arc's chord — contains the continuous sweep.
    """
    k, ln = float(path.curvature[i]), float(path.length[i])
    n = max(2, int(np.ceil(abs(k) * ln / RASTER_MAX_TURN_RAD)) + 1)
    ds = np.linspace(0.0, ln, n)
    x, y, h = advance(path.x0[i], path.y0[i], path.heading0[i], k, ds)
    r_corner = 1.0 / abs(k) + half * np.sqrt(2.0)
    hs = half + 2.0 * r_corner * (1.0 - np.cos(0.5 * RASTER_MAX_TURN_RAD)) + 1e-9 * max(1.0, half)
    unit = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=float) * hs
    if orientation == "heading":
        c, s_ = np.cos(h)[:, None], np.sin(h)[:, None]
        cx = x[:, None] + unit[:, 0] * c - unit[:, 1] * s_
        cy = y[:, None] + unit[:, 0] * s_ + unit[:, 1] * c
    else:
        cx = x[:, None] + unit[:, 0]
        cy = y[:, None] + unit[:, 1]
    pts = np.stack([cx.ravel(), cy.ravel()], -1)
    hm = float(path.heading0[i]) + 0.5 * k * ln  # chord direction
    u = np.array([np.cos(hm), np.sin(hm)])
    v = np.array([-u[1], u[0]])
    a, b = pts @ u, pts @ v
    a0, a1, b0, b1 = a.min(), a.max(), b.min(), b.max()
    return np.array([a0 * u + b0 * v, a1 * u + b0 * v, a1 * u + b1 * v, a0 * u + b1 * v])


def simulate(
    plan: Plan | TeamPlan,
    raster: CorridorRaster,
    footprint_m: float | None = None,
    orientation: str = "heading",
    progress: Callable[[float], None] | None = None,
    engine: str = "auto",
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
    engine : {'auto', 'numba', 'numpy'}
        ``'numba'``: the compiled row-scanning kernel (:mod:`.kernels`); ``'numpy'``: the
        vectorised reference path; ``'auto'``: numba when it is installed.
    """
    if isinstance(plan, TeamPlan):  # several UAVs: a cell is seen when the first one sees it
        # one first-contact array at a time, folded in (memory independent of the team's size)
        first = simulate(plan.plans[0], raster, footprint_m, orientation, None, engine)
        cover = first.cover_time_s
        for p in plan.plans[1:]:
            np.minimum(cover, simulate(p, raster, footprint_m, orientation, None,
                                       engine).cover_time_s, out=cover)
        if progress is not None:
            progress(1.0)
        return CoverageResult(raster, plan, first.footprint_m, orientation, cover)
    f = check_positive("footprint", footprint_m if footprint_m is not None
                       else raster.corridor.footprint_m)
    check_choice("footprint orientation", orientation, ORIENTATIONS)
    half = 0.5 * f
    full = plan.path
    check_choice("engine", engine, ENGINES)
    if engine == "numba" or (engine == "auto" and kernels.AVAILABLE):
        if not kernels.AVAILABLE:
            raise ParameterError("engine 'numba' needs the numba package")
        # the kernel scans lines and wide arcs over their exact reach: polygons for the rest only
        polys, owner = kernels.polygons_for_kernel(
            full, half, orientation == "heading",
            lambda sub: footprint_candidate_polygons(sub, f, orientation))
        cover = np.full(raster.n_cells, np.inf)
        g = raster.grid
        kernels.sweep_kernel(cover, raster.lookup, raster.x, raster.y, g.x0, g.y0, g.cell_m,
                             g.nx, g.ny, polys, owner,
                             full.x0, full.y0, full.heading0, full.curvature, full.length,
                             plan.start_time_s, half, plan.speed_mps, orientation == "heading")
        if progress is not None:
            progress(1.0)
        return CoverageResult(raster, plan, f, orientation, cover)
    polys, owner = footprint_candidate_polygons(full, f, orientation)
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


def simulate_cells(
    plan: Plan | TeamPlan,
    raster: CorridorRaster,
    cells: NDArray[np.integer[Any]],
    expiry_s: NDArray[np.float64],
    footprint_m: float | None = None,
    orientation: str = "heading",
    engine: str = "auto",
) -> CoverageResult:
    """Simulate ``plan`` over some of a raster's cells, each with its own expiry time.

    The same first-contact machinery as :func:`simulate` (the footprint of side ``f``
    first containing a cell's centre), run on a raster restricted to ``cells``; a cell
    counts as covered when first contact <= its ``expiry_s``. Used by selective coverage
    (ch. 5), whose cells close at ``t_close`` rather than the ch. 3 expiry time.

    Parameters
    ----------
    plan : Plan or TeamPlan
    raster : CorridorRaster
        The raster the cells belong to (its grid is used for the candidate search).
    cells : (m,) int array
        Distinct indices into ``raster``'s cells.
    expiry_s : (m,) array
        Expiry time of each of those cells [s].
    footprint_m, orientation, engine
        As for :func:`simulate` (``footprint_m`` defaults to the corridor's).

    Returns
    -------
    CoverageResult
        Over the sub-raster of the given cells, **in ascending cell order** (its
        ``raster.expiry_s`` is ``expiry_s`` reordered accordingly).
    """
    idx = np.asarray(cells, dtype=np.int64).ravel()
    exp = np.asarray(expiry_s, dtype=float).ravel()
    if exp.shape != idx.shape:
        raise ParameterError(f"need one expiry time per cell ({idx.size}), got {exp.size}")
    if idx.size and (idx.min() < 0 or idx.max() >= raster.n_cells):
        raise ParameterError(f"cell indices must be in [0, {raster.n_cells})")
    order = np.argsort(idx, kind="stable")
    idx, exp = idx[order], exp[order]
    if np.any(np.diff(idx) == 0):
        raise ParameterError("cell indices must be distinct")
    if np.any(np.isnan(exp)):
        raise ParameterError("expiry times must not be NaN")
    lookup = np.full(raster.grid.size, -1, dtype=np.int32)
    lookup[raster.flat[idx]] = np.arange(idx.size, dtype=np.int32)
    sub = CorridorRaster(raster.corridor, raster.grid, raster.flat[idx], raster.x[idx],
                         raster.y[idx], raster.s_m[idx], raster.lateral_m[idx], exp, lookup)
    return simulate(plan, sub, footprint_m, orientation, None, engine)
