"""The trimmed planner (issue 3): window discipline, coverage, and no worse than Conformal."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from aheadcover.coverage import min_uav_speed
from aheadcover.errors import ParameterError, SolverError
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.base import RouteWindow, info_time_s
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.refined import RefinedPlanner
from aheadcover.plans.trimmed import TrimmedPlanner, _TrimmedRun
from aheadcover.routes.generators import s_curve, spiral
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate
from helpers import assert_fully_covered_at_own_minimum_speed, small_random_route

W, F, V = 400.0, 100.0, 5.0


def _run_windowed(route: Route, planner: TrimmedPlanner, lookahead_m: float = 2 * F):
    c = Corridor(route, W, V, F)
    run = planner.start(c)
    win = RouteWindow(route, lookahead_m)
    out = []
    while True:
        new = run.update(win)
        assert win.max_queried_m <= win.known_m + 1e-9
        # a commitment claims no less information than its decision read
        assert all(cm.info_s >= win.max_queried_m - 1e-9 for cm in new)
        out.extend(new)
        if win.is_complete:
            break
        win.advance_to(win.known_m + run.step_m)
    return out


def test_plan_never_uses_route_beyond_window():
    """Two routes equal up to s*: every segment committed with info_s <= s* is identical."""
    common = [("straight", 200.0), ("arc", 210.0, 0.9)]
    a = Route.from_primitives([*common, ("arc", 250.0, -1.2), ("straight", 300.0)])
    b = Route.from_primitives([*common, ("straight", 50.0), ("arc", 220.0, 1.0)])
    s_star = 200.0 + 210.0 * 0.9
    plans = [_run_windowed(r, TrimmedPlanner()) for r in (a, b)]
    early = [[c for c in p if c.info_s <= s_star] for p in plans]
    assert len(early[0]) == len(early[1]) > 5
    for ca, cb in zip(*early, strict=True):
        assert ca.label == cb.label and ca.info_s == cb.info_s
        assert np.allclose(ca.segment.piece_ends(), cb.segment.piece_ends())
    # and the plans do differ once the routes do
    late = [[c for c in p if c.info_s > s_star] for p in plans]
    assert late[0] and late[1]


def test_segments_start_only_after_their_information_exists(curvy_route):
    c = Corridor(curvy_route, W, V, F)
    pl = TrimmedPlanner(lookahead_m=F)
    plan = pl.plan(c, 200.0)  # fast UAV must wait for the window
    assert plan.wait_s > 0
    com = _run_windowed(curvy_route, TrimmedPlanner(), lookahead_m=F)
    starts, k = [], 0
    for cm in com:
        starts.append(plan.start_time_s[k])
        k += cm.segment.n_pieces
    need = info_time_s(c, np.maximum.accumulate([cm.info_s for cm in com]), F)
    assert np.all(np.array(starts) >= need - 1e-9)


def test_traversals_lie_on_route_normals_and_trim_on_tight_curves():
    route = s_curve(200.0, length_m=900.0, lead_in_m=100.0)
    com = _run_windowed(route, TrimmedPlanner())
    trav = [c for c in com if c.label == "traversal"]
    p, t, _n = route.frame(np.array([c.route_s for c in trav]))
    lengths = []
    for c, pk, tk in zip(trav, p, t, strict=True):
        a, b = c.segment.position(0.0), c.segment.position(c.segment.total_length)
        assert abs(np.dot(b - a, tk)) < 1e-6          # normal to the route
        assert abs(np.dot(a - pk, tk)) < 1e-6          # through the route point
        lengths.append(c.segment.total_length)
    lengths = np.array(lengths)
    overshoot = F**2 / (32 * W)  # the default: edge ends 0.78 m beyond ±(w − f)/2
    assert np.all(lengths <= W - F + 2 * overshoot + 1e-6)
    assert np.any(np.isclose(lengths, W - F + 2 * overshoot))
    assert np.count_nonzero(lengths < W - F - 1.0) >= 3  # trimmed ones on the radius-w/2 arcs
    s = np.array([c.route_s for c in trav])
    assert np.all(np.diff(s) > 0)
    assert all(c.info_s >= c.route_s for c in trav)


def test_trim_step_and_overshoot_are_checked():
    with pytest.raises(ParameterError):
        TrimmedPlanner(trim_step_m=0.0)
    c = Corridor(Route.straight(500.0), W, V, F)
    for bad in (-1.0, F / 2):
        with pytest.raises(ParameterError):
            TrimmedPlanner(overshoot_m=bad).start(c)


def test_without_trimming_straight_route_is_a_shifted_lawn_mower():
    """Straight: traversals every f, the first at f/2 (its swath reaches P(0)), none beyond."""
    route = Route.straight(1000.0)
    com = _run_windowed(route, TrimmedPlanner())
    s = np.array([c.route_s for c in com if c.label == "traversal"])
    assert s[0] == pytest.approx(F / 2, abs=1e-6)
    assert np.allclose(np.diff(s), F, atol=1e-6)
    assert s[-1] == pytest.approx(1000.0 - F / 2, abs=1e-6)


def test_edge_gaps_at_inflections_are_closed():
    """The defect of the first version: cells past w/2 of the old swath at an inflection.

    On the radius-w/2 S-curve Conformal (and the old edge test) leaves edge cells that no
    footprint ever contains, right after each inflection; the sampled coverage test closes them.
    """
    route = s_curve(200.0, length_m=900.0, lead_in_m=100.0)
    c = Corridor(route, W, V, F)
    ras = rasterize(c, 2.0)
    fast = 2 * W / F * V
    conf = simulate(ConformalPlanner().plan(c, fast), ras).summary()
    trim = simulate(TrimmedPlanner().plan(c, fast), ras).summary()
    assert conf["cells_unseen"] > 0          # the gap the test is about exists
    assert trim["cells_unseen"] == 0 and trim["cells_expired"] == 0


_COARSE_ROUTES = {
    "straight": Route.straight(800.0),
    "r200": s_curve(200.0, length_m=900.0, lead_in_m=100.0),
    "r400": s_curve(400.0, length_m=900.0, lead_in_m=100.0),
    "r600": s_curve(600.0, length_m=900.0, lead_in_m=100.0),
    "r800": s_curve(800.0, length_m=900.0, lead_in_m=100.0),
    "r1000": s_curve(1000.0, length_m=900.0, lead_in_m=100.0),
    "random7": small_random_route(7),
    "spiral": spiral(600.0, W / 2, length_m=900.0),
}
#: Run by default; the rest (about 15–60 s each on a loaded machine) are marked slow.
_FAST = ("straight",)


@pytest.mark.parametrize("name", [
    *(pytest.param(n) for n in _FAST),
    *(pytest.param(n, marks=pytest.mark.slow) for n in _COARSE_ROUTES if n not in _FAST),
])
def test_needs_no_more_speed_than_conformal(name):
    """Target (a) on 900 m versions of every Table 3.2 route type (4 m cells, 0.1 m/s), for the
    trimmed and the refined planner.

    ``random7`` is the case that failed before the frontier knew the inner-edge reach
    (:meth:`TrimmedPlanner._reach_m`): 27.1 against Conformal's 26.2 m/s.
    """
    route = _COARSE_ROUTES[name]
    c = Corridor(route, W, V, F)
    ras = rasterize(c, 4.0)
    conf = min_uav_speed(ConformalPlanner(), c, ras, tolerance_mps=0.1)
    trim = min_uav_speed(TrimmedPlanner(), c, ras, tolerance_mps=0.1)
    assert trim.min_uav_speed_mps <= conf.min_uav_speed_mps + 0.1
    assert TrimmedPlanner().plan(c, 30.0).distance_m <= ConformalPlanner().plan(c, 30.0).distance_m
    # the refined planner (issue 3 b) only shortens the trimmed plan
    ref = min_uav_speed(RefinedPlanner(), c, ras, tolerance_mps=0.1)
    assert ref.min_uav_speed_mps <= conf.min_uav_speed_mps + 0.1


@settings(max_examples=3)
@given(st.integers(0, 100_000))
@example(310)  # an inner-edge bulge gap the rim relaxation opened before the edge rule saw it
def test_random_routes_fully_covered_at_own_minimum_speed(seed):
    """Target (c): every cell of a random route in ℙ is seen in time at the planner's own
    minimum speed for ``required_fraction = 1`` (no late and no never-seen cell), and no cell
    is missed at 2w/f·v_gv either."""
    assert_fully_covered_at_own_minimum_speed(TrimmedPlanner(), small_random_route(seed, length_m=700.0))


def test_rim_transits_replace_the_outer_corner_rule():
    """On the radius-w/2 S-curve the planner flies the outer rim as transits between teeth.

    The transit's strip (f/2 either side of it) covers the band's edge part, so the corner
    rule there is taken at the strip's inner boundary: the traversals may be spaced by the
    corridor at lateral ``w/2 − f`` instead of the edge. Without that rule the plan was
    12 714 m on the 2 km r200 and needed 30.55 m/s; with it 10 930 m and 25.4 m/s (trim step
    f/4; 10 346 m and 24.8 m/s with the default f/6). Here: the
    plan flies long edge transits, is at least 10 % shorter than Conformal's, and every cell
    is still seen in time.
    """
    route = s_curve(200.0, length_m=700.0, lead_in_m=50.0)
    c = Corridor(route, W, V, F)
    pl = TrimmedPlanner()
    plan = pl.plan(c, 2 * W / F * V)
    rim = [cm.segment.total_length for cm in pl.commitments(c)
           if cm.label == "transit" and cm.segment.total_length > 1.1 * F]
    assert len(rim) >= 3
    assert plan.distance_m <= 0.9 * ConformalPlanner().plan(c, 2 * W / F * V).distance_m
    res = simulate(plan, rasterize(c, 2.0)).summary()
    assert res["cells_unseen"] == 0 and res["cells_expired"] == 0


class _StrictFinish(TrimmedPlanner):
    """A finish test stricter than the final traversal's own (edge points checked across the
    swath rectangle too): the variant that once made planning commit the same final
    traversal forever on ``random7``."""

    def _finished(self, window, end_m):
        if not super()._finished(window, end_m):
            return False
        h = 0.5 * self._w
        for band in self._bands:
            pj, tj, nj = window.frame(np.array([band.s_m]))
            for edge in (-h, h):
                if abs(edge - (band.lo_m if edge < 0 else band.hi_m)) > 1e-9 * self._w:
                    continue
                sig = band.s_m + np.linspace(0.0, 1.0, 13)[1:] * (end_m - band.s_m)
                pe, _te, ne = window.frame(sig)
                out = self._outside_rect(pe + edge * ne, pj[0], tj[0], nj[0], band.rect_lo_m,
                                         band.rect_hi_m)
                if out.max() > 0.0:
                    return False
        return True


def test_planning_ends_even_when_the_finish_tests_disagree():
    c = Corridor(small_random_route(7), W, V, F)
    strict = _StrictFinish().plan(c, 30.0)
    plain = TrimmedPlanner().plan(c, 30.0)
    assert strict.labels == plain.labels  # ended with the same final traversal
    assert strict.distance_m == pytest.approx(plain.distance_m)


def test_a_planner_that_cannot_advance_says_so(monkeypatch):
    """The no-progress guard: a position search that never gets past the last traversal
    raises a clear SolverError instead of planning forever."""
    def stuck(self, window, e, s_from, s_to, edge_lat):
        return s_from + 1e-9, False

    monkeypatch.setattr(_TrimmedRun, "_max_valid_s", stuck)  # the search of one plan
    c = Corridor(Route.straight(600.0), W, V, F)
    with pytest.raises(SolverError, match="no progress at route position"):
        TrimmedPlanner().plan(c, 30.0)


@pytest.mark.parametrize("seed", [2, 5, 13])
def test_leaving_out_candidates_by_their_score_bound_changes_no_plan(monkeypatch, seed):
    """The planner refines only candidates whose score bound could beat the best refined one
    (issue 21): the plan must be the one of refining every candidate, on random routes in ℙ
    (and on a spiral, where the curvature changes inside many brackets)."""
    import aheadcover.plans.trimmed as T

    route = small_random_route(seed, length_m=500.0) if seed != 13 else spiral(200.0, 1000.0, 600.0)
    c = Corridor(route, W, V, F)
    fast = TrimmedPlanner().plan(c, 30.0)
    monkeypatch.setattr(T, "_PRUNE", False)
    full = TrimmedPlanner().plan(c, 30.0)
    assert fast.labels == full.labels
    np.testing.assert_array_equal(fast.path.length, full.path.length)
    np.testing.assert_array_equal(fast.path.x0, full.path.x0)
    np.testing.assert_array_equal(fast.start_time_s, full.start_time_s)
