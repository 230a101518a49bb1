"""UAV minimum speed on exact routes, on their 0.5 m polylines and on GPS-like tracks (issue 21
item 4): how much the route fit (``Route.from_polyline``, ``method='auto'``) changes what the
planners need.

    .venv/bin/python benchmarks/route_fit.py                 # r200, r400, random x 3 planners
    .venv/bin/python benchmarks/route_fit.py --routes r200 --planners conformal,trimmed
    .venv/bin/python benchmarks/route_fit.py --spline        # also the old spline fit

Inputs per route: ``exact`` (the thesis route's pieces, what ``aheadcover route thesis --name N
--out N.geojson`` writes and reads back), ``polyline`` (the 0.5 m CSV that ``--out N.csv``
writes, read back with ``read_route``), ``gps`` (a point every 5 m, i.e. 1 s at 5 m/s, with
Gaussian noise of 1 m per axis, seeded, read back the same way). Each speed is what

    aheadcover min-speed --route FILE --width 400 --footprint 100 --gv-speed 5 --cell 4 \\
        --planner P --json --quiet

prints for that file (the same library calls: corridor, raster, planner, bisection). One JSON
line per run on stdout as it finishes, then a markdown table.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from aheadcover.coverage import min_uav_speed
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.io.routes import read_route, write_route
from aheadcover.plans.registry import make_planner
from aheadcover.routes.generators import thesis_route
from aheadcover.simulation.raster import rasterize

WIDTH, FOOTPRINT, GV_SPEED, D_MAP = 400.0, 100.0, 5.0, 500.0
GPS_SPACING_M, GPS_SIGMA_M = 5.0, 1.0


def gps_points(route: Route, seed: int) -> np.ndarray:
    """A fix every 5 m along the route with N(0, 1 m) noise per axis."""
    rng = np.random.default_rng(seed)
    s = np.arange(0.0, route.length_m + 1e-9, GPS_SPACING_M)
    return route.position(s) + rng.normal(0.0, GPS_SIGMA_M, (s.size, 2))


def inputs(name: str, seed: int, spline: bool, folder: Path) -> dict[str, tuple[Route, float, str]]:
    """Route per input kind, with its fit time [s] and the file the CLI would read."""
    exact = thesis_route(name)
    out: dict[str, tuple[Route, float, str]] = {}
    geo = folder / f"{name}.geojson"
    write_route(exact, geo)
    out["exact"] = (read_route(geo), 0.0, geo.name)
    csv = folder / f"{name}.csv"
    write_route(exact, csv)
    gps = folder / f"{name}_gps{seed}.csv"
    rows = "".join(f"{x:.6f},{y:.6f}\n" for x, y in gps_points(exact, seed))
    gps.write_text("x_m,y_m\n" + rows)
    kinds = [("polyline", csv, {}), ("gps", gps, {})]
    if spline:
        kinds += [("polyline_spline", csv, {"method": "spline"}),
                  ("gps_spline", gps, {"method": "spline"})]
    for kind, path, fit in kinds:
        t = time.perf_counter()
        route = read_route(path, **fit)
        out[kind] = (route, time.perf_counter() - t, path.name)
    return out


def min_speed(route: Route, planner: str, cell: float) -> dict[str, Any]:
    corridor = Corridor(route, WIDTH, GV_SPEED, FOOTPRINT, d_map_m=D_MAP,
                        startup_delay_s=FOOTPRINT / GV_SPEED)
    t = time.perf_counter()
    res = min_uav_speed(make_planner(planner), corridor, rasterize(corridor, cell),
                        required_fraction=0.995, tolerance_mps=0.05)
    return {"min_uav_speed_mps": res.min_uav_speed_mps, "coverage": res.coverage_fraction,
            "time_s": round(time.perf_counter() - t, 1)}


def table(rows: list[dict[str, Any]], kinds: list[str]) -> str:
    head = "| route | planner | " + " | ".join(kinds) + " | largest difference |"
    lines = [head, "|" + " --- |" * (len(kinds) + 3)]
    for route in dict.fromkeys(r["route"] for r in rows):
        for planner in dict.fromkeys(r["planner"] for r in rows if r["route"] == route):
            got = {r["input"]: r["min_uav_speed_mps"] for r in rows
                   if r["route"] == route and r["planner"] == planner}
            vals = [got.get(k) for k in kinds]
            ok = [v for v in vals if v is not None]
            spread = (f"{100 * (max(ok) - min(ok)) / min(ok):.1f} %"
                      if len(ok) == len(vals) and ok else "")
            cells = [f"{v:.2f}" if v is not None else "–" for v in vals]
            lines.append(f"| {route} | {planner} | " + " | ".join(cells) + f" | {spread} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--routes", default="r200,r400,random")
    ap.add_argument("--planners", default="conformal,trimmed,refined")
    ap.add_argument("--cell", type=float, default=4.0)
    ap.add_argument("--seed", type=int, default=0, help="GPS noise seed (default 0)")
    ap.add_argument("--spline", action="store_true", help="also the old spline fit")
    args = ap.parse_args()
    rows: list[dict[str, Any]] = []
    kinds = ["exact", "polyline", "gps"] + (["polyline_spline", "gps_spline"] if args.spline
                                            else [])
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.routes.split(","):
            routes = inputs(name, args.seed, args.spline, Path(tmp))
            for kind, (route, fit_s, file) in routes.items():
                viol = route.curvature_violations(WIDTH)
                print(json.dumps({"route": name, "input": kind, "file": file,
                                  "fit_time_s": round(fit_s, 3), "pieces": route.path.n_pieces,
                                  "length_m": round(route.length_m, 2),
                                  "max_curvature_per_m": round(route.max_abs_curvature(), 6),
                                  "violations": len(viol)}), flush=True)
            for planner in args.planners.split(","):
                for kind in kinds:
                    row = {"route": name, "planner": planner, "input": kind,
                           **min_speed(routes[kind][0], planner, args.cell)}
                    rows.append(row)
                    print(json.dumps(row), flush=True)
    print()
    print(table(rows, kinds))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
