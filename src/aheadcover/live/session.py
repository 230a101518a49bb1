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

*Fixes.* :meth:`LiveSession.feed_fix` takes a raw GV fix instead of the deadline: a
:class:`~aheadcover.live.gv.GVTracker` matches it to the route and reports what goes wrong as
:class:`~aheadcover.live.gv.LiveEvent` s (:attr:`LiveSession.events`). A bad fix is dropped; a
GV off the route holds the UAV — it finishes the segment it is flying and hovers there, the
last point it was sent to with the information it had — until the GV is back on the route;
the range is then measured to the GV's fix, not to the route.

*At risk.* :class:`aheadcover.live.risk.RiskMonitor` scores the UAV's schedule (what it was given, and what is
made but held, flown as soon as possible) against the deadline so far and its worst case under
the bound ahead (:mod:`aheadcover.live.risk`).

*The UAV.* :meth:`LiveSession.observe_uav` tells the session where the UAV really is; a UAV
late on its schedule (wind, acceleration, turns) has everything it has not started yet moved
later, so it flies it from where it is. :meth:`LiveSession.commands` gives the UAV's timed
waypoints with speeds for the next horizon.

*The refined planner.* Its decisions depend on time (where the UAV turns at a tooth pair's
tip depends on what is known when it gets there), so its run (:class:`~aheadcover.plans.refined.RefinedRun`)
decides on the deadline's schedule at the speed bound (:func:`bound_timing`) and gives tooth
A in pieces, each needing the route known when the UAV on that schedule reaches the piece's
start. Live, the session gives a piece once that route is known: the UAV that gets there
first waits (never longer than the deadline lags behind the bound's schedule), and every
decision is the one the offline plan at the bound makes — the argument above carries over.
The unknown-route mode (ch. 4 policies) is :mod:`aheadcover.live.unknown`.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from aheadcover.errors import InputError, ParameterError, check_choice, check_nonnegative, check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import Route
from aheadcover.live.gv import GVTracker, LiveEvent, gv_route_of
from aheadcover.plans.base import (
    Commitment,
    OnlinePlanner,
    OnlineRun,
    RouteWindow,
    is_online,
    start_online,
)
from aheadcover.plans.plan import Plan

#: What the planner may know: the window ahead of the actual deadline, or the whole route.
ROUTE_KNOWN = ("window", "all")
#: Default link range between the GV and the UAV [m].
DEFAULT_MAX_RANGE_M = 1500.0
#: How far back :meth:`LiveSession.observe_uav` looks for the UAV on its schedule [s], and in
#: how many samples.
LAG_WINDOW_S = 120.0
LAG_SAMPLES = 1200
#: The finest time step of that search [s].
LAG_STEP_S = 0.05
#: Over how long the deadline's speed is measured for dead reckoning [s], and for how long at
#: most the deadline is dead-reckoned past the last observation [s] (:meth:`LiveSession.tick`).
SPEED_WINDOW_S = 3.0
DEAD_RECKONING_S = 2.0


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
    off_route_m : float
        Largest distance of a GV fix from the route on it [m] (:meth:`LiveSession.feed_fix`).
    gps_noise_m : float
        Standard deviation of the GV's GPS noise [m] (the matcher's filter and speed check).
    gap_s : float
        Longest time without a GV fix before it is reported [s].
    gv_accel_noise : float
        The route matcher's acceleration noise [m/s^1.5]: how fast its speed estimate
        follows the GV's (1.5, three times the matcher's own default, since a GV that sets off
        or stops changes speed at once: with 0.5 the matched deadline trailed such a start by
        5 m for a minute, which at the offline minimum speed lost 0.1 % of the cells).
    max_uav_lag_s : float
        How late on its schedule the UAV may fall before what it has not started yet is moved
        later (:meth:`LiveSession.observe_uav`) [s]; within it, the UAV catches up itself.
    """

    gv_max_speed_mps: float | None = None
    max_range_m: float = DEFAULT_MAX_RANGE_M
    route_known: str = "window"
    off_route_m: float = 25.0
    gps_noise_m: float = 3.0
    gap_s: float = 5.0
    gv_accel_noise: float = 1.5
    max_uav_lag_s: float = 10.0

    def __post_init__(self) -> None:
        if self.gv_max_speed_mps is not None:
            check_positive("gv_max_speed_mps", self.gv_max_speed_mps)
        check_positive("max_range_m", self.max_range_m)
        check_choice("route_known", self.route_known, ROUTE_KNOWN)
        check_positive("off_route_m", self.off_route_m)
        check_positive("gps_noise_m", self.gps_noise_m)
        check_positive("gap_s", self.gap_s)
        check_positive("gv_accel_noise", self.gv_accel_noise)
        check_nonnegative("max_uav_lag_s", self.max_uav_lag_s)


@dataclass(frozen=True)
class FlownSegment:
    """A commitment given to the UAV: its path, label, start time [s] and information [m].

    ``shift_s`` is how much the session had moved the UAV's schedule later, in all, when the
    segment was given or last moved (:meth:`LiveSession.observe_uav`) [s].
    """

    segment: ArcPath
    label: str
    start_s: float
    info_s: float
    shift_s: float = 0.0


@dataclass(frozen=True, slots=True)
class Waypoint:
    """A timed UAV command: be at ``(x_m, y_m)`` at ``t_s`` flying at ``speed_mps`` (0: hover)."""

    t_s: float
    x_m: float
    y_m: float
    speed_mps: float


@dataclass
class _Queue:
    """Commitments made but not yet given to the UAV, and the UAV's own schedule."""

    pending: list[Commitment] = field(default_factory=list)
    flown: list[FlownSegment] = field(default_factory=list)
    free_at_s: float = 0.0  # when the UAV has flown everything it was given
    range_held: bool = False  # the first pending commitment waits for the GV to come closer


@dataclass
class _UAVWatch:
    """The UAV on its schedule (:meth:`LiveSession.observe_uav`).

    Where it was last matched [s], its lag [s], by how much the schedule was moved later [s].
    """

    matched_s: float = -math.inf
    lag_s: float = 0.0
    retimed_s: float = 0.0


def _match_on_schedule(plan: Plan, lo: float, t: float, x: float, y: float) -> float:
    """The latest schedule time in ``[lo, t]`` nearest to ``(x, y)``.

    The latest of the nearest: a schedule hovering where the UAV is has it on time.
    """
    lo = min(max(lo, float(plan.start_time_s[0])), t)
    n = int(min(max(np.ceil((t - lo) / LAG_STEP_S), 1), LAG_SAMPLES)) + 1
    tt = np.linspace(lo, t, n)
    px, py, _ = plan.pose_at(tt)
    d = np.hypot(px - x, py - y)
    return float(tt[int(np.flatnonzero(d <= d.min() + 1e-6)[-1])])


def _retime(q: _Queue, w: _UAVWatch, t: float, max_lag_s: float) -> None:
    """Move what the UAV has not started later by its lag beyond ``max_lag_s``.

    The lag it will have on those segments is its lag now less what was moved since the
    segment it is on was given.
    """
    on = q.flown[max(bisect.bisect_right(q.flown, w.matched_s, key=lambda f: f.start_s) - 1, 0)]
    grow = w.lag_s - (w.retimed_s - on.shift_s) - max_lag_s
    if grow > 0.0:
        w.retimed_s += grow
        q.flown = [f if f.start_s < t else dataclasses.replace(
            f, start_s=f.start_s + grow, shift_s=w.retimed_s) for f in q.flown]
        q.free_at_s += grow


@dataclass
class _DeadlineLog:
    """What the session saw of the deadline.

    When it first reached each arc length, and the last few observations (for the speed that
    :meth:`LiveSession.tick` dead-reckons with).
    """

    t: list[float] = field(default_factory=list)
    s: list[float] = field(default_factory=list)
    recent: deque[tuple[float, float]] = field(default_factory=deque)

    def observe(self, t: float, s_new: float, s_seen: float) -> None:
        if not self.s or s_new > self.s[-1]:
            self.t.append(t)
            self.s.append(s_new)
        r = self.recent
        r.append((t, max(r[-1][1] if r else 0.0, s_seen)))
        while len(r) > 2 and t - r[1][0] >= SPEED_WINDOW_S:
            r.popleft()

    def predict(self, t: float, v_max: float, fallback: float, length_m: float) -> float:
        r = self.recent
        if len(r) < 2:
            return fallback
        (t0, s0), (t1, s1) = r[0], r[-1]
        v = min(max((s1 - s0) / (t1 - t0), 0.0), v_max) if t1 > t0 else 0.0
        return min(length_m, s1 + v * min(max(t - t1, 0.0), DEAD_RECKONING_S))


class LiveSession:
    """A known-route plan made and flown against the deadline's actual progress.

    Parameters
    ----------
    corridor : Corridor
        The route, the corridor and the *planned* GV speed (its ``d_map`` places the GV).
    planner : OnlinePlanner
        Conformal, trimmed, refined (on the bound's schedule, :func:`bound_timing`), …
    uav_speed_mps : float
        The UAV's flight speed [m/s].
    options : LiveOptions
    gv_route : Route, optional
        The route the GV drives: the corridor's route behind ``d_map`` of it, so that the GV's
        progress along it is the deadline's arc length (default
        :func:`~aheadcover.live.gv.gv_route_of`, a straight lead-in; a recorded drive gives
        the route it was recorded on).
    """

    def __init__(self, corridor: Corridor, planner: OnlinePlanner, uav_speed_mps: float,
                 options: LiveOptions | None = None, gv_route: Route | None = None) -> None:
        if not is_online(planner):
            raise ParameterError(f"a live session needs an online planner (conformal, trimmed, "
                                 f"refined), not {getattr(planner, 'name', planner)!r}")
        self.corridor = corridor
        self.planner = planner
        self.uav_speed_mps = check_positive("uav_speed_mps", uav_speed_mps)
        self.options = options if options is not None else LiveOptions()
        self.lookahead_m = planner.default_lookahead_m(corridor)
        self._run: OnlineRun = start_online(planner, corridor, self.uav_speed_mps,
                                            bound_timing(corridor, self.gv_max_speed_mps))
        L = corridor.length_m
        self._window = RouteWindow(corridor.route, min(self.lookahead_m, L))
        self._queue = _Queue()
        self._t_last = -np.inf
        self._deadline_m = 0.0
        self._started = False
        self.gv_route = gv_route_of(corridor) if gv_route is None else _check_gv_route(
            gv_route, corridor)
        self._tracker: GVTracker | None = None
        self._events: list[LiveEvent] = []
        self._seen = _DeadlineLog()
        self._watch = _UAVWatch()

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

    @property
    def events(self) -> tuple[LiveEvent, ...]:
        """Everything reported so far, in order."""
        return tuple(self._events)

    @property
    def tracker(self) -> GVTracker | None:
        """The GV tracker of :meth:`feed_fix` (None before the first fix)."""
        return self._tracker

    @property
    def holding(self) -> bool:
        """Whether the UAV is held because the GV is off the route."""
        return self._tracker is not None and self._tracker.off_route

    @property
    def deadline_history(self) -> tuple[np.ndarray, np.ndarray]:
        """Times [s] at which the deadline first reached arc lengths [m], both increasing."""
        return np.array(self._seen.t, dtype=float), np.array(self._seen.s, dtype=float)

    @property
    def flown(self) -> tuple[FlownSegment, ...]:
        """The segments given to the UAV so far."""
        return tuple(self._queue.flown)

    @property
    def queued(self) -> tuple[Commitment, ...]:
        """Commitments made but not yet given to the UAV."""
        return tuple(self._queue.pending)

    @property
    def uav_free_at_s(self) -> float:
        """When the UAV will have flown everything it was given [s]."""
        return self._queue.free_at_s

    def add_event(self, event: LiveEvent) -> None:
        """Report ``event`` (for the session's monitors, e.g. the risk check)."""
        self._events.append(event)

    @property
    def last_time_s(self) -> float:
        """The time of the last :meth:`advance` [s] (``-inf`` before the first)."""
        return self._t_last

    @property
    def step_m(self) -> float:
        """The planner's window step [m]."""
        return float(self._run.step_m)

    @property
    def planning_done(self) -> bool:
        """True once the planner has seen the whole route (it makes no more commitments)."""
        return self._window.is_complete

    @property
    def range_held(self) -> bool:
        """Whether the next commitment waits for the GV to come within the link range."""
        return self._queue.range_held

    @property
    def uav_lag_s(self) -> float:
        """How far behind its schedule the UAV was last seen (:meth:`observe_uav`) [s]."""
        return self._watch.lag_s

    def feed_fix(self, t_s: float, x_m: float, y_m: float) -> list[FlownSegment]:
        """A GV fix at ``t_s`` [s] and ``(x_m, y_m)`` [m]: match it, then :meth:`advance`.

        A bad fix is dropped with a ``fix-rejected`` event; a GV off the route holds the UAV
        (nothing new is given to it) until it is back on the route.
        """
        if self._tracker is None:
            o = self.options
            self._tracker = GVTracker(self.gv_route, self.gv_max_speed_mps,
                                      off_route_m=o.off_route_m, gps_noise_m=o.gps_noise_m,
                                      gap_s=o.gap_s, accel_noise=o.gv_accel_noise)
        up = self._tracker.update(t_s, x_m, y_m)
        self._events.extend(up.events)
        if up.fix is None:
            return []
        s = self._deadline_m if up.deadline_m is None else up.deadline_m
        return self.advance(up.fix.t_s, s)

    def advance(self, t_s: float, deadline_m: float, *, observed: bool = True
                ) -> list[FlownSegment]:
        """At time ``t_s`` [s] the deadline is at ``deadline_m`` [m]: the segments the UAV starts.

        Time may not go backwards; the deadline never does (a smaller value is taken as no
        progress, as a matched GV never reports going back). ``observed=False`` (from
        :meth:`tick`): a dead-reckoned deadline, not recorded as the deadline's history.
        """
        t = float(t_s)
        s = float(deadline_m)
        if not (np.isfinite(t) and np.isfinite(s)):
            raise InputError(f"time and deadline must be finite, got t = {t!r}, s = {s!r}")
        if t < self._t_last:
            raise InputError(f"time went backwards: {t:g} s after {self._t_last:g} s")
        self._t_last = t
        L = self.corridor.length_m
        s_new = min(L, max(self._deadline_m, s))
        if observed:
            self._seen.observe(t, s_new, min(L, s))
        self._deadline_m = s_new
        if self._tracker is not None:
            self._events.extend(self._tracker.check_gap(t))
        known = L if self.options.route_known == "all" else min(L, self._deadline_m
                                                                 + self.lookahead_m)
        self._extend_window(known)
        return self._dispatch(t)

    def tick(self, t_s: float) -> list[FlownSegment]:
        """Between fixes: :meth:`advance` with the deadline dead-reckoned (:meth:`predicted_deadline_m`).

        A UAV that has flown everything it was given need not wait for the next fix when the
        GV's motion is predictable: a real-time loop ticks the session (e.g. at 10 Hz) while
        the UAV is idle.
        """
        return self.advance(t_s, self.predicted_deadline_m(t_s), observed=False)

    def predicted_deadline_m(self, t_s: float) -> float:
        """The deadline at ``t_s`` dead-reckoned from the last observations [m].

        The last observed deadline plus its speed over the last :data:`SPEED_WINDOW_S` (never
        more than the bound) times the time since, for at most :data:`DEAD_RECKONING_S`: a GV
        that stopped just after a fix puts the window at most that far ahead of the truth.
        """
        return self._seen.predict(float(t_s), self.gv_max_speed_mps, self._deadline_m,
                                  self.corridor.length_m)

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
        """Where the GV is now: ``d_map`` behind the deadline (before the route: its start).

        Off the route: its last fix.
        """
        tr = self._tracker
        if tr is not None and tr.off_route and tr.position_xy is not None:
            return np.asarray(tr.position_xy, dtype=float)
        s_gv = min(self._deadline_m, self.gv_route.length_m)
        return np.asarray(self.gv_route.position(s_gv), dtype=float)

    def _dispatch(self, t: float) -> list[FlownSegment]:
        """Give the UAV every pending commitment it may fly from now, in order."""
        q = self._queue
        out: list[FlownSegment] = []
        if self.holding:
            return out
        gv = self.gv_position()
        while q.pending:
            c = q.pending[0]
            end = np.asarray(c.segment.position(np.array([c.segment.total_length]))[0])
            far = float(np.hypot(*(end - gv)))
            if far > self.options.max_range_m:  # hold: the GV must come closer first
                if not q.range_held:
                    q.range_held = True
                    self._events.append(LiveEvent(t, "range-hold", (
                        f"the next segment ends {far:.0f} m from the GV, beyond the link range "
                        f"{self.options.max_range_m:g} m: the UAV waits")))
                break
            if q.range_held:
                q.range_held = False
                self._events.append(LiveEvent(t, "range-resume", "the GV is close enough: the "
                                              "UAV flies on"))
            start = max(q.free_at_s, t)
            seg = FlownSegment(c.segment, c.label, start, float(c.info_s), self._watch.retimed_s)
            q.flown.append(seg)
            out.append(seg)
            q.free_at_s = start + c.segment.total_length / self.uav_speed_mps
            q.pending.pop(0)
        return out

    # ---------------------------------------------------------------- the UAV
    def observe_uav(self, t_s: float, x_m: float, y_m: float) -> float:
        """The UAV was seen at ``(x_m, y_m)`` at ``t_s``: how late on its schedule it is [s].

        The lag is ``t_s`` minus the (latest) nearest schedule time, searched from the last
        match on (never back: a lawn mower's neighbouring passes are not mistaken for it) and
        at most :data:`LAG_WINDOW_S` back; a cross-track error is no lag. A lag beyond
        ``max_uav_lag_s`` moves what the UAV has not started later by the excess, so it flies
        it from where it is; within it the UAV catches up itself, which loses fewer cells
        (docs/guide-known-route.md, "Live: the UAV"). Nothing ever moves back.
        """
        t, x, y = float(t_s), float(x_m), float(y_m)
        if not (np.isfinite(t) and np.isfinite(x) and np.isfinite(y)):
            raise InputError(f"UAV position must be finite, got t = {t!r}, x = {x!r}, y = {y!r}")
        if not self._queue.flown:
            return 0.0
        w = self._watch
        matched = _match_on_schedule(self.plan(since_s=max(t - LAG_WINDOW_S, w.matched_s)),
                                     max(t - LAG_WINDOW_S, w.matched_s), t, x, y)
        w.matched_s, w.lag_s = matched, max(0.0, t - matched)
        _retime(self._queue, w, t, self.options.max_uav_lag_s)
        return w.lag_s

    def commands(self, t_s: float, horizon_s: float = 30.0, spacing_m: float = 20.0
                 ) -> list[Waypoint]:
        """The UAV's commands from ``t_s`` for ``horizon_s`` (:func:`plan_waypoints`)."""
        check_positive("horizon_s", horizon_s)
        if not self._queue.flown:
            return []
        return plan_waypoints(self.plan(since_s=float(t_s)), t_s, horizon_s, spacing_m)

    # ---------------------------------------------------------------- results
    def plan(self, since_s: float | None = None) -> Plan:
        """Everything given to the UAV so far, as a timed plan (for the simulator).

        With ``since_s``: only the segments that end after it (and the last one), for a
        reference of what the UAV flies from then on that costs what that part costs.
        """
        flown = self._queue.flown
        if not flown:
            raise ParameterError("the session has given the UAV nothing to fly yet")
        if since_s is not None:
            v = self.uav_speed_mps
            k = len(flown) - 1
            while k > 0 and flown[k - 1].start_s + flown[k - 1].segment.total_length / v > since_s:
                k -= 1
            flown = flown[k:]
        return Plan.from_segments([f.segment for f in flown], [f.label for f in flown],
                                  self.uav_speed_mps, [f.start_s for f in flown],
                                  planner=f"{self.planner.name}-live")


def bound_timing(corridor: Corridor, gv_max_speed_mps: float) -> Corridor:
    """``corridor`` with the GV at its speed bound: the deadline's earliest schedule.

    The start-up delay ``f/v`` scales with the speed. A speed-dependent run (refined) makes its
    decisions on this schedule; live, each is made once the route it needs is known.
    """
    v = check_positive("gv_max_speed_mps", gv_max_speed_mps)
    return dataclasses.replace(corridor, gv_speed_mps=v,
                               startup_delay_s=corridor.delay_s * corridor.gv_speed_mps / v)


def _check_gv_route(gv_route: Route, corridor: Corridor) -> Route:
    """``gv_route`` if the corridor's route is its part beyond ``d_map`` (ends within 1 m)."""
    if not isinstance(gv_route, Route):
        raise ParameterError("gv_route must be a Route")
    d, L = corridor.d_map_m, corridor.length_m
    if abs(gv_route.length_m - (L + d)) > 1.0 + 1e-6 * L:
        raise ParameterError(f"the GV's route is {gv_route.length_m:.1f} m long; the corridor's "
                             f"route behind d_map = {d:g} m of it needs {L + d:.1f} m")
    for s_gv, s_c in ((d, 0.0), (L + d, L)):
        gap = float(np.hypot(*(np.asarray(gv_route.position(min(s_gv, gv_route.length_m)))
                               - np.asarray(corridor.route.position(s_c)))))
        if gap > 1.0:
            raise ParameterError(f"the corridor's route is not the GV's route beyond d_map: "
                                 f"{gap:.1f} m apart at {s_c:.0f} m")
    return gv_route


def plan_waypoints(plan: Plan, t_s: float, horizon_s: float, spacing_m: float = 20.0
                   ) -> list[Waypoint]:
    """Timed waypoints with speeds of ``plan`` from ``t_s`` for ``horizon_s`` [s].

    Waypoints at most ``spacing_m`` apart along the path, at every piece's start and end where
    the path turns, changes curvature or waits (a speed of 0 from the end of a piece to the
    start of the next is a hover); pieces that go on one from the other without any of these
    (a refined tooth given in pieces) are one stretch.
    """
    t0 = float(t_s)
    t1 = t0 + check_positive("horizon_s", horizon_s)
    v = plan.speed_mps
    starts, ends = plan.start_time_s, plan.piece_end_time_s()
    dt = check_positive("spacing_m", spacing_m) / v
    path = plan.path
    h_end = path.heading0[:-1] + path.curvature[:-1] * path.length[:-1]
    dh = np.angle(np.exp(1j * (path.heading0[1:] - h_end)))
    smooth = ((np.abs(starts[1:] - ends[:-1]) <= 1e-9) & (np.abs(dh) <= 1e-9)
              & (path.curvature[1:] == path.curvature[:-1]))
    s_a, s_b = starts[np.r_[True, ~smooth]], ends[np.r_[~smooth, True]]  # the stretches
    keys: list[np.ndarray] = [np.array([t0]), s_a, s_b]
    keys += [np.arange(a, b, dt) for a, b in zip(s_a.tolist(), s_b.tolist(), strict=True)
             if b >= t0 and a <= t1]
    tt: np.ndarray = np.unique(np.clip(np.concatenate(keys), t0, min(t1, plan.end_time_s)))
    x, y, _ = plan.pose_at(tt)
    k = np.searchsorted(starts, tt + 1e-9, side="right") - 1  # a piece starting at tt: on it
    flying = (k >= 0) & (tt < ends[np.maximum(k, 0)] - 1e-9)
    return [Waypoint(float(a), float(b), float(c), v if f else 0.0)
            for a, b, c, f in zip(tt, x, y, flying, strict=True)]
