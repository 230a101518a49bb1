"""Chapter 5 reproductions: Table 5.1 and Fig. 5.6–5.11 (thesis ch. 5.5).

One *trial* is one seeded random world (ch. 5.5: 20–100 obstacles, start and finish
3000 m apart, an RRT* route), its OPTW graph (``V_gv = 1 m/s``, ``V_uav = 5 m/s``,
``w = 200 m``, ``d = 300 m``, ``f = 25 m``) and all four solution methods of ch. 5.5 on
it:

* ``optimal`` — the unpartitioned graph (:func:`aheadcover.optw.solve`);
* ``exact-dnc`` — Exact Divide and Conquer (Lemma 5.4.1, :func:`solve_exact_dnc`);
* ``dnc30`` / ``dnc50`` — Limited Loss Divide and Conquer with ``rho = 0.3 / 0.5``
  (:func:`solve_limited_loss`).

Each method gets the whole solve-time budget ``t_total`` (``solver_time_limit_s``); the
partitioned ones split it over their subgraphs ``∝ |V_sub|²`` and pass unused time on
(:class:`aheadcover.optw.partition.TimeBudget`, ch. 5.5 "Subdivision of Available Solution
Time"). The methods are solved, flown (Dubins transits, waits) and simulated by
:func:`aheadcover.selective.plan.plan_selective` (with ``fly`` off only solved, by
:func:`~aheadcover.selective.plan.solve_graph`); a trial also plans the Conformal lawn
mower over the same corridor for Fig. 5.6.

The trials run through the resumable sweep runner (sweeps ``ch5-selective`` and
``ch5-path-lengths``; ``aheadcover sweep …`` or ``aheadcover reproduce table-5.1|fig-5.6…
fig-5.11``); the reductions here turn the stored rows into the table and figures. Results
are grouped by the vertex count of the full graph in bins of :data:`BIN_VERTICES` (the
thesis's Table 5.1 rows 0, 20, …, 200; a graph of ``V`` vertices goes to the nearest
multiple of 20, see ``docs/thesis-notes.md``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from aheadcover.errors import ParameterError, check_choice
from aheadcover.experiments.entries import SWEEP_OPTIONS, Entry
from aheadcover.experiments.sweeps import Sweep

#: Method names (as :func:`aheadcover.selective.plan.plan_selective` takes them), in order.
METHODS = ("optimal", "exact-dnc", "dnc30", "dnc50")
#: The thesis's names of the methods.
LABELS = {"optimal": "Optimal", "exact-dnc": "ExactDnC", "dnc30": "DnC30", "dnc50": "DnC50"}
#: ``rho`` of the limited-loss methods.
RHO = {"dnc30": 0.3, "dnc50": 0.5}
#: Width of the vertex-count bins [vertices] (Table 5.1's rows).
BIN_VERTICES = 20

#: Table 5.1 of the thesis: vertex bin -> method -> (max subgraph variables, solve time [s]).
TABLE_5_1: dict[int, dict[str, tuple[int, int]]] = {
    v: dict(zip(METHODS, ((a, b), (c, d), (e, f), (g, h)), strict=True))
    for v, a, b, c, d, e, f, g, h in (
        (0, 72, 0, 52, 0, 28, 0, 28, 0),
        (20, 370, 167, 355, 168, 187, 0, 118, 0),
        (40, 1142, 392, 878, 405, 358, 83, 227, 3),
        (60, 2116, 745, 1463, 656, 579, 128, 342, 163),
        (80, 3887, 1000, 2964, 936, 811, 397, 474, 193),
        (100, 6300, 1000, 5532, 985, 1121, 915, 712, 653),
        (120, 8713, 1000, 7860, 1000, 1682, 986, 936, 960),
        (140, 11977, 1000, 11977, 1000, 2108, 992, 1207, 983),
        (160, 14819, 1000, 14819, 1000, 2721, 994, 1666, 996),
        (180, 19254, 1000, 19254, 1000, 2256, 1000, 1353, 988),
        (200, 21749, 1000, 21749, 1000, 3266, 996, 1709, 992),
    )}

#: Trial parameters with the thesis's values (ch. 5.5). ``cell_m`` (not stated) is f/5.
THESIS_PARAMS: dict[str, Any] = {
    "obstacles_min": 20, "obstacles_max": 100, "start_finish_m": 3000.0,
    "gv_speed_mps": 1.0, "uav_speed_mps": 5.0, "width_m": 200.0, "d_m": 300.0,
    "footprint_m": 25.0, "cell_m": 5.0, "step_m": 5.0, "travel": "dubins",
    "turn_radius_m": 1.0, "rrt_iterations": 4000, "methods": list(METHODS),
    "backend": "highs", "phases": ["reward", "length"], "solver_time_limit_s": 1000.0,
    "threads": None, "fly": True, "conformal": True,
}
#: ch. 5.5.3 (Fig. 5.11): V_uav = 20 m/s, t_total = 120 s, 1000 trials.
PATH_LENGTH_PARAMS: dict[str, Any] = {**THESIS_PARAMS, "uav_speed_mps": 20.0,
                                      "solver_time_limit_s": 120.0}
THESIS_TRIALS, PATH_LENGTH_TRIALS = 100, 1000

Progress = Callable[[float], None] | None


# ------------------------------------------------------------------------------ trials
def n_obstacles(p: Mapping[str, Any], seed: int) -> int:
    """Obstacle count of trial ``seed``: uniform in ``[obstacles_min, obstacles_max]``."""
    lo, hi = int(p["obstacles_min"]), int(p["obstacles_max"])
    if not 0 <= lo <= hi:
        raise ParameterError(f"need 0 <= obstacles_min <= obstacles_max, got {lo}, {hi}")
    return int(np.random.default_rng([int(seed), 55]).integers(lo, hi + 1))


def world_result(p: Mapping[str, Any], seed: int) -> Any:
    """The world of trial ``seed`` and its selective pipeline result (RRT* seed = ``seed``)."""
    from aheadcover.routes.rrtstar import RRTStarOptions
    from aheadcover.selective.environment import random_environment
    from aheadcover.selective.pipeline import SelectiveParams, build_selective_graph

    env = random_environment(n_obstacles(p, seed), int(seed),
                             start_finish_m=float(p["start_finish_m"]))
    params = SelectiveParams(
        cell_m=float(p["cell_m"]), width_m=float(p["width_m"]), d_m=float(p["d_m"]),
        footprint_m=float(p["footprint_m"]), gv_speed_mps=float(p["gv_speed_mps"]),
        uav_speed_mps=float(p["uav_speed_mps"]), step_m=float(p["step_m"]),
        travel=str(p["travel"]), turn_radius_m=float(p["turn_radius_m"]),
        # iterations end the search (deterministic); the time limit is only a safety net
        rrt=RRTStarOptions(seed=int(seed), max_iterations=int(p["rrt_iterations"]),
                           time_limit_s=600.0))
    return build_selective_graph(env, params)


def _reward_proven(sol: Any) -> bool:
    """Every reward phase (of every subgraph) ended optimal."""
    rec = [ph for ph in sol.phases if ph.name.split(":")[-1] == "reward"]
    return bool(rec) and all(ph.status == "optimal" for ph in rec)


def _finite(x: Any) -> float | None:
    if x is None:
        return None
    f = float(x)
    return f if math.isfinite(f) else None


def _method_row(method: str, sol: Any, reward_total: float) -> dict[str, Any]:
    info = dict(getattr(sol, "info", {}) or {})
    return {
        "method": method, "status": sol.status, "reward": float(sol.reward),
        "bound": _finite(sol.bound), "gap": _finite(sol.gap), "solve_time_s": float(sol.runtime_s),
        "reward_proven_optimal": _reward_proven(sol),
        "subgraphs": info.get("subgraphs"),
        "max_subgraph_vertices": info.get("max_subgraph_vertices"),
        "max_subgraph_variables": info.get("max_subgraph_variables"),
        "max_subgraph_variables_strong": info.get("max_subgraph_variables_strong"),
        "subgraph_vertices": info.get("subgraph_vertices"),
        "potential_loss": info.get("potential_loss"),
        "rho_bound": RHO.get(method, 0.0) * reward_total,
        "message": str(sol.message)[:300],
    }


def selective_trial(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """One ch. 5.5 trial: world ``seed``, its graph, every method, the flown plans.

    Returns
    -------
    dict
        World and graph sizes (``obstacles``, ``vertices``, ``sweep_lines``,
        ``hidden_cells``, ``reward_total``, ``route_length_m``), ``conformal_distance_m``
        (Fig. 5.6, or None) and ``methods``: one dict per method with ``reward``,
        ``status``, ``gap``, ``solve_time_s``, ``max_subgraph_variables`` …, and from the
        flown plan ``simulated_covered`` and ``uav_distance_m`` (None with ``fly`` off).
    """
    import time

    t0 = time.perf_counter()
    res = world_result(p, seed)
    g = res.graph
    inst = g.to_optw_instance()
    reward_total = float(inst.reward_total)
    rows: list[dict[str, Any]] = []
    from aheadcover.selective.plan import plan_selective, solve_graph

    for method in p["methods"]:
        check_choice("method", method, METHODS)
        kw: dict[str, Any] = {"backend": str(p["backend"]),
                              "time_limit_s": float(p["solver_time_limit_s"]),
                              "phases": tuple(p["phases"]), "seed": int(seed)}
        if p["threads"] is not None:  # else the solver's default (HiGHS keeps the thread
            kw["threads"] = int(p["threads"])  # count of a process's first solve)
        if p["fly"]:
            pr = plan_selective(res, method, turn_radius_m=float(p["turn_radius_m"]), **kw)
            row = _method_row(method, pr.solution, reward_total)
            row.update(reward=float(pr.reward), simulated_covered=int(pr.simulated_covered),
                       uav_distance_m=float(pr.uav_distance_m),
                       solve_time_s=float(pr.solve_time_s), status=str(pr.status),
                       lateness_s=_finite(getattr(pr, "lateness_s", None)))
        else:
            row = _method_row(method, solve_graph(g, method, **kw), reward_total)
            row.update(simulated_covered=None, uav_distance_m=None, lateness_s=None)
        rows.append(row)
    conformal = None
    if p["conformal"]:
        conformal = conformal_distance_m(res)
    assert res.env.route is not None
    return {"obstacles": res.env.n_obstacles, "vertices": int(g.n_vertices),
            "sweep_lines": int(g.n_lines), "hidden_cells": int(res.hidden.n_hidden),
            "reward_total": reward_total, "route_length_m": float(res.env.route.length_m),
            "conformal_distance_m": conformal, "methods": rows,
            "trial_wall_s": time.perf_counter() - t0}


def conformal_distance_m(res: Any) -> float:
    """UAV distance of the Conformal lawn mower covering the whole corridor [m] (Fig. 5.6).

    Same route, ``w``, ``f``, ``v_gv``, ``V_uav`` and ``d`` as the selective graph; the
    Conformal plan's length does not depend on the UAV speed (its waits do).
    """
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.plans.conformal import ConformalPlanner

    p = res.params
    c = Corridor(res.env.route, p.width_m, p.gv_speed_mps, p.footprint_m, d_map_m=p.d_m)
    return float(ConformalPlanner().plan(c, p.uav_speed_mps).distance_m)


# ------------------------------------------------------------------------------ statistics
def vertex_bin(vertices: int | float, width: int = BIN_VERTICES) -> int:
    """The bin of a graph of ``vertices`` vertices: the nearest multiple of ``width``.

    Halves round up, so Table 5.1's row ``V`` holds ``[V - width/2, V + width/2)``.
    """
    return math.floor(float(vertices) / width + 0.5) * int(width)


def method_rows(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Flatten stored trial rows into one row per (trial, method) with the trial's sizes."""
    out = []
    for r in rows:
        base = {k: r.get(k) for k in ("seed", "obstacles", "vertices", "sweep_lines",
                                      "hidden_cells", "reward_total", "route_length_m",
                                      "conformal_distance_m", "solver_time_limit_s",
                                      "uav_speed_mps", "cell_m")}
        for m in r.get("methods", []):
            row = {**base, **{k: v for k, v in m.items() if k != "subgraph_vertices"}}
            cov, rew = m.get("simulated_covered"), m.get("reward")
            row["simulated_over_reward"] = (float(cov) / float(rew)
                                            if cov is not None and rew else None)
            dist, conf = m.get("uav_distance_m"), r.get("conformal_distance_m")
            row["conformal_over_selective"] = (float(conf) / float(dist)
                                               if conf is not None and dist else None)
            out.append(row)
    return out


def mean_ci(values: Sequence[float], level: float = 0.95) -> dict[str, Any]:
    """Mean and Student-t confidence interval (``lo = hi = mean`` for one value)."""
    a = np.asarray([v for v in values if v is not None and math.isfinite(float(v))], dtype=float)
    if a.size == 0:
        return {"n": 0, "mean": None, "ci_lo": None, "ci_hi": None, "median": None}
    mean = float(a.mean())
    half = 0.0
    if a.size > 1:
        from scipy.stats import t as student_t

        half = float(student_t.ppf(0.5 + level / 2, a.size - 1) * a.std(ddof=1) / math.sqrt(a.size))
    return {"n": int(a.size), "mean": mean, "ci_lo": mean - half, "ci_hi": mean + half,
            "median": float(np.median(a))}


def binned(rows: Sequence[Mapping[str, Any]], key: str, width: int = BIN_VERTICES
           ) -> list[dict[str, Any]]:
    """Per method and vertex bin: mean and 95 % CI of ``key`` over the method rows."""
    groups: dict[tuple[str, int], list[float]] = {}
    for r in rows:
        if r.get(key) is None:
            continue
        groups.setdefault((str(r["method"]), vertex_bin(r["vertices"], width)), []).append(
            float(r[key]))
    order = {m: i for i, m in enumerate(METHODS)}
    return [{"method": m, "vertices": b, **mean_ci(v)}
            for (m, b), v in sorted(groups.items(), key=lambda kv: (order.get(kv[0][0], 99),
                                                                     kv[0][1]))]


def distribution(values: Sequence[float | None]) -> dict[str, Any]:
    """Count, mean and quantiles of the finite values."""
    a = np.asarray([float(v) for v in values if v is not None and math.isfinite(float(v))])
    if a.size == 0:
        return {"n": 0}
    q = np.quantile(a, [0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0])
    return {"n": int(a.size), "mean": float(a.mean()),
            **{k: float(x) for k, x in zip(("min", "p05", "p25", "median", "p75", "p95", "max"),
                                            q, strict=True)}}


# ------------------------------------------------------------------------------ reductions
def _prepare(out: Path | None) -> None:
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)


def _csv(out: Path | None, name: str, rows: Sequence[dict[str, Any]]) -> str | None:
    from aheadcover.io.tables import write_rows_csv

    if out is None or not rows:
        return None
    _prepare(out)
    write_rows_csv(out / name, list(rows))
    return str(out / name)


def table_5_1(rows: Sequence[Mapping[str, Any]], width: int = BIN_VERTICES
              ) -> list[dict[str, Any]]:
    """Table 5.1: per vertex bin, mean max subgraph variables and solve time per method.

    Beside the thesis's numbers (``None`` where the thesis has no row).
    """
    mr = method_rows(rows)
    var = {(b["method"], b["vertices"]): b for b in binned(mr, "max_subgraph_variables", width)}
    tim = {(b["method"], b["vertices"]): b for b in binned(mr, "solve_time_s", width)}
    bins = sorted({vertex_bin(r["vertices"], width) for r in mr})
    table = []
    for b in bins:
        thesis = TABLE_5_1.get(b) if width == BIN_VERTICES else None
        row: dict[str, Any] = {"vertices": b,
                               "trials": max((var[(m, b)]["n"] for m in METHODS if (m, b) in var),
                                             default=0)}
        for m in METHODS:
            v, t = var.get((m, b)), tim.get((m, b))
            row[f"{m}_vars"] = None if v is None else v["mean"]
            row[f"{m}_vars_thesis"] = None if thesis is None else thesis[m][0]
            row[f"{m}_time_s"] = None if t is None else t["mean"]
            row[f"{m}_time_s_thesis"] = None if thesis is None else thesis[m][1]
        table.append(row)
    return table


def _ordering(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """How often the per-trial ordering of the max subgraph variables holds.

    The ordering is Optimal >= ExactDnC >= DnC30 >= DnC50; Table 5.1 shows it for the bin
    means.
    """
    n = ok_opt_ex = ok_ex_30 = ok_30_50 = 0
    for r in rows:
        v = {m["method"]: m.get("max_subgraph_variables") for m in r.get("methods", [])}
        if any(v.get(m) is None for m in METHODS):
            continue
        n += 1
        ok_opt_ex += v["optimal"] >= v["exact-dnc"]
        ok_ex_30 += v["exact-dnc"] >= v["dnc30"]
        ok_30_50 += v["dnc30"] >= v["dnc50"]
    return {"trials": n, "optimal_ge_exact": ok_opt_ex, "exact_ge_dnc30": ok_ex_30,
            "dnc30_ge_dnc50": ok_30_50}


def reduce_table_5_1(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    """Table 5.1 (CSV ``table-5.1.csv``, PNG ``table-5.1.png``: ours vs the thesis)."""
    table = table_5_1(rows)
    data: dict[str, Any] = {"rows": table, "ordering": _ordering(rows),
                            "csv": _csv(out, "table-5.1.csv", table)}
    if out is not None and table:
        from aheadcover.plotting.chapter5 import plot_table_5_1

        data["figure"] = plot_table_5_1(table, out / "table-5.1.png", time_limit_s=_limit(rows))
    return data


def _figure(rows: Sequence[Mapping[str, Any]], out: Path | None, name: str, key: str,
            ylabel: str, title: str, **plot_kw: Any) -> dict[str, Any]:
    mr = method_rows(rows)
    b = binned(mr, key)
    data: dict[str, Any] = {"rows": b, "csv": _csv(out, f"{name}.csv", b)}
    if out is not None and b:
        from aheadcover.plotting.chapter5 import plot_binned

        data["figure"] = plot_binned(b, ylabel=ylabel, title=title, path=out / f"{name}.png",
                                     **plot_kw)
    return data


def _limit(rows: Sequence[Mapping[str, Any]]) -> float | None:
    lims = {float(r["solver_time_limit_s"]) for r in rows if r.get("solver_time_limit_s")}
    return max(lims) if lims else None


def reduce_fig_5_6(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    """Fig. 5.6: Conformal full-corridor distance / selective UAV distance per vertex bin."""
    d = _figure(rows, out, "fig-5.6", "conformal_over_selective",
                "Conformal distance / selective distance [-]",
                "Fig. 5.6: complete (Conformal) vs hidden-only coverage, UAV distance", hline=1.0)
    mr = method_rows(rows)
    d["ratio"] = {m: distribution([r["conformal_over_selective"] for r in mr
                                   if r["method"] == m]) for m in METHODS}
    return d


def reduce_fig_5_7(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    """Fig. 5.7: solve time per vertex bin (line at the budget ``t_total``)."""
    lim = _limit(rows)
    d = _figure(rows, out, "fig-5.7", "solve_time_s", "MILP solution time [s]",
                f"Fig. 5.7: solution time (t_total = {lim:g} s)" if lim else "Fig. 5.7",
                hline=lim)
    mr = method_rows(rows)
    d["at_limit_fraction"] = {m: _frac([r["solve_time_s"] >= 0.95 * lim for r in mr
                                        if r["method"] == m]) for m in METHODS} if lim else None
    return d


def _frac(flags: Sequence[bool]) -> float | None:
    return float(np.mean(flags)) if flags else None


def reduce_fig_5_8(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    """Fig. 5.8: simulated covered cells per vertex bin, and the simulated / reward ratio.

    The thesis: the simulated coverage is "consistently within 20 %" of the MILP reward.
    """
    mr = method_rows(rows)
    b = binned(mr, "simulated_covered")
    ratios = {m: [r["simulated_over_reward"] for r in mr if r["method"] == m] for m in METHODS}
    allr = [x for v in ratios.values() for x in v if x is not None]
    data: dict[str, Any] = {
        "rows": b, "csv": _csv(out, "fig-5.8.csv", b),
        "simulated_over_reward": {m: distribution(v) for m, v in ratios.items()},
        "within_20_percent_fraction": _frac([abs(x - 1.0) <= 0.2 for x in allr]),
        "csv_ratio": _csv(out, "fig-5.8-ratio.csv",
                          [{"seed": r["seed"], "vertices": r["vertices"], "method": r["method"],
                            "reward": r["reward"], "simulated_covered": r["simulated_covered"],
                            "simulated_over_reward": r["simulated_over_reward"]} for r in mr]),
    }
    if out is not None and b:
        from aheadcover.plotting.chapter5 import plot_fig_5_8

        data["figure"] = plot_fig_5_8(b, ratios, out / "fig-5.8.png")
    return data


def reduce_fig_5_9(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    """Fig. 5.9: MILP reward (hidden cells of the chosen lines) per vertex bin."""
    d = _figure(rows, out, "fig-5.9", "reward", "MILP reward [cells]",
                "Fig. 5.9: reward from the MILP solver")
    d["proposition_checks"] = proposition_checks(rows)
    return d


def reduce_fig_5_10(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    """Fig. 5.10: max subgraph variables per vertex bin (log scale)."""
    d = _figure(rows, out, "fig-5.10", "max_subgraph_variables",
                "max. variables in a subgraph (thesis MILP) [-]",
                "Fig. 5.10: maximum number of variables in subgraphs", logy=True,
                thesis={m: [(v, TABLE_5_1[v][m][0]) for v in sorted(TABLE_5_1)] for m in METHODS})
    d["ordering"] = _ordering(rows)
    return d


def reduce_fig_5_11(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    """Fig. 5.11: UAV path distance per vertex bin (V_uav = 20 m/s, t_total = 120 s)."""
    lim = _limit(rows)
    return _figure(rows, out, "fig-5.11", "uav_distance_m", "UAV path distance [m]",
                   "Fig. 5.11: UAV path distance" + (f" (t_total = {lim:g} s)" if lim else ""))


def proposition_checks(rows: Sequence[Mapping[str, Any]], tol: float = 1e-6) -> dict[str, Any]:
    """Prop. 5.4.2 and 5.4.3 on every trial where the Optimal reward is proven optimal.

    ``exact_equal``: ExactDnC's reward equals it where ExactDnC's reward is proven too;
    ``exact_not_above`` / ``lossy_within_bound``: no method exceeds it, DnC30/50 are
    within ``rho R_T`` of it. Counts of trials checked and of violations.
    """
    checked = viol_equal = viol_above = viol_bound = n_equal = 0
    for r in rows:
        m = {x["method"]: x for x in r.get("methods", [])}
        opt = m.get("optimal")
        if opt is None or not opt.get("reward_proven_optimal"):
            continue
        checked += 1
        best = float(opt["reward"])
        for name, x in m.items():
            if name != "optimal" and float(x["reward"]) > best + tol:
                viol_above += 1
            if name in RHO and float(x["reward"]) < best - RHO[name] * float(r["reward_total"]) - tol:
                viol_bound += 1
        ex = m.get("exact-dnc")
        if ex is not None and ex.get("reward_proven_optimal"):
            n_equal += 1
            viol_equal += abs(float(ex["reward"]) - best) > tol
    return {"trials_with_proven_optimum": checked, "exact_compared": n_equal,
            "exact_not_equal": viol_equal, "above_optimum": viol_above,
            "lossy_below_bound": viol_bound}


def reduce_all(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    """Everything of ch. 5.5.1–5.5.2: Table 5.1 and Fig. 5.6–5.10."""
    return {"trials": len(rows), "table-5.1": reduce_table_5_1(rows, out),
            "fig-5.6": reduce_fig_5_6(rows, out), "fig-5.7": reduce_fig_5_7(rows, out),
            "fig-5.8": reduce_fig_5_8(rows, out), "fig-5.9": reduce_fig_5_9(rows, out),
            "fig-5.10": reduce_fig_5_10(rows, out)}


def _reduce_path_lengths(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    return {"trials": len(rows), "fig-5.11": reduce_fig_5_11(rows, out)}


REDUCTIONS: dict[str, Callable[[Sequence[Mapping[str, Any]], Path | None], dict[str, Any]]] = {
    "table-5.1": reduce_table_5_1, "fig-5.6": reduce_fig_5_6, "fig-5.7": reduce_fig_5_7,
    "fig-5.8": reduce_fig_5_8, "fig-5.9": reduce_fig_5_9, "fig-5.10": reduce_fig_5_10,
    "fig-5.11": reduce_fig_5_11,
}


# ------------------------------------------------------------------------------ sweeps
def _trial_time_limit_s(p: Mapping[str, Any]) -> float:
    """Wall-clock limit of one trial [s]: every method's budget with 50 % slack, plus 10 min.

    The 10 min are for the world, the plans and the simulation.
    """
    return 1.5 * len(p["methods"]) * float(p["solver_time_limit_s"]) + 600.0


#: The chapter-5 sweeps: ``ch5-selective`` (ch. 5.5.1–5.5.2) and ``ch5-path-lengths`` (5.5.3).
SWEEPS = (
    Sweep("ch5-selective", "ch. 5.5: random worlds x {Optimal, ExactDnC, DnC30, DnC50} "
          "(Table 5.1, Fig. 5.6-5.10)", selective_trial, defaults=dict(THESIS_PARAMS),
          default_trials=THESIS_TRIALS, reduce=reduce_all,
          time_limit_s=_trial_time_limit_s(THESIS_PARAMS),
          solver_time_limit_key="solver_time_limit_s"),
    Sweep("ch5-path-lengths", "ch. 5.5.3: UAV path distance at V_uav = 20 m/s, t_total = 120 s "
          "(Fig. 5.11)", selective_trial, defaults=dict(PATH_LENGTH_PARAMS),
          default_trials=PATH_LENGTH_TRIALS, reduce=_reduce_path_lengths,
          time_limit_s=_trial_time_limit_s(PATH_LENGTH_PARAMS),
          solver_time_limit_key="solver_time_limit_s"),
)


#: Reproduce defaults: few trials and a short budget; everything else is the thesis's
#: setting, so ``--trials 100 --time-limit 1000`` (Fig. 5.11: ``--trials 1000
#: --time-limit 120``) is the thesis's experiment.
REPRODUCE_TRIALS, REPRODUCE_TIME_LIMIT_S = 3, 5.0


def run_entry(name: str, out: Path | None, cell_m: float | None = None,
              progress: Progress = None, *, trials: int | None = None,
              time_limit_s: float | None = None, store: str | Path | None = None,
              executor: str = "inline", workers: int | None = None,
              overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """``aheadcover reproduce NAME`` for the ch. 5 entries: run (or resume) the sweep, reduce.

    Parameters
    ----------
    name : {'table-5.1', 'fig-5.6', …, 'fig-5.11'}
    out : path, optional
        Folder for the CSV and PNG (and, by default, the result store ``results.sqlite``).
    cell_m : float, optional
        Raster cell [m] (default 5, :data:`THESIS_PARAMS`).
    trials, time_limit_s : optional
        Trials (seeds) and the per-method solve budget ``t_total`` [s] (defaults
        :data:`REPRODUCE_TRIALS`, :data:`REPRODUCE_TIME_LIMIT_S`).
    store : path, optional
        SQLite store; trials already in it are not run again. Entries with the same
        settings share trials (``table-5.1`` and ``fig-5.6``–``fig-5.10`` use the same
        sweep), so one store for all of them runs each world once.
    executor, workers
        Where the trials run (:class:`aheadcover.experiments.executors.ExecutorSpec`).
    overrides : mapping, optional
        Other trial parameters (:data:`THESIS_PARAMS` keys), e.g. ``obstacles_max``.
    """
    from aheadcover.experiments.runner import ExecutorSpec, RunOptions, run_sweep

    check_choice("experiment", name, tuple(REDUCTIONS))
    wanted = "ch5-path-lengths" if name == "fig-5.11" else "ch5-selective"
    sweep = next(s for s in SWEEPS if s.name == wanted)
    ov: dict[str, Any] = {"cell_m": float(THESIS_PARAMS["cell_m"] if cell_m is None else cell_m),
                          **dict(overrides or {})}
    ov["solver_time_limit_s"] = float(REPRODUCE_TIME_LIMIT_S if time_limit_s is None
                                      else time_limit_s)
    n = REPRODUCE_TRIALS if trials is None else int(trials)
    fixed, _ = sweep.parameters(ov)
    if store is None:
        store = (out if out is not None else Path(".")) / "results.sqlite"
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    Path(store).parent.mkdir(parents=True, exist_ok=True)
    res = run_sweep(dataclasses.replace(sweep, reduce=REDUCTIONS[name]), store,
                    run=RunOptions(trials=n, overrides=ov, time_limit_s=_trial_time_limit_s(fixed),
                                   out=out),
                    executor=ExecutorSpec(executor, workers=workers), progress=progress)
    table = res.pop("table") or {}
    return {**table, "sweep": {k: res[k] for k in ("experiment", "store", "trials", "already_done",
                                                    "ran", "totals", "complete", "failures",
                                                    "wall_time_s")},
            "settings": {k: fixed[k] for k in ("obstacles_min", "obstacles_max", "cell_m",
                                               "uav_speed_mps", "solver_time_limit_s",
                                               "backend", "phases")}}


#: The chapter-5 entries of ``aheadcover reproduce`` (listed in
#: :data:`aheadcover.experiments.registry.MODULES`): each runs (or resumes) its sweep.
ENTRIES = tuple(Entry(name, text, functools.partial(run_entry, name), 5.0, SWEEP_OPTIONS)
                for name, text in (
    ("table-5.1", "max subgraph variables and solve time per method vs vertices, beside the "
                  "thesis"),
    ("fig-5.6", "UAV distance: Conformal full corridor / hidden regions only"),
    ("fig-5.7", "MILP solution time per method vs vertices"),
    ("fig-5.8", "simulated covered cells per method vs vertices, simulated/reward"),
    ("fig-5.9", "MILP reward per method vs vertices (and Prop. 5.4.2/5.4.3 checks)"),
    ("fig-5.10", "max variables in a subgraph per method vs vertices"),
    ("fig-5.11", "UAV path distance at V_uav = 20 m/s, t_total = 120 s (small default limit)"),
))
