"""Example 2: tighter curves need a faster UAV (Table 3.2's trend), Conformal vs the lawn mower.

    .venv/bin/python examples/2_curves_need_more_speed.py
"""

from aheadcover.coverage import min_uav_speed
from aheadcover.geometry.corridor import Corridor
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.lawnmower import LawnmowerPlanner
from aheadcover.routes.generators import thesis_route
from aheadcover.simulation.raster import rasterize

for name in ("straight", "r1000", "r400", "r200"):
    corridor = Corridor(thesis_route(name), 400.0, 5.0, 100.0)
    raster = rasterize(corridor, 8.0)
    v = {p.name: min_uav_speed(p, corridor, raster, tolerance_mps=0.25).min_uav_speed_mps
         for p in (ConformalPlanner(), LawnmowerPlanner())}
    print(f"{name:>8}: Conformal {v['conformal']:5.1f} m/s, static lawn mower "
          f"{v['lawnmower']:5.1f} m/s")
