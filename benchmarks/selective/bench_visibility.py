"""Benchmark: the visibility stage with the built-in sweep against CGAL (pyvispoly), side by side.

Usage::

    .venv/bin/python benchmarks/selective/bench_visibility.py                # 20/60/100 obstacles
    .venv/bin/python benchmarks/selective/bench_visibility.py --sizes 100 --seeds 5 --repeats 5

For each random world (ch. 5.5, thesis parameters: route by RRT*, w = 200 m, 5 m step) the
whole visibility stage (:func:`sample_visibility`, clipped to the corridor hull as the
pipeline does) runs with each backend in alternation, ``--repeats`` times; the table gives the
medians and their ratio, and checks that both backends give the same polygons.
"""

from __future__ import annotations

import argparse
import statistics
import time

from aheadcover.routes.rrtstar import RRTStarOptions, plan_route
from aheadcover.selective.environment import random_environment
from aheadcover.selective.visibility import VisibilitySolver, corridor_region, sample_visibility


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[20, 60, 100])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--step", type=float, default=5.0)
    args = ap.parse_args()
    print("obstacles seed  views  free-space vertices  builtin [s]  cgal [s]  builtin/cgal  "
          "max area diff")
    ratios = []
    for n in args.sizes:
        for seed in range(args.seeds):
            env = random_environment(n, seed)
            env = env.with_route(plan_route(env, RRTStarOptions(seed=seed)).route)
            times: dict[str, list[float]] = {"builtin": [], "cgal": []}
            out = {}
            sample_visibility(env, env.route, args.step, 1.0, 200.0, "builtin")  # compile once
            for _ in range(args.repeats):
                for backend in ("builtin", "cgal"):
                    t0 = time.perf_counter()
                    out[backend] = sample_visibility(env, env.route, args.step, 1.0, 200.0,
                                                     backend)
                    times[backend].append(time.perf_counter() - t0)
            diff = max(a.symmetric_difference(b).area / b.area
                       for a, b in zip(out["builtin"].polygons, out["cgal"].polygons,
                                       strict=True))
            free = VisibilitySolver(env, corridor_region(env.route, 200.0)).free_space
            nv = len(free.exterior.coords) - 1 + sum(len(h.coords) - 1 for h in free.interiors)
            tb, tc = statistics.median(times["builtin"]), statistics.median(times["cgal"])
            ratios.append(tb / tc)
            print(f"{n:9d} {seed:4d} {out['cgal'].n_samples:6d} {nv:20d} {tb:12.3f} {tc:9.3f} "
                  f"{tb / tc:13.2f}  {diff:.1e}")
    print(f"median builtin/cgal over {len(ratios)} worlds: {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()
