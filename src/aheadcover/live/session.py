"""Planning live against the deadline's real progress: :class:`LiveSession` (known route, ch. 3).

The session is told, again and again, where the deadline really is (:meth:`LiveSession.advance`:
a time and the deadline's arc length, from the GV's matched fixes plus ``d_map``). It keeps an
online run of a window planner (:class:`~aheadcover.plans.base.WindowPlanner`), lets the run
see the route up to the actual deadline plus the look-ahead (or the whole route, with
``route_known="all"``), and gives the UAV every commitment as soon as the information it was
built from exists — in the order the planner made them, back to back at the UAV's speed, the
UAV hovering when it has flown everything it may.

*The window.* The run's window is advanced in the planner's own steps, exactly as the offline
driver (:func:`~aheadcover.plans.base.collect_commitments`) advances it: the session makes the
same commitments as the offline plan; only their times differ. A GV on schedule gives the
offline plan, each segment late by at most the time between two calls plus one window step
at the GV's speed (``step_m / v_gv``: the run sees the window in whole steps).

*Why it is safe under a speed bound.* Let ``τ(s) = Δ + s/v_max`` be the deadline's schedule at
the bound ``gv_max_speed_mps`` and ``t(s)`` the actual one. A GV never faster than the bound
(and starting no earlier) has ``t(s) = τ(s) + δ(s)`` with ``δ`` non-decreasing in ``s``. A
commitment needing the route up to ``i`` becomes available at ``t(i − lookahead)`` instead of
``τ(i − lookahead)``, so every start is delayed by at most ``δ(i − lookahead)`` (the starts are
maxima of such times and the previous end); every cell that commitment sees lies ahead of the
deadline of that moment, ``s* ≥ i − lookahead``, and its expiry moves by ``δ(s*) ≥ δ(i −
lookahead)``. So the UAV at a speed that covers the corridor offline at ``v_gv = v_max`` covers
it live for any GV behaviour under the bound, up to that lag (a fix period and a step).

*Range.* The UAV does not start a segment that ends more than ``max_range_m`` from the GV: it
holds where it is until the GV has come close enough (a stopped GV means a hovering UAV).

Not built yet (issue 19): the unknown-route mode (ch. 4 policies), replanning from the UAV's
measured state, the cells at risk and the ``replay`` command.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from aheadcover.errors import InputError, ParameterError, check_choice, check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.plans.base import Commitment, OnlineRun, RouteWindow, WindowPlanner
from aheadcover.plans.plan import Plan

#: What the planner may know: the window ahead of the actual deadline, or the whole route.
ROUTE_KNOWN = ("window", "all")
#: Default link range between the GV and the UAV [m].
DEFAULT_MAX_RANGE_M = 1500.0


@dataclass(frozen=True)
class LiveOptions:
    """Options of a :class:`LiveSession`.

    Attributes
    ----------
    gv_max_speed_mps : float, optional
        The bound on the GV's speed the session's guarantee holds for [m/s]; default the
        corridor's planned ``v_gv``.
    max_range_m : float
        Largest distance from the GV at which the UAV may be sent [m].
    route_known : {'window', 'all'}
        The planner sees the route up to the deadline plus its look-ahead, or all of it.
    """

    gv_max_speed_mps: float | None = None
    max_range_m: float = DEFAULT_MAX_RANGE_M
    route_known: str = "window"

    def __post_init__(self) -> None:
        if self.gv_max_speed_mps is not None:
            check_positive("gv_max_speed_mps", self.gv_max_speed_mps)
        check_positive("max_range_m", self.max_range_m)
        check_choice("route_known", self.route_known, ROUTE_KNOWN)


@dataclass(frozen=True)
class FlownSegment:
    """A commitment given to the UAV: its path, label, start time [s] and information [m]."""

    segment: ArcPath
    label: str
    start_s: float
    info_s: float


@dataclass
class _Queue:
    """Commitments made but not yet given to the UAV, and the UAV's own schedule."""

    pending: list[Commitment] = field(default_factory=list)
    flown: list[FlownSegment] = field(default_factory=list)
    free_at_s: float = 0.0  # when the UAV has flown everything it was given


class LiveSession:
    """A known-route plan made and flown against the deadline's actual progress.

    Parameters
    ----------
    corridor : Corridor
        The route, the corridor and the *planned* GV speed (its ``d_map`` places the GV).
    planner : WindowPlanner
        Any window planner (conformal, trimmed, …): the session runs it online.
    uav_speed_mps : float
        The UAV's flight speed [m/s].
    options : LiveOptions
    """

    def __init__(self, corridor: Corridor, planner: WindowPlanner, uav_speed_mps: float,
                 options: LiveOptions | None = None) -> None:
        if not isinstance(planner, WindowPlanner):
            raise ParameterError(f"a live session needs a window planner (conformal, trimmed), "
                                 f"not {getattr(planner, 'name', planner)!r}")
        self.corridor = corridor
        self.planner = planner
        self.uav_speed_mps = check_positive("uav_speed_mps", uav_speed_mps)
        self.options = options if options is not None else LiveOptions()
        self.lookahead_m = planner.default_lookahead_m(corridor)
        self._run: OnlineRun = planner.start(corridor)
        L = corridor.length_m
        self._window = RouteWindow(corridor.route, min(self.lookahead_m, L))
        self._queue = _Queue()
        self._t_last = -np.inf
        self._deadline_m = 0.0
        self._started = False
        self._start_xy = corridor.route.position(0.0)

    # ---------------------------------------------------------------- the feed
    @property
    def gv_max_speed_mps(self) -> float:
        """The speed bound the session's guarantee holds for [m/s]."""
        v = self.options.gv_max_speed_mps
        return self.corridor.gv_speed_mps if v is None else v

    @property
    def deadline_m(self) -> float:
        """The deadline's arc length at the last :meth:`advance` [m]."""
        return self._deadline_m

    @property
    def finished(self) -> bool:
        """True once the route is complete and everything planned was given to the UAV."""
        return self._window.is_complete and not self._queue.pending and self._started

    @property
    def pending(self) -> int:
        """Commitments made but not yet given to the UAV (held for information or range)."""
        return len(self._queue.pending)

    def advance(self, t_s: float, deadline_m: float) -> list[FlownSegment]:
        """At time ``t_s`` [s] the deadline is at ``deadline_m`` [m]: the segments the UAV starts.

        Time may not go backwards; the deadline never does (a smaller value is taken as no
        progress, as a matched GV never reports going back).
        """
        t = float(t_s)
        s = float(deadline_m)
        if not (np.isfinite(t) and np.isfinite(s)):
            raise InputError(f"time and deadline must be finite, got t = {t!r}, s = {s!r}")
        if t < self._t_last:
            raise InputError(f"time went backwards: {t:g} s after {self._t_last:g} s")
        self._t_last = t
        L = self.corridor.length_m
        self._deadline_m = min(L, max(self._deadline_m, s))
        known = L if self.options.route_known == "all" else min(L, self._deadline_m
                                                                 + self.lookahead_m)
        self._extend_window(known)
        return self._dispatch(t)

    def _extend_window(self, known_m: float) -> None:
        """Advance the run's window to ``known_m`` in the planner's steps (as offline)."""
        q = self._queue
        if not self._started:
            q.pending.extend(self._run.update(self._window))
            self._started = True
        L = self.corridor.length_m
        step = self._run.step_m
        while not self._window.is_complete and self._window.known_m + step <= known_m + 1e-9:
            self._window.advance_to(self._window.known_m + step)
            q.pending.extend(self._run.update(self._window))
        if known_m >= L and not self._window.is_complete:
            self._window.advance_to(L)
            q.pending.extend(self._run.update(self._window))

    def gv_position(self) -> np.ndarray:
        """Where the GV is now: ``d_map`` behind the deadline (before the route: its start)."""
        s_gv = self._deadline_m - self.corridor.d_map_m
        if s_gv <= 0.0:
            return np.asarray(self._start_xy, dtype=float)
        return np.asarray(self.corridor.route.position(s_gv), dtype=float)

    def _dispatch(self, t: float) -> list[FlownSegment]:
        """Give the UAV every pending commitment it may fly from now, in order."""
        q = self._queue
        out: list[FlownSegment] = []
        gv = self.gv_position()
        while q.pending:
            c = q.pending[0]
            end = np.asarray(c.segment.position(np.array([c.segment.total_length]))[0])
            if float(np.hypot(*(end - gv))) > self.options.max_range_m:
                break  # hold: the GV must come closer first
            start = max(q.free_at_s, t)
            seg = FlownSegment(c.segment, c.label, start, float(c.info_s))
            q.flown.append(seg)
            out.append(seg)
            q.free_at_s = start + c.segment.total_length / self.uav_speed_mps
            q.pending.pop(0)
        return out

    # ---------------------------------------------------------------- results
    def plan(self) -> Plan:
        """Everything given to the UAV so far, as a timed plan (for the simulator)."""
        flown = self._queue.flown
        if not flown:
            raise ParameterError("the session has given the UAV nothing to fly yet")
        return Plan.from_segments([f.segment for f in flown], [f.label for f in flown],
                                  self.uav_speed_mps, [f.start_s for f in flown],
                                  planner=f"{self.planner.name}-live")
