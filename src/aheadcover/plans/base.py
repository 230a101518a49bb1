"""The planner interface, the look-ahead window and the online driver.

Every planner turns a :class:`~aheadcover.geometry.corridor.Corridor` and a UAV
speed into a :class:`~aheadcover.plans.plan.Plan`. *Online* planners (thesis
ch. 3.2, Algorithm 1) only ever see the route through a :class:`RouteWindow`
that raises :class:`~aheadcover.errors.WindowError` when asked about the route
beyond what is known; :func:`run_online` advances the window as the deadline
moves and times every committed segment no earlier than the moment the
information it was built from became available.

Window: at time ``t`` the UAV knows the route up to ``s_D(t) + lookahead_m``
(``s_D`` = deadline arc length). The thesis gives the UAV the window
``P(t̄), t̄ ∈ [t, t + Δt]``, i.e. ``lookahead = v_gv·Δt = f`` beyond the deadline;
see ``docs/thesis-notes.md`` for why the project's default is larger.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import WindowError, check_nonnegative
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import Route
from aheadcover.plans.plan import Plan

FloatArray = NDArray[np.float64]


@runtime_checkable
class Planner(Protocol):
    """Anything that plans a UAV path over a corridor."""

    name: str

    def plan(self, corridor: Corridor, uav_speed_mps: float) -> Plan:
        """A plan for ``corridor`` flown at ``uav_speed_mps`` [m/s]."""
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
        return self._route.position(self._check(s))

    def curvature(self, s: ArrayLike) -> FloatArray:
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


class OnlinePlanner(Protocol):
    """A planner that extends its plan as the window advances (Algorithm 1, step 5)."""

    name: str

    def reset(self, corridor: Corridor) -> None:
        """Start a new plan (parameters only; no route access)."""
        ...

    def update(self, window: RouteWindow) -> list[Commitment]:
        """New commitments given the current window (at the end: the final ones)."""
        ...

    def step_m(self, corridor: Corridor) -> float:
        """How far the window should advance between updates [m]."""
        ...


def info_time_s(corridor: Corridor, s: ArrayLike, lookahead_m: float) -> FloatArray:
    """Time at which the route up to ``s`` is known, for a window ``lookahead_m`` past the deadline."""
    s = np.asarray(s, dtype=float)
    t = corridor.delay_s + (s - lookahead_m) / corridor.gv_speed_mps
    return np.where(s <= lookahead_m, 0.0, t)


def run_online(
    planner: OnlinePlanner,
    corridor: Corridor,
    uav_speed_mps: float,
    lookahead_m: float,
    progress: Callable[[float], None] | None = None,
) -> Plan:
    """Drive an online planner over the corridor and time its commitments.

    The window grows from ``lookahead_m`` (what is known at ``t = 0``) to the route
    end in steps of ``planner.step_m``; every commitment starts no earlier than
    :func:`info_time_s` of its ``info_s``, so the plan never flies a segment before
    the information it was built from existed.
    """
    lookahead = check_nonnegative("lookahead_m", lookahead_m)
    planner.reset(corridor)
    L = corridor.length_m
    window = RouteWindow(corridor.route, min(lookahead, L))
    step = planner.step_m(corridor)
    commits: list[Commitment] = []
    while True:
        commits.extend(planner.update(window))
        if progress is not None:
            progress(window.known_m / L)
        if window.is_complete:
            break
        window.advance_to(window.known_m + step)
    if not commits:
        raise WindowError(f"planner {planner.name!r} committed nothing")
    return timed_plan(commits, corridor, uav_speed_mps, lookahead, planner.name)


def timed_plan(commits: list[Commitment], corridor: Corridor, uav_speed_mps: float,
               lookahead_m: float, planner: str) -> Plan:
    """Fly ``commits`` back to back, none before the information it was built from existed."""
    # info availability can only move forward along the plan
    info = np.maximum.accumulate(np.array([c.info_s for c in commits]))
    earliest = info_time_s(corridor, info, lookahead_m).tolist()
    return Plan.from_segments([c.segment for c in commits], [c.label for c in commits],
                              uav_speed_mps, earliest, planner=planner)
