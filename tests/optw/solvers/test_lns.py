"""The labelling heuristic (``solvers/_heuristic_labelling.py``), the segment LNS and hybrid
search (``solvers/_hybrid.py``; public names in ``solvers/dplns.py``) and the ``heuristic``
backend's default ``lns`` formulation."""

from __future__ import annotations

import math
import time

import pytest

from aheadcover.optw import solve
from aheadcover.optw.bruteforce import brute_force
from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.io import read_optw
from aheadcover.optw.solvers.dplns import hybrid_search, labelling_heuristic, route_objective, segment_improve
from aheadcover.optw.solvers.heuristic import iterated_local_search

from .._helpers import small_instances
from ..test_benchmarks_pr import BEST_KNOWN, PR_DATA

INSTANCES = small_instances()
OPTIMA = {inst.name: brute_force(inst) for inst in INSTANCES}


@pytest.mark.parametrize("ng", [0, 4])
def test_labelling_heuristic_is_feasible_and_bounded_by_brute_force(ng):
    """Pairs (one direction per line), several finishes: every route is checked feasible,
    never better than the optimum, and the reduced dominance still finds most optima."""
    hits = 0
    for inst in INSTANCES:
        route = labelling_heuristic(inst, time.monotonic() + 5.0, ng=ng)
        bf = OPTIMA[inst.name]
        assert route is not None and bf is not None
        ev = evaluate_route(inst, route)
        assert ev.feasible, ev.violations
        assert ev.reward <= bf.reward
        hits += ev.reward == bf.reward
    assert hits >= len(INSTANCES) - 3


def test_segment_over_the_whole_route_is_exact():
    """Re-optimising the segment from the start to the finish solves the instance."""
    for inst in INSTANCES:
        bf = OPTIMA[inst.name]
        assert bf is not None
        route = (0, bf.route[-1])  # the empty route to the optimum's finish
        if not evaluate_route(inst, route).feasible:
            continue
        new, proven = segment_improve(inst, route, 0, 1, 10.0)
        assert proven
        assert evaluate_route(inst, new).feasible
        # same finish kept: the optimum over routes ending there, at least bf's reward
        assert evaluate_route(inst, new).reward == bf.reward


def test_segment_improve_never_worsens_and_keeps_the_outside():
    pr02 = read_optw(PR_DATA / "pr02.txt")
    route = iterated_local_search(pr02, time_limit_s=0.5, seed=0)
    assert route is not None
    before = route_objective(pr02, route)
    new, _ = segment_improve(pr02, route, 3, 9, 5.0)
    assert route_objective(pr02, new) >= before
    assert new[:4] == route[:4] and new[-(len(route) - 9):] == route[9:]
    assert evaluate_route(pr02, new).feasible


def test_labelling_pass_reaches_99_percent_of_best_known_on_pr02():
    """pr02 (m = 1, 96 customers, best known 404, proven by our DP): the ``(tau, rho)``
    labelling pass run to its end (deterministic: no deadline reached) gets >= 99 %, and the
    segment LNS started from it keeps at least that. How soon the default backend gets there
    is a speed target, measured in BENCHMARKS.md ("OPTW heuristic within 6 s"), not here:
    under coverage beside another worker the machine runs the pass 2-3x slower."""
    pr02 = read_optw(PR_DATA / "pr02.txt")
    lab = labelling_heuristic(pr02, math.inf)
    assert lab is not None
    ev = evaluate_route(pr02, lab)
    assert ev.feasible and 0.99 * BEST_KNOWN["pr02"] <= ev.reward <= BEST_KNOWN["pr02"]
    better = hybrid_search(pr02, time.monotonic() + 1.0, start=lab)
    assert better is not None and evaluate_route(pr02, better).feasible
    assert route_objective(pr02, better) >= route_objective(pr02, lab)


def test_lns_backend_is_labelled_feasible_and_bounded_on_pr02():
    """The heuristic backend's solution: feasible, labelled ``lns``, never above the best
    known (proven optimal), under its own bound, and back within the time limit."""
    pr02 = read_optw(PR_DATA / "pr02.txt")
    sol = solve(pr02, backend="heuristic", time_limit_s=3.0, phases=("reward",), seed=0)
    assert sol.status == "feasible" and sol.method == "lns"
    assert evaluate_route(pr02, sol.route).feasible
    assert sol.reward <= BEST_KNOWN["pr02"] <= sol.bound
    assert sol.runtime_s < 3.0 + 1.0


def test_hybrid_search_respects_the_deadline_and_a_start_route():
    inst = INSTANCES[0]
    start = iterated_local_search(inst, time_limit_s=0.2, seed=0)
    assert start is not None
    t0 = time.monotonic()
    route = hybrid_search(inst, t0 + 1.0, start=start)
    assert time.monotonic() - t0 < 3.0
    assert route is not None
    assert route_objective(inst, route) >= route_objective(inst, start)
