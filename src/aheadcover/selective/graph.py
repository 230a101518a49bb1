"""The OPTW graph of thesis ch. 5.3.2, as a plain value type.

Vertices (Fig. 5.3): ``v_0`` is the start (the ground vehicle's start, where the UAV takes
off at ``t = 0``), sweep line ``L_i`` (``i = 1 … n``) gives the two directed vertices
``v_{2i−1}`` (flown start → end) and ``v_{2i}`` (end → start), and ``v_{N+1}``
(``N = 2n``) is the finish (the route's end, reached by the ground vehicle at
``T_max = L / V_gv``). Per vertex: window ``[o, c]`` of the service start, service time
``s = |L| / V_uav`` and reward ``R``.

Travel ``t_ab`` is from the *end* of ``a``'s line to the *start* of ``b``'s, at ``V_uav``:
a Dubins path by default (``travel='dubins'``, turning radius ``turn_radius_m``: §2.2 says the
thesis's travel costs include 1 m radius turns) leaving ``a`` along its direction of flight and
entering ``b`` along its own, or straight (``travel='straight'``). The start and finish have
no heading, so legs from the start and into the finish are straight.

Edge ``a → b`` exists iff ``a`` and ``b`` are different lines (and ``a ≠ b``), ``b`` is not
the start, ``a`` is not the finish, and ``o_a + s_a + t_ab <= c_b`` (5.3.2), with
``o = s = 0`` at the start and ``c = T_max`` at the finish.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.defaults import (
    SELECTIVE_D_M,
    SELECTIVE_FOOTPRINT_M,
    SELECTIVE_GV_SPEED_MPS,
    SELECTIVE_TURN_RADIUS_M,
    SELECTIVE_UAV_SPEED_MPS,
)
from aheadcover.errors import (
    FileFormatError,
    InputError,
    ParameterError,
    check_choice,
    check_positive,
)
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.inputs import parse_json, read_input_text
from aheadcover.selective.windows import SweepLines

if TYPE_CHECKING:
    from aheadcover.optw.instance import OPTWInstance

__all__ = ["GRAPH_FORMAT", "TRAVEL_MODELS", "SelectiveGraph", "build_graph", "load_instance"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

GRAPH_FORMAT = "aheadcover-selective-graph"
_GRAPH_VERSION = 1
#: Travel-time models between sweep lines.
TRAVEL_MODELS = ("straight", "dubins")


def _vec(name: str, value: ArrayLike, n: int | None, dtype: type = float) -> NDArray[Any]:
    try:
        arr: NDArray[Any] = np.array(value, dtype=dtype)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numeric") from None
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        raise InputError(f"{name} must be a vector of {n} entries, got shape {arr.shape}")
    arr.setflags(write=False)
    return arr


def _mat(name: str, value: ArrayLike, shape: tuple[int, ...]) -> FloatArray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numeric") from None
    if arr.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class SelectiveGraph:
    """Directed OPTW graph of the sweep lines (ch. 5.3.2).

    Parameters
    ----------
    open_s, close_s : (N+2,) arrays
        Window ``[o, c]`` of the service start [s].
    service_s : (N+2,) array
        Service time ``s`` [s] (0 at start and finish).
    reward : (N+2,) array
        Reward ``R`` (hidden cells; 0 at start and finish).
    travel_s : (N+2, N+2) array
        ``t_ab`` [s] from the end of ``a`` to the start of ``b`` (finite; the diagonal 0).
    pair : (N+2,) int array
        Sweep-line index (0-based) of each vertex, -1 for start and finish.
    entry_m, exit_m : (N+2, 2) arrays
        Where the service starts and ends [m].
    heading_rad : (N+2,) array
        Direction of flight along the line [rad] (NaN at start and finish).
    t_max_s : float
        Time budget ``T_max`` [s]: the ground vehicle's arrival at the finish.
    uav_speed_mps, gv_speed_mps, d_m, footprint_m : float
        The parameters the graph was built with.
    travel_model : {'straight', 'dubins'}
    turn_radius_m : float
        Dubins turning radius [m] (used when ``travel_model == 'dubins'``).
    name : str
    info : dict
        Free-form provenance (sizes of the stages, parameters).
    """

    open_s: FloatArray
    close_s: FloatArray
    service_s: FloatArray
    reward: FloatArray
    travel_s: FloatArray
    pair: IntArray
    entry_m: FloatArray
    exit_m: FloatArray
    heading_rad: FloatArray
    t_max_s: float
    uav_speed_mps: float
    gv_speed_mps: float = SELECTIVE_GV_SPEED_MPS
    d_m: float = SELECTIVE_D_M
    footprint_m: float = SELECTIVE_FOOTPRINT_M
    travel_model: str = "straight"
    turn_radius_m: float = SELECTIVE_TURN_RADIUS_M
    name: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        setv = object.__setattr__
        o = _vec("open_s", self.open_s, None)
        n = o.shape[0]
        if n < 2 or n % 2:
            raise InputError(f"a graph has a start, a finish and two vertices per line; got "
                             f"{n} vertices")
        setv(self, "open_s", o)
        for nm in ("close_s", "service_s", "reward"):
            setv(self, nm, _vec(nm, getattr(self, nm), n))
        setv(self, "pair", _vec("pair", self.pair, n, dtype=np.int64))
        setv(self, "heading_rad", _vec("heading_rad", self.heading_rad, n))
        setv(self, "travel_s", _mat("travel_s", self.travel_s, (n, n)))
        setv(self, "entry_m", _mat("entry_m", self.entry_m, (n, 2)))
        setv(self, "exit_m", _mat("exit_m", self.exit_m, (n, 2)))
        check_choice("travel model", self.travel_model, TRAVEL_MODELS)
        for nm in ("t_max_s", "uav_speed_mps", "gv_speed_mps", "d_m", "footprint_m",
                   "turn_radius_m"):
            setv(self, nm, float(getattr(self, nm)))
        for nm in ("open_s", "close_s", "service_s", "reward", "travel_s"):
            if not np.all(np.isfinite(getattr(self, nm))):
                raise InputError(f"{nm} must be finite")
        if not math.isfinite(self.t_max_s):
            raise InputError("t_max_s must be finite")
        lines = np.arange(1, n - 1)
        expect = np.concatenate([[-1], (lines - 1) // 2, [-1]])
        if not np.array_equal(self.pair, expect):
            raise InputError("pair must be -1, 0, 0, 1, 1, …, -1 (two vertices per line)")
        if np.any(self.open_s[lines] >= self.close_s[lines]):
            k = int(lines[np.argmax(self.open_s[lines] >= self.close_s[lines])])
            raise InputError(f"vertex {k} has o >= c ({self.open_s[k]} >= {self.close_s[k]})")

    # ------------------------------------------------------------------ structure
    @property
    def n_vertices(self) -> int:
        """All vertices, start and finish included (``N + 2``)."""
        return int(self.open_s.shape[0])

    @property
    def n_lines(self) -> int:
        """Number of sweep lines ``n`` (two directed vertices each)."""
        return (self.n_vertices - 2) // 2

    @property
    def start(self) -> int:
        """The start vertex ``v_0``: 0."""
        return 0

    @property
    def finish(self) -> int:
        """The finish vertex ``v_{N+1}``: the last one."""
        return self.n_vertices - 1

    @property
    def edges(self) -> NDArray[np.bool_]:
        """``(N+2, N+2)`` admissible edges of 5.3.2: ``o_a + s_a + t_ab <= c_b``."""
        n = self.n_vertices
        o = self.open_s.copy()
        o[0] = 0.0
        c = self.close_s.copy()
        c[-1] = min(c[-1], self.t_max_s)
        ok = (o + self.service_s)[:, None] + self.travel_s <= c[None, :]
        same = (self.pair[:, None] == self.pair[None, :]) & (self.pair[:, None] >= 0)
        ok &= ~same
        np.fill_diagonal(ok, False)
        ok[:, 0] = False
        ok[n - 1, :] = False
        return ok

    @property
    def n_edges(self) -> int:
        """Number of admissible edges (:attr:`edges`)."""
        return int(self.edges.sum())

    @property
    def line_length_m(self) -> FloatArray:
        """Length of each vertex's line [m] (0 at start and finish)."""
        length: FloatArray = np.hypot(*(self.exit_m - self.entry_m).T)
        return length

    def summary(self) -> dict[str, Any]:
        """Sizes for reports: vertices, lines, edges, total reward."""
        return {"vertices": self.n_vertices, "sweep_lines": self.n_lines,
                "edges": self.n_edges, "reward_total": float(self.reward[1:-1:2].sum()),
                "t_max_s": self.t_max_s}

    # ------------------------------------------------------------------ conversion
    def to_optw_instance(self) -> Any:
        """The graph as an :class:`aheadcover.optw.instance.OPTWInstance`.

        Non-edges get ``inf`` travel, so the instance has exactly this graph's edges.
        Vertex 0 is the start (``start_time = 0``), the last vertex the single finish,
        ``t_max = T_max``; ``pair`` marks the two directions of each line ((5.6)).
        """
        from aheadcover.optw.instance import OPTWInstance

        travel = np.where(self.edges, self.travel_s, np.inf)
        np.fill_diagonal(travel, 0.0)
        open_ = self.open_s.copy()
        open_[0] = 0.0
        close = self.close_s.copy()
        close[-1] = min(close[-1], self.t_max_s)
        return OPTWInstance(open=open_, close=close, service=self.service_s,
                            reward=self.reward, travel=travel, pair=self.pair,
                            finish=(self.n_vertices - 1,), t_max=self.t_max_s,
                            start_time=0.0, name=self.name)

    def righini_salani_fit(self, tol_m: float = 1e-6) -> list[str]:
        """Reasons this graph cannot be written exactly in the Righini–Salani format.

        The format has one depot that is both start and end, one point per customer and
        Euclidean travel: the graph fits when the start and finish coincide, every line has
        zero length and travel is straight. An empty list means it fits.
        """
        why = []
        if np.hypot(*(self.entry_m[0] - self.entry_m[-1])) > tol_m:
            why.append("start and finish differ (the format has one depot)")
        nonzero = int(np.sum(self.line_length_m[1:-1:2] > tol_m))
        if nonzero:
            why.append(f"{nonzero} of {self.n_lines} lines have non-zero length (travel "
                       "from a line's end to another's start is not a point-to-point distance)")
        if self.travel_model != "straight":
            why.append("travel is Dubins, not Euclidean")
        return why

    def to_righini_salani(self, *, approximate: bool = False) -> str:
        """Text of the graph in the Righini–Salani OPTW format (:mod:`aheadcover.optw.io`).

        One customer per line (its two directions share a point when the graph fits).
        Coordinates are divided by ``V_uav`` so that Euclidean distance is travel time [s];
        readers truncate distances to 1 or 2 decimals, so travel times agree to that.

        Parameters
        ----------
        approximate : bool
            If the graph does not fit (:meth:`righini_salani_fit`), write it anyway: each
            line becomes a customer at its midpoint with the line's service time and its
            forward window, the depot is the start and the finish is dropped (the tour must
            return to the start by ``T_max``). Otherwise a non-fitting graph raises.

        Raises
        ------
        ParameterError
            If the graph does not fit and ``approximate`` is False.
        """
        why = self.righini_salani_fit()
        if why and not approximate:
            raise ParameterError("graph does not fit the Righini–Salani format: "
                                 + "; ".join(why) + " (pass approximate=True)")
        v = self.uav_speed_mps
        n = self.n_lines
        rows = [f"1 1 {n} 0", "0 0"]
        p0 = self.entry_m[0] / v
        rows.append(f"0 {p0[0]:.6f} {p0[1]:.6f} 0 0 0 0 0 {self.t_max_s:.6f}")
        for i in range(n):
            a = 1 + 2 * i
            mid = 0.5 * (self.entry_m[a] + self.exit_m[a]) / v
            rows.append(f"{i + 1} {mid[0]:.6f} {mid[1]:.6f} {self.service_s[a]:.6f} "
                        f"{self.reward[a]:.6g} 0 0 {self.open_s[a]:.6f} {self.close_s[a]:.6f}")
        return "\n".join(rows) + "\n"

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON representation (NaN headings become ``null``)."""
        return {
            "format": GRAPH_FORMAT, "version": _GRAPH_VERSION, "name": self.name,
            "open_s": self.open_s.tolist(), "close_s": self.close_s.tolist(),
            "service_s": self.service_s.tolist(), "reward": self.reward.tolist(),
            "travel_s": self.travel_s.tolist(), "pair": self.pair.tolist(),
            "entry_m": self.entry_m.tolist(), "exit_m": self.exit_m.tolist(),
            "heading_rad": [None if not math.isfinite(h) else h
                            for h in self.heading_rad.tolist()],
            "t_max_s": self.t_max_s, "uav_speed_mps": self.uav_speed_mps,
            "gv_speed_mps": self.gv_speed_mps, "d_m": self.d_m,
            "footprint_m": self.footprint_m, "travel_model": self.travel_model,
            "turn_radius_m": self.turn_radius_m, "info": self.info,
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "<graph>") -> SelectiveGraph:
        """Inverse of :meth:`to_dict`; raises :class:`FileFormatError` on a bad document."""
        if not isinstance(data, dict) or data.get("format") != GRAPH_FORMAT:
            raise FileFormatError(f"{source}: not an {GRAPH_FORMAT} JSON document")
        if data.get("version") != _GRAPH_VERSION:
            raise FileFormatError(f"{source}: unsupported {GRAPH_FORMAT} version "
                                  f"{data.get('version')!r}")
        try:
            heading = np.array([math.nan if h is None else h for h in data["heading_rad"]],
                               dtype=float)
            return cls(open_s=data["open_s"], close_s=data["close_s"],
                       service_s=data["service_s"], reward=data["reward"],
                       travel_s=data["travel_s"], pair=data["pair"], entry_m=data["entry_m"],
                       exit_m=data["exit_m"], heading_rad=heading, t_max_s=data["t_max_s"],
                       uav_speed_mps=data["uav_speed_mps"],
                       gv_speed_mps=data.get("gv_speed_mps", 1.0), d_m=data.get("d_m", 300.0),
                       footprint_m=data.get("footprint_m", 25.0),
                       travel_model=data.get("travel_model", "straight"),
                       turn_radius_m=data.get("turn_radius_m", 1.0),
                       name=str(data.get("name", "")), info=dict(data.get("info") or {}))
        except InputError as exc:
            raise FileFormatError(f"{source}: {exc}") from None
        except (KeyError, TypeError, ValueError, OverflowError) as exc:
            raise FileFormatError(f"{source}: malformed {GRAPH_FORMAT} document "
                                  f"({type(exc).__name__}: {exc})") from None

    def save_json(self, path: str | Path) -> None:
        """Write the graph as JSON (atomically)."""
        write_text_atomic(path, json.dumps(self.to_dict()))

    @classmethod
    def load_json(cls, path: str | Path) -> SelectiveGraph:
        """Read a graph written by :meth:`save_json`."""
        p = Path(path)
        try:
            data = parse_json(read_input_text(p, "graph"), str(p))
        except json.JSONDecodeError as exc:
            raise FileFormatError(f"{p}: invalid JSON ({exc.msg} at line {exc.lineno})") \
                from None
        return cls.from_dict(data, source=str(p))


def build_graph(lines: SweepLines, start_m: ArrayLike, finish_m: ArrayLike, t_max_s: float,
                uav_speed_mps: float = SELECTIVE_UAV_SPEED_MPS, *, travel: str = "dubins",
                turn_radius_m: float = SELECTIVE_TURN_RADIUS_M,
                gv_speed_mps: float = SELECTIVE_GV_SPEED_MPS, d_m: float = SELECTIVE_D_M,
                footprint_m: float = SELECTIVE_FOOTPRINT_M, name: str = "",
                info: dict[str, Any] | None = None) -> SelectiveGraph:
    """Assemble the OPTW graph of the sweep lines (module docstring).

    Parameters
    ----------
    lines : SweepLines
        Lines with windows, rewards and service times.
    start_m, finish_m : (2,) array_like
        Start and finish positions [m].
    t_max_s : float
        ``T_max`` [s], the finish's close time.
    uav_speed_mps : float
        ``V_uav`` [m/s].
    travel : {'straight', 'dubins'}
        Travel model between lines.
    turn_radius_m : float
        Dubins turning radius [m].
    gv_speed_mps, d_m, footprint_m : float
        Stored with the graph.
    name : str
    info : dict, optional

    Returns
    -------
    SelectiveGraph
    """
    check_choice("travel model", travel, TRAVEL_MODELS)
    v = check_positive("uav_speed_mps", uav_speed_mps)
    n = lines.n_lines
    nv = 2 * n + 2
    start = np.asarray(start_m, dtype=float).reshape(2)
    finish = np.asarray(finish_m, dtype=float).reshape(2)
    entry = np.empty((nv, 2))
    exit_ = np.empty((nv, 2))
    heading = np.full(nv, np.nan)
    open_ = np.zeros(nv)
    close = np.zeros(nv)
    service = np.zeros(nv)
    reward = np.zeros(nv)
    entry[0] = exit_[0] = start
    entry[-1] = exit_[-1] = finish
    close[-1] = float(t_max_s)
    fw = 1 + 2 * np.arange(n)
    bw = fw + 1
    entry[fw], exit_[fw] = lines.start_m, lines.end_m
    entry[bw], exit_[bw] = lines.end_m, lines.start_m
    heading[fw] = lines.angle_rad
    heading[bw] = np.mod(lines.angle_rad + np.pi, 2 * np.pi)
    open_[fw], close[fw] = lines.open_s[:, 0], lines.close_s[:, 0]
    open_[bw], close[bw] = lines.open_s[:, 1], lines.close_s[:, 1]
    service[fw] = service[bw] = lines.service_s
    reward[fw] = reward[bw] = lines.reward
    pair = np.concatenate([[-1], np.repeat(np.arange(n), 2), [-1]]).astype(np.int64)
    dist = np.hypot(exit_[:, None, 0] - entry[None, :, 0], exit_[:, None, 1] - entry[None, :, 1])
    if travel == "dubins" and n:
        from aheadcover.kinematics.dubins import dubins_length_matrix

        mid = slice(1, nv - 1)
        a = np.column_stack([exit_[mid], heading[mid]])
        b = np.column_stack([entry[mid], heading[mid]])
        dist[mid, mid] = dubins_length_matrix(a, b, check_positive("turn_radius_m",
                                                                   turn_radius_m))
    np.fill_diagonal(dist, 0.0)
    return SelectiveGraph(open_s=open_, close_s=close, service_s=service, reward=reward,
                          travel_s=dist / v, pair=pair, entry_m=entry, exit_m=exit_,
                          heading_rad=heading, t_max_s=float(t_max_s), uav_speed_mps=v,
                          gv_speed_mps=gv_speed_mps, d_m=d_m, footprint_m=footprint_m,
                          travel_model=travel, turn_radius_m=turn_radius_m, name=name,
                          info=dict(info or {}))


def load_instance(path: str | Path, fmt: str = "auto", decimals: int | None = None,
                  rounding: str | None = None) -> OPTWInstance:
    """The OPTW instance in ``path``: a benchmark file, an instance JSON or a selective graph JSON.

    ``path`` holds a Righini–Salani / Cordeau benchmark file, an :class:`OPTWInstance` JSON, or
    a selective graph JSON (``aheadcover selective graph --out``, recognised by its ``entry_m``
    field) turned into its instance.

    Parameters
    ----------
    path : str or Path
    fmt : {'auto', 'righini-salani', 'json'}
        ``'auto'``: by the suffix (:func:`~aheadcover.optw.io.instance_format`).
    decimals : int, optional
        Distance decimals of a benchmark file (default: from its name,
        :func:`~aheadcover.optw.io.distance_rule`).
    rounding : {'truncate', 'round', 'none'}, optional
        How a benchmark file's distances are rounded (default: from its name).
    """
    from aheadcover.optw.instance import OPTWInstance
    from aheadcover.optw.io import instance_format, read_optw

    if instance_format(path, fmt) == "righini-salani":
        return read_optw(path, decimals, rounding)
    try:
        keys = set(parse_json(read_input_text(path, "OPTW"), str(path)))
    except (ValueError, TypeError) as exc:
        raise FileFormatError(f"{path}: not readable JSON ({exc})") from None
    if "entry_m" in keys:  # a selective graph
        inst: OPTWInstance = SelectiveGraph.load_json(path).to_optw_instance()
        return inst
    return OPTWInstance.load_json(path)
