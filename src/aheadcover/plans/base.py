"""The planner interface, the look-ahead window and the online driver.

Every planner turns a :class:`~aheadcover.geometry.corridor.Corridor` and a UAV
speed into a :class:`~aheadcover.plans.plan.Plan`. *Online* planners (thesis
ch. 3.2, Algorithm 1) only ever see the route through a :class:`RouteWindow`
that raises :class:`~aheadcover.errors.WindowError` when asked about the route
beyond what is known; :func:`collect_commitments` advances the window as the
deadline moves, and :func:`timed_plan` times every committed segment no earlier than
the moment the information it was built from became available.
:class:`CorridorPlanner` is the base of the known-route planners (options only, one
:class:`OnlineRun` per plan, so every planner is re-entrant).

Window: at time ``t`` the UAV knows the route up to ``s_D(t) + lookahead_m``
(``s_D`` = deadline arc length). The thesis gives the UAV the window
``P(t̄), t̄ ∈ [t, t + Δt]``, i.e. ``lookahead = v_gv·Δt = f`` beyond the deadline;
see ``docs/thesis-notes.md`` for why the project's default is larger.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, cast, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import WindowError, check_choice, check_nonnegative, check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import Route
from aheadcover.plans.plan import Plan

FloatArray = NDArray[np.float64]


@runtime_checkable
class Planner(Protocol):
    """Anything that plans a UAV path over a corridor."""

    name: str

    def plan(self, corridor: Corridor, uav_speed_mps: float,
             progress: Callable[[float], None] | None = None) -> Plan:
        """A plan for ``corridor`` flown at ``uav_speed_mps`` [m/s] (``progress(fraction)``)."""
        ...


class RouteWindow:
    """Read access to the route up to ``known_m``; beyond it, :class:`WindowError`.

    ``max_queried_m`` records the farthest arc length a planner looked at, so tests
    can check that a plan never used the route beyond its window.
    """

    __slots__ = ("_route", "known_m", "max_queried_m")

    #: Slack for floating-point round-off in queries at the window edge [m].
    TOL_M = 1e-9

    def __init__(self, route: Route, known_m: float = 0.0) -> None:
        self._route = route
        self.known_m = min(float(known_m), route.length_m)
        self.max_queried_m = 0.0

    @property
    def is_complete(self) -> bool:
        """True once the whole route is known (the vehicle has announced its stop)."""
        return self.known_m >= self._route.length_m

    @property
    def route_length_m(self) -> float:
        """Total route length; only available once the window is complete."""
        if not self.is_complete:
            raise WindowError("the route length is unknown until the window reaches its end")
        return self._route.length_m

    def advance_to(self, known_m: float) -> None:
        """Extend the known route to ``known_m`` [m] (never back, never past the route's end)."""
        self.known_m = max(self.known_m, min(float(known_m), self._route.length_m))

    def _check(self, s: ArrayLike) -> FloatArray:
        s = np.asarray(s, dtype=float)
        smax = float(np.max(s)) if s.size else 0.0
        if smax > self.known_m + self.TOL_M * max(1.0, self.known_m):
            raise WindowError(f"planner asked for the route at s = {smax:.3f} m but only "
                              f"{self.known_m:.3f} m are known")
        self.max_queried_m = max(self.max_queried_m, smax)
        return s

    def frame(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, tangent, left normal at ``s`` (must be within the window)."""
        return self._route.frame(self._check(s))

    def position(self, s: ArrayLike) -> FloatArray:
        """Position at ``s`` [m] (must be within the window)."""
        return self._route.position(self._check(s))

    def curvature(self, s: ArrayLike) -> FloatArray:
        """Signed curvature at ``s`` [1/m] (must be within the window)."""
        return self._route.curvature(self._check(s))

    def subpath(self, s_a: float, s_b: float) -> ArcPath:
        """The route between ``s_a`` and ``s_b`` (both within the window)."""
        self._check([s_a, s_b])
        return self._route.path.subpath(s_a, s_b)


@dataclass(frozen=True)
class Commitment:
    """A segment an online planner has committed to.

    ``info_s`` is the arc length of route knowledge the decision needed: the
    segment cannot start before the window reached it. ``route_s`` is the route
    position the segment belongs to (a traversal's normal), where there is one; it
    can be less than ``info_s`` when the choice compared positions farther on.
    """

    segment: ArcPath
    label: str
    info_s: float
    route_s: float | None = None


class OnlineRun(Protocol):
    """One plan in progress: extended as the window advances (Algorithm 1, step 5).

    A run holds all the state of one plan; the planner that starts it holds only options,
    so a planner can run any number of plans at once (on several threads, interleaved).
    """

    #: How far the window should advance between updates [m].
    step_m: float

    def update(self, window: RouteWindow) -> list[Commitment]:
        """New commitments given the current window (at the end: the final ones)."""
        ...


def info_time_s(corridor: Corridor, s: ArrayLike, lookahead_m: float) -> FloatArray:
    """Time at which the route up to ``s`` is known, for a window ``lookahead_m`` past the deadline."""
    s = np.asarray(s, dtype=float)
    t = corridor.delay_s + (s - lookahead_m) / corridor.gv_speed_mps
    return np.where(s <= lookahead_m, 0.0, t)


def collect_commitments(run: OnlineRun, corridor: Corridor, lookahead_m: float,
                        progress: Callable[[float], None] | None = None,
                        name: str = "planner") -> list[Commitment]:
    """Drive an online run over the corridor: every commitment, with the information it needed.

    The window grows from ``lookahead_m`` (what is known at ``t = 0``) to the route end in
    steps of ``run.step_m``; :func:`timed_plan` then flies the commitments no earlier than
    the information each was built from existed.
    """
    lookahead = check_nonnegative("lookahead_m", lookahead_m)
    L = corridor.length_m
    window = RouteWindow(corridor.route, min(lookahead, L))
    commits: list[Commitment] = []
    while True:
        commits.extend(run.update(window))
        if progress is not None:
            progress(window.known_m / L)
        if window.is_complete:
            break
        window.advance_to(window.known_m + run.step_m)
    if not commits:
        raise WindowError(f"planner {name!r} committed nothing")
    return commits


def timed_plan(commits: Sequence[Commitment], corridor: Corridor, uav_speed_mps: float,
               lookahead_m: float, planner: str, info: Mapping[str, Any] | None = None) -> Plan:
    """Fly ``commits`` back to back, none before the information it was built from existed.

    ``info`` is what the planner reports with the plan (:attr:`Plan.info`).
    """
    # info availability can only move forward along the plan
    known = np.maximum.accumulate(np.array([c.info_s for c in commits]))
    earliest = info_time_s(corridor, known, lookahead_m).tolist()
    return Plan.from_segments([c.segment for c in commits], [c.label for c in commits],
                              uav_speed_mps, earliest, planner=planner, info=info)


#: The sides of the corridor a plan may start on.
SIDES = ("left", "right")


class CorridorPlanner(ABC):
    """A known-route planner: the options every one shares, and :meth:`plan`.

    A planner holds options only; each plan is computed from them and the corridor, so the
    same planner may plan any number of corridors, in any order or on several threads.
    Everything a planner reports about a plan is in the plan (:attr:`Plan.info`).

    Parameters
    ----------
    start_side : {'left', 'right'}
        Side of the corridor the first traversal starts from (the thesis's simulations
        start on the left).
    lookahead_m : float, optional
        Route known beyond the deadline [m]; default ``2·f`` (see the module docstring and
        ``docs/thesis-notes.md``).
    search_step_m : float, optional
        Step of the window and of the position searches [m]; default ``min(f, w)/50``.
    """

    name: str

    def __init__(self, start_side: str = "left", lookahead_m: float | None = None,
                 search_step_m: float | None = None) -> None:
        self.start_side = check_choice("start side", start_side, SIDES)
        self.lookahead_m = (None if lookahead_m is None
                            else check_nonnegative("lookahead_m", lookahead_m))
        self.search_step_m = (None if search_step_m is None
                              else check_positive("search step", search_step_m))

    def default_lookahead_m(self, corridor: Corridor) -> float:
        """The window beyond the deadline [m]: ``2·f`` unless given."""
        return 2.0 * corridor.footprint_m if self.lookahead_m is None else self.lookahead_m

    def search_step(self, corridor: Corridor) -> float:
        """Step of the window and of the position searches [m]: ``min(f, w)/50`` unless given."""
        if self.search_step_m is not None:
            return self.search_step_m
        return min(corridor.footprint_m, corridor.width_m) / 50.0

    def plan(self, corridor: Corridor, uav_speed_mps: float,
             progress: Callable[[float], None] | None = None) -> Plan:
        """The plan over ``corridor`` flown at ``uav_speed_mps`` [m/s]."""
        return self.plans_by_speed(corridor, progress)(uav_speed_mps)

    @abstractmethod
    def plans_by_speed(self, corridor: Corridor, progress: Callable[[float], None] | None = None
                       ) -> Callable[[float], Plan]:
        """The plan over ``corridor`` at any UAV speed: ``at(v)`` returns the plan at ``v``.

        What does not depend on the speed is computed once, so a bisection over the speed
        (:func:`aheadcover.coverage.min_uav_speed`) plans the geometry once.
        """


class WindowPlanner(CorridorPlanner):
    """An online planner whose geometry the window alone fixes (Algorithm 1's family).

    :meth:`start` begins one plan (an :class:`OnlineRun`); :meth:`commitments` drives it
    over the corridor; the plan at a speed only times the commitments (:func:`timed_plan`),
    so they are computed once for all speeds.
    """

    @abstractmethod
    def start(self, corridor: Corridor) -> OnlineRun:
        """A new plan over ``corridor`` (parameters only; no route access yet)."""

    def commitments(self, corridor: Corridor,
                    progress: Callable[[float], None] | None = None) -> list[Commitment]:
        """The segments of the plan over ``corridor`` with the information each needed."""
        return collect_commitments(self.start(corridor), corridor,
                                   self.default_lookahead_m(corridor), progress, self.name)

    def plans_by_speed(self, corridor: Corridor, progress: Callable[[float], None] | None = None,
                       *, commitments: Sequence[Commitment] | None = None
                       ) -> Callable[[float], Plan]:
        """``at(v)``: the :meth:`commitments`, computed once, timed at speed ``v`` [m/s].

        ``commitments``: this planner's over ``corridor``, if the caller has them already
        (they do not depend on the speed).
        """
        commits = (list(commitments) if commitments is not None
                   else self.commitments(corridor, progress))
        lookahead = self.default_lookahead_m(corridor)

        def at(uav_speed_mps: float) -> Plan:
            return timed_plan(commits, corridor, uav_speed_mps, lookahead, self.name)

        return at


@runtime_checkable
class SpeedRunPlanner(Protocol):
    """An online planner whose run depends on the UAV speed (the refined planner's decisions do)."""

    name: str

    def default_lookahead_m(self, corridor: Corridor) -> float:
        """The window beyond the deadline [m]."""
        ...

    def start_at(self, corridor: Corridor, uav_speed_mps: float) -> OnlineRun:
        """A new plan over ``corridor`` flown at ``uav_speed_mps`` [m/s]."""
        ...

    def plan(self, corridor: Corridor, uav_speed_mps: float,
             progress: Callable[[float], None] | None = None) -> Plan:
        """The plan over ``corridor`` flown at ``uav_speed_mps`` [m/s] (offline)."""
        ...


#: A planner that can run online.
OnlinePlanner = WindowPlanner | SpeedRunPlanner


def is_online(planner: object) -> bool:
    """Whether ``planner`` can run online (:class:`WindowPlanner` or :class:`SpeedRunPlanner`)."""
    return isinstance(planner, (WindowPlanner, SpeedRunPlanner))


def for_live(planner: OnlinePlanner) -> OnlinePlanner:
    """``planner`` as it is flown live (the refined planner's decision lag; others unchanged)."""
    live = getattr(planner, "for_live", None)
    return planner if live is None else cast("OnlinePlanner", live())


def start_online(planner: OnlinePlanner, corridor: Corridor,
                 uav_speed_mps: float, timing: Corridor | None = None) -> OnlineRun:
    """An online run of ``planner`` over ``corridor``.

    ``timing``: the corridor whose deadline schedule a speed-dependent run decides on (the
    GV at its speed bound, live); default ``corridor``. A window planner's run needs neither.
    """
    if isinstance(planner, WindowPlanner):
        return planner.start(corridor)
    return planner.start_at(corridor if timing is None else timing, uav_speed_mps)


def plans_by_speed(planner: Planner, corridor: Corridor,
                   progress: Callable[[float], None] | None = None) -> Callable[[float], Plan]:
    """``at(v)``: the plan of any planner at speed ``v``, reusing what the speed does not change.

    A :class:`CorridorPlanner` (or a wrapper with ``plans_by_speed``) computes its geometry
    once; any other :class:`Planner` plans again at each speed.
    """
    family = getattr(planner, "plans_by_speed", None)
    if callable(family):
        out: Callable[[float], Plan] = family(corridor, progress)
        return out
    return lambda v: planner.plan(corridor, v)
