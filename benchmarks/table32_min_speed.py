"""Minimum UAV speeds of Table 3.2 (Conformal and the lawn mower), one JSON row per route.

Conformal with the project's window (the route known 2f beyond the deadline, the default) and
with the thesis's literal window (f beyond it, 3.2).

    .venv/bin/python benchmarks/table32_min_speed.py [CELL_M]    (default 1 m; ~7 min on 2 cores)

To be superseded by ``aheadcover reproduce table-3.2`` (issue 3).
"""

from __future__ import annotations

import json
import sys
import time

from aheadcover.coverage import min_uav_speed
from aheadcover.geometry.corridor import Corridor
from aheadcover.plans.base import plans_by_speed
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.lawnmower import LawnmowerPlanner
from aheadcover.routes.generators import THESIS_ROUTES, thesis_route
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate

#: Table 3.2 of the thesis [m/s].
THESIS = {"straight": 21, "r200": 29, "r400": 25, "r600": 25, "r800": 23, "r1000": 23,
          "random": 25, "spiral": 29}


def main() -> None:
    cell = float(sys.argv[1]) if len(sys.argv) > 1 else 1.0
    for name in THESIS_ROUTES:
        t = time.perf_counter()
        c = Corridor(thesis_route(name), 400.0, 5.0, 100.0)
        ras = rasterize(c, cell)
        row: dict[str, object] = {"route": name, "thesis": THESIS[name], "cells": ras.n_cells}
        for req in (0.995, 0.999):
            res = min_uav_speed(ConformalPlanner(), c, ras, required_fraction=req,
                                tolerance_mps=0.05)
            row[f"conformal_{req}"] = res.min_uav_speed_mps
            row[f"cov_{req}"] = res.coverage_fraction
        # the thesis's literal window: the route known only f beyond the deadline (3.2); its
        # geometry is planned once for the three thresholds
        literal = ConformalPlanner(lookahead_m=c.footprint_m)
        at = plans_by_speed(literal, c)
        for req in (0.995, 0.999) + ((1.0,) if name == "straight" else ()):
            res = min_uav_speed(literal, c, ras, required_fraction=req, tolerance_mps=0.05,
                                plan_at=at)
            row[f"conformal_literal_window_{req}"] = res.min_uav_speed_mps
        res = min_uav_speed(LawnmowerPlanner(), c, ras, required_fraction=0.995,
                            tolerance_mps=0.05)
        row["lawnmower_0.995"] = res.min_uav_speed_mps
        s = simulate(ConformalPlanner().plan(c, 40.0), ras).summary()
        row.update(unseen_at_40=s["cells_unseen"], expired_at_40=s["cells_expired"],
                   cov_at_40=s["coverage_fraction"], time_s=time.perf_counter() - t)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
