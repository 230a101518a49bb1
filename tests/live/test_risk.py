"""What a live session has at risk, its commands, the UAV's lag, and a recorded track (issue 19)."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from aheadcover.coverage import min_uav_speed
from aheadcover.errors import InputError
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.live.gv import gv_route_of
from aheadcover.live.profiles import parse_profile
from aheadcover.live.replay import replay, replay_track, scored_raster, track_motion
from aheadcover.live.risk import assess, forecast_expiry, schedule
from aheadcover.live.session import LiveOptions, LiveSession
from aheadcover.live.track import Fixes
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.simulation.raster import rasterize

W, F, V = 400.0, 100.0, 5.0
CELL = 10.0
TRACK = Path(__file__).parents[1] / "data" / "tracks" / "barefoot_munich_x0001-001.gpx"


@pytest.fixture(scope="module")
def setting():
    route = Route.from_primitives([("straight", 300.0), ("arc", 400.0, 1.0), ("straight", 700.0)])
    c = Corridor(route, W, V, F)
    ras = rasterize(c, CELL)
    v_min = min_uav_speed(ConformalPlanner(), c, ras, tolerance_mps=0.1).min_uav_speed_mps
    return c, ras, v_min


def _motion(spec, c):
    return parse_profile(spec, V, c.length_m, start_delay_s=c.delay_s)


def test_a_uav_fast_enough_has_nothing_at_risk_and_a_margin_that_never_goes_negative(setting):
    """At 2w/f·v_gv Conformal sees every cell in time (Theorem 3.4.2) but for the odd cell on
    the corridor's very edge that the offline plan misses too: nothing is ever at risk, and
    the losses reported are exactly those of the offline plan."""
    from aheadcover.simulation.simulate import simulate

    c, ras, _ = setting
    v = 2.0 * W / F * V
    res = replay(c, ConformalPlanner(), v, _motion("constant", c), raster=ras,
                 risk_every_s=20.0)
    offline_lost = int((~simulate(ConformalPlanner().plan(c, v), ras).covered).sum())
    assert offline_lost <= 2 and int((~res.live.covered).sum()) == offline_lost
    assert len(res.risk) >= 10
    assert all(r.cells_at_risk == 0 and r.cells_lost <= offline_lost for r in res.risk)
    assert res.risk[-1].cells_lost == offline_lost
    assert all(bool(r.reasons) == bool(r.cells_lost) for r in res.risk)
    assert min(r.margin_s for r in res.risk) >= 0.0
    assert res.summary()["min_margin_s"] >= 0.0


def test_a_slow_uav_is_told_what_it_will_lose_and_the_losses_it_reports_are_real(setting):
    c, ras, v_min = setting
    res = replay(c, ConformalPlanner(), 0.7 * v_min, _motion("constant", c), raster=ras,
                 risk_every_s=10.0)
    expired = int((~res.live.covered).sum())
    assert expired > 0
    lost = [r.cells_lost for r in res.risk]
    assert lost == sorted(lost) and max(lost) <= expired  # decided losses only grow, are real
    first = next(r for r in res.risk if r.cells_lost + r.cells_at_risk)
    assert first.reasons == ("UAV too slow for this route at the GV's bound",)
    assert first.margin_s < 0.0
    # warned ahead: cells were at risk before any was lost
    assert any(r.cells_at_risk > 0 and r.cells_lost == 0 for r in res.risk)
    assert any(e.kind == "at-risk" for e in res.events)
    d = first.as_dict()
    assert d["reasons"] == list(first.reasons) and isinstance(d["margin_s"], float)


def test_a_gv_over_its_bound_is_the_reason_given(setting):
    c, ras, v_min = setting
    res = replay(c, ConformalPlanner(), v_min, _motion("surge:300,1200,1.6", c), raster=ras,
                 gps_noise_m=2.0, options=LiveOptions(gv_max_speed_mps=V, gps_noise_m=2.0),
                 risk_every_s=5.0)
    troubled = [r for r in res.risk if r.cells_lost + r.cells_at_risk]
    assert troubled and "GV faster than its bound" in troubled[0].reasons


def _driven(c, options: LiveOptions, until_s: float, spec: str = "constant"):
    """A session whose deadline followed ``spec`` once a second up to ``until_s``."""
    s = LiveSession(c, ConformalPlanner(), 30.0, options)
    m = _motion(spec, c)
    for t in np.arange(0.0, until_s):
        s.advance(float(t), float(m.progress_m(t)))
    return s, m


def test_the_forecast_expiry_is_the_history_behind_the_deadline_and_the_bound_ahead(setting):
    c, ras, _ = setting
    s, m = _driven(c, LiveOptions(gv_max_speed_mps=8.0), 101.0)
    e = forecast_expiry(s, ras, 100.0)
    behind = ras.s_m <= s.deadline_m
    assert np.allclose(e[behind], np.ceil(m.time_at_m(ras.s_m[behind]) - 1e-9), atol=1.0)
    ahead = ~behind
    assert np.allclose(e[ahead], np.maximum(100.0 + (ras.s_m[ahead] - s.deadline_m) / 8.0,
                                            c.delay_s + ras.s_m[ahead] / 8.0))
    plan = schedule(s, 100.0)
    assert plan is not None and plan.path.n_pieces >= 1
    assert assess(s, ras).t_s == 100.0


def test_commands_are_timed_waypoints_on_the_plan_with_hovers_at_speed_zero(setting):
    c, _, _ = setting
    s = LiveSession(c, ConformalPlanner(), 30.0)
    m = _motion("stop:60,40", c)
    for t in np.arange(0.0, 120.0):
        s.advance(float(t), float(m.progress_m(t)))
    plan = s.plan()
    cmds = s.commands(50.0, horizon_s=60.0, spacing_m=15.0)
    t = np.array([w.t_s for w in cmds])
    assert t[0] == 50.0 and t[-1] <= 110.0 and np.all(np.diff(t) > 0.0)
    x, y, _ = plan.pose_at(t)
    assert np.allclose(x, [w.x_m for w in cmds]) and np.allclose(y, [w.y_m for w in cmds])
    v = np.array([w.speed_mps for w in cmds])
    assert set(v.tolist()) <= {0.0, 30.0} and 0.0 in v  # the GV stopped: the UAV hovered
    step = np.hypot(np.diff(x), np.diff(y))
    assert step.max() <= 15.0 + 1e-6
    assert s.commands(0.0) and LiveSession(c, ConformalPlanner(), 30.0).commands(0.0) == []


def test_a_uav_seen_behind_its_schedule_has_the_rest_moved_later_by_its_lag(setting):
    c, _, _ = setting
    s, _ = _driven(c, LiveOptions(max_uav_lag_s=0.0), 60.0)
    plan = s.plan()
    x, y, h = plan.pose_at(np.array([49.0, 59.0]))
    # beside its path (a cross-track error): no lag
    assert s.observe_uav(49.0, x[0] - 5.0 * math.sin(h[0]), y[0] + 5.0 * math.cos(h[0])) < 0.5
    later = [f.start_s for f in s.flown if f.start_s >= 59.0]
    free = s.uav_free_at_s
    lag = s.observe_uav(59.0, x[0], y[0])  # where it should have been 10 s ago
    assert lag == pytest.approx(10.0, abs=0.2) and s.uav_lag_s == lag
    assert [f.start_s for f in s.flown if f.start_s >= 59.0 + lag - 1e-9] == \
        pytest.approx([t + lag for t in later])
    assert s.uav_free_at_s == pytest.approx(free + lag)
    # still as late on the same segment: the schedule already moved for it, nothing moves again
    assert s.observe_uav(59.5, x[0], y[0]) == pytest.approx(10.5, abs=0.2)
    assert s.uav_free_at_s == pytest.approx(free + lag, abs=0.6)
    with pytest.raises(InputError, match="finite"):
        s.observe_uav(60.0, math.nan, 0.0)


def test_a_lag_within_the_tolerance_moves_nothing_and_a_uav_on_schedule_has_none(setting):
    c, _, _ = setting
    s = LiveSession(c, ConformalPlanner(), 30.0)  # max_uav_lag_s = 10 s
    m = _motion("constant", c)
    lags = []
    for t in np.arange(0.0, 200.0):
        s.advance(float(t), float(m.progress_m(t)))
        if s.flown:  # exactly where the schedule says: the lawn mower's passes come back
            x, y, _ = s.plan().pose_at(np.array([t]))  # near each other, never a lag
            lags.append(s.observe_uav(float(t), float(x[0]), float(y[0])))
    assert max(lags) < 0.06
    starts = [f.start_s for f in s.flown]
    for t in np.arange(200.0, 216.0):  # falling behind by 0.5 s a second, to 8 s (< 10 s)
        s.advance(float(t), float(m.progress_m(t)))
        x, y, _ = s.plan().pose_at(np.array([t - 0.5 * (t - 200.0)]))
        lag = s.observe_uav(float(t), float(x[0]), float(y[0]))
    assert lag == pytest.approx(7.5, abs=0.1)
    assert [f.start_s for f in s.flown][: len(starts)] == starts


def test_a_replayed_uav_model_is_scored_on_what_it_flew(setting):
    """Agile: as good as flying the commands exactly; a survey quad (3 m/s²) at 30 m/s cannot
    take a lawn mower's 90° turns 100 m apart — it loses cells and is told it is behind."""
    from aheadcover.live.uav import vehicle_limits

    c, ras, _ = setting
    m = _motion("stop-and-go:3,30", c)
    exact = replay(c, ConformalPlanner(), 30.0, m, raster=ras)
    agile = replay(c, ConformalPlanner(), 30.0, m, raster=ras,
                   uav=vehicle_limits("multirotor", 30.0, max_accel_mps2=100.0))
    assert agile.live.coverage_fraction >= exact.live.coverage_fraction - 0.005
    assert agile.live.plan.planner == "flown"
    quad = replay(c, ConformalPlanner(), 30.0, m, raster=ras, risk_every_s=10.0,
                  uav=vehicle_limits("multirotor", 30.0))
    assert quad.live.coverage_fraction < exact.live.coverage_fraction - 0.1
    assert any("UAV behind its schedule" in r.reasons for r in quad.risk)


def test_scoring_keeps_the_cells_the_deadline_reaches(setting):
    c, ras, _ = setting
    m = parse_profile("constant", V, 600.0, start_delay_s=c.delay_s)
    sub = scored_raster(ras, m)
    assert sub.n_cells == int(np.count_nonzero(ras.s_m <= 600.0 + 1e-9)) < ras.n_cells
    assert np.all(np.isfinite(sub.expiry_s))
    k = sub.lookup[sub.flat]
    assert np.array_equal(k, np.arange(sub.n_cells))


def test_a_track_whose_progress_repeats_is_scored_on_its_running_maximum(setting):
    c, _, _ = setting
    g = gv_route_of(c)
    t = np.arange(0.0, 50.0)
    pos = g.position(np.minimum(5.0 * t, g.length_m))
    pos[20:30] = pos[19]  # a stop
    m = track_motion(g, Fixes(t, pos[:, 0], pos[:, 1]))
    assert np.all(np.diff(m.s_m) >= 0.0) and m.progress_m(25.0) == pytest.approx(95.0, abs=0.5)
    with pytest.raises(InputError, match="two fixes"):
        track_motion(g, Fixes(t[:1], pos[:1, 0], pos[:1, 1]))


def test_a_recorded_car_in_munich_replayed_live_beats_the_fixed_schedule():
    """A real 1 Hz track (tests/data/tracks/SOURCE.md): 13.7 km, eleven stops, a tunnel."""
    from aheadcover.io.geodetic import read_geo_route
    from aheadcover.live.track import read_track

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # city corners are outside ℙ for this width
        route, frame = read_geo_route(TRACK)
    fixes, _ = read_track(TRACK, frame)
    d_map, v_max = 200.0, 32.0
    c = Corridor(route.subroute(d_map, route.length_m), 100.0, 12.0, 100.0, d_map_m=d_map)
    res = replay_track(c, ConformalPlanner(), 32.0, fixes, gv_route=route, cell_m=20.0,
                       options=LiveOptions(gv_max_speed_mps=v_max))
    d = res.summary()
    kinds = d["events"]
    assert kinds.get("jump") == 1  # the tunnel: 34 s of a frozen fix, then 560 m on
    assert d["coverage_fraction"] > d["fixed_schedule_coverage_fraction"] + 0.1
    assert d["max_uav_gv_distance_m"] < 600.0 < 2000.0 < d["fixed_schedule_max_uav_gv_distance_m"]
    assert d["coverage_fraction"] > 0.9 and d["cells_unseen"] == 0


@pytest.mark.parametrize("seed", [3, 5])
@pytest.mark.parametrize("spec", ["constant", "stop:60,40"])
def test_noisy_fixes_report_no_loss_the_uav_does_not_suffer(setting, spec, seed):
    """GPS noise pushes a matched progress ahead (it never goes back), most while the GV waits
    to start: a cell is called lost only once the matched deadline passed it by two noise
    deviations, so the losses reported are never more than the UAV really has (these seeds
    reported 24–43 cells lost where 1–23 were, before); a slow UAV is still told."""
    c, ras, v_min = setting
    res = replay(c, ConformalPlanner(), 1.03 * v_min, _motion(spec, c), raster=ras,
                 risk_every_s=5.0, gps_noise_m=3.0, seed=seed)
    expired = int((~res.live.covered).sum())
    assert max(r.cells_lost for r in res.risk) <= expired
    slow = replay(c, ConformalPlanner(), 0.7 * v_min, _motion(spec, c), raster=ras,
                  risk_every_s=10.0, gps_noise_m=3.0, seed=seed)
    expired = int((~slow.live.covered).sum())
    assert expired > 0 and 0 < max(r.cells_lost for r in slow.risk) <= expired
