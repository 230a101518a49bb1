"""Benchmark: one `cover` run on a 2 km route, w = 400 m, 1 m cells, Conformal plan (issue 2).

Reports, as medians of repeated runs in one process, the wall time of each stage and the
simulation's cost as a multiple of one numpy pass over the same cell arrays
(``np.minimum(expiry, cover, out=…)`` over all corridor cells), measured side by side, so
the ratio is meaningful on a shared, noisy machine.

    .venv/bin/python benchmarks/bench_cover.py [--repeat 7] [--routes straight,r200]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import numpy as np

from aheadcover.geometry.corridor import Corridor
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.routes.generators import thesis_route
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate


def median_time(fn, repeat: int) -> float:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--routes", default="straight,r200,random,spiral")
    ap.add_argument("--speed", type=float, default=30.0)
    args = ap.parse_args()
    rows = []
    for name in args.routes.split(","):
        c = Corridor(thesis_route(name), 400.0, 5.0, 100.0)
        t_raster = median_time(lambda c=c: rasterize(c, 1.0), max(3, args.repeat // 2))
        ras = rasterize(c, 1.0)
        planner = ConformalPlanner()
        t_plan = median_time(lambda c=c, p=planner: p.plan(c, args.speed), args.repeat)
        plan = planner.plan(c, args.speed)
        cover = simulate(plan, ras).cover_time_s
        out = np.empty_like(cover)
        simulate(plan, ras, engine="numba")  # compile (cached on disk after the first run)
        sims, sims_np, passes = [], [], []
        for _ in range(args.repeat):  # interleave, so all see the same machine load
            sims.append(median_time(lambda p=plan, r=ras: simulate(p, r, engine="numba"), 3))
            sims_np.append(median_time(lambda p=plan, r=ras: simulate(p, r, engine="numpy"), 1))
            passes.append(median_time(
                lambda r=ras, cv=cover, o=out: np.minimum(r.expiry_s, cv, out=o), 21))
        t_sim, t_np = statistics.median(sims), statistics.median(sims_np)
        t_pass = statistics.median(passes)
        rows.append({"route": name, "cells": ras.n_cells, "plan_pieces": plan.path.n_pieces,
                     "raster_s": t_raster, "plan_s": t_plan, "simulate_numba_s": t_sim,
                     "simulate_numpy_s": t_np, "cells_per_s": ras.n_cells / t_sim,
                     "numpy_pass_s": t_pass, "numba_over_pass": t_sim / t_pass,
                     "numpy_engine_over_pass": t_np / t_pass})
    print(json.dumps({"machine": platform.processor() or platform.machine(),
                      "python": platform.python_version(), "numpy": np.__version__,
                      "repeat": args.repeat, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
