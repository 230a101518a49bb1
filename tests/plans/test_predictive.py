"""Past-only planners of ch. 4: information model, the arc policy's geometry, the naive lawn mower."""

import math

import numpy as np
import pytest

from aheadcover.errors import ParameterError, WindowError
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.predictive import (
    ArcPolicyPlanner,
    MissionParameters,
    NaiveLawnmowerPlanner,
    TimedSegment,
    VehicleHistory,
    gv_start_time_s,
    run_past_only,
)
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate
from aheadcover.theory.predictive import (
    arc_policy_speed,
    boustrophedon_revisit_factor,
    gap_free_arc_policy_speed,
)

V, D, W, F, RHO = 5.66, 500.0, 300.0, 100.0, 20.0
R_ARC = D + W / 2 + 1.5 * F  # 800 m


def _corridor(route: Route) -> Corridor:
    return Corridor(route, W, V, F, D, startup_delay_s=0.0)


def _fork(sign: float, lead_m: float = 1200.0) -> Route:
    return Route.from_primitives([("straight", lead_m), ("arc", RHO, sign * math.pi / 2),
                                  ("straight", 600.0)])


# ---------------------------------------------------------------- information model
@pytest.mark.parametrize("make", [lambda: ArcPolicyPlanner(), lambda: NaiveLawnmowerPlanner()])
def test_plan_before_a_fork_does_not_depend_on_the_route_after_it(make):
    """Two routes equal up to s = 1200 m: identical plans until the vehicle reaches the fork."""
    left, right = _fork(1.0), _fork(-1.0)
    c_left = _corridor(left)
    t_fork = gv_start_time_s(c_left) + 1200.0 / V
    pa, pb = make().plan(c_left, 350.0), make().plan(_corridor(right), 350.0)
    na = int(np.searchsorted(pa.start_time_s, t_fork, side="right"))
    nb = int(np.searchsorted(pb.start_time_s, t_fork, side="right"))
    assert na == nb > 10
    for name in ("x0", "y0", "heading0", "length"):
        assert np.array_equal(getattr(pa.path, name)[:na], getattr(pb.path, name)[:na])
    assert np.array_equal(pa.start_time_s[:na], pb.start_time_s[:na])
    # and after the vehicle turns, the plans differ (the test is not vacuous)
    later = pa.start_time_s < t_fork + 30.0
    k = int(np.count_nonzero(later))
    assert not np.allclose(pa.path.y0[na:k], pb.path.y0[na:k])


class _Wrapped:
    """A run of another planner with a hook before (``before``) and after (``after``) updates."""

    def __init__(self, run, before=None, after=None):
        self.run, self.before, self.after = run, before, after

    def update(self, history, time_s):
        if self.before:
            self.before(history, time_s)
        out = self.run.update(history, time_s)
        return self.after(history, time_s, out) if self.after else out


class _Peeker(ArcPolicyPlanner):
    """Asks for the route 1 m ahead of the vehicle."""

    def start(self, params):
        return _Wrapped(super().start(params),
                        before=lambda history, _t: history.pose(history.known_m + 1.0))


def test_a_planner_that_peeks_ahead_of_the_vehicle_raises():
    with pytest.raises(WindowError, match="only"):
        _Peeker().plan(_corridor(Route.straight(900.0)), 300.0)


class _Recorder(ArcPolicyPlanner):
    def start(self, params):
        self.log = []

        def after(history, time_s, out):
            self.log.append((time_s, history.known_m, history.max_queried_m))
            return out

        return _Wrapped(super().start(params), after=after)


def test_window_is_the_vehicle_position_and_never_reaches_the_last_d_map():
    c = _corridor(_fork(1.0))
    rec = _Recorder()
    plan = rec.plan(c, 350.0)
    t, known, queried = np.array(rec.log).T
    assert np.allclose(known, np.maximum(0.0, c.gv_s(t)))
    assert np.all(queried <= known + 1e-9)
    assert known.max() == pytest.approx(c.length_m - D)
    assert plan.start_time_s[0] >= gv_start_time_s(c) - 1e-12


def test_segments_may_not_start_before_their_decision():
    class Early(NaiveLawnmowerPlanner):
        def start(self, params):
            return _Wrapped(super().start(params), after=lambda _h, time_s, out: [
                TimedSegment(s.segment, s.label, time_s - 1.0) for s in out])

    with pytest.raises(WindowError, match="before the decision time"):
        Early().plan(_corridor(Route.straight(900.0)), 300.0)


def test_turn_rate_is_a_backward_difference():
    from aheadcover.plans.base import RouteWindow

    route = Route.from_primitives([("straight", 100.0), ("arc", 50.0, 1.0), ("straight", 100.0)])
    win = RouteWindow(route, 100.0)
    hist = VehicleHistory(win)
    assert hist.turn_rate_per_m(1.0) == 0.0  # at the join: only the straight is in the past
    win.advance_to(120.0)
    assert hist.turn_rate_per_m(1.0) == pytest.approx(1 / 50.0)
    win.advance_to(160.0)
    assert hist.turn_rate_per_m(20.0) == pytest.approx(10.0 / 20.0 / 50.0)


def test_route_must_be_longer_than_d_map():
    with pytest.raises(ParameterError, match="d_map"):
        ArcPolicyPlanner().plan(_corridor(Route.straight(400.0)), 300.0)


# ---------------------------------------------------------------- arc policy geometry
def test_arc_policy_stays_on_the_arc_and_sweeps_the_half_plane_at_the_gap_free_rate():
    c = _corridor(Route.straight(1500.0))
    plan = ArcPolicyPlanner().plan(c, 400.0)
    rows = plan.sample(5.0)
    t, x, y = rows[:, 0], rows[:, 1], rows[:, 2]
    gv = c.route.position(np.maximum(0.0, c.gv_s(t)))
    r = np.hypot(x - gv[:, 0], y - gv[:, 1])
    # chords bow inside the arc by at most (v dt)^2 / 8R; the GV moves 0.57 m per step
    assert np.all(np.abs(r - R_ARC) <= 1.0)
    alpha = np.arctan2(y - gv[:, 1], x - gv[:, 0])  # heading 0: relative angle = polar angle
    assert alpha.min() == pytest.approx(-math.pi / 2, abs=0.02)
    assert alpha.max() == pytest.approx(math.pi / 2, abs=0.02)
    # pass period from the turning points (extremes of alpha)
    ends = t[np.flatnonzero(np.abs(np.abs(alpha) - math.pi / 2) < 1e-3)]
    ends = ends[np.concatenate([[True], np.diff(ends) > 1.0])]
    period = np.diff(ends)
    c_fac = boustrophedon_revisit_factor()
    assert np.median(period) == pytest.approx(F / (c_fac * V), rel=0.02)
    # mean ground speed: a pass flies the half circle c·pi·R plus at most the GV's advance f/c in
    # f/(c·v_gv), i.e. (4.8) without rotation and with passes c times faster
    mean_mps = plan.distance_m / (plan.end_time_s - gv_start_time_s(c))
    assert c_fac * math.pi * R_ARC / F * V - V <= mean_mps
    assert mean_mps <= (c_fac * math.pi * R_ARC + F) / F * V * 1.01


def test_boustrophedon_factor_matches_brute_force():
    a = np.linspace(0.0, math.pi / 2, 200_001)
    brute = float(np.max((1 + 2 * a / math.pi) * np.cos(a)))
    assert boustrophedon_revisit_factor() == pytest.approx(brute, abs=1e-9)
    assert boustrophedon_revisit_factor() == pytest.approx(1.15846, abs=1e-5)


def test_gap_free_speed_adds_the_faster_passes_only():
    r = D + W / 2
    extra = gap_free_arc_policy_speed(r, F, RHO, V) - arc_policy_speed(r, F, RHO, V)
    expected = (boustrophedon_revisit_factor() - 1) * math.pi * R_ARC / F * V
    assert extra == pytest.approx(expected, rel=1e-12)


def test_thesis_pass_rate_leaves_gaps_that_the_gap_free_rate_closes():
    """At the same speed on a straight route, one pass per f leaves cells never seen (ch. 4.3's
    back-and-forth revisits the angles beside the heading after up to 1.16 f of advance); passes
    1.158x faster see every cell."""
    c = _corridor(Route.straight(2000.0))
    ras = rasterize(c, 10.0)
    keep = np.hypot(ras.x, ras.y) > R_ARC + F / 2  # the premapped disc of the scenario
    v = arc_policy_speed(D + W / 2, F, RHO, V)  # 374 m/s: ample for the sweep on a straight
    thesis = simulate(ArcPolicyPlanner(pass_rate="thesis").plan(c, v), ras)
    gap_free = simulate(ArcPolicyPlanner().plan(c, v), ras)
    assert np.count_nonzero(thesis.unseen[keep]) > 20
    assert np.all(gap_free.covered[keep])
    # the gaps lie beside the heading, not straight ahead
    lat = np.abs(ras.y[keep & thesis.unseen])
    assert np.all(lat > 10.0)


def test_bad_options_are_rejected():
    with pytest.raises(ParameterError, match="pass rate"):
        ArcPolicyPlanner(pass_rate="fast")
    with pytest.raises(ParameterError, match="start side"):
        NaiveLawnmowerPlanner(start_side="up")
    with pytest.raises(ParameterError, match="step_s too long"):
        ArcPolicyPlanner(step_s=10.0).plan(_corridor(Route.straight(900.0)), 400.0)


# ---------------------------------------------------------------- naive lawn mower
def test_naive_traversals_cross_the_expected_corridor_once_per_footprint_of_advance():
    route = _fork(-1.0, lead_m=900.0)
    c = _corridor(route)
    plan = NaiveLawnmowerPlanner().plan(c, 300.0)
    labels = np.array(plan.labels)
    trav = np.flatnonzero(labels == "traversal")
    assert np.all(labels[trav[1:] - 1] == "transit")
    # decision time: start of the transit before the traversal (nothing is queued at 300 m/s)
    t = plan.start_time_s[np.concatenate([[0], trav[1:] - 1])]
    # each traversal was decided when the GV had advanced a further f (within one 0.1 s step)
    s_gv = c.gv_s(t)
    assert np.allclose(np.diff(s_gv), F, atol=V * 0.1 + 1e-6)
    for k, tk in zip(trav, t, strict=True):
        a = np.array([plan.path.x0[k], plan.path.y0[k]])
        h = plan.path.heading0[k]
        assert plan.path.length[k] == pytest.approx(W - F)
        mid = a + 0.5 * (W - F) * np.array([math.cos(h), math.sin(h)])
        gv, tan, _ = route.frame(float(c.gv_s(tk)))
        # normal to the GV's heading, centred d_map + f ahead along it
        assert abs(np.dot([math.cos(h), math.sin(h)], tan)) < 1e-9
        assert np.allclose(mid, gv + (D + F) * tan, atol=V * 0.1 + 1e-6)


def test_naive_rejects_a_footprint_as_wide_as_the_corridor():
    with pytest.raises(ParameterError, match="smaller than"):
        NaiveLawnmowerPlanner().start(MissionParameters(100.0, 100.0, D, V, 300.0, 0.1))


def test_run_past_only_requires_a_positive_step():
    with pytest.raises(ParameterError):
        run_past_only(ArcPolicyPlanner(), _corridor(Route.straight(900.0)), 300.0, step_s=0.0)
