"""The coverage corridor of a known route (thesis ch. 3.2).

The deadline ``D(t)`` is the segment of width ``w`` normal to the route at the
deadline's arc length ``s_D(t)``. As in the thesis, at ``t = 0`` the deadline sits
at ``P(0)`` and waits an initial delay ``Δt = f / v_gv`` (time for the UAV to map
the first pass); then it moves along the route at the ground vehicle's speed::

    s_D(t) = clip(v_gv · (t − Δt), 0, L)

The ground vehicle itself is ``d_map`` behind the deadline. The corridor
``A = ∪_{s ∈ [0, L]} D(s)`` is everything the deadline sweeps, and the expiry time
of a point is the first time the deadline passes it: ``t_exp(x) = Δt + s*(x)/v_gv``
with ``s*(x) = min{s : x ∈ D(s)}``. On the inside of a curve (and anywhere the
corridor overlaps itself) the *first* sweep counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import ParameterError, check_nonnegative, check_positive
from aheadcover.geometry.grid import Grid
from aheadcover.geometry.route import Route
from aheadcover.geometry.sweep import RASTER_MAX_TURN_RAD, solve_deadline_sweep, sweep_polygons

FloatArray = NDArray[np.float64]

#: Most footprints along the route (``L / f``) a corridor accepts: a plan needs at least that
#: many traversals, and a footprint of millimetres on a kilometre route would make planning and
#: simulation run for ever (the thesis's setting is 20; `cover` with Conformal takes about 24 s
#: for 5 000 and did not finish 50 000 in 2 min, session 5).
MAX_SWEEPS = 20_000.0


@dataclass(frozen=True, eq=False)
class Corridor:
    """Route, corridor width, ground-vehicle speed and the deadline timing.

    Parameters
    ----------
    route : Route
        The ground vehicle's route.
    width_m : float
        Corridor width ``w`` [m].
    gv_speed_mps : float
        Ground-vehicle speed ``v_gv`` [m/s].
    footprint_m : float
        UAV footprint side ``f`` [m]; sets the thesis's initial delay ``Δt = f / v_gv``.
    d_map_m : float
        Map distance ``d_map`` from the ground vehicle to the deadline [m]. It does
        not change which cells expire when (the deadline does); it places the
        vehicle for plots and for the look-ahead window.
    startup_delay_s : float, optional
        Override of the initial delay ``Δt`` [s]; default ``f / v_gv``.
    """

    route: Route
    width_m: float
    gv_speed_mps: float
    footprint_m: float
    d_map_m: float = 500.0
    startup_delay_s: float | None = None

    def __post_init__(self) -> None:
        w = check_positive("width_m", self.width_m)
        f = check_positive("footprint_m", self.footprint_m)
        object.__setattr__(self, "width_m", w)
        object.__setattr__(self, "footprint_m", f)
        object.__setattr__(self, "gv_speed_mps", check_positive("gv_speed_mps", self.gv_speed_mps))
        object.__setattr__(self, "d_map_m", check_nonnegative("d_map_m", self.d_map_m))
        if self.startup_delay_s is None:
            object.__setattr__(self, "startup_delay_s", f / self.gv_speed_mps)
        else:
            object.__setattr__(self, "startup_delay_s",
                               check_nonnegative("startup_delay_s", self.startup_delay_s))
        if not isinstance(self.route, Route):
            raise ParameterError("route must be a Route")
        sweeps = self.route.length_m / f
        if sweeps > MAX_SWEEPS:
            raise ParameterError(
                f"footprint {f:g} m is too small for a {self.route.length_m:g} m route: a plan "
                f"would need about {sweeps:.3g} traversals (at most {MAX_SWEEPS:g})")

    # ------------------------------------------------------------------ timing
    @property
    def delay_s(self) -> float:
        """The initial delay ``Δt`` [s] before the deadline starts to move."""
        return float(self.startup_delay_s)  # type: ignore[arg-type]

    @property
    def length_m(self) -> float:
        """Length of the route [m]."""
        return self.route.length_m

    @property
    def end_time_s(self) -> float:
        """Time at which the deadline reaches the end of the route [s]."""
        return self.delay_s + self.length_m / self.gv_speed_mps

    def deadline_s(self, t: ArrayLike) -> FloatArray:
        """Arc length of the deadline at time ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        d: FloatArray = np.clip(self.gv_speed_mps * (t - self.delay_s), 0.0, self.length_m)
        return d

    def gv_s(self, t: ArrayLike) -> FloatArray:
        """Arc length of the ground vehicle at time ``t`` (negative: not yet on the route)."""
        return self.deadline_s(t) - self.d_map_m

    def time_of_deadline_at(self, s: ArrayLike) -> FloatArray:
        """Time at which the deadline reaches arc length ``s`` [s] (``inf`` for NaN/inf ``s``)."""
        s = np.asarray(s, dtype=float)
        out = self.delay_s + s / self.gv_speed_mps
        return np.where(np.isfinite(out), out, np.inf)

    def deadline(self, t: float) -> FloatArray:
        """``(2, 2)`` end points (left, right) of the deadline ``D(t)``."""
        s = self.deadline_s(t)
        p, _, n = self.route.frame(s)
        h = 0.5 * self.width_m
        return np.stack([p + h * n, p - h * n])

    # ------------------------------------------------------------------ sweep
    def sweep(self, points: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """First sweep parameter ``s*`` [m] and lateral offset [m] of arbitrary points.

        ``s*`` is ``inf`` (and the offset NaN) for points outside the corridor.
        Vectorised: points are bucketed on a coarse grid and only the buckets each
        route piece's swept polygon touches are tested.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        s_out = np.full(pts.shape[0], np.inf)
        l_out = np.full(pts.shape[0], np.nan)
        if pts.shape[0] == 0:
            return s_out, l_out
        finite = np.all(np.isfinite(pts), axis=1)
        path = self.route.path.split_for_raster(RASTER_MAX_TURN_RAD, max(self.width_m, 10.0))
        polys = sweep_polygons(path, 0.5 * self.width_m)
        lo = np.minimum(polys.reshape(-1, 2).min(0), pts[finite].min(0) if finite.any() else 0)
        hi = np.maximum(polys.reshape(-1, 2).max(0), pts[finite].max(0) if finite.any() else 0)
        bucket = max(self.width_m / 8.0, (hi - lo).max() / 2048.0)
        grid = Grid.covering((lo[0], lo[1], hi[0], hi[1]), bucket)
        idx_pts = np.flatnonzero(finite)
        i = np.clip(np.floor((pts[idx_pts, 0] - grid.x0) / bucket).astype(np.int64), 0, grid.nx - 1)
        j = np.clip(np.floor((pts[idx_pts, 1] - grid.y0) / bucket).astype(np.int64), 0, grid.ny - 1)
        bid = j * grid.nx + i
        order = np.argsort(bid, kind="stable")
        sorted_b = bid[order]
        pid, cell = grid.cells_in_polygons(polys, conservative=True)
        start = np.searchsorted(sorted_b, cell, side="left")
        stop = np.searchsorted(sorted_b, cell, side="right")
        cnt = stop - start
        rep = np.repeat(np.arange(cell.size), cnt)
        pos = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt) + start[rep]
        cand_pt = idx_pts[order[pos]]
        cand_piece = pid[rep]
        s, lat = solve_deadline_sweep(pts[cand_pt, 0], pts[cand_pt, 1], path, cand_piece,
                                      0.5 * self.width_m)
        ok = np.isfinite(s)
        _reduce_first(s_out, l_out, cand_pt[ok], s[ok], lat[ok])
        return s_out, l_out

    def expiry_time(self, points: ArrayLike) -> FloatArray:
        """Expiry time ``t_exp`` [s] of points (``inf`` outside the corridor)."""
        s, _ = self.sweep(points)
        return self.time_of_deadline_at(s)


def _reduce_first(s_out: FloatArray, l_out: FloatArray, idx: NDArray[np.int64],
                  s: FloatArray, lat: FloatArray) -> None:
    """Keep, per index, the smallest ``s`` (and its lateral offset)."""
    if idx.size == 0:
        return
    order = np.lexsort((s, idx))
    idx, s, lat = idx[order], s[order], lat[order]
    first = np.concatenate([[True], idx[1:] != idx[:-1]])
    idx, s, lat = idx[first], s[first], lat[first]
    better = s < s_out[idx]
    s_out[idx[better]] = s[better]
    l_out[idx[better]] = lat[better]
