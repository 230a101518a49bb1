"""Replay a live session against a GV that does not keep to schedule, and score it.

:func:`replay` feeds a :class:`~aheadcover.live.session.LiveSession` with the deadline's actual
progress (a :class:`~aheadcover.live.profiles.GVMotion`, sampled at ``rate_hz``), then scores
what the UAV flew with the simulator against the *actual* deadline: a cell at sweep position
``s*`` expires when the real deadline reaches ``s*``. Beside it, the same scoring of today's
fixed schedule — the offline plan timed for the planned ``v_gv`` (what ``export`` writes) —
shows what live planning buys.

The session is fed either the truth or noisy, partly dropped GV fixes matched to the route
(:func:`deadline_feed`). Not built yet (issue 19): a UAV kinematic model integrating the
commands, recorded tracks.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import ParameterError, check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import Route
from aheadcover.live.matching import RouteMatcher
from aheadcover.live.profiles import GVMotion
from aheadcover.live.session import LiveOptions, LiveSession
from aheadcover.live.track import synthesize_fixes
from aheadcover.plans.base import WindowPlanner
from aheadcover.plans.plan import Plan
from aheadcover.simulation.raster import CorridorRaster, rasterize
from aheadcover.simulation.simulate import CoverageResult, simulate

FloatArray = NDArray[np.float64]

#: Most calls of a replay (a GV that never arrives must not loop for ever).
MAX_REPLAY_STEPS = 10_000_000


@dataclass(frozen=True)
class ReplayResult:
    """The live session's coverage and the fixed schedule's, both against the actual deadline."""

    live: CoverageResult
    fixed: CoverageResult
    live_max_uav_gv_distance_m: float
    fixed_max_uav_gv_distance_m: float
    steps: int

    def summary(self) -> dict[str, Any]:
        """The figures of issue 19's ``replay --json``, those built so far."""
        live, fixed = self.live.summary(), self.fixed.summary()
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
            "fixed_schedule_max_uav_gv_distance_m": self.fixed_max_uav_gv_distance_m,
            "steps": self.steps,
        }


def actual_raster(raster: CorridorRaster, motion: GVMotion) -> CorridorRaster:
    """``raster`` with each cell's expiry the time the *actual* deadline reaches its ``s*``."""
    return dataclasses.replace(raster, expiry_s=np.asarray(motion.time_at_m(raster.s_m),
                                                           dtype=float))


def max_uav_gv_distance(plan: Plan, corridor: Corridor, motion: GVMotion,
                        step_s: float = 0.5) -> float:
    """Largest distance between the UAV flying ``plan`` and the GV moving by ``motion`` [m].

    The GV is ``d_map`` behind the deadline (at the route's start before it reaches it); both
    are sampled every ``step_s`` from 0 to the plan's end.
    """
    t = np.arange(0.0, plan.end_time_s + step_s, check_positive("step_s", step_s))
    x, y, _ = plan.pose_at(t)
    s_gv = np.clip(motion.progress_m(t) - corridor.d_map_m, 0.0, corridor.length_m)
    gv = corridor.route.position(s_gv)
    return float(np.max(np.hypot(x - gv[:, 0], y - gv[:, 1])))


def gv_route_of(corridor: Corridor) -> Route:
    """The route the GV drives: ``d_map`` of straight lead-in, then the corridor's route.

    In the corridor's convention the GV starts ``d_map`` behind the deadline's start, so its
    progress along this route equals the deadline's arc length along the corridor's route.
    """
    route = corridor.route
    d = corridor.d_map_m
    if d <= 0.0:
        return route
    x, y, h = route.path.start_pose()
    lead = ArcPath.line((x - d * np.cos(h), y - d * np.sin(h)), (x, y))
    return Route(ArcPath.from_pieces([lead, route.path]))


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


def replay(corridor: Corridor, planner: WindowPlanner, uav_speed_mps: float, motion: GVMotion,
           *, rate_hz: float = 1.0, cell_m: float = 5.0, raster: CorridorRaster | None = None,
           options: LiveOptions | None = None, gps_noise_m: float | None = None,
           drop_fraction: float = 0.0, seed: int = 0) -> ReplayResult:
    """Run a live session against the deadline's ``motion`` and score it and the fixed schedule.

    Parameters
    ----------
    corridor : Corridor
        The route and the *planned* GV speed.
    planner : WindowPlanner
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
        With ``gps_noise_m`` given, the session is fed noisy GV fixes through the route
        matcher (:func:`deadline_feed`) instead of the truth. After the last fix the GV is
        taken to be where its motion ends.
    """
    dt = 1.0 / check_positive("rate_hz", rate_hz)
    need = (motion.end_time_s + 1.0) / dt
    if not need <= MAX_REPLAY_STEPS:
        raise ParameterError(f"a replay of {motion.end_time_s:.4g} s at {rate_hz:g} Hz needs "
                             f"{need:.3g} steps (at most {MAX_REPLAY_STEPS:,}): a lower fix rate "
                             "or a shorter drive")
    session = LiveSession(corridor, planner, uav_speed_mps, options)
    t_feed, s_feed = deadline_feed(corridor, motion, rate_hz, gps_noise_m, drop_fraction, seed)
    for t, s in zip(t_feed.tolist(), s_feed.tolist(), strict=True):
        session.advance(t, s)
    t, steps = float(t_feed[-1]), int(t_feed.size)
    while not session.finished:
        t += dt
        given = session.advance(t, motion.end_m)
        if not given and session.pending and t > motion.end_time_s:
            raise ParameterError(f"the GV has stopped at the route's end and the UAV may not fly "
                                 f"on: max_range_m = {session.options.max_range_m:g} m is less "
                                 "than the distance to what is left to cover")
        steps += 1
        if steps > MAX_REPLAY_STEPS:
            raise ParameterError(f"the replay did not end within {MAX_REPLAY_STEPS} steps: "
                                 "does the GV reach the route's end?")
    live_plan = session.plan()
    fixed_plan = planner.plan(corridor, uav_speed_mps)
    ras = actual_raster(raster if raster is not None else rasterize(corridor, cell_m), motion)
    return ReplayResult(simulate(live_plan, ras), simulate(fixed_plan, ras),
                        max_uav_gv_distance(live_plan, corridor, motion),
                        max_uav_gv_distance(fixed_plan, corridor, motion), steps)
