"""Independent feasibility check and evaluation of an OPTW route.

Every solver result passes through :func:`evaluate_route` before it is returned. The
checker re-derives everything from the instance data in plain floating point; it shares
no code with the models or the backends.

Semantics (see :mod:`aheadcover.optw.instance`): the service at the start begins at
``start_time``; the service at the next vertex begins at
``max(arrival, open)`` (earliest start, waiting allowed) and must begin no later than its
close time; the finish time must not exceed ``min(close_f, t_max)`` ((5.3), (5.13)).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.optw.instance import TIME_TOL, OPTWInstance

__all__ = ["RouteEvaluation", "check_route", "evaluate_route"]


@dataclass(frozen=True)
class RouteEvaluation:
    """A route evaluated on an instance.

    Attributes
    ----------
    route : tuple of int
        Vertex indices, start first, a finish last.
    arrival, start : ndarray, shape (len(route),)
        Arrival time and service start time at each vertex of the route [s].
    reward : float
        Collected reward, the objective (5.1).
    length : float
        Path length (5.10): travel times plus the service times of the customers [s].
    finish_time : float
        Service start at the finish vertex, ``u_{N+1}`` [s].
    violations : tuple of str
        Empty iff the route is feasible.
    """

    route: tuple[int, ...]
    arrival: NDArray[np.float64]
    start: NDArray[np.float64]
    reward: float
    length: float
    finish_time: float
    violations: tuple[str, ...]

    @property
    def feasible(self) -> bool:
        """True iff no constraint is violated."""
        return not self.violations


def _structure_violations(inst: OPTWInstance, r: list[int], finishes: set[int]) -> list[str]:
    """What is wrong with the vertex sequence itself: its ends, repeats and sweep lines."""
    viol: list[str] = []
    if r[0] != 0:
        viol.append(f"route starts at {r[0]}, not at the start vertex 0")
    if r[-1] not in finishes:
        viol.append(f"route ends at {r[-1]}, which is not a finish vertex")
    for k, v in enumerate(r[1:-1], start=1):
        if v == 0 or v in finishes:
            viol.append(f"position {k}: start/finish vertex {v} inside the route")
    seen: dict[int, int] = {}
    for k, v in enumerate(r):
        if v in seen:
            viol.append(f"vertex {v} visited twice (positions {seen[v]} and {k})")
        seen.setdefault(v, k)
    lines: dict[int, int] = {}
    for v in r:
        p = int(inst.pair[v])
        if p >= 0:
            if p in lines and lines[p] != v:
                viol.append(f"line {p} flown twice (vertices {lines[p]} and {v})")
            lines.setdefault(p, v)

    return viol


def _schedule(inst: OPTWInstance, r: list[int], finishes: set[int], given: np.ndarray | None,
              tol: float, viol: list[str]) -> tuple[np.ndarray, np.ndarray, float]:
    """Arrival and service-start times along ``r`` and its travel + service length [s].

    ``given`` start times are checked instead of the earliest-start schedule; every violated
    time constraint is appended to ``viol``.
    """
    m = len(r)
    arrival = np.empty(m)
    start = np.empty(m)
    arrival[0] = inst.start_time
    start[0] = inst.start_time
    if given is not None and abs(given[0] - inst.start_time) > tol:
        viol.append(f"start time {given[0]} differs from the instance start {inst.start_time}")
    length = 0.0
    for k in range(1, m):
        a, b = r[k - 1], r[k]
        t = float(inst.travel[a, b])
        if not math.isfinite(t):
            viol.append(f"no edge {a} -> {b}")
            t = 0.0
        length += t
        if k < m - 1 or b not in finishes:
            length += float(inst.service[b])
        arrival[k] = start[k - 1] + float(inst.service[a]) + t
        earliest = max(arrival[k], float(inst.open[b]))
        if given is None:
            start[k] = earliest
        else:
            start[k] = given[k]
            if given[k] < earliest - tol:
                viol.append(f"vertex {b}: service starts at {given[k]:.6g} before "
                            f"max(arrival, open) = {earliest:.6g}")
        if b in finishes and k == m - 1:
            limit = inst.finish_close(b)
            if start[k] > limit + tol:
                viol.append(f"finish {b} reached at {start[k]:.6g} > latest finish "
                            f"{limit:.6g} (close {inst.close[b]:.6g}, T_max {inst.t_max:.6g})")
        elif start[k] > float(inst.close[b]) + tol:
            viol.append(f"vertex {b}: service starts at {start[k]:.6g} after close "
                        f"{inst.close[b]:.6g}")
    return arrival, start, length


def evaluate_route(inst: OPTWInstance, route: Sequence[int],
                   start_times: ArrayLike | None = None,
                   tol: float = TIME_TOL) -> RouteEvaluation:
    """Evaluate ``route`` on ``inst`` and list every violated constraint.

    Parameters
    ----------
    inst : OPTWInstance
    route : sequence of int
        Vertex indices; must start at 0 and end at a finish vertex.
    start_times : array_like, optional
        Service start times to check instead of the earliest-start schedule. They must
        respect the windows and ``start[k] >= start[k-1] + s + t``.
    tol : float
        Absolute tolerance [s] on every time comparison.

    Returns
    -------
    RouteEvaluation
    """
    r = [int(v) for v in route]
    n = inst.n
    empty = np.zeros(0)
    if len(r) < 2:
        return RouteEvaluation(tuple(r), empty, empty, 0.0, 0.0, math.nan,
                               ("a route needs at least the start and a finish",))
    bad = [v for v in r if not 0 <= v < n]
    if bad:
        return RouteEvaluation(tuple(r), empty, empty, 0.0, 0.0, math.nan,
                               (f"vertex {bad[0]} does not exist (n = {n})",))
    finishes = set(inst.finish)
    viol = _structure_violations(inst, r, finishes)
    given = None if start_times is None else np.asarray(start_times, dtype=float)
    if given is not None and given.shape != (len(r),):
        viol.append(f"start_times has shape {given.shape}, expected ({len(r)},)")
        given = None
    arrival, start, length = _schedule(inst, r, finishes, given, tol, viol)
    reward = float(sum(inst.reward[v] for v in set(r)))
    return RouteEvaluation(tuple(r), arrival, start, reward, length, float(start[-1]),
                           tuple(viol))


def check_route(inst: OPTWInstance, route: Sequence[int],
                start_times: ArrayLike | None = None, tol: float = TIME_TOL) -> list[str]:
    """Return the list of violated constraints of ``route`` (empty iff feasible).

    Checks: starts at 0 and ends at a finish; no repeated vertex; one direction per
    sweep line (5.6); edges exist; time windows with waiting (5.7)–(5.8); the finish by
    ``min(close_f, T_max)`` ((5.3), (5.13)).
    """
    return list(evaluate_route(inst, route, start_times, tol).violations)
