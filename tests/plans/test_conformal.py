import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aheadcover.errors import ParameterError, WindowError
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.base import RouteWindow, collect_commitments, info_time_s
from aheadcover.plans.conformal import ConformalPlanner
from helpers import small_random_route

W, F, V = 400.0, 100.0, 5.0


def _commitments(route: Route, planner: ConformalPlanner | None = None, w: float = W,
                 f: float = F):
    pl = planner or ConformalPlanner()
    c = Corridor(route, w, V, f)
    return pl.start(c).update(RouteWindow(route, route.length_m))


@settings(max_examples=15)
@given(st.integers(0, 100_000))
def test_algorithm1_invariants(seed):
    route = small_random_route(seed)
    com = _commitments(route)
    trav = [c for c in com if c.label == "traversal"]
    s = np.array([c.info_s for c in trav])
    assert s[0] == 0.0 and s[-1] == pytest.approx(route.length_m)
    assert np.all(np.diff(s) > 0)
    p, t, n = route.frame(s)
    # each traversal is normal to the route, centred on it, of length w - f
    for c, pk, tk in zip(trav, p, t, strict=True):
        a, b = c.segment.position(0.0), c.segment.position(c.segment.total_length)
        assert c.segment.total_length == pytest.approx(W - F)
        assert abs(np.dot(b - a, tk)) < 1e-6
        assert np.allclose(0.5 * (a + b), pk, atol=1e-6)
    # endpoint spacing at the corridor edge: <= f on both sides, = f on one (not the last)
    left = p + W / 2 * n
    right = p - W / 2 * n
    dl = np.hypot(*np.diff(left, axis=0).T)
    dr = np.hypot(*np.diff(right, axis=0).T)
    assert np.all(dl <= F + 1e-6) and np.all(dr <= F + 1e-6)
    assert np.allclose(np.maximum(dl, dr)[:-1], F, atol=1e-6)
    # transits follow the corridor edge at ±(w-f)/2 and alternate sides
    transits = [c for c in com if c.label == "transit"]
    sides = []
    for c in transits:
        q = c.segment.position(np.linspace(0, c.segment.total_length, 9))
        _sq, lat = Corridor(route, W, V, F).sweep(q)
        assert np.allclose(np.abs(lat), (W - F) / 2, atol=1e-5)
        sides.append(np.sign(lat.mean()))
    assert np.all(np.array(sides[1:]) == -np.array(sides[:-1]))
    # first traversal starts on the left (the thesis's simulations)
    a = trav[0].segment.position(0.0)
    assert np.dot(a - p[0], n[0]) > 0


def test_plan_never_uses_route_beyond_window():
    """Two routes equal up to s*: every segment committed with info_s <= s* is identical."""
    common = [("straight", 200.0), ("arc", 300.0, 0.8)]
    a = Route.from_primitives([*common, ("arc", 250.0, -1.2), ("straight", 300.0)])
    b = Route.from_primitives([*common, ("straight", 50.0), ("arc", 220.0, 1.0)])
    s_star = 200.0 + 300.0 * 0.8
    plans = []
    for route in (a, b):
        pl = ConformalPlanner()
        c = Corridor(route, W, V, F)
        run = pl.start(c)
        win = RouteWindow(route, 2 * F)
        out = []
        while True:
            out.extend(run.update(win))
            assert win.max_queried_m <= win.known_m + 1e-9
            if win.is_complete:
                break
            win.advance_to(win.known_m + run.step_m)
        plans.append(out)
    early = [[c for c in p if c.info_s <= s_star] for p in plans]
    assert len(early[0]) == len(early[1]) > 5
    for ca, cb in zip(*early, strict=True):
        assert ca.label == cb.label and ca.info_s == cb.info_s
        assert np.allclose(ca.segment.piece_ends(), cb.segment.piece_ends())


def test_segments_start_only_after_their_information_exists(curvy_route):
    c = Corridor(curvy_route, W, V, F)
    plan = ConformalPlanner(lookahead_m=F).plan(c, 200.0)  # fast UAV must wait for the window
    assert plan.wait_s > 0
    pl = ConformalPlanner(lookahead_m=F)
    com = pl.start(c).update(RouteWindow(curvy_route, curvy_route.length_m))
    starts = []
    k = 0
    for cm in com:
        starts.append(plan.start_time_s[k])
        k += cm.segment.n_pieces
    need = info_time_s(c, np.maximum.accumulate([cm.info_s for cm in com]), F)
    assert np.all(np.array(starts) >= need - 1e-9)


def test_window_refuses_the_future(curvy_route):
    class Cheater:
        step_m = 10.0

        def update(self, window):
            window.position(window.known_m + 5.0)
            return []

    with pytest.raises(WindowError):
        collect_commitments(Cheater(), Corridor(curvy_route, W, V, F), 100.0)


def test_footprint_wider_than_corridor_follows_route(curvy_route):
    c = Corridor(curvy_route, 80.0, V, 100.0)
    plan = ConformalPlanner().plan(c, 5.0)
    assert set(plan.labels) == {"route"}
    assert plan.distance_m == pytest.approx(curvy_route.length_m)


def test_options_are_checked():
    with pytest.raises(ParameterError, match="must be one of"):
        ConformalPlanner(start_side="up")
    with pytest.raises(ParameterError):
        ConformalPlanner(spacing_at="middle")


def test_literal_spacing_reading_leaves_outer_gaps():
    """Spacing measured at the flown ends ±(w-f)/2 opens gaps at the outer corridor edge."""
    from aheadcover.simulation.raster import rasterize
    from aheadcover.simulation.simulate import simulate

    route = Route.from_primitives([("straight", 50.0), ("arc", 250.0, 1.5), ("straight", 50.0)])
    c = Corridor(route, W, V, F)
    ras = rasterize(c, 2.0)
    edge = simulate(ConformalPlanner(spacing_at="edge").plan(c, 200.0), ras)
    literal = simulate(ConformalPlanner(spacing_at="traversal-end").plan(c, 200.0), ras)
    assert literal.summary()["cells_unseen"] > 20 * max(1, edge.summary()["cells_unseen"])


def test_lanes_cover_the_corridor_and_a_team_needs_less_speed():
    """6.2.1: k UAVs on k equal lanes; each lane is Algorithm 1 on a narrower corridor."""
    from aheadcover.coverage import min_uav_speed
    from aheadcover.plans.conformal import TeamPlanner, lane_planners
    from aheadcover.simulation.raster import rasterize
    from aheadcover.simulation.simulate import simulate

    planners = lane_planners(W, 2)
    assert [p.band for p in planners] == [(-200.0, 0.0), (0.0, 200.0)]
    route = Route.straight(2000.0)
    c = Corridor(route, W, V, F)
    ras = rasterize(c, 4.0)
    team = TeamPlanner(2).plan(c, 40.0)
    res = simulate(team, ras)
    assert res.summary()["uavs"] == 2 and res.coverage_fraction == 1.0
    # each lane's traversals stay in its lane
    for plan, (a, b) in zip(team.plans, [(-200, 0), (0, 200)], strict=True):
        y = plan.sample(5.0)[:, 2]
        assert y.min() >= a + F / 2 - 1e-6 and y.max() <= b - F / 2 + 1e-6
    one = min_uav_speed(ConformalPlanner(), c, ras).min_uav_speed_mps
    two = min_uav_speed(TeamPlanner(2), c, ras).min_uav_speed_mps
    assert two == pytest.approx(one / 2, rel=0.1)  # a lane of w/2 needs (w/2)/f·v_gv


def test_band_must_fit_the_corridor(curvy_route):
    with pytest.raises(ParameterError, match="band"):
        ConformalPlanner(band=(50.0, -50.0))
    with pytest.raises(ParameterError, match="leaves the corridor"):
        ConformalPlanner(band=(0.0, 300.0)).plan(Corridor(curvy_route, W, V, F), 30.0)


def test_the_literal_window_makes_the_sufficient_bound_binding_on_a_straight_route():
    """With the route known only f beyond the deadline (the thesis's literal window, 3.2), full
    coverage of the straight corridor needs about 2w/f·v_gv (Thm 3.4.4's sufficient bound; the
    far end of each swath expires before the transit and traversal are flown): 90 % of it
    leaves cells expired, all of it sees every cell. The project's window 2f gets there at
    60 % (docs/thesis-notes.md, "Table 3.2 with the literal window")."""
    from aheadcover.coverage import cover
    from aheadcover.routes.generators import thesis_route
    from aheadcover.simulation.raster import rasterize

    c = Corridor(thesis_route("straight"), 400.0, 5.0, 100.0)
    ras = rasterize(c, 4.0)
    v_suf = 2 * 400.0 / 100.0 * 5.0
    literal = ConformalPlanner(lookahead_m=c.footprint_m)
    short = cover(c, literal, 0.9 * v_suf, raster=ras)
    assert short.summary()["cells_expired"] > 20 and short.coverage_fraction < 0.9995
    assert cover(c, literal, v_suf, raster=ras).coverage_fraction == 1.0
    assert cover(c, ConformalPlanner(), 0.6 * v_suf, raster=ras).coverage_fraction == 1.0
