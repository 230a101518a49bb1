"""Exact labelling dynamic programme with decremental state-space relaxation (DSSR).

In the spirit of Righini & Salani, "Decremental state space relaxation strategies and
initialization heuristics for solving the Orienteering Problem with Time Windows with
dynamic programming", Computers & OR 36 (2009).

A label is a partial route from the start: ``(vertex, service start tau, objective rho,
mask)``. Extending ``v -> w`` gives ``tau' = max(tau + s_v + t_vw, o_w)`` (feasible iff
``tau' <= c_w``). Elementarity is imposed only on a set ``Theta`` of *critical* sweep lines
(``mask`` = lines of ``Theta`` already flown); the others may repeat, which relaxes the
problem, so the best relaxed route bounds the optimum from above. If it repeats a line,
its repeated lines join ``Theta`` and the search restarts; if it does not, it is optimal.

Labels are extended in increasing ``tau`` (all arcs take positive time), and a label is
discarded when another at the same vertex has ``tau <=``, ``rho >=`` and ``mask ⊆``, or
when ``rho + G(v, tau)`` cannot beat the incumbent, where ``G`` is a completion bound: the
best objective still collectable from ``v`` after ``tau`` without elementarity and
without immediate returns to the same line, computed backwards on a time grid whose
step does not exceed the shortest arc duration (times rounded down: an optimistic,
hence valid, bound).

Phases: ``"reward"`` maximises (5.11); ``"length"`` then minimises (5.10) among routes of
that objective with labels ``(tau, rho, length, mask)``, and among the shortest routes
(within the length tolerance) picks the earliest finish, which also answers ``"idle"``.
Times stay in floating point: no scaling.

Three collaborators: :class:`LabellingGraph` (the instance prepared for labelling, with its
upper bounds, also used by the labelling heuristics of :mod:`._heuristic_labelling`),
:class:`LabelStore` (the non-dominated labels at one vertex) and :class:`DssrEngine` (the
DSSR loop and the phase protocol of :mod:`.base`). Imports no other solver algorithm.
"""

from __future__ import annotations

import heapq
import math
import time
from bisect import bisect_left
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.formulation import LENGTH_FIX_RTOL, reward_objective
from aheadcover.optw.instance import TIME_TOL, OPTWInstance
from aheadcover.optw.solvers.base import EngineResult, Option, SolveRequest

__all__ = ["DSSR_OPTIONS", "DssrEngine", "LabelStore", "LabellingGraph"]

#: The options :class:`DssrEngine` reads from :attr:`SolveRequest.options`.
DSSR_OPTIONS: dict[str, Option] = {
    "dssr_init": Option(str, "all", "the first critical set Theta: every sweep line ('all') "
                                    "or none, the classic DSSR ('none')", ("all", "none")),
}

_MAX_GRID = 5000  # time-grid columns of the completion bound (memory ~ 3 * n * grid)


@dataclass
class _Run:
    """Result of one labelling pass with a fixed critical set."""

    completed: bool
    best_route: list[int] | None  # best relaxed route (may repeat lines)
    best_value: float  # its objective (reward phase) or length (length phase)
    best_elementary: list[int] | None
    best_elementary_value: float
    n_labels: int


class LabelStore:
    """The non-dominated labels at one vertex, as growable numpy columns.

    Label ``a`` dominates ``b`` when ``tau_a <= tau_b``, ``rho_a >= rho_b``,
    ``len_a <= len_b`` and every critical line flown by ``a`` that is still open at
    ``tau_b`` was flown by ``b`` too.
    """

    def __init__(self) -> None:
        self.n = 0
        self.tau = np.empty(16)
        self.rho = np.empty(16)
        self.len = np.empty(16)
        self.alive = np.zeros(16, dtype=bool)
        self.gid = np.empty(16, dtype=np.int64)
        self.mask: list[int] = []

    def dominated(self, tau: float, rho: float, ln: float, mask: int,
                  still_open: Callable[[float], int]) -> bool:
        n = self.n
        if n == 0:
            return False
        cand = np.flatnonzero(self.alive[:n] & (self.tau[:n] <= tau) & (self.rho[:n] >= rho)
                              & (self.len[:n] <= ln))
        if cand.size == 0:
            return False
        now = still_open(tau)
        return any((self.mask[i] & ~mask & now) == 0 for i in cand.tolist())

    def insert(self, tau: float, rho: float, ln: float, mask: int, gid: int,
               still_open: Callable[[float], int]) -> list[int]:
        """Add a label; return the ids of the labels it dominates (now removed)."""
        n = self.n
        killed: list[int] = []
        if n:
            cand = np.flatnonzero(self.alive[:n] & (self.tau[:n] >= tau)
                                  & (self.rho[:n] <= rho) & (self.len[:n] >= ln))
            for i in cand.tolist():
                if (mask & ~self.mask[i] & still_open(float(self.tau[i]))) == 0:
                    self.alive[i] = False
                    killed.append(int(self.gid[i]))
        if n == len(self.tau):
            self._grow()
            n = self.n
        self.tau[n], self.rho[n], self.len[n] = tau, rho, ln
        self.alive[n], self.gid[n] = True, gid
        self.mask.append(mask)
        self.n = n + 1
        return killed

    def _grow(self) -> None:
        keep = np.flatnonzero(self.alive[: self.n])
        cap = max(16, 2 * len(keep) + 16)
        for name in ("tau", "rho", "len", "gid"):
            col = getattr(self, name)
            new = np.empty(cap, dtype=col.dtype)
            new[: len(keep)] = col[keep]
            setattr(self, name, new)
        alive = np.zeros(cap, dtype=bool)
        alive[: len(keep)] = True
        self.alive = alive
        self.mask = [self.mask[i] for i in keep.tolist()]
        self.n = len(keep)


class LabellingGraph:
    """An instance prepared for labelling.

    Tightened windows (finishes closed by
    :meth:`~aheadcover.optw.instance.OPTWInstance.finish_close`), successor lists, sweep-line
    ids, the weights of (5.11), and the upper bounds that prune labels.

    ``deadline`` (a :func:`time.monotonic` value, optional) stops the completion bound ``G``
    unfinished (then ``G`` is None: no such bound, still valid, weaker).
    """

    def __init__(self, inst: OPTWInstance, deadline: float | None = None) -> None:
        self.inst = inst
        tw = inst.tightened_windows()
        self.o, self.c = tw.open.copy(), tw.close.copy()
        for f in inst.finish:
            self.c[f] = inst.finish_close(f)
        alive = tw.alive
        self.ro = reward_objective(inst)
        fin = np.array(inst.finish, dtype=np.int64)
        self.is_fin = inst.is_finish
        cust = inst.customers[alive[inst.customers]]
        adm = inst.admissible_edges(self.o, self.c) & alive[:, None] & alive[None, :]
        self.st = inst.service[:, None] + inst.travel
        self._number_lines(cust)
        self.succ = [np.flatnonzero(adm[v]) for v in range(inst.n)]
        self.weight = np.zeros(inst.n)
        self.weight[cust] = self.ro.w_v[cust]
        self.penalty = np.zeros(inst.n)
        self.penalty[fin] = self.ro.w_z[fin]
        cc = adm[np.ix_(cust, cust)]
        st_cc = self.st[np.ix_(cust, cust)][cc]
        self.min_st = float(st_cc.min()) if st_cc.size else math.inf
        self.positive = self.min_st > 1e-9
        self.t0, self.step = inst.start_time, 1.0
        self.G = self._completion_bound(adm, deadline) if self.positive else None
        self._knap_grid, self._knap = self._knapsack_bound(adm, cust)
        self.len_lb = self._length_to_finish(adm)

    def _number_lines(self, cust: NDArray[np.int64]) -> None:
        """Set the line id per vertex (customers without a pair are their own line).

        Also each line's latest close and best weight, and the once-per-open-line bound's
        suffix sums.
        """
        inst = self.inst
        line = np.full(inst.n, -1, dtype=np.int64)
        pairs = inst.pair[cust]
        uniq = {int(p): k for k, p in enumerate(np.unique(pairs[pairs >= 0]))}
        nxt = len(uniq)
        for v, p in zip(cust.tolist(), pairs.tolist(), strict=False):
            if p >= 0:
                line[v] = uniq[p]
            else:
                line[v] = nxt
                nxt += 1
        self.line = line
        self.n_lines = nxt
        # latest (tightened) close of each line: after it the line can never be flown
        lclose = np.full(nxt, -np.inf)
        np.maximum.at(lclose, line[cust], self.c[cust])
        self.line_close = lclose
        lbest = np.zeros(nxt)
        np.maximum.at(lbest, line[cust], self.ro.w_v[cust])
        self.line_weight = lbest
        order = np.argsort(lclose, kind="stable")
        self._close_sorted = lclose[order]
        self._suffix = np.concatenate([np.cumsum(lbest[order][::-1])[::-1], [0.0]])

    def _completion_bound(self, adm: NDArray[Any], deadline: float | None
                          ) -> NDArray[Any] | None:
        """``G[v, k]``: best objective after the service at ``v`` starts at grid time k."""
        inst = self.inst
        t0 = inst.start_time
        horizon = max(inst.finish_close(f) for f in inst.finish) - t0
        self.t0 = t0
        if not math.isfinite(self.min_st) or horizon / self.min_st > _MAX_GRID:
            return None  # grid too fine (or no customer arcs): no completion bound
        step = self.min_st  # every customer arc advances at least one grid step
        self.step = step
        K = math.floor(horizon / step) + 2
        n = inst.n
        adm = adm & ~self.is_fin[:, None]
        adm[0, :] = False  # the start is never a successor: its bound is not needed
        tail, head = np.nonzero(adm)
        st = self.st[tail, head]
        o_h, c_h = self.o[head], self.c[head]
        fin_head = self.is_fin[head]
        w_h = np.where(fin_head, -self.penalty[head], self.weight[head])
        line_t, line_h = self.line[tail], self.line[head]
        # best and second best (different first line) completion per (vertex, k)
        g1 = np.full((n, K + 1), -np.inf)
        g2 = np.full((n, K + 1), -np.inf)
        l1 = np.full((n, K + 1), -2, dtype=np.int64)
        for k in range(K - 1, -1, -1):
            if deadline is not None and k % 16 == 0 and time.monotonic() > deadline:
                return None  # out of time: label without a completion bound (valid, weaker)
            tk = t0 + k * step
            arr = np.maximum(tk + st, o_h)
            ok = arr <= c_h + TIME_TOL
            kk = np.minimum(np.floor((arr - t0) / step + 1e-9).astype(np.int64), K)
            # successor value, avoiding an immediate return to the tail's line
            nxt1, nxt2, nl1 = g1[head, kk], g2[head, kk], l1[head, kk]
            cont = np.where((nl1 == line_t) & (line_t >= 0), nxt2, nxt1)
            val = np.where(fin_head, w_h, w_h + cont)
            val = np.where(ok, val, -np.inf)
            if not np.any(np.isfinite(val)):
                continue
            col1 = np.full(n, -np.inf)
            np.maximum.at(col1, tail, val)
            # first line of the best continuation, and the best with another first line
            is_best = np.isfinite(val) & (val >= col1[tail])
            lbest = np.full(n, -2, dtype=np.int64)
            lbest[tail[is_best]] = np.where(fin_head[is_best], -1, line_h[is_best])
            other = np.where((np.where(fin_head, -1, line_h) != lbest[tail]), val, -np.inf)
            col2 = np.full(n, -np.inf)
            np.maximum.at(col2, tail, other)
            g1[:, k], g2[:, k], l1[:, k] = col1, col2, lbest
        return g1

    def _knapsack_bound(self, adm: NDArray[Any], cust: NDArray[Any]
                        ) -> tuple[NDArray[Any], NDArray[Any]]:
        """Fractional-knapsack bound on the objective still collectable after time tau.

        Every line flown after ``tau`` costs at least its cheapest service plus cheapest
        entering arc, and all of it fits between ``tau`` and the latest finish close; the
        LP of that knapsack over the lines still open is computed on a time grid (rounded
        down: more capacity and more lines, so the bound stays valid).
        """
        inst = self.inst
        n_l = self.n_lines
        if n_l == 0:
            return np.array([inst.start_time]), np.zeros(1)
        enter = np.where(adm, inst.travel, np.inf).min(axis=0)
        cost = np.full(n_l, np.inf)
        np.minimum.at(cost, self.line[cust], inst.service[cust] + enter[cust])
        weight = self.line_weight
        end = max(inst.finish_close(f) for f in inst.finish)
        grid = np.linspace(inst.start_time, end, 2001)
        order = np.argsort(-(weight / np.maximum(cost, 1e-12)), kind="stable")
        w_o, c_o, close_o = weight[order], cost[order], self.line_close[order]
        out = np.empty(len(grid))
        for k, tk in enumerate(grid):
            keep = close_o >= tk - TIME_TOL
            cw, cc = w_o[keep], c_o[keep]
            cap = end - tk
            csum = np.cumsum(cc)
            full = np.searchsorted(csum, cap + 1e-12, side="right")
            val = float(cw[:full].sum())
            if full < len(cc) and cc[full] > 0:
                val += cw[full] * (cap - (csum[full - 1] if full else 0.0)) / cc[full]
            out[k] = val
        return grid, out

    def _length_to_finish(self, adm: NDArray[Any]) -> NDArray[Any]:
        """Least remaining path length (5.10) from each vertex after its service."""
        inst = self.inst
        w = np.where(adm, inst.travel + np.where(self.is_fin, 0.0, inst.service)[None, :],
                     np.inf)
        d = np.full(inst.n, np.inf)
        d[self.is_fin] = 0.0
        for _ in range(inst.n):
            nd = np.minimum(d, np.min(w + d[None, :], axis=1))
            if np.array_equal(nd, d):
                break
            d = nd
        return d

    def completion_bound(self, v: NDArray[Any], tau: NDArray[Any],
                         flown: tuple[NDArray[Any], NDArray[Any]] | None = None) -> NDArray[Any]:
        """Upper bound on the objective (5.11) still collectable after serving ``v`` from ``tau``.

        The service at customers ``v`` starts at times ``tau`` (``v`` excluded). The bound is
        the minimum of the completion bound ``G``, the once-per-open-line bound and the
        knapsack bound.

        ``flown``: the close times and weights of critical lines the routes have flown
        already (not collectable again while still open).
        """
        v = np.asarray(v, dtype=np.int64)
        tau = np.asarray(tau, dtype=float)
        u_el = self._suffix[np.searchsorted(self._close_sorted, tau - TIME_TOL)] \
            - self.line_weight[self.line[v]]
        if flown is not None:
            closes, weights = flown
            open_bits = closes[None, :] >= tau[:, None] - TIME_TOL
            u_el = u_el - (open_bits * weights[None, :]).sum(axis=1)
        u_kn = self._knap[np.clip(np.searchsorted(self._knap_grid, tau, side="right") - 1, 0,
                                  len(self._knap) - 1)]
        out: NDArray[Any] = np.minimum(np.minimum(self.bound_g(v, tau), u_el), u_kn)
        return out

    def bound_g(self, v: NDArray[Any], tau: NDArray[Any]) -> NDArray[Any]:
        """The completion bound ``G`` at customers ``v`` and times ``tau`` (inf if none)."""
        if self.G is None:
            return np.full(len(v), np.inf)
        k = np.floor((tau - self.t0) / self.step + 1e-9).astype(np.int64)
        k = np.clip(k, 0, self.G.shape[1] - 1)
        out: NDArray[Any] = self.G[v, k]
        return out

    def open_bound(self, v: NDArray[np.int64], tau: NDArray[Any], rho: NDArray[Any]) -> float:
        """Upper bound on (5.11) over the routes extending labels ``(v, tau, rho)``."""
        k = np.clip(np.searchsorted(self._knap_grid, tau, side="right") - 1, 0,
                    len(self._knap) - 1)
        rest = self._knap[k]
        cust = v != 0  # the completion bound G is not computed for the start
        rest[cust] = np.minimum(rest[cust], self.bound_g(v[cust], tau[cust]))
        return float(np.max(rho + rest))


@dataclass(frozen=True)
class _Critical:
    """The critical lines ``Theta`` of one pass as the bits of a label's mask."""

    bit: NDArray[np.int64]  # bit of each vertex's line, -1 if the line is not critical
    close: NDArray[np.float64]  # latest close of each bit's line
    weight: NDArray[np.float64]  # best weight of each bit's line
    still_open: Callable[[float], int]  # bits of the lines still open at a time


def _critical(graph: LabellingGraph, theta: set[int]) -> _Critical:
    n = graph.inst.n
    bit = np.full(n, -1, dtype=np.int64)
    crit = {ln: k for k, ln in enumerate(sorted(theta))}
    for v in range(n):
        if int(graph.line[v]) in crit:
            bit[v] = crit[int(graph.line[v])]
    # open_after[k]: bits of the critical lines still open at any time >= closes[k-1]
    crit_lines = sorted(crit, key=lambda ln: graph.line_close[ln])
    closes = [float(graph.line_close[ln]) for ln in crit_lines]
    open_after = [0] * (len(crit_lines) + 1)
    for k in range(len(crit_lines) - 1, -1, -1):
        open_after[k] = open_after[k + 1] | (1 << crit[crit_lines[k]])

    def still_open(tau: float) -> int:
        return open_after[bisect_left(closes, tau - TIME_TOL)]

    bit_close = np.zeros(len(crit))
    bit_weight = np.zeros(len(crit))
    for line_id, kb in crit.items():
        bit_close[kb] = graph.line_close[line_id]
        bit_weight[kb] = graph.line_weight[line_id]
    return _Critical(bit, bit_close, bit_weight, still_open)


@dataclass(frozen=True)
class _Goal:
    """What one pass optimises; internally always maximise ``sign * value``."""

    mode: str  # "reward", "length" or "idle"
    maximize: bool
    sign: float
    tol_obj: float  # values of (5.11) closer than this are equal
    target: float  # the fixed (5.11) value (length and idle passes)
    len_cap: float  # the fixed length plus its tolerance (idle pass)
    step: float  # the least improvement of (5.11) worth a label (reward pass)


class _Labels:
    """The labels of one pass as parallel lists; label 0 is the start."""

    def __init__(self, start_time: float) -> None:
        self.v, self.tau, self.rho, self.len = [0], [start_time], [0.0], [0.0]
        self.mask, self.par, self.alive = [0], [-1], [True]

    def path(self, gid: int, f: int) -> list[int]:
        """The route of label ``gid`` completed at finish ``f``."""
        out = [f]
        while gid >= 0:
            out.append(self.v[gid])
            gid = self.par[gid]
        return out[::-1]

    def lines_repeat(self, gid: int, line: NDArray[np.int64]) -> bool:
        """True iff the path of label ``gid`` flies a line twice."""
        seen = set()
        while gid >= 0:
            ln = int(line[self.v[gid]])
            if ln >= 0:
                if ln in seen:
                    return True
                seen.add(ln)
            gid = self.par[gid]
        return False


class DssrEngine:
    """Labelling DP engine implementing the phase protocol of :mod:`.base`."""

    exact = True

    def __init__(self, inst: OPTWInstance, req: SolveRequest) -> None:
        self.inst, self.req = inst, req
        self.graph = LabellingGraph(inst, getattr(req, "deadline", None))
        self.ro = self.graph.ro
        self.positive = self.graph.positive
        self.incumbent: list[int] | None = None
        self.fixed_obj: float | None = None
        self.fixed_len: float | None = None
        init = req.options.get("dssr_init", DSSR_OPTIONS["dssr_init"].default)
        self.theta: set[int] = set(range(self.graph.n_lines)) if init == "all" else set()

    @property
    def G(self) -> NDArray[Any] | None:
        """The completion bound ``G[v, k]`` (None if not computed)."""
        return self.graph.G

    def completion_bound(self, v: NDArray[Any], tau: NDArray[Any]) -> NDArray[Any]:
        """:meth:`LabellingGraph.completion_bound` of this engine's instance."""
        return self.graph.completion_bound(v, tau)

    # ----------------------------------------------------------- labelling
    def _goal(self, mode: str) -> _Goal:
        maximize = mode == "reward"
        tol_obj = self._obj_tol()
        len_cap = math.inf
        if mode == "idle" and self.fixed_len is not None:
            len_cap = self.fixed_len + LENGTH_FIX_RTOL * max(1.0, self.fixed_len) + 1e-7
        return _Goal(mode, maximize, 1.0 if maximize else -1.0, tol_obj,
                     -math.inf if maximize else float(self.fixed_obj),  # type: ignore[arg-type]
                     len_cap, 1.0 if self.ro.integral else tol_obj)

    def _label(self, mode: str, deadline: float) -> _Run:
        """One labelling pass with the current critical set ``self.theta``.

        ``mode``: ``"reward"`` maximises (5.11); ``"length"`` minimises (5.10) subject to
        the fixed (5.11) value; ``"idle"`` minimises the finish time subject to both.
        """
        g, inst = self.graph, self.inst
        s, t, o, c = inst.service, inst.travel, g.o, g.c
        weight, succ, is_fin, len_lb = g.weight, g.succ, g.is_fin, g.len_lb
        crit = _critical(g, self.theta)
        bit, still_open = crit.bit, crit.still_open
        goal = self._goal(mode)
        maximize, target, tol_obj = goal.maximize, goal.target, goal.tol_obj
        inc = self._value(self.incumbent, mode) if self.incumbent is not None else None
        best: list[Any] = [-math.inf, None, goal.sign * inc if inc is not None else -math.inf,
                list(self.incumbent) if self.incumbent is not None else None]
        lab = _Labels(inst.start_time)
        L_v, L_tau, L_rho, L_len, L_mask, L_par, L_alive = (lab.v, lab.tau, lab.rho, lab.len,
                                                            lab.mask, lab.par, lab.alive)
        stores = [LabelStore() for _ in range(inst.n)]
        heap = [(inst.start_time, 0)]
        while heap:
            if time.monotonic() > deadline:  # ~50 ns, against the ~30 us of a pop
                if maximize:  # every better route extends a label still in the heap
                    best[0] = max(best[0], self._open_bound(heap, lab))
                return self._run(False, best, goal, len(L_v))
            tau, gid = heapq.heappop(heap)
            if not L_alive[gid]:
                continue
            v, rho, ln, mask = L_v[gid], L_rho[gid], L_len[gid], L_mask[gid]
            heads = succ[v]
            if heads.size == 0:
                continue
            arr = np.maximum(tau + s[v] + t[v, heads], o[heads])
            ok = arr <= c[heads] + TIME_TOL
            b = bit[heads]
            if mask:  # python-int bitset: any number of critical lines
                ok &= np.fromiter(((mask >> int(x)) & 1 == 0 if x >= 0 else True for x in b),
                                  dtype=bool, count=len(b))
            fin_h = is_fin[heads]
            done = np.flatnonzero(ok & fin_h)
            if done.size:
                self._complete(best, goal, lab, gid, heads[done], arr[done], t[v])
            idx = np.flatnonzero(ok & ~fin_h)
            if idx.size == 0:
                continue
            h, a = heads[idx], arr[idx]
            new_rho = rho + weight[h]
            new_len = ln + t[v, h] + s[h]
            flown = None
            if mask:  # lines still open at a, flown already: not collectable again
                bits = [k for k in range(mask.bit_length()) if (mask >> k) & 1]
                flown = (crit.close[bits], crit.weight[bits])
            ub = new_rho + g.completion_bound(h, a, flown)
            if maximize:
                keep = ub >= best[2] + goal.step - 1e-9
            else:
                keep = ub >= target - tol_obj
                lb_len = new_len + len_lb[h]
                if mode == "length":
                    keep &= lb_len <= -best[2] + 1e-9
                else:
                    keep &= (lb_len <= goal.len_cap) & (a <= -best[2] + 1e-9)
            for kn in np.flatnonzero(keep).tolist():
                w = int(h[kn])
                tw_, rw, lw = float(a[kn]), float(new_rho[kn]), float(new_len[kn])
                mw = mask | (1 << int(bit[w])) if bit[w] >= 0 else mask
                if mw:
                    mw &= still_open(tw_)  # closed lines cannot be flown again: forget them
                store = stores[w]
                if store.dominated(tw_, rw, lw, mw, still_open):
                    continue
                nid = len(L_v)
                L_v.append(w)
                L_tau.append(tw_)
                L_rho.append(rw)
                L_len.append(lw)
                L_mask.append(mw)
                L_par.append(gid)
                L_alive.append(True)
                for e in store.insert(tw_, rw, lw, mw, nid, still_open):
                    L_alive[e] = False
                heapq.heappush(heap, (tw_, nid))
        return self._run(True, best, goal, len(L_v))

    def _complete(self, best: list[Any], goal: _Goal, lab: _Labels, gid: int,
                  fins: NDArray[np.int64], arr: NDArray[Any], t_v: NDArray[Any]) -> None:
        """Complete label ``gid`` at the finishes ``fins`` (service starts ``arr``).

        Updates ``best = [relaxed value, its route, elementary value, its route]``.
        """
        rho, ln = lab.rho[gid], lab.len[gid]
        for kf in range(len(fins)):
            f = int(fins[kf])
            obj = rho - self.graph.penalty[f]
            if not goal.maximize and obj < goal.target - goal.tol_obj:
                continue
            total_len = ln + t_v[f]
            if total_len > goal.len_cap:
                continue
            val = obj if goal.maximize else -(total_len if goal.mode == "length"
                                              else float(arr[kf]))
            if val > best[0] + 1e-12:
                best[0], best[1] = val, lab.path(gid, f)
            if val > best[2] + 1e-12 and not lab.lines_repeat(gid, self.graph.line):
                best[2], best[3] = val, lab.path(gid, f)

    @staticmethod
    def _run(completed: bool, best: list[Any], goal: _Goal, n_labels: int) -> _Run:
        return _Run(completed, best[1], goal.sign * best[0], best[3], goal.sign * best[2],
                    n_labels)

    def _open_bound(self, heap: list[tuple[float, int]], lab: _Labels) -> float:
        """Upper bound on (5.11) over the routes extending the unprocessed labels."""
        ids = [gid for _, gid in heap if lab.alive[gid]]
        if not ids:
            return -math.inf
        return self.graph.open_bound(np.array([lab.v[g] for g in ids], dtype=np.int64),
                                     np.array([lab.tau[g] for g in ids]),
                                     np.array([lab.rho[g] for g in ids]))

    def _obj_tol(self) -> float:
        """Tolerance below which two values of (5.11) are equal."""
        return 0.5 if self.ro.integral else 1e-9 * max(1.0, float(self.graph.weight.sum()))

    def _value(self, route: Sequence[int] | None, mode: str) -> float | None:
        if route is None:
            return None
        ev = evaluate_route(self.inst, route)
        if not ev.feasible:
            return None
        if mode == "reward":
            return self._objective(route)
        return ev.length if mode == "length" else ev.finish_time

    def _repeated_lines(self, route: Sequence[int]) -> set[int]:
        line = self.graph.line
        lines = [int(line[v]) for v in route if line[v] >= 0]
        return {ln for ln in lines if lines.count(ln) > 1}

    def _objective(self, route: Sequence[int]) -> float:
        g = self.graph
        return float(g.weight[list(route[1:-1])].sum() - g.penalty[route[-1]])

    # ---------------------------------------------------------- protocol
    def hint(self, route: Sequence[int]) -> None:
        """Take ``route`` as incumbent if it is feasible and at least as good."""
        if evaluate_route(self.inst, route).feasible:
            if self.fixed_obj is None:
                if self.incumbent is None or self._objective(route) > self._objective(
                        self.incumbent):
                    self.incumbent = list(route)
            elif self._objective(route) >= self.fixed_obj - self._obj_tol():
                self.incumbent = list(route)

    def run(self, phase: str, time_limit_s: float) -> EngineResult:
        deadline = time.monotonic() + time_limit_s
        if not self.positive:
            return EngineResult("error", math.nan, math.nan, None,
                                "the labelling DP needs positive arc durations between customers")
        if phase != "reward" and self.fixed_obj is None:
            return EngineResult("error", math.nan, math.nan, None, "reward phase not fixed")
        maximize = phase == "reward"
        bound = math.inf if maximize else -math.inf
        while True:
            run = self._label(phase, deadline)
            self.req.notify(event="dssr-iteration", phase=phase, critical=len(self.theta),
                            labels=run.n_labels, relaxed=run.best_value,
                            incumbent=run.best_elementary_value)
            if run.best_elementary is not None:
                self.incumbent = run.best_elementary
            if not run.completed:
                if maximize and self.incumbent is not None:
                    bound = min(bound, max(run.best_value, run.best_elementary_value))
                return EngineResult("time-limit", self._val_or_nan(phase), bound, self.incumbent)
            if self.incumbent is None:
                return EngineResult("infeasible", math.nan, -math.inf, None)
            inc = run.best_elementary_value
            relaxed = run.best_value if run.best_route is not None else inc
            bound = max(inc, relaxed) if maximize else min(inc, relaxed)
            improves = relaxed > inc + 1e-9 if maximize else relaxed < inc - 1e-9
            if not improves:
                return EngineResult("optimal", inc, inc, self.incumbent)
            rep = self._repeated_lines(run.best_route)  # type: ignore[arg-type]
            if not rep:  # pragma: no cover - an elementary best route is the incumbent
                return EngineResult("error", inc, bound, self.incumbent,
                                    "relaxed optimum is elementary but not the incumbent")
            self.theta |= rep

    def _val_or_nan(self, phase: str) -> float:
        val = self._value(self.incumbent, phase)
        return math.nan if val is None else val

    def fix(self, phase: str, value: float) -> None:
        if phase == "reward":
            self.fixed_obj = value
        elif phase == "length":
            self.fixed_len = value

    def reward_bound(self, objective_bound: float) -> float:
        return self.ro.reward_bound(objective_bound)
