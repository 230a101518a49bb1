"""Chapter 3 reproductions: Table 3.2, Fig. 3.6, Fig. 3.7/3.8.

Each function computes rows (plain dicts, SI units) and, given an output folder, writes
its figure and CSV there. Settings of ch. 3.5: v_gv = 5 m/s, w = 400 m, f = 100 m; the
route shapes are defined in :mod:`aheadcover.routes.generators`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from aheadcover.coverage import min_uav_speed
from aheadcover.defaults import KNOWN_FOOTPRINT_M, KNOWN_GV_SPEED_MPS, KNOWN_WIDTH_M
from aheadcover.experiments.entries import Entry, rows_of
from aheadcover.experiments.sweeps import Sweep
from aheadcover.geometry.corridor import Corridor
from aheadcover.io.tables import write_rows_csv
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.routes.generators import THESIS_ROUTES, thesis_route
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate

WIDTH_M, FOOTPRINT_M, GV_SPEED_MPS = KNOWN_WIDTH_M, KNOWN_FOOTPRINT_M, KNOWN_GV_SPEED_MPS
#: Table 3.2 of the thesis: minimum speed [m/s] and % coverage at it.
TABLE_3_2 = {"straight": (21, 99.96), "r200": (29, 99.89), "r400": (25, 99.91),
             "r600": (25, 99.95), "r800": (23, 99.96), "r1000": (23, 99.94),
             "random": (25, 99.63), "spiral": (29, 99.92)}

Progress = Callable[[float], None] | None


def _corridor(name: str) -> Corridor:
    return Corridor(thesis_route(name, width_m=WIDTH_M), WIDTH_M, GV_SPEED_MPS, FOOTPRINT_M)


def table_3_2(out: Path | None = None, cell_m: float = 1.0, required_fraction: float = 0.995,
              tolerance_mps: float = 0.05, routes: Sequence[str] = THESIS_ROUTES,
              progress: Progress = None) -> list[dict[str, Any]]:
    """Minimum Conformal speed for (near-)complete coverage per route type (Table 3.2).

    ``min_uav_speed_mps`` with the project's window (the route known ``lookahead_m`` = 2f
    beyond the deadline); ``min_uav_speed_literal_window_mps`` with the thesis's literal window
    (f beyond it, 3.2), which needs more (docs/thesis-notes.md, "the window").
    """
    rows = []
    for k, name in enumerate(routes):
        c = _corridor(name)
        ras = rasterize(c, cell_m)
        planner = ConformalPlanner()
        res = min_uav_speed(planner, c, ras, required_fraction=required_fraction,
                            tolerance_mps=tolerance_mps)
        literal = min_uav_speed(ConformalPlanner(lookahead_m=c.footprint_m), c, ras,
                                required_fraction=required_fraction, tolerance_mps=tolerance_mps)
        thesis_v, thesis_cov = TABLE_3_2.get(name, (None, None))
        rows.append({"route": name, "min_uav_speed_mps": res.min_uav_speed_mps,
                     "lookahead_m": planner.default_lookahead_m(c),
                     "min_uav_speed_literal_window_mps": literal.min_uav_speed_mps,
                     "literal_lookahead_m": c.footprint_m,
                     "coverage_fraction": res.coverage_fraction,
                     "thesis_min_uav_speed_mps": thesis_v,
                     "thesis_coverage_fraction": None if thesis_cov is None else thesis_cov / 100,
                     "lower_bound_mps": res.lower_bound_mps, "upper_bound_mps": res.upper_bound_mps,
                     "required_fraction": required_fraction, "cell_m": cell_m})
        if out is not None:  # finished rows are saved as they come (Ctrl-C keeps them)
            out.mkdir(parents=True, exist_ok=True)
            write_rows_csv(out / "table-3.2.csv", rows)
        if progress:
            progress((k + 1) / len(routes))
    return rows


def fig_3_6(out: Path | None = None, cell_m: float = 2.0,
            speeds_mps: Sequence[float] = tuple(range(15, 41)),
            routes: Sequence[str] = THESIS_ROUTES, progress: Progress = None
            ) -> list[dict[str, Any]]:
    """Coverage fraction against UAV speed for every route type (Fig. 3.6)."""
    rows = []
    total = len(routes) * len(speeds_mps)
    done = 0
    for name in routes:
        c = _corridor(name)
        ras = rasterize(c, cell_m)
        for v in speeds_mps:
            s = simulate(ConformalPlanner().plan(c, float(v)), ras).summary()
            rows.append({"route": name, "uav_speed_mps": float(v),
                         "coverage_fraction": s["coverage_fraction"],
                         "cells_expired": s["cells_expired"], "cells_unseen": s["cells_unseen"],
                         "uav_distance_m": s["uav_distance_m"], "cell_m": cell_m})
            if out is not None and len(rows) % len(speeds_mps) == 0:  # a route done: save
                out.mkdir(parents=True, exist_ok=True)
                write_rows_csv(out / "fig-3.6.csv", rows)
            done += 1
            if progress:
                progress(done / total)
    if out is not None:
        from aheadcover.plotting.chapter3 import plot_fig_3_6

        out.mkdir(parents=True, exist_ok=True)
        write_rows_csv(out / "fig-3.6.csv", rows)
        plot_fig_3_6(rows, path=out / "fig-3.6.png")
    return rows


def coverage_maps(out: Path | None, routes: Sequence[str], speeds_mps: Sequence[float],
                  cell_m: float = 2.0, name: str = "fig-3.7", progress: Progress = None,
                  ncols: int | None = None) -> list[dict[str, Any]]:
    """Covered (dark) and expired (light) cells on routes at speeds (Fig. 3.7 / 3.8)."""
    results = []
    rows = []
    for i, rname in enumerate(routes):
        c = _corridor(rname)
        ras = rasterize(c, cell_m)
        for v in speeds_mps:
            res = simulate(ConformalPlanner().plan(c, float(v)), ras)
            results.append(res)
            rows.append({"route": rname, "uav_speed_mps": float(v),
                         "coverage_fraction": res.coverage_fraction})
        if progress:
            progress((i + 1) / len(routes))
    if out is not None:
        from aheadcover.plotting.chapter3 import plot_coverage_grid

        out.mkdir(parents=True, exist_ok=True)
        write_rows_csv(out / f"{name}.csv", rows)
        plot_coverage_grid(results, ncols=ncols or len(speeds_mps),
                           labels=[str(r["route"]) for r in rows], path=out / f"{name}.png")
    return rows


def fig_3_7(out: Path | None = None, cell_m: float = 2.0, progress: Progress = None
            ) -> list[dict[str, Any]]:
    """Fig. 3.7: increasing UAV speed over several route types."""
    return coverage_maps(out, ("straight", "r200", "random", "spiral"), (20.0, 25.0, 30.0),
                         cell_m, "fig-3.7", progress)


def fig_3_8(out: Path | None = None, cell_m: float = 2.0, progress: Progress = None
            ) -> list[dict[str, Any]]:
    """Fig. 3.8: coverage at 25 m/s as the route's minimum radius grows."""
    return coverage_maps(out, ("r200", "r400", "r600", "r800", "r1000"), (25.0,), cell_m,
                         "fig-3.8", progress, ncols=5)


def monotone_trend(rows: Sequence[dict[str, Any]]) -> bool:
    """True if tighter curves need at least as much speed: r200 >= r1000 >= straight."""
    v = {r["route"]: r["min_uav_speed_mps"] for r in rows}
    return bool(np.all(np.diff([v["straight"], v["r1000"], v["r200"]]) >= 0))


def bounds_3_4(out: Path | None = None, cell_m: float = 4.0, progress: Progress = None
               ) -> list[dict[str, Any]]:
    """The closed forms of ch. 3.4 beside Conformal on the routes they describe.

    For each: the closed-form ratio ``d_uav/d_gv``, the Conformal plan's own ratio (plan
    length over route length) and its simulated minimum speed over ``v_gv`` (99.5 % of cells):
    (3.3) on a straight route; (3.7) on alternating arcs of radius 1.05·w/2, each spanning one
    traversal spacing (Fig. 3.4; at exactly w/2 the inner edge collapses and the placement is
    degenerate); (3.9) on one curve of radius w/2 turning 270°. (3.8) bounds them all.
    """
    from aheadcover.geometry.path import ArcPath
    from aheadcover.geometry.route import Route
    from aheadcover.theory import known

    w, f, v = WIDTH_M, FOOTPRINT_M, GV_SPEED_MPS
    r_alt = 1.05 * w / 2
    theta = 2 * np.arcsin(f / (2 * (r_alt + w / 2)))
    n = int(2000.0 / (r_alt * theta))
    alternating = Route(ArcPath.from_lengths_curvatures(
        np.full(n, r_alt * theta), np.resize([1.0, -1.0], n) / r_alt))
    cases = [
        ("(3.3) straight", Route.straight(2000.0), known.straight_ratio(w, f)),
        ("(3.7) alternating arcs, Fig. 3.4", alternating, known.worst_case_ratio(w, f, r_alt)),
        ("(3.9) single curve r = w/2", Route.from_primitives([("straight", 100.0),
                                                             ("arc", w / 2, 1.5 * np.pi)]),
         known.single_curve_ratio(w, f)),
    ]
    rows = []
    for k, (name, route, ratio) in enumerate(cases):
        c = Corridor(route, w, v, f)
        plan = ConformalPlanner().plan(c, 2 * w / f * v)
        ms = min_uav_speed(ConformalPlanner(), c, rasterize(c, cell_m), tolerance_mps=0.05)
        rows.append({"case": name, "closed_form_ratio": ratio,
                     "plan_ratio": plan.distance_m / route.length_m,
                     "min_speed_ratio": (ms.min_uav_speed_mps or float("nan")) / v,
                     "sufficient_bound_3_8": known.sufficient_ratio(w, f),
                     "route_length_m": route.length_m, "cell_m": cell_m})
        if progress:
            progress((k + 1) / len(cases))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_rows_csv(out / "bounds-3.4.csv", rows)
    return rows


# ---------------------------------------------------------------------- sweeps (issue 8)
def _min_speed_random_trial(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """Minimum Conformal speed on ``random_route(seed, 2/w, length)`` (Table 3.2 extension)."""
    from aheadcover.coverage import min_uav_speed
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.plans.conformal import ConformalPlanner
    from aheadcover.routes.generators import random_route
    from aheadcover.simulation.raster import rasterize

    w = float(p["width_m"])
    kmax = p["max_curvature_per_m"] if p["max_curvature_per_m"] is not None else 2.0 / w
    route = random_route(seed, kmax, p["length_m"], min_stretch_m=p["min_stretch_m"],
                         max_stretch_m=p["max_stretch_m"], lead_in_m=p["lead_in_m"])
    c = Corridor(route, w, p["gv_speed_mps"], p["footprint_m"])
    ras = rasterize(c, p["cell_m"])
    res = min_uav_speed(ConformalPlanner(), c, ras, required_fraction=p["required_fraction"],
                        tolerance_mps=p["tolerance_mps"])
    return {"min_uav_speed_mps": res.min_uav_speed_mps,
            "coverage_fraction": res.coverage_fraction,
            "lower_bound_mps": res.lower_bound_mps, "upper_bound_mps": res.upper_bound_mps,
            "evaluations": len(res.evaluations), "n_cells": ras.n_cells,
            "max_curvature_per_m": kmax}


def _stats(values: Sequence[float]) -> dict[str, Any]:
    import numpy as np

    if not values:
        return {"n": 0}
    a = np.asarray(values, dtype=float)
    q = np.quantile(a, [0.05, 0.5, 0.95])
    return {"n": int(a.size), "mean": float(a.mean()),
            "std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
            "sem": float(a.std(ddof=1) / np.sqrt(a.size)) if a.size > 1 else 0.0,
            "min": float(a.min()), "p05": float(q[0]), "median": float(q[1]),
            "p95": float(q[2]), "max": float(a.max())}


def _min_speed_random_reduce(rows: Sequence[Mapping[str, Any]], out: Path | None
                             ) -> dict[str, Any]:
    speeds = [float(r["min_uav_speed_mps"]) for r in rows if r["min_uav_speed_mps"] is not None]
    table = [{"seed": r["seed"], "min_uav_speed_mps": r["min_uav_speed_mps"],
              "coverage_fraction": r["coverage_fraction"], "lower_bound_mps": r["lower_bound_mps"],
              "upper_bound_mps": r["upper_bound_mps"]} for r in rows]
    within = [r for r in rows if r["min_uav_speed_mps"] is not None
              and r["lower_bound_mps"] <= r["min_uav_speed_mps"] <= r["upper_bound_mps"]]
    data: dict[str, Any] = {
        "min_uav_speed_mps": _stats(speeds),
        "no_speed_found": len(rows) - len(speeds),
        "within_bounds_fraction": len(within) / len(rows) if rows else None,
        "thesis_random_route_mps": 25.0,
        "rows": table}
    if out is not None and rows:
        out.mkdir(parents=True, exist_ok=True)
        write_rows_csv(out / "min-speed-random.csv", table)
        if speeds:
            from aheadcover.plotting.chapter3 import plot_min_speed_histogram

            plot_min_speed_histogram(speeds, 25.0, path=out / "min-speed-random.png")
            data["figure"] = str(out / "min-speed-random.png")
    return data


_MIN_SPEED_RANDOM = Sweep(
    "min-speed-random",
    "minimum Conformal speed on random routes with curvature <= 2/w, one trial per seed "
    "(Monte-Carlo Table 3.2)",
    _min_speed_random_trial,
    defaults={"width_m": 400.0, "footprint_m": 100.0, "gv_speed_mps": 5.0, "length_m": 2000.0,
              "max_curvature_per_m": None, "min_stretch_m": 50.0, "max_stretch_m": 300.0,
              "lead_in_m": 200.0, "cell_m": 8.0, "required_fraction": 0.995,
              "tolerance_mps": 0.05},
    default_trials=100, reduce=_min_speed_random_reduce, time_limit_s=600.0)


# ---------------------------------------------------------------------- coverage-speed
def _coverage_speed_trial(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """Coverage of one thesis route type at one UAV speed (one point of Fig. 3.6)."""
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.plans.conformal import ConformalPlanner
    from aheadcover.routes.generators import thesis_route
    from aheadcover.simulation.raster import rasterize
    from aheadcover.simulation.simulate import simulate

    w = float(p["width_m"])
    c = Corridor(thesis_route(p["route"], seed=seed, width_m=w), w, p["gv_speed_mps"],
                 p["footprint_m"])
    s = simulate(ConformalPlanner().plan(c, float(p["uav_speed_mps"])),
                 rasterize(c, p["cell_m"])).summary()
    return {"coverage_fraction": s["coverage_fraction"], "cells_expired": s["cells_expired"],
            "cells_unseen": s["cells_unseen"], "uav_distance_m": s["uav_distance_m"]}


def _coverage_speed_reduce(rows: Sequence[Mapping[str, Any]], out: Path | None
                           ) -> dict[str, Any]:
    groups: dict[tuple[str, float], list[float]] = {}
    for r in rows:
        groups.setdefault((str(r["route"]), float(r["uav_speed_mps"])), []).append(
            float(r["coverage_fraction"]))
    table: list[dict[str, Any]] = [
        {"route": k[0], "uav_speed_mps": k[1], "coverage_fraction": sum(v) / len(v),
         "coverage_min": min(v), "coverage_max": max(v), "seeds": len(v)}
        for k, v in groups.items()]
    required = 0.995
    first_full: dict[str, float | None] = {}
    for (route, speed), v in sorted(groups.items()):
        first_full.setdefault(route, None)
        if first_full[route] is None and sum(v) / len(v) >= required:
            first_full[route] = speed
    data: dict[str, Any] = {"rows": table, "first_speed_reaching_0.995_mps": first_full}
    if out is not None and table:
        from aheadcover.plotting.chapter3 import plot_fig_3_6

        out.mkdir(parents=True, exist_ok=True)
        write_rows_csv(out / "coverage-speed.csv", table)
        plot_fig_3_6(table, path=out / "coverage-speed.png", close=True)
        data["figure"] = str(out / "coverage-speed.png")
    return data


_COVERAGE_SPEED = Sweep(
    "coverage-speed",
    "coverage against UAV speed per thesis route type (Fig. 3.6's grid as trials)",
    _coverage_speed_trial,
    defaults={"width_m": 400.0, "footprint_m": 100.0, "gv_speed_mps": 5.0, "cell_m": 2.0},
    grid={"route": ["straight", "r200", "r400", "r600", "r800", "r1000", "random", "spiral"],
          "uav_speed_mps": [float(v) for v in range(15, 41)]},
    seeded=lambda p: p["route"] == "random", default_trials=1,
    reduce=_coverage_speed_reduce, time_limit_s=600.0)

#: The chapter-3 sweeps (listed in :data:`aheadcover.experiments.registry.MODULES`).
SWEEPS = (_MIN_SPEED_RANDOM, _COVERAGE_SPEED)


# ---------------------------------------------------------------------- reproduce entries
def _table_3_2_entry(out: Path | None, cell_m: float | None, progress: Progress
                     ) -> dict[str, Any]:
    rows = table_3_2(out, cell_m=cell_m or 2.0, progress=progress)
    return {"rows": rows, "tighter_curves_need_more_speed": monotone_trend(rows),
            "window": "min_uav_speed_mps: route known 2f beyond the deadline (lookahead_m, the "
                      "default); min_uav_speed_literal_window_mps: the thesis's literal f"}


#: The chapter-3 entries of ``aheadcover reproduce`` (listed in
#: :data:`aheadcover.experiments.registry.MODULES`).
ENTRIES = (
    Entry("table-3.2", "minimum UAV speed per route type (Conformal; window 2f, and the "
                       "thesis's literal f)", _table_3_2_entry, 2.0),
    Entry("fig-3.6", "coverage against UAV speed, 15–40 m/s, per route type",
          rows_of(fig_3_6, 2.0), 2.0),
    Entry("fig-3.7", "coverage maps at increasing speed", rows_of(fig_3_7, 2.0), 2.0),
    Entry("fig-3.8", "coverage maps at 25 m/s as the radius grows", rows_of(fig_3_8, 2.0), 2.0),
    Entry("bounds-3.4", "closed forms (3.3), (3.7), (3.9) beside Conformal on their routes",
          rows_of(bounds_3_4, 2.0), 4.0),
)
