"""The refined planner online and live (issue 19): its run gives the offline plan, and a live
session with it covers what the offline plan at the GV's speed bound covers, for a GV that
keeps to the bound, stops or slows down."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.live.profiles import parse_profile
from aheadcover.live.replay import replay
from aheadcover.live.session import LiveOptions, bound_timing
from aheadcover.plans.base import (
    collect_commitments,
    for_live,
    is_online,
    start_online,
    timed_plan,
)
from aheadcover.plans.refined import LIVE_DECISION_LAG_S, RefinedPlanner, RefinedRun, schedule
from aheadcover.plans.trimmed import TrimmedPlanner
from aheadcover.routes.generators import s_curve
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate

W, F, V = 400.0, 100.0, 5.0


@pytest.fixture(scope="module")
def scurve():
    """The radius-w/2 S-curve (refined cuts several tooth pairs on it) and its trimmed plan."""
    c = Corridor(s_curve(W / 2, length_m=1000.0, lead_in_m=100.0), W, V, F)
    ref = RefinedPlanner()
    return c, ref, ref.trimmed.commitments(c)


def _recorded(ref: RefinedPlanner, base, lag_s: float = 0.0):
    """``ref`` whose trimmed run replays ``base`` (the trimmed plan does not depend on time)."""

    class Replayed(TrimmedPlanner):
        def start(self, corridor):
            return _Replay(super().start(corridor).step_m, base)

    class _Replay:
        def __init__(self, step_m, commits):
            self.step_m, self.commits, self.i = step_m, list(commits), 0

        def update(self, window):
            out = []
            while self.i < len(self.commits) and (
                    window.is_complete or self.commits[self.i].info_s <= window.known_m + 1e-9):
                out.append(self.commits[self.i])
                self.i += 1
            return out

    pl = RefinedPlanner(decision_lag_s=lag_s)
    pl.trimmed = Replayed()
    return pl


def _joined(plan):
    """The plan's flight as positions every 0.05 s (pieces of one line are one line)."""
    t = np.arange(0.0, plan.end_time_s, 0.05)
    x, y, _ = plan.pose_at(t)
    return t, x, y


@pytest.mark.parametrize("v", [24.0])
def test_the_online_run_gives_the_offline_plan(scurve, v):
    """Driven over the corridor, the run makes the offline refine's cuts and its flight, exactly;
    tooth A comes in pieces whose information never runs ahead of the window."""
    c, ref, base = scurve
    pl = _recorded(ref, base)
    offline = pl.plans_by_speed(c, base=base)(v)
    run = pl.start_at(c, v)
    assert isinstance(run, RefinedRun) and is_online(pl)
    la = pl.default_lookahead_m(c)
    com = collect_commitments(run, c, la)
    online = timed_plan(com, c, v, la, "refined")
    cuts = offline.info["cuts"]
    assert len(cuts) >= 1 and [(k.connection, k.a_m, k.b_m) for k in run.cuts] == [
        (k.connection, k.a_m, k.b_m) for k in cuts]
    _, x1, y1 = _joined(offline)
    _, x2, y2 = _joined(online)
    assert abs(offline.end_time_s - online.end_time_s) < 1e-6
    assert np.max(np.hypot(x1 - x2, y1 - y2)) < 1e-6
    # more pieces than offline (A in pieces), the same length
    assert online.start_time_s.size > offline.start_time_s.size
    assert online.distance_m == pytest.approx(offline.distance_m, abs=1e-6)


def test_pieces_need_what_the_uav_on_the_bound_schedule_knows(scurve):
    """Each piece of a tooth needs at most the route known when the UAV, on the schedule, reaches
    the piece's start: at the offline plan's own times no piece ever waits."""
    c, ref, base = scurve
    pl = _recorded(ref, base)
    v = 26.0
    la = pl.default_lookahead_m(c)
    com = collect_commitments(pl.start_at(c, v), c, la)
    starts, _, _ = schedule([m.segment for m in com], [m.info_s for m in com], c, v, la)
    ends = starts[:-1] + np.array([m.segment.total_length for m in com[:-1]]) / v
    waits = starts[1:] - ends
    # a wait only where the trimmed plan itself waits (a traversal's start, never inside a tooth)
    inside = np.array([a.label == b.label == "traversal" for a, b in itertools.pairwise(com)])
    assert inside.any() and np.all(waits[inside] < 1e-6)


@pytest.mark.parametrize("profile", ["stop:80,40", "sine:0.3,90"])
def test_live_refined_covers_what_the_bound_plan_covers(scurve, profile):
    """At the offline refined plan's speed for the GV at the bound, the live session covers every
    cell that plan covers, whatever the GV does under the bound (5 m cells)."""
    c, ref, base = scurve
    pl = _recorded(ref, base, LIVE_DECISION_LAG_S)
    motion = parse_profile(profile, V, c.length_m, start_delay_s=c.delay_s)
    v_max = motion.max_speed_mps
    fast = Corridor(c.route, W, v_max, F)
    ras_fast = rasterize(fast, 5.0)
    v = 26.0
    offline = pl.plans_by_speed(fast, base=base)(v)
    bound_cov = simulate(offline, ras_fast).coverage_fraction
    res = replay(c, pl, v, motion, cell_m=5.0, options=LiveOptions(gv_max_speed_mps=v_max))
    assert res.live.coverage_fraction >= bound_cov - 1e-9, (res.live.coverage_fraction, bound_cov)
    assert res.live_max_uav_gv_distance_m <= 1500.0
    # the cuts were made live, each as the offline plan at the bound makes it: the same flight
    assert offline.info["cuts"]
    assert res.live.plan.distance_m == pytest.approx(offline.distance_m, abs=1e-6)
    assert res.live.plan.distance_m < sum(m.segment.total_length for m in base) - 1.0


def test_start_online_and_bound_timing():
    c = Corridor(s_curve(W / 2, length_m=600.0, lead_in_m=100.0), W, V, F)
    b = bound_timing(c, 6.5)
    assert b.gv_speed_mps == 6.5 and b.delay_s == pytest.approx(F / 6.5) and b.route is c.route
    run = start_online(RefinedPlanner(), c, 30.0, b)
    assert isinstance(run, RefinedRun) and run.corridor is b
    assert not isinstance(start_online(TrimmedPlanner(), c, 30.0, b), RefinedRun)
    assert not is_online(object()) and isinstance(ArcPath, type)


def test_for_live_sets_the_decision_lag_and_leaves_other_planners_alone():
    ref = RefinedPlanner()
    live = for_live(ref)
    assert isinstance(live, RefinedPlanner) and live is not ref
    assert live.decision_lag_s == LIVE_DECISION_LAG_S and ref.decision_lag_s == 0.0
    slower = RefinedPlanner(decision_lag_s=5.0)
    assert for_live(slower) is slower
    trimmed = TrimmedPlanner()
    assert for_live(trimmed) is trimmed


def test_replay_and_min_speed_live_with_the_refined_planner(tmp_path, capsys):
    """`min-speed --live` gives a speed at which `replay --planner refined` covers what it
    promises; a planner that is not online is one line, exit 2."""
    import json

    from aheadcover.cli import main

    route = tmp_path / "r.csv"  # the plumbing: the coverage is the library tests' business
    route.write_text("x_m,y_m\n0,0\n700,0\n")
    base = ["--route", str(route), "--width", "400", "--footprint", "100", "--gv-speed", "5",
            "--cell", "10", "--planner", "refined", "--json", "--quiet"]
    assert main(["min-speed", *base, "--tolerance", "0.5", "--live"]) == 0
    live = json.loads(capsys.readouterr().out)["min_uav_speed_mps"]
    assert main(["replay", *base, "--uav-speed", f"{live + 0.5:.2f}", "--gv-profile",
                 "stop:60,30"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["planner"] == "refined" and d["coverage_fraction"] >= 0.995
    assert main(["replay", *base[:-4], "--planner", "lawnmower", "--uav-speed", "30"]) == 2
    assert "online planner" in capsys.readouterr().err


def test_a_tooth_given_in_pieces_is_commanded_as_one_stretch():
    """Waypoints of a line flown as 2 m pieces back to back equal those of the line itself; a
    wait between two pieces is still a hover."""
    from aheadcover.live.session import plan_waypoints
    from aheadcover.plans.plan import Plan

    whole = Plan.from_segments([ArcPath.line((0.0, 0.0), (100.0, 0.0))], ["traversal"], 10.0,
                               [0.0])
    xs = np.arange(0.0, 101.0, 2.0)
    pieces = [ArcPath.line((a, 0.0), (b, 0.0)) for a, b in itertools.pairwise(xs)]
    split = Plan.from_segments(pieces, ["traversal"] * len(pieces), 10.0,
                               [0.2 * i for i in range(len(pieces))])
    a, b = plan_waypoints(whole, 0.0, 30.0), plan_waypoints(split, 0.0, 30.0)
    assert len(a) == len(b) == 6
    for p, q in zip(a, b, strict=True):
        assert (p.t_s, p.x_m, p.y_m, p.speed_mps) == pytest.approx((q.t_s, q.x_m, q.y_m,
                                                                    q.speed_mps))
    waits = [0.2 * i + (1.0 if i >= 25 else 0.0) for i in range(len(pieces))]
    held = plan_waypoints(Plan.from_segments(pieces, ["traversal"] * len(pieces), 10.0, waits),
                          0.0, 30.0)
    hover = [w for w in held[:-1] if w.speed_mps == 0.0]  # the last one: the plan's end
    assert hover and all(w.x_m == pytest.approx(50.0) for w in hover)
