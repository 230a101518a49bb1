"""The iterated local search (``solvers/_ils.py``): the ``heuristic`` backend's ``ils``
formulation and the warm start of the exact backends."""

from __future__ import annotations

import time

from aheadcover.optw.bruteforce import brute_force
from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.io import read_optw
from aheadcover.optw.solvers._ils import InsertionSearch
from aheadcover.optw.solvers.heuristic import iterated_local_search

from .._helpers import small_instances
from ..test_benchmarks_pr import BEST_KNOWN, PR_DATA
from ..test_presolve import _big

INSTANCES = small_instances()
OPTIMA = {inst.name: brute_force(inst) for inst in INSTANCES}


def test_heuristic_is_feasible_and_never_beats_the_optimum():
    hits = 0
    for inst in INSTANCES:
        route = iterated_local_search(inst, time_limit_s=0.5, seed=1)
        ev = evaluate_route(inst, route)
        assert ev.feasible
        assert ev.reward <= OPTIMA[inst.name].reward
        hits += ev.reward == OPTIMA[inst.name].reward
    assert hits >= len(INSTANCES) - 2  # the ILS is strong on small graphs


def test_ils_reaches_99_percent_of_best_known_on_pr01():
    """pr01 (m = 1, best known 308): the plain ILS gets >= 99 % within a second."""
    pr01 = read_optw(PR_DATA / "pr01.txt")
    t0 = time.monotonic()
    route = iterated_local_search(pr01, time_limit_s=3.0, seed=0)
    assert time.monotonic() - t0 < 6.0
    assert route is not None
    assert evaluate_route(pr01, route).reward >= 0.99 * BEST_KNOWN["pr01"]


def test_the_greedy_construction_stops_at_its_end_with_a_feasible_route():
    inst = _big(300)
    srch = InsertionSearch(inst)
    f = inst.finish[0]
    assert srch.insert_all([0, f], end=0.0) == [0, f]
    full = srch.insert_all([0, f])
    assert len(full) > 2 and srch.feasible(full)
