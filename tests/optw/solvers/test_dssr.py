"""The ``dp`` backend: the exact DSSR labelling DP (``solvers/_dssr.py``) and its ``hybrid``
formulation (``HybridEngine`` in ``solvers/_hybrid.py``: heuristics around the exact DSSR)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from aheadcover.optw import solve
from aheadcover.optw.bruteforce import brute_force
from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.io import read_optw
from aheadcover.optw.solvers.base import SolveRequest
from aheadcover.optw.solvers.labelling import DssrEngine

from .._helpers import small_instances
from ..test_benchmarks_pr import PR_DATA

INSTANCES = small_instances()
OPTIMA = {inst.name: brute_force(inst) for inst in INSTANCES}


def test_pr01_reaches_best_known_308_proven_optimal(pr01):
    """pr01, m = 1: best known score 308 (Righini & Salani), proven by the DSSR DP."""
    sol = solve(pr01, backend="dp", time_limit_s=60.0, phases=("reward",))
    assert sol.status == "optimal", sol.message
    assert sol.reward == 308 and sol.bound == 308 and sol.gap == 0.0
    assert evaluate_route(pr01, sol.route).feasible


def test_c101_reaches_320_all_phases(c101):
    sol = solve(c101, backend="dp", time_limit_s=60.0)
    assert sol.status == "optimal" and sol.reward == 320
    assert sol.length <= sol.finish_time - c101.start_time + 1e-9


@pytest.mark.parametrize("inst", INSTANCES, ids=lambda i: i.name)
def test_classic_dssr_from_an_empty_critical_set(inst):
    """The DP with decremental state-space relaxation started from Theta = {} (repeated
    lines become critical one iteration at a time) reaches the same optimum."""
    bf = OPTIMA[inst.name]
    sol = solve(inst, backend="dp", warm_start=False, time_limit_s=30, dssr_init="none")
    assert sol.status == "optimal"
    assert (sol.reward, inst.finish_rank(sol.route[-1])) == (bf.reward, bf.finish_rank)
    assert sol.length == pytest.approx(bf.length, abs=1e-6)
    assert sol.finish_time == pytest.approx(bf.finish_time, abs=1e-6)


def test_completion_bound_is_valid_along_an_optimal_route():
    """The bound after each position of an optimal route covers what the route still
    collects afterwards."""
    for inst in INSTANCES[:6]:
        bf = brute_force(inst)
        assert bf is not None
        req = SolveRequest(formulation="dssr", time_limit_s=5, phases=("reward",), seed=0,
                           threads=1, deadline=time.monotonic() + 5)
        eng = DssrEngine(inst, req)
        ev = evaluate_route(inst, bf.route)
        w = eng.ro.w_v
        for k in range(1, len(bf.route) - 1):
            rest = float(w[list(bf.route[k + 1:-1])].sum() - eng.ro.w_z[bf.route[-1]])
            ub = eng.completion_bound(np.array([bf.route[k]]), np.array([ev.start[k]]))[0]
            assert ub >= rest - 1e-9


@pytest.mark.parametrize("inst", INSTANCES[:4], ids=lambda i: i.name)
def test_hybrid_agrees_with_brute_force(inst):
    """All three phases proven, with the lexicographic optimum of brute force."""
    bf = brute_force(inst)
    assert bf is not None
    sol = solve(inst, backend="dp", formulation="hybrid", time_limit_s=4, warm_start=False)
    assert sol.status == "optimal", sol.message
    assert sol.method == "dp-hybrid"
    assert sol.reward == bf.reward
    assert sol.length == pytest.approx(bf.length, abs=1e-6)
    assert sol.finish_time == pytest.approx(bf.finish_time, abs=1e-6)


def test_hybrid_proves_pr01():
    pr01 = read_optw(PR_DATA / "pr01.txt")
    sol = solve(pr01, backend="dp", formulation="hybrid", time_limit_s=20, phases=("reward",))
    assert sol.status == "optimal", sol.message
    assert sol.reward == 308 and sol.bound == 308


def test_time_limited_hybrid_is_not_optimal_and_keeps_a_valid_bound():
    """pr06 (288 customers) cannot be proven in 4 s: feasible-time-limit, checked route,
    and a bound from the exact run that is at least the score."""
    pr06 = read_optw(PR_DATA / "pr06.txt")
    t0 = time.monotonic()
    sol = solve(pr06, backend="dp", formulation="hybrid", time_limit_s=4.0, phases=("reward",),
                ils_time_s=0.3)
    assert time.monotonic() - t0 < 15.0
    assert sol.status == "feasible-time-limit"
    assert evaluate_route(pr06, sol.route).feasible
    assert sol.bound >= sol.reward > 0
    assert sol.gap > 0
