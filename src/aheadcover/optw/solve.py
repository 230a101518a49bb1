"""The single entry point :func:`solve`: pick a backend, warm-start it, check the route."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from aheadcover import resources
from aheadcover.errors import ParameterError, SolverError, check_choice, check_positive
from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.formulation import FORMULATIONS, PHASES, column_count
from aheadcover.optw.instance import OPTWInstance, reward_resolution
from aheadcover.optw.sizes import model_sizes, partition_info
from aheadcover.optw.solution import Solution
from aheadcover.optw.solvers import heuristic
from aheadcover.optw.solvers.base import (
    WARM_START_OPTIONS,
    BackendOutcome,
    ProgressFn,
    SolveRequest,
    check_options,
)
from aheadcover.optw.solvers.heuristic import iterated_local_search
from aheadcover.optw.solvers.registry import BACKENDS, load_backend

__all__ = ["solve"]

# Cost model of a solve, measured with benchmarks/resources/bench_memory.py on random instances
# of 300-4000 customers (BENCHMARKS.md, "Memory estimates"; docs/quality.md, "Limits").
#: Bytes per vertex pair of the pre-solve and the ILS warm start of the MILP backends:
#: tightened windows, completion times, the travel matrices (about 48 measured).
PRESOLVE_BYTES_PER_PAIR = 48
#: ... and of the labelling backends (heuristic, dp), with their successor lists and time
#: grids (124-135 measured).
LABELLING_BYTES_PER_PAIR = 135
#: Fixed bytes of a solve beyond the modules already loaded (the heuristics' modules, scipy's
#: graph routines).
SOLVE_FIXED_BYTES = 24 * 1024**2
#: Seconds per vertex pair of the pre-solve (0.19-0.39 µs measured).
PRESOLVE_SECONDS_PER_PAIR = 0.3e-6
#: Per MILP column of each backend: (bytes, seconds before the search starts); HiGHS 960 B (the
#: model, its presolved copy, the LP and the search) and 75 µs: 1.0-1.4 µs to build, about 1 µs
#: to load, and a presolve that does not stop at the time limit (3.9 s for 51 000 columns,
#: 16 s for 202 000, 28 s for 558 000 at a limit of 14 s); CP-SAT about 2 KB (one model copy per
#: worker) and 35 µs to build. Gurobi (not installed here): HiGHS's figures.
MILP_COST_PER_COLUMN = {"highs": (1000, 75e-6), "gurobi": (1000, 75e-6), "cpsat": (2000, 35e-6)}
#: Fixed bytes of each MILP backend's solver: HiGHS 120 MB at the start, growing with its search
#: tree to 140-250 MB in 20 s (the peak of a 300-customer run was 257-386 MB over five runs,
#: depending on how far the search got); CP-SAT's workers 420 MB.
MILP_FIXED_BYTES = {"highs": 176 * 1024**2, "gurobi": 176 * 1024**2, "cpsat": 448 * 1024**2}


def _check_phases(phases: Sequence[str]) -> tuple[str, ...]:
    ph = tuple(phases)
    for p in ph:
        check_choice("phase", p, PHASES)
    if not ph or ph[0] != "reward" or len(set(ph)) != len(ph):
        raise ParameterError(f"phases must start with 'reward' and not repeat, got {ph}")
    return ph


def solve(instance: OPTWInstance, backend: str = "highs", formulation: str | None = None,
          time_limit_s: float = 60.0, phases: Sequence[str] = PHASES, seed: int = 0,
          threads: int = 2, warm_start: bool = True, progress: ProgressFn | None = None,
          deadline: float | None = None, **options: Any) -> Solution:
    """Solve an OPTW instance and return a checked :class:`Solution`.

    Parameters
    ----------
    instance : OPTWInstance
    backend : str
        ``"highs"`` (default), ``"cpsat"``, ``"gurobi"``, ``"dp"`` or ``"heuristic"``.
    formulation : str, optional
        ``"strong"`` (default) or ``"thesis"`` for the MILP backends, ``"circuit"`` for
        CP-SAT, ``"dssr"`` (default) or ``"hybrid"`` for the DP, ``"lns"`` (default) or
        ``"ils"`` for the heuristic.
    time_limit_s : float
        Wall-clock limit of the whole solve, pre-solve, model building, phases and warm start
        included [s]. A pre-solve estimated to take longer is refused before it starts; a MILP
        whose building and pre-solve would not end in time is not built, and the heuristic
        (``lns``) searches the time left instead (``backend`` then says ``heuristic`` and
        ``message`` why).
    phases : sequence of str
        Hierarchical phases of 5.3.3, a prefix-free ordered subset of
        ``("reward", "length", "idle")`` starting with ``"reward"``.
    seed : int
        Random seed passed to the heuristic and the solver.
    threads : int
        Threads / workers the backend may use (CP-SAT uses at least 2).
    warm_start : bool
        Run the ILS heuristic first and give its route to the backend as a start.
    deadline : float, optional
        A :func:`time.monotonic` time by which the whole solve ends, when earlier than
        ``time_limit_s`` from now (the CLI's time limit counts from the command's start).
    progress : callable, optional
        Receives one dict per event (phase start/end, incumbents).
    **options
        Backend-specific options, each declared in the backend's ``OPTIONS`` (e.g.
        ``ils_time_s``, ``dssr_init``); an unknown one is a :class:`ParameterError` that
        lists those the backend accepts.

    Returns
    -------
    Solution
        ``status`` is ``"optimal"`` only if every requested phase was proven optimal;
        the route is always re-evaluated by :func:`~aheadcover.optw.feasibility.evaluate_route`
        and an infeasible one is reported as ``"error"``, never returned as a solution.
    """
    time_limit_s = _check_arguments(instance, backend, time_limit_s, threads, seed)
    ph = _check_phases(phases)
    t0 = time.monotonic()
    module = load_backend(backend)
    formulation = formulation or module.DEFAULT_FORMULATION
    check_choice(f"formulation for backend {backend!r}", formulation, module.FORMULATIONS)
    options = check_options(backend, options, module.OPTIONS)
    deadline = t0 + time_limit_s if deadline is None else min(float(deadline), t0 + time_limit_s)
    _check_presolve(instance, backend, deadline - time.monotonic())
    warm = None
    if warm_start and backend != "heuristic":
        warm = _warm_start(instance, options, seed, time_limit_s, deadline, progress, t0)
    if backend in MILP_COST_PER_COLUMN:
        skip = _check_milp(instance, backend, formulation, deadline - time.monotonic())
        if skip:  # the heuristic searches the time the MILP could not use
            return _heuristic_instead(instance, skip, SolveRequest(
                formulation="lns", time_limit_s=time_limit_s, phases=ph, seed=int(seed),
                threads=int(threads), deadline=deadline, warm_route=warm, progress=progress,
                options={}), t0)
    req = SolveRequest(formulation=formulation, time_limit_s=time_limit_s, phases=ph,
                       seed=int(seed), threads=int(threads), deadline=deadline,
                       warm_route=warm, progress=progress, options=options)
    try:
        out = module.solve(instance, req)
    except SolverError as exc:
        return Solution.from_evaluation(None, status="error", bound=math.inf,
                                        runtime_s=time.monotonic() - t0, backend=backend,
                                        method=formulation, message=str(exc),
                                        info=_whole_graph_info(instance))
    return _checked_solution(instance, backend, out, warm, t0)


def _check_arguments(instance: OPTWInstance, backend: str, time_limit_s: float, threads: int,
                     seed: int) -> float:
    """Check the arguments of :func:`solve` that need no backend; the time limit as float."""
    if not isinstance(instance, OPTWInstance):
        raise ParameterError(f"instance must be an OPTWInstance, got {type(instance).__name__}")
    check_choice("backend", backend, tuple(BACKENDS))
    time_limit_s = check_positive("time_limit_s", time_limit_s)
    if int(threads) < 1:
        raise ParameterError(f"threads must be >= 1, got {threads}")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or not 0 <= seed < 2**31:
        raise ParameterError(f"seed must be an integer in [0, 2^31), got {seed!r}")
    return time_limit_s


def _warm_start(instance: OPTWInstance, options: dict[str, Any], seed: int, time_limit_s: float,
                deadline: float, progress: ProgressFn | None, t0: float) -> tuple[int, ...] | None:
    """The ILS route the backend starts from (options of :data:`WARM_START_OPTIONS`)."""
    ils_s = float(options.get("ils_time_s", min(2.0, 0.1 * time_limit_s)))
    no_improve = options.get("max_no_improve", WARM_START_OPTIONS["max_no_improve"].default)
    warm = iterated_local_search(instance, time_limit_s=ils_s, seed=seed,
                                 hard_deadline=deadline, max_no_improve=int(no_improve))
    if warm is not None and not evaluate_route(instance, warm).feasible:
        warm = None  # pragma: no cover - the heuristic only builds feasible routes
    if warm is not None and progress is not None:
        progress({"event": "warm-start", "reward": evaluate_route(instance, warm).reward,
                  "runtime_s": time.monotonic() - t0})
    return warm


def _heuristic_instead(instance: OPTWInstance, skip: str, hreq: SolveRequest,
                       t0: float) -> Solution:
    """The heuristic's solution for the time a MILP that ``skip`` says is not built left."""
    _check_presolve(instance, "heuristic", math.inf)  # its memory, not its time
    found = heuristic.solve(instance, hreq).route or hreq.warm_route
    ev = evaluate_route(instance, found) if found is not None else None
    if ev is not None and not ev.feasible:  # pragma: no cover - heuristics stay feasible
        ev = None
    return Solution.from_evaluation(
        ev, status="feasible" if ev is not None else "error", bound=math.inf,
        runtime_s=time.monotonic() - t0, backend="heuristic", method="lns",
        message=skip + "; the heuristic searched the time left instead",
        info=_whole_graph_info(instance))


def _checked_solution(instance: OPTWInstance, backend: str, out: BackendOutcome,
                      warm: tuple[int, ...] | None, t0: float) -> Solution:
    """The :class:`Solution` of a backend's outcome, with its route checked.

    The route is the warm start's if the outcome has none; a claim of optimality below the
    backend's own bound is an error.
    """
    route = out.route
    status, message = out.status, out.message
    if route is None and warm is not None and status in ("feasible-time-limit", "error"):
        route = warm
        status = "feasible-time-limit" if status == "feasible-time-limit" else "feasible"
        message = (message + "; " if message else "") + "returned the warm-start route"
    ev = evaluate_route(instance, route) if route is not None else None
    bound = out.reward_bound
    if ev is not None and ev.feasible and status == "optimal":
        res = reward_resolution(instance.reward)
        slack = 0.5 * res if res is not None else 1e-6 * max(1.0, ev.reward)
        if math.isfinite(bound) and ev.reward < bound - slack:
            status = "error"
            message = (f"backend claimed optimality but the checked reward {ev.reward} is below "
                       f"its bound {bound}")
            ev = None
    runtime_s = time.monotonic() - t0
    return Solution.from_evaluation(ev, status=status, bound=bound, runtime_s=runtime_s,
                                    backend=backend, method=out.method, phases=out.phases,
                                    message=message, info=_whole_graph_info(instance))


def _check_presolve(instance: OPTWInstance, backend: str, seconds_left: float) -> None:
    """Refuse, before it starts, a pre-solve that would not fit the memory or the time left."""
    n = instance.n
    pairs = float(n) ** 2
    per_pair = PRESOLVE_BYTES_PER_PAIR if backend in MILP_COST_PER_COLUMN \
        else LABELLING_BYTES_PER_PAIR
    resources.check_memory("pre-solving this OPTW instance", SOLVE_FIXED_BYTES + per_pair * pairs,
                           f"{n:,} vertices, {pairs:,.0f} pairs",
                           "use a smaller instance or raise --max-memory")
    need_s = PRESOLVE_SECONDS_PER_PAIR * pairs
    if need_s > seconds_left:
        raise ParameterError(
            f"pre-solving this OPTW instance ({n:,} vertices) takes about {need_s:.3g} s, more "
            f"than the {max(0.0, seconds_left):.3g} s the time limit leaves; raise the time limit")


def _check_milp(instance: OPTWInstance, backend: str, formulation: str,
                seconds_left: float) -> str:
    """Refuse a MILP that would not fit the memory, else return the reason to skip it.

    The reason is given when building the model would not end in time, else ''.
    """
    cols = column_count(instance, formulation if formulation in FORMULATIONS else "strong")
    per_byte, per_s = MILP_COST_PER_COLUMN[backend]
    build_s = per_s * cols
    if build_s > seconds_left:
        return (f"the {backend} model ({cols:,} columns) takes about {build_s:.3g} s to build "
                f"and pre-solve, more than the {max(0.0, seconds_left):.3g} s left: not built")
    pairs = float(instance.n) ** 2
    resources.check_memory(f"the {backend} model of this OPTW instance",
                           SOLVE_FIXED_BYTES + PRESOLVE_BYTES_PER_PAIR * pairs
                           + MILP_FIXED_BYTES[backend] + per_byte * cols,
                           f"{cols:,} columns for {instance.n:,} vertices",
                           "use --backend heuristic, a smaller instance or raise --max-memory")
    return ""


def _whole_graph_info(instance: OPTWInstance) -> dict[str, Any]:
    """:attr:`Solution.info` of an unpartitioned solve: one subgraph, the whole graph."""
    return partition_info([model_sizes(instance)])
