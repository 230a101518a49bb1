"""Partition statistics in Solution.info (Table 5.1's subgraph sizes and "Vars")."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from aheadcover.optw import partition
from aheadcover.optw.formulation import build_model
from aheadcover.optw.generate import random_instance
from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.partition import (
    candidate_cuts,
    min_max_cuts,
    solve_exact_dnc,
    solve_limited_loss,
)
from aheadcover.optw.sizes import model_sizes
from aheadcover.optw.solve import solve


def _complete_instance(n_customers: int) -> OPTWInstance:
    """All travel times finite: the thesis model has C^2 + 3C + 4 columns."""
    rng = np.random.default_rng(n_customers)
    n = n_customers + 2
    pts = rng.uniform(0, 100, size=(n, 2))
    travel = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    o = np.zeros(n)
    c = np.full(n, 1e3)
    return OPTWInstance(open=o, close=c, service=np.r_[0.0, np.ones(n_customers), 0.0],
                        reward=np.r_[0.0, np.arange(1, n_customers + 1), 0.0], travel=travel,
                        pair=-np.ones(n, dtype=int), finish=(n - 1,), t_max=1e3)


@pytest.mark.parametrize("n_customers", [1, 4, 9])
def test_thesis_variable_count_closed_form(n_customers):
    """x_ij for i in {0} ∪ C, j in C ∪ F, i != j (C^2 + C + 1 arcs), v per customer, one z,
    u per vertex: C^2 + 3C + 4 — independent of the model builder."""
    inst = _complete_instance(n_customers)
    c = n_customers
    assert model_sizes(inst)["variables"] == c * c + 3 * c + 4
    sol = solve(inst, time_limit_s=5)
    assert sol.info["subgraphs"] == 1
    assert sol.info["subgraph_vertices"] == [inst.n]
    assert sol.info["max_subgraph_variables"] == c * c + 3 * c + 4


def test_unpartitioned_info_equals_model_build():
    inst = random_instance(6, 11)
    sol = solve(inst, time_limit_s=10)
    assert sol.info["max_subgraph_vertices"] == inst.n
    assert sol.info["max_subgraph_variables"] == build_model(inst, "thesis").lp.n_cols
    assert sol.info["max_subgraph_variables_strong"] == build_model(inst, "strong").lp.n_cols
    assert sol.info["variables_formulation"] == "thesis"
    doc = json.loads(json.dumps(sol.to_dict()))
    assert doc["info"]["subgraphs"] == 1


def _capture_pieces(monkeypatch):
    pieces: list[OPTWInstance] = []
    real = partition._solve_piece

    def spy(sub, time_limit_s, kw):
        pieces.append(sub)
        return real(sub, time_limit_s, kw)

    monkeypatch.setattr(partition, "_solve_piece", spy)
    return pieces


@pytest.mark.parametrize("method", ["exact", "dnc30", "dnc50"])
@pytest.mark.parametrize("seed", [3, 8])
def test_piece_counts_equal_building_each_piece(monkeypatch, method, seed):
    """The recorded per-subgraph sizes are those of the models of the pieces actually solved."""
    inst = random_instance(12, seed, route_length_m=3000.0, v_uav_mps=3.0)
    pieces = _capture_pieces(monkeypatch)
    if method == "exact":
        sol = solve_exact_dnc(inst, time_limit_s=20)
    else:
        sol = solve_limited_loss(inst, {"dnc30": 0.3, "dnc50": 0.5}[method], time_limit_s=20)
    info = sol.info
    assert sol.feasible, sol.message
    assert info["complete"]
    assert info["subgraphs"] == len(pieces) >= 1
    assert info["subgraph_vertices"] == [p.n for p in pieces]
    assert info["subgraph_variables"] == [build_model(p, "thesis").lp.n_cols for p in pieces]
    assert info["subgraph_variables_strong"] == [build_model(p, "strong").lp.n_cols
                                                 for p in pieces]
    assert info["max_subgraph_variables"] == max(info["subgraph_variables"])
    assert info["max_subgraph_vertices"] == max(info["subgraph_vertices"])
    # every live customer is in at most one piece (each piece adds a start and finishes);
    # the exact method keeps all of them (the guarded limited-loss one may drop some)
    live = inst.tightened_windows().alive[inst.customers].sum()
    in_pieces = sum(p.n - 1 - len(p.finish) for p in pieces)
    assert in_pieces == live if method == "exact" else in_pieces <= live


def test_partitioning_shrinks_the_largest_model():
    """Table 5.1's ordering on one graph that the exact method does cut."""
    cut = False
    for seed in range(6):
        inst = random_instance(14, seed, route_length_m=3000.0, v_uav_mps=3.0)
        opt = solve(inst, time_limit_s=5, phases=("reward",))
        ex = solve_exact_dnc(inst, time_limit_s=5)
        d30 = solve_limited_loss(inst, 0.3, time_limit_s=5)
        d50 = solve_limited_loss(inst, 0.5, time_limit_s=5)
        v = [s.info["max_subgraph_variables"] for s in (opt, ex, d30, d50)]
        assert v[0] >= v[1], v
        assert v[0] > v[2] and v[0] > v[3], v
        cut |= ex.info["subgraphs"] > 1
    assert cut


def test_limited_loss_never_splits_a_sweep_line(monkeypatch):
    """Marked vertices move to the subgraph after their cut; the two directions of a line
    must still not land in two subgraphs (both could be flown, breaking (5.6)). World seed 2
    of ch. 5.5 at 5 m cells split lines 14 and 15 before the fix (reward 0, status error)."""
    from aheadcover.experiments import chapter5 as c5

    p = {**c5.THESIS_PARAMS, "cell_m": 5.0}
    inst = c5.world_result(p, 2).graph.to_optw_instance()
    maps = []
    real = partition._piece

    def spy(*args, **kwargs):
        sub, vmap = real(*args, **kwargs)
        maps.append(vmap)
        return sub, vmap

    monkeypatch.setattr(partition, "_piece", spy)
    opt = solve(inst, time_limit_s=20, phases=("reward",))
    assert opt.status == "optimal"
    for rho in (0.3, 0.5):
        maps.clear()
        sol = solve_limited_loss(inst, rho, time_limit_s=20)
        assert sol.feasible, sol.message
        assert sol.reward >= opt.reward - rho * inst.reward_total - 1e-9
        line_piece: dict[int, int] = {}
        for i, vmap in enumerate(maps):
            for v in vmap[vmap >= 0]:
                line = int(inst.pair[v])
                if line >= 0:
                    assert line_piece.setdefault(line, i) == i, f"line {line} in two subgraphs"
        assert len(maps) > 1


@pytest.mark.parametrize("seed", range(6))
def test_min_max_objective_is_monotone_in_rho(seed):
    """A larger loss budget never makes the min-max segment longer (its feasible cut sets
    only grow, also after the integer scaling) - the reason DnC50 <= DnC30 in Table 5.1."""
    inst = random_instance(20, seed, route_length_m=3000.0, v_uav_mps=3.0)
    cuts = candidate_cuts(inst)
    counts, losses = [c.count for c in cuts], [c.loss for c in cuts]
    largest = [min_max_cuts(counts, losses, rho * inst.reward_total)[1]
               for rho in (0.0, 0.1, 0.3, 0.5, 0.9)]
    assert all(a >= b for a, b in itertools.pairwise(largest)), largest
    assert largest[0] > largest[-1]
