"""Helpers shared by the tests (importable as ``helpers``: pyproject puts ``tests/`` on the path)."""

from __future__ import annotations

from aheadcover.coverage import min_uav_speed
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.base import plans_by_speed
from aheadcover.routes.generators import random_route
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate

#: The thesis's chapter-3 corridor parameters (Tables 3.1, 3.2).
THESIS = {"width_m": 400.0, "footprint_m": 100.0, "gv_speed_mps": 5.0}


def small_random_route(seed: int, width_m: float = 400.0, length_m: float = 900.0) -> Route:
    """A random route in the class P = {c <= 2/w}."""
    return random_route(seed, 2.0 / width_m, length_m, min_stretch_m=40.0, max_stretch_m=250.0,
                        lead_in_m=50.0)


def assert_fully_covered_at_own_minimum_speed(planner, route: Route, cell_m: float = 4.0) -> None:
    """Issue 3 target (c): every cell seen in time at 2w/f·v_gv and at the planner's own minimum
    speed for ``required_fraction = 1`` (no late and no never-seen cell)."""

    c = Corridor(route, **THESIS)
    ras = rasterize(c, cell_m)
    plan_at = plans_by_speed(planner, c)  # the trimmed family plans its geometry once
    fast_v = 2 * c.width_m / c.footprint_m * c.gv_speed_mps
    fast = simulate(plan_at(fast_v), ras).summary()
    assert fast["cells_unseen"] == 0 and fast["cells_expired"] == 0
    res = min_uav_speed(planner, c, ras, required_fraction=1.0, tolerance_mps=0.2,
                        plan_at=plan_at)
    assert res.min_uav_speed_mps is not None and res.min_uav_speed_mps <= fast_v
    at_min = simulate(plan_at(res.min_uav_speed_mps), ras).summary()
    assert at_min["cells_unseen"] == 0 and at_min["cells_expired"] == 0
    assert at_min["cells_covered"] == ras.n_cells
