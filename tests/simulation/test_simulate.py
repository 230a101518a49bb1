import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.lawnmower import LawnmowerPlanner
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate
from helpers import small_random_route
from reference import random_plan, reference_cover_times

W, F, V = 400.0, 100.0, 5.0


@settings(max_examples=8)
@given(st.integers(0, 100_000), st.sampled_from(["heading", "north"]))
def test_fast_simulator_matches_reference_cell_by_cell(seed, orientation):
    """Sandwich: t_fast(f + δ) <= t_ref(f) <= t_fast(f - δ) + dt, for every cell.

    The reference samples the plan every 0.04 m of flight; tangential contacts
    (a cell touching the footprint's edge for an instant) can escape any sampling,
    hence the small margin δ on the footprint.
    """
    rng = np.random.default_rng(seed)
    speed = 10.0
    plan = random_plan(rng, speed)
    route = Route.straight(1400.0, start=(-700.0, 0.0, 0.0))  # a 1400 m square of cells
    ras = rasterize(Corridor(route, 1400.0, V, 30.0), 3.0)
    f, delta = 30.0, 0.05
    # the reference only needs the cells near the plan; elsewhere the fast one must say "never"
    from scipy.spatial import cKDTree

    d, _ = cKDTree(plan.sample(2.0)[:, 1:3]).query(np.stack([ras.x, ras.y], -1))
    keep = d < f
    far = simulate(plan, ras, f + delta, orientation).cover_time_s[d > f + 1]
    assert np.all(np.isinf(far))
    x, y = ras.x[keep], ras.y[keep]
    dt = 0.04 / speed
    t_ref = reference_cover_times(plan, x, y, f, orientation, dt_s=dt)
    hi = simulate(plan, ras, f - delta, orientation).cover_time_s[keep]
    lo = simulate(plan, ras, f + delta, orientation).cover_time_s[keep]
    exact = simulate(plan, ras, f, orientation).cover_time_s[keep]
    assert np.all(lo <= t_ref + 1e-9)
    assert np.all(t_ref <= hi + dt + 1e-9)
    assert np.all(lo <= exact) and np.all(exact <= hi)
    assert np.isfinite(exact).sum() > 300  # the case is not vacuous


def test_straight_conformal_at_w_over_f_misses_the_analytic_area(straight_corridor):
    """At exactly w/f·v_gv the lead stays f: each traversal's far end is late on a triangle of
    area (f/2)^2/2 = 1250 m² (derivation in docs/thesis-notes.md, ch. 3.4)."""
    ras = rasterize(straight_corridor, 1.0)
    res = simulate(ConformalPlanner().plan(straight_corridor, 20.0), ras)
    s = res.summary()
    assert s["cells_unseen"] == 0
    assert s["cells_expired"] == pytest.approx(20 * 1250, rel=0.01)


def test_below_the_lower_bound_fails_on_straight(straight_corridor):
    ras = rasterize(straight_corridor, 2.0)
    for planner in (ConformalPlanner(), LawnmowerPlanner()):
        frac = simulate(planner.plan(straight_corridor, 0.9 * 20.0), ras).coverage_fraction
        assert frac < 0.97, planner.name


@settings(max_examples=10)
@given(st.integers(0, 100_000))
def test_theorem_3_4_4_conformal_at_2w_over_f_covers_random_routes(seed):
    """Theorem 3.4.4 as a property: at 2w/f·v_gv Conformal sees >= 99.95 % of cells in time.

    The tolerance is for corridor-edge cells at curvature changes, which Algorithm 1's
    endpoint spacing does not reach at any speed (docs/thesis-notes.md, ch. 3.3); no cell
    may be *late*.
    """
    route = small_random_route(seed)
    c = Corridor(route, W, V, F)
    res = simulate(ConformalPlanner().plan(c, 2 * W / F * V), rasterize(c, 2.0))
    s = res.summary()
    assert s["cells_expired"] == 0
    assert res.coverage_fraction >= 0.9995


def test_lawnmower_covers_the_straight_corridor(straight_corridor):
    ras = rasterize(straight_corridor, 2.0)
    res = simulate(LawnmowerPlanner().plan(straight_corridor, 21.0), ras)
    assert res.coverage_fraction == 1.0
    assert res.plan.distance_m == pytest.approx(20 * 300 + 19 * 100 + 0, rel=0.02)


def test_result_accounting(curvy_route):
    c = Corridor(curvy_route, W, V, F)
    res = simulate(ConformalPlanner().plan(c, 25.0), rasterize(c, 4.0))
    s = res.summary()
    assert s["cells_covered"] + s["cells_expired"] + s["cells_unseen"] == s["cells_total"]
    assert s["coverage_fraction"] == pytest.approx(s["cells_covered"] / s["cells_total"])
    assert s["uav_distance_m"] == pytest.approx(res.plan.distance_m)
