"""Example 3: from a plan in local metres to missions an autopilot accepts.

Writes a QGroundControl .plan and a MAVLink WPL 110 file to ./out_example3/.

    .venv/bin/python examples/3_mission_export.py
"""

from pathlib import Path

from aheadcover.geometry.corridor import Corridor
from aheadcover.io.frame import LocalFrame
from aheadcover.io.missions import export_mission
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.routes.generators import thesis_route

out = Path("out_example3")
out.mkdir(exist_ok=True)
corridor = Corridor(thesis_route("r400"), 400.0, 5.0, 100.0)
plan = ConformalPlanner().plan(corridor, 30.0)
frame = LocalFrame(47.397, 8.545)  # the local origin (x east, y north) in WGS84
for name in ("mission.plan", "mission.waypoints"):
    m = export_mission(plan, frame, out / name, altitude_m=120.0)
    s = m.summary()
    print(f"{out / name}: {s['items']} items, waypoint legs {s['waypoint_distance_m']:.0f} m "
          f"for a {plan.distance_m:.0f} m plan")
