"""The backend contract and the phase loop every backend shares.

What every backend is (:class:`Backend`), declares (:class:`Option`), receives
(:class:`SolveRequest`) and returns (:class:`BackendOutcome`), and the hierarchical phase loop
they share (:func:`run_phases`).
"""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from aheadcover.errors import ParameterError
from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.solution import PhaseRecord

__all__ = ["WARM_START_OPTIONS", "Backend", "BackendOutcome", "EngineResult", "Option",
           "PhaseEngine", "ProgressFn", "SolveRequest", "check_options", "run_phases"]

#: Progress hook: called with one dict per event (``{"event": ..., ...}``).
ProgressFn = Callable[[dict[str, Any]], None]


@dataclass(frozen=True)
class Option:
    """One backend-specific option of :func:`aheadcover.optw.solve` (its ``**options``).

    ``default`` is what the backend uses when the option is not given (None: computed, as
    ``description`` says); ``choices`` lists the accepted values of a ``str`` option.
    """

    type: type
    default: Any
    description: str
    choices: tuple[str, ...] = ()

    def check(self, name: str, value: Any) -> None:
        """Raise :class:`ParameterError` if ``value`` is not of this option's type."""
        if self.type is float:
            ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
        elif self.type is int:
            ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
        else:
            ok = isinstance(value, self.type)
        if not ok:
            raise ParameterError(f"{name} must be of type {self.type.__name__}, got {value!r}")
        if self.choices and value not in self.choices:
            allowed = ", ".join(repr(c) for c in self.choices)
            raise ParameterError(f"{value!r} is not a valid {name}, must be one of {allowed}")


#: The options of the ILS warm start that :func:`aheadcover.optw.solve` runs before every
#: backend but the heuristic (each such backend declares them among its ``OPTIONS``).
WARM_START_OPTIONS: dict[str, Option] = {
    "ils_time_s": Option(float, None, "seconds of the ILS warm start "
                                      "(default min(2 s, 10 % of the time limit))"),
    "max_no_improve": Option(int, 150, "the warm start's ILS stops after this many shakes "
                                       "without improvement"),
}


def check_options(backend: str, options: Mapping[str, Any],
                  declared: Mapping[str, Option]) -> dict[str, Any]:
    """``options`` as a dict if ``backend`` declares every one and each has its type.

    Else :class:`ParameterError` naming the backend and listing the options it accepts.
    """
    unknown = [name for name in options if name not in declared]
    if unknown:
        accepted = ", ".join(declared)
        raise ParameterError(
            f"unknown option{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(repr(u) for u in unknown)} for backend {backend!r}; it accepts "
            + (accepted if accepted else "no options"))
    for name, value in options.items():
        declared[name].check(f"option {name!r} of backend {backend!r}", value)
    return dict(options)


@dataclass(frozen=True)
class SolveRequest:
    """Options of one solve, as validated by :func:`aheadcover.optw.solve`.

    ``deadline`` is a :func:`time.monotonic` value; ``warm_route`` a feasible route to
    start from (or None).
    """

    formulation: str
    time_limit_s: float
    phases: tuple[str, ...]
    seed: int
    threads: int
    deadline: float
    warm_route: tuple[int, ...] | None = None
    progress: ProgressFn | None = None
    options: dict[str, Any] = field(default_factory=dict)

    def remaining(self) -> float:
        """Seconds left until the deadline (>= 0)."""
        return max(0.0, self.deadline - time.monotonic())

    def notify(self, **event: Any) -> None:
        """Send an event to the progress hook, if any."""
        if self.progress is not None:
            self.progress(event)


@dataclass(frozen=True)
class BackendOutcome:
    """What a backend returns before the driver checks the route.

    ``status`` is one of the solution statuses; ``reward_bound`` a proven upper bound on
    the reward (``inf`` if none).
    """

    route: tuple[int, ...] | None
    status: str
    reward_bound: float
    method: str
    phases: tuple[PhaseRecord, ...] = ()
    message: str = ""


@dataclass(frozen=True)
class EngineResult:
    """Result of one phase run by an engine.

    ``status``: ``"optimal"``, ``"time-limit"``, ``"infeasible"`` or ``"error"``.
    """

    status: str
    objective: float
    bound: float
    route: list[int] | None
    message: str = ""


@runtime_checkable
class Backend(Protocol):
    """What a backend module provides; :mod:`.registry` imports it only when it is used.

    ``FORMULATIONS`` are its accepted ``formulation`` values, ``OPTIONS`` the keyword options
    of :func:`aheadcover.optw.solve` it reads (anything else is refused before it runs).
    """

    @property
    def NAME(self) -> str:
        """The backend's name, the ``backend`` value that selects it."""
        ...

    @property
    def FORMULATIONS(self) -> tuple[str, ...]:
        """The ``formulation`` values the backend accepts."""
        ...

    @property
    def DEFAULT_FORMULATION(self) -> str:
        """The formulation used when the caller gives none."""
        ...

    @property
    def OPTIONS(self) -> Mapping[str, Option]:
        """The keyword options of :func:`aheadcover.optw.solve` the backend reads, by name."""
        ...

    def solve(self, instance: OPTWInstance, request: SolveRequest) -> BackendOutcome:
        """Solve ``instance`` as ``request`` asks (the driver checks the route)."""
        ...


class PhaseEngine(Protocol):
    """A model held by a backend that can run the phases of 5.3.3 one after the other."""

    #: False when the backend's model is only a restriction of the instance (then an
    #: "optimal" answer of the backend is not a proof for the instance).
    exact: bool

    def run(self, phase: str, time_limit_s: float) -> EngineResult:
        """Optimise phase ``phase`` within ``time_limit_s`` seconds."""
        ...

    def fix(self, phase: str, value: float) -> None:
        """Keep the achieved value of ``phase`` as a constraint ((5.9) and its analogues)."""
        ...

    def hint(self, route: Sequence[int]) -> None:
        """Offer a feasible route as a starting solution."""
        ...

    def reward_bound(self, objective_bound: float) -> float:
        """Upper bound on the reward implied by a bound on the phase-1 objective."""
        ...


def run_phases(engine: PhaseEngine, inst: OPTWInstance, req: SolveRequest,
               method: str) -> BackendOutcome:
    """Run the requested phases in order, each fixed before the next (section 5.3.3).

    A phase that stops at its time limit ends the sequence: the remaining phases are
    recorded as ``skipped`` and the outcome is ``feasible-time-limit``.
    """
    route: tuple[int, ...] | None = req.warm_route
    if route is not None:
        engine.hint(route)
    records: list[PhaseRecord] = []
    reward_bound = math.inf
    status = "optimal" if engine.exact else "feasible"
    message = "" if engine.exact else "the backend's integer model is a conservative " \
        "restriction of the instance (inexact time scaling): no optimality proof"
    for k, name in enumerate(req.phases):
        left = req.remaining()
        if left <= 0.0:
            records.extend(PhaseRecord(p, "skipped", math.nan, math.nan, 0.0)
                           for p in req.phases[k:])
            status = "feasible-time-limit" if route is not None else "error"
            message = f"time limit reached before phase {name!r}"
            break
        req.notify(event="phase-start", phase=name, time_left_s=left)
        t0 = time.monotonic()
        res = engine.run(name, left)
        dt = time.monotonic() - t0
        records.append(PhaseRecord(name, res.status, res.objective, res.bound, dt))
        req.notify(event="phase-end", phase=name, status=res.status, objective=res.objective,
                   bound=res.bound, runtime_s=dt)
        if name == "reward":
            reward_bound = engine.reward_bound(res.bound)
        if res.status == "infeasible":
            if name == "reward":
                return BackendOutcome(None, "infeasible", -math.inf, method, tuple(records),
                                      res.message or "no feasible route")
            # An earlier phase already returned a checked route, so a later phase that the
            # solver calls infeasible (a numerical artefact of fixing an objective within
            # the MIP tolerances) must not throw that route away: keep it, without claiming
            # the later phases' optimality.
            if route is None:
                return BackendOutcome(None, "error", reward_bound, method, tuple(records),
                                      f"phase {name!r} infeasible after fixing earlier phases")
            records.extend(PhaseRecord(p, "skipped", math.nan, math.nan, 0.0)
                           for p in req.phases[k + 1:])
            status = "feasible"
            message = (f"phase {name!r} reported infeasible after fixing the earlier phases "
                       f"(solver tolerances); the route of phase {req.phases[k - 1]!r} is kept")
            break
        if res.status == "error":
            return BackendOutcome(route, "error", reward_bound, method, tuple(records),
                                  res.message)
        if res.route is not None:
            route = tuple(res.route)
        if res.status != "optimal":
            records.extend(PhaseRecord(p, "skipped", math.nan, math.nan, 0.0)
                           for p in req.phases[k + 1:])
            status = "feasible-time-limit" if route is not None else "error"
            message = f"time limit in phase {name!r}" + ("" if route is not None
                                                         else " before any solution")
            break
        if k + 1 < len(req.phases):
            engine.fix(name, res.objective)
            if route is not None:
                engine.hint(route)
    return BackendOutcome(route, status, reward_bound, method, tuple(records), message)
