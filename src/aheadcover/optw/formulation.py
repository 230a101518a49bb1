"""Solver-neutral MILP models of the OPTW (thesis section 5.3.3–5.3.4). No solver imports.

Two formulations share one column layout (binary ``v_k`` per customer, binary ``z_f`` per
finish, binary ``x_ij`` per arc, continuous ``u_i`` per vertex):

``"thesis"`` — the model exactly as written in 5.3.3–5.3.4, with the readings of its
loose points recorded in ``docs/thesis-notes.md``, chapter 5:

* variables ``x_ij`` for every ordered pair ``i in {0} ∪ C``, ``j in C ∪ F``, ``i != j``
  with a finite travel time (no self-loops: with ``i = j`` allowed, (5.5) is satisfied by
  a self-loop ``x_kk = v_k = 1`` of a zero-service vertex, which collects its reward
  without being on the path); the direct arc start → finish exists (literal (5.4) forbids
  the empty tour and makes an instance without reachable customer infeasible);
* (5.3) ``u_f <= T_max`` and (5.13) ``0 <= u_f <= T_gv_f`` as bounds of the finish
  *time* ``u_f`` ((5.13) writes ``s_f``);
* (5.4) one arc leaves the start, (5.12) one finish is chosen and entered once;
* (5.5) in-degree = out-degree = ``v_k`` for customers; (5.6) one vertex per line;
* (5.7) ``u_i + s_i + t_ij - u_j <= M (1 - x_ij)`` with ``M = 2 T_max`` for every arc,
  including arcs into a finish (this is what sets the finish time; the sign is the same
  as for customers);
* (5.8) ``O_i <= u_i <= C_i`` for every customer ``i`` (the text quantifies over ``k``);
  ``u_0 = start_time``;
* (5.11) objective ``sum R_k v_k - sum P_f z_f``; for a single finish ``P`` is void.

``"strong"`` — same answers, smaller and tighter:

* windows tightened by propagation (:meth:`OPTWInstance.tightened_windows`), dead
  customers removed;
* arcs only where admissible (5.3.2) with the tightened windows;
* per-arc big-M ``M_ij = C'_i + s_i + t_ij - O'_j`` (rows dropped where never binding);
* valid inequalities: the route-duration budget ``sum (s_i + t_ij) x_ij <=
  sum_f (C'_f - u_0) z_f``; 2-cycle cuts ``x_ij + x_ji <= v_i, v_j``; lifted window rows
  ``u_j >= O'_j + sum_i max(0, O'_i + s_i + t_ij - O'_j) x_ij`` and
  ``u_i <= C'_i - sum_j max(0, C'_i + s_i + t_ij - C'_j) x_ij`` (each holds because a
  visited vertex has exactly one predecessor and one successor).

Hierarchical phases (5.3.3): ``"reward"`` maximises (5.11); its value is then fixed as a
constraint (the reading of (5.9) that also keeps the chosen finish, see the notes);
``"length"`` minimises (5.10) and is then fixed up to a tolerance; ``"idle"`` minimises
the finish time ``u_{N+1}`` (summed over the finishes; unchosen ones sit at their lower
bound).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from aheadcover.errors import check_choice
from aheadcover.optw.instance import OPTWInstance, reward_resolution

__all__ = [
    "FORMULATIONS", "PHASES", "LinearModel", "OPTWModel", "Phase", "RewardObjective",
    "build_model", "reward_objective",
]

FORMULATIONS = ("thesis", "strong")
PHASES = ("reward", "length", "idle")

#: Relative tolerance by which a fixed length (5.10) may be exceeded in the idle phase.
LENGTH_FIX_RTOL = 1e-7


@dataclass(frozen=True)
class LinearModel:
    """A MILP ``opt c @ x  s.t.  row_lb <= A @ x <= row_ub,  lb <= x <= ub``.

    Attributes
    ----------
    lb, ub : ndarray, shape (n_cols,)
    integer : ndarray of bool, shape (n_cols,)
    A : scipy.sparse.csr_matrix, shape (n_rows, n_cols)
    row_lb, row_ub : ndarray, shape (n_rows,)
    row_tag : tuple of str
        The thesis equation (or valid inequality) each row implements, e.g. ``"5.7"``.
    """

    lb: NDArray[np.float64]
    ub: NDArray[np.float64]
    integer: NDArray[np.bool_]
    A: sp.csr_matrix
    row_lb: NDArray[np.float64]
    row_ub: NDArray[np.float64]
    row_tag: tuple[str, ...]

    @property
    def n_cols(self) -> int:
        """Number of variables."""
        return int(self.lb.shape[0])

    @property
    def n_rows(self) -> int:
        """Number of linear constraints."""
        return int(self.row_lb.shape[0])

    def max_violation(self, x: NDArray[np.float64]) -> float:
        """Largest violation of a bound, a row or integrality at the point ``x``."""
        ax = self.A @ x
        parts = [np.max(self.lb - x, initial=0.0), np.max(x - self.ub, initial=0.0),
                 np.max(self.row_lb - ax, initial=0.0), np.max(ax - self.row_ub, initial=0.0),
                 np.max(np.abs(x[self.integer] - np.round(x[self.integer])), initial=0.0)]
        return float(max(parts))


@dataclass(frozen=True)
class Phase:
    """One phase of the hierarchical solve: an objective and its stopping tolerance."""

    name: str
    objective: NDArray[np.float64]
    maximize: bool
    abs_gap: float
    rel_gap: float


@dataclass(frozen=True)
class RewardObjective:
    """Weights of the first-phase objective (5.11) and how to read its bound.

    The objective is ``sum w_v[k] v_k - sum w_z[f] z_f``. With quantised rewards
    (resolution ``res``) the weights are integers: ``w_v = K R / res`` and
    ``w_z[f] = rank(f)`` with ``K = F + 1`` (``K = 1`` and no penalty for one finish), so
    the penalties never trade reward (any reward difference is worth >= K > max rank).

    Attributes
    ----------
    w_v, w_z : ndarray, shape (n,)
        Per-vertex weights (zero where not applicable).
    integral : bool
        True iff every objective value is an integer (stop at an absolute gap < 1).
    scale : float
        Reward units per objective unit for the reward part (``res / K``).
    max_penalty : float
        Largest finish penalty in objective units.
    """

    w_v: NDArray[np.float64]
    w_z: NDArray[np.float64]
    integral: bool
    scale: float
    max_penalty: float
    resolution: float | None

    def reward_bound(self, objective_bound: float) -> float:
        """Upper bound on the reward implied by a bound on (5.11)."""
        if not math.isfinite(objective_bound):
            return math.inf
        raw = (objective_bound + self.max_penalty) * self.scale
        if self.resolution is None:
            return raw
        res = self.resolution
        return math.floor(raw / res + 1e-6) * res

    @property
    def abs_gap(self) -> float:
        """Absolute gap at which the reward phase is proven optimal."""
        return 0.999 if self.integral else 1e-9 * max(1.0, float(self.w_v.sum()))


def reward_objective(inst: OPTWInstance) -> RewardObjective:
    """Weights of (5.11) with penalties ``P_f`` that never trade reward (section 5.3.4)."""
    n = inst.n
    res = reward_resolution(inst.reward)
    order = inst.finish_order
    nf = len(order)
    w_v = np.zeros(n)
    w_z = np.zeros(n)
    if res is not None:
        k = 1 if nf == 1 else nf + 1
        w_v[:] = np.round(inst.reward / res) * k
        if nf > 1:
            for rank, f in enumerate(order, start=1):
                w_z[f] = rank
        return RewardObjective(w_v, w_z, True, res / k, float(w_z.max()), res)
    pos = inst.reward[inst.reward > 0]
    eps = float(pos.min()) * 1e-6 / nf if pos.size else 0.0
    w_v[:] = inst.reward
    if nf > 1:
        for rank, f in enumerate(order, start=1):
            w_z[f] = rank * eps
    return RewardObjective(w_v, w_z, False, 1.0, float(w_z.max()), None)


class _Builder:
    """Accumulates sparse rows as numpy blocks (no per-entry Python objects)."""

    def __init__(self) -> None:
        self.n_rows = 0
        self._rows: list[NDArray[np.int64]] = []
        self._cols: list[NDArray[np.int64]] = []
        self._vals: list[NDArray[np.float64]] = []
        self._lb: list[NDArray[np.float64]] = []
        self._ub: list[NDArray[np.float64]] = []
        self.tag: list[str] = []

    def add(self, cols: Sequence[int] | NDArray[Any], vals: Sequence[float] | NDArray[Any], lb: float,
            ub: float, tag: str) -> None:
        cols = np.asarray(cols, dtype=np.int64)
        self.add_many(np.zeros(len(cols), dtype=np.int64), cols, np.asarray(vals, dtype=float),
                      np.array([lb]),
                      np.array([ub]), tag)

    def add_many(self, rows: NDArray[Any], cols: NDArray[Any], vals: NDArray[Any], lb: NDArray[Any],
                 ub: NDArray[Any],
                 tag: str) -> None:
        """Add ``len(lb)`` rows given in COO form with row indices local to this batch."""
        self._rows.append(np.asarray(rows, dtype=np.int64) + self.n_rows)
        self._cols.append(np.asarray(cols, dtype=np.int64))
        self._vals.append(np.asarray(vals, dtype=float))
        self._lb.append(np.asarray(lb, dtype=float))
        self._ub.append(np.asarray(ub, dtype=float))
        self.n_rows += len(lb)
        self.tag.extend([tag] * len(lb))

    @property
    def lb(self) -> NDArray[np.float64]:
        return np.concatenate(self._lb) if self._lb else np.zeros(0)

    @property
    def ub(self) -> NDArray[np.float64]:
        return np.concatenate(self._ub) if self._ub else np.zeros(0)

    def matrix(self, n_cols: int) -> sp.csr_matrix:
        return sp.csr_matrix((_cat(self._vals, float), (_cat(self._rows, np.int64),
                                                          _cat(self._cols, np.int64))),
                             shape=(self.n_rows, n_cols))


def _cat(blocks: list[NDArray[Any]], dtype: Any) -> NDArray[Any]:
    return np.concatenate(blocks) if blocks else np.zeros(0, dtype=dtype)


def _grouped_rows(b: _Builder, keys: NDArray[Any], arc_sel: NDArray[np.intp], arc_key: NDArray[Any],
                  arc_cols: NDArray[Any], arc_vals: NDArray[Any], key_cols: NDArray[Any],
                  key_val: float, lb: NDArray[Any], ub: NDArray[Any], tag: str,
                  skip_empty: bool = False) -> None:
    """Add to ``b`` one row per key ``k`` of ``keys``, in that order.

    Row ``k`` is ``key_val`` × column ``key_cols[k]`` plus ``arc_vals`` × the columns of the
    selected arcs whose ``arc_key`` is ``k``; rows of keys without arcs are left out when
    ``skip_empty``.
    """
    pos = np.full(int(max(keys.max(initial=-1), arc_key.max(initial=-1))) + 1, -1, dtype=np.int64)
    pos[keys] = np.arange(len(keys))
    kk = arc_key[arc_sel]
    r_arc = pos[kk]
    on = r_arc >= 0
    arc_sel, r_arc = arc_sel[on], r_arc[on]
    keep = np.ones(len(keys), dtype=bool)
    if skip_empty:
        keep = np.bincount(r_arc, minlength=len(keys)) > 0
    new_id = np.cumsum(keep) - 1
    kept = np.flatnonzero(keep)
    rows = np.concatenate([new_id[kept], new_id[r_arc]])
    cols = np.concatenate([key_cols[keys[kept]], arc_cols[arc_sel]])
    vals = np.concatenate([np.full(len(kept), key_val), np.asarray(arc_vals)[arc_sel]])
    b.add_many(rows, cols, vals, np.asarray(lb)[kept], np.asarray(ub)[kept], tag)


def _structure(inst: OPTWInstance, kind: str) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                      NDArray[np.int64], NDArray[np.int64],
                                                      NDArray[np.intp], NDArray[np.intp]]:
    """Windows, customers, finishes and arcs (tails, heads) of the ``kind`` model of ``inst``."""
    n = inst.n
    fin = np.array(inst.finish, dtype=np.int64)
    cust = inst.customers
    if kind == "strong":
        tw = inst.tightened_windows()
        o, c, alive = tw.open, tw.close, tw.alive
        adm = inst.admissible_edges(o, c) & alive[:, None] & alive[None, :]
        cust = cust[alive[cust]]
    else:
        o = inst.open.astype(float).copy()
        c = inst.close.astype(float).copy()
        o[0] = c[0] = inst.start_time
        c[fin] = np.minimum(c[fin], inst.t_max)
        adm = np.isfinite(inst.travel)
        np.fill_diagonal(adm, False)
        adm[:, 0] = False
        adm[fin, :] = False
    # the finish window: open time of the instance (thesis: u in R+, (5.13) lower 0)
    if kind == "thesis":
        o[fin] = np.maximum(0.0, inst.open[fin])
    tails_ok = np.zeros(n, dtype=bool)
    tails_ok[0] = True
    tails_ok[cust] = True
    heads_ok = np.zeros(n, dtype=bool)
    heads_ok[cust] = True
    heads_ok[fin] = True
    adm = adm & tails_ok[:, None] & heads_ok[None, :]
    tail, head = np.nonzero(adm)
    return o, c, cust, fin, tail, head


def column_count(inst: OPTWInstance, kind: str) -> int:
    """Columns of the ``kind`` MILP of ``inst``, counted without building its rows.

    Equals what :func:`build_model` gives as ``lp.n_cols``, in O(n^2) instead of the rows' cost.
    """
    _, _, cust, fin, tail, _ = _structure(inst, check_choice("formulation", kind, FORMULATIONS))
    return int(len(cust) + len(fin) + len(tail) + 1 + len(cust) + len(fin))

class OPTWModel:
    """A MILP model of an instance plus the maps between routes and variables.

    Build with :func:`build_model`. Attributes ``col_v``, ``col_z``, ``col_u`` give the
    column of ``v_k``, ``z_f``, ``u_i`` per vertex (``-1`` where absent); ``arc_tail``,
    ``arc_head`` list the arcs and ``col_x`` their columns.
    """

    def __init__(self, inst: OPTWInstance, kind: str) -> None:
        self.instance = inst
        self.kind = check_choice("formulation", kind, FORMULATIONS)
        self.objective = reward_objective(inst)
        n = inst.n
        o, c, cust, fin, tail, head = _structure(inst, self.kind)
        self.open_, self.close_ = o, c
        self.arc_tail, self.arc_head = tail, head
        nv, nz, na = len(cust), len(fin), len(tail)
        self.col_v = np.full(n, -1, dtype=np.int64)
        self.col_v[cust] = np.arange(nv)
        self.col_z = np.full(n, -1, dtype=np.int64)
        self.col_z[fin] = nv + np.arange(nz)
        self.col_x = nv + nz + np.arange(na)
        self.col_u = np.full(n, -1, dtype=np.int64)
        u_vertices = np.concatenate([[0], cust, fin])
        self.col_u[u_vertices] = nv + nz + na + np.arange(len(u_vertices))
        n_cols = nv + nz + na + len(u_vertices)
        self.customers = cust
        self._arc_keys = tail.astype(np.int64) * n + head  # ascending (np.nonzero's order)

        lb = np.zeros(n_cols)
        ub = np.ones(n_cols)
        integer = np.zeros(n_cols, dtype=bool)
        integer[: nv + nz + na] = True
        cu = self.col_u[u_vertices]
        lb[cu] = o[u_vertices]
        ub[cu] = c[u_vertices]
        lb[self.col_u[0]] = ub[self.col_u[0]] = inst.start_time
        self._build_rows(inst, lb, ub, integer, n_cols)

    # ------------------------------------------------------------------ rows
    def _build_rows(self, inst: OPTWInstance, lb: NDArray[Any], ub: NDArray[Any], integer: NDArray[Any],
                    n_cols: int) -> None:
        b = _Builder()
        tail, head, cx = self.arc_tail, self.arc_head, self.col_x
        s, t = inst.service, inst.travel
        o, c = self.open_, self.close_
        fin = np.array(inst.finish, dtype=np.int64)
        cust = self.customers
        # (5.4): one arc leaves the start
        out0 = cx[tail == 0]
        b.add(out0, np.ones(len(out0)), 1.0, 1.0, "5.4")
        # (5.12): one finish, entered once
        cz = self.col_z[fin]
        b.add(cz, np.ones(len(cz)), 1.0, 1.0, "5.12")
        for f in fin:
            into = cx[head == f]
            b.add(np.concatenate([into, [self.col_z[f]]]),
                  np.concatenate([np.ones(len(into)), [-1.0]]), 0.0, 0.0, "5.12")
        # (5.5): in-degree = out-degree = v_k, rows (k in, k out) in customer order
        nc = len(cust)
        pos = np.full(inst.n, -1, dtype=np.int64)
        pos[cust] = np.arange(nc)
        arcs = np.arange(len(tail))
        r_in, r_out = pos[head], pos[tail]
        a_in, a_out = arcs[r_in >= 0], arcs[r_out >= 0]
        rows = np.concatenate([2 * r_in[a_in], 2 * r_out[a_out] + 1,
                               2 * np.arange(nc), 2 * np.arange(nc) + 1])
        cols = np.concatenate([cx[a_in], cx[a_out], self.col_v[cust], self.col_v[cust]])
        vals = np.concatenate([np.ones(len(a_in) + len(a_out)), -np.ones(2 * nc)])
        b.add_many(rows, cols, vals, np.zeros(2 * nc), np.zeros(2 * nc), "5.5")
        # (5.6): one vertex per line
        pc = inst.pair[cust]
        for p in np.unique(pc[pc >= 0]):
            members = cust[pc == p]
            if len(members) > 1:
                b.add(self.col_v[members], np.ones(len(members)), -np.inf, 1.0, "5.6")
        # (5.7): u_i - u_j + M x_ij <= M - s_i - t_ij
        st = s[tail] + t[tail, head]
        if self.kind == "thesis":
            big_m = np.full(len(tail), 2.0 * inst.t_max)
            keep = np.ones(len(tail), dtype=bool)
        else:
            big_m = c[tail] + st - o[head]
            keep = big_m > 1e-9  # the row never binds when C'_i + s_i + t_ij <= O'_j
        idx = np.flatnonzero(keep)
        k = len(idx)
        rr = np.repeat(np.arange(k), 3)
        cc = np.column_stack([self.col_u[tail[idx]], self.col_u[head[idx]], cx[idx]]).ravel()
        vv = np.column_stack([np.ones(k), -np.ones(k), big_m[idx]]).ravel()
        b.add_many(rr, cc, vv, np.full(k, -np.inf), big_m[idx] - st[idx], "5.7")
        if self.kind == "strong":
            self._valid_inequalities(b, inst, st)
        self.lp = LinearModel(lb=lb, ub=ub, integer=integer, A=b.matrix(n_cols),
                              row_lb=b.lb, row_ub=b.ub,
                              row_tag=tuple(b.tag))

    def _valid_inequalities(self, b: _Builder, inst: OPTWInstance, st: NDArray[Any]) -> None:
        tail, head, cx = self.arc_tail, self.arc_head, self.col_x
        o, c = self.open_, self.close_
        fin = np.array(inst.finish, dtype=np.int64)
        # budget: the route's duration is at least its travel and service
        cz = self.col_z[fin]
        b.add(np.concatenate([cx, cz]), np.concatenate([st, -(c[fin] - inst.start_time)]),
              -np.inf, 0.0, "VI-budget")
        # 2-cycle cuts between customers: x_ij + x_ji <= v_w for w = i, j (rows in arc order)
        cust_mask = self.col_v >= 0
        both = np.flatnonzero(cust_mask[tail] & cust_mask[head] & (tail < head))
        back = self._arcs(head[both], tail[both])
        two = both[back >= 0]
        back = back[back >= 0]
        m = len(two)
        if m:
            rr = np.repeat(np.arange(2 * m), 3)
            w = np.column_stack([tail[two], head[two]]).ravel()  # w = i then j per arc
            cc = np.column_stack([np.repeat(cx[two], 2), np.repeat(cx[back], 2),
                                  self.col_v[w]]).ravel()
            vv = np.tile([1.0, 1.0, -1.0], 2 * m)
            b.add_many(rr, cc, vv, np.full(2 * m, -np.inf), np.zeros(2 * m), "VI-2cycle")
        # lifted window rows
        lift_lo = np.maximum(0.0, o[tail] + st - o[head])
        lift_hi = np.maximum(0.0, c[tail] + st - c[head])
        keys = np.concatenate([self.customers, fin])
        _grouped_rows(b, keys, np.flatnonzero(lift_lo > 1e-9), head, cx, -lift_lo, self.col_u,
                      1.0, o[keys], np.full(len(keys), np.inf), "VI-window-lo", skip_empty=True)
        keys = self.customers
        _grouped_rows(b, keys, np.flatnonzero(lift_hi > 1e-9), tail, cx, lift_hi, self.col_u,
                      1.0, np.full(len(keys), -np.inf), c[keys], "VI-window-hi", skip_empty=True)

    def _arcs(self, tails: NDArray[Any], heads: NDArray[Any]) -> NDArray[np.int64]:
        """Index of each arc ``(tails[k], heads[k])``, -1 where the model has none."""
        key = np.asarray(tails, dtype=np.int64) * self.instance.n + np.asarray(heads, dtype=np.int64)
        at = np.searchsorted(self._arc_keys, key)
        at_c = np.minimum(at, max(len(self._arc_keys) - 1, 0))
        found = (at < len(self._arc_keys)) & (self._arc_keys[at_c] == key) if len(self._arc_keys) \
            else np.zeros(len(key), dtype=bool)
        return np.where(found, at_c, -1)

    # ----------------------------------------------------------------- phases
    def phase(self, name: str) -> Phase:
        """The objective of phase ``name`` (``"reward"``, ``"length"`` or ``"idle"``)."""
        check_choice("phase", name, PHASES)
        inst = self.instance
        obj = np.zeros(self.lp.n_cols)
        if name == "reward":  # (5.11)
            cv = self.col_v[self.customers]
            obj[cv] = self.objective.w_v[self.customers]
            fin = list(inst.finish)
            obj[self.col_z[fin]] = -self.objective.w_z[fin]
            return Phase(name, obj, True, self.objective.abs_gap, 0.0)
        if name == "length":  # (5.10)
            obj[self.col_x] = inst.travel[self.arc_tail, self.arc_head]
            obj[self.col_v[self.customers]] = inst.service[self.customers]
            return Phase(name, obj, False, 1e-6, 1e-9)
        obj[self.col_u[list(inst.finish)]] = 1.0  # idle: minimise the finish time
        return Phase(name, obj, False, 1e-6, 1e-9)

    def fix_row(self, phase: Phase, value: float) -> tuple[NDArray[Any], float, float]:
        """Constraint that keeps the value ``value`` of ``phase`` in later phases.

        For ``"reward"`` this is (5.9) applied to the whole objective (5.11); for
        ``"length"`` the length may grow by a relative ``LENGTH_FIX_RTOL``.

        Returns ``(coefficients, lower, upper)`` of one dense row.
        """
        if phase.maximize:
            slack = 0.5 if self.objective.integral else phase.abs_gap
            return phase.objective, value - slack, math.inf
        return phase.objective, -math.inf, value + LENGTH_FIX_RTOL * max(1.0, abs(value)) + 1e-7

    # -------------------------------------------------------- route <-> columns
    def encode(self, route: Sequence[int],
               start_times: Sequence[float] | NDArray[Any]) -> NDArray[Any] | None:
        """Column values of a route with the given service start times.

        None if the route uses an arc or vertex the model does not have.
        """
        x = np.where(self.lp.integer, 0.0, self.lp.lb)  # unvisited: u at its window open
        r = [int(v) for v in route]
        if len(r) > 1:
            ks = self._arcs(np.array(r[:-1]), np.array(r[1:]))
            if np.any(ks < 0):
                return None
            x[self.col_x[ks]] = 1.0
        for v, tv in zip(r, start_times, strict=False):
            if self.col_u[v] < 0:
                return None
            x[self.col_u[v]] = tv
        for v in r[1:-1]:
            x[self.col_v[v]] = 1.0
        x[self.col_z[r[-1]]] = 1.0
        return x

    def decode(self, values: NDArray[Any]) -> list[int] | None:
        """The route of a solution vector (None if the arcs do not form one path)."""
        on = np.flatnonzero(values[self.col_x] > 0.5)
        succ = {int(self.arc_tail[k]): int(self.arc_head[k]) for k in on}
        if len(succ) != len(on):
            return None
        route = [0]
        finishes = set(self.instance.finish)
        while route[-1] not in finishes:
            nxt = succ.get(route[-1])
            if nxt is None or nxt in route or len(route) > self.instance.n:
                return None
            route.append(nxt)
        return route


def build_model(inst: OPTWInstance, formulation: str = "strong") -> OPTWModel:
    """Build the MILP of ``inst`` in the given formulation (``"thesis"`` or ``"strong"``)."""
    return OPTWModel(inst, formulation)
