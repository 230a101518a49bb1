"""The view of an unknown-route run (thesis ch. 4): the GV's past, the deadline set, the arc policy.

A ``replay --route-known none`` run (:class:`~aheadcover.live.replay.UnknownReplayResult`) as a
:class:`~aheadcover.viewer.scene.Scene` of kind ``unknown``. The planner never saw the route;
the page shows what it could know and what it did, at any time ``t``:

* the GV's past track up to ``t`` and its *actual* deadline (``d_map`` ahead along the route);
* the set of possible deadlines for the GV's pose at sampled times: the outer boundary of
  :func:`~aheadcover.kinematics.reachable.deadline_boundary` (a Dubins GV of turning radius
  ``rho``, for the GV at the origin heading north) carried to the GV's pose by
  :func:`~aheadcover.kinematics.reachable.movement_transform` (A.9)-(A.10); the page shows the
  sample nearest ``t``;
* its bounds: the forward half disc of radius ``r_D`` (4.4), inside the set, and the disc of
  radius ``r_D_bar = d_map + w/2`` (4.7) holding it; the arc policy's half circle of radius
  ``R = r_D_bar + 3f/2`` around the GV, on which the UAV flies; the premapped disc ``R + f/2``
  around the route's start (ch. 4's convention: those cells are not scored);
* the UAV's flown path (and, when a UAV model flew them, the commands) and footprint;
* the cells by state (seen in time, expired, not yet due), as in the known-route view.

The set and its bounds need the GV's turning radius ``rho``: by default the route's tightest
turn (``replay``'s ``route_min_radius_m``; ``2 d_map / pi`` on a route with no turn). The lower
bound (4.4) needs ``l = sqrt(d_map^2 + (w/2)^2) - rho pi/2 >= 2 rho``; for a wider turn the
exact angle of A.2 is used where it exists, else there is no ``r_D`` to draw.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.io.frame import LocalFrame
from aheadcover.viewer.scene import (
    TIME_SAMPLES,
    Scene,
    need_array,
    polyline,
    trajectory_rows,
    validate_cells,
)

__all__ = ["MAX_SET_SAMPLES", "SET_SECTORS", "deadline_set_boundary", "unknown_scene",
           "validate"]

FloatArray = NDArray[np.float64]

#: Times at which the deadline set is drawn, at most (the page shows the nearest one).
MAX_SET_SAMPLES = 300
#: Polar sectors of the deadline set's boundary (1.5°): at most this many points per sample.
SET_SECTORS = 240
#: Grid spacing of the boundary's end poses: ``(d_map + w/2) / SET_SPACING`` (a tenth of a metre
#: from :func:`~aheadcover.kinematics.reachable.deadline_boundary`'s default, 5 times faster).
SET_SPACING = 250
#: Events listed in the page, at most.
MAX_EVENTS = 200
#: The figures of ``meta["bounds"]`` (what the page's panel shows).
BOUND_KEYS = ("d_map_m", "width_m", "footprint_m", "rho_m", "rho_source", "gv_max_speed_mps",
              "r_lower_m", "r_lower_form", "r_upper_m", "r_set_forward_min_m", "r_set_max_m",
              "deadline_set_width_m", "arc_radius_m", "premap_radius_m",
              "necessary_uav_speed_mps", "gap_free_uav_speed_mps")


def _gv_poses(route: Any, motion: Any, times: FloatArray) -> FloatArray:
    """``(n, 3)`` rows ``x, y, heading`` of the GV at ``times`` (heading unwrapped)."""
    s = np.clip(np.asarray(motion.progress_m(times), dtype=float), 0.0, route.length_m)
    p, tangent, _ = route.frame(s)
    heading = np.unwrap(np.arctan2(tangent[:, 1], tangent[:, 0]))
    return np.column_stack([p, heading])


def _turn_radius(route: Any, d_map_m: float, rho_m: float | None) -> tuple[float, float, str]:
    """The GV turning radius of the deadline set, that of the gap-free speed, where they are from.

    Given, both are ``rho_m``. Else the route's tightest turn (the gap-free speed ``replay``
    reports); a route with no turn has no radius to draw the set for: it is drawn for
    ``2 d_map / pi``, the widest turn ch. 4's bounds hold for.
    """
    if rho_m is not None:
        rho = float(rho_m)
        if not (rho > 0 and math.isfinite(rho)):
            raise ParameterError(f"rho_m must be a finite number > 0, got {rho_m!r}")
        return rho, rho, "given"
    k = float(route.max_abs_curvature())
    if k > 0:
        return 1.0 / k, 1.0 / k, "the route's tightest turn"
    return 2.0 * d_map_m / math.pi, math.inf, "2 d_map / pi (the route has no turn)"


def deadline_set_boundary(d_map_m: float, width_m: float, rho_m: float) -> Any:
    """The outer boundary of the set of possible deadlines the view draws.

    :func:`~aheadcover.kinematics.reachable.deadline_boundary` in :data:`SET_SECTORS` sectors,
    end poses every ``(d_map + w/2) /`` :data:`SET_SPACING` metres, for the GV at the origin
    heading north.

    Parameters
    ----------
    d_map_m, width_m, rho_m : float
        Map distance, deadline width and GV turning radius [m].

    Returns
    -------
    DeadlineBoundary
    """
    from aheadcover.kinematics.reachable import deadline_boundary

    return deadline_boundary(d_map_m, width_m, rho_m, n_sectors=SET_SECTORS,
                             spacing_m=(d_map_m + 0.5 * width_m) / SET_SPACING,
                             estimate_tolerance=False)


def _bounds(corridor: Any, rho: float, rho_speed: float, v_max: float,
            arc_radius_m: float | None) -> tuple[dict[str, Any], Any]:
    """The radii and speeds of ch. 4 for the run, and the deadline set's boundary."""
    from aheadcover.theory.predictive import (
        arc_policy_radius,
        deadline_set_width,
        gap_free_arc_policy_speed,
        r_lower,
        r_upper,
    )

    d, w, f = corridor.d_map_m, corridor.width_m, corridor.footprint_m
    boundary = deadline_set_boundary(d, w, rho)
    r_lo: float | None = None
    form = "undefined for this d_map and rho"
    methods: tuple[tuple[Literal["small_angle", "exact"], str], ...] = (
        ("small_angle", "(4.4)"), ("exact", "A.2, exact angle"))
    for method, name in methods:
        try:
            r_lo, form = r_lower(d, w, rho, method=method), name
            break
        except ParameterError:
            continue
    r_up = r_upper(d, w)
    R = float(arc_radius_m) if arc_radius_m is not None else arc_policy_radius(r_up, f)
    width = deadline_set_width(boundary)
    forward = boundary.forward_min_radius_m  # 0: a forward sector holds no deadline
    bounds = {"d_map_m": d, "width_m": w, "footprint_m": f, "rho_m": rho,
              "gv_max_speed_mps": v_max, "r_lower_m": r_lo, "r_lower_form": form,
              "r_upper_m": r_up, "r_set_forward_min_m": forward if forward > 0 else None,
              "r_set_max_m": boundary.max_radius_m, "deadline_set_width_m": width,
              "arc_radius_m": R, "premap_radius_m": R + 0.5 * f,
              "necessary_uav_speed_mps": width * v_max / f,
              "gap_free_uav_speed_mps": gap_free_arc_policy_speed(r_up, f, rho_speed, v_max)}
    return bounds, boundary


def _deadline_sets(boundary: Any, route: Any, motion: Any, t_end: float
                   ) -> dict[str, np.ndarray]:
    """The deadline set's boundary at sampled times: polylines, where each starts, the poses."""
    from aheadcover.kinematics.reachable import movement_transform

    rel = boundary.polyline()
    n = int(min(MAX_SET_SAMPLES, max(2, math.ceil(t_end) + 1)))
    times = np.linspace(0.0, t_end, n)
    poses = _gv_poses(route, motion, times)
    sets = movement_transform(rel, poses)  # (n, points, 2)
    gap = np.full((n, 1, 2), np.nan)
    xy = np.concatenate([sets, gap], axis=1).reshape(-1, 2)
    start = (np.arange(n + 1) * (rel.shape[0] + 1)).astype(np.int32)
    return {"deadline_set_xy": xy, "deadline_set_start": start,
            "deadline_set_track": np.column_stack([times, poses])}


def _cells(live: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The cells as a known scene holds them (the page sorts them into its layer)."""
    ras = live.raster
    g = ras.grid
    grid = {"x0": float(g.x0), "y0": float(g.y0), "cell_m": float(g.cell_m),
            "nx": int(g.nx), "ny": int(g.ny)}
    raw = {"cell_flat": ras.flat.astype(np.int32),
           "cell_seen_s": np.asarray(live.cover_time_s, dtype=float),
           "cell_expiry_s": np.asarray(ras.expiry_s, dtype=float)}
    return raw, {"grid": grid}


def unknown_scene(result: Any, *, frame: LocalFrame | None = None, title: str = "",
                  notes: Sequence[str] = (), gv_max_speed_mps: float | None = None,
                  rho_m: float | None = None, arc_radius_m: float | None = None) -> Scene:
    """The scene of an unknown-route run (see the module docstring).

    Parameters
    ----------
    result : UnknownReplayResult
        From :func:`~aheadcover.live.replay.replay_unknown` (``replay --route-known none``).
    frame : LocalFrame, optional
        WGS84 origin of the local frame (the view is then drawn in lon/lat).
    title : str
        Shown at the top of the page.
    notes : sequence of str
        Lines shown under the title (what the run assumed).
    gv_max_speed_mps : float, optional
        The GV's speed bound the planner was told [m/s]; default the corridor's ``v_gv``.
    rho_m : float, optional
        GV turning radius of the deadline set and its bounds [m]; default the route's tightest
        turn (``2 d_map / pi`` on a route with no turn).
    arc_radius_m : float, optional
        The arc policy's radius ``R`` [m]; default ``r_D_bar + 3f/2``.

    Returns
    -------
    Scene
        Of kind ``unknown``.
    """
    live, motion = result.live, result.motion
    if motion is None:
        raise ParameterError("the run has no GV motion to view (replay_unknown records one)")
    corridor = live.raster.corridor
    route = result.gv_route if result.gv_route is not None else corridor.route
    plan = live.plan
    speed = (result.commanded.plan if result.commanded is not None else plan).speed_mps
    t_end = float(max(plan.end_time_s, motion.end_time_s))
    v_max = float(gv_max_speed_mps) if gv_max_speed_mps is not None else corridor.gv_speed_mps
    rho, rho_speed, rho_source = _turn_radius(route, corridor.d_map_m, rho_m)
    bounds, boundary = _bounds(corridor, rho, rho_speed, v_max, arc_radius_m)
    bounds["rho_source"] = rho_source
    times = np.linspace(0.0, t_end, TIME_SAMPLES)
    gv = _gv_poses(route, motion, times)
    s_dl = np.clip(np.asarray(motion.progress_m(times), dtype=float) + corridor.d_map_m, 0.0,
                   route.length_m)
    p, _, n = route.frame(s_dl)
    h = 0.5 * corridor.width_m
    start = route.position(0.0)
    a = np.linspace(0.0, 2.0 * math.pi, 181)
    premap = np.column_stack([start[0] + bounds["premap_radius_m"] * np.cos(a),
                              start[1] + bounds["premap_radius_m"] * np.sin(a)])
    cells, cell_meta = _cells(live)
    arrays: dict[str, np.ndarray] = {
        "route_xy": polyline(route.path), "premap_xy": premap,
        "gv_track": np.column_stack([times, gv[:, :2]]), "gv_heading_rad": gv[:, 2].copy(),
        "deadline_track": np.column_stack([times, p + h * n, p - h * n]),
        "uav0_rows": trajectory_rows(plan),
        **_deadline_sets(boundary, route, motion, t_end), **cells}
    if result.commanded is not None:
        arrays["cmd0_rows"] = trajectory_rows(result.commanded.plan)
    summary = {k: v for k, v in result.summary().items()
               if isinstance(v, (int, float, str)) or v is None}
    events = [{"t_s": float(e.t_s), "kind": str(e.kind), "message": str(e.message)}
              for e in result.events[:MAX_EVENTS]]
    meta = {
        "title": title or f"arc policy at {speed:.2f} m/s, route unknown",
        "notes": list(notes), **cell_meta, "uavs": 1,
        "uav_speeds_mps": [float(speed)], "footprint_m": float(live.footprint_m),
        "orientation": str(live.orientation), "t_end_s": t_end,
        "summary": summary, "bounds": {k: bounds[k] for k in BOUND_KEYS},
        "events": events, "events_total": len(result.events),
        "commanded": result.commanded is not None}
    return Scene("unknown", meta, arrays, frame)


def validate(scene: Scene, name: str = "the run") -> None:
    """Check an ``unknown`` scene: every array the page reads, with consistent shapes.

    A run with no UAV path, no GV track or no cells is "an empty run"; anything else that is
    missing or malformed is a one-line :class:`~aheadcover.errors.FileFormatError` naming
    ``name``.

    Parameters
    ----------
    scene : Scene
        A scene of kind ``unknown`` (:func:`unknown_scene`, or read from a run file).
    name : str
        What to call it in a message (the run file's path).
    """
    if int(scene.meta.get("uavs", 0)) < 1:
        raise FileFormatError(f"{name} holds an empty run (no UAV): nothing to view")
    need_array(scene, name, "uav0_rows", 4)
    gv = need_array(scene, name, "gv_track", 3)
    if need_array(scene, name, "gv_heading_rad", None).shape[0] != gv.shape[0]:
        raise FileFormatError(f"{name}: 'gv_heading_rad' and 'gv_track' differ in length")
    need_array(scene, name, "deadline_track", 5)
    need_array(scene, name, "route_xy", 2)
    need_array(scene, name, "premap_xy", 2)
    if "cmd0_rows" in scene.arrays:
        need_array(scene, name, "cmd0_rows", 4)
    xy = need_array(scene, name, "deadline_set_xy", 2)
    track = need_array(scene, name, "deadline_set_track", 4)
    start = need_array(scene, name, "deadline_set_start", None, 2)
    if (start.shape[0] != track.shape[0] + 1 or start[0] != 0 or start[-1] > xy.shape[0]
            or np.any(np.diff(start) < 0)):
        raise FileFormatError(f"{name}: 'deadline_set_start' does not index 'deadline_set_xy'")
    validate_cells(scene, name)
    bounds = scene.meta.get("bounds")
    if not isinstance(bounds, dict) or not set(BOUND_KEYS) <= set(bounds):
        raise FileFormatError(f"{name}: the run has no deadline-set bounds")
    if not isinstance(scene.meta.get("t_end_s"), (int, float)):
        raise FileFormatError(f"{name}: the run has no time span")
