"""Solve the selective graph, fly the tour, and simulate it (thesis ch. 5.4–5.5).

:func:`plan_selective` is what ``aheadcover selective plan`` and the ch. 5 experiments
call. Given the pipeline's :class:`~aheadcover.selective.pipeline.SelectiveResult` it

1. solves the OPTW graph with one of the four methods of 5.5 — ``'optimal'`` (the
   unpartitioned MILP), ``'exact-dnc'`` (5.4.1), ``'dnc30'`` / ``'dnc50'`` (limited-loss
   partitioning, 5.4.2, with ``rho = 0.3 / 0.5``);
2. flies the tour (:func:`aheadcover.plans.selective.selective_plan`: sweep lines joined by
   Dubins transits, waits before windows open);
3. simulates the flown plan over the hidden cells with the ch. 3 footprint machinery
   (:func:`aheadcover.simulation.simulate.simulate_cells`): a hidden cell counts as
   covered when the ``f × f`` footprint first contains its centre no later than its
   ``t_close`` — the "simulated coverage" of Fig. 5.8, to compare with the MILP reward of
   Fig. 5.9.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.defaults import SELECTIVE_TIME_LIMIT_S
from aheadcover.errors import check_choice, check_positive
from aheadcover.optw.formulation import PHASES
from aheadcover.optw.solution import Solution
from aheadcover.plans.plan import Plan
from aheadcover.plans.selective import FlownTour, selective_plan
from aheadcover.selective.pipeline import SelectiveResult
from aheadcover.simulation.simulate import CoverageResult, simulate_cells

__all__ = ["METHODS", "SelectivePlanResult", "plan_selective", "solve_graph"]

#: Solution methods of 5.5, in the thesis's order.
METHODS = ("optimal", "exact-dnc", "dnc30", "dnc50")
#: ``rho`` of the limited-loss methods.
_RHO = {"dnc30": 0.3, "dnc50": 0.5}

#: Progress hook: called with the stage name ("solve", "fly", "simulate").
ProgressHook = Callable[[str], None]


@dataclass(frozen=True, eq=False)
class SelectivePlanResult:
    """A solved, flown and simulated selective-coverage plan.

    Attributes
    ----------
    method : str
        One of :data:`METHODS`.
    solution : Solution
        The OPTW solution (route, start times, status, reward, bound, ``info``).
    flight : FlownTour
        The flown tour (timeline, lateness).
    coverage : CoverageResult
        Simulation over the hidden cells (their ``expiry_s`` is ``t_close``).
    hidden_cells : int
        Number of hidden cells.
    turn_radius_m : float
        Dubins radius of the transits [m].
    hidden_open_s : (hidden_cells,) array
        Open times of the hidden cells, in the order of ``coverage`` (ascending cell index).
    """

    method: str
    solution: Solution
    flight: FlownTour
    coverage: CoverageResult
    hidden_cells: int
    turn_radius_m: float
    hidden_open_s: NDArray[np.float64]

    @property
    def plan(self) -> Plan:
        """The flown plan."""
        return self.flight.plan

    @property
    def reward(self) -> float:
        """The solver's reward (5.1): cells counted along the chosen lines."""
        return float(self.solution.reward)

    @property
    def simulated_covered(self) -> int:
        """Hidden cells the flown plan covers by their close time."""
        return int(np.count_nonzero(self.coverage.covered))

    @property
    def covered_before_open(self) -> int:
        """Covered cells whose *first* footprint contact precedes their open time ``t_open``.

        The count of ch. 5.5 (and :attr:`simulated_covered`) takes first contact ``<=
        t_close``; under the thesis's line windows (``o_i`` from the line's earliest-closing
        cell) many cells are first seen before they open. Reported, not subtracted.
        """
        cov = self.coverage
        return int(np.count_nonzero(cov.covered & (cov.cover_time_s < self.hidden_open_s - 1e-9)))

    @property
    def uav_distance_m(self) -> float:
        """Distance the UAV flies [m]."""
        return float(self.plan.distance_m)

    @property
    def solve_time_s(self) -> float:
        """The solver's run time [s]."""
        return float(self.solution.runtime_s)

    @property
    def status(self) -> str:
        """The solver's status (e.g. ``optimal``)."""
        return str(self.solution.status)

    @property
    def lateness_s(self) -> float:
        """Largest lateness of a flown line (or the finish) behind its close time [s]."""
        return self.flight.max_lateness_s

    @property
    def partition_info(self) -> dict[str, Any]:
        """``subgraphs``, ``max_subgraph_vertices``, ``max_subgraph_variables`` of the solve.

        Read from ``Solution.info`` when the solver fills it; an unpartitioned solve
        without it counts as one subgraph of the whole graph (variables unknown: None).
        """
        info = dict(getattr(self.solution, "info", None) or {})
        out: dict[str, Any] = {k: info.get(k) for k in
                               ("subgraphs", "max_subgraph_vertices", "max_subgraph_variables")}
        if self.method == "optimal":
            out["subgraphs"] = out["subgraphs"] or 1
        return out

    def summary(self) -> dict[str, Any]:
        """The JSON-ready figures the CLI prints."""
        sol = self.solution
        reward = self.reward
        return {
            "method": self.method,
            "status": self.status,
            "reward": reward,
            "reward_bound": sol.bound if math.isfinite(sol.bound) else None,
            "gap": sol.gap if math.isfinite(sol.gap) else None,
            "simulated_covered": self.simulated_covered,
            "covered_before_open": self.covered_before_open,
            "hidden_cells": self.hidden_cells,
            "simulated_fraction": (self.simulated_covered / self.hidden_cells
                                   if self.hidden_cells else None),
            "simulated_over_reward": self.simulated_covered / reward if reward > 0 else None,
            "uav_distance_m": self.uav_distance_m,
            "solve_time_s": self.solve_time_s,
            **self.partition_info,
            **{k: v for k, v in self.flight.summary().items() if k != "uav_distance_m"},
            "route": [int(v) for v in sol.route],
            "backend": sol.backend,
            "message": sol.message,
        }


def solve_graph(graph: Any, method: str = "optimal", *, backend: str = "highs",
                time_limit_s: float = SELECTIVE_TIME_LIMIT_S, phases: Sequence[str] = PHASES,
                seed: int = 0,
                **solve_kw: Any) -> Solution:
    """Solve a :class:`~aheadcover.selective.graph.SelectiveGraph` with one of :data:`METHODS`.

    Parameters
    ----------
    graph : SelectiveGraph
    method : {'optimal', 'exact-dnc', 'dnc30', 'dnc50'}
    backend : str
        OPTW backend (``'highs'``, ``'cpsat'``, ``'gurobi'``, ``'heuristic'``).
    time_limit_s : float
        Total solve time [s] (split between subgraphs ∝ ``|V_sub|²``, 5.5).
    phases : sequence of str
        Hierarchical phases (5.3.3), from :data:`aheadcover.optw.formulation.PHASES`.
    seed : int
    **solve_kw
        Passed to :func:`aheadcover.optw.solve.solve`.

    Returns
    -------
    Solution
    """
    check_choice("selective method", method, METHODS)
    check_positive("time_limit_s", time_limit_s)
    inst = graph.to_optw_instance()
    if method == "optimal":
        from aheadcover.optw.solve import solve

        return solve(inst, backend=backend, time_limit_s=time_limit_s, phases=phases,
                     seed=seed, **solve_kw)
    from aheadcover.optw.partition import solve_exact_dnc, solve_limited_loss

    if method == "exact-dnc":
        return solve_exact_dnc(inst, backend=backend, time_limit_s=time_limit_s,
                               phases=phases, seed=seed, **solve_kw)
    return solve_limited_loss(inst, _RHO[method], backend=backend, time_limit_s=time_limit_s,
                              phases=phases, seed=seed, **solve_kw)


def plan_selective(result: SelectiveResult, method: str = "optimal", *, backend: str = "highs",
                   time_limit_s: float = SELECTIVE_TIME_LIMIT_S, phases: Sequence[str] = PHASES,
                   turn_radius_m: float = 1.0, seed: int = 0,
                   progress: ProgressHook | None = None,
                   **solve_kw: Any) -> SelectivePlanResult:
    """Solve, fly and simulate the selective-coverage plan of a pipeline result.

    Parameters
    ----------
    result : SelectiveResult
        Output of :func:`~aheadcover.selective.pipeline.build_selective_graph`.
    method : {'optimal', 'exact-dnc', 'dnc30', 'dnc50'}
    backend : str
    time_limit_s : float
        Solver time budget [s] (1000 in the thesis).
    phases : sequence of str
        Hierarchical phases; default all of ``("reward", "length", "idle")``.
    turn_radius_m : float
        Dubins radius of the flown transits [m] (1 m as the thesis).
    seed : int
    progress : callable, optional
        Called with ``"solve"``, ``"fly"`` and ``"simulate"`` as each stage starts.
    **solve_kw
        Passed to the OPTW solver.

    Returns
    -------
    SelectivePlanResult
        If the solver returns no route (status ``'error'`` / ``'infeasible'``), the plan is
        the direct flight from start to finish, the reward 0 and the status the solver's.
    """
    check_choice("selective method", method, METHODS)
    rho = check_positive("turn radius", turn_radius_m)
    tick = progress or (lambda stage: None)
    graph = result.graph
    tick("solve")
    sol = solve_graph(graph, method, backend=backend, time_limit_s=time_limit_s, phases=phases,
                      seed=seed, **solve_kw)
    tick("fly")
    if sol.route:
        route, starts = list(sol.route), list(sol.start_times)
    else:
        route, starts = [0, graph.finish], [0.0, 0.0]
    flight = selective_plan(graph, route, starts, turn_radius_m=rho)
    tick("simulate")
    hidden = result.hidden
    idx = hidden.hidden_index
    cov = simulate_cells(flight.plan, hidden.raster, idx, hidden.t_close_s[idx],
                         footprint_m=graph.footprint_m)
    return SelectivePlanResult(method=method, solution=sol, flight=flight, coverage=cov,
                               hidden_cells=hidden.n_hidden, turn_radius_m=rho,
                               hidden_open_s=hidden.t_open_s[np.sort(idx)])
