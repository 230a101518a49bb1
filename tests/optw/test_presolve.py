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


def _rs_file(n, window=lambda i: (0, 100)):
    lines = [f"4 10 {n} 1", "0 200", "  0 50.00 50.00 0.00 0.00 0 0 0 1236"]
    for i in range(1, n + 1):
        o, c = window(i)
        lines.append(f"  {i} {i % 97}.00 {i % 89}.00 10.00 5.00 1 1 1 {o} {c}")
    return "\n".join(lines) + "\n"


def test_an_instance_too_large_for_memory_is_refused_from_its_header():
    """Issue 16 item 5: 20 000 customers ended in a MemoryError."""
    from aheadcover.errors import FileFormatError
    from aheadcover.optw.io import parse_optw

    header_only = "4 10 20000 1\n0 200\n  0 50.00 50.00 0.00 0.00 0 0 0 1236\n"
    with pytest.raises(FileFormatError, match=r"20,000 customers, over the limit of 10,000"):
        parse_optw(header_only, 1, "c999.txt")


def test_windows_before_the_start_are_kept_and_never_served():
    """A window that closes before the depot opens (negative times, as aheadcover's own export
    of a selective graph writes for lines whose deadline passed before the start) is valid
    input: the customer is dead after tightening and no solver serves it."""
    from aheadcover.optw.io import parse_optw
    from aheadcover.optw.solve import solve

    text = _rs_file(5, lambda i: (-20, -5) if i == 3 else (0, 100))
    inst = parse_optw(text, 1, "c1.txt")
    assert inst.n == 7
    assert not inst.tightened_windows().alive[3]
    sol = solve(inst, backend="highs", time_limit_s=20)
    assert sol.status == "optimal" and 3 not in sol.route


def test_tightened_windows_are_computed_once_and_read_only():
    inst = random_small_instance(15, 4)
    a = inst.tightened_windows()
    assert inst.tightened_windows() is a  # every solver and model builder shares it
    for arr in (a.open, a.close, a.alive):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = arr[0]
    fresh = type(inst).from_dict(inst.to_dict()).tightened_windows()
    np.testing.assert_array_equal(fresh.open, a.open)
    np.testing.assert_array_equal(fresh.close, a.close)
    np.testing.assert_array_equal(fresh.alive, a.alive)


# ------------------------------------ the time limit covers the whole solve (issue 16, item 5)
def _big(n):
    from aheadcover.optw.io import parse_optw

    # windows spread over the horizon so that the customers are alive and the arcs many
    return parse_optw(_rs_file(n, window=lambda i: (i % 600, i % 600 + 400)), 2, f"big{n}")


def test_a_presolve_longer_than_the_time_limit_is_refused_before_it_starts():
    import time

    from aheadcover.errors import ParameterError
    from aheadcover.optw.solve import solve

    inst = _big(3000)
    t0 = time.monotonic()
    with pytest.raises(ParameterError, match=r"pre-solving .* takes about [\d.]+ s, more than"):
        solve(inst, backend="heuristic", time_limit_s=0.5)
    assert time.monotonic() - t0 < 0.5


def test_a_milp_that_cannot_be_built_in_time_is_skipped_for_the_heuristic():
    import time

    from aheadcover.optw.feasibility import evaluate_route
    from aheadcover.optw.formulation import column_count
    from aheadcover.optw.solve import MILP_COST_PER_COLUMN, solve

    inst = _big(1500)
    build_s = column_count(inst, "strong") * MILP_COST_PER_COLUMN["highs"][1]
    assert build_s > 2.0  # the premise: building would not end within the limit
    t0 = time.monotonic()
    sol = solve(inst, backend="highs", time_limit_s=2.0)
    assert time.monotonic() - t0 < 3.5
    assert sol.status == "feasible" and "not built" in sol.message and "heuristic" in sol.message
    assert sol.backend == "heuristic" and sol.route and evaluate_route(inst, sol.route).feasible
    assert time.monotonic() - t0 > 1.0  # the time the MILP could not use was searched


def test_a_deadline_earlier_than_the_time_limit_ends_the_solve():
    import time

    from aheadcover.optw.solve import solve

    inst = _big(300)
    t0 = time.monotonic()
    sol = solve(inst, backend="heuristic", time_limit_s=60.0, deadline=time.monotonic() + 1.5)
    assert time.monotonic() - t0 < 3.0 and sol.route


def test_a_milp_over_the_memory_limit_is_refused_naming_the_heuristic():
    from aheadcover.optw.solve import solve
    from aheadcover.resources import ResourceLimitError, memory_limit, process_rss_bytes

    inst = _big(1500)
    with memory_limit(process_rss_bytes() + 200 * 1024**2), \
            pytest.raises(ResourceLimitError, match=r"highs model .* --backend heuristic"):
        solve(inst, backend="highs", time_limit_s=1e4)  # time enough: refused for memory
