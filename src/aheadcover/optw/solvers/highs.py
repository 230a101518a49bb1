"""HiGHS backend (highspy): the MILP of :mod:`aheadcover.optw.formulation`."""

from __future__ import annotations

import ctypes
import math
import os
import sys
import threading
import time
from collections.abc import Sequence
from typing import Any

import highspy
import numpy as np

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

__all__ = ["DEFAULT_FORMULATION", "FORMULATIONS", "NAME", "OPTIONS", "new_highs", "solve"]

NAME = "highs"
DEFAULT_FORMULATION = "strong"
#: The options of :func:`aheadcover.optw.solve` this backend reads (its warm start's).
OPTIONS: dict[str, Option] = dict(WARM_START_OPTIONS)

_banner_lock = threading.Lock()
_banner_done = False
_threads_lock = threading.Lock()
_threads_used: int | None = None


def _use_threads(h: highspy.Highs, threads: int) -> None:
    """Set HiGHS's thread count, restarting its process-wide scheduler when it changes.

    HiGHS starts one global task scheduler per process with the thread count of the first
    MIP solve; a later solve that asks for another count fails with model status "Not Set"
    unless the scheduler is reset first (measured with highspy 1.x here).
    """
    global _threads_used
    with _threads_lock:
        if _threads_used is not None and _threads_used != threads:
            highspy.Highs.resetGlobalScheduler(True)
        _threads_used = threads
    h.setOptionValue("threads", threads)


def new_highs() -> highspy.Highs:
    """A silent ``highspy.Highs`` object.

    HiGHS prints a banner to file descriptor 1 on the first construction in a process,
    before any option can be set; it is sent to /dev/null here (DEPENDENCY-NOTES).
    """
    global _banner_done
    with _banner_lock:
        if not _banner_done:
            sys.stdout.flush()
            saved = os.dup(1)
            devnull = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(devnull, 1)
                h = highspy.Highs()  # type: ignore[no-untyped-call]  # untyped binding
                try:
                    ctypes.CDLL(None).fflush(None)
                except (OSError, AttributeError):  # pragma: no cover - non-POSIX libc
                    pass
            finally:
                os.dup2(saved, 1)
                os.close(saved)
                os.close(devnull)
            _banner_done = True
        else:
            h = highspy.Highs()  # type: ignore[no-untyped-call]  # untyped binding
    h.setOptionValue("output_flag", False)
    return h


class HighsEngine:
    """One HiGHS model of an :class:`OPTWModel`, re-optimised phase by phase."""

    exact = True

    def __init__(self, model: OPTWModel, req: SolveRequest) -> None:
        self.model = model
        self.req = req
        lp = model.lp
        h = new_highs()
        _use_threads(h, int(req.threads))
        h.setOptionValue("random_seed", int(req.seed))
        h.setOptionValue("mip_feasibility_tolerance", 1e-8)
        h.setOptionValue("primal_feasibility_tolerance", 1e-9)
        inf = highspy.kHighsInf
        hl = highspy.HighsLp()
        hl.num_col_ = lp.n_cols
        hl.num_row_ = lp.n_rows
        hl.col_cost_ = np.zeros(lp.n_cols)
        hl.col_lower_ = np.where(np.isfinite(lp.lb), lp.lb, -inf)
        hl.col_upper_ = np.where(np.isfinite(lp.ub), lp.ub, inf)
        hl.row_lower_ = np.where(np.isfinite(lp.row_lb), lp.row_lb, -inf)
        hl.row_upper_ = np.where(np.isfinite(lp.row_ub), lp.row_ub, inf)
        csc = lp.A.tocsc()
        hl.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        hl.a_matrix_.start_ = csc.indptr.astype(np.int32)
        hl.a_matrix_.index_ = csc.indices.astype(np.int32)
        hl.a_matrix_.value_ = csc.data.astype(float)
        hl.integrality_ = [highspy.HighsVarType.kInteger if b else highspy.HighsVarType.kContinuous
                           for b in lp.integer]
        h.passModel(hl)
        self.h = h
        # HiGHS checks its time_limit only now and then (a 1000-customer model ran 34 s at a
        # limit of 16 s): the interrupt callbacks stop it at the deadline of the running phase
        self._stop_at = math.inf
        h.cbSimplexInterrupt += self._interrupt
        h.cbIpmInterrupt += self._interrupt
        h.cbMipInterrupt += self._interrupt
        self._phases: dict[str, object] = {}
        self._hint: np.ndarray | None = None

    def hint(self, route: Sequence[int]) -> None:
        ev = evaluate_route(self.model.instance, route)
        x = self.model.encode(route, ev.start) if ev.feasible else None
        if x is None:
            return
        self._hint = x  # applied in run(): any model change discards a stored solution

    def _interrupt(self, event: Any) -> None:
        if time.monotonic() > self._stop_at:
            event.interrupt()

    def run(self, phase: str, time_limit_s: float) -> EngineResult:
        self._stop_at = time.monotonic() + max(1e-3, float(time_limit_s))
        ph = self.model.phase(phase)
        self._phases[phase] = ph
        h = self.h
        n = self.model.lp.n_cols
        h.changeColsCost(n, np.arange(n, dtype=np.int32), ph.objective.astype(float))
        h.changeObjectiveSense(highspy.ObjSense.kMaximize if ph.maximize
                               else highspy.ObjSense.kMinimize)
        h.setOptionValue("time_limit", max(1e-3, float(time_limit_s)))
        h.setOptionValue("mip_abs_gap", float(ph.abs_gap))
        h.setOptionValue("mip_rel_gap", float(ph.rel_gap))
        if self._hint is not None:
            sol = highspy.HighsSolution()
            sol.col_value = self._hint.tolist()
            sol.value_valid = True
            h.setSolution(sol)
        h.run()
        ms = h.getModelStatus()
        info = h.getInfo()
        has_sol = info.primal_solution_status == 2  # kSolutionStatusFeasible
        obj = float(info.objective_function_value) if has_sol else math.nan
        bound = float(info.mip_dual_bound)
        route = None
        if has_sol:
            route = self.model.decode(np.asarray(h.getSolution().col_value))
            if route is None:
                return EngineResult("error", obj, bound, None,
                                    "HiGHS solution does not decode to a single path")
        MS = highspy.HighsModelStatus
        if ms == MS.kOptimal:
            return EngineResult("optimal", obj, obj if not math.isfinite(bound) else bound, route)
        if ms in (MS.kInfeasible, MS.kUnboundedOrInfeasible):
            return EngineResult("infeasible", math.nan, -math.inf, None)
        if ms in (MS.kTimeLimit, MS.kInterrupt, MS.kIterationLimit, MS.kSolutionLimit):
            return EngineResult("time-limit", obj, bound if math.isfinite(bound) else math.inf,
                                route)
        return EngineResult("error", obj, bound, route,
                            f"HiGHS model status {h.modelStatusToString(ms)}")

    def fix(self, phase: str, value: float) -> None:
        ph = self._phases[phase]
        coef, lo, hi = self.model.fix_row(ph, value)  # type: ignore[arg-type]
        idx = np.flatnonzero(coef).astype(np.int32)
        inf = highspy.kHighsInf
        self.h.addRow(lo if math.isfinite(lo) else -inf, hi if math.isfinite(hi) else inf,
                      len(idx), idx, coef[idx].astype(float))

    def reward_bound(self, objective_bound: float) -> float:
        return self.model.objective.reward_bound(objective_bound)


def solve(inst: OPTWInstance, req: SolveRequest) -> BackendOutcome:
    """Solve ``inst`` with HiGHS on the requested formulation and phases."""
    model = build_model(inst, req.formulation)
    engine = HighsEngine(model, req)
    return run_phases(engine, inst, req, method=f"milp-{req.formulation}")
