"""LiveSession and replay (issue 19): the deadline's real progress drives the plan."""

from __future__ import annotations

import numpy as np
import pytest

from aheadcover.coverage import min_uav_speed
from aheadcover.errors import InputError, ParameterError
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.live.profiles import parse_profile
from aheadcover.live.replay import replay
from aheadcover.live.session import LiveOptions, LiveSession
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.lawnmower import LawnmowerPlanner
from aheadcover.simulation.raster import rasterize

W, F, V = 400.0, 100.0, 5.0
CELL = 8.0


def _route() -> Route:
    return Route.from_primitives([("straight", 200.0), ("arc", 400.0, 0.8), ("straight", 150.0),
                                  ("arc", 300.0, -1.0), ("straight", 300.0)])


def _corridor(v: float = V) -> Corridor:
    return Corridor(_route(), W, v, F)


def _motion(spec: str, c: Corridor = None):  # type: ignore[assignment]
    c = c or _corridor()
    return parse_profile(spec, V, c.length_m, start_delay_s=c.delay_s)


def test_a_gv_on_schedule_gives_the_offline_plan_late_by_at_most_one_fix_and_one_step():
    c = _corridor()
    pl = ConformalPlanner()
    offline = pl.plan(c, 30.0)
    rate = 2.0
    res = replay(c, pl, 30.0, _motion("constant", c), rate_hz=rate, cell_m=CELL)
    live = res.live.plan
    assert np.array_equal(live.path.piece_ends(), offline.path.piece_ends())
    lag = live.start_time_s - offline.start_time_s
    step_s = pl.search_step(c) / V  # the run sees the window in whole steps
    assert np.all(lag >= -1e-9) and np.all(lag <= 1.0 / rate + step_s + 1e-9)
    assert lag.max() > 0.0  # the test is not vacuous: live information comes late
    assert res.live.coverage_fraction >= res.fixed.coverage_fraction - 0.002


def test_ticks_between_fixes_cut_the_lag_to_a_tick_and_a_step():
    """At 1 Hz fixes the idle UAV is ticked at 10 Hz with a dead-reckoned deadline: the live
    plan trails the offline one by at most a tick and a window step, never leads it by more
    than rounding (the GV on schedule is predicted exactly)."""
    from aheadcover.live.replay import TICK_S

    c = _corridor()
    pl = ConformalPlanner()
    offline = pl.plan(c, 30.0)
    res = replay(c, pl, 30.0, _motion("constant", c), rate_hz=1.0, cell_m=CELL)
    lag = res.live.plan.start_time_s - offline.start_time_s
    step_s = pl.search_step(c) / V
    assert np.all(lag >= -1e-6) and np.all(lag <= TICK_S + step_s + 1e-6)
    s = LiveSession(c, pl, 30.0, LiveOptions(gv_max_speed_mps=6.0))
    s.advance(30.0, 50.0)
    s.advance(31.0, 55.0)
    assert s.predicted_deadline_m(31.5) == pytest.approx(57.5)
    assert s.predicted_deadline_m(40.0) == pytest.approx(55.0 + 2 * 5.0)  # at most 2 s ahead
    s.advance(32.0, 55.0)
    s.advance(33.0, 55.0)
    s.advance(34.0, 55.0)  # stopped for 3 s: nothing is predicted
    assert s.predicted_deadline_m(34.5) == pytest.approx(55.0)
    ht, _ = s.deadline_history
    s.tick(34.5)
    assert s.deadline_history[0].size == ht.size  # a tick is no observation


@pytest.mark.parametrize(("spec", "fixed_loses"), [("surge:300,700,1.2", False),
                                                   ("sine:0.3,200", False),
                                                   ("surge:100,1200,1.3", True)])
def test_a_faster_gv_within_its_bound_loses_nothing_live(spec, fixed_loses):
    """The UAV at the offline minimum speed for v_gv = the bound covers the corridor live, no
    cell late; the schedule made for the planned v_gv falls behind a GV that stays faster
    (measured: 72 % of cells in time on the long surge; a 200-m surge it absorbs)."""
    c = _corridor()
    m = _motion(spec, c)
    v_max = m.max_speed_mps
    ras = rasterize(c, CELL)
    fast = Corridor(c.route, W, v_max, F)
    v_uav = min_uav_speed(ConformalPlanner(), fast, rasterize(fast, CELL),
                          tolerance_mps=0.1).min_uav_speed_mps
    assert v_uav is not None
    res = replay(c, ConformalPlanner(), v_uav, m, rate_hz=1.0, raster=ras,
                 options=LiveOptions(gv_max_speed_mps=v_max))
    assert res.live.coverage_fraction >= 0.995 and res.summary()["cells_expired"] == 0
    assert res.fixed.coverage_fraction <= res.live.coverage_fraction + 1e-12
    if fixed_loses:
        assert res.fixed.coverage_fraction < 0.9


def test_a_stopped_gv_holds_the_uav_within_range():
    """A 90-s stop: live, the UAV waits within ``max_range_m`` of the GV; the fixed schedule
    flies on, away from it."""
    c = _corridor()
    m = _motion("stop:40,90", c)
    opts = LiveOptions(max_range_m=900.0)
    res = replay(c, ConformalPlanner(), 40.0, m, rate_hz=1.0, cell_m=CELL, options=opts)
    assert res.live.coverage_fraction >= 0.995
    # the check is on segment ends when they are given: a segment may start a little farther
    assert res.live_max_uav_gv_distance_m <= 900.0 + F
    assert res.fixed_max_uav_gv_distance_m > res.live_max_uav_gv_distance_m + 100.0
    assert res.live.plan.wait_s > res.fixed.plan.wait_s + 60.0


def test_the_whole_route_known_makes_no_later_plan():
    c = _corridor()
    m = _motion("constant", c)
    win = replay(c, ConformalPlanner(), 30.0, m, cell_m=CELL)
    whole = replay(c, ConformalPlanner(), 30.0, m, cell_m=CELL,
                   options=LiveOptions(route_known="all"))
    assert whole.live.plan.end_time_s <= win.live.plan.end_time_s + 1e-9


def test_bad_feeds_and_options_are_one_line_errors():
    c = _corridor()
    s = LiveSession(c, ConformalPlanner(), 30.0)
    s.advance(10.0, 0.0)
    with pytest.raises(InputError, match="time went backwards"):
        s.advance(9.0, 10.0)
    with pytest.raises(InputError, match="finite"):
        s.advance(11.0, float("nan"))
    s.advance(12.0, 5.0)
    s.advance(13.0, 1.0)  # a smaller deadline is no progress, never a step back
    assert s.deadline_m == 5.0
    with pytest.raises(ParameterError, match="online planner"):
        LiveSession(c, LawnmowerPlanner(), 30.0)  # type: ignore[arg-type]
    for bad in ({"max_range_m": 0.0}, {"gv_max_speed_mps": -1.0}, {"route_known": "some"}):
        with pytest.raises(ParameterError):
            LiveOptions(**bad)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="nothing to fly"):
        LiveSession(c, ConformalPlanner(), 30.0).plan()


def test_a_range_that_can_never_be_met_is_an_error_not_a_hang():
    c = _corridor()
    with pytest.raises(ParameterError, match="max_range_m"):
        replay(c, ConformalPlanner(), 30.0, _motion("constant", c), cell_m=CELL,
               options=LiveOptions(max_range_m=50.0))


def test_the_replay_command_reports_live_and_fixed(tmp_path, capsys):
    import json

    from aheadcover.cli import main

    route = tmp_path / "r.csv"
    route.write_text("x_m,y_m\n0,0\n900,0\n")
    argv = ["replay", "--route", str(route), "--width", "400", "--footprint", "100",
            "--gv-speed", "5", "--uav-speed", "40", "--cell", "10", "--gv-profile",
            "stop:30,60", "--max-range", "800", "--json"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("coverage_fraction", "cells_total", "cells_expired", "cells_unseen",
                "uav_distance_m", "max_uav_gv_distance_m", "fixed_schedule_coverage_fraction",
                "fixed_schedule_max_uav_gv_distance_m"):
        assert key in d
    assert d["coverage_fraction"] >= 0.995 and d["max_uav_gv_distance_m"] <= 800.0 + F
    assert main([*argv[:-1], "--planner", "lawnmower"]) == 2
    assert "online planner" in capsys.readouterr().err
    assert main([*argv[:-3], "--gv-profile", "stop:-1,5"]) == 2
    assert "GV profile" in capsys.readouterr().err


@pytest.mark.parametrize("spec", ["surge:100,1200,1.3", "stop-and-go:3,30"])
def test_noisy_dropped_fixes_through_the_matcher_keep_the_coverage(spec):
    """σ = 3 m GPS noise at 1 Hz with 10 % of the fixes dropped: the matched deadline stays
    within metres of the truth and the live session still covers ≥ 99.5 %, nothing late."""
    from aheadcover.live.replay import deadline_feed

    c = _corridor()
    m = _motion(spec, c)
    t, s = deadline_feed(c, m, 1.0, gps_noise_m=3.0, drop_fraction=0.1, seed=4)
    assert t.size < 0.95 * (m.end_time_s + 1.0)  # fixes were dropped
    assert np.all(np.diff(s) >= 0.0) and float(np.abs(s - m.progress_m(t)).max()) < 10.0
    fast = Corridor(c.route, W, m.max_speed_mps, F)
    v_uav = min_uav_speed(ConformalPlanner(), fast, rasterize(fast, CELL),
                          tolerance_mps=0.1).min_uav_speed_mps
    res = replay(c, ConformalPlanner(), v_uav, m, cell_m=CELL, gps_noise_m=3.0,
                 drop_fraction=0.1, seed=4,
                 options=LiveOptions(gv_max_speed_mps=m.max_speed_mps))
    assert res.live.coverage_fraction >= 0.995 and res.summary()["cells_expired"] == 0


def test_the_gv_route_starts_d_map_before_the_corridor():
    from aheadcover.live.replay import gv_route_of

    c = _corridor()
    g = gv_route_of(c)
    assert g.length_m == pytest.approx(c.length_m + c.d_map_m)
    assert np.allclose(g.position(c.d_map_m), c.route.position(0.0))
    assert np.allclose(g.position(g.length_m), c.route.position(c.length_m))


def test_a_replay_too_long_to_run_is_refused_up_front():
    c = Corridor(Route.straight(1000.0), W, 1e-3, F)  # a GV at 1 mm/s: 10^6 s of drive
    m = parse_profile("constant", 1e-3, c.length_m, start_delay_s=c.delay_s)
    with pytest.raises(ParameterError, match="steps"):
        replay(c, ConformalPlanner(), 30.0, m, rate_hz=20.0, cell_m=CELL)
