"""Cells of the coverage corridor A(T), their open/close times, and the hidden ones (ch. 5.2).

Timing of ch. 5 (it differs from ch. 3): the ground vehicle is at ``P(t)`` for
``t ∈ [0, T]``, ``T = L / V_gv``, and the deadline is ``d`` ahead of it, at arc length
``V_gv·t + d``. A cell whose centre is first swept by the deadline's normal segment (width
``w``) at arc length ``s*`` therefore has

* close time ``t_close = (s* − d) / V_gv``   (the deadline passes it),
* open time  ``t_open = t_close − d / V_gv`` (ch. 5.2: ``t_open = t_close − d / v_gv``).

``A(T)`` is what the deadline sweeps from time 0 on, so a cell belongs to it when
``s* >= d``. Cells with ``s* < d`` are already behind the deadline at ``t = 0``: no plan can
serve them and they are **excluded** (``HiddenCells.in_area`` is False). Cells whose centre
lies inside an obstacle (roofs) are excluded by default too: the ground vehicle cannot
drive there and the visibility polygon never contains them.

A cell of ``A(T)`` is *hidden* when its centre lies in no sampled ``V(t_k)`` with
``t_k <= cut-off``. The thesis writes ``p ∉ V(t) for t ∈ [0, t_d − Δt]``; two readings:

* ``cutoff='close'`` (default): ``t_d`` is the deadline's *path parameter* (the deadline is
  at ``P(t_d)``, ``t_d = t + Δt``), so ``t_d − Δt`` is the clock time when the deadline
  passes ``p``: the cut-off is ``t_close``. This matches the prose ("not observed by the
  ground vehicle prior to the deadline passing it") and the open time's meaning.
* ``cutoff='open'``: ``t_d`` is the clock time the deadline passes ``p``; the cut-off is
  ``t_close − Δt = t_open``. The cut-off is clamped at 0 (the view from the start always
  counts); without the clamp every cell with ``s* < 2d`` would be hidden even in an empty
  world.

See ``docs/thesis-notes.md`` (chapter 5) for the evidence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from aheadcover.defaults import (
    SELECTIVE_D_M,
    SELECTIVE_FOOTPRINT_M,
    SELECTIVE_GV_SPEED_MPS,
    SELECTIVE_WIDTH_M,
)
from aheadcover.errors import check_choice, check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.selective.environment import Environment
from aheadcover.selective.visibility import VisibilitySamples, sample_visibility
from aheadcover.simulation.raster import CorridorRaster, rasterize

__all__ = ["CUTOFFS", "HiddenCells", "cell_times", "compute_hidden", "first_seen_times"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Readings of the hidden-region cut-off of ch. 5.2.
CUTOFFS = ("close", "open")
#: Slack [s] in time comparisons (a sample exactly at the cut-off counts).
TIME_EPS_S = 1e-9


def cell_times(s_m: FloatArray, d_m: float, gv_speed_mps: float) -> tuple[FloatArray,
                                                                           FloatArray]:
    """Close and open times of points first swept at arc length ``s_m`` (ch. 5.2).

    Parameters
    ----------
    s_m : array
        Sweep parameter ``s*`` of each point [m] (``inf`` outside the corridor).
    d_m : float
        Distance ``d`` from the ground vehicle to the deadline [m].
    gv_speed_mps : float
        Ground vehicle speed ``V_gv`` [m/s].

    Returns
    -------
    t_close_s, t_open_s : arrays
        ``(s* − d) / V_gv`` and ``t_close − d / V_gv`` [s].

    Examples
    --------
    >>> tc, to = cell_times(np.array([300.0, 1000.0]), 300.0, 1.0)
    >>> tc.tolist(), to.tolist()
    ([0.0, 700.0], [-300.0, 400.0])
    """
    v = check_positive("gv_speed_mps", gv_speed_mps)
    s = np.asarray(s_m, dtype=float)
    t_close = (s - float(d_m)) / v
    return t_close, t_close - float(d_m) / v


def first_seen_times(vis: VisibilitySamples, x_m: FloatArray, y_m: FloatArray,
                     cutoff_s: FloatArray) -> FloatArray:
    """Time of the first sampled view ``t_k <= cutoff_s`` that contains each point.

    Vectorised over points (shapely ``intersects_xy``: a point on the boundary of V(t) is
    visible); the Python loop runs over the viewpoints only, and each view tests just the
    points not yet seen whose cut-off is still ahead and that lie in its bounding box.

    Returns
    -------
    (n,) array
        First sighting time [s], ``inf`` if never seen by the cut-off.
    """
    x = np.asarray(x_m, dtype=float)
    y = np.asarray(y_m, dtype=float)
    cut = np.asarray(cutoff_s, dtype=float)
    seen = np.full(x.shape[0], np.inf)
    pending = np.flatnonzero(cut > -np.inf)
    pending = pending[np.argsort(-cut[pending], kind="stable")]  # latest cut-off first
    for t_k, poly in zip(vis.t_s, vis.polygons, strict=True):
        # points whose cut-off has passed can never be seen later: drop them (sorted tail)
        n_alive = int(np.searchsorted(-cut[pending], -(t_k - TIME_EPS_S), side="right"))
        pending = pending[:n_alive]
        if pending.size == 0:
            break
        xmin, ymin, xmax, ymax = poly.bounds
        px, py = x[pending], y[pending]
        inbox = (px >= xmin) & (px <= xmax) & (py >= ymin) & (py <= ymax)
        if not inbox.any():
            continue
        cand = np.flatnonzero(inbox)
        shapely.prepare(poly)
        hit = shapely.intersects_xy(poly, px[cand], py[cand])
        if hit.any():
            seen[pending[cand[hit]]] = t_k
            keep = np.ones(pending.size, dtype=bool)
            keep[cand[hit]] = False
            pending = pending[keep]
    return seen


@dataclass(frozen=True, eq=False)
class HiddenCells:
    """The corridor's cells, their times and which of them are hidden.

    Attributes
    ----------
    raster : CorridorRaster
        All cells of the route's corridor (centres, ``s_m`` = ``s*``).
    in_area : (n,) bool
        Cell belongs to ``A(T)``: ``s* >= d``, inside the world and (by default) not
        inside an obstacle.
    t_close_s, t_open_s : (n,) float
        Close and open times [s] (see :func:`cell_times`).
    cutoff_s : (n,) float
        Latest view time that counts for each cell [s] (``cutoff`` reading, clamped at 0).
    first_seen_s : (n,) float
        First sampled view time ``<= cutoff_s`` that sees the cell [s], ``inf`` if none.
    hidden : (n,) bool
        ``in_area`` and never seen by its cut-off.
    visibility : VisibilitySamples
        The views used.
    cutoff : {'close', 'open'}
    d_m, gv_speed_mps, width_m : float
        Deadline distance [m], ground vehicle speed [m/s], corridor width [m].
    """

    raster: CorridorRaster
    in_area: BoolArray
    t_close_s: FloatArray
    t_open_s: FloatArray
    cutoff_s: FloatArray
    first_seen_s: FloatArray
    hidden: BoolArray
    visibility: VisibilitySamples
    cutoff: str
    d_m: float
    gv_speed_mps: float
    width_m: float

    @property
    def cell_m(self) -> float:
        """Cell side of the raster [m]."""
        return self.raster.cell_m

    @property
    def n_hidden(self) -> int:
        """Number of hidden cells."""
        return int(self.hidden.sum())

    @property
    def hidden_area_m2(self) -> float:
        """Area of the hidden cells [m²]."""
        return self.n_hidden * self.raster.cell_area_m2

    @property
    def area_m2(self) -> float:
        """Area of ``A(T)`` (cells) [m²]."""
        return int(self.in_area.sum()) * self.raster.cell_area_m2

    @property
    def hidden_index(self) -> NDArray[np.int64]:
        """Raster indices of the hidden cells, ascending."""
        return np.flatnonzero(self.hidden)

    @property
    def t_max_s(self) -> float:
        """Time the ground vehicle reaches the finish, ``T = L / V_gv`` [s]."""
        return self.raster.corridor.length_m / self.gv_speed_mps


def compute_hidden(
    env: Environment,
    route: Route,
    *,
    width_m: float = SELECTIVE_WIDTH_M,
    d_m: float = SELECTIVE_D_M,
    gv_speed_mps: float = SELECTIVE_GV_SPEED_MPS,
    footprint_m: float = SELECTIVE_FOOTPRINT_M,
    cell_m: float = 5.0,
    step_m: float = 5.0,
    cutoff: str = "close",
    include_obstacle_cells: bool = False,
    visibility: VisibilitySamples | None = None,
    raster: CorridorRaster | None = None,
) -> HiddenCells:
    """Rasterise ``A(T)`` and find its hidden cells (ch. 5.2, 5.3.1).

    Parameters
    ----------
    env : Environment
    route : Route
        Ground vehicle route ``P`` (collision-free).
    width_m : float
        Corridor (observation area) width ``w`` [m].
    d_m : float
        Deadline distance ahead of the ground vehicle ``d`` [m].
    gv_speed_mps : float
        ``V_gv`` [m/s].
    footprint_m : float
        UAV footprint side ``f`` [m] (only stored in the corridor).
    cell_m : float
        Cell side [m].
    step_m : float
        Visibility sampling step along the route [m].
    cutoff : {'close', 'open'}
        Reading of the cut-off ``t_d − Δt`` (module docstring).
    include_obstacle_cells : bool
        Keep cells whose centre is inside an obstacle in ``A(T)``.
    visibility, raster : optional
        Precomputed views / raster to reuse (must match ``route`` and the sizes).

    Returns
    -------
    HiddenCells
    """
    check_choice("cutoff", cutoff, CUTOFFS)
    w = check_positive("width_m", width_m)
    d = check_positive("d_m", d_m)
    v = check_positive("gv_speed_mps", gv_speed_mps)
    if raster is None:
        corridor = Corridor(route, w, v, check_positive("footprint_m", footprint_m),
                            d_map_m=d, startup_delay_s=0.0)
        raster = rasterize(corridor, check_positive("cell_m", cell_m))
    if visibility is None:
        visibility = sample_visibility(env, route, step_m, v, width_m=w)
    t_close, t_open = cell_times(raster.s_m, d, v)
    xmin, ymin, xmax, ymax = env.bounds_m
    x, y = raster.x, raster.y
    in_area = (raster.s_m >= d - 1e-9) & (x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)
    if not include_obstacle_cells and env.n_obstacles:
        in_area &= ~shapely.intersects_xy(env.obstacle_union, x, y)
    cut = np.maximum(t_close if cutoff == "close" else t_open, 0.0)
    cut = np.where(in_area, cut, -np.inf)
    seen = np.full(raster.n_cells, np.inf)
    idx = np.flatnonzero(in_area)
    seen[idx] = first_seen_times(visibility, x[idx], y[idx], cut[idx])
    hidden = in_area & ~np.isfinite(seen)
    for a in (in_area, t_close, t_open, cut, seen, hidden):
        a.setflags(write=False)
    return HiddenCells(raster=raster, in_area=in_area, t_close_s=t_close, t_open_s=t_open,
                       cutoff_s=cut, first_seen_s=seen, hidden=hidden, visibility=visibility,
                       cutoff=cutoff, d_m=d, gv_speed_mps=v, width_m=w)
