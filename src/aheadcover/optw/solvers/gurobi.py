"""Gurobi backend (gurobipy), only when gurobipy is importable.

The pip build of gurobipy carries a size-limited licence (about 2000 variables and
constraints): use it for comparisons on small graphs. A model over the limit makes
Gurobi raise, which is reported as an ``error`` solution, not as a crash.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import gurobipy as gp
import numpy as np

from aheadcover.errors import SolverError
from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.formulation import FORMULATIONS, OPTWModel, build_model
from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.solvers.base import (
    WARM_START_OPTIONS,
    BackendOutcome,
    EngineResult,
    Option,
    SolveRequest,
    run_phases,
)

__all__ = ["DEFAULT_FORMULATION", "FORMULATIONS", "NAME", "OPTIONS", "solve"]

NAME = "gurobi"
DEFAULT_FORMULATION = "strong"
#: The options of :func:`aheadcover.optw.solve` this backend reads (its warm start's).
OPTIONS: dict[str, Option] = dict(WARM_START_OPTIONS)


class GurobiEngine:
    """One Gurobi model of an :class:`OPTWModel`, re-optimised phase by phase."""

    exact = True

    def __init__(self, model: OPTWModel, req: SolveRequest) -> None:
        self.model = model
        lp = model.lp
        try:
            self.env = gp.Env(params={"OutputFlag": 0})
            m = gp.Model(env=self.env)
            vtype = np.where(lp.integer, gp.GRB.BINARY, gp.GRB.CONTINUOUS)
            lb = np.where(np.isfinite(lp.lb), lp.lb, -gp.GRB.INFINITY)
            ub = np.where(np.isfinite(lp.ub), lp.ub, gp.GRB.INFINITY)
            self.x = m.addMVar(lp.n_cols, lb=lb, ub=ub, vtype=vtype)
            fin_lo = np.isfinite(lp.row_lb)
            fin_hi = np.isfinite(lp.row_ub)
            if fin_hi.any():
                m.addMConstr(lp.A[fin_hi], self.x, "<", lp.row_ub[fin_hi])
            if fin_lo.any():
                m.addMConstr(lp.A[fin_lo], self.x, ">", lp.row_lb[fin_lo])
            m.Params.Threads = int(req.threads)
            m.Params.Seed = int(req.seed)
            m.Params.FeasibilityTol = 1e-8
            m.Params.IntFeasTol = 1e-8
        except gp.GurobiError as exc:
            raise SolverError(f"gurobi: {exc}") from exc
        self.m = m
        self._phases: dict[str, object] = {}

    def hint(self, route: Sequence[int]) -> None:
        ev = evaluate_route(self.model.instance, route)
        x = self.model.encode(route, ev.start) if ev.feasible else None
        if x is not None:
            self.x.Start = x  # type: ignore[assignment, unused-ignore]  # typed only with gurobipy

    def run(self, phase: str, time_limit_s: float) -> EngineResult:
        ph = self.model.phase(phase)
        self._phases[phase] = ph
        m = self.m
        try:
            m.setObjective(ph.objective @ self.x,
                           gp.GRB.MAXIMIZE if ph.maximize else gp.GRB.MINIMIZE)
            m.Params.TimeLimit = max(1e-3, float(time_limit_s))
            m.Params.MIPGapAbs = float(ph.abs_gap)
            m.Params.MIPGap = float(ph.rel_gap)
            m.optimize()
        except gp.GurobiError as exc:
            return EngineResult("error", math.nan, math.nan, None, f"gurobi: {exc}")
        st = m.Status
        has = m.SolCount > 0
        obj = float(m.ObjVal) if has else math.nan
        bound = float(m.ObjBound) if has or st == gp.GRB.TIME_LIMIT else math.nan
        route = self.model.decode(np.asarray(self.x.X)) if has else None
        if has and route is None:
            return EngineResult("error", obj, bound, None, "gurobi solution is not one path")
        if st == gp.GRB.OPTIMAL:
            return EngineResult("optimal", obj, bound, route)
        if st in (gp.GRB.INFEASIBLE, gp.GRB.INF_OR_UNBD):
            return EngineResult("infeasible", math.nan, -math.inf, None)
        if st in (gp.GRB.TIME_LIMIT, gp.GRB.INTERRUPTED):
            return EngineResult("time-limit", obj, bound if math.isfinite(bound) else math.inf,
                                route)
        return EngineResult("error", obj, bound, route, f"gurobi status {st}")

    def fix(self, phase: str, value: float) -> None:
        coef, lo, hi = self.model.fix_row(self._phases[phase], value)  # type: ignore[arg-type]
        expr = coef @ self.x
        if math.isfinite(lo):
            self.m.addConstr(expr >= lo)
        if math.isfinite(hi):
            self.m.addConstr(expr <= hi)

    def reward_bound(self, objective_bound: float) -> float:
        return self.model.objective.reward_bound(objective_bound)


def solve(inst: OPTWInstance, req: SolveRequest) -> BackendOutcome:
    """Solve ``inst`` with Gurobi on the requested formulation and phases."""
    engine = GurobiEngine(build_model(inst, req.formulation), req)
    return run_phases(engine, inst, req, method=f"milp-{req.formulation}")
