"""Partitioning of the OPTW graph by close times (thesis section 5.4).

* :func:`cut_is_exact` — Lemma 5.4.1's test (5.15) at a time ``t``, with the extra
  conditions the Divide and Conquer needs to be exact (see below);
* :func:`candidate_cuts` — the list ``(l_j, c_j)`` of 5.4.2 with the marked vertices;
* :func:`min_max_cuts` — the min-max dynamic programme of 5.4.3 with the integer scaling
  ``B'`` of the losses;
* :class:`TimeBudget` — the solve-time split of 5.5 (``∝ |V_sub|^2``, unused time passed on);
* :func:`solve_exact_dnc` and :func:`solve_limited_loss` — the two methods end to end;
* the subgraph statistics of Table 5.1 that every solve returns in :attr:`Solution.info`
  are in :mod:`aheadcover.optw.sizes`.

Cut test. At ``t`` let ``L`` be the start plus the live customers with ``c <= t`` and ``U``
the other live customers. The cut is exact when

1. (5.15) ``o_v >= c_u + s_u + t_uv`` for every ``u in L``, ``v in U`` with an edge
   (the start counts with ``c = start_time``);
2. no sweep line has a vertex in ``L`` and one in ``U`` (else the two independent solves
   could fly both directions of one line);
3. every ``v in U`` has an edge from all of ``L`` or from none (so the dummy start's
   zero-cost arc to ``v`` is right), and every finish is reachable in time from all of
   ``L`` or from none (the literal (5.15) would need ``o_f >= ...`` for the finish, which
   has no open time, so the finish is kept out of (5.15) and handled here).

Windows are first tightened (:meth:`OPTWInstance.tightened_windows`, no feasible route is
lost), which can only help (5.15). See ``docs/thesis-notes.md``, chapter 5 for the loose points.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import ParameterError, check_choice, check_positive
from aheadcover.optw.feasibility import evaluate_route
from aheadcover.optw.formulation import PHASES
from aheadcover.optw.instance import TIME_TOL, OPTWInstance
from aheadcover.optw.sizes import model_sizes, partition_info
from aheadcover.optw.solution import PhaseRecord, Solution
from aheadcover.optw.solve import solve

__all__ = [
    "Cut", "TimeBudget", "candidate_cuts", "cut_is_exact", "min_max_cuts", "solve_exact_dnc",
    "solve_limited_loss",
]

MARKING = ("violators", "close-order")


@dataclass(frozen=True)
class Cut:
    """A potential cut at close time ``time`` (5.4.2 step 2).

    Attributes
    ----------
    time : float
        The unique close time ``t_j``.
    count : int
        ``l_j``: live customers with ``t_{j-1} < c <= t_j``.
    loss : float
        ``c_j``: reward of the marked vertices (``inf`` if no marking makes it exact).
    marked : tuple of int
        Vertices of ``U`` removed temporarily so that the cut is exact.
    """

    time: float
    count: int
    loss: float
    marked: tuple[int, ...]


@dataclass(frozen=True)
class _Windows:
    open: NDArray[np.float64]
    close: NDArray[np.float64]
    alive: NDArray[np.bool_]


def _windows(inst: OPTWInstance, tighten: bool) -> _Windows:
    if tighten:
        tw = inst.tightened_windows()
        return _Windows(tw.open, tw.close, tw.alive)
    o = inst.open.astype(float).copy()
    c = inst.close.astype(float).copy()
    o[0] = c[0] = inst.start_time
    return _Windows(o, c, np.ones(inst.n, dtype=bool))


def _live_customers(inst: OPTWInstance, w: _Windows) -> NDArray[np.int64]:
    cust = inst.customers
    return cust[w.alive[cust]]


def _blocking(inst: OPTWInstance, w: _Windows, t: float,
              removed: set[int] | frozenset[int] = frozenset()) -> tuple[set[int], bool]:
    """Vertices of ``U`` that break the cut at ``t``, and whether a finish breaks it."""
    cust = _live_customers(inst, w)
    lower = _lower(inst, w, t)
    upper = np.array([v for v in cust[w.close[cust] > t] if int(v) not in removed],
                     dtype=np.int64)
    bad: set[int] = set()
    s, tt = inst.service, inst.travel
    c_l = w.close[lower]
    if upper.size:
        t_lu = tt[np.ix_(lower, upper)]
        edge = np.isfinite(t_lu)
        with np.errstate(invalid="ignore"):
            late = w.open[upper][None, :] < (c_l + s[lower])[:, None] + t_lu - TIME_TOL
        viol = (edge & late).any(axis=0)  # (5.15)
        some, every = edge.any(axis=0), edge.all(axis=0)
        viol |= some & ~every  # dummy-start arc ambiguous
        lines_l = {int(p) for p in inst.pair[lower] if p >= 0}
        viol |= np.array([int(inst.pair[v]) in lines_l for v in upper])  # straddling line
        bad = {int(v) for v in upper[viol]}
    finish_bad = False
    for f in inst.finish:
        cl = inst.finish_close(f)
        tf = tt[lower, f]
        with np.errstate(invalid="ignore"):
            reach_late = np.isfinite(tf) & (c_l + s[lower] + tf <= cl + TIME_TOL)
            reach_early = np.isfinite(tf) & (w.open[lower] + s[lower] + tf <= cl + TIME_TOL)
        if not (reach_late.all() or not reach_early.any()):
            finish_bad = True
    return bad, finish_bad


def cut_is_exact(inst: OPTWInstance, t: float, tighten: bool = True) -> bool:
    """Lemma 5.4.1 at time ``t`` ((5.14)–(5.15)) plus the exactness conditions above."""
    bad, finish_bad = _blocking(inst, _windows(inst, tighten), t)
    return not bad and not finish_bad


def _unique_close_times(inst: OPTWInstance, w: _Windows) -> NDArray[np.float64]:
    cust = _live_customers(inst, w)
    return np.unique(w.close[cust])


def candidate_cuts(inst: OPTWInstance, marking: str = "violators",
                   tighten: bool = True) -> list[Cut]:
    """All potential cuts ``(l_j, c_j)`` of the Limited Loss method (5.4.2 step 2).

    Parameters
    ----------
    marking : {"violators", "close-order"}
        ``"violators"`` marks exactly the vertices of ``U`` that break the cut (removing a
        vertex of ``U`` never repairs another, so this is the smallest set).
        ``"close-order"`` is the literal step 2(b): mark the next vertex by close time
        and re-test until the cut is exact.
    tighten : bool
        Use tightened windows.

    Returns
    -------
    list of Cut
        One per unique close time of the live customers, in increasing time. The last
        one is the end of the graph (its ``U`` has no customers).
    """
    check_choice("marking", marking, MARKING)
    w = _windows(inst, tighten)
    cust = _live_customers(inst, w)
    times = _unique_close_times(inst, w)
    cuts = []
    prev = -math.inf
    for t in times:
        count = int(np.count_nonzero((w.close[cust] > prev) & (w.close[cust] <= t)))
        bad, finish_bad = _blocking(inst, w, t)
        if finish_bad:
            cuts.append(Cut(float(t), count, math.inf, ()))
        elif marking == "violators":
            marked = tuple(sorted(bad))
            cuts.append(Cut(float(t), count, float(inst.reward[list(marked)].sum()), marked))
        else:
            upper = cust[w.close[cust] > t]
            upper = upper[np.argsort(w.close[upper], kind="stable")]
            removed: set[int] = set()
            k = 0
            while bad and k < len(upper):
                removed.add(int(upper[k]))
                k += 1
                bad, _ = _blocking(inst, w, t, removed)
            marked = tuple(sorted(removed))
            loss = float(inst.reward[list(marked)].sum()) if not bad else math.inf
            cuts.append(Cut(float(t), count, loss, marked))
        prev = t
    return cuts


def min_max_cuts(counts: Sequence[int], losses: Sequence[float], budget: float,
                 scale: int = 1000) -> tuple[tuple[int, ...], int]:
    """The min-max partition of 5.4.3: choose cuts minimising the largest segment.

    Cuts ``j = 1..n-1`` may be chosen (cut ``n`` is the end of the graph); segment
    lengths are ``l_{i,j} = l_{i+1} + ... + l_j``. The losses are scaled to integers,
    ``c'_j = ceil(c_j / B * B')`` with ``B' = scale`` (conservative: a chosen set never
    exceeds ``B``; with ``B = 0`` only loss-free cuts are allowed). Recursion (each
    chosen cut's loss is charged once, when the segment that ends at it is added)::

        L(0, b) = 0 for b >= 0
        L(j, b) = min_{i<j} max(L(i, b - c'_j), l_{i,j})     (inf if b < c'_j)
        answer  = min_{j<n} max(L(j, B'), l_{j,n})

    Parameters
    ----------
    counts : sequence of int
        ``l_1 .. l_n``.
    losses : sequence of float
        ``c_1 .. c_n`` (``inf`` = cut unusable). ``c_n`` is ignored.
    budget : float
        ``B = rho * R_T`` >= 0.
    scale : int
        ``B'``.

    Returns
    -------
    (tuple of int, int)
        Chosen cut indices (1-based, increasing) and the largest segment length.
    """
    ell = np.asarray(counts, dtype=np.int64)
    loss = np.asarray(losses, dtype=float)
    n = len(ell)
    if n == 0:
        return (), 0
    if len(loss) != n:
        raise ParameterError("counts and losses must have the same length")
    if budget < 0 or not math.isfinite(budget):
        raise ParameterError(f"budget must be finite and >= 0, got {budget}")
    if int(scale) < 1:
        raise ParameterError(f"scale must be >= 1, got {scale}")
    bp = int(scale)
    with np.errstate(divide="ignore", invalid="ignore"):
        if budget > 0:
            cs = np.where(np.isfinite(loss), np.ceil(loss / budget * bp), bp + 1)
        else:
            cs = np.where(loss <= 0, 0, bp + 1)
    cs = np.maximum(cs, 0).astype(np.int64)
    prefix = np.concatenate([[0], np.cumsum(ell)])
    big = np.iinfo(np.int64).max // 4
    L = np.full((n, bp + 1), big, dtype=np.int64)
    arg = np.full((n, bp + 1), -1, dtype=np.int64)
    L[0, :] = 0
    for j in range(1, n):
        cj = int(cs[j - 1])
        if cj > bp:
            continue
        for i in range(j):
            seg = prefix[j] - prefix[i]
            cand = np.maximum(L[i, : bp + 1 - cj], seg)
            cur = L[j, cj:]
            better = cand < cur
            cur[better] = cand[better]
            arg[j, cj:][better] = i
    best, best_j = big, 0
    for j in range(n):
        val = max(int(L[j, bp]), int(prefix[n] - prefix[j]))
        if val < best:
            best, best_j = val, j
    chosen = []
    j, b = best_j, bp
    while j > 0:
        chosen.append(j)
        i = int(arg[j, b])
        b -= int(cs[j - 1])
        j = i
    return tuple(sorted(chosen)), int(best)


class TimeBudget:
    """Solve-time split of 5.5: subgraph ``i`` gets ``T_left * n_i^2 / sum_{k>=i} n_k^2``.

    Time a subgraph does not use is passed on, because ``T_left`` is measured again at
    each :meth:`allot`.
    """

    def __init__(self, sizes: Sequence[int], total_s: float) -> None:
        self.sizes = [max(1, int(x)) for x in sizes]
        self.total_s = check_positive("total_s", total_s)
        self.t0 = time.monotonic()

    def allot(self, i: int, elapsed_s: float | None = None) -> float:
        """Seconds for subgraph ``i`` given ``elapsed_s`` (default: the wall clock)."""
        used = time.monotonic() - self.t0 if elapsed_s is None else elapsed_s
        left = max(0.0, self.total_s - used)
        weights = np.square(np.asarray(self.sizes[i:], dtype=float))
        return left * float(weights[0] / weights.sum())


def _piece_sizes(sol: Solution, sub: OPTWInstance) -> dict[str, int]:
    """Sizes of a solved piece: from its solution's info (set by ``solve``) or computed."""
    info = sol.info
    if info.get("subgraphs") == 1 and info.get("subgraph_vertices") == [sub.n]:
        return {"vertices": sub.n, "variables": int(info["max_subgraph_variables"]),
                "variables_strong": int(info["max_subgraph_variables_strong"])}
    return model_sizes(sub)  # pragma: no cover - solve always fills info


# ------------------------------------------------------------------ pieces
def _piece(inst: OPTWInstance, w: _Windows, members: Sequence[int] | NDArray[np.int64],
           start_row: NDArray[np.float64],
           start_time: float, start_service: float, real_finish: bool,
           finish_row: NDArray[np.float64] | None = None) -> tuple[OPTWInstance, NDArray[np.int64]]:
    """Sub-instance: a start, ``members``, and the real finishes or one dummy finish.

    Returns the instance and the map from its vertices to ``inst``'s (-1 for dummies).
    """
    mem = np.asarray(members, dtype=np.int64)
    k = len(mem)
    fin = np.array(inst.finish if real_finish else (), dtype=np.int64)
    nf = len(fin) if real_finish else 1
    n = 1 + k + nf
    travel = np.full((n, n), np.inf)
    travel[1:1 + k, 1:1 + k] = inst.travel[np.ix_(mem, mem)]
    travel[0, 1:1 + k] = start_row[mem]
    o = np.concatenate([[start_time], w.open[mem], np.zeros(nf)])
    c = np.concatenate([[start_time], w.close[mem], np.zeros(nf)])
    s = np.concatenate([[start_service], inst.service[mem], np.zeros(nf)])
    if real_finish:
        travel[1:1 + k, 1 + k:] = inst.travel[np.ix_(mem, fin)]
        travel[0, 1 + k:] = start_row[fin] if finish_row is None else finish_row
        o[1 + k:] = inst.open[fin]
        c[1 + k:] = inst.close[fin]
        t_max = inst.t_max
        vmap = np.concatenate([[-1], mem, fin])
    else:
        travel[:1 + k, 1 + k] = 0.0
        last = float(np.max(c[: 1 + k] + s[: 1 + k]))
        c[1 + k] = last
        t_max = last
        vmap = np.concatenate([[-1], mem, [-1]])
    o[1 + k:] = np.minimum(o[1 + k:], c[1 + k:])
    pair = np.concatenate([[-1], inst.pair[mem], -np.ones(nf, dtype=np.int64)])
    sub = OPTWInstance(open=o, close=c, service=s,
                       reward=np.concatenate([[0.0], inst.reward[mem], np.zeros(nf)]),
                       travel=travel, pair=pair, finish=tuple(range(1 + k, n)),
                       t_max=max(t_max, start_time), start_time=start_time,
                       name=f"{inst.name}-piece")
    return sub, vmap.astype(np.int64)


@dataclass
class _PieceLog:
    """The subgraphs of one partitioned solve so far.

    Their phases and model sizes, and what a failed one reports (``extra``: more keys of its
    :attr:`Solution.info`).
    """

    backend: str
    method: str
    planned: int
    t0: float
    extra: dict[str, Any] = field(default_factory=dict)
    records: list[PhaseRecord] = field(default_factory=list)
    sizes: list[dict[str, int]] = field(default_factory=list)


def _solve_piece(sub: OPTWInstance, time_limit_s: float, kw: dict[str, Any]) -> Solution:
    return solve(sub, time_limit_s=max(time_limit_s, 0.05), **kw)


def _solve_piece_recorded(log: _PieceLog, i: int, sub: OPTWInstance, time_limit_s: float,
                          kw: dict[str, Any]) -> tuple[Solution, Solution | None]:
    """Solve piece ``i`` and record its phases (``piece{i}:...``) and sizes in ``log``.

    Returns the piece's solution and, if it has no route, the error solution of the whole
    partitioned solve (the later pieces are not built), else None.
    """
    sol = _solve_piece(sub, time_limit_s, kw)
    log.sizes.append(_piece_sizes(sol, sub))
    log.records.extend(PhaseRecord(f"piece{i}:{p.name}", p.status, p.objective, p.bound,
                                   p.runtime_s) for p in sol.phases)
    if sol.feasible:
        return sol, None
    return sol, Solution.from_evaluation(
        None, status="error", bound=math.inf, runtime_s=time.monotonic() - log.t0,
        backend=log.backend, method=log.method, phases=tuple(log.records),
        message=f"subgraph {i}: {sol.status} {sol.message}",
        info=partition_info(log.sizes, complete=False, planned_subgraphs=log.planned,
                            **log.extra))


def _check_method_args(time_limit_s: float, phases: Sequence[str]) -> tuple[str, ...]:
    check_positive("time_limit_s", time_limit_s)
    ph = tuple(phases)
    for p in ph:
        check_choice("phase", p, PHASES)
    return ph


def _finish(inst: OPTWInstance, route: list[int], status: str, bound: float, t0: float,
            backend: str, method: str, records: list[PhaseRecord], message: str,
            info: dict[str, Any]) -> Solution:
    ev = evaluate_route(inst, route)
    return Solution.from_evaluation(ev, status=status, bound=bound,
                                    runtime_s=time.monotonic() - t0, backend=backend,
                                    method=method, phases=tuple(records), message=message,
                                    info=info)


def solve_exact_dnc(inst: OPTWInstance, backend: str = "highs", time_limit_s: float = 60.0,
                    phases: Sequence[str] = ("reward",), tighten: bool = True,
                    **solve_kw: Any) -> Solution:
    """Exact Divide and Conquer of 5.4.1 (Proposition 5.4.2: the reward is optimal).

    Cuts at every exact close time, solves the subgraphs independently and concatenates them.

    The path length of the concatenation is optimal only within each subgraph (the
    connecting arc depends on both sides), so with ``"length"`` among ``phases`` the
    status is ``feasible`` even when every subgraph is solved to optimality.
    """
    ph = _check_method_args(time_limit_s, phases)
    t0 = time.monotonic()
    w = _windows(inst, tighten)
    cust = _live_customers(inst, w)
    cuts = [c for c in candidate_cuts(inst, "violators", tighten)[:-1]
            if c.loss == 0 and not c.marked]
    bounds = [-math.inf, *[c.time for c in cuts], math.inf]
    groups = [cust[(w.close[cust] > lo) & (w.close[cust] <= hi)]
              for lo, hi in itertools.pairwise(bounds)]
    budget = TimeBudget([len(g) + 2 for g in groups], time_limit_s)
    route = [0]
    all_opt, total_bound = True, 0.0
    log = _PieceLog(backend, "dnc-exact", len(groups), t0)
    for i, g in enumerate(groups):
        last = i == len(groups) - 1
        if i == 0:
            row, st, ss = inst.travel[0], inst.start_time, float(inst.service[0])
            frow = None
        else:  # dummy start at the cut time, zero cost to what all of L reaches
            lower = _lower(inst, w, bounds[i])
            row = np.where(np.isfinite(inst.travel[lower]).all(axis=0), 0.0, np.inf)
            st, ss = bounds[i], 0.0
            frow = None
            if last:
                frow = np.array([0.0 if _all_reach(inst, w, bounds[i], f) else np.inf
                                 for f in inst.finish])
        sub, vmap = _piece(inst, w, g, row, st, ss, real_finish=last, finish_row=frow)
        sol, failed = _solve_piece_recorded(log, i, sub, budget.allot(i),
                                            dict(backend=backend, phases=ph, **solve_kw))
        if failed is not None:
            return failed
        all_opt &= sol.status == "optimal"
        total_bound += sol.bound
        route.extend(int(vmap[v]) for v in sol.route[1:-1])
        if last:
            route.append(int(vmap[sol.route[-1]]))
    status = "optimal" if all_opt else "feasible-time-limit"
    msg = f"{len(groups)} subgraphs"
    if all_opt and ph != ("reward",):
        status = "feasible"
        msg += "; reward optimal (Prop. 5.4.2), path length optimal per subgraph only"
    return _finish(inst, route, status, total_bound, t0, backend, "dnc-exact", log.records,
                   msg, partition_info(log.sizes, cuts=[float(c.time) for c in cuts]))


def _lower(inst: OPTWInstance, w: _Windows, t: float) -> NDArray[np.int64]:
    """The set L_t of (5.14): the start and the live customers closing by ``t``."""
    cust = _live_customers(inst, w)
    return np.concatenate([[0], cust[w.close[cust] <= t]]).astype(np.int64)


def _all_reach(inst: OPTWInstance, w: _Windows, t: float, f: int) -> bool:
    lower = _lower(inst, w, t)
    tf = inst.travel[lower, f]
    return bool(np.all(np.isfinite(tf) & (w.close[lower] + inst.service[lower] + tf
                                          <= inst.finish_close(f) + TIME_TOL)))


def solve_limited_loss(inst: OPTWInstance, rho: float, backend: str = "highs",
                       time_limit_s: float = 60.0, phases: Sequence[str] = ("reward",),
                       marking: str = "violators", tighten: bool = True, scale: int = 1000,
                       guard_marked: bool = True, **solve_kw: Any) -> Solution:
    """Limited Loss Divide and Conquer of 5.4.2 with the min-max cut choice of 5.4.3.

    Subgraphs are solved in temporal order; each starts at the previous subgraph's last
    vertex and service start time (with that vertex's service time as ``s_0``). Marked
    vertices go to the subgraph right after the cut that marked them; the two directions
    of a sweep line are never in two subgraphs (:func:`_unsplit_lines`), so (5.6) holds for
    the concatenated route.

    With ``guard_marked`` (default) a marked vertex may only be visited early enough that
    leaving it still satisfies (5.15) towards the unmarked vertices of the next subgraphs
    (its close time is lowered accordingly). This makes Proposition 5.4.3,
    ``R(S) >= R(S*) - rho R_T``, hold whenever every subgraph is solved optimally;
    without it (the literal method) a subgraph can end late at a marked vertex and the
    following subgraph lose more than the marked reward (see ``docs/thesis-notes.md``, chapter 5).

    Returns a solution with status ``feasible`` (no optimality claim) and, if every
    subgraph was optimal, ``bound = R(S) + sum of chosen losses``.
    """
    ph = _check_method_args(time_limit_s, phases)
    if not 0.0 <= float(rho) < 1.0:
        raise ParameterError(f"rho must be in [0, 1), got {rho}")
    t0 = time.monotonic()
    w = _windows(inst, tighten)
    sel, groups, placed = _limited_loss_groups(inst, w, rho, marking, tighten, scale)
    dropped = _unsplit_lines(inst, groups, placed)
    wc = _guarded_closes(inst, w, sel, groups, placed) if guard_marked else w.close.copy()
    wg = _Windows(w.open, wc, w.alive & (wc >= w.open - TIME_TOL))
    budget = TimeBudget([len(g) + 2 for g in groups], time_limit_s)
    route = [0]
    cur_v, cur_t = 0, inst.start_time
    all_opt = True
    log = _PieceLog(backend, "dnc-limited-loss", len(groups), t0, {"rho": float(rho)})
    for i, g in enumerate(groups):
        last = i == len(groups) - 1
        flown = {int(inst.pair[v]) for v in route if inst.pair[v] >= 0}
        g_ok = [v for v in g if wg.alive[v] and int(inst.pair[v]) not in flown]
        sub, vmap = _piece(inst, wg, g_ok, inst.travel[cur_v], cur_t,
                           float(inst.service[cur_v]), real_finish=last)
        sol, failed = _solve_piece_recorded(log, i, sub, budget.allot(i),
                                            dict(backend=backend, phases=ph, **solve_kw))
        if failed is not None:
            return failed
        all_opt &= sol.status == "optimal"
        visits = [int(vmap[v]) for v in sol.route[1:-1]]
        route.extend(visits)
        if visits:
            cur_v, cur_t = visits[-1], float(sol.start_times[-2])
        if last:
            route.append(int(vmap[sol.route[-1]]))
    loss = float(sum(c.loss for c in sel))
    ev = evaluate_route(inst, route)
    bound = ev.reward + loss if all_opt and ev.feasible else math.inf
    msg = (f"{len(groups)} subgraphs, cuts at {[round(c.time, 3) for c in sel]}, "
           f"potential loss {loss:g} <= rho*R_T = {rho * inst.reward_total:g}")
    return _finish(inst, route, "feasible", bound, t0, backend, "dnc-limited-loss", log.records,
                   msg, partition_info(log.sizes, rho=float(rho),
                                       cuts=[float(c.time) for c in sel], potential_loss=loss,
                                       marked=sorted(placed),
                                       dropped_split_line_vertices=sorted(dropped)))


def _limited_loss_groups(inst: OPTWInstance, w: _Windows, rho: float, marking: str,
                         tighten: bool, scale: int
                         ) -> tuple[list[Cut], list[list[int]], dict[int, int]]:
    """The cuts, customer groups and marked-vertex placements of the min-max DP of 5.4.3.

    The cuts chosen within the loss budget ``rho R_T``, the live customers grouped between them,
    and the group each marked vertex is placed in (the one right after the first chosen cut that
    marked it).
    """
    cust = _live_customers(inst, w)
    cuts = candidate_cuts(inst, marking, tighten)
    if not cuts:
        chosen: tuple[int, ...] = ()
    else:
        chosen, _ = min_max_cuts([c.count for c in cuts], [c.loss for c in cuts],
                                 float(rho) * inst.reward_total, scale)
    sel = [cuts[j - 1] for j in chosen]
    times = [-math.inf, *[c.time for c in sel], math.inf]
    placed: dict[int, int] = {}
    for i, c in enumerate(sel, start=1):
        for m in c.marked:
            placed.setdefault(int(m), i)
    groups: list[list[int]] = [[] for _ in range(len(sel) + 1)]
    for v in cust.tolist():
        if v in placed:
            groups[placed[v]].append(v)
        else:
            i = int(np.searchsorted(times[1:-1], w.close[v], side="left"))
            groups[i].append(v)
    return sel, groups, placed


def _guarded_closes(inst: OPTWInstance, w: _Windows, sel: list[Cut], groups: list[list[int]],
                    placed: dict[int, int]) -> NDArray[np.float64]:
    """Close times with each marked vertex's lowered by the guard of Proposition 5.4.3.

    The lowered close makes leaving the marked vertex still satisfy (5.15) towards the unmarked
    vertices of the later subgraphs and the finishes they reach (the guard that makes
    Proposition 5.4.3 hold).
    """
    times = [-math.inf, *[c.time for c in sel], math.inf]
    wc = w.close.copy()
    for m, i in placed.items():
        if i == len(groups) - 1:
            continue  # the last subgraph: no later subgraph to protect
        later = [v for j in range(i + 1, len(groups)) for v in groups[j]
                 if v not in placed]
        lim = float(wc[m])
        if later:
            t_ml = inst.travel[m, later]
            fin = np.isfinite(t_ml)
            if fin.any():
                lim = min(lim, float(np.min(w.open[later][fin] - inst.service[m]
                                            - t_ml[fin])))
        for f in inst.finish:
            if _all_reach(inst, w, times[i + 1], f):
                lim = min(lim, inst.finish_close(f) - float(inst.service[m])
                          - float(inst.travel[m, f]))
        wc[m] = lim
    return wc


def _unsplit_lines(inst: OPTWInstance, groups: list[list[int]], placed: dict[int, int]
                   ) -> set[int]:
    """Keep each sweep line's vertices in one subgraph: remove the marked ones elsewhere.

    Moving marked vertices to the subgraph after their cut can put the two directions of a
    line into different subgraphs, and the independent solves could then fly both ((5.6)
    broken). A marked vertex is in the potential loss already (Prop. 5.4.3 assumes it
    removed), so the marked members outside the group of an unmarked member (or, if all
    are marked, outside the earliest group holding one) leave. Returns the removed
    vertices; ``groups`` is edited in place. (Any split left — none should be, as an
    exact cut has no split line — is caught when the pieces are solved: a vertex whose
    line is flown already is left out.)
    """
    where = {v: i for i, g in enumerate(groups) for v in g}
    lines: dict[int, list[int]] = {}
    for v in where:
        if inst.pair[v] >= 0:
            lines.setdefault(int(inst.pair[v]), []).append(v)
    drop: set[int] = set()
    for members in lines.values():
        if len({where[v] for v in members}) < 2:
            continue
        unmarked = [where[v] for v in members if v not in placed]
        keep = unmarked[0] if unmarked else min(where[v] for v in members)
        drop.update(v for v in members if v in placed and where[v] != keep)
    for i, g in enumerate(groups):
        groups[i] = [v for v in g if v not in drop]
    return drop
