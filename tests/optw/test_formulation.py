"""The solver-neutral models: validity of every row on every feasible route, and the
readings of the thesis' loose points."""

from __future__ import annotations

import numpy as np
import pytest

from aheadcover.optw import solve
from aheadcover.optw.bruteforce import brute_force, enumerate_routes
from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.formulation import build_model, reward_objective
from aheadcover.optw.instance import OPTWInstance

from ._helpers import small_instances


@pytest.mark.parametrize("inst", small_instances()[:6], ids=lambda i: i.name)
@pytest.mark.parametrize("kind", ["thesis", "strong"])
def test_every_feasible_route_satisfies_every_row(inst, kind):
    """No constraint (including the valid inequalities) cuts off a feasible route, and
    decode(encode(route)) is the route."""
    model = build_model(inst, kind)
    n_checked = 0
    for route, _, _, _ in enumerate_routes(inst):
        ev = evaluate_route(inst, route)
        x = model.encode(route, ev.start)
        assert x is not None, route
        assert model.lp.max_violation(x) <= 1e-7, (route, kind)
        assert model.decode(x) == list(route)
        n_checked += 1
    assert n_checked > 10


@pytest.mark.parametrize("inst", small_instances()[:6], ids=lambda i: i.name)
def test_strong_model_is_smaller(inst):
    thesis, strong = build_model(inst, "thesis"), build_model(inst, "strong")
    assert len(strong.arc_tail) < len(thesis.arc_tail)
    tags = set(strong.lp.row_tag)
    assert {"5.4", "5.5", "5.7", "5.12", "VI-budget"} <= tags
    assert "VI-budget" not in thesis.lp.row_tag


def test_thesis_row_counts():
    inst = small_instances()[0]
    m = build_model(inst, "thesis")
    n_cust, n_fin = len(inst.customers), len(inst.finish)
    tags = list(m.lp.row_tag)
    assert tags.count("5.5") == 2 * n_cust
    assert tags.count("5.12") == 1 + n_fin
    assert tags.count("5.7") == len(m.arc_tail)  # one big-M row per arc, M = 2 T_max
    # arcs: start -> customers and finishes, customer -> other customers and finishes
    assert len(m.arc_tail) == (n_cust + n_fin) + n_cust * (n_cust - 1 + n_fin)


def test_penalties_never_trade_reward():
    """(5.11): the largest penalty is worth less than one unit of reward resolution."""
    inst = small_instances()[2]  # three finishes
    ro = reward_objective(inst)
    assert len(inst.finish) == 3 and ro.integral
    nonzero = ro.w_v[ro.w_v > 0]
    assert ro.max_penalty < np.min(nonzero)
    assert ro.reward_bound(float(nonzero.sum()) - 1) == inst.reward.sum()


def _big_travel_instance() -> OPTWInstance:
    """An arc longer than T_max between two windows makes M = 2 T_max too small."""
    travel = np.array([[0, 1, 1, 1], [1, 0, 13, 1], [1, 1, 0, 1], [1, 1, 1, 0]], float)
    return OPTWInstance(open=[0, 9, 0, 0], close=[0, 10, 1, 10], service=[0, 0, 0, 0],
                        reward=[0, 5, 3, 0], travel=travel, finish=(3,), t_max=10.0)


def test_thesis_big_m_counterexample():
    """(5.7) with M = 2 T_max: u_1 + s_1 + t_12 - u_2 <= M must hold even with x_12 = 0,
    i.e. 9 + 13 - 1 <= 20 fails for every schedule: the thesis MILP is infeasible
    although routes exist. The per-arc M of the strong formulation is exact."""
    inst = _big_travel_instance()
    bf = brute_force(inst)
    assert bf is not None and bf.reward == 8  # 0 -> 2 -> 1 -> 3
    thesis = solve(inst, formulation="thesis", warm_start=False, time_limit_s=10)
    assert thesis.status == "infeasible"
    strong = solve(inst, formulation="strong", warm_start=False, time_limit_s=10)
    assert strong.status == "optimal" and strong.reward == bf.reward


def test_fixing_only_the_reward_would_change_the_finish():
    """Literal (5.9) fixes the reward only; the length phase may then move to a finish with a
    larger penalty P_f. Fixing the whole (5.11) value keeps the preferred finish."""
    from aheadcover.optw.generate import random_small_instance

    inst = random_small_instance(7, 127, n_finish=3)
    routes = list(enumerate_routes(inst))
    best = max(r[1] for r in routes)
    shortest = min((r for r in routes if r[1] == best), key=lambda r: r[2])
    sol = solve(inst, backend="highs", warm_start=False, time_limit_s=10)
    assert sol.reward == best
    assert inst.finish_rank(shortest[0][-1]) == 3  # what reward-only fixing would pick
    assert inst.finish_rank(sol.route[-1]) == 2 and sol.length > shortest[2]


def test_empty_tour_is_allowed():
    """Literal (5.4) sums x_0i over customers only, so the tour must visit one; with the
    direct arc start -> finish an instance without reachable customer is solved (reward 0)."""
    travel = np.array([[0, 2, 2, 1], [1, 0, 1, 1], [1, 1, 0, 1], [1, 1, 1, 0]], float)
    inst = OPTWInstance(open=[0, 0, 0, 0], close=[0, 1, 1, 10], service=[0, 1, 1, 0],
                        reward=[0, 5, 3, 0], travel=travel, finish=(3,), t_max=10.0)
    for kind in ("thesis", "strong"):
        sol = solve(inst, formulation=kind, warm_start=False, time_limit_s=10)
        assert sol.status == "optimal" and sol.route == (0, 3) and sol.reward == 0
