"""Plan a named ch. 3 route and print the distance (a timing target for ``farm-bench``).

``python benchmarks/plan_r200.py r200`` plans with the trimmed planner at 40 m/s (BENCHMARKS.md,
issue 3); ``python benchmarks/plan_r200.py r200 refined 24`` with the refined planner at 24 m/s
(the trimmed plan and its refinement: the refinement's cost is the difference).
"""

import sys

from aheadcover.experiments.chapter3_planners import planner_corridor
from aheadcover.plans.refined import RefinedPlanner
from aheadcover.plans.trimmed import TrimmedPlanner

if __name__ == "__main__":
    name = sys.argv[1] if len(sys.argv) > 1 else "r200"
    which = sys.argv[2] if len(sys.argv) > 2 else "trimmed"
    speed = float(sys.argv[3]) if len(sys.argv) > 3 else 40.0
    planner = RefinedPlanner() if which == "refined" else TrimmedPlanner()
    plan = planner.plan(planner_corridor(name), speed)
    print(name, which, speed, repr(plan.distance_m), len(plan.labels))
