"""The steps before a solver starts scale (issue 16, item 5): completion times by Dijkstra from
the finishes instead of Floyd–Warshall, model sizes counted without building the MILP rows.
Both checked against the slow computations they replace, on random instances."""

from __future__ import annotations

import numpy as np
import pytest

from aheadcover.optw.formulation import build_model, column_count
from aheadcover.optw.generate import random_small_instance


def _floyd_warshall_completion(inst):
    w = inst.service[:, None] + inst.travel
    np.fill_diagonal(w, 0.0)
    d = w.copy()
    for k in range(inst.n):
        np.minimum(d, d[:, k:k + 1] + d[k:k + 1, :], out=d)
    return d[:, list(inst.finish)]


@pytest.mark.parametrize("seed", range(20))
def test_completion_times_equal_floyd_warshall(seed):
    inst = random_small_instance(6 + 3 * seed, seed, n_finish=1 + seed % 3)
    if seed % 4 == 0:  # some arcs missing (inf), some of weight 0 (co-located, no service)
        rng = np.random.default_rng(seed)
        travel = inst.travel.copy()
        travel[rng.random(travel.shape) < 0.3] = np.inf
        inst = type(inst)(open=inst.open, close=inst.close, service=np.zeros(inst.n),
                          reward=inst.reward, travel=travel, pair=inst.pair,
                          finish=inst.finish, t_max=inst.t_max, start_time=inst.start_time)
    got, want = inst.completion_times(), _floyd_warshall_completion(inst)
    np.testing.assert_array_equal(np.isinf(got), np.isinf(want))
    finite = np.isfinite(want)
    np.testing.assert_allclose(got[finite], want[finite], rtol=0, atol=1e-9)


@pytest.mark.parametrize("kind", ["thesis", "strong"])
@pytest.mark.parametrize("seed", range(12))
def test_column_count_equals_the_built_model(kind, seed):
    inst = random_small_instance(5 + 2 * seed, seed, n_finish=1 + seed % 3)
    assert column_count(inst, kind) == build_model(inst, kind).lp.n_cols
