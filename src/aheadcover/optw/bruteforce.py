"""Exhaustive enumeration of all feasible routes (reference for tests; small instances).

The optimum is lexicographic, matching the hierarchical phases of 5.3.3–5.3.4: maximise
the reward (5.1), then prefer the finish with the smaller penalty ``P_f`` (5.11), then
minimise the path length (5.10), then the finish time ``u_{N+1}`` (idle-time phase).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

from aheadcover.errors import ParameterError
from aheadcover.optw.formulation import LENGTH_FIX_RTOL
from aheadcover.optw.instance import TIME_TOL, OPTWInstance

__all__ = ["BruteForceResult", "brute_force", "enumerate_routes"]


@dataclass(frozen=True)
class BruteForceResult:
    """The lexicographic optimum and the number of feasible routes enumerated."""

    route: tuple[int, ...]
    reward: float
    finish_rank: int
    length: float
    finish_time: float
    n_routes: int

    @property
    def key(self) -> tuple[float, int, float, float]:
        """The comparison key ``(reward, rank, length, finish_time)``."""
        return (self.reward, self.finish_rank, self.length, self.finish_time)


def enumerate_routes(inst: OPTWInstance,
                     max_customers: int = 10) -> Iterator[tuple[tuple[int, ...], float, float,
                                                                float]]:
    """Yield every feasible route as ``(route, reward, length, finish_time)``.

    Depth-first over ordered customer sequences with earliest service starts; a sequence
    is extended only while it stays feasible (feasibility is prefix-closed).
    """
    cust = [int(k) for k in inst.customers]
    if len(cust) > max_customers:
        raise ParameterError(f"brute force is limited to {max_customers} customers, "
                             f"got {len(cust)}")
    o, c, s, t, pair, r = (inst.open, inst.close, inst.service, inst.travel, inst.pair,
                           inst.reward)
    finishes = [(f, inst.finish_close(f)) for f in inst.finish]
    route = [0]
    used_lines: set[int] = set()

    def rec(u_last: float, reward: float, length: float) -> Iterator[tuple[tuple[int, ...],
                                                                            float, float,
                                                                            float]]:
        last = route[-1]
        dep = u_last + s[last]
        for f, limit in finishes:
            tf = t[last, f]
            if math.isfinite(tf):
                uf = max(dep + tf, o[f])
                if uf <= limit + TIME_TOL:
                    yield (*route, f), reward, length + tf, uf
        for k in cust:
            if k in route or (pair[k] >= 0 and pair[k] in used_lines):
                continue
            tk = t[last, k]
            if not math.isfinite(tk):
                continue
            uk = max(dep + tk, o[k])
            if uk > c[k] + TIME_TOL:
                continue
            route.append(k)
            if pair[k] >= 0:
                used_lines.add(int(pair[k]))
            yield from rec(uk, reward + r[k], length + tk + s[k])
            if pair[k] >= 0:
                used_lines.discard(int(pair[k]))
            route.pop()

    yield from rec(inst.start_time, 0.0, 0.0)


def brute_force(inst: OPTWInstance, max_customers: int = 10) -> BruteForceResult | None:
    """The lexicographic optimum over all feasible routes, or None if there is none.

    Lengths within the tolerance the length phase is fixed with
    (:data:`~aheadcover.optw.formulation.LENGTH_FIX_RTOL`) count as equal, so the
    finish time decides between them exactly as the idle phase does.
    """
    rank = {f: inst.finish_rank(f) for f in inst.finish}
    routes = list(enumerate_routes(inst, max_customers))
    if not routes:
        return None
    top = min((-rw, rank[rt[-1]]) for rt, rw, _, _ in routes)
    cands = [x for x in routes if (-x[1], rank[x[0][-1]]) == top]
    shortest = min(x[2] for x in cands)
    limit = shortest + LENGTH_FIX_RTOL * max(1.0, abs(shortest)) + 1e-7
    route, reward, length, uf = min((x for x in cands if x[2] <= limit),
                                    key=lambda x: (x[3], x[2]))
    return BruteForceResult(route, reward, rank[route[-1]], length, uf, len(routes))
