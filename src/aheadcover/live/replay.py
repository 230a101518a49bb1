"""Replay a live session against a GV that does not keep to schedule, and score it.

:func:`replay` feeds a :class:`~aheadcover.live.session.LiveSession` with the deadline's actual
progress (a :class:`~aheadcover.live.profiles.GVMotion`, sampled at ``rate_hz``), or with noisy,
partly dropped GV fixes along it (through the session's own route matcher); :func:`replay_track`
feeds it a recorded GV track. Then what the UAV flew is scored with the simulator against the
*actual* deadline: a cell at sweep position ``s*`` expires when the real deadline reaches
``s*``. Beside it, the same scoring of today's fixed schedule — the offline plan timed for the
planned ``v_gv`` (what ``export`` writes) — shows what live planning buys.

Every ``risk_every_s`` a :class:`~aheadcover.live.risk.RiskMonitor` checks the session (cells
lost, at risk, the margin): the margin over time. The events the session reports (bad fixes,
gaps, off route, jumps, over the speed bound, range holds, cells at risk) are returned.

*A recorded track* has no ground truth: the deadline it is scored against is the running
maximum of every fix's projection onto the route (an independent matcher with no speed bound
and no outlier gate), which GPS noise can only move forwards — the scoring is conservative by
about the noise. Cells beyond the GV's last progress never expire and are not scored.

With a UAV model (``uav=``, :mod:`aheadcover.live.uav`), the UAV flies the session's commands
between two fixes within its speed, acceleration and turn limits; the session is told where it
really is and re-times what it has not started (:meth:`~aheadcover.live.session.LiveSession.
observe_uav`), and what the UAV *flew* is scored, not what it was told. The same UAV model
flies the fixed schedule (open loop: nobody re-times it), so the two stay comparable.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import InputError, ParameterError, check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.live.gv import LiveEvent, gv_route_of
from aheadcover.live.matching import RouteMatcher
from aheadcover.live.profiles import GVMotion
from aheadcover.live.risk import RiskMonitor, RiskReport
from aheadcover.live.session import LiveOptions, LiveSession
from aheadcover.live.track import Fixes, synthesize_fixes
from aheadcover.live.uav import Trajectory, UAVLimits, UAVState, fly, trajectory_plan
from aheadcover.live.unknown import UnknownOptions, UnknownRouteSession
from aheadcover.plans.base import OnlinePlanner
from aheadcover.plans.plan import Plan
from aheadcover.plans.predictive import DEFAULT_STEP_S, PastStatePlanner
from aheadcover.simulation.raster import CorridorRaster, rasterize, subset_raster
from aheadcover.simulation.simulate import CoverageResult, simulate

FloatArray = NDArray[np.float64]

__all__ = ["MAX_REPLAY_STEPS", "ReplayResult", "UnknownReplayResult", "actual_raster",
           "deadline_feed", "gv_route_of", "max_uav_gv_distance", "replay", "replay_track",
           "replay_unknown", "scored_raster", "track_motion"]

#: Most calls of a replay (a GV that never arrives must not loop for ever).
MAX_REPLAY_STEPS = 10_000_000
#: How long the UAV model flies on after the end of its plan [s] (to settle onto its end).
SETTLE_S = 10.0
#: Integration step of the UAV model [s].
UAV_STEP_S = 0.1
#: How often an idle UAV's session is ticked between two fixes [s].
TICK_S = 0.1
_COLUMNS = ("t_s", "x_m", "y_m", "heading_rad", "speed_mps")
#: Where a replay's log records go, one mapping at a time (``replay --log`` writes JSON lines).
Log = Callable[[dict[str, Any]], None]


@dataclass(frozen=True)
class ReplayResult:
    """The live session's coverage and the fixed schedule's, both against the actual deadline.

    ``risk`` holds the session's risk reports over time, ``events`` everything it reported,
    ``replan_ms`` the time of each fix [ms]; ``motion`` is the deadline it was scored against
    (its progress along ``gv_route``, where the GV drives).
    """

    live: CoverageResult
    fixed: CoverageResult
    live_max_uav_gv_distance_m: float
    fixed_max_uav_gv_distance_m: float
    steps: int
    risk: tuple[RiskReport, ...] = ()
    events: tuple[LiveEvent, ...] = ()
    replan_ms: FloatArray = field(default_factory=lambda: np.zeros(0))
    motion: GVMotion | None = None
    gv_route: Route | None = None

    def summary(self) -> dict[str, Any]:
        """The figures of issue 19's ``replay --json``."""
        live, fixed = self.live.summary(), self.fixed.summary()
        margins = [r.margin_s for r in self.risk if math.isfinite(r.margin_s)]
        ms = self.replan_ms
        kinds: dict[str, int] = {}
        for e in self.events:
            kinds[e.kind] = kinds.get(e.kind, 0) + 1
        return {
            "coverage_fraction": live["coverage_fraction"],
            "cells_total": live["cells_total"],
            "cells_expired": live["cells_expired"],
            "cells_unseen": live["cells_unseen"],
            "uav_distance_m": self.live.plan.distance_m,
            "uav_wait_s": self.live.plan.wait_s,
            "max_uav_gv_distance_m": self.live_max_uav_gv_distance_m,
            "fixed_schedule_coverage_fraction": fixed["coverage_fraction"],
            "fixed_schedule_cells_expired": fixed["cells_expired"],
            "fixed_schedule_uav_distance_m": self.fixed.plan.distance_m,
            "fixed_schedule_uav_wait_s": self.fixed.plan.wait_s,
            "fixed_schedule_max_uav_gv_distance_m": self.fixed_max_uav_gv_distance_m,
            "replan_ms_median": float(np.median(ms)) if ms.size else None,
            "replan_ms_p99": float(np.percentile(ms, 99)) if ms.size else None,
            "min_margin_s": min(margins) if margins else None,
            "max_cells_at_risk": max((r.cells_at_risk for r in self.risk), default=0),
            "events": kinds,
            "steps": self.steps,
        }


def actual_raster(raster: CorridorRaster, motion: GVMotion) -> CorridorRaster:
    """``raster`` with each cell's expiry the time the *actual* deadline reaches its ``s*``."""
    return dataclasses.replace(raster, expiry_s=np.asarray(motion.time_at_m(raster.s_m),
                                                           dtype=float))


def max_uav_gv_distance(plan: Plan, gv_route: Route, motion: GVMotion,
                        step_s: float = 0.5) -> float:
    """Largest distance between the UAV flying ``plan`` and the GV [m].

    The GV is at ``motion``'s progress along ``gv_route`` (:func:`gv_route_of` for a corridor);
    both are sampled every ``step_s`` from 0 to the plan's end.
    """
    t = np.arange(0.0, plan.end_time_s + step_s, check_positive("step_s", step_s))
    x, y, _ = plan.pose_at(t)
    gv = gv_route.position(np.clip(motion.progress_m(t), 0.0, gv_route.length_m))
    return float(np.max(np.hypot(x - gv[:, 0], y - gv[:, 1])))


def deadline_feed(corridor: Corridor, motion: GVMotion, rate_hz: float,
                  gps_noise_m: float | None = None, drop_fraction: float = 0.0,
                  seed: int = 0) -> tuple[FloatArray, FloatArray]:
    """Times [s] and the deadline's arc length [m] a live session is told.

    With ``gps_noise_m`` None: the truth every ``1/rate_hz``. Otherwise the GV's fixes along
    :func:`gv_route_of` at ``rate_hz`` with that noise and ``drop_fraction`` of them dropped
    (:func:`~aheadcover.live.track.synthesize_fixes`, ``seed``), matched to the route by a
    :class:`~aheadcover.live.matching.RouteMatcher` bounded 10 % above the motion's top speed.
    """
    dt = 1.0 / check_positive("rate_hz", rate_hz)
    if gps_noise_m is None:
        t = np.arange(0.0, motion.end_time_s + dt, dt)
        return t, np.asarray(motion.progress_m(t), dtype=float)
    gv_route = gv_route_of(corridor)
    fixes = synthesize_fixes(gv_route, motion, rate_hz, gps_noise_m, drop_fraction, seed)
    matcher = RouteMatcher(gv_route, max_speed_mps=1.1 * motion.max_speed_mps,
                           gps_noise_m=max(float(gps_noise_m), 0.5))
    track = matcher.match_all(fixes)
    return np.asarray(fixes.t_s, dtype=float), np.asarray(track.s_m, dtype=float)


def scored_raster(raster: CorridorRaster, motion: GVMotion) -> CorridorRaster:
    """The cells the deadline reaches (``s* <= motion.end_m``), expiring when it does."""
    keep = np.asarray(raster.s_m <= motion.end_m + 1e-9)
    if not keep.any():
        raise ParameterError("the GV never reaches the corridor: there is nothing to score")
    if not keep.all():
        raster = subset_raster(raster, keep)
    return actual_raster(raster, motion)


@dataclass
class _Flight:
    """A UAV model flying the session's commands between two calls, its position fed back."""

    limits: UAVLimits
    dt_s: float
    state: UAVState | None = None
    pieces: list[Trajectory] = field(default_factory=list)

    def to(self, session: LiveSession, t: float) -> None:
        """Fly what the session has given the UAV up to ``t``; tell the session where it is."""
        if not session.flown:
            return
        t0 = session.flown[0].start_s if self.state is None else self.state.t_s
        if t <= t0 + 1e-9:
            return
        traj = fly(self.limits, session.plan(since_s=t0), t0, t, self.dt_s, self.state)
        self.pieces.append(traj)
        self.state = traj.state()
        session.observe_uav(t, self.state.x_m, self.state.y_m)

    def land(self, session: LiveSession) -> None:
        """Fly to the end of the plan and a settling time beyond it."""
        plan = session.plan()
        self.to(session, plan.end_time_s + SETTLE_S)

    def flown(self) -> Plan:
        """Everything flown, as a plan for the simulator (:func:`trajectory_plan`)."""
        if not self.pieces:
            raise ParameterError("the UAV model has flown nothing")
        parts = [self.pieces[0]] + [Trajectory(*(getattr(p, n)[1:] for n in _COLUMNS))
                                    for p in self.pieces[1:] if len(p) > 1]
        traj = Trajectory(*(np.concatenate([getattr(p, n) for p in parts]) for n in _COLUMNS))
        return trajectory_plan(traj)


@dataclass
class _Drive:
    """What a replay collects while it feeds the session."""

    session: LiveSession
    raster: CorridorRaster
    risk_every_s: float | None
    risk: list[RiskReport] = field(default_factory=list)
    replan_ms: list[float] = field(default_factory=list)
    steps: int = 0
    next_risk_s: float = 0.0
    monitor: RiskMonitor | None = None
    flight: _Flight | None = None
    log: Log | None = None
    _given: int = 0
    _told: int = 0

    def __post_init__(self) -> None:
        if self.risk_every_s is not None:
            self.monitor = RiskMonitor(self.raster)

    def after(self, t: float) -> None:
        self.steps += 1
        if self.monitor is not None and self.risk_every_s is not None and t >= self.next_risk_s:
            self.risk.append(self.monitor.check(self.session))
            self.next_risk_s = t + self.risk_every_s
            if self.log is not None:
                self.log({"kind": "risk", **self.risk[-1].as_dict()})
        if self.log is not None:
            self._log_new(t)

    def _log_new(self, t: float) -> None:
        """Log the segments given and the events reported since the last call."""
        assert self.log is not None
        session = self.session
        flown, events = session.flown, session.events
        for f in flown[self._given:]:
            seg = f.segment
            ends = seg.position(np.array([0.0, seg.total_length]))
            self.log({"kind": "command", "t_s": t, "start_s": f.start_s, "label": f.label,
                      "length_m": seg.total_length, "speed_mps": session.uav_speed_mps,
                      "x0_m": float(ends[0, 0]), "y0_m": float(ends[0, 1]),
                      "x1_m": float(ends[1, 0]), "y1_m": float(ends[1, 1])})
        for e in events[self._told:]:
            self.log({"kind": "event", "t_s": e.t_s, "event": e.kind, "message": e.message})
        self._given, self._told = len(flown), len(events)

    def feed(self, t_all: list[float], a_all: list[float], b_all: list[float],
             fixes: bool) -> float:
        """Feed ``(t, x, y)`` fixes (or ``(t, s, nan)`` deadlines); the last time [s].

        Between two fixes the session is ticked every :data:`TICK_S` while the UAV is idle
        (:meth:`~aheadcover.live.session.LiveSession.tick`), as a real-time loop would.
        """
        session = self.session
        t = 0.0
        n = len(t_all)
        for k, (t, a, b) in enumerate(zip(t_all, a_all, b_all, strict=True)):
            if self.flight is not None:
                self.flight.to(session, t)
                if self.log is not None and self.flight.state is not None:
                    st = self.flight.state
                    self.log({"kind": "uav", "t_s": st.t_s, "x_m": st.x_m, "y_m": st.y_m,
                              "lag_s": session.uav_lag_s})
            if self.log is not None:
                self._log_fix(t, a, b, fixes)
            t0 = time.perf_counter()
            if fixes:
                session.feed_fix(t, a, b)
            else:
                session.advance(t, a)
            self.replan_ms.append(1e3 * (time.perf_counter() - t0))
            self.after(t)
            if k + 1 < n:
                self._idle(t, t_all[k + 1])
        return t

    def _idle(self, t: float, t_next: float) -> None:
        """Tick the session while the UAV is idle before the next fix."""
        session = self.session
        tt = t + TICK_S
        while tt < t_next - 1e-9 and not session.holding:
            if session.uav_free_at_s > tt:
                tt = session.uav_free_at_s  # busy: the next chance is when it is free
                continue
            session.tick(tt)
            tt += TICK_S

    def _log_fix(self, t: float, a: float, b: float, fixes: bool) -> None:
        assert self.log is not None
        if fixes:
            self.log({"kind": "fix", "t_s": t, "x_m": a, "y_m": b})
            return
        g = self.session.gv_route
        x, y = g.position(min(max(a, 0.0), g.length_m))
        self.log({"kind": "fix", "t_s": t, "x_m": float(x), "y_m": float(y), "s_m": a})

    def finish(self, t: float, dt: float, end_m: float, *, strict: bool) -> None:
        """After the feed: time goes on with the deadline at ``end_m`` until the UAV is done.

        Done: everything planned is flown, or nothing more can be (the GV stays where it
        stopped: before the route's end, off the route, or too far for the link range). With
        ``strict`` (the GV reached the route's end), a range hold then is an error.
        """
        session = self.session
        while not session.finished:
            t += dt
            if self.flight is not None:
                self.flight.to(session, t)
            session.advance(t, end_m)
            self.after(t)
            idle = t >= session.uav_free_at_s
            if idle and (not session.pending or session.range_held or session.holding):
                if strict and session.range_held:
                    raise ParameterError(
                        f"the GV has stopped at the route's end and the UAV may not fly on: "
                        f"max_range_m = {session.options.max_range_m:g} m is less than the "
                        "distance to what is left to cover")
                break
            if self.steps > MAX_REPLAY_STEPS:
                raise ParameterError(f"the replay did not end within {MAX_REPLAY_STEPS} steps: "
                                     "does the GV reach the route's end?")
        if self.flight is not None:
            self.flight.land(session)


def _score(drive: _Drive, planner: OnlinePlanner, uav_speed_mps: float, motion: GVMotion,
           raster: CorridorRaster) -> ReplayResult:
    session = drive.session
    corridor = session.corridor
    live_plan = session.plan() if drive.flight is None else drive.flight.flown()
    fixed_plan = planner.plan(corridor, uav_speed_mps)
    if drive.flight is not None:  # the same UAV flies the fixed schedule, open loop
        fixed_plan = trajectory_plan(fly(drive.flight.limits, fixed_plan,
                                         float(fixed_plan.start_time_s[0]),
                                         fixed_plan.end_time_s + SETTLE_S, UAV_STEP_S))
    ras = scored_raster(raster, motion)
    gv_route = session.gv_route
    return ReplayResult(simulate(live_plan, ras), simulate(fixed_plan, ras),
                        max_uav_gv_distance(live_plan, gv_route, motion),
                        max_uav_gv_distance(fixed_plan, gv_route, motion), drive.steps,
                        tuple(drive.risk), session.events, np.asarray(drive.replan_ms), motion,
                        gv_route)


def _check_steps(duration_s: float, rate_hz: float) -> float:
    dt = 1.0 / check_positive("rate_hz", rate_hz)
    need = (duration_s + 1.0) / dt
    if not need <= MAX_REPLAY_STEPS:
        raise ParameterError(f"a replay of {duration_s:.4g} s at {rate_hz:g} Hz needs "
                             f"{need:.3g} steps (at most {MAX_REPLAY_STEPS:,}): a lower fix rate "
                             "or a shorter drive")
    return dt


def replay(corridor: Corridor, planner: OnlinePlanner, uav_speed_mps: float, motion: GVMotion,
           *, rate_hz: float = 1.0, cell_m: float = 5.0, raster: CorridorRaster | None = None,
           options: LiveOptions | None = None, gps_noise_m: float | None = None,
           drop_fraction: float = 0.0, seed: int = 0, risk_every_s: float | None = None,
           uav: UAVLimits | None = None, log: Log | None = None) -> ReplayResult:
    """Run a live session against the deadline's ``motion`` and score it and the fixed schedule.

    Parameters
    ----------
    corridor : Corridor
        The route and the *planned* GV speed.
    planner : OnlinePlanner
    uav_speed_mps : float
    motion : GVMotion
        The deadline's actual progress along the route (e.g.
        ``parse_profile(spec, v_gv, L, start_delay_s=corridor.delay_s)``).
    rate_hz : float
        How often the session is told the deadline's position (the fix rate).
    cell_m : float
        Cell side of the scoring raster [m] (if ``raster`` is not given).
    raster : CorridorRaster, optional
    options : LiveOptions, optional
    gps_noise_m, drop_fraction, seed
        With ``gps_noise_m`` given, the session is fed noisy GV fixes along
        :func:`gv_route_of` (:func:`~aheadcover.live.track.synthesize_fixes`), which it matches
        itself (:meth:`~aheadcover.live.session.LiveSession.feed_fix`), instead of the truth.
        After the last fix the GV is taken to be where its motion ends.
    risk_every_s : float, optional
        How often the session's risk is taken [s] (None: never; it simulates the schedule).
    uav : UAVLimits, optional
        A UAV model (:mod:`aheadcover.live.uav`) that flies the commands between two fixes
        and whose position is fed back (:meth:`~aheadcover.live.session.LiveSession.observe_uav`);
        what it flew is scored. Default: the UAV flies the commands exactly.
    log : callable, optional
        Called with one record (a mapping) per fix fed (``kind: fix``: the GV's position, and
        in a truth feed its progress ``s_m``), segment given (``command``), event (``event``),
        risk report (``risk``) and UAV position (``uav``), in order.
    """
    dt = _check_steps(motion.end_time_s, rate_hz)
    ras = raster if raster is not None else rasterize(corridor, cell_m)
    if risk_every_s is not None:
        check_positive("risk_every_s", risk_every_s)
    drive = _Drive(LiveSession(corridor, planner, uav_speed_mps, options), ras, risk_every_s,
                   flight=None if uav is None else _Flight(uav, UAV_STEP_S), log=log)
    if gps_noise_m is None:
        t_feed = np.arange(0.0, motion.end_time_s + dt, dt)
        s_feed = np.asarray(motion.progress_m(t_feed), dtype=float)
        t = drive.feed(t_feed.tolist(), s_feed.tolist(), [math.nan] * t_feed.size, fixes=False)
    else:
        f = synthesize_fixes(drive.session.gv_route, motion, rate_hz, gps_noise_m,
                             drop_fraction, seed)
        t = drive.feed(f.t_s.tolist(), f.x_m.tolist(), f.y_m.tolist(), fixes=True)
    drive.finish(t, dt, motion.end_m, strict=True)
    return _score(drive, planner, uav_speed_mps, motion, ras)


def track_motion(gv_route: Route, fixes: Fixes) -> GVMotion:
    """The deadline a recorded track is scored against (see the module docstring).

    Every fix projected onto ``gv_route`` by a matcher with no speed bound worth the name
    (100 m/s) and no outlier gate, its running maximum taken; a fix with a repeated progress
    is dropped so that the progress increases between the samples kept.
    """
    matcher = RouteMatcher(gv_route, max_speed_mps=100.0, gate_sigma=None, search_ahead_m=200.0)
    raw = matcher.match_all(fixes).s_raw_m
    s = np.maximum.accumulate(np.clip(raw, 0.0, gv_route.length_m))
    if fixes.t_s.size < 2:
        raise InputError("a track needs at least two fixes to replay")
    return GVMotion.from_progress(fixes.t_s, s, description="recorded track")


def replay_track(corridor: Corridor, planner: OnlinePlanner, uav_speed_mps: float,
                 fixes: Fixes, *, gv_route: Route | None = None, cell_m: float = 5.0,
                 raster: CorridorRaster | None = None, options: LiveOptions | None = None,
                 risk_every_s: float | None = None, uav: UAVLimits | None = None,
                 log: Log | None = None, rejected: Sequence[str] = ()) -> ReplayResult:
    """Run a live session against a recorded GV track and score it (see the module docstring).

    ``gv_route`` is the route the GV drives, the corridor's route behind ``d_map`` of it
    (default :func:`gv_route_of`: a straight lead-in). The fixes' times count from the
    session's start. After the last fix the GV stays where it was. ``risk_every_s``, ``uav``
    and ``log`` as for :func:`replay`; ``rejected`` names fixes the reader dropped
    (:func:`~aheadcover.live.track.load_track`), reported as ``fix-rejected`` events.
    """
    if not isinstance(fixes, Fixes):
        raise ParameterError("fixes must be a Fixes")
    rate = max(1.0, (len(fixes) - 1) / max(fixes.duration_s, 1e-9))
    _check_steps(float(fixes.t_s[-1]), rate)
    ras = raster if raster is not None else rasterize(corridor, cell_m)
    session = LiveSession(corridor, planner, uav_speed_mps, options, gv_route=gv_route)
    motion = track_motion(session.gv_route, fixes)
    for why in rejected:
        session.add_event(LiveEvent(float(fixes.t_s[0]), "fix-rejected", why))
    drive = _Drive(session, ras, risk_every_s,
                   flight=None if uav is None else _Flight(uav, UAV_STEP_S), log=log)
    t = drive.feed(fixes.t_s.tolist(), fixes.x_m.tolist(), fixes.y_m.tolist(), fixes=True)
    drive.finish(t, 1.0, session.deadline_m, strict=False)
    return _score(drive, planner, uav_speed_mps, motion, ras)


# ---------------------------------------------------------------------- unknown route (ch. 4)
@dataclass(frozen=True)
class UnknownReplayResult:
    """An unknown-route live session scored against the actual deadline.

    The deadline is ``d_map`` ahead of the GV along the route the planner never saw;
    ``n_premapped`` cells were left out as mapped before the start (ch. 4's convention).
    """

    live: CoverageResult
    events: tuple[LiveEvent, ...]
    n_premapped: int
    max_uav_gv_distance_m: float
    replan_ms: FloatArray
    #: the deadline's actual motion (the GV's progress along ``gv_route``, the corridor's route)
    motion: GVMotion | None = None
    gv_route: Route | None = None
    #: with a UAV model: the commanded plan's score (``live`` is then what the UAV flew)
    commanded: CoverageResult | None = None

    def summary(self) -> dict[str, Any]:
        """The figures of ``replay --route-known none --json``."""
        s = self.live.summary()
        ms = self.replan_ms
        kinds: dict[str, int] = {}
        for e in self.events:
            kinds[e.kind] = kinds.get(e.kind, 0) + 1
        out = {"coverage_fraction": s["coverage_fraction"], "cells_total": s["cells_total"],
               "cells_expired": s["cells_expired"], "cells_unseen": s["cells_unseen"],
               "cells_premapped": self.n_premapped, "uav_distance_m": self.live.plan.distance_m,
               "max_uav_gv_distance_m": self.max_uav_gv_distance_m,
               "replan_ms_median": float(np.median(ms)) if ms.size else None,
               "replan_ms_p99": float(np.percentile(ms, 99)) if ms.size else None,
               "events": kinds}
        if self.commanded is not None:
            out["commanded_coverage_fraction"] = self.commanded.summary()["coverage_fraction"]
        return out


def replay_unknown(corridor: Corridor, planner: PastStatePlanner, uav_speed_mps: float,
                   fixes: Fixes, *, gv_max_speed_mps: float | None = None,
                   truth: GVMotion | None = None, cell_m: float = 5.0,
                   raster: CorridorRaster | None = None, options: UnknownOptions | None = None,
                   step_s: float = DEFAULT_STEP_S, rejected: Sequence[str] = (),
                   uav: UAVLimits | None = None, log: Log | None = None) -> UnknownReplayResult:
    """Run the arc policy (or another past-only planner) live on GV fixes; score it.

    The GV drives ``corridor.route`` from its start at the first fix (time 0); the planner gets
    its fixes only (:class:`~aheadcover.live.unknown.UnknownRouteSession`), told the GV's speed
    bound ``gv_max_speed_mps`` (default the corridor's ``v_gv``). A cell at ``s*`` expires when
    the GV reaches ``s* − d_map`` by ``truth`` (its progress along the route; default the fixes'
    running maximum projection, :func:`track_motion`). Cells within the premapped disc around
    the route's start (radius ``R + f/2``, ch. 4) and beyond the last deadline are not scored.

    With a UAV model ``uav`` (:mod:`aheadcover.live.uav`) the UAV flies the commands and what
    it flew is scored (``live``; the commands' own score is ``commanded``): the arc policy plans
    from the GV's past alone, so the flight does not feed back into the commands. ``log`` is
    called with one record per fix fed (``kind: fix``), per event (``event``) and, with a UAV
    model, per flown sample (``uav``, every second), in order.
    """
    if not isinstance(fixes, Fixes):
        raise ParameterError("fixes must be a Fixes")
    v_max = corridor.gv_speed_mps if gv_max_speed_mps is None else check_positive(
        "gv_max_speed_mps", gv_max_speed_mps)
    session = UnknownRouteSession(planner, corridor.width_m, corridor.footprint_m,
                                  corridor.d_map_m, v_max, uav_speed_mps, step_s, options)
    for why in rejected:
        session.add_event(LiveEvent(float(fixes.t_s[0]), "fix-rejected", why))
    ms: list[float] = []
    n_events = len(session.events)
    for t, x, y in zip(fixes.t_s.tolist(), fixes.x_m.tolist(), fixes.y_m.tolist(), strict=True):
        t0 = time.perf_counter()
        session.feed_fix(t, x, y)
        ms.append(1e3 * (time.perf_counter() - t0))
        if log is not None:
            log({"kind": "fix", "t_s": t, "x_m": x, "y_m": y})
            for e in session.events[n_events:]:
                log({"kind": "event", "t_s": e.t_s, "event": e.kind, "message": e.message})
            n_events = len(session.events)
    motion = truth if truth is not None else track_motion(corridor.route, fixes)
    commanded = plan = session.plan()
    if uav is not None:
        t0_s, t1_s = float(plan.start_time_s[0]), float(plan.end_time_s)
        traj = fly(uav, plan, t0_s, t1_s, UAV_STEP_S)
        plan = trajectory_plan(traj)
        if log is not None:
            every = max(1, round(1.0 / UAV_STEP_S))
            for k in range(0, len(traj), every):
                log({"kind": "uav", "t_s": float(traj.t_s[k]), "x_m": float(traj.x_m[k]),
                     "y_m": float(traj.y_m[k]), "speed_mps": float(traj.speed_mps[k])})
    ras = raster if raster is not None else rasterize(corridor, cell_m)
    radius = _premap_radius(planner, session)
    p0 = corridor.route.position(0.0)
    d = corridor.d_map_m
    keep = (np.hypot(ras.x - p0[0], ras.y - p0[1]) > radius) & (ras.s_m <= motion.end_m + d)
    if not keep.any():
        raise ParameterError("no cell to score: the GV does not get beyond the premapped disc "
                             f"of {radius:.0f} m")
    sub = subset_raster(ras, keep)
    sub = dataclasses.replace(sub, expiry_s=np.asarray(
        motion.time_at_m(np.maximum(sub.s_m - d, 0.0)), dtype=float))
    return UnknownReplayResult(simulate(plan, sub), session.events, int((~keep).sum()),
                               max_uav_gv_distance(plan, corridor.route, motion),
                               np.asarray(ms), motion, corridor.route,
                               None if uav is None else simulate(commanded, sub))


def _premap_radius(planner: PastStatePlanner, session: UnknownRouteSession) -> float:
    """``R + f/2``: the arc policy's radius plus half a footprint (ch. 4's premapped disc)."""
    from aheadcover.theory.predictive import arc_policy_radius, r_upper

    par = session.params
    radius = getattr(planner, "arc_radius_m", None)
    R = float(radius(par)) if callable(radius) else arc_policy_radius(
        r_upper(par.d_map_m, par.width_m), par.footprint_m)
    return R + 0.5 * par.footprint_m
