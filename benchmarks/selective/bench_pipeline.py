"""Benchmark: the ch. 5 geometry pipeline on random worlds, wall time split by stage.

Usage::

    .venv/bin/python benchmarks/selective/bench_pipeline.py                 # 100 obstacles
    .venv/bin/python benchmarks/selective/bench_pipeline.py --cell 2.5 --seeds 3
    .venv/bin/python benchmarks/selective/bench_pipeline.py --sizes 20 40 60 80 100 --seeds 10
    .venv/bin/python benchmarks/selective/bench_pipeline.py --json

The first form times graph construction for 100-obstacle worlds at the default cell size
(5 m; the thesis states none) with the thesis parameters (V_gv = 1, V_uav = 5, w = 200,
d = 300, f = 25). ``--sizes`` also prints the distribution of graph sizes over obstacle
counts (compare Table 5.1's 0–200 vertices).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

from aheadcover.routes.rrtstar import RRTStarOptions
from aheadcover.selective.environment import random_environment
from aheadcover.selective.pipeline import STAGES, SelectiveParams, build_selective_graph


def run(n_obstacles: int, seed: int, params: SelectiveParams) -> dict[str, object]:
    t0 = time.perf_counter()
    env = random_environment(n_obstacles, seed)
    t_world = time.perf_counter() - t0
    res = build_selective_graph(env, params)
    total = time.perf_counter() - t0
    s = res.summary()
    return {"obstacles": n_obstacles, "seed": seed, "world_s": t_world, **s["timings_s"],
            "total_s": total, "hidden_cells": s["hidden_cells"], "polygons": s["polygons"],
            "components": s["components"], "sweep_lines": s["sweep_lines"],
            "vertices": s["vertices"], "edges": s["edges"],
            "visibility_samples": res.visibility.n_samples, "cells": res.hidden.raster.n_cells}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100], help="obstacle counts")
    ap.add_argument("--seeds", type=int, default=5, help="worlds per obstacle count")
    ap.add_argument("--seed0", type=int, default=5000, help="first world seed")
    ap.add_argument("--cell", type=float, default=5.0, help="cell size [m]")
    ap.add_argument("--step", type=float, default=5.0, help="visibility step [m]")
    ap.add_argument("--iterations", type=int, default=RRTStarOptions().max_iterations,
                    help="RRT* iterations")
    ap.add_argument("--travel", choices=["straight", "dubins"], default="straight")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args(argv)
    params = SelectiveParams(cell_m=a.cell, step_m=a.step, travel=a.travel,
                             rrt=RRTStarOptions(max_iterations=a.iterations))
    rows = [run(n, a.seed0 + k, params) for n in a.sizes for k in range(a.seeds)]
    if a.json:
        print(json.dumps({"cell_m": a.cell, "step_m": a.step, "rows": rows}))
        return 0
    cols = ["world_s", *STAGES, "total_s"]
    print(f"cell {a.cell:g} m, visibility step {a.step:g} m, RRT* {a.iterations} iterations, "
          f"travel {a.travel}")
    print("| obstacles | seed | " + " | ".join(cols) + " | hidden cells | polygons | lines "
          "| vertices | edges |")
    print("|" + "---|" * (len(cols) + 7))
    for r in rows:
        print(f"| {r['obstacles']} | {r['seed']} | "
              + " | ".join(f"{r[c]:.2f}" for c in cols)
              + f" | {r['hidden_cells']} | {r['polygons']} | {r['sweep_lines']} | "
                f"{r['vertices']} | {r['edges']} |")
    for n in a.sizes:
        sub = [r for r in rows if r["obstacles"] == n]
        med = {c: statistics.median(float(r[c]) for r in sub) for c in cols}  # type: ignore[arg-type]
        v = sorted(int(r["vertices"]) for r in sub)  # type: ignore[call-overload]
        print(f"| {n} | median | " + " | ".join(f"{med[c]:.2f}" for c in cols)
              + f" | | | | {v[0]}–{v[-1]} (median {statistics.median(v):g}) | |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
