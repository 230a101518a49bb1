"""Iterated local search for the OPTW.

After Vansteenwegen, Souffriau, Vanden Berghe & Van Oudheusden, "Iterated local search for the
team orienteering problem with time windows", C&OR 2009.

Insertion step: insert the unvisited customer with the largest ``R_k^2 / shift`` at its
cheapest feasible position (``shift`` = extra time the insertion causes, feasibility by
the ``wait`` / ``max_shift`` bookkeeping, vectorised over all candidates and positions).
Shake: remove ``S`` consecutive customers from position ``P``; ``P += S``, ``S += 1``
(both wrap). The windows used are the propagated ones of
:meth:`~aheadcover.optw.instance.OPTWInstance.tightened_windows`, which every feasible
route satisfies anyway, so they only prune. Routes are compared by
``(reward, -finish penalty rank, -length)``.

Used on its own (``backend="heuristic", formulation="ils"``), as the warm start of the
exact backends, and inside the hybrid search of :mod:`._hybrid` (the default ``"lns"``
heuristic). The bottom of the solver algorithms: it imports no other solver module.
"""

from __future__ import annotations

import itertools
import math
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.optw.instance import TIME_TOL, OPTWInstance

__all__ = ["InsertionSearch", "iterated_local_search"]


class InsertionSearch:
    """Data of one instance prepared for fast insertion evaluation."""

    def __init__(self, inst: OPTWInstance) -> None:
        tw = inst.tightened_windows()
        self.inst = inst
        self.o = tw.open
        self.c = tw.close.copy()  # finishes already closed by finish_close
        self.s = inst.service
        self.t = np.where(np.isfinite(inst.travel), inst.travel, 1e18)
        self.r = inst.reward
        self.pair = inst.pair
        cust = inst.customers
        self.cand = cust[tw.alive[cust] & (inst.reward[cust] > 0)]
        self.r2 = self.r**2

    def schedule(self, route: list[int]) -> tuple[NDArray[Any], NDArray[Any]]:
        """Earliest service starts and arrivals along ``route``."""
        m = len(route)
        st = np.empty(m)
        arr = np.empty(m)
        st[0] = arr[0] = self.inst.start_time
        s, t, o = self.s, self.t, self.o
        for k in range(1, m):
            a, b = route[k - 1], route[k]
            arr[k] = st[k - 1] + s[a] + t[a, b]
            st[k] = arr[k] if arr[k] > o[b] else o[b]
        return st, arr

    def feasible(self, route: list[int]) -> bool:
        st, _ = self.schedule(route)
        return bool(np.all(st <= self.c[route] + TIME_TOL))

    def candidates(self, route: list[int], ignore_line: int = -2) -> NDArray[np.int64]:
        """Unvisited live customers whose line is not flown (``ignore_line`` excepted)."""
        used = set(route)
        lines = {int(self.pair[v]) for v in route if self.pair[v] >= 0} - {ignore_line}
        return np.array([k for k in self.cand if k not in used and int(self.pair[k]) not in lines],
                        dtype=np.int64)

    def insertions(self, route: list[int], cand: NDArray[np.int64]) -> tuple[NDArray[Any], NDArray[Any]]:
        """Feasibility ``ok[p, j]`` and time ``shift[p, j]`` of inserting ``cand[j]`` after ``p``.

        ``p`` is a route position; wait / max_shift bookkeeping, all pairs at once.
        """
        s, t, o, c = self.s, self.t, self.o, self.c
        st, arr = self.schedule(route)
        wait = st - arr
        m = len(route)
        ra = np.asarray(route)
        ms = np.empty(m)
        ms[-1] = c[ra[-1]] - st[-1]
        for k in range(m - 2, 0, -1):
            ms[k] = min(c[ra[k]] - st[k], wait[k + 1] + ms[k + 1])
        a, b = ra[:-1], ra[1:]
        t_ak = t[np.ix_(a, cand)]
        arr_k = (st[:-1] + s[a])[:, None] + t_ak
        u_k = np.maximum(arr_k, o[cand][None, :])
        ok = u_k <= c[cand][None, :] + TIME_TOL
        shift = t_ak + (u_k - arr_k) + s[cand][None, :] + t[np.ix_(cand, b)].T \
            - t[a, b][:, None]
        ok &= shift <= (wait[1:] + ms[1:])[:, None] + TIME_TOL
        return ok, shift

    def insert_all(self, route: list[int], noise: NDArray[Any] | None = None,
                   end: float = math.inf) -> list[int]:
        """Insertion step repeated until no customer fits (a local optimum) or time ``end``.

        ``end`` is a :func:`time.monotonic` time; every step keeps the route feasible.
        """
        while time.monotonic() < end:
            cand = self.candidates(route)
            if cand.size == 0:
                return route
            ok, shift = self.insertions(route, cand)
            if not ok.any():
                return route
            gain = self.r2[cand] if noise is None else self.r2[cand] * noise[cand]
            ratio = np.where(ok, gain[None, :] / np.maximum(shift, 1e-9), -np.inf)
            p, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            route = [*route[: p + 1], int(cand[j]), *route[p + 1:]]
        return route

    def swap_improve(self, route: list[int], end: float = math.inf) -> list[int]:
        """Replace one visited customer by an unvisited one of larger reward while possible.

        Best gain first, re-inserting greedily after each replacement; stops at the
        :func:`time.monotonic` time ``end`` (with the best route so far).
        """
        improved = True
        while improved and time.monotonic() < end:
            improved = False
            best: tuple[float, list[int] | None] = (0.0, None)
            for i in range(1, len(route) - 1):
                if time.monotonic() >= end:
                    break
                k = route[i]
                rest = route[:i] + route[i + 1:]
                cand = self.candidates(rest, ignore_line=int(self.pair[k]))
                cand = cand[self.r[cand] > self.r[k]]
                if cand.size == 0:
                    continue
                ok, shift = self.insertions(rest, cand)
                feas = ok.any(axis=0)
                if not feas.any():
                    continue
                gains = np.where(feas, self.r[cand] - self.r[k], -np.inf)
                j = int(np.argmax(gains))
                if gains[j] > best[0]:
                    p = int(np.argmin(np.where(ok[:, j], shift[:, j], np.inf)))
                    best = (float(gains[j]), [*rest[: p + 1], int(cand[j]), *rest[p + 1:]])
            if best[1] is not None:
                route = self.insert_all(best[1], end=end)
                improved = True
        return route

    def key(self, route: list[int]) -> tuple[float, int, float]:
        inst = self.inst
        length = sum(self.t[a, b] for a, b in itertools.pairwise(route)) \
            + float(self.s[route[1:-1]].sum())
        return (float(self.r[route].sum()), -inst.finish_rank(route[-1]), -length)


def iterated_local_search(inst: OPTWInstance, time_limit_s: float = 1.0, seed: int = 0,
                          max_no_improve: int = 150, deadline: float | None = None,
                          hard_deadline: float | None = None) -> tuple[int, ...] | None:
    """Best route found by ILS within the time limit, or None if no route is feasible.

    Parameters
    ----------
    inst : OPTWInstance
    time_limit_s : float
        Wall-clock limit [s] (all finishes together).
    seed : int
        Seeds the choice among equally good shakes (``numpy.random.default_rng``).
    max_no_improve : int
        Stop after this many shakes without improvement (150 in Vansteenwegen et al.).
    deadline : float, optional
        Absolute :func:`time.monotonic` deadline overriding ``time_limit_s``.
    hard_deadline : float, optional
        When the greedy construction and the swap search stop, even unfinished (default: the
        deadline; a warm start gives the whole solve's, so that its short shaking budget does
        not cut the first route short).
    """
    end = deadline if deadline is not None else time.monotonic() + time_limit_s
    hard = end if hard_deadline is None else max(end, hard_deadline)
    srch = InsertionSearch(inst)
    rng = np.random.default_rng(seed)
    best: list[int] | None = None
    finishes = [f for f in inst.finish_order if srch.feasible([0, f])]
    for idx, f in enumerate(finishes):
        share = (end - time.monotonic()) / (len(finishes) - idx)
        f_end = time.monotonic() + max(0.0, share)
        cur = srch.swap_improve(srch.insert_all([0, f], end=hard), hard)
        local_best = cur
        size, pos, no_imp = 1, 1, 0
        while no_imp < max_no_improve and time.monotonic() < f_end:
            n_cust = len(cur) - 2
            if n_cust == 0:
                cur = srch.insert_all(cur, rng.uniform(0.5, 1.5, inst.n), f_end)
                no_imp += 1
                continue
            # shake: remove `size` consecutive customers starting at `pos` (wrapping)
            drop = {1 + (pos - 1 + k) % n_cust for k in range(min(size, n_cust))}
            cur = [v for k, v in enumerate(cur) if k not in drop]
            pos += size
            size += 1
            if pos > max(1, n_cust):
                pos = 1 + (pos - 1) % max(1, n_cust)
            if size > max(2, (len(srch.cand) + 2) // 3):
                size = 1
            noise = rng.uniform(0.7, 1.3, inst.n) if rng.random() < 0.3 else None
            cur = srch.insert_all(cur, noise, f_end)
            if no_imp % 10 == 9:
                cur = srch.swap_improve(cur, hard)
            if srch.key(cur) > srch.key(local_best):
                local_best, size, no_imp = cur, 1, 0
            else:
                no_imp += 1
            if no_imp % 50 == 49:
                cur = local_best  # restart the shakes from the best route
        local_best = srch.swap_improve(local_best, hard)
        if best is None or srch.key(local_best) > srch.key(best):
            best = local_best
    return None if best is None else tuple(best)
