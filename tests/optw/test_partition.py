"""Section 5.4: Lemma 5.4.1, Propositions 5.4.2 and 5.4.3, the min-max DP (5.17), and
the solve-time split of 5.5."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aheadcover.errors import ParameterError
from aheadcover.optw.bruteforce import brute_force
from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.generate import random_instance
from aheadcover.optw.partition import (
    TimeBudget,
    candidate_cuts,
    cut_is_exact,
    min_max_cuts,
    solve_exact_dnc,
    solve_limited_loss,
)

SETTINGS = settings(derandomize=True, deadline=None, max_examples=60,
                    suppress_health_check=[HealthCheck.too_slow])


@st.composite
def thesis_graphs(draw):
    """Small thesis-like graphs (<= 8 customer vertices) on routes long enough to cut."""
    return random_instance(
        draw(st.integers(2, 4)), draw(st.integers(0, 10**6)),
        route_length_m=draw(st.sampled_from([1200.0, 2000.0, 3000.0])),
        v_uav_mps=draw(st.sampled_from([2.0, 3.0, 5.0])),
        n_finish=draw(st.integers(1, 2)))


def _sides(inst, t):
    tw = inst.tightened_windows()
    cust = inst.customers[tw.alive[inst.customers]]
    lower = {0, *(int(v) for v in cust[tw.close[cust] <= t])}
    return lower


@SETTINGS
@given(thesis_graphs())
def test_lemma_541_single_edge(inst):
    """At every exact cut the optimal route crosses from L_t to U_t exactly once and never
    back (Lemma 5.4.1)."""
    bf = brute_force(inst)
    assert bf is not None
    for cut in candidate_cuts(inst)[:-1]:
        if cut.loss == 0 and not cut.marked:
            assert cut_is_exact(inst, cut.time)
            lower = _sides(inst, cut.time)
            side = [v in lower for v in bf.route]
            crossings = sum(a and not b for a, b in itertools.pairwise(side))
            back = sum(b and not a for a, b in itertools.pairwise(side))
            assert (crossings, back) == (1, 0)


@SETTINGS
@given(thesis_graphs(), st.booleans())
def test_prop_542_exact_dnc_is_optimal(inst, tighten):
    """Proposition 5.4.2: the Divide and Conquer optimum equals the unpartitioned one."""
    bf = brute_force(inst)
    sol = solve_exact_dnc(inst, backend="dp", time_limit_s=20, tighten=tighten)
    assert sol.status == "optimal", sol.message
    assert evaluate_route(inst, sol.route).feasible
    assert sol.reward == bf.reward


def test_exact_cuts_do_occur():
    """The property above is not vacuous: these graphs do get cut."""
    n_cut = 0
    for seed in range(20):
        inst = random_instance(4, seed, route_length_m=3000.0, v_uav_mps=3.0)
        sol = solve_exact_dnc(inst, backend="highs", time_limit_s=20)
        n_cut += int(sol.message.split()[0]) > 1
        assert sol.reward == brute_force(inst).reward
    assert n_cut >= 5


@SETTINGS
@given(thesis_graphs(), st.sampled_from([0.0, 0.1, 0.3, 0.5]),
       st.sampled_from(["violators", "close-order"]))
def test_prop_543_limited_loss_bound(inst, rho, marking):
    """Proposition 5.4.3: R(S) >= R(S*) - rho * R_T, and the reported bound is valid."""
    bf = brute_force(inst)
    sol = solve_limited_loss(inst, rho, backend="dp", time_limit_s=20, marking=marking)
    assert sol.feasible, sol.message
    assert evaluate_route(inst, sol.route).feasible
    assert sol.reward >= bf.reward - rho * inst.reward_total - 1e-9
    assert sol.reward <= bf.reward <= sol.bound


def test_limited_loss_partitions_more_than_exact():
    inst = random_instance(30, 3)
    exact = [c for c in candidate_cuts(inst)[:-1] if c.loss == 0]
    lossy = [c for c in candidate_cuts(inst)[:-1] if math.isfinite(c.loss)]
    _chosen, largest = min_max_cuts([c.count for c in candidate_cuts(inst)],
                                   [c.loss for c in candidate_cuts(inst)],
                                   0.3 * inst.reward_total)
    assert len(lossy) > len(exact)
    assert largest < len(inst.customers)


def test_close_order_marks_a_superset():
    inst = random_instance(20, 5)
    for a, b in zip(candidate_cuts(inst, "violators"), candidate_cuts(inst, "close-order"), strict=False):
        assert a.loss <= b.loss
        if math.isfinite(b.loss):
            assert set(a.marked) <= set(b.marked)


# ------------------------------------------------------------- min-max DP (5.17)
def _brute_min_max(counts, losses, budget):
    n = len(counts)
    best = math.inf
    for k in range(n):
        for sub in itertools.combinations(range(1, n), k):
            if sum(losses[j - 1] for j in sub) > budget + 1e-12:
                continue
            edges = [0, *sub, n]
            best = min(best, max(sum(counts[a:b]) for a, b in itertools.pairwise(edges)))
    return best


def _segments(counts, chosen):
    edges = [0, *chosen, len(counts)]
    return max(sum(counts[a:b]) for a, b in itertools.pairwise(edges))


def _thesis_recursion(counts, losses, budget):
    """(5.17) exactly as printed: L(j,b) = min_i max(L(i, b - c_i), l_ij), c_0 = 0, and the
    final answer min_j max(L(j, B - c_j), l_jn)."""
    n = len(counts)
    c = [0, *losses]
    pre = np.concatenate([[0], np.cumsum(counts)])

    def L(j, b):
        if b < 0:
            return math.inf
        if j == 0:
            return 0
        return min(max(L(i, b - c[i]), pre[j] - pre[i]) for i in range(j))

    return min(max(L(j, budget - c[j]), pre[n] - pre[j]) for j in range(n))


@settings(derandomize=True, deadline=None, max_examples=200)
@given(st.lists(st.integers(0, 6), min_size=1, max_size=7),
       st.lists(st.integers(0, 5), min_size=7, max_size=7), st.integers(0, 12))
def test_min_max_dp_equals_brute_force(counts, losses, budget):
    losses = losses[: len(counts)]
    chosen, value = min_max_cuts(counts, losses, budget, scale=max(budget, 1))
    assert value == _brute_min_max(counts, losses, budget)
    assert sum(losses[j - 1] for j in chosen) <= budget
    assert _segments(counts, chosen) == value
    assert all(0 < j < len(counts) for j in chosen)
    # the printed recursion with its final answer agrees (each loss charged once)
    assert _thesis_recursion(counts, [*losses[:-1], 0], budget) == value


@settings(derandomize=True, deadline=None, max_examples=100)
@given(st.lists(st.integers(1, 6), min_size=2, max_size=7),
       st.lists(st.floats(0, 5), min_size=7, max_size=7), st.floats(0.1, 10),
       st.integers(3, 200))
def test_min_max_dp_with_real_losses_is_conservative(counts, losses, budget, scale):
    """With c'_i = ceil(c_i / B * B'), the chosen cuts never exceed B, and the answer is the
    exact optimum of the scaled problem (hence >= the unscaled optimum)."""
    losses = losses[: len(counts)]
    chosen, value = min_max_cuts(counts, losses, budget, scale=scale)
    assert sum(losses[j - 1] for j in chosen) <= budget + 1e-9
    assert value >= _brute_min_max(counts, losses, budget)
    scaled = [math.ceil(x / budget * scale) for x in losses]
    assert value == _brute_min_max(counts, scaled, scale)


def test_printed_example_convention_double_charges():
    """The worked example L(1,b) = l_1 iff c_1 <= b charges c_1 inside L(1, .); combined
    with the final answer's L(j, b - c_j) it charges c_1 twice and misses this cut."""
    counts, losses, budget = [3, 3], [2, 0], 2
    assert min_max_cuts(counts, losses, budget, scale=2)[1] == 3
    pre = [0, 3, 6]
    l1 = pre[1] if losses[0] <= budget - losses[0] else math.inf  # example L(1, B - c_1)
    assert min(max(0, pre[2]), max(l1, pre[2] - pre[1])) == 6


def test_min_max_dp_edge_cases():
    assert min_max_cuts([], [], 1.0) == ((), 0)
    assert min_max_cuts([4, 4, 4], [0, 0, 0], 0.0) == ((1, 2), 4)
    assert min_max_cuts([4, 4, 4], [1, math.inf, 0], 0.0) == ((), 12)
    with pytest.raises(ParameterError):
        min_max_cuts([1, 2], [0], 1.0)
    with pytest.raises(ParameterError):
        min_max_cuts([1, 2], [0, 0], -1.0)


# ------------------------------------------------------------------ time split (5.5)
def test_time_budget_is_quadratic_and_passes_unused_time_on():
    tb = TimeBudget([10, 20, 30], 140.0)
    a0 = tb.allot(0, elapsed_s=0.0)
    assert a0 == pytest.approx(140.0 * 100 / 1400)
    # piece 0 used nothing: piece 1 gets its share of the whole remaining budget
    assert tb.allot(1, elapsed_s=0.0) == pytest.approx(140.0 * 400 / 1300)
    # piece 0 used exactly its share: piece 1 gets exactly its quadratic share
    assert tb.allot(1, elapsed_s=a0) == pytest.approx(140.0 * 400 / 1400)
    assert tb.allot(2, elapsed_s=a0 + 40.0) == pytest.approx(140.0 - a0 - 40.0)
    assert tb.allot(2, elapsed_s=1e9) == 0.0


def _trap(m_window, c_window):
    """Start 0, A1, A2 [0, 10], B [12, 20], M, C worth 100 (the others 1), finish 6; unit
    travel and service, but M->B = M->C = 30: the marked M joins B's subgraph and, served
    after B, ends it too late for C."""
    n = 7
    travel = np.ones((n, n))
    np.fill_diagonal(travel, 0.0)
    travel[4, 5] = travel[4, 3] = 30.0
    from aheadcover.optw.instance import OPTWInstance

    return OPTWInstance(open=[0, 0, 0, 12, m_window[0], c_window[0], 0],
                        close=[0, 10, 10, 20, m_window[1], c_window[1], 200],
                        service=[0, 1, 1, 1, 1, 1, 0], reward=[0, 1, 1, 1, 1, 100, 0],
                        travel=travel, finish=(6,), t_max=200.0)


def _marked_vertex_trap():
    """M [5, 100], C [24, 25]: M is marked at the cuts t = 10 and t = 20."""
    return _trap((5, 100), (24, 25))


def test_prop_543_counterexample_for_the_literal_method():
    """Solved in temporal order with the marked vertex in the next subgraph (5.4.2 remarks),
    the subgraph {B, M} ends late at M and C is lost: R(S) = 4 < R(S*) - rho R_T = 101.92.
    Guarding the marked vertex's close time restores the bound."""
    inst = _marked_vertex_trap()
    rho = 0.02
    opt = brute_force(inst).reward
    assert opt == 104
    literal = solve_limited_loss(inst, rho, backend="dp", tighten=False, guard_marked=False)
    guarded = solve_limited_loss(inst, rho, backend="dp", tighten=False)
    assert "cuts at [10.0, 20.0]" in literal.message
    assert literal.reward == 4 < opt - rho * inst.reward_total
    assert guarded.reward >= opt - rho * inst.reward_total


def _literal_trap():
    """Issue 18's instance in our conventions: M [5, 30] and C [40, 44]. The optimum
    0, A1, M, A2, B, C collects all 104."""
    return _trap((5, 30), (40, 44))


def test_prop_543_fails_for_the_fully_literal_method():
    """The thesis's method exactly as printed — marking by close-time order (5.4.2 step 2(b)),
    the raw windows, no guard on marked vertices — breaks Prop. 5.4.3: at rho = 0.03 the cuts
    t = 10 (marks B and M: by close order B comes first and does not repair the cut) and t = 20
    (marks M) cost 3 <= rho R_T = 3.12; the subgraph {B, M} then ends at M at t = 14, from
    where C (close 44) is 31 s away: R(S) = 4 < R(S*) - rho R_T = 100.88. With the guard on
    the marked vertex, 103."""
    inst = _literal_trap()
    rho = 0.03
    opt = brute_force(inst)
    assert opt.reward == 104 and opt.route == (0, 1, 4, 2, 3, 5, 6)
    cuts = candidate_cuts(inst, "close-order", tighten=False)
    assert [(c.time, c.loss, c.marked) for c in cuts[:2]] == [(10.0, 2.0, (3, 4)),
                                                              (20.0, 1.0, (4,))]
    literal = solve_limited_loss(inst, rho, backend="dp", marking="close-order", tighten=False,
                                 guard_marked=False)
    assert "cuts at [10.0, 20.0]" in literal.message and "potential loss 3 " in literal.message
    assert literal.feasible and literal.reward == 4 < opt.reward - rho * inst.reward_total
    guarded = solve_limited_loss(inst, rho, backend="dp", marking="close-order", tighten=False)
    assert guarded.reward == 103 >= opt.reward - rho * inst.reward_total


def test_exact_dnc_is_reward_optimal_but_not_length_optimal():
    """Prop. 5.4.2 is about the reward: the arc joining two subgraphs depends on both, so
    minimising (5.10) per subgraph can give a longer path (1105.72 s vs 1090.58 s here)."""
    inst = random_instance(4, 10, route_length_m=3000.0, v_uav_mps=3.0)
    bf = brute_force(inst)
    sol = solve_exact_dnc(inst, backend="dp", time_limit_s=20,
                          phases=("reward", "length", "idle"))
    assert sol.message.startswith("2 subgraphs")
    assert sol.reward == bf.reward
    assert sol.length > bf.length + 10.0
    assert sol.status == "feasible"  # never claimed optimal for the length
