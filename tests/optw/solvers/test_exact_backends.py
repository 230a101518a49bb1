"""The exact backends (HiGHS, CP-SAT, Gurobi, the DSSR DP) against brute force and each other,
their time-limit labelling, solution documents and progress events."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from aheadcover.optw import STATUSES, solve
from aheadcover.optw.bruteforce import brute_force
from aheadcover.optw.feasibility import evaluate_route

from .._helpers import EXACT_METHODS, small_instances

INSTANCES = small_instances()
OPTIMA = {inst.name: brute_force(inst) for inst in INSTANCES}


@pytest.mark.parametrize("inst", INSTANCES, ids=lambda i: i.name)
@pytest.mark.parametrize(("backend", "formulation"), EXACT_METHODS)
def test_exact_backends_agree_with_brute_force(backend, formulation, inst):
    """Reward (5.1), finish choice (5.11), path length (5.10) and finish time (idle phase)
    all equal the lexicographic optimum over every feasible tour."""
    bf = OPTIMA[inst.name]
    sol = solve(inst, backend=backend, formulation=formulation, time_limit_s=30,
                warm_start=False)
    assert bf is not None
    assert sol.status == "optimal", sol.message
    assert evaluate_route(inst, sol.route).feasible
    assert sol.reward == bf.reward
    assert inst.finish_rank(sol.route[-1]) == bf.finish_rank
    assert sol.length == pytest.approx(bf.length, abs=1e-6)
    assert sol.finish_time == pytest.approx(bf.finish_time, abs=1e-6)
    assert sol.bound == sol.reward and sol.gap == 0.0
    assert [p.status for p in sol.phases] == ["optimal"] * 3


@pytest.mark.parametrize(("backend", "formulation"), EXACT_METHODS)
def test_infeasible_instance(backend, formulation):
    inst = INSTANCES[0]
    travel = inst.travel.copy()
    travel[0, :] = 1e6  # nothing, not even a finish, is reachable from the start
    sol = solve(inst.with_changes(travel=travel), backend=backend, formulation=formulation,
                time_limit_s=10, warm_start=False)
    assert sol.status == "infeasible"
    assert sol.route == () and not sol.feasible


def test_time_limited_run_is_never_optimal(pr01):
    """HiGHS cannot close pr01 in 2 s: the best route is returned, labelled as such."""
    sol = solve(pr01, backend="highs", time_limit_s=2.0, ils_time_s=0.3)
    assert sol.status == "feasible-time-limit"
    assert sol.gap > 0 and sol.bound > sol.reward
    assert evaluate_route(pr01, sol.route).feasible
    assert sol.runtime_s < 6.0
    assert sol.phases[0].status == "time-limit"
    assert [p.status for p in sol.phases[1:]] == ["skipped", "skipped"]


def test_cpsat_inexact_scaling_is_not_claimed_optimal():
    inst = INSTANCES[1]
    inst = inst.with_changes(travel=inst.travel + 1e-5)  # no power of ten <= 1e4 is exact
    sol = solve(inst, backend="cpsat", time_limit_s=10, warm_start=False)
    assert sol.status == "feasible"
    assert "restriction" in sol.message
    assert evaluate_route(inst, sol.route).feasible


def test_solution_to_dict_is_json(pr01):
    sol = solve(INSTANCES[0], backend="highs", time_limit_s=5)
    doc = json.loads(json.dumps(sol.to_dict()))
    assert doc["status"] in STATUSES and doc["route"][0] == 0
    assert len(doc["arrival_times"]) == len(doc["route"])
    assert {p["name"] for p in doc["phases"]} == {"reward", "length", "idle"}


def test_progress_hook_and_silence(capfd):
    events = []
    solve(INSTANCES[3], backend="cpsat", time_limit_s=5, progress=events.append)
    kinds = {e["event"] for e in events}
    assert {"warm-start", "phase-start", "phase-end"} <= kinds
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_highs_banner_does_not_reach_stdout():
    code = ("from aheadcover.optw import solve\n"
            "from aheadcover.optw.generate import random_small_instance\n"
            "s = solve(random_small_instance(5, 0), backend='highs', time_limit_s=5)\n"
            "import sys; sys.stderr.write(s.status)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True)
    assert res.stdout == ""
    assert res.stderr.strip().endswith("optimal")


def test_reward_only_phase_bound_is_valid():
    for inst in INSTANCES[:4]:
        sol = solve(inst, backend="highs", phases=("reward",), time_limit_s=10)
        assert sol.status == "optimal"
        assert sol.reward == OPTIMA[inst.name].reward
        assert math.isfinite(sol.bound) and sol.bound == sol.reward


@pytest.mark.parametrize("seed", range(4))
def test_dp_and_milp_agree_beyond_brute_force(seed):
    """20-vertex thesis-like graphs (too big to enumerate): two independent exact methods
    prove the same optimal reward."""
    from aheadcover.optw.generate import random_instance

    inst = random_instance(10, seed, route_length_m=1500.0, v_uav_mps=3.0)
    dp = solve(inst, backend="dp", time_limit_s=30, phases=("reward",))
    milp = solve(inst, backend="highs", time_limit_s=30, phases=("reward",))
    assert dp.status == milp.status == "optimal"
    assert dp.reward == milp.reward
