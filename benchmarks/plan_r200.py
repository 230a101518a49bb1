"""Plan a named ch. 3 route with the trimmed planner at 40 m/s and print the distance.

A timing target for ``farm-bench`` (BENCHMARKS.md, issue 3): ``python benchmarks/plan_r200.py r200``.
"""

import sys

from aheadcover.experiments.chapter3_planners import planner_corridor
from aheadcover.plans.trimmed import TrimmedPlanner

if __name__ == "__main__":
    name = sys.argv[1] if len(sys.argv) > 1 else "r200"
    plan = TrimmedPlanner().plan(planner_corridor(name), 40.0)
    print(name, repr(plan.distance_m), len(plan.labels))
