"""Chapter 5.5 experiments: Table 5.1 and Fig. 5.6–5.11 through the resumable sweep runner."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from aheadcover.cli import main
from aheadcover.experiments import chapter5 as c5
from aheadcover.experiments.executors import ExecutorSpec
from aheadcover.experiments.registry import get_sweep
from aheadcover.experiments.runner import RunOptions, run_sweep

#: Tiny worlds: few obstacles, coarse cells, short budgets (seconds per trial).
SMALL = {"obstacles_min": 3, "obstacles_max": 8, "cell_m": 10.0, "solver_time_limit_s": 3.0,
         "rrt_iterations": 1500}
TRIALS = 3
INLINE = ExecutorSpec("inline")
SET_ARGS = [a for k in ("obstacles_min", "obstacles_max", "rrt_iterations")
            for a in ("--set", f"{k}={SMALL[k]}")]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return tmp_path_factory.mktemp("ch5") / "ch5.sqlite"


@pytest.fixture(scope="module")
def sweep_rows(store):
    """The trials every ch. 5.5.1–5.5.2 entry below shares (run once, then resumed)."""
    run = RunOptions(trials=TRIALS, overrides=SMALL)
    res = run_sweep(get_sweep("ch5-selective"), store, run=dataclasses.replace(run, reduce=False),
                    executor=INLINE)
    assert res["totals"]["ok"] == TRIALS, res["failures"]
    res2 = run_sweep(get_sweep("ch5-selective"), store, run=run, executor=INLINE)
    return res, res2


def _rows(res):
    return res[1]["table"]


def test_resuming_skips_finished_trials(sweep_rows, store):
    first, second = sweep_rows
    assert first["ran"] == TRIALS and first["already_done"] == 0
    assert second["ran"] == 0 and second["already_done"] == TRIALS
    # one more seed runs only that seed
    third = run_sweep(get_sweep("ch5-selective"), store,
                      run=RunOptions(trials=TRIALS + 1, overrides=SMALL, reduce=False),
                      executor=INLINE)
    assert (third["ran"], third["already_done"]) == (1, TRIALS)


def test_trial_rows_have_every_method_and_field(sweep_rows):
    table = _rows(sweep_rows)["table-5.1"]
    assert table["rows"], "no bins"
    for row in table["rows"]:
        for m in c5.METHODS:
            assert row[f"{m}_vars"] is not None and row[f"{m}_time_s"] is not None
            if row["vertices"] in c5.TABLE_5_1:  # the thesis's number beside ours
                assert row[f"{m}_vars_thesis"] == c5.TABLE_5_1[row["vertices"]][m][0]


def _trials(store):
    from aheadcover.experiments.store import ResultStore

    with ResultStore(store) as st:
        return [{**r.params, "seed": r.seed, **r.result} for r in st.records("ch5-selective")
                if r.status == "ok"]


def test_propositions_542_543_on_the_trials(sweep_rows, store):
    """Optimal >= every method; ExactDnC = Optimal when both rewards are proven optimal
    (Prop. 5.4.2); DnC30/DnC50 >= optimum - rho R_T (Prop. 5.4.3)."""
    rows = _trials(store)
    checks = c5.proposition_checks(rows)
    assert checks["trials_with_proven_optimum"] >= 2
    assert checks["exact_compared"] >= 2
    assert checks["exact_not_equal"] == 0
    assert checks["above_optimum"] == 0
    assert checks["lossy_below_bound"] == 0
    for r in rows:
        m = {x["method"]: x for x in r["methods"]}
        assert set(m) == set(c5.METHODS)
        if m["optimal"]["reward_proven_optimal"]:
            for name, rho in c5.RHO.items():
                assert m[name]["reward"] >= m["optimal"]["reward"] - rho * r["reward_total"] - 1e-6


def test_subgraph_variables_ordering_as_table_5_1(sweep_rows, store):
    """Per trial and in the bin means: Optimal >= ExactDnC >= DnC30 and ExactDnC >= DnC50
    (Table 5.1). DnC30 >= DnC50 is not asserted: marked vertices join the subgraph after
    their cut, so more cuts can make the largest subgraph bigger (seen in 3 of 10 thesis-sized
    trials, see BENCHMARKS.md); the min-max objective itself is monotone in rho
    (tests/optw/test_partition_info.py)."""
    rows = _trials(store)
    cut = False
    for r in rows:
        v = {x["method"]: x["max_subgraph_variables"] for x in r["methods"]}
        n = {x["method"]: x["subgraphs"] for x in r["methods"]}
        assert v["optimal"] >= v["exact-dnc"] >= v["dnc30"], v
        assert v["exact-dnc"] >= v["dnc50"], v
        cut |= n["dnc30"] > 1 or n["dnc50"] > 1
    assert cut, "no trial was partitioned: the ordering above is vacuous"
    for row in c5.table_5_1(rows):
        assert row["optimal_vars"] >= row["exact-dnc_vars"] >= row["dnc30_vars"], row
        assert row["exact-dnc_vars"] >= row["dnc50_vars"], row


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("name", ["table-5.1", "fig-5.6", "fig-5.7", "fig-5.8", "fig-5.9",
                                  "fig-5.10"])
def test_reproduce_entries_write_csv_png_json(name, sweep_rows, store, tmp_path, capsys):
    out = tmp_path / name
    code, text, err = _run(capsys, "reproduce", name, "--out", str(out), "--store", str(store),
                           "--trials", str(TRIALS), "--time-limit", "3", "--cell", "10",
                           *SET_ARGS, "--json", "--quiet")
    assert code == 0, err
    data = json.loads(text)
    assert data["sweep"]["already_done"] == TRIALS and data["sweep"]["ran"] == 0  # shared
    assert data["settings"]["solver_time_limit_s"] == 3.0
    assert (out / f"{name}.csv").stat().st_size > 0
    assert (out / f"{name}.png").stat().st_size > 10_000
    assert data["rows"]
    if name == "fig-5.6":  # Conformal covers the whole corridor: its path is longer
        for m in c5.METHODS:
            assert data["ratio"][m]["min"] > 1.0
    if name == "fig-5.8":
        assert 0.0 <= data["within_20_percent_fraction"] <= 1.0
        assert all(d["n"] >= 1 for d in data["simulated_over_reward"].values())
    if name == "fig-5.7":
        assert all(r["mean"] <= 1.5 * 3.0 + 1.0 for r in data["rows"])  # each within t_total


def test_fig_5_11_runs_at_20_mps(tmp_path, capsys):
    out = tmp_path / "f511"
    code, text, err = _run(capsys, "reproduce", "fig-5.11", "--out", str(out), "--trials", "2",
                           "--time-limit", "2", "--cell", "10", *SET_ARGS, "--json", "--quiet")
    assert code == 0, err
    data = json.loads(text)
    assert data["settings"]["uav_speed_mps"] == 20.0
    assert data["sweep"]["totals"]["ok"] == 2
    assert (out / "fig-5.11.png").exists() and (out / "results.sqlite").exists()
    # a flown path goes at least from start to finish (3000 m apart)
    assert all(r["mean"] >= 3000.0 - 1e-6 for r in data["rows"])


def test_bad_options_exit_2(tmp_path, capsys):
    code, _, err = _run(capsys, "reproduce", "table-3.2", "--trials", "3", "--out",
                        str(tmp_path / "x"))
    assert code == 2 and "does not take --trials" in err and err.count("\n") == 1
    code, _, err = _run(capsys, "reproduce", "table-5.1", "--set", "nonsense=1", "--out",
                        str(tmp_path / "y"))
    assert code == 2 and "no parameter 'nonsense'" in err


def test_vertex_bins_and_confidence_interval():
    assert [c5.vertex_bin(v) for v in (0, 9, 10, 29, 30, 124)] == [0, 0, 20, 20, 40, 120]
    ci = c5.mean_ci([1.0, 2.0, 3.0])
    # t_{0.975, 2} = 4.302653; s = 1; half width = 4.302653 / sqrt(3)
    assert ci["mean"] == 2.0
    assert ci["ci_hi"] - 2.0 == pytest.approx(4.302653 / math.sqrt(3), rel=1e-6)
    assert c5.mean_ci([5.0])["ci_lo"] == 5.0
    assert c5.mean_ci([])["n"] == 0


def test_obstacle_counts_follow_the_seed():
    p = {"obstacles_min": 20, "obstacles_max": 100}
    counts = [c5.n_obstacles(p, s) for s in range(200)]
    assert min(counts) >= 20 and max(counts) <= 100
    assert len(set(counts)) > 40  # spread over the range, not constant
    assert counts == [c5.n_obstacles(p, s) for s in range(200)]


@pytest.mark.slow
def test_thesis_sized_worlds_match_table_5_1_and_fig_5_6_5_8():
    """Three thesis-setting worlds (5 m cells, 20-100 obstacles; seeds that solve quickly):
    Optimal's Vars within 25 % of Table 5.1 (interpolated at the graph's vertex count),
    Conformal 1.5-6x longer than hidden-only
    coverage (Fig. 5.6: "two to five times"), simulated coverage within 20 % of the reward
    (Fig. 5.8)."""
    p = {**c5.THESIS_PARAMS, "solver_time_limit_s": 20.0}
    rows = [c5.selective_trial(p, seed) for seed in (4, 5, 6)]
    for r in rows:
        m = {x["method"]: x for x in r["methods"]}
        if r["vertices"] >= 40:
            bins = sorted(c5.TABLE_5_1)
            thesis = np.interp(r["vertices"], bins, [c5.TABLE_5_1[b]["optimal"][0] for b in bins])
            assert abs(m["optimal"]["max_subgraph_variables"] / thesis - 1) < 0.25, (r, m)
        for x in m.values():
            assert 1.5 < r["conformal_distance_m"] / x["uav_distance_m"] < 6.0
            assert abs(x["simulated_covered"] / x["reward"] - 1) <= 0.2
    assert c5.proposition_checks(rows)["lossy_below_bound"] == 0
