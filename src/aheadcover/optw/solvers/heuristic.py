"""The ``heuristic`` backend: no optimality proof, a route within the time limit.

``formulation="lns"`` (default): the hybrid search of :mod:`._hybrid` (labelling heuristics,
ILS, exact segment re-optimisation) until the deadline; ``"ils"``: the iterated local search
of :mod:`._ils` alone. The algorithms live in those modules; this one is the entry point.
"""

from __future__ import annotations

import numpy as np

from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.solvers._hybrid import hybrid_search
from aheadcover.optw.solvers._ils import iterated_local_search
from aheadcover.optw.solvers.base import BackendOutcome, Option, SolveRequest

__all__ = ["DEFAULT_FORMULATION", "FORMULATIONS", "NAME", "OPTIONS", "iterated_local_search",
           "reward_upper_bound", "solve"]

NAME = "heuristic"
FORMULATIONS: tuple[str, ...] = ("lns", "ils")
DEFAULT_FORMULATION = "lns"
#: The options of :func:`aheadcover.optw.solve` this backend reads (the ``ils`` formulation's).
OPTIONS: dict[str, Option] = {
    "ils_time_s": Option(float, None, "ils: seconds of the search (default: the time left)"),
    "max_no_improve": Option(int, 150, "ils: stop after this many shakes without improvement"),
}


def reward_upper_bound(inst: OPTWInstance) -> float:
    """A trivial upper bound: the best reward of each sweep line among live customers."""
    tw = inst.tightened_windows()
    cust = inst.customers[tw.alive[inst.customers]]
    if cust.size == 0:
        return 0.0
    total = 0.0
    pairs = inst.pair[cust]
    total += float(inst.reward[cust[pairs < 0]].sum())
    for p in np.unique(pairs[pairs >= 0]):
        total += float(inst.reward[cust[pairs == p]].max())
    return total


def solve(inst: OPTWInstance, req: SolveRequest) -> BackendOutcome:
    """Backend entry; status ``feasible`` (a heuristic never proves optimality).

    ``formulation="lns"`` (default): :func:`~aheadcover.optw.solvers.dplns.hybrid_search`
    (labelling heuristics, ILS, exact segment re-optimisation) until the deadline.
    ``"ils"``: the iterated local search alone, which stops after ``max_no_improve``
    shakes without improvement.
    """
    if req.formulation == "lns":
        route = hybrid_search(inst, req.deadline, seed=req.seed, start=req.warm_route)
        method = "lns"
    else:
        limit = req.options.get("ils_time_s", req.remaining())
        no_improve = req.options.get("max_no_improve", OPTIONS["max_no_improve"].default)
        route = iterated_local_search(inst, time_limit_s=min(limit, req.remaining()),
                                      seed=req.seed, max_no_improve=int(no_improve))
        method = "ils"
    if route is None:
        return BackendOutcome(None, "error", reward_upper_bound(inst), method, (),
                              "the heuristic found no feasible route")
    bound = reward_upper_bound(inst)
    return BackendOutcome(route, "feasible", bound, method, (), "heuristic: no optimality proof")
