"""Orienteering Problem with Time Windows: the selective-coverage planner of thesis chapter 5.

Instances (:class:`OPTWInstance`), an independent route checker, solver-neutral MILP
models (thesis and strong formulations), backends (HiGHS, CP-SAT, Gurobi, ILS) behind one
:func:`solve`, and the exact / limited-loss partitioning of section 5.4.
"""

from aheadcover.optw.feasibility import RouteEvaluation, check_route, evaluate_route
from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.io import benchmark_record, read_optw
from aheadcover.optw.partition import solve_exact_dnc, solve_limited_loss
from aheadcover.optw.solution import STATUSES, PhaseRecord, Solution
from aheadcover.optw.solve import solve
from aheadcover.optw.solvers.registry import available_backends

__all__ = [
    "STATUSES", "OPTWInstance", "PhaseRecord", "RouteEvaluation", "Solution",
    "available_backends", "benchmark_record", "check_route", "evaluate_route", "read_optw",
    "solve", "solve_exact_dnc", "solve_limited_loss",
]
