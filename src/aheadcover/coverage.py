"""The one-call façade over plans and simulation: :func:`cover` and :func:`min_uav_speed`.

``route → corridor → planner → plan → simulator → result`` in one call each:

* :func:`cover` — plan at one UAV speed and simulate it over the corridor's cells;
* :func:`min_uav_speed` — the smallest UAV speed for full coverage, with the theory's bounds
  beside it (thesis ch. 3.4–3.5). The corridor is rasterised once; every trial speed re-plans
  (online planners time their segments by speed) and re-simulates. The search brackets the
  threshold between a failing and a succeeding speed and bisects (:func:`bisect_speed`) to a
  tolerance: it assumes success is monotone in speed, which holds for the planners here in
  every case we measured, and it records every evaluation so a user can see the curve.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

__all__ = ["MinSpeedResult", "bisect_speed", "cover", "min_uav_speed"]

from aheadcover.errors import ParameterError, check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.limits import MAX_BISECTION_STEPS, MIN_TOLERANCE_MPS
from aheadcover.plans.base import Planner, plans_by_speed
from aheadcover.plans.plan import Plan, TeamPlan
from aheadcover.simulation.raster import CorridorRaster, rasterize
from aheadcover.simulation.simulate import CoverageResult, simulate
from aheadcover.theory.known import known_route_speeds


@dataclass(frozen=True)
class MinSpeedResult:
    """Outcome of :func:`min_uav_speed`.

    ``min_uav_speed_mps`` is the smallest succeeding speed found (within
    ``tolerance_mps`` of the threshold), or ``None`` if even ``max_speed_mps`` fails.
    """

    min_uav_speed_mps: float | None
    coverage_fraction: float
    required_fraction: float
    tolerance_mps: float
    lower_bound_mps: float
    upper_bound_mps: float
    planner: str
    evaluations: tuple[tuple[float, float], ...] = field(default=())

    def summary(self) -> dict[str, Any]:
        """Every field as plain values (the evaluations as ``[speed, fraction]`` lists)."""
        return {
            "planner": self.planner,
            "min_uav_speed_mps": self.min_uav_speed_mps,
            "coverage_fraction": self.coverage_fraction,
            "required_fraction": self.required_fraction,
            "tolerance_mps": self.tolerance_mps,
            "lower_bound_mps": self.lower_bound_mps,
            "upper_bound_mps": self.upper_bound_mps,
            "evaluations": [list(e) for e in self.evaluations],
        }


def cover(corridor: Corridor, planner: Planner, uav_speed_mps: float, *,
          raster: CorridorRaster | None = None, cell_m: float = 1.0,
          orientation: str = "heading",
          progress: Callable[[float], None] | None = None) -> CoverageResult:
    """Plan ``corridor`` with ``planner`` at ``uav_speed_mps`` [m/s] and simulate the plan.

    The simulation finds which cells are seen before their deadline passes (on ``raster``,
    else ``rasterize(corridor, cell_m)``).
    """
    ras = raster if raster is not None else rasterize(corridor, cell_m)
    return simulate(planner.plan(corridor, uav_speed_mps), ras, orientation=orientation,
                    progress=progress)


def bisect_speed(ok: Callable[[float], bool], lo_mps: float, hi_mps: float,
                 tolerance_mps: float, max_steps: int = MAX_BISECTION_STEPS) -> float:
    """Smallest succeeding speed of a bracket: ``ok(lo_mps)`` fails, ``ok(hi_mps)`` succeeds.

    Halves the bracket until it is at most ``tolerance_mps`` wide, ``max_steps`` halvings
    have been made, or it is one floating-point step wide — so it always ends — and returns
    its upper end (a speed that succeeded). ``ok`` is assumed monotone in the speed.
    """
    lo, hi = lo_mps, hi_mps
    for _ in range(max_steps):
        if hi - lo <= tolerance_mps:
            break
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:  # the bracket is one floating-point step wide
            break
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


def min_uav_speed(
    planner: Planner,
    corridor: Corridor,
    raster: CorridorRaster | None = None,
    cell_m: float = 1.0,
    required_fraction: float = 0.995,
    tolerance_mps: float = 0.05,
    max_speed_mps: float | None = None,
    orientation: str = "heading",
    progress: Callable[[float], None] | None = None,
    plan_at: Callable[[float], Plan | TeamPlan] | None = None,
) -> MinSpeedResult:
    """Smallest UAV speed [m/s] at which ``planner`` covers ``required_fraction`` of the cells.

    Parameters
    ----------
    planner : Planner
    corridor : Corridor
    raster : CorridorRaster, optional
        Reused if given; else ``rasterize(corridor, cell_m)``.
    required_fraction : float
        Fraction of cells that must be seen in time, in ``(0, 1]``. The default 0.995 is
        the largest round threshold consistent with every row of the thesis's Table 3.2
        (whose "complete coverage" rows report 99.63–99.96 %); ``1.0`` demands every
        cell (see ``docs/thesis-notes.md``, ch. 3.5).
    tolerance_mps : float
        Bisection stops when the bracket is narrower than this [m/s]; at least
        :data:`aheadcover.limits.MIN_TOLERANCE_MPS`. The bisection also stops after
        :data:`~aheadcover.limits.MAX_BISECTION_STEPS` halvings or when the bracket cannot be
        halved in floating point, so it always ends.
    max_speed_mps : float, optional
        Give up above this speed; default 4× the sufficient bound ``2w/f·v_gv``.
    plan_at : callable, optional
        ``planner``'s plans over ``corridor`` by speed, if the caller has them already
        (:func:`~aheadcover.plans.base.plans_by_speed`: what does not depend on the speed is
        then planned once for several calls); default made here.
    """
    if not 0.0 < required_fraction <= 1.0:
        raise ParameterError(f"required fraction must be in (0, 1], got {required_fraction!r}")
    tol = check_positive("tolerance", tolerance_mps)
    if tol < MIN_TOLERANCE_MPS:
        raise ParameterError(f"tolerance must be >= {MIN_TOLERANCE_MPS:g} m/s, got {tol:g} "
                             "(finer than any speed a UAV holds)")
    # a team of n UAVs on n lanes: the bounds of one lane, w/n wide
    n_uavs = int(getattr(planner, "n_uavs", 1))
    bounds = known_route_speeds(corridor.width_m / n_uavs, corridor.footprint_m,
                                corridor.gv_speed_mps)
    vmax = max_speed_mps if max_speed_mps is not None else 4.0 * bounds["upper_bound_mps"]
    vmax = check_positive("max speed", vmax)
    ras = raster if raster is not None else rasterize(corridor, cell_m)
    evals: list[tuple[float, float]] = []
    # the geometry is planned once where it does not depend on the speed
    if plan_at is None:
        plan_at = plans_by_speed(planner, corridor)

    def ok(v: float) -> bool:
        frac = simulate(plan_at(v), ras, orientation=orientation).coverage_fraction
        evals.append((v, frac))
        if progress is not None:
            progress(min(0.99, len(evals) / 16))
        return frac >= required_fraction

    # bracket: hi succeeds, lo fails
    hi = min(vmax, 1.25 * bounds["upper_bound_mps"])
    while not ok(hi):
        if hi >= vmax:
            return MinSpeedResult(None, evals[-1][1], required_fraction, tol,
                                  bounds["lower_bound_mps"], bounds["upper_bound_mps"],
                                  planner.name, tuple(evals))
        hi = min(vmax, 2.0 * hi)
    lo = 0.5 * bounds["lower_bound_mps"]
    while ok(lo):
        hi, lo = lo, 0.5 * lo
        if lo < 1e-3:
            break
    hi = bisect_speed(ok, lo, hi, tol)
    frac = next(fr for v, fr in reversed(evals) if v == hi)
    if progress is not None:
        progress(1.0)
    return MinSpeedResult(hi, frac, required_fraction, tol, bounds["lower_bound_mps"],
                          bounds["upper_bound_mps"], planner.name, tuple(evals))
