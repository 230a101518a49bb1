"""The result type shared by every OPTW method (backends, heuristic, partitioning)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from aheadcover.optw.feasibility import RouteEvaluation

__all__ = ["STATUSES", "PhaseRecord", "Solution"]

#: ``optimal``: every requested phase proven optimal. ``feasible-time-limit``: a time
#: limit stopped a phase; the route is the best found. ``feasible``: a feasible route
#: without optimality proof for another reason (heuristic, limited-loss partitioning,
#: inexact integer scaling). ``infeasible``: proven to have no feasible route.
#: ``error``: the backend failed or returned a route the checker rejects.
STATUSES = ("optimal", "feasible-time-limit", "feasible", "infeasible", "error")


@dataclass(frozen=True)
class PhaseRecord:
    """Outcome of one phase of the hierarchical solve (section 5.3.3).

    ``objective`` and ``bound`` are in the units of that phase's objective (reward for
    ``"reward"``, seconds for ``"length"`` and ``"idle"``).
    """

    name: str
    status: str
    objective: float
    bound: float
    runtime_s: float

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dictionary."""
        return {"name": self.name, "status": self.status, "objective": _num(self.objective),
                "bound": _num(self.bound), "runtime_s": self.runtime_s}


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True)
class Solution:
    """A checked solution of an OPTW instance.

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`.
    reward : float
        Collected reward (5.1) of ``route`` (re-evaluated by the feasibility checker).
    length : float
        Path length (5.10) [s].
    route : tuple of int
        Vertex indices, start first, finish last; empty if there is none.
    arrival_times, start_times : tuple of float
        Arrival and (earliest) service start per route vertex [s].
    finish_time : float
        Service start at the finish [s].
    bound : float
        Proven upper bound on the reward (``inf`` if none).
    gap : float
        ``(bound - reward) / bound`` (0 when ``bound`` is 0); ``inf`` without a bound.
    runtime_s : float
        Wall-clock time of the whole solve [s].
    backend, method : str
        Backend name and formulation / algorithm used.
    phases : tuple of PhaseRecord
    message : str
        Why the status is not ``optimal``, or other remarks.
    info : dict
        Statistics of the solve; :func:`~aheadcover.optw.solve.solve` and the partitioning
        methods of :mod:`aheadcover.optw.partition` fill ``subgraphs``,
        ``subgraph_vertices``, ``subgraph_variables``, ``max_subgraph_vertices``,
        ``max_subgraph_variables`` (the thesis MILP of 5.3.3, as Table 5.1's "Vars") and
        ``max_subgraph_variables_strong`` (see :func:`~aheadcover.optw.sizes.model_sizes`).
    """

    status: str
    reward: float
    length: float
    route: tuple[int, ...]
    arrival_times: tuple[float, ...]
    start_times: tuple[float, ...]
    finish_time: float
    bound: float
    gap: float
    runtime_s: float
    backend: str
    method: str
    phases: tuple[PhaseRecord, ...] = field(default=())
    message: str = ""
    info: dict[str, Any] = field(default_factory=dict, hash=False)

    @property
    def feasible(self) -> bool:
        """True iff the solution carries a checked feasible route."""
        return self.status in ("optimal", "feasible-time-limit", "feasible")

    @classmethod
    def from_evaluation(cls, ev: RouteEvaluation | None, *, status: str, bound: float,
                        runtime_s: float, backend: str, method: str,
                        phases: tuple[PhaseRecord, ...] = (), message: str = "",
                        info: dict[str, Any] | None = None) -> Solution:
        """Build a solution from a checked route evaluation (or ``None`` for no route)."""
        info = dict(info or {})
        if ev is not None and not ev.feasible:
            status = "error"
            message = "; ".join(("route rejected by the feasibility checker", *ev.violations,
                                 message)).rstrip("; ")
        if ev is None or not ev.feasible:
            return cls(status=status, reward=0.0, length=math.nan, route=(), arrival_times=(),
                       start_times=(), finish_time=math.nan, bound=bound, gap=math.inf,
                       runtime_s=runtime_s, backend=backend, method=method, phases=phases,
                       message=message, info=info)
        if status == "optimal":
            bound = min(bound, ev.reward) if math.isfinite(bound) else ev.reward
        gap = (0.0 if bound <= 0 else max(0.0, (bound - ev.reward) / bound)) \
            if math.isfinite(bound) else math.inf
        return cls(status=status, reward=ev.reward, length=ev.length, route=ev.route,
                   arrival_times=tuple(float(x) for x in ev.arrival),
                   start_times=tuple(float(x) for x in ev.start), finish_time=ev.finish_time,
                   bound=bound, gap=gap, runtime_s=runtime_s, backend=backend, method=method,
                   phases=phases, message=message, info=info)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dictionary (non-finite numbers become ``null``)."""
        return {
            "status": self.status, "reward": self.reward, "length": _num(self.length),
            "route": list(self.route), "arrival_times": list(self.arrival_times),
            "start_times": list(self.start_times), "finish_time": _num(self.finish_time),
            "bound": _num(self.bound), "gap": _num(self.gap), "runtime_s": self.runtime_s,
            "backend": self.backend, "method": self.method,
            "phases": [p.to_dict() for p in self.phases], "message": self.message,
            "info": _json_info(self.info),
        }


def _json_info(value: Any) -> Any:
    """``info`` as plain JSON (numpy scalars to Python numbers, non-finite floats to None)."""
    if isinstance(value, dict):
        return {str(k): _json_info(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_info(v) for v in value]
    if hasattr(value, "item") and callable(value.item):
        value = value.item()
    if isinstance(value, float):
        return _num(value)
    return value
