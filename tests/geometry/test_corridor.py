import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.simulation.raster import rasterize
from helpers import small_random_route
from reference import reference_sweep


def test_straight_expiry_is_analytic(straight_corridor):
    c = straight_corridor
    pts = np.array([[0.0, 0.0], [100.0, 199.0], [1999.0, -150.0], [50.0, 201.0], [-1.0, 0.0]])
    t = c.expiry_time(pts)
    d = c.delay_s
    assert t[:3] == pytest.approx([d, d + 20.0, d + 1999 / 5])
    assert np.isinf(t[3]) and np.isinf(t[4])
    assert c.delay_s == pytest.approx(100 / 5)  # Δt = f / v_gv (ch. 3.2)


def test_deadline_motion(straight_corridor):
    c = straight_corridor
    assert c.deadline_s([0.0, 20.0, 30.0, 1e6]) == pytest.approx([0, 0, 50, 2000])
    seg = c.deadline(30.0)
    assert seg == pytest.approx(np.array([[50, 200], [50, -200]]))
    assert c.gv_s(30.0) == pytest.approx(50 - c.d_map_m)


@settings(max_examples=8)
@given(st.integers(0, 10_000))
def test_sweep_matches_brute_force(seed):
    route = small_random_route(seed, length_m=300.0)
    c = Corridor(route, 400.0, 5.0, 100.0)
    rng = np.random.default_rng(seed)
    lo = route.sample(5.0).min(0) - 230
    hi = route.sample(5.0).max(0) + 230
    pts = rng.uniform(lo, hi, size=(400, 2))
    s_fast, _ = c.sweep(pts)
    s_ref = reference_sweep(route, 400.0, pts[:, 0], pts[:, 1], ds_m=0.02)
    inside = np.isfinite(s_ref)
    assert np.array_equal(np.isfinite(s_fast), inside) or np.sum(
        np.isfinite(s_fast) != inside) <= 2  # points within 1e-2 m of the edge may differ
    both = inside & np.isfinite(s_fast)
    # the reference is quantised (0.02 m steps, wider windows where normals converge)
    assert np.max(np.abs(s_fast[both] - s_ref[both])) < 0.1
    # and the fast answer is exact: the point lies on the normal at s_fast
    p, t, n = route.frame(s_fast[both])
    d = pts[both] - p
    assert np.max(np.abs(np.sum(d * t, -1))) < 1e-6
    assert np.max(np.abs(np.sum(d * n, -1))) <= 200.0 + 1e-6


@pytest.mark.parametrize("prims", [
    [("straight", 800.0)],
    [("straight", 100.0), ("arc", 200.0, np.pi / 2), ("arc", 200.0, -np.pi / 2)],
    [("arc", 500.0, 1.2), ("arc", 300.0, -0.8), ("straight", 100.0)],
])
def test_corridor_area_is_length_times_width(prims):
    """Lemma 3.4.3: a corridor in P has the area of the straight corridor of the same length."""
    route = Route.from_primitives(prims)
    ras = rasterize(Corridor(route, 400.0, 5.0, 100.0), 1.0)
    assert ras.n_cells * ras.cell_area_m2 == pytest.approx(route.length_m * 400.0, rel=2e-3)


def test_inside_of_curve_first_sweep_counts():
    """Beyond the centre of a tight curve (outside P) a point is swept twice: the first counts."""
    route = Route.from_primitives([("straight", 100.0), ("arc", 100.0, np.pi), ("straight", 300.0)])
    c = Corridor(route, 400.0, 5.0, 100.0)
    # the arc's centre is (100, 100); a point beyond it, on the far side from the route
    p = np.array([[100.0, 150.0]])
    s, lat = c.sweep(p)
    s_ref = reference_sweep(route, 400.0, p[:, 0], p[:, 1], ds_m=0.005)
    assert s[0] == pytest.approx(s_ref[0], abs=0.02)
    # it is first swept by the normal at s = 100 (start of the arc), lateral 150
    assert s[0] == pytest.approx(100.0, abs=0.02) and lat[0] == pytest.approx(150.0, abs=0.02)


def test_a_footprint_too_small_for_the_route_is_refused_with_the_reason():
    """A millimetre footprint on a 500 m route once made ``cover``/``min-speed`` run for ever
    (found by the long CLI fuzz); the corridor now says why it cannot be planned."""
    from aheadcover.errors import ParameterError
    from aheadcover.geometry.corridor import MAX_SWEEPS

    route = Route.straight(500.0)
    with pytest.raises(ParameterError, match=r"footprint 0\.001 m is too small for a 500 m route"):
        Corridor(route, 100.0, 5.0, 0.001)
    with pytest.raises(ParameterError, match="traversals"):
        Corridor(route, 100.0, 5.0, 1e-300)
    ok = Corridor(route, 100.0, 5.0, 500.0 / MAX_SWEEPS)  # the limit itself is accepted
    assert ok.footprint_m == pytest.approx(0.025)
    with pytest.raises(ParameterError, match="at most 20000"):
        Corridor(route, 100.0, 5.0, 0.99 * 500.0 / MAX_SWEEPS)
