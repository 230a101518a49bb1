"""Every planner is re-entrant: a planner holds options only, each plan its own state.

The same planner object plans two corridors one after the other, interleaved window step by
window step, and on two threads at once; the plans are the same every time (issue 17).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.base import RouteWindow, WindowPlanner
from aheadcover.plans.plan import Plan, TeamPlan
from aheadcover.plans.predictive import ArcPolicyPlanner, NaiveLawnmowerPlanner
from aheadcover.plans.registry import PLANNERS, make_planner
from aheadcover.plans.turns import TurnAwarePlanner

# short corridors: the trimmed family takes seconds per plan (issue 21)
W, F, V = 200.0, 80.0, 5.0
SPEED = 30.0


def _corridors() -> tuple[Corridor, Corridor]:
    a = Route.from_primitives([("straight", 30.0), ("arc", 120.0, 0.7), ("arc", 150.0, -0.5),
                               ("straight", 20.0)])
    b = Route.from_primitives([("straight", 20.0), ("arc", 110.0, -0.9), ("straight", 40.0),
                               ("arc", 200.0, 0.4)])
    return Corridor(a, W, V, F), Corridor(b, W, V, F)


def _key(plan: Plan | TeamPlan) -> list[np.ndarray]:
    plans = plan.plans if isinstance(plan, TeamPlan) else (plan,)
    out = []
    for p in plans:
        out += [p.path.x0, p.path.y0, p.path.heading0, p.path.curvature, p.path.length,
                p.start_time_s]
    return out


def _same(p: Plan | TeamPlan, q: Plan | TeamPlan) -> bool:
    kp, kq = _key(p), _key(q)
    return len(kp) == len(kq) and all(np.array_equal(x, y) for x, y in zip(kp, kq, strict=True))


PLANNER_CASES = {
    **{name: (lambda name=name: make_planner(name)) for name in PLANNERS},
    "conformal-x2": lambda: make_planner("conformal", uavs=2),
    "trimmed+dubins": lambda: TurnAwarePlanner(make_planner("trimmed"), 40.0),
}


@pytest.mark.parametrize("case", sorted(PLANNER_CASES))
def test_a_planner_plans_two_corridors_alike_in_any_order_and_on_two_threads(case):
    pl = PLANNER_CASES[case]()
    ca, cb = _corridors()
    alone_a = PLANNER_CASES[case]().plan(ca, SPEED)
    alone_b = PLANNER_CASES[case]().plan(cb, SPEED)
    assert not _same(alone_a, alone_b)  # the corridors differ: the test is not vacuous
    # one planner, one corridor after the other (b first: a was planned by another object)
    assert _same(pl.plan(cb, SPEED), alone_b) and _same(pl.plan(ca, SPEED), alone_a)
    # two threads at once on the same planner
    with ThreadPoolExecutor(2) as ex:
        got = list(ex.map(lambda c: pl.plan(c, SPEED), [cb, ca]))
    assert _same(got[0], alone_b) and _same(got[1], alone_a)


@pytest.mark.parametrize("name", ["conformal", "trimmed"])
def test_two_runs_of_one_planner_interleaved_step_by_step(name):
    """Two online runs of the same planner, their windows advanced in turn: each run commits
    exactly what it commits alone."""
    pl = make_planner(name)
    assert isinstance(pl, WindowPlanner)
    ca, cb = _corridors()
    runs = [pl.start(ca), pl.start(cb)]
    windows = [RouteWindow(c.route, pl.default_lookahead_m(c)) for c in (ca, cb)]
    got: list[list] = [[], []]
    while not all(w.is_complete for w in windows):
        for k in (0, 1):
            got[k].extend(runs[k].update(windows[k]))
            if not windows[k].is_complete:
                windows[k].advance_to(windows[k].known_m + runs[k].step_m)
    for k in (0, 1):
        got[k].extend(runs[k].update(windows[k]))
    for k, c in enumerate((ca, cb)):
        alone = pl.commitments(c)
        assert len(got[k]) == len(alone) > 4
        for x, y in zip(got[k], alone, strict=True):
            assert x.label == y.label and x.info_s == y.info_s
            assert np.array_equal(x.segment.piece_ends(), y.segment.piece_ends())


@pytest.mark.parametrize("cls", [ArcPolicyPlanner, NaiveLawnmowerPlanner])
def test_past_only_planners_are_reentrant(cls):
    def corridor(route: Route) -> Corridor:
        return Corridor(route, 300.0, V, 100.0, 500.0, startup_delay_s=0.0)

    ca = corridor(Route.from_primitives([("straight", 700.0), ("arc", 300.0, 0.8)]))
    cb = corridor(Route.from_primitives([("straight", 600.0), ("arc", 250.0, -1.0)]))
    pl = cls()
    alone = [cls().plan(c, 350.0) for c in (ca, cb)]
    with ThreadPoolExecutor(2) as ex:
        got = list(ex.map(lambda c: pl.plan(c, 350.0), [ca, cb, cb, ca]))
    assert _same(got[0], alone[0]) and _same(got[3], alone[0])
    assert _same(got[1], alone[1]) and _same(got[2], alone[1])


def test_the_refined_cuts_are_in_the_plan_not_on_the_planner():
    pl = make_planner("refined")
    ca, _ = _corridors()
    plan = pl.plan(ca, 24.0)
    assert isinstance(plan.info["cuts"], tuple)
    assert not hasattr(pl, "cuts")
    saved = sum(c.saved_m for c in plan.info["cuts"])
    trimmed = make_planner("trimmed").plan(ca, 24.0)
    assert plan.distance_m == pytest.approx(trimmed.distance_m - saved)


def test_plans_by_speed_only_times_a_speed_independent_geometry():
    """The trimmed plan at any speed is the same path; only its timing changes."""
    pl = make_planner("trimmed")
    ca, _ = _corridors()
    at = pl.plans_by_speed(ca)
    slow, fast = at(20.0), at(60.0)
    assert np.array_equal(slow.path.piece_ends(), fast.path.piece_ends())
    assert _same(fast, pl.plan(ca, 60.0))
    assert fast.end_time_s < slow.end_time_s
