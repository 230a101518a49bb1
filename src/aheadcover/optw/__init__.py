"""Orienteering Problem with Time Windows: the selective-coverage planner of thesis chapter 5.

Instances (:class:`OPTWInstance`), an independent route checker, solver-neutral MILP
models (thesis and strong formulations), backends (HiGHS, CP-SAT, Gurobi, ILS) behind one
:func:`solve`, and the exact / limited-loss partitioning of section 5.4.
"""

from aheadcover.optw.feasibility import RouteEvaluation, check_route, evaluate_route
from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.solution import STATUSES, PhaseRecord, Solution
from aheadcover.optw.solve import solve

__all__ = [
    "STATUSES", "OPTWInstance", "PhaseRecord", "RouteEvaluation", "Solution", "check_route",
    "evaluate_route", "solve",
]
