"""Example 1: the straight corridor of the thesis (ch. 3.5) — plan, simulate, minimum speed.

    .venv/bin/python examples/1_straight_corridor.py
"""

from aheadcover.coverage import min_uav_speed
from aheadcover.geometry.corridor import Corridor
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.routes.generators import straight
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate
from aheadcover.theory.bounds import known_route_speeds

corridor = Corridor(straight(2000.0), width_m=400.0, gv_speed_mps=5.0, footprint_m=100.0)
raster = rasterize(corridor, cell_m=4.0)  # 1 m for thesis-quality numbers
plan = ConformalPlanner().plan(corridor, uav_speed_mps=22.0)
result = simulate(plan, raster)
print(f"at 22 m/s: {100 * result.coverage_fraction:.2f} % of cells seen in time, "
      f"UAV flies {plan.distance_m:.0f} m")
bounds = known_route_speeds(400.0, 100.0, 5.0)
best = min_uav_speed(ConformalPlanner(), corridor, raster)
print(f"minimum speed {best.min_uav_speed_mps:.2f} m/s; bounds "
      f"{bounds['lower_bound_mps']:.0f} (w/f·v_gv) – {bounds['upper_bound_mps']:.0f} (2w/f·v_gv) m/s")
