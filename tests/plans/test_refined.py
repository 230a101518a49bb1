"""The refined planner (issue 3 b): window discipline, nothing the trimmed plan sees is lost."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aheadcover.coverage import min_uav_speed
from aheadcover.errors import ParameterError
from aheadcover.experiments.chapter3_planners import planner_corridor
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.base import info_time_s
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.refined import RefinedPlanner, schedule, seen_times
from aheadcover.plans.trimmed import TrimmedPlanner
from aheadcover.routes.generators import s_curve
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate
from helpers import assert_fully_covered_at_own_minimum_speed, small_random_route

W, F, V = 400.0, 100.0, 5.0
ARC = ("arc", W / 2, np.pi / 2)
ARC_R = ("arc", W / 2, -np.pi / 2)


def _seen(plan, ras):
    return simulate(plan, ras).covered


def _cross(u, v):
    return float(u[0] * v[1] - u[1] * v[0])


@pytest.fixture(scope="module")
def scurve():
    """The radius-w/2 S-curve, one refined planner and its trimmed commitments (computed once
    for the module: they do not depend on the speed)."""
    c = Corridor(s_curve(W / 2, length_m=1400.0, lead_in_m=100.0), W, V, F)
    ref = RefinedPlanner()
    return c, ref, ref.trimmed.commitments(c)


def test_parameters_are_checked():
    for kw in ({"sample_m": 0.0}, {"cut_step_m": -1.0}, {"time_margin_s": -0.1},
               {"debt_weight": -1.0}):
        with pytest.raises(ParameterError):
            RefinedPlanner(**kw)
    c = Corridor(Route.straight(300.0), W, V, F)
    with pytest.raises(ParameterError):
        RefinedPlanner().plan(c, 0.0)


def test_seen_times_match_the_simulator_on_its_own_cells():
    """The coverage test's footprint times equal the simulator's, cell by cell."""
    c = Corridor(s_curve(W / 2, length_m=500.0, lead_in_m=100.0), W, V, F)
    pl = TrimmedPlanner()
    plan = pl.plan(c, 30.0)
    com = pl.commitments(c)
    segs = [m.segment for m in com]
    starts, _, _ = schedule(segs, [m.info_s for m in com], c, 30.0, pl.default_lookahead_m(c))
    ras = rasterize(c, 4.0)
    t = seen_times(ras.x, ras.y, segs, range(len(segs)), starts, 30.0, 0.5 * F)
    res = simulate(plan, ras)
    seen = np.isfinite(t)
    assert np.array_equal(seen, np.isfinite(res.cover_time_s))
    assert np.allclose(t[seen], res.cover_time_s[seen], atol=1e-6)


def test_cuts_lose_nothing_the_trimmed_plan_sees(scurve):
    """On the radius-w/2 S-curve: at every speed the refined plan is no longer, never waits
    more, and sees in time every cell the trimmed plan sees in time (2 m cells)."""
    c, ref, base = scurve
    ras = rasterize(c, 2.0)
    trim_at = ref.trimmed.plans_by_speed(c, commitments=base)
    ref_at = ref.plans_by_speed(c, base=base)
    total_cuts = 0
    for v in (22.0, 24.0, 27.0, 40.0):
        pt, pr = trim_at(v), ref_at(v)
        cuts = pr.info["cuts"]
        assert pr.distance_m <= pt.distance_m + 1e-9
        assert pr.wait_s <= pt.wait_s + 1e-9
        assert pr.distance_m == pytest.approx(pt.distance_m - sum(k.saved_m for k in cuts))
        st_, sr = _seen(pt, ras), _seen(pr, ras)
        assert not np.any(st_ & ~sr), f"{np.count_nonzero(st_ & ~sr)} cells lost at {v} m/s"
        total_cuts += len(cuts)
    assert total_cuts >= 3


def tight_route(seed: int, length_m: float = 1100.0) -> Route:
    """Alternating arcs of radius 200–240 m (w/2 to 1.2·w/2) turning 60–120°, some joined by
    straights: routes in ℙ with the tooth pairs the refined planner cuts."""
    rng = np.random.default_rng(seed)
    prims: list[tuple] = [("straight", float(rng.uniform(50, 150)))]
    total, sign = prims[0][1], 1.0
    while total < length_m:
        r, ang = float(rng.uniform(200, 240)), float(np.radians(rng.uniform(60, 120)))
        prims.append(("arc", r, sign * ang))
        total, sign = total + r * ang, -sign
        if rng.random() < 0.3:
            join = float(rng.uniform(20, 100))
            prims.append(("straight", join))
            total += join
    return Route.from_primitives(prims)


def _lost_cells(route: Route, speeds: tuple[float, ...]) -> tuple[int, int]:
    c = Corridor(route, W, V, F)
    ras = rasterize(c, 2.0)
    ref = RefinedPlanner()
    base = ref.trimmed.commitments(c)
    trim_at = ref.trimmed.plans_by_speed(c, commitments=base)
    ref_at = ref.plans_by_speed(c, base=base)
    lost = cuts = 0
    for v in speeds:
        seen_t = _seen(trim_at(v), ras)
        plan = ref_at(v)
        seen_r = _seen(plan, ras)
        lost += int(np.count_nonzero(seen_t & ~seen_r))
        cuts += len(plan.info["cuts"])
    return lost, cuts


def test_a_connection_turning_at_a_rim_keeps_what_its_corner_saw():
    """Regression: a cut whose A is a full traversal turned the connection at the rim; the
    heading-aligned square there reaches f/2·√2 from the turn, beyond the sample grid's box,
    and 9 cells the old connection saw were lost (tight_route(8) at 22.5 m/s)."""
    assert _lost_cells(tight_route(8), (22.5,)) == (0, 0)


@pytest.mark.slow
@settings(max_examples=6, deadline=None)
@given(st.integers(0, 10_000))
def test_cuts_lose_nothing_on_random_tight_routes(seed):
    lost, _ = _lost_cells(tight_route(seed), (21.0, 22.5, 24.0, 25.5, 27.0))
    assert lost == 0


def test_cut_teeth_keep_their_normals_and_rim_ends(scurve):
    c, ref, old = scurve
    new, cuts = ref.refine(old, c, 24.0)
    assert cuts and len(new) == len(old)
    assert tuple(cuts) == ref.plans_by_speed(c, base=old)(24.0).info["cuts"]
    for cut in cuts:
        a, k, b = cut.connection - 1, cut.connection, cut.connection + 1
        for i in (a, b):
            o, n = old[i].segment, new[i].segment
            oa, ob = o.position(0.0), o.position(o.total_length)
            na, nb = n.position(0.0), n.position(n.total_length)
            if i == a:   # A keeps its rim start, its tip moves back along the normal
                assert np.allclose(oa, na) and n.total_length == pytest.approx(o.total_length - cut.a_m)
                assert abs(_cross(ob - oa, nb - oa)) < 1e-6 * o.total_length
            else:        # B keeps its rim end
                assert np.allclose(ob, nb) and n.total_length == pytest.approx(o.total_length - cut.b_m)
                assert abs(_cross(ob - oa, na - oa)) < 1e-6 * o.total_length
        assert np.allclose(new[k].segment.position(0.0), new[a].segment.position(new[a].segment.total_length))
        assert new[k].info_s >= old[k].info_s


def _commitments(route, v):
    return RefinedPlanner().commitments(Corridor(route, W, V, F), v)


def test_plan_never_uses_route_beyond_window():
    """Two routes equal up to s*: every commitment whose information ends before s* is identical
    (cuts included), and the refined plan has cuts there."""
    common = [("straight", 100.0), ARC, ARC_R]
    a = Route.from_primitives([*common, ARC, ("straight", 100.0)])
    b = Route.from_primitives([*common, ("straight", 200.0), ARC_R])
    s_star = 100.0 + 2 * W / 2 * np.pi / 2
    corr_a = Corridor(a, W, V, F)
    base = TrimmedPlanner().commitments(corr_a)  # the trimmed plan the refined one cuts
    ca, cb = RefinedPlanner().refine(base, corr_a, 24.0)[0], _commitments(b, 24.0)
    info_a = np.maximum.accumulate([m.info_s for m in ca])
    info_b = np.maximum.accumulate([m.info_s for m in cb])
    ea = [m for m, i in zip(ca, info_a, strict=True) if i <= s_star]
    eb = [m for m, i in zip(cb, info_b, strict=True) if i <= s_star]
    assert len(ea) == len(eb) > 10
    for x, y in zip(ea, eb, strict=True):
        assert x.label == y.label and x.info_s == y.info_s
        assert np.allclose(x.segment.piece_ends(), y.segment.piece_ends())
    pairs = zip(ea, base[:len(ea)], strict=True)
    assert any(x.segment.total_length < y.segment.total_length - 1.0 for x, y in pairs)


def test_segments_start_only_after_their_information_exists(scurve):
    c, pl, base = scurve
    at = pl.plans_by_speed(c, base=base)
    for v in (24.0, 200.0):
        plan = at(v)
        com = pl.refine(base, c, v)[0]
        starts, k = [], 0
        for cm in com:
            starts.append(plan.start_time_s[k])
            k += cm.segment.n_pieces
        need = info_time_s(c, np.maximum.accumulate([cm.info_s for cm in com]),
                           pl.default_lookahead_m(c))
        assert np.all(np.array(starts) >= need - 1e-9)


@settings(max_examples=2, deadline=None)
@given(st.integers(0, 100_000))
def test_random_routes_fully_covered_at_own_minimum_speed(seed):
    """Target (c) for the refined planner: every cell of a random route in ℙ seen in time at
    its own minimum speed for ``required_fraction = 1``, and none missed at 2w/f·v_gv."""
    assert_fully_covered_at_own_minimum_speed(RefinedPlanner(), small_random_route(seed, length_m=700.0))


@settings(max_examples=2, deadline=None)
@given(st.integers(0, 100_000))
def test_tight_random_routes_fully_covered_at_own_minimum_speed(seed):
    """Target (c) on random routes of radius-w/2…1.2·w/2 arcs (in ℙ), where tooth pairs exist."""
    assert_fully_covered_at_own_minimum_speed(RefinedPlanner(), tight_route(seed, length_m=900.0))


@pytest.mark.slow
def test_table_3_1_route_needs_at_most_24_mps():
    """Target (b): r200 of Table 3.1 (2 km, w = 400, f = 100), 2 m cells, 99.5 % of cells."""
    c = planner_corridor("r200")
    ras = rasterize(c, 2.0)
    res = min_uav_speed(RefinedPlanner(), c, ras, required_fraction=0.995, tolerance_mps=0.05)
    assert res.min_uav_speed_mps is not None and res.min_uav_speed_mps <= 24.0
    conf = min_uav_speed(ConformalPlanner(), c, ras, required_fraction=0.995, tolerance_mps=0.05)
    assert res.min_uav_speed_mps < conf.min_uav_speed_mps
