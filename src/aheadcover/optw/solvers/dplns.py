"""Labelling-based heuristics for the OPTW: a heuristic labelling DP and a segment LNS.

* :func:`labelling_heuristic` — the labelling DP of :mod:`.labelling` with the dominance
  reduced to ``(tau, rho)`` (a label at ``w`` is dropped when another label at ``w`` starts
  no later and collected at least as much, whatever lines either has flown). Routes stay
  elementary: an extension to a line already on the label's path is refused. Each vertex
  then keeps a two-dimensional Pareto front, so the pass is fast, but a dropped label may
  have been the only one able to reach the optimum: a heuristic, not a bound.
* :func:`segment_improve` — large-neighbourhood step: keep the route outside a time
  segment ``[u_a, u_b]`` fixed and re-optimise the sub-path from ``a`` to ``b`` *exactly*
  with the DSSR engine on the sub-instance of the customers that can still be visited in
  between (start ``a`` at its service start, finish ``b`` with close = the latest start
  at ``b`` that keeps the rest of the route feasible, from the ``max_shift`` bookkeeping).
* :func:`hybrid_search` — the labelling heuristic (``(tau, rho)`` dominance), the ILS of
  :mod:`.heuristic`, a second labelling pass with ng-memory dominance pruned by the DSSR
  completion bounds against the best route so far, then segment steps of adaptive width
  with ILS shakes when they stall, until the deadline.

Every route these functions return has been checked by
:func:`~aheadcover.optw.feasibility.evaluate_route`.
"""

from __future__ import annotations

import heapq
import math
import time
from bisect import bisect_right
from collections.abc import Sequence

import numpy as np

from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.formulation import reward_objective
from aheadcover.optw.instance import TIME_TOL, OPTWInstance
from aheadcover.optw.solvers.base import SolveRequest

__all__ = ["hybrid_search", "labelling_heuristic", "route_objective", "segment_improve"]


def route_objective(inst: OPTWInstance, route: Sequence[int]) -> float:
    """Objective (5.11) of a feasible route (reward weights minus the finish penalty);
    ``-inf`` if the checker rejects the route."""
    if not evaluate_route(inst, route).feasible:
        return -math.inf
    ro = reward_objective(inst)
    return float(ro.w_v[list(route[1:-1])].sum() - ro.w_z[route[-1]])


def _line_ids(inst: OPTWInstance) -> np.ndarray:
    """Line of each vertex: its pair index, or a unique id for unpaired vertices."""
    line = inst.pair.astype(np.int64).copy()
    base = int(line.max()) + 1 if line.size else 0
    free = line < 0
    line[free] = base + np.flatnonzero(free)
    return line


def labelling_heuristic(inst: OPTWInstance, deadline: float, noise: float = 0.0,
                        rng: np.random.Generator | None = None, ng: int = 0,
                        incumbent: Sequence[int] | None = None,
                        bounds: bool = False) -> tuple[int, ...] | None:
    """Best route of the reduced-dominance labelling pass (see the module docstring).

    Parameters
    ----------
    inst : OPTWInstance
    deadline : float
        :func:`time.monotonic` value; the pass stops there with the best route so far.
    noise : float
        If > 0, customer weights are multiplied by ``U(1 - noise, 1 + noise)`` (drawn
        from ``rng``) for the dominance tests only, to diversify repeated passes; the
        returned route is still the best by its true objective.
    rng : numpy.random.Generator, optional
    ng : int
        0: dominance on ``(tau, rho)`` only. ``k > 0``: ng-style memory — a label also
        remembers which of the ``k`` nearest neighbours of its vertex its path has
        visited, and dominates another only if its memory is a subset (fewer wrong
        prunings, more labels).
    incumbent : sequence of int, optional
        A feasible route; with ``bounds``, labels that cannot beat it are pruned.
    bounds : bool
        Prune with the completion bounds of the DSSR engine (valid upper bounds, so no
        route better than the incumbent is lost by this pruning).

    Returns
    -------
    tuple of int or None
        A feasible route, or None if none was found before the deadline.
    """
    from aheadcover.optw.solvers.labelling import DssrEngine, _LabelStore

    tw = inst.tightened_windows()
    o, c = tw.open.copy(), tw.close.copy()  # finishes already closed by finish_close
    alive = tw.alive
    adm = inst.admissible_edges(o, c) & alive[:, None] & alive[None, :]
    succ = [np.flatnonzero(adm[v]) for v in range(inst.n)]
    s, t = inst.service, inst.travel
    ro = reward_objective(inst)
    w_true = ro.w_v.astype(float)
    w = w_true
    if noise > 0.0:
        gen = rng if rng is not None else np.random.default_rng(0)
        w = w_true * gen.uniform(1.0 - noise, 1.0 + noise, inst.n)
    is_fin = inst.is_finish
    line = _line_ids(inst)
    best, best_route = -math.inf, None
    if incumbent is not None and evaluate_route(inst, incumbent).feasible:
        best_route = tuple(int(v) for v in incumbent)
        best = float(w_true[list(best_route[1:-1])].sum() - ro.w_z[best_route[-1]])
    engine = None
    if bounds:
        req = SolveRequest(formulation="dssr", time_limit_s=1.0, phases=("reward",), seed=0,
                           threads=1, deadline=deadline)
        engine = DssrEngine(inst, req)
        if engine.G is None:
            engine = None
    near: list[int] = [0] * inst.n
    if ng > 0:
        cost = np.where(adm | adm.T, s[:, None] + t, np.inf)
        for v in inst.customers.tolist():
            nb = np.argsort(cost[v], kind="stable")[:ng]
            near[v] = sum(1 << int(x) for x in nb if np.isfinite(cost[v, x])) | (1 << v)
    L_v, L_rho, L_true, L_par, L_mem = [0], [0.0], [0.0], [-1], [0]
    L_alive = [True]
    f_tau: list[list[float]] = [[] for _ in range(inst.n)]
    f_rho: list[list[float]] = [[] for _ in range(inst.n)]
    f_id: list[list[int]] = [[] for _ in range(inst.n)]
    stores = [_LabelStore() for _ in range(inst.n)] if ng > 0 else []

    def all_open(_tau: float) -> int:
        return -1

    heap = [(inst.start_time, 0)]
    while heap:
        if time.monotonic() > deadline:  # ~50 ns, against the ~30 us of a pop
            break
        tau, g = heapq.heappop(heap)
        if not L_alive[g]:
            continue
        v, rho, true, mem = L_v[g], L_rho[g], L_true[g], L_mem[g]
        heads = succ[v]
        if heads.size == 0:
            continue
        arr = np.maximum(tau + s[v] + t[v, heads], o[heads])
        ok = arr <= c[heads] + TIME_TOL
        fin = is_fin[heads]
        path = []
        x = g
        while x >= 0:
            path.append(L_v[x])
            x = L_par[x]
        path.reverse()
        for kf in np.flatnonzero(ok & fin).tolist():
            f = int(heads[kf])
            val = true - float(ro.w_z[f])
            if val > best:
                best, best_route = val, (*path, f)
        used = {int(line[p]) for p in path}
        idx = np.flatnonzero(ok & ~fin)
        if engine is not None and idx.size and math.isfinite(best):
            ub = true + w_true[heads[idx]] + engine.completion_bound(heads[idx], arr[idx])
            idx = idx[ub >= best + 0.5 * (1.0 if ro.integral else 1e-9)]
        for k in idx.tolist():
            h = int(heads[k])
            if int(line[h]) in used:
                continue
            th, rh = float(arr[k]), rho + float(w[h])
            nid = len(L_v)
            if ng > 0:
                mh = (mem & near[h]) | (1 << h)
                store = stores[h]
                if store.dominated(th, rh, 0.0, mh, all_open):
                    continue
                for e in store.insert(th, rh, 0.0, mh, nid, all_open):
                    L_alive[e] = False
            else:
                mh = 0
                ft, fr, fi = f_tau[h], f_rho[h], f_id[h]
                q = bisect_right(ft, th)
                if q > 0 and fr[q - 1] >= rh:
                    continue  # dominated: an earlier label at h collected at least as much
                e = q
                while e < len(ft) and fr[e] <= rh:
                    L_alive[fi[e]] = False
                    e += 1
                ft[q:e], fr[q:e], fi[q:e] = [th], [rh], [nid]
            L_v.append(h)
            L_rho.append(rh)
            L_true.append(true + float(w_true[h]))
            L_par.append(g)
            L_mem.append(mh)
            L_alive.append(True)
            heapq.heappush(heap, (th, nid))
    if best_route is None or not evaluate_route(inst, best_route).feasible:
        return None
    return best_route


class _Segments:
    """Schedule bookkeeping and sub-instance construction for :func:`segment_improve`."""

    def __init__(self, inst: OPTWInstance) -> None:
        tw = inst.tightened_windows()
        self.inst = inst
        self.o = tw.open
        self.c = tw.close.copy()  # finishes already closed by finish_close
        self.line = _line_ids(inst)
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
                    time_limit_s: float, segs: _Segments | None = None
                    ) -> tuple[tuple[int, ...], bool]:
    """Re-optimise the customers strictly between positions ``i`` and ``j`` exactly.

    Returns ``(route, proven)``: the best route found (never worse than ``route`` by
    (5.11), checked) and whether the segment's optimum was proven within the limit.
    """
    from aheadcover.optw.solvers.labelling import DssrEngine

    segs = segs or _Segments(inst)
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
    from aheadcover.optw.solvers.heuristic import _Search, iterated_local_search

    rng = np.random.default_rng(seed)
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
    if not pool:
        return None
    best = max(pool, key=lambda r: route_objective(inst, r))
    if len(inst.customers) == 0 or not _positive_arcs(inst):
        return best
    left = deadline - time.monotonic()
    if left > 2.0 and ng > 0:  # building the engine's bounds takes ~1 s on 300 vertices
        lab = labelling_heuristic(inst, time.monotonic() + 0.3 * left, ng=ng, incumbent=best,
                                  bounds=True)
        if lab is not None and route_objective(inst, lab) > route_objective(inst, best):
            best = lab
    best_val = route_objective(inst, best)
    segs = _Segments(inst)
    srch = _Search(inst)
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
            base = list(best if rng.random() < 0.5 else cur)
            n_c = len(base) - 2
            if n_c > 0:
                size = int(rng.integers(1, max(2, n_c // 3) + 1))
                p = int(rng.integers(1, n_c + 1))
                drop = {1 + (p - 1 + k) % n_c for k in range(min(size, n_c))}
                base = [v for k, v in enumerate(base) if k not in drop]
            refilled = srch.insert_all(base, rng.uniform(0.7, 1.3, inst.n), deadline)
            if route_objective(inst, refilled) > -math.inf:
                cur = tuple(refilled)
                cur_val = route_objective(inst, cur)
            stall = 0
    return best


def _positive_arcs(inst: OPTWInstance) -> bool:
    """True iff every customer-to-customer arc takes positive time (needed by the DSSR)."""
    cust = inst.customers
    if cust.size < 2:
        return True
    st = inst.service[cust][:, None] + inst.travel[np.ix_(cust, cust)]
    np.fill_diagonal(st, np.inf)
    return bool(np.min(st) > 1e-9)
