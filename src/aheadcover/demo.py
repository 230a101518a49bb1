"""The end-to-end demo (the main job): embedded defaults, no input files.

Thesis setting of ch. 3.5 (v_gv = 5 m/s, w = 400 m, f = 100 m) on the r200 route
(alternating 90° arcs of radius 200 m = w/2, the tightest curvature in ℙ):
Conformal and the static lawn mower at two speeds, the minimum Conformal speed,
figures, the plan CSV, the route and a JSON summary, all in one folder.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from aheadcover.coverage import cover, min_uav_speed
from aheadcover.defaults import DEMO_ORIGIN, KNOWN_FOOTPRINT_M, KNOWN_GV_SPEED_MPS, KNOWN_WIDTH_M
from aheadcover.geometry.corridor import Corridor
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.frame import LocalFrame
from aheadcover.io.plans import write_plan_csv
from aheadcover.io.routes import write_route
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.lawnmower import LawnmowerPlanner
from aheadcover.routes.generators import thesis_route
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate

ROUTE = "r200"
WIDTH_M, FOOTPRINT_M, GV_SPEED_MPS = KNOWN_WIDTH_M, KNOWN_FOOTPRINT_M, KNOWN_GV_SPEED_MPS
SPEEDS_MPS = (30.0, 40.0)


def run_demo(out: Path, cell_m: float = 2.0,
             progress: Callable[[float], None] | None = None) -> dict[str, Any]:
    """Run the demo and write its files to ``out``; return the summary."""
    from aheadcover.plotting.coverage import plot_coverage, plot_speed_curve
    from aheadcover.viewer.html import write_html
    from aheadcover.viewer.scene import known_scene

    out.mkdir(parents=True, exist_ok=True)
    frame = LocalFrame(*DEMO_ORIGIN)  # outputs in WGS84, for map tools and the view
    route = thesis_route(ROUTE, width_m=WIDTH_M)
    corridor = Corridor(route, WIDTH_M, GV_SPEED_MPS, FOOTPRINT_M)
    raster = rasterize(corridor, cell_m)
    files = ["route.geojson"]
    write_route(route, out / "route.geojson", frame=frame)
    runs = []
    steps = 2 * len(SPEEDS_MPS) + 1
    done = 0
    for planner in (ConformalPlanner(), LawnmowerPlanner()):
        for v in SPEEDS_MPS:
            plan = planner.plan(corridor, v)
            res = simulate(plan, raster)
            name = f"coverage_{planner.name}_{v:g}mps.png"
            plot_coverage(res, path=out / name, frame=frame)
            files.append(name)
            if planner.name == "conformal" and v == SPEEDS_MPS[-1]:
                write_plan_csv(plan, out / "plan_conformal.csv", frame=frame)
                files.append("plan_conformal.csv")
                write_html(known_scene(res, frame=frame,
                                       title=f"demo: Conformal at {v:g} m/s on {ROUTE}"),
                           out / "view_conformal.html")
                files.append("view_conformal.html")
            runs.append(res.summary())
            done += 1
            if progress:
                progress(done / steps)
    ms = min_uav_speed(ConformalPlanner(), corridor, raster, required_fraction=0.995,
                       tolerance_mps=0.1)
    curve = [(float(v), cover(corridor, ConformalPlanner(), float(v), raster=raster)
              .coverage_fraction) for v in range(15, 46)]
    plot_speed_curve(curve, ms.lower_bound_mps, ms.upper_bound_mps,
                     path=out / "speed_curve_conformal.png",
                     label=f"Conformal, r200 (minimum {ms.min_uav_speed_mps:.1f} m/s)")
    files.append("speed_curve_conformal.png")
    if progress:
        progress(1.0)
    summary = {"route": ROUTE, "origin": list(DEMO_ORIGIN), "width_m": WIDTH_M, "footprint_m": FOOTPRINT_M,
               "gv_speed_mps": GV_SPEED_MPS, "cell_m": cell_m, "runs": runs,
               "min_speed": ms.summary(), "files": [*files, "summary.json"]}
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=2))
    return summary
