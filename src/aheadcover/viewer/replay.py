"""Scenes of live runs: the known-route view with the vehicle and the deadline where they *were*.

A replay (:func:`aheadcover.live.replay.replay`) or a live session over MAVLink is scored
against the deadline's actual progress; its page is a ``known`` scene whose vehicle and deadline
tracks come from that progress (:class:`~aheadcover.live.profiles.GVMotion`) instead of the
corridor's schedule.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.io.frame import LocalFrame
from aheadcover.viewer.scene import TIME_SAMPLES, Scene, known_scene

FloatArray = NDArray[np.float64]


def actual_tracks(corridor: Any, motion: Any, gv_route: Any, times: Any
                  ) -> tuple[FloatArray, FloatArray]:
    """The vehicle's and the deadline's actual positions at ``times``.

    Parameters
    ----------
    corridor : Corridor
        The corridor the run was scored on (its route is the end of ``gv_route``).
    motion : GVMotion
        The deadline's actual progress along the corridor's route; the GV's along ``gv_route``.
    gv_route : Route
        The route the GV drives: ``d_map`` of lead-in (or recorded route) before the corridor.
    times : (n,) array
        Times [s].

    Returns
    -------
    gv_track : (n, 3) array
        Rows ``t, x, y`` of the GV along ``gv_route`` (the lead-in included).
    deadline_track : (n, 5) array
        Rows ``t, xl, yl, xr, yr``: the deadline's left and right ends.
    """
    t = np.asarray(times, dtype=float)
    route = corridor.route
    s = np.asarray(motion.progress_m(t), dtype=float)
    # the GV's arc length along gv_route is the deadline's along the corridor's route (it drives
    # d_map behind it); on the lead-in (or the recorded route before the corridor) it is drawn
    # there, where it really is
    gv = np.asarray(gv_route.position(np.clip(s, 0.0, gv_route.length_m)), dtype=float)
    gv[~np.isfinite(s)] = np.nan
    p, _, n = route.frame(np.clip(s, 0.0, route.length_m))
    h = 0.5 * corridor.width_m
    return np.column_stack([t, gv]), np.column_stack([t, p + h * n, p - h * n])


def live_known_scene(result: Any, motion: Any, gv_route: Any, *, frame: LocalFrame | None = None,
                     title: str = "", notes: Sequence[str] = ()) -> Scene:
    """A ``known`` scene of ``result`` with the vehicle and the deadline where they were.

    ``result`` is a CoverageResult scored against ``motion``; the slider runs to the latest of
    the schedule's end, the UAV's and the GV's.
    """
    if motion is None or gv_route is None:
        raise ParameterError("the run holds no GV motion to view")
    t_end = float(max(result.raster.corridor.end_time_s, result.plan.end_time_s,
                      motion.end_time_s))
    gv, deadline = actual_tracks(result.raster.corridor, motion, gv_route,
                                 np.linspace(0.0, t_end, TIME_SAMPLES))
    return known_scene(result, frame=frame, title=title, gv_track=gv, deadline_track=deadline,
                       notes=notes, t_end_s=t_end)


def replay_tracks(result: Any, times: Any) -> tuple[FloatArray, FloatArray]:
    """:func:`actual_tracks` of a :class:`~aheadcover.live.replay.ReplayResult`."""
    if result.motion is None or result.gv_route is None:
        raise ParameterError("the replay result holds no GV motion to view")
    return actual_tracks(result.live.raster.corridor, result.motion, result.gv_route, times)


def replay_scene(result: Any, *, frame: LocalFrame | None = None, title: str = "",
                 notes: Sequence[str] = ()) -> Scene:
    """The view of a known-route replay: its live coverage, the actual vehicle and deadline.

    Parameters
    ----------
    result : ReplayResult
    frame : LocalFrame, optional
        WGS84 origin of the local frame.
    title : str
    notes : sequence of str
        Lines under the title.
    """
    return live_known_scene(result.live, result.motion, result.gv_route, frame=frame,
                            title=title, notes=notes)


def session_scene(session: Any, raster: Any, *, frame: LocalFrame | None = None,
                  title: str = "", notes: Sequence[str] = ()) -> Scene:
    """The view of a live session (``aheadcover live``): the commands it gave, scored.

    The UAV's commanded plan against the deadline the session observed.

    Parameters
    ----------
    session : LiveSession
        After its run: its deadline history and the plan it gave the UAV.
    raster : CorridorRaster
        The corridor's cells.
    """
    from aheadcover.live.profiles import GVMotion
    from aheadcover.live.replay import scored_raster
    from aheadcover.simulation.simulate import simulate

    t, s = session.deadline_history
    if t.size < 2 or not session.flown:
        raise FileFormatError("the live run holds an empty run (it gave the UAV nothing to fly "
                              "or saw the GV less than twice): nothing to view")
    keep = np.concatenate([[True], (np.diff(s) > 0) & (np.diff(t) > 0)])
    motion = GVMotion.from_progress(t[keep], s[keep], description="live")
    result = simulate(session.plan(), scored_raster(raster, motion))
    return live_known_scene(result, motion, session.gv_route, frame=frame, title=title,
                            notes=notes)
