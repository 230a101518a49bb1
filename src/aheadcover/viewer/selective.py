"""The scene of a selective-coverage run (thesis ch. 5): ``selective plan`` in a page.

What the page shows and replays in time: the world's obstacles, the vehicle's route and its
corridor ``A(T)``, the cells the vehicle sees (turning grey at their first sighting) and the
hidden cells (turning green when the UAV's footprint first covers them by their close time,
vermillion when they close unseen), the sweep lines with the time windows of both directions
of flight, the tour (which lines in which order, where the UAV waits and how long) and the
flown plan; the vehicle at ``P(V_gv·t)`` and the deadline ``d`` ahead of it (ch. 5 timing).

Arrays of a selective scene (``*_xy`` in local metres, ``(n, 2)``; NaN rows separate parts):

``obstacles_xy``, ``bounds_xy``, ``route_xy``, ``corridor_xy``, ``ends_xy`` (start, finish),
``grid_xy`` (the cell grid's lower-left and upper-right corners), ``zoom_xy`` (the corridor's
box, the page's first view); ``sweeps_xy`` (three rows per line: the forward direction's
entry and exit, NaN); per line ``sweep_open_s`` and ``sweep_close_s`` ``(n, 2)`` (forward,
backward), ``sweep_reward``, ``sweep_order`` (1 for the first line flown, 0 not flown),
``sweep_dir`` (0 forward, 1 backward, -1 not flown), ``sweep_flown_s`` ``(n, 2)`` (start and
end of its sweep, NaN when not flown); ``tour_table`` ``(k, 7)`` (vertex, line or -1,
arrival, start, end, wait, lateness [s]) and ``tour_xy`` (each tour vertex's entry);
``hidden_flat``, ``hidden_open_s``, ``hidden_close_s``, ``hidden_seen_s`` (the UAV's first
contact, ``inf`` never); ``visible_flat``, ``visible_seen_s`` (the vehicle's first
sighting); ``uav0_rows`` (``t, x, y, heading``), ``gv_track`` (``t, x, y``) and
``deadline_track`` (``t, xl, yl, xr, yr``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import FileFormatError
from aheadcover.io.frame import LocalFrame
from aheadcover.io.jsonvalues import json_safe
from aheadcover.viewer.scene import (
    TIME_SAMPLES,
    Scene,
    corridor_edges,
    need_array,
    trajectory_rows,
)

__all__ = ["CELL_COVERED", "CELL_MISSED", "CELL_OPEN", "LINE_DONE", "LINE_MISSED",
           "LINE_PENDING", "TOUR_COLUMNS", "hidden_states", "selective_scene", "state_counts",
           "sweep_states", "validate"]

FloatArray = NDArray[np.float64]

#: States of a sweep line at time ``t`` (:func:`sweep_states`).
LINE_DONE, LINE_PENDING, LINE_MISSED = 0, 1, 2
#: States of a hidden cell at time ``t`` (:func:`hidden_states`).
CELL_COVERED, CELL_MISSED, CELL_OPEN = 0, 1, 2
#: Columns of ``tour_table``.
TOUR_COLUMNS = ("vertex", "line", "arrival_s", "start_s", "end_s", "wait_s", "late_s")
_NAN_ROW = np.full((1, 2), np.nan)


def _outlines(rings: Sequence[np.ndarray]) -> FloatArray:
    """Closed rings as one polyline, a NaN row after each ring."""
    parts: list[np.ndarray] = []
    for ring in rings:
        r = np.asarray(ring, dtype=float).reshape(-1, 2)
        if r.shape[0] and not np.array_equal(r[0], r[-1]):
            r = np.vstack([r, r[:1]])
        parts += [r, _NAN_ROW]
    return np.concatenate(parts) if parts else np.empty((0, 2))


def _sweep_arrays(graph: Any, flight: Any) -> dict[str, np.ndarray]:
    """The graph's sweep lines with their windows, and which the tour flew, when and how."""
    n = graph.n_lines
    fw = 1 + 2 * np.arange(n)
    bw = fw + 1
    a, b = graph.entry_m[fw], graph.exit_m[fw]
    seg = np.full((3 * n, 2), np.nan)
    seg[0::3], seg[1::3] = a, b
    order = np.zeros(n, dtype=np.int32)
    direction = np.full(n, -1, dtype=np.int32)
    flown = np.full((n, 2), np.nan)
    ends = {s.vertex: (s.start_s, s.end_s) for s in flight.segments if s.kind == "sweep"}
    for j, vtx in enumerate(int(v) for v in flight.route[1:-1]):
        line = int(graph.pair[vtx])
        order[line] = j + 1
        direction[line] = (vtx - 1) % 2
        flown[line] = ends[vtx]
    return {"sweeps_xy": seg,
            "sweep_open_s": np.column_stack([graph.open_s[fw], graph.open_s[bw]]),
            "sweep_close_s": np.column_stack([graph.close_s[fw], graph.close_s[bw]]),
            "sweep_reward": np.asarray(graph.reward[fw], dtype=float),
            "sweep_order": order, "sweep_dir": direction, "sweep_flown_s": flown}


def _tour_arrays(graph: Any, flight: Any) -> dict[str, np.ndarray]:
    """One row per tour vertex (start and finish included) and where each one is."""
    r = np.asarray(flight.route, dtype=np.int64)
    ends = {s.vertex: s.end_s for s in flight.segments if s.kind == "sweep"}
    end = np.array([ends.get(int(v), float(flight.start_s[i])) for i, v in enumerate(r)])
    table = np.column_stack([r.astype(float), graph.pair[r].astype(float), flight.arrival_s,
                             flight.start_s, end, flight.start_s - flight.arrival_s,
                             flight.late_s])
    return {"tour_table": table, "tour_xy": np.asarray(graph.entry_m[r], dtype=float)}


def _cell_arrays(result: Any, plan: Any) -> dict[str, np.ndarray]:
    """Hidden cells (open, close, UAV's first contact) and the cells the vehicle sees."""
    hidden = result.hidden
    ras = hidden.raster
    cov = plan.coverage
    visible = np.flatnonzero(hidden.in_area & ~hidden.hidden & np.isfinite(hidden.first_seen_s))
    return {"hidden_flat": np.asarray(cov.raster.flat, dtype=np.int32),
            "hidden_open_s": np.asarray(plan.hidden_open_s, dtype=float),
            "hidden_close_s": np.asarray(cov.raster.expiry_s, dtype=float),
            "hidden_seen_s": np.asarray(cov.cover_time_s, dtype=float),
            "visible_flat": np.asarray(ras.flat[visible], dtype=np.int32),
            "visible_seen_s": np.asarray(hidden.first_seen_s[visible], dtype=float)}


def _vehicle_tracks(route: Any, gv_speed_mps: float, d_m: float, width_m: float,
                    t_end: float) -> dict[str, np.ndarray]:
    """The vehicle at ``P(V_gv·t)`` and the deadline's ends ``d`` ahead (ch. 5 timing)."""
    times = np.linspace(0.0, t_end, TIME_SAMPLES)
    length = float(route.length_m)
    s_gv = np.minimum(gv_speed_mps * times, length)
    gv = np.column_stack([times, np.asarray(route.position(s_gv), dtype=float)])
    p, _, nrm = route.frame(np.minimum(s_gv + d_m, length))
    h = 0.5 * width_m
    return {"gv_track": gv, "deadline_track": np.column_stack([times, p + h * nrm, p - h * nrm])}


def _boxes(result: Any) -> dict[str, np.ndarray]:
    """The world's outline, the cell grid's corners and the corridor's box (the first view)."""
    env, hidden = result.env, result.hidden
    xmin, ymin, xmax, ymax = (float(v) for v in env.bounds_m)
    g = hidden.raster.grid
    grid = np.array([[g.x0, g.y0], [g.x0 + g.nx * g.cell_m, g.y0 + g.ny * g.cell_m]], dtype=float)
    r = hidden.raster
    if r.n_cells:
        pad = 0.6 * hidden.width_m
        zoom = np.array([[max(xmin, r.x.min() - pad), max(ymin, r.y.min() - pad)],
                         [min(xmax, r.x.max() + pad), min(ymax, r.y.max() + pad)]])
    else:
        zoom = np.array([[xmin, ymin], [xmax, ymax]])
    return {"bounds_xy": np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax],
                                   [xmin, ymin]]),
            "grid_xy": grid, "zoom_xy": zoom}


def selective_scene(result: Any, plan: Any, *, frame: LocalFrame | None = None,
                    title: str = "", notes: Sequence[str] = ()) -> Scene:
    """The scene of a selective-coverage run (module docstring).

    Parameters
    ----------
    result : SelectiveResult
        The pipeline's output (:func:`aheadcover.selective.pipeline.build_selective_graph`):
        the world, the hidden cells, the graph.
    plan : SelectivePlanResult
        The solved, flown and simulated tour (:func:`aheadcover.selective.plan.plan_selective`).
    frame : LocalFrame, optional
        WGS84 origin of the local frame (the view is then drawn in lon/lat).
    title : str
        Shown at the top of the page; default the method and the simulated coverage.
    notes : sequence of str
        Lines shown under the title (what the run assumed).

    Returns
    -------
    Scene
        Of kind ``"selective"``.
    """
    env, hidden, graph = result.env, result.hidden, result.graph
    route = env.route
    flight = plan.flight
    t_end = float(max(plan.plan.end_time_s, graph.t_max_s))
    arrays: dict[str, np.ndarray] = {
        "obstacles_xy": _outlines(env.obstacle_arrays()),
        "route_xy": np.asarray(route.sample(max(0.5, route.length_m / 4000)), dtype=float),
        "corridor_xy": corridor_edges(hidden.raster.corridor),
        "ends_xy": np.array([env.start_m, env.finish_m], dtype=float),
        **_boxes(result), **_sweep_arrays(graph, flight), **_tour_arrays(graph, flight),
        **_cell_arrays(result, plan),
        "uav0_rows": trajectory_rows(plan.plan),
        **_vehicle_tracks(route, hidden.gv_speed_mps, hidden.d_m, hidden.width_m, t_end),
    }
    g = hidden.raster.grid
    summary = json_safe({k: v for k, v in plan.summary().items()
                         if isinstance(v, (int, float, str)) or v is None})
    meta: dict[str, Any] = {
        "title": title or (f"selective plan: {plan.method}, {plan.simulated_covered} of "
                           f"{plan.hidden_cells} hidden cells covered in time"),
        "notes": list(notes),
        "grid": {"x0": float(g.x0), "y0": float(g.y0), "cell_m": float(g.cell_m),
                 "nx": int(g.nx), "ny": int(g.ny)},
        "world": str(env.name), "obstacles": int(env.n_obstacles),
        "lines": int(graph.n_lines), "footprint_m": float(graph.footprint_m),
        "width_m": float(hidden.width_m), "d_m": float(hidden.d_m),
        "gv_speed_mps": float(hidden.gv_speed_mps), "uav_speed_mps": float(plan.plan.speed_mps),
        "turn_radius_m": float(plan.turn_radius_m), "travel_model": str(graph.travel_model),
        "t_max_s": float(graph.t_max_s), "t_end_s": t_end, "summary": summary,
    }
    return Scene("selective", meta, arrays, frame)


def sweep_states(scene: Scene, t: float) -> NDArray[np.int8]:
    """State of every sweep line of a selective scene at ``t``: the rule of the page.

    :data:`LINE_DONE` once the UAV has flown it (its sweep ended by ``t``),
    :data:`LINE_MISSED` once both directions' windows have closed and the tour does not fly it,
    :data:`LINE_PENDING` before either. A line flown after its close (a late tour) stays
    pending until flown; its lateness is in ``tour_table``.
    """
    a = scene.arrays
    end = a["sweep_flown_s"][:, 1]
    flown = a["sweep_order"] > 0
    closed = a["sweep_close_s"].max(axis=1) < t
    done = flown & (end <= t)
    return np.where(done, LINE_DONE, np.where(~flown & closed, LINE_MISSED,
                                              LINE_PENDING)).astype(np.int8)


def hidden_states(scene: Scene, t: float) -> NDArray[np.int8]:
    """State of every hidden cell at ``t``: covered in time, closed unseen, or still open.

    The rule of the page (a cell closes unseen at its close time, as a known-route cell
    expires at its expiry time); :func:`aheadcover.plotting.selective.animate_selective_plan`
    differs only at that instant.
    """
    a = scene.arrays
    seen, close = a["hidden_seen_s"], a["hidden_close_s"]
    done = seen <= np.minimum(t, close + 1e-9)
    missed = (close <= t) & ~done
    return np.where(done, CELL_COVERED, np.where(missed, CELL_MISSED, CELL_OPEN)).astype(np.int8)


def state_counts(scene: Scene, t: float) -> Mapping[str, int]:
    """What the page's ``view.state`` counts at ``t``: lines and cells by state."""
    lines = np.bincount(sweep_states(scene, t), minlength=3)
    cells = np.bincount(hidden_states(scene, t), minlength=3)
    return {"done": int(lines[LINE_DONE]), "pending": int(lines[LINE_PENDING]),
            "missed": int(lines[LINE_MISSED]), "covered": int(cells[CELL_COVERED]),
            "closed_unseen": int(cells[CELL_MISSED]), "open": int(cells[CELL_OPEN]),
            "vehicle_seen": int(np.count_nonzero(scene.arrays["visible_seen_s"] <= t))}


def _same_rows(name: str, scene: Scene, keys: Sequence[str], n: int, what: str) -> None:
    for key in keys:
        if scene.arrays[key].shape[0] != n:
            raise FileFormatError(f"{name}: {key!r} and the {what} differ in number")


def validate(scene: Scene, name: str = "the run") -> None:
    """Check a selective scene's arrays; anything amiss is a one-line FileFormatError.

    A run without sweep lines or without a flown path is "an empty run".
    """
    seg = need_array(scene, name, "sweeps_xy", 2, rows_min=3)
    n = seg.shape[0] // 3
    if seg.shape[0] != 3 * n:
        raise FileFormatError(f"{name}: 'sweeps_xy' has {seg.shape[0]} rows, not 3 per line")
    for key in ("sweep_open_s", "sweep_close_s", "sweep_flown_s"):
        need_array(scene, name, key, 2)
    for key in ("sweep_reward", "sweep_order", "sweep_dir"):
        need_array(scene, name, key, None)
    _same_rows(name, scene, ("sweep_open_s", "sweep_close_s", "sweep_flown_s", "sweep_reward",
                             "sweep_order", "sweep_dir"), n, "sweep lines")
    need_array(scene, name, "uav0_rows", 4, rows_min=2)
    need_array(scene, name, "gv_track", 3)
    need_array(scene, name, "deadline_track", 5)
    tour = need_array(scene, name, "tour_table", len(TOUR_COLUMNS), rows_min=2)
    need_array(scene, name, "tour_xy", 2)
    _same_rows(name, scene, ("tour_xy",), tour.shape[0], "tour's vertices")
    for key in ("obstacles_xy", "route_xy", "corridor_xy"):
        need_array(scene, name, key, 2, rows_min=0)
    for key, rows in (("ends_xy", 2), ("grid_xy", 2), ("zoom_xy", 2), ("bounds_xy", 5)):
        if need_array(scene, name, key, 2).shape[0] != rows:
            raise FileFormatError(f"{name}: {key!r} has shape {scene.arrays[key].shape}")
    g = scene.meta.get("grid")
    if not isinstance(g, dict) or not {"x0", "y0", "cell_m", "nx", "ny"} <= set(g):
        raise FileFormatError(f"{name}: the run has no cell grid")
    for prefix, keys in (("hidden", ("open_s", "close_s", "seen_s")), ("visible", ("seen_s",))):
        flat = need_array(scene, name, f"{prefix}_flat", None, rows_min=0)
        for k in keys:
            need_array(scene, name, f"{prefix}_{k}", None, rows_min=0)
        _same_rows(name, scene, [f"{prefix}_{k}" for k in keys], flat.shape[0],
                   f"{prefix} cells")
        if flat.size and (flat.min() < 0 or flat.max() >= int(g["nx"]) * int(g["ny"])):
            raise FileFormatError(f"{name}: {prefix} cell indices outside the grid")
    if not isinstance(scene.meta.get("t_end_s"), (int, float)):
        raise FileFormatError(f"{name}: the run has no time span")
