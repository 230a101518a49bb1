"""The heuristic labelling DP: the labelling of :mod:`._dssr` with the dominance reduced.

A label at ``w`` is dropped when another label at ``w`` starts no later and collected at
least as much, whatever lines either has flown (``(tau, rho)`` dominance; or, with ``ng``,
ng-style memory). Routes stay elementary: an extension to a line already on the label's path
is refused. Each vertex then keeps a two-dimensional Pareto front, so the pass is fast, but
a dropped label may have been the only one able to reach the optimum: a heuristic, not a
bound. Also :func:`route_objective` and :func:`line_ids`, which the searches above share.
"""

from __future__ import annotations

import heapq
import math
import time
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.formulation import RewardObjective, reward_objective
from aheadcover.optw.instance import TIME_TOL, OPTWInstance
from aheadcover.optw.solvers._dssr import LabellingGraph, LabelStore

__all__ = ["labelling_heuristic", "line_ids", "route_objective"]


def route_objective(inst: OPTWInstance, route: Sequence[int]) -> float:
    """Objective (5.11) of a feasible route (reward weights minus the finish penalty).

    ``-inf`` if the checker rejects the route.
    """
    if not evaluate_route(inst, route).feasible:
        return -math.inf
    ro = reward_objective(inst)
    return float(ro.w_v[list(route[1:-1])].sum() - ro.w_z[route[-1]])


def line_ids(inst: OPTWInstance) -> NDArray[np.int64]:
    """Line of each vertex: its pair index, or a unique id for unpaired vertices."""
    line = inst.pair.astype(np.int64).copy()
    base = int(line.max()) + 1 if line.size else 0
    free = line < 0
    line[free] = base + np.flatnonzero(free)
    return line


@dataclass(frozen=True)
class _Prepared:
    """The instance as one heuristic labelling pass reads it."""

    inst: OPTWInstance
    o: NDArray[np.float64]
    c: NDArray[np.float64]
    succ: list[NDArray[np.int64]]
    ro: RewardObjective
    w_true: NDArray[np.float64]  # the weights of (5.11)
    w: NDArray[np.float64]  # ... with noise, for the dominance tests
    line: NDArray[np.int64]
    graph: LabellingGraph | None  # its completion bounds prune, if given
    ng: int
    near: list[int]  # ng-memory: bitset of each customer's ng nearest neighbours


def _prepare(inst: OPTWInstance, deadline: float, noise: float,
             rng: np.random.Generator | None, ng: int, bounds: bool) -> _Prepared:
    tw = inst.tightened_windows()
    o, c = tw.open.copy(), tw.close.copy()  # finishes already closed by finish_close
    alive = tw.alive
    adm = inst.admissible_edges(o, c) & alive[:, None] & alive[None, :]
    succ = [np.flatnonzero(adm[v]) for v in range(inst.n)]
    ro = reward_objective(inst)
    w_true = ro.w_v.astype(float)
    w = w_true
    if noise > 0.0:
        gen = rng if rng is not None else np.random.default_rng(0)
        w = w_true * gen.uniform(1.0 - noise, 1.0 + noise, inst.n)
    graph = None
    if bounds:
        graph = LabellingGraph(inst, deadline)
        if graph.G is None:
            graph = None
    near: list[int] = [0] * inst.n
    if ng > 0:
        cost = np.where(adm | adm.T, inst.service[:, None] + inst.travel, np.inf)
        for v in inst.customers.tolist():
            nb = np.argsort(cost[v], kind="stable")[:ng]
            near[v] = sum(1 << int(x) for x in nb if np.isfinite(cost[v, x])) | (1 << v)
    return _Prepared(inst, o, c, succ, ro, w_true, w, line_ids(inst), graph, ng, near)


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
    prep = _prepare(inst, deadline, noise, rng, ng, bounds)
    best, best_route = -math.inf, None
    if incumbent is not None and evaluate_route(inst, incumbent).feasible:
        best_route = tuple(int(v) for v in incumbent)
        best = float(prep.w_true[list(best_route[1:-1])].sum() - prep.ro.w_z[best_route[-1]])
    best_route = _label_pass(prep, deadline, best, best_route)
    if best_route is None or not evaluate_route(inst, best_route).feasible:
        return None
    return best_route


def _all_open(_tau: float) -> int:
    return -1


def _label_pass(prep: _Prepared, deadline: float, best: float,
                best_route: tuple[int, ...] | None) -> tuple[int, ...] | None:
    """The label loop of :func:`labelling_heuristic`: the best route found by ``deadline``.

    ``best_route`` (of objective ``best``) if no route found beats it.
    """
    inst, succ, o, c, line, ng, near = (prep.inst, prep.succ, prep.o, prep.c, prep.line,
                                        prep.ng, prep.near)
    s, t, w, w_true, w_z = inst.service, inst.travel, prep.w, prep.w_true, prep.ro.w_z
    is_fin = inst.is_finish
    graph = prep.graph
    prune_step = 0.5 * (1.0 if prep.ro.integral else 1e-9)
    L_v, L_rho, L_true, L_par, L_mem = [0], [0.0], [0.0], [-1], [0]
    L_alive = [True]
    f_tau: list[list[float]] = [[] for _ in range(inst.n)]
    f_rho: list[list[float]] = [[] for _ in range(inst.n)]
    f_id: list[list[int]] = [[] for _ in range(inst.n)]
    stores = [LabelStore() for _ in range(inst.n)] if ng > 0 else []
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
            val = true - float(w_z[f])
            if val > best:
                best, best_route = val, (*path, f)
        used = {int(line[p]) for p in path}
        idx = np.flatnonzero(ok & ~fin)
        if graph is not None and idx.size and math.isfinite(best):
            ub = true + w_true[heads[idx]] + graph.completion_bound(heads[idx], arr[idx])
            idx = idx[ub >= best + prune_step]
        for k in idx.tolist():
            h = int(heads[k])
            if int(line[h]) in used:
                continue
            th, rh = float(arr[k]), rho + float(w[h])
            nid = len(L_v)
            if ng > 0:
                mh = (mem & near[h]) | (1 << h)
                store = stores[h]
                if store.dominated(th, rh, 0.0, mh, _all_open):
                    continue
                for e in store.insert(th, rh, 0.0, mh, nid, _all_open):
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
    return best_route

