"""The unknown-route live mode (issue 19, thesis ch. 4): the arc policy on the GV's fixes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aheadcover.errors import WindowError
from aheadcover.experiments.chapter4 import ch4_corridor, ch4_route
from aheadcover.live.profiles import parse_profile
from aheadcover.live.replay import replay_unknown
from aheadcover.live.track import Fixes, synthesize_fixes
from aheadcover.live.unknown import FixHistory, UnknownOptions, UnknownRouteSession
from aheadcover.plans.predictive import ArcPolicyPlanner
from aheadcover.theory.predictive import gap_free_arc_policy_speed, r_upper

V = 5.66
CELL = 10.0


def _gap_free(c, rho: float = 200.0) -> float:
    return gap_free_arc_policy_speed(r_upper(c.d_map_m, c.width_m), c.footprint_m, rho, V)


def _case(route: str, spec: str, noise: float, seed: int = 1):
    """The GV on a ch. 4 route (turns of 200 m or wider), never faster than ``V``."""
    c = ch4_corridor(ch4_route(route, rho_m=200.0))
    m = parse_profile(spec, V, c.length_m - c.d_map_m)
    if m.max_speed_mps > V:
        m = parse_profile(spec, V * V / m.max_speed_mps, c.length_m - c.d_map_m)
    return c, m, synthesize_fixes(c.route, m, 1.0, gps_noise_m=noise, seed=seed)


@pytest.mark.parametrize("route", ["s-curve-200", "random-5"])
@pytest.mark.parametrize("spec", ["constant", "stop-and-go:3,30"])
def test_exact_fixes_at_the_gap_free_speed_see_every_cell_in_time(route, spec):
    c, m, f = _case(route, spec, 0.0)
    res = replay_unknown(c, ArcPolicyPlanner(), _gap_free(c), f, truth=m, cell_m=CELL,
                         options=UnknownOptions(gps_noise_m=0.5))
    assert res.live.coverage_fraction == 1.0 and res.summary()["cells_total"] > 3000
    R = ArcPolicyPlanner().arc_radius_m(UnknownRouteSession(
        ArcPolicyPlanner(), c.width_m, c.footprint_m, c.d_map_m, V, 1.0).params)
    assert res.max_uav_gv_distance_m <= R + 15.0  # on the arc around the GV, stopped or not


@pytest.mark.parametrize(("route", "seed"), [("s-curve-200", 2), ("random-2", 3)])
def test_gps_noise_of_3_m_costs_at_most_half_a_percent_at_the_gap_free_speed(route, seed):
    c, m, f = _case(route, "sine:0.3,120", 3.0, seed)
    res = replay_unknown(c, ArcPolicyPlanner(), _gap_free(c), f, truth=m, cell_m=CELL)
    assert res.live.coverage_fraction >= 0.995


def test_too_slow_a_uav_loses_cells_live_as_offline():
    c, m, f = _case("s-curve-200", "constant", 0.0)
    res = replay_unknown(c, ArcPolicyPlanner(), 0.6 * _gap_free(c), f, truth=m, cell_m=CELL)
    assert res.live.coverage_fraction < 0.9


def test_a_decision_uses_no_fix_from_its_future():
    """Two GVs identical up to t = 200 s, then apart: every segment to start before 200 s is
    the same in both sessions."""
    c, _, f = _case("random-5", "constant", 2.0)
    g = Fixes(f.t_s, f.x_m + np.where(f.t_s >= 200.0, 40.0, 0.0), f.y_m)
    runs = []
    for fixes in (f, g):
        s = UnknownRouteSession(ArcPolicyPlanner(), c.width_m, c.footprint_m, c.d_map_m, V, 190.0)
        for t, x, y in zip(fixes.t_s.tolist(), fixes.x_m.tolist(), fixes.y_m.tolist(),
                           strict=True):
            s.feed_fix(t, x, y)
        runs.append([seg for seg in s.segments if seg.earliest_start_s < 200.0 - 1e-9])
    a, b = runs
    assert len(a) == len(b) > 1000
    for p, q in zip(a, b, strict=True):
        assert p.earliest_start_s == q.earliest_start_s
        assert np.allclose(p.segment.position(np.array([0.0, p.segment.total_length])),
                           q.segment.position(np.array([0.0, q.segment.total_length])))


def test_the_fix_history_knows_only_the_past_and_estimates_the_turn_rate():
    h = FixHistory(turn_baseline_m=20.0)
    with pytest.raises(WindowError):
        h.current_pose()
    R = 200.0
    for k in range(60):  # a left circle of radius 200 m, a vertex every 5 m
        a = k * 5.0 / R
        h.add(R * math.sin(a), R * (1.0 - math.cos(a)), a)
    assert h.known_m == pytest.approx(59 * 2 * R * math.sin(2.5 / R), rel=1e-9)
    assert h.turn_rate_per_m(0.5) == pytest.approx(1.0 / R, rel=0.01)
    with pytest.raises(WindowError, match="ahead"):
        h.pose(h.known_m + 1.0)
    h.set_current(*h.current_pose()[:2], h.current_pose()[2])
    assert h.pose(0.0)[:2] == pytest.approx((0.0, 0.0))


def test_bad_fixes_and_gaps_are_reported_and_nothing_is_decided_before_the_gv_moves():
    c = ch4_corridor(ch4_route("straight"))
    s = UnknownRouteSession(ArcPolicyPlanner(), c.width_m, c.footprint_m, c.d_map_m, V, 190.0)
    assert s.feed_fix(0.0, 0.0, 0.0) == [] and s.feed_fix(1.0, 0.1, 0.0) == []
    assert s.feed_fix(1.0, 5.0, 0.0) == [] and s.feed_fix(0.5, 5.0, 0.0) == []
    assert s.feed_fix(2.0, math.nan, 0.0) == []
    kinds = [e.kind for e in s.events]
    assert kinds == ["fix-rejected"] * 3
    for t in range(2, 12):
        s.feed_fix(float(t), V * t, 0.0)
    assert s.segments  # moving now: the arc policy flies
    s.feed_fix(30.0, V * 30.0, 0.0)
    assert s.events[-1].kind == "fix-gap" and "19.0 s" in s.events[-1].message


def test_the_replay_command_runs_the_arc_policy_when_the_route_is_unknown(tmp_path, capsys):
    from aheadcover.cli import main
    from aheadcover.io.routes import write_route

    c = ch4_corridor(ch4_route("s-curve-200", rho_m=200.0))
    route = tmp_path / "s.geojson"
    write_route(c.route, route)
    argv = ["replay", "--route", str(route), "--width", "300", "--footprint", "100",
            "--gv-speed", str(V), "--d-map", "500", "--startup-delay", "0", "--uav-speed",
            "194", "--cell", "10", "--route-known", "none", "--gv-profile", "stop-and-go:3,30",
            "--json"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["planner"] == "arc-policy" and d["coverage_fraction"] == 1.0
    assert d["gap_free_speed_mps"] == pytest.approx(_gap_free(c), rel=1e-9)
    assert d["gap_free_speed_mps"] < 194.0 and d["cells_premapped"] > 0
    assert "commanded_coverage_fraction" not in d
    # a UAV model flies the commands; figures and the log (issue 19's last options)
    png, gif, log = tmp_path / "u.png", tmp_path / "u.gif", tmp_path / "u.jsonl"
    assert main([*argv, "--vehicle", "multirotor", "--max-accel", "60", "--plot", str(png),
                 "--animate", str(gif), "--frames", "5", "--log", str(log)]) == 0
    flown = json.loads(capsys.readouterr().out)
    assert flown["vehicle"] == "multirotor" and flown["commanded_coverage_fraction"] == 1.0
    # what the model flew is scored: it lags the commands, never beyond the commanded score
    assert 0.5 < flown["coverage_fraction"] <= 1.0
    assert flown["uav_distance_m"] != pytest.approx(d["uav_distance_m"], rel=1e-6)
    assert png.stat().st_size > 10_000 and gif.read_bytes()[:3] == b"GIF"
    assert flown["plot"] == str(png) and flown["frames"] == 5
    recs = [json.loads(x) for x in log.read_text().splitlines()]
    kinds = [r["kind"] for r in recs]
    assert kinds[0] == "replay" and kinds[-1] == "summary" and "fix" in kinds and "uav" in kinds
    assert recs[-1]["coverage_fraction"] == flown["coverage_fraction"]
    assert kinds.count("fix") > 100 and kinds.count("uav") > 100


def test_a_gv_over_its_bound_is_reported_and_one_at_it_is_not():
    c, _, f = _case("random-5", "constant", 3.0, seed=5)  # exactly at V, noisy
    quiet = UnknownRouteSession(ArcPolicyPlanner(), c.width_m, c.footprint_m, c.d_map_m, V,
                                190.0)
    for t, x, y in zip(f.t_s.tolist(), f.x_m.tolist(), f.y_m.tolist(), strict=True):
        quiet.feed_fix(t, x, y)
    assert not [e for e in quiet.events if e.kind == "over-speed"]
    fast = parse_profile("surge:600,1200,1.4", V, c.length_m - c.d_map_m)
    g = synthesize_fixes(c.route, fast, 1.0, gps_noise_m=3.0, seed=5)
    loud = UnknownRouteSession(ArcPolicyPlanner(), c.width_m, c.footprint_m, c.d_map_m, V, 190.0)
    for t, x, y in zip(g.t_s.tolist(), g.x_m.tolist(), g.y_m.tolist(), strict=True):
        loud.feed_fix(t, x, y)
    over = [e for e in loud.events if e.kind == "over-speed"]
    ok = [e for e in loud.events if e.kind == "speed-ok"]
    t_surge = float(fast.time_at_m(600.0))
    assert len(over) == 1 and t_surge < over[0].t_s < t_surge + 30.0
    assert ok and ok[0].t_s > over[0].t_s and "above the bound 5.66" in over[0].message
