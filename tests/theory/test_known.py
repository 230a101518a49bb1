import numpy as np
import pytest

from aheadcover.errors import ParameterError
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.base import RouteWindow
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.theory import bounds as b

W, F = 400.0, 100.0


def test_straight_and_sufficient_ratios():
    assert b.straight_ratio(W, F) == 4.0 == b.lawnmower_period_ratio(W, F)
    assert b.sufficient_ratio(W, F) == 8.0
    with pytest.raises(ParameterError, match="footprint_m"):
        b.straight_ratio(100.0, 100.0)


@pytest.mark.parametrize("r", [200.0, 300.0, 600.0])
def test_3_5_and_3_6_against_the_planner_on_an_arc(r):
    """Conformal's traversal spacing and per-period UAV distance on an arc of radius r."""
    route = Route.from_primitives([("arc", r, 1500.0 / r)])
    c = Corridor(route, W, 5.0, F)
    pl = ConformalPlanner()
    com = pl.start(c).update(RouteWindow(route, route.length_m))
    s = np.array([cm.info_s for cm in com if cm.label == "traversal"])[:-1]
    gaps = np.diff(s)
    # the planner spaces chords of f at the outer edge; (3.5) spaces arcs of f: 2·asin(x) vs 2x
    R = r + W / 2
    assert np.allclose(gaps, 2 * r * np.arcsin(F / (2 * R)), rtol=1e-6)
    assert np.allclose(gaps, b.worst_case_gv_distance(W, F, r), rtol=0.003)
    transits = np.array([cm.segment.total_length for cm in com if cm.label == "transit"])[:-1]
    theta = gaps[0] / r
    outer, inner = (r + (W - F) / 2) * theta, (r - (W - F) / 2) * theta
    assert set(np.round(transits, 6)) == {round(outer, 6), round(inner, 6)}
    # (3.6): traversal + outer transit; the thesis bounds it by w
    assert (W - F) + outer == pytest.approx(b.worst_case_uav_distance(W, F, r), rel=0.003)
    assert b.worst_case_uav_distance(W, F, r) <= W + 1e-9


def test_3_7_exact_value_and_bound():
    assert b.worst_case_ratio(W, F) == pytest.approx(2 * W / F - F / W)
    assert b.worst_case_ratio(W, F) <= b.sufficient_ratio(W, F)
    rs = np.linspace(W / 2, 5000, 50)
    ratios = [b.worst_case_ratio(W, F, r) for r in rs]
    assert np.all(np.diff(ratios) < 0)  # maximal at r = w/2 ("minimized when r = w/2")


def test_3_9_near_worst_single_curve():
    assert b.single_curve_ratio(W, F) == pytest.approx(2 * W / F - 1)
    assert b.single_curve_ratio(W, F, 10 * W) < b.single_curve_ratio(W, F)


def test_radius_outside_P_is_refused():
    with pytest.raises(ParameterError, match="radius_m"):
        b.worst_case_gv_distance(W, F, 150.0)


def test_6_1_1_effective_footprint_and_its_cost_in_speed():
    from aheadcover.coverage import min_uav_speed

    assert b.effective_footprint(100.0, 10.0) == pytest.approx(90.0)
    with pytest.raises(ParameterError, match="tracking error"):
        b.effective_footprint(100.0, 100.0)
    route = Route.straight(2000.0)
    speeds = {}
    for d_err in (0.0, 20.0):
        f = b.effective_footprint(F, d_err)
        c = Corridor(route, W, 5.0, f, startup_delay_s=F / 5.0)
        speeds[d_err] = min_uav_speed(ConformalPlanner(), c, cell_m=4.0,
                                      tolerance_mps=0.05).min_uav_speed_mps
    # the speed needed grows like 1/f_eff (bounds (3.3)/(3.8) with f_eff): 100/80 = 1.25
    assert speeds[20.0] / speeds[0.0] == pytest.approx(F / (F - 20.0), rel=0.03)
