"""The segment LNS and the hybrid search built on the labelling DPs and the ILS.

* :func:`segment_improve` — large-neighbourhood step: keep the route outside a time
  segment ``[u_a, u_b]`` fixed and re-optimise the sub-path from ``a`` to ``b`` *exactly*
  with the DSSR engine on the sub-instance of the customers that can still be visited in
  between (start ``a`` at its service start, finish ``b`` with close = the latest start
  at ``b`` that keeps the rest of the route feasible, from the ``max_shift`` bookkeeping).
* :func:`hybrid_search` — the labelling heuristic (``(tau, rho)`` dominance), the ILS of
  :mod:`._ils`, a second labelling pass with ng-memory dominance pruned by the DSSR
  completion bounds against the best route so far, then segment steps of adaptive width
  with ILS shakes when they stall, until the deadline.
* :class:`HybridEngine` — the DSSR engine with its reward phase bracketed by
  :func:`hybrid_search` (the ``dp`` backend's ``hybrid`` formulation).

Every route these functions return has been checked by
:func:`~aheadcover.optw.feasibility.evaluate_route`. The top of the solver algorithms: it
imports :mod:`._ils`, :mod:`._dssr` and :mod:`._heuristic_labelling`, and none imports it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.solvers._dssr import DssrEngine
from aheadcover.optw.solvers._heuristic_labelling import (
    labelling_heuristic,
    line_ids,
    route_objective,
)
from aheadcover.optw.solvers._ils import InsertionSearch, iterated_local_search
from aheadcover.optw.solvers.base import EngineResult, Option, SolveRequest

__all__ = ["HYBRID_OPTIONS", "HybridEngine", "Segments", "hybrid_search", "positive_arcs",
           "segment_improve"]

#: The options :class:`HybridEngine` reads from :attr:`SolveRequest.options`.
HYBRID_OPTIONS: dict[str, Option] = {
    "heuristic_share": Option(float, 0.15, "hybrid: the share of the reward phase's time "
                                           "the hybrid search runs first"),
    "exact_until": Option(float, 0.6, "hybrid: the exact DSSR runs until this share of the "
                                      "reward phase's time"),
}


class Segments:
    """Schedule bookkeeping and sub-instance construction for :func:`segment_improve`."""

    def __init__(self, inst: OPTWInstance) -> None:
        tw = inst.tightened_windows()
        self.inst = inst
        self.o = tw.open
        self.c = tw.close.copy()  # finishes already closed by finish_close
        self.line = line_ids(inst)
        cust = inst.customers
        self.cand = cust[tw.alive[cust] & (inst.reward[cust] > 0)]

    def schedule(self, route: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
        """Earliest service starts and the latest delay ``max_shift`` of each position."""
        inst = self.inst
        m = len(route)
        st = np.empty(m)
        wait = np.zeros(m)
        st[0] = inst.start_time
        for k in range(1, m):
            a, b = route[k - 1], route[k]
            arr = st[k - 1] + inst.service[a] + inst.travel[a, b]
            st[k] = max(arr, self.o[b])
            wait[k] = st[k] - arr
        ms = np.empty(m)
        ms[-1] = self.c[route[-1]] - st[-1]
        for k in range(m - 2, -1, -1):
            ms[k] = min(self.c[route[k]] - st[k], wait[k + 1] + ms[k + 1])
        return st, ms

    def subinstance(self, route: Sequence[int], i: int, j: int
                    ) -> tuple[OPTWInstance, list[int], tuple[int, ...]]:
        """Sub-instance for re-optimising ``route[i+1:j]`` (``route[i]``, ``route[j]`` kept).

        Returns the instance, the original vertex of each sub-vertex, and the current
        sub-path in sub-instance indices (a feasible warm start).
        """
        inst = self.inst
        st, ms = self.schedule(route)
        a, b = int(route[i]), int(route[j])
        close_b = float(st[j] + ms[j])
        outside = set(route[: i + 1]) | set(route[j:])
        lines = {int(self.line[v]) for v in outside}
        inside = set(route[i + 1: j])
        cand = [int(k) for k in self.cand.tolist()
                if k in inside or (k not in outside and int(self.line[k]) not in lines
                                   and self.o[k] <= close_b and self.c[k] >= st[i])]
        keep = np.array([a, *cand, b], dtype=np.int64)
        n = len(keep)
        reward = inst.reward[keep].astype(float)
        reward[0] = reward[-1] = 0.0
        pair = inst.pair[keep].copy()
        pair[0] = pair[-1] = -1
        open_ = self.o[keep].astype(float)
        close = self.c[keep].astype(float)
        open_[-1] = min(float(inst.open[b]), close_b)
        close[-1] = close_b
        service = inst.service[keep].astype(float)
        service[0] = float(inst.service[a]) if i > 0 else float(inst.service[0])
        service[-1] = 0.0
        sub = OPTWInstance(open=open_, close=close, service=service, reward=reward,
                           travel=inst.travel[np.ix_(keep, keep)], pair=pair, finish=(n - 1,),
                           t_max=close_b, start_time=float(st[i]), name=f"{inst.name}-seg")
        pos = {int(v): q for q, v in enumerate(keep)}
        warm = tuple(pos[int(v)] for v in route[i: j + 1])
        return sub, keep.tolist(), warm


def segment_improve(inst: OPTWInstance, route: Sequence[int], i: int, j: int,
                    time_limit_s: float, segs: Segments | None = None
                    ) -> tuple[tuple[int, ...], bool]:
    """Re-optimise the customers strictly between positions ``i`` and ``j`` exactly.

    Returns ``(route, proven)``: the best route found (never worse than ``route`` by
    (5.11), checked) and whether the segment's optimum was proven within the limit.
    """
    segs = segs or Segments(inst)
    route = tuple(int(v) for v in route)
    if j - i < 1 or time_limit_s <= 0:
        return route, False
    sub, keep, warm = segs.subinstance(route, i, j)
    deadline = time.monotonic() + time_limit_s
    req = SolveRequest(formulation="dssr", time_limit_s=time_limit_s, phases=("reward",),
                       seed=0, threads=1, deadline=deadline, warm_route=warm)
    try:
        eng = DssrEngine(sub, req)
    except Exception:  # pragma: no cover - degenerate sub-instance: keep the route
        return route, False
    eng.hint(warm)
    res = eng.run("reward", max(0.0, deadline - time.monotonic()))  # the bounds took some
    if res.route is None:
        return route, False
    new = (*route[:i], *(keep[q] for q in res.route), *route[j + 1:])
    if route_objective(inst, new) >= route_objective(inst, route):
        return new, res.status == "optimal"
    return route, False


def _first_routes(inst: OPTWInstance, deadline: float, seed: int,
                  start: Sequence[int] | None) -> list[tuple[int, ...]]:
    """The start route (if feasible), the labelling heuristic's and the ILS's."""
    pool: list[tuple[int, ...]] = []
    if start is not None and evaluate_route(inst, start).feasible:
        pool.append(tuple(int(v) for v in start))
    left = deadline - time.monotonic()
    lab = labelling_heuristic(inst, time.monotonic() + 0.2 * max(0.0, left))
    if lab is not None:
        pool.append(lab)
    left = deadline - time.monotonic()
    ils = iterated_local_search(inst, time_limit_s=min(2.0, 0.1 * max(0.0, left)), seed=seed,
                                hard_deadline=deadline)
    if ils is not None:
        pool.append(ils)
    return pool


def _shake(inst: OPTWInstance, srch: InsertionSearch, best: tuple[int, ...],
           cur: tuple[int, ...], rng: np.random.Generator, deadline: float) -> list[int]:
    """Drop a random run of customers from ``best`` or ``cur`` and refill greedily."""
    base = list(best if rng.random() < 0.5 else cur)
    n_c = len(base) - 2
    if n_c > 0:
        size = int(rng.integers(1, max(2, n_c // 3) + 1))
        p = int(rng.integers(1, n_c + 1))
        drop = {1 + (p - 1 + k) % n_c for k in range(min(size, n_c))}
        base = [v for k, v in enumerate(base) if k not in drop]
    return srch.insert_all(base, rng.uniform(0.7, 1.3, inst.n), deadline)


def hybrid_search(inst: OPTWInstance, deadline: float, seed: int = 0,
                  start: Sequence[int] | None = None, ng: int = 8,
                  max_idle_shakes: int = 25) -> tuple[int, ...] | None:
    """Labelling heuristic + ILS, then segment LNS with ILS shakes until ``deadline``.

    Parameters
    ----------
    inst : OPTWInstance
    deadline : float
        :func:`time.monotonic` value.
    seed : int
    start : sequence of int, optional
        A feasible route to start from (e.g. a warm start).
    ng : int
        Neighbourhood size of the second, ng-memory labelling pass.
    max_idle_shakes : int
        Stop before the deadline after this many shakes in a row that did not improve the
        best route (so a generous time limit is not always used up).

    Returns
    -------
    tuple of int or None
        The best checked route, or None if no feasible route was found.
    """
    rng = np.random.default_rng(seed)
    pool = _first_routes(inst, deadline, seed, start)
    if not pool:
        return None
    best = max(pool, key=lambda r: route_objective(inst, r))
    if len(inst.customers) == 0 or not positive_arcs(inst):
        return best
    left = deadline - time.monotonic()
    if left > 2.0 and ng > 0:  # building the engine's bounds takes ~1 s on 300 vertices
        lab = labelling_heuristic(inst, time.monotonic() + 0.3 * left, ng=ng, incumbent=best,
                                  bounds=True)
        if lab is not None and route_objective(inst, lab) > route_objective(inst, best):
            best = lab
    best_val = route_objective(inst, best)
    segs = Segments(inst)
    srch = InsertionSearch(inst)
    cur, cur_val = best, best_val
    frac = 0.3  # segment width as a fraction of the route's time span
    stall = idle_shakes = 0
    while time.monotonic() < deadline - 0.1:
        st, _ = segs.schedule(cur)
        m = len(cur)
        span = float(st[-1] - st[0])
        if m <= 2 or span <= 0:
            break
        width = span * frac * rng.uniform(0.6, 1.4)
        i = int(rng.integers(0, m - 1))
        j = int(np.searchsorted(st, st[i] + width, side="left"))
        j = min(max(j, i + 2), m - 1)
        per = min(1.5, max(0.0, deadline - time.monotonic()))
        t0 = time.monotonic()
        new, proven = segment_improve(inst, cur, i, j, per, segs)
        dt = time.monotonic() - t0
        if not proven:
            frac = max(0.08, frac * 0.7)
        elif dt < 0.2 * per:
            frac = min(0.8, frac * 1.15)
        val = route_objective(inst, new)
        if proven and i == 0 and j == m - 1 and len(inst.finish) == 1:
            # the whole route was the segment: ``new`` is optimal, nothing left to search
            return new if val > best_val else best
        if val > cur_val + 1e-9:
            cur, cur_val, stall = new, val, 0
        else:
            stall += 1
        if cur_val > best_val + 1e-9:
            best, best_val, idle_shakes = cur, cur_val, 0
        if stall > max(8, m // 2):
            idle_shakes += 1
            if idle_shakes > max_idle_shakes:
                break
            # stalled: shake (drop a random run of customers) and refill greedily
            refilled = _shake(inst, srch, best, cur, rng, deadline)
            if route_objective(inst, refilled) > -math.inf:
                cur = tuple(refilled)
                cur_val = route_objective(inst, cur)
            stall = 0
    return best


def positive_arcs(inst: OPTWInstance) -> bool:
    """True iff every customer-to-customer arc takes positive time (needed by the DSSR)."""
    cust = inst.customers
    if cust.size < 2:
        return True
    st = inst.service[cust][:, None] + inst.travel[np.ix_(cust, cust)]
    np.fill_diagonal(st, np.inf)
    return bool(np.min(st) > 1e-9)


class HybridEngine(DssrEngine):
    """DSSR engine whose reward phase is bracketed by the labelling heuristics.

    Reward phase with limit ``T``: :func:`hybrid_search` for ``heuristic_share * T``, then
    the exact DSSR warm-started with its route until ``exact_until * T``; if that is not
    proven, the hybrid search continues from the best route for the rest of ``T``. The bound
    is the exact run's (a proven bound on every route), so the status semantics are those of
    the plain engine: ``optimal`` only when the DSSR proves it.
    """

    def run(self, phase: str, time_limit_s: float) -> EngineResult:
        if phase != "reward" or not self.positive:
            return super().run(phase, time_limit_s)
        t0 = time.monotonic()
        end = t0 + time_limit_s
        opts = self.req.options
        share = float(opts.get("heuristic_share", HYBRID_OPTIONS["heuristic_share"].default))
        exact_until = float(opts.get("exact_until", HYBRID_OPTIONS["exact_until"].default))
        route = hybrid_search(self.inst, t0 + share * time_limit_s, seed=self.req.seed,
                              start=self.incumbent)
        if route is not None:
            self.hint(route)
        res = super().run("reward", max(0.0, t0 + exact_until * time_limit_s - time.monotonic()))
        if res.status != "time-limit" or time.monotonic() >= end - 0.05:
            return res
        route = hybrid_search(self.inst, end, seed=self.req.seed + 1, start=self.incumbent)
        if route is not None:
            self.hint(route)
        return EngineResult("time-limit", self._val_or_nan("reward"), res.bound, self.incumbent,
                            res.message)
