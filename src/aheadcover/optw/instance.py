"""The OPTW instance: a frozen value type holding the graph of thesis section 5.3.2.

Vertex 0 is the start. One or more *finish* vertices (section 5.3.4, multiple finish
locations) carry the close time of the ground vehicle at that point of its route. Every
other vertex is a *customer*: one directed traversal of a sweep line (or, in benchmark
instances, one customer). Vertices that belong to the same sweep line share a ``pair``
index and at most one of them may be visited (5.6).

Time semantics (used by every module of this package):

* ``travel[a, b]`` is the time from the *end* of the service at ``a`` to the *start* of
  the service at ``b`` (asymmetric allowed, ``inf`` means "no edge").
* The service at a customer ``i`` must start in ``[open[i], close[i]]``; arriving early
  means waiting until ``open[i]``.
* The route leaves the start at ``start_time + service[0]`` (``service[0]`` is the
  service time of the start, which the limited-loss partitioning of 5.4.2 sets to the
  service time of the previous subgraph's last vertex).
* The service start at the chosen finish ``f`` (the finish time) must satisfy
  ``open[f] <= u_f <= min(close[f], t_max)`` ((5.3) and (5.13)).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import FileFormatError, InputError
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.inputs import has_bool, parse_json, read_input_text

__all__ = ["JSON_FORMAT", "OPTWInstance", "TightWindows", "reward_resolution", "time_scale"]

JSON_FORMAT = "aheadcover-optw"
_JSON_VERSION = 1

#: Absolute tolerance [s] used for every time comparison in this package.
TIME_TOL = 1e-6


def _as_vector(name: str, value: ArrayLike, n: int | None, dtype: type = float) -> NDArray[Any]:
    try:
        arr: NDArray[Any] = np.array(value, dtype=dtype)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric vector") from None
    if arr.ndim != 1:
        raise InputError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise InputError(f"{name} has {arr.shape[0]} entries, expected {n}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class TightWindows:
    """Time windows tightened by propagation, see :meth:`OPTWInstance.tightened_windows`.

    Attributes
    ----------
    open, close : ndarray, shape (n,)
        Tightened earliest / latest service start [s]. For the start vertex both equal
        ``start_time``; for finish vertices ``close`` includes ``t_max``.
    alive : ndarray of bool, shape (n,)
        False for customers (and finishes) that no feasible route can visit.
    """

    open: NDArray[np.float64]
    close: NDArray[np.float64]
    alive: NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class OPTWInstance:
    """An Orienteering Problem with Time Windows on the graph of thesis section 5.3.2.

    Parameters
    ----------
    open, close : array_like, shape (n,)
        Window ``[O_i, C_i]`` of the service start at each vertex [s] ((5.8)). Ignored for
        the start vertex (its service starts at ``start_time``).
    service : array_like, shape (n,)
        Service time ``s_i`` [s] (time to fly sweep line ``i``), >= 0.
    reward : array_like, shape (n,)
        Reward ``R_i`` >= 0; must be 0 at the start and at the finishes.
    travel : array_like, shape (n, n)
        ``t_ab`` [s] from the end of ``a`` to the start of ``b``; ``inf`` = no edge. The
        diagonal is ignored.
    pair : array_like of int, shape (n,), optional
        Sweep-line index of each vertex, ``-1`` for none. At most one vertex per line may
        be visited ((5.6)). Default: every customer is its own line.
    finish : sequence of int, default ``(n - 1,)``
        Finish vertices. Their penalties in (5.11) increase with their close time (ties by
        index), so an earlier return is preferred at equal reward.
    t_max : float, optional
        Time budget ``T_max`` [s]: latest finish time ((5.3)). Default: the latest finish
        close time.
    start_time : float, default 0
        Service start time ``u_0`` of the start vertex [s].
    name : str
        Free-form label.
    """

    open: NDArray[np.float64]
    close: NDArray[np.float64]
    service: NDArray[np.float64]
    reward: NDArray[np.float64]
    travel: NDArray[np.float64]
    pair: NDArray[np.int64] = field(default=None)  # type: ignore[arg-type]
    finish: tuple[int, ...] = ()
    t_max: float = math.nan
    start_time: float = 0.0
    name: str = ""
    _tight_cache: dict[int, TightWindows] = field(default_factory=dict, init=False, repr=False,
                                                 compare=False)

    def __post_init__(self) -> None:
        setv = object.__setattr__
        open_ = _as_vector("open", self.open, None)
        n = open_.shape[0]
        if n < 2:
            raise InputError(f"an OPTW instance needs a start and a finish vertex, got {n} vertices")
        setv(self, "open", open_)
        for nm in ("close", "service", "reward"):
            setv(self, nm, _as_vector(nm, getattr(self, nm), n))
        try:
            travel = np.array(self.travel, dtype=float)
        except (TypeError, ValueError):
            raise InputError("travel must be a numeric matrix") from None
        if travel.shape != (n, n):
            raise InputError(f"travel must have shape ({n}, {n}), got {travel.shape}")
        travel.setflags(write=False)
        setv(self, "travel", travel)
        finish = tuple(int(f) for f in (self.finish or (n - 1,)))
        setv(self, "finish", finish)
        if self.pair is None:
            pair = np.arange(n, dtype=np.int64)
            pair[0] = -1
            pair[list(finish)] = -1
        else:
            pair = _as_vector("pair", self.pair, n, dtype=np.int64)
        setv(self, "pair", pair)
        t_max = float(self.t_max)
        if math.isnan(t_max):
            t_max = float(self.close[list(finish)].max()) if finish else math.nan
        setv(self, "t_max", t_max)
        setv(self, "start_time", float(self.start_time))
        _validate(self)

    # ------------------------------------------------------------------ structure
    @property
    def n(self) -> int:
        """Number of vertices (start, customers and finishes)."""
        return int(self.open.shape[0])

    @property
    def is_finish(self) -> NDArray[np.bool_]:
        """Boolean mask of the finish vertices."""
        m = np.zeros(self.n, dtype=bool)
        m[list(self.finish)] = True
        return m

    @property
    def customers(self) -> NDArray[np.int64]:
        """Indices of the customer (sweep-line) vertices, ascending."""
        m = ~self.is_finish
        m[0] = False
        return np.flatnonzero(m)

    @property
    def finish_order(self) -> tuple[int, ...]:
        """Finish vertices by increasing penalty P_f of (5.11): close time, then index."""
        return tuple(sorted(self.finish, key=lambda f: (self.finish_close(f), f)))

    def finish_rank(self, f: int) -> int:
        """Penalty rank of finish ``f`` (1 = smallest penalty), see (5.11)."""
        return self.finish_order.index(f) + 1

    def finish_close(self, f: int) -> float:
        """Latest finish time at finish ``f``: ``min(close[f], t_max)`` ((5.3), (5.13))."""
        return min(float(self.close[f]), self.t_max)

    @property
    def reward_total(self) -> float:
        """R_T, the sum of all rewards (section 5.4.4)."""
        return float(self.reward.sum())

    def with_changes(self, **changes: Any) -> OPTWInstance:
        """Return a copy with some fields replaced (validated again)."""
        kw = {k: getattr(self, k) for k in ("open", "close", "service", "reward", "travel",
                                            "pair", "finish", "t_max", "start_time", "name")}
        kw.update(changes)
        return OPTWInstance(**kw)

    def subgraph(self, keep: Sequence[int] | NDArray[Any], **changes: Any) -> OPTWInstance:
        """Induced sub-instance on the vertices ``keep`` (start first, finishes last).

        ``keep`` must start with 0; finishes of the result are those in ``keep``. The
        returned instance renumbers vertices in the order of ``keep``.
        """
        keep = np.asarray(keep, dtype=np.int64)
        if keep.size < 2 or keep[0] != 0:
            raise InputError("a subgraph must keep the start vertex first and one more vertex")
        pos = {int(v): i for i, v in enumerate(keep)}
        fin = tuple(pos[f] for f in self.finish if f in pos)
        kw: dict[str, Any] = dict(
            open=self.open[keep], close=self.close[keep], service=self.service[keep],
            reward=self.reward[keep], travel=self.travel[np.ix_(keep, keep)],
            pair=self.pair[keep], finish=fin, t_max=self.t_max, start_time=self.start_time,
            name=self.name)
        kw.update(changes)
        return OPTWInstance(**kw)

    # --------------------------------------------------------------- 5.3.2 edges
    def admissible_edges(self, open_: ArrayLike | None = None,
                         close_: ArrayLike | None = None) -> NDArray[np.bool_]:
        """Edges of the graph G of section 5.3.2.

        ``a -> b`` is admissible iff ``a`` and ``b`` do not represent the same sweep line
        and ``a_open + s_a + t_ab <= b_close``. The start has open time ``start_time``;
        a finish has close time ``min(close_f, t_max)``. No edge enters the start or
        leaves a finish, and there are no self-loops.

        Parameters
        ----------
        open_, close_ : array_like, optional
            Windows to use instead of the instance's (e.g. tightened ones).

        Returns
        -------
        ndarray of bool, shape (n, n)
        """
        o = np.array(self.open if open_ is None else open_, dtype=float)
        c = np.array(self.close if close_ is None else close_, dtype=float)
        o[0] = self.start_time
        fin = list(self.finish)
        c[fin] = np.minimum(c[fin], self.t_max)
        with np.errstate(invalid="ignore"):
            ok: NDArray[np.bool_] = (o + self.service)[:, None] + self.travel <= c[None, :] + TIME_TOL
        same = (self.pair[:, None] == self.pair[None, :]) & (self.pair[:, None] >= 0)
        ok &= ~same & np.isfinite(self.travel)
        np.fill_diagonal(ok, False)
        ok[:, 0] = False
        ok[fin, :] = False
        return ok

    def completion_times(self) -> NDArray[np.float64]:
        """Least time from the *start of service* at each vertex to the arrival at a finish.

        ``tail[i, k]`` is the shortest path from ``i`` to finish ``self.finish[k]`` with arc
        weights ``s_a + t_ab`` (Floyd–Warshall, so valid without the triangle inequality).
        """
        from scipy.sparse.csgraph import csgraph_from_dense, dijkstra

        w = self.service[:, None] + self.travel
        np.fill_diagonal(w, np.inf)
        fin = list(self.finish)
        if np.any(w < 0):  # negative arc weights (never from our readers): Floyd–Warshall
            np.fill_diagonal(w, 0.0)
            d = w.copy()
            for k in range(self.n):
                np.minimum(d, d[:, k:k + 1] + d[k:k + 1, :], out=d)
            return d[:, fin]
        # Dijkstra from each finish over the reversed arcs: O(|F| n^2), not Floyd-Warshall's
        # O(n^3) (6000 customers took minutes before any solver started). A weight of 0 is an
        # arc (null_value=inf marks the missing ones).
        graph = csgraph_from_dense(w.T, null_value=np.inf)
        out: NDArray[np.float64] = dijkstra(graph, directed=True, indices=fin).T
        return out

    def tightened_windows(self, max_rounds: int = 50) -> TightWindows:
        """Tighten the windows by propagation; no feasible route is lost.

        Computed once per instance and number of rounds (the instance's arrays are read-only,
        so is the result): every solver and the model builders ask for it, and at thousands
        of customers each computation is O(rounds · n²).

        Lower bounds: ``o'_j = max(o_j, min_i (o'_i + s_i + t_ij))`` over admissible
        predecessors ``i`` (the service at ``j`` cannot start before the earliest arrival).
        Upper bounds: ``c'_i = min(c_i, max_j (c'_j - s_i - t_ij))`` over admissible
        successors, and ``c'_i <= max_f (min(c_f, T_max) - d(i, f))`` with ``d`` the
        shortest completion time (:meth:`completion_times`): after the service at ``i``
        the route must still reach a finish. A customer with ``o' > c'`` (or no admissible
        predecessor/successor) is dead. A finish's close is at most
        :meth:`finish_close` (``min(close[f], t_max)``).
        """
        cached = self._tight_cache.get(max_rounds)
        if cached is not None:
            return cached
        tw = _propagate_windows(self, max_rounds)
        self._tight_cache[max_rounds] = tw
        return tw

    # ----------------------------------------------------------------------- JSON
    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON representation (``inf`` travel times become ``null``)."""
        travel = [[None if not math.isfinite(x) else float(x) for x in row]
                  for row in self.travel.tolist()]
        return {
            "format": JSON_FORMAT, "version": _JSON_VERSION, "name": self.name,
            "open": self.open.tolist(), "close": self.close.tolist(),
            "service": self.service.tolist(), "reward": self.reward.tolist(),
            "travel": travel, "pair": self.pair.tolist(), "finish": list(self.finish),
            "t_max": self.t_max, "start_time": self.start_time,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> OPTWInstance:
        """Inverse of :meth:`to_dict`; raises :class:`FileFormatError` on a bad document."""
        if not isinstance(data, dict) or data.get("format") != JSON_FORMAT:
            raise FileFormatError(f"not an {JSON_FORMAT} JSON document")
        if data.get("version") != _JSON_VERSION:
            raise FileFormatError(f"unsupported {JSON_FORMAT} version {data.get('version')!r}")
        for key in ("open", "close", "service", "reward", "travel", "t_max", "start_time"):
            if has_bool(data.get(key)):
                raise FileFormatError(f"{JSON_FORMAT} '{key}' must hold numbers, not booleans")
        try:
            travel = np.array([[math.inf if x is None else x for x in row]
                               for row in data["travel"]], dtype=float)
            return cls(open=data["open"], close=data["close"], service=data["service"],
                       reward=data["reward"], travel=travel, pair=data["pair"],
                       finish=tuple(data["finish"]), t_max=data["t_max"],
                       start_time=data.get("start_time", 0.0), name=data.get("name", ""))
        except InputError:
            raise
        except (KeyError, TypeError, ValueError, OverflowError) as exc:
            raise FileFormatError(f"malformed {JSON_FORMAT} document: {type(exc).__name__}: {exc}"
                                  ) from None

    def save_json(self, path: str | Path) -> None:
        """Write the instance as plain JSON (atomically)."""
        write_text_atomic(path, json.dumps(self.to_dict()))

    @classmethod
    def load_json(cls, path: str | Path) -> OPTWInstance:
        """Read an instance written by :meth:`save_json`."""
        try:
            data = parse_json(read_input_text(path, "OPTW instance"), str(path))
        except json.JSONDecodeError as exc:
            raise FileFormatError(f"{path}: invalid JSON ({exc.msg} at line {exc.lineno})") from None
        return cls.from_dict(data)


def _validate(inst: OPTWInstance) -> None:
    """Raise :class:`InputError` unless ``inst`` is a well-formed instance.

    Its fields are already converted by ``__post_init__``.
    """
    n = inst.n
    fin = inst.finish
    if len(set(fin)) != len(fin):
        raise InputError(f"finish vertices must be distinct, got {fin}")
    if any(f <= 0 or f >= n for f in fin):
        raise InputError(f"finish vertices must be in 1..{n - 1}, got {fin}")
    for nm in ("open", "close", "service", "reward"):
        arr = getattr(inst, nm)
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{nm} must be finite, got a non-finite value at vertex "
                             f"{int(np.flatnonzero(~np.isfinite(arr))[0])}")
    if np.any(inst.service < 0):
        raise InputError(f"service times must be >= 0 (vertex {int(np.argmin(inst.service))})")
    if np.any(inst.reward < 0):
        raise InputError(f"rewards must be >= 0 (vertex {int(np.argmin(inst.reward))})")
    cust = inst.customers
    bad = cust[inst.open[cust] > inst.close[cust]]
    if bad.size:
        raise InputError(f"vertex {int(bad[0])} opens after it closes "
                         f"({inst.open[bad[0]]} > {inst.close[bad[0]]})")
    off = ~np.eye(n, dtype=bool)
    if np.any(np.isnan(inst.travel)) or np.any(inst.travel[off] < 0):
        raise InputError("travel times must be >= 0 (inf for a missing edge), not NaN")
    ends = [0, *fin]
    if np.any(inst.reward[ends] != 0):
        raise InputError("start and finish vertices must have reward 0")
    if np.any(inst.pair[ends] != -1):
        raise InputError("start and finish vertices must have pair -1")
    if np.any(inst.pair < -1):
        raise InputError("pair indices must be >= -1")
    if not math.isfinite(inst.t_max) or not math.isfinite(inst.start_time):
        raise InputError("t_max and start_time must be finite")
    if inst.t_max < inst.start_time:
        raise InputError(f"t_max ({inst.t_max}) is before start_time ({inst.start_time})")


def _propagate_windows(inst: OPTWInstance, max_rounds: int) -> TightWindows:
    """The propagation of :meth:`OPTWInstance.tightened_windows` (uncached)."""
    n = inst.n
    cust = inst.customers
    fin = list(inst.finish)
    o = inst.open.astype(float).copy()
    c = inst.close.astype(float).copy()
    o[0] = c[0] = inst.start_time
    c[fin] = np.minimum(c[fin], inst.t_max)
    tail = inst.completion_times()
    fclose = c[fin]
    latest = np.max(fclose[None, :] - tail, axis=1)
    c[cust] = np.minimum(c[cust], latest[cust])
    alive = np.ones(n, dtype=bool)
    st = inst.service[:, None] + inst.travel
    for _ in range(max_rounds):
        alive[cust] &= o[cust] <= c[cust] + TIME_TOL
        adm = inst.admissible_edges(o, c) & alive[:, None] & alive[None, :]
        with np.errstate(invalid="ignore"):
            earliest = np.where(adm, o[:, None] + st, np.inf).min(axis=0)
            latest_succ = np.where(adm, c[None, :] - st, -np.inf).max(axis=1)
        new_o = o.copy()
        new_c = c.copy()
        new_o[cust] = np.maximum(o[cust], earliest[cust])
        new_c[cust] = np.minimum(c[cust], latest_succ[cust])
        new_o[fin] = np.maximum(o[fin], earliest[fin])
        alive[cust] &= np.isfinite(new_o[cust]) & np.isfinite(new_c[cust])
        new_o[~alive] = o[~alive]
        new_c[~alive] = c[~alive]
        if np.allclose(new_o, o, rtol=0, atol=1e-9) and np.allclose(new_c, c, rtol=0,
                                                                    atol=1e-9):
            break
        o, c = new_o, new_c
    alive[cust] &= o[cust] <= c[cust] + TIME_TOL
    fin_arr = np.asarray(fin, dtype=np.int64)
    dead_f = ~np.isfinite(o[fin_arr]) | (o[fin_arr] > c[fin_arr] + TIME_TOL)
    alive[fin_arr] = ~dead_f
    o[fin_arr[dead_f]] = np.minimum(inst.open[fin_arr[dead_f]], c[fin_arr[dead_f]])
    for a in (o, c, alive):
        a.setflags(write=False)
    return TightWindows(open=o, close=c, alive=alive)


def _decimal_scale(values: NDArray[Any], max_digits: int) -> int | None:
    vals = values[np.isfinite(values)]
    for k in range(max_digits + 1):
        s = 10.0**k
        scaled = vals * s
        if np.all(np.abs(scaled - np.round(scaled)) <= 1e-6):
            return int(s)
    return None


def reward_resolution(reward: ArrayLike, max_digits: int = 6) -> float | None:
    """Smallest positive difference two reward sums can have, or None if not quantised.

    Rewards that are multiples of ``10**-k`` (k <= ``max_digits``) give the resolution
    ``gcd / 10**k``. The finish penalties of (5.11) are chosen below this value so that
    they never trade reward.
    """
    r = np.asarray(reward, dtype=float)
    r = r[r > 0]
    if r.size == 0:
        return 1.0
    s = _decimal_scale(r, max_digits)
    if s is None:
        return None
    ints = np.round(r * s).astype(np.int64)
    return float(np.gcd.reduce(ints)) / s


def time_scale(inst: OPTWInstance, max_digits: int = 4) -> int | None:
    """Power of ten that makes every time of ``inst`` an integer, or None.

    Used by integer-time backends (CP-SAT): with this scale the integer model is exact.
    """
    vals = np.concatenate([inst.open, inst.close, inst.service, inst.travel.ravel(),
                           [inst.start_time, inst.t_max]])
    return _decimal_scale(vals, max_digits)
