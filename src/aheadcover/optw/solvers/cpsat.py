"""OR-Tools CP-SAT backend: an ``AddCircuit`` model with optional nodes.

Model. Nodes are the start, the live customers (after window tightening) and the
finishes. Each admissible arc (5.3.2, tightened windows) is a Boolean literal; a customer
or finish has a self-loop literal meaning "not visited"; each finish ``f`` has a return
arc ``f -> start`` whose literal is ``z_f``. ``AddCircuit`` then forces one path from the
start through the visited customers to exactly one finish. Integer service start times
``U_i`` obey ``U_j >= U_i + D_ij`` when arc ``(i, j)`` is used, and (5.6) is an
at-most-one per sweep line. A redundant budget row ``sum D_ij x_ij <= sum_f (C_f - u_0) z_f``
strengthens the LP relaxation.

Integer time scaling. Times are multiplied by ``S`` = the smallest power of ten
(<= 10**4) that makes every time of the instance an integer
(:func:`~aheadcover.optw.instance.time_scale`); then the integer model is exact. If no such
``S`` exists, ``S = 1000`` and the model is a conservative restriction (travel and service
rounded up, open times up, close times down): every route it accepts is feasible, but an
"optimal" answer is not a proof, so the backend reports ``feasible``. Either way the
returned route is re-evaluated in floating point by the feasibility checker.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from ortools.sat.python import cp_model

from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.formulation import LENGTH_FIX_RTOL, reward_objective
from aheadcover.optw.instance import OPTWInstance, time_scale
from aheadcover.optw.solvers.base import (
    WARM_START_OPTIONS,
    BackendOutcome,
    EngineResult,
    Option,
    SolveRequest,
    run_phases,
)

__all__ = ["DEFAULT_FORMULATION", "FORMULATIONS", "NAME", "OPTIONS", "solve"]

NAME = "cpsat"
FORMULATIONS: tuple[str, ...] = ("circuit",)
DEFAULT_FORMULATION = "circuit"
#: The options of :func:`aheadcover.optw.solve` this backend reads (its warm start's).
OPTIONS: dict[str, Option] = dict(WARM_START_OPTIONS)
_FALLBACK_SCALE = 1000


class _Progress(cp_model.CpSolverSolutionCallback):
    def __init__(self, req: SolveRequest, phase: str) -> None:
        super().__init__()
        self.req, self.phase = req, phase

    def on_solution_callback(self) -> None:
        self.req.notify(event="incumbent", phase=self.phase, objective=self.objective_value,
                        bound=self.best_objective_bound, runtime_s=self.wall_time)


class CpSatEngine:
    """The circuit model of one instance, re-optimised phase by phase."""

    def __init__(self, inst: OPTWInstance, req: SolveRequest) -> None:
        self.inst, self.req = inst, req
        scale = time_scale(inst)
        self.S = float(scale or _FALLBACK_SCALE)
        ro = reward_objective(inst)
        self.ro = ro
        self.exact = scale is not None and ro.integral
        S = self.S
        tw = inst.tightened_windows()
        fin = list(inst.finish)
        cust = inst.customers[tw.alive[inst.customers]]
        self.nodes = np.concatenate([[0], cust, fin]).astype(np.int64)
        adm = inst.admissible_edges(tw.open, tw.close) & tw.alive[:, None] & tw.alive[None, :]
        m = cp_model.CpModel()
        self.m = m
        lo = np.ceil(S * tw.open - 1e-6)
        hi = np.floor(S * tw.close + 1e-6)
        self.U = {int(v): m.new_int_var(int(lo[v]), int(max(lo[v], hi[v])), f"U{v}")
                  for v in self.nodes}
        start_u = round(S * inst.start_time)
        m.add(self.U[0] == start_u)
        idx = {int(v): k for k, v in enumerate(self.nodes)}
        arcs: list[tuple[int, int, Any]] = []
        self.x: dict[tuple[int, int], cp_model.IntVar] = {}
        dur = np.ceil(S * (inst.service[:, None] + inst.travel) - 1e-6)
        tail, head = np.nonzero(adm[np.ix_(self.nodes, self.nodes)])
        for a, b in zip(self.nodes[tail].tolist(), self.nodes[head].tolist(), strict=False):
            lit = m.new_bool_var(f"x{a}_{b}")
            self.x[(a, b)] = lit
            arcs.append((idx[a], idx[b], lit))
            m.add(self.U[b] >= self.U[a] + int(dur[a, b])).only_enforce_if(lit)
        self.visit = {}
        for v in cust.tolist():
            lit = m.new_bool_var(f"v{v}")
            self.visit[v] = lit
            arcs.append((idx[v], idx[v], ~lit))
        self.z = {}
        for f in fin:
            lit = m.new_bool_var(f"z{f}")
            self.z[f] = lit
            arcs.append((idx[f], idx[f], ~lit))
            arcs.append((idx[f], 0, lit))
        m.add_circuit(arcs)
        m.add_exactly_one(self.z.values())
        pc = inst.pair[cust]
        for p in np.unique(pc[pc >= 0]):
            members = cust[pc == p]
            if len(members) > 1:
                m.add_at_most_one(self.visit[int(k)] for k in members)
        fclose = np.floor(S * tw.close + 1e-6)
        m.add(sum(int(dur[a, b]) * lit for (a, b), lit in self.x.items())
              <= sum(int(fclose[f] - start_u) * self.z[f] for f in fin))
        # phase objectives (integers)
        if ro.integral:
            wv, wz = ro.w_v, ro.w_z
        else:
            wv = np.round(ro.w_v * 1e6)
            wz = np.round(ro.w_z * 1e6)
        self._wscale = 1.0 if ro.integral else 1e6
        self.obj = {
            "reward": sum(int(wv[v]) * lit for v, lit in self.visit.items())
            - sum(int(wz[f]) * lit for f, lit in self.z.items()),
            "length": sum(round(S * inst.travel[a, b]) * lit for (a, b), lit in self.x.items())
            + sum(round(S * inst.service[v]) * lit for v, lit in self.visit.items()),
            "idle": sum(self.U[f] for f in fin),
        }

    def hint(self, route: Sequence[int]) -> None:
        ev = evaluate_route(self.inst, route)
        if not ev.feasible or any(v not in self.U for v in route):
            return
        m = self.m
        m.clear_hints()  # type: ignore[no-untyped-call]  # OR-Tools leaves it untyped
        on = set(itertools.pairwise(route))
        for key, lit in self.x.items():
            m.add_hint(lit, key in on)
        for v, lit in self.visit.items():
            m.add_hint(lit, v in route)
        for f, lit in self.z.items():
            m.add_hint(lit, f == route[-1])
        for v, tv in zip(route, ev.start, strict=False):
            m.add_hint(self.U[v], math.ceil(self.S * tv - 1e-6))

    def run(self, phase: str, time_limit_s: float) -> EngineResult:
        m = self.m
        if phase == "reward":
            m.maximize(self.obj[phase])
        else:
            m.minimize(self.obj[phase])
        solver = cp_model.CpSolver()
        p = solver.parameters
        p.max_time_in_seconds = max(1e-3, float(time_limit_s))
        p.num_workers = max(2, int(self.req.threads))
        p.random_seed = int(self.req.seed)
        p.log_search_progress = False
        if phase == "reward" and self.ro.integral:
            p.absolute_gap_limit = 0.99
        p.relative_gap_limit = 0.0
        cb = _Progress(self.req, phase) if self.req.progress is not None else None
        st = solver.solve(m, cb)
        unit = self._unit(phase)
        if st in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            route = self._decode(solver)
            obj = solver.objective_value * unit
            bound = solver.best_objective_bound * unit
            if route is None:
                return EngineResult("error", obj, bound, None, "CP-SAT circuit does not decode")
            return EngineResult("optimal" if st == cp_model.OPTIMAL else "time-limit", obj,
                                bound, route)
        if st == cp_model.INFEASIBLE:
            return EngineResult("infeasible", math.nan, -math.inf, None)
        if st == cp_model.UNKNOWN:
            b = solver.best_objective_bound * unit
            return EngineResult("time-limit", math.nan, b if math.isfinite(b) else math.inf,
                                None)
        return EngineResult("error", math.nan, math.nan, None,
                            f"CP-SAT status {solver.status_name(st)}")

    def _unit(self, phase: str) -> float:
        return 1.0 / self._wscale if phase == "reward" else 1.0 / self.S

    def _decode(self, solver: cp_model.CpSolver) -> list[int] | None:
        succ = {a: b for (a, b), lit in self.x.items() if solver.boolean_value(lit)}
        route = [0]
        finishes = set(self.inst.finish)
        while route[-1] not in finishes:
            nxt = succ.get(route[-1])
            if nxt is None or nxt in route:
                return None
            route.append(nxt)
        return route

    def fix(self, phase: str, value: float) -> None:
        scaled = value / self._unit(phase)
        if phase == "reward":
            self.m.add(self.obj[phase] >= math.ceil(scaled - 0.5))
        else:
            self.m.add(self.obj[phase]
                       <= math.floor(scaled * (1 + LENGTH_FIX_RTOL) + 0.5))

    def reward_bound(self, objective_bound: float) -> float:
        return self.ro.reward_bound(objective_bound) if self.exact else math.inf


def solve(inst: OPTWInstance, req: SolveRequest) -> BackendOutcome:
    """Solve ``inst`` with the CP-SAT circuit model."""
    engine = CpSatEngine(inst, req)
    return run_phases(engine, inst, req, method="cpsat-circuit")
