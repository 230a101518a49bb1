"""What a view shows, as plain arrays: a :class:`Scene` built from a run's result.

A scene is the viewer's input and the content of a run file (:mod:`aheadcover.viewer.runfile`):
named numpy arrays plus JSON-safe metadata, in the run's local metres (x east, y north), with
the WGS84 origin when the run has one. It holds what the browser needs to replay the run at any
time ``t`` without the library: per cell its centre (grid index), first-seen time and expiry
time; per UAV its sampled trajectory; the vehicle's and the deadline's positions over time.
Nothing here draws; :mod:`aheadcover.viewer.html` turns a scene into a page.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import ParameterError
from aheadcover.io.frame import LocalFrame

FloatArray = NDArray[np.float64]

#: The kinds of scene a view can show. ``known`` and ``mission`` are built here; every other
#: kind ``k`` has its own module ``aheadcover.viewer.k`` (its scene builder and ``validate``)
#: and its page script ``view_k.js``.
KINDS = ("known", "mission", "selective", "unknown")

#: Trajectory rows per UAV at most (the page interpolates between them).
MAX_TRAJECTORY_ROWS = 20_000
#: Samples of the vehicle's and the deadline's positions over a run.
TIME_SAMPLES = 2_000


@dataclass(frozen=True, eq=False)
class Scene:
    """A run, ready to be viewed.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    meta : mapping
        JSON-safe values: title, summary figures, grid geometry, footprint, time span.
    arrays : mapping of str to ndarray
        Named arrays (numbers only); ``*_xy`` arrays are ``(n, 2)`` local metres.
    frame : LocalFrame or None
        The WGS84 origin of the local frame, when the run has one.
    """

    kind: str
    meta: Mapping[str, Any]
    arrays: Mapping[str, np.ndarray] = field(default_factory=dict)
    frame: LocalFrame | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ParameterError(f"unknown scene kind {self.kind!r}; one of {', '.join(KINDS)}")
        for name, a in self.arrays.items():
            if not isinstance(a, np.ndarray) or a.dtype.kind not in "biuf":
                raise ParameterError(f"scene array {name!r} must be a numeric numpy array")


def need_array(scene: Scene, name: str, key: str, cols: int | None, rows_min: int = 1
               ) -> np.ndarray:
    """The array ``key`` of ``scene``: 1-D (``cols`` None) or ``(n, cols)``, ``n >= rows_min``.

    Anything else is a one-line :class:`~aheadcover.errors.FileFormatError` naming ``name``
    (the run file), "an empty run" when it has too few rows.
    """
    from aheadcover.errors import FileFormatError

    a = scene.arrays.get(key)
    if a is None:
        raise FileFormatError(f"{name}: the run has no {key!r}")
    if (cols is None and a.ndim != 1) or (cols is not None and (a.ndim != 2
                                                                or a.shape[1] != cols)):
        raise FileFormatError(f"{name}: {key!r} has shape {a.shape}")
    if a.shape[0] < rows_min:
        raise FileFormatError(f"{name} holds an empty run ({key!r} has no rows): nothing to view")
    return a


def validate_cells(scene: Scene, name: str) -> int:
    """Check the cells of a scene (``cell_flat``, ``cell_seen_s``, ``cell_expiry_s``, the grid).

    Returns the number of cells; anything inconsistent is a one-line
    :class:`~aheadcover.errors.FileFormatError`, no cells "an empty run".
    """
    from aheadcover.errors import FileFormatError

    flat = need_array(scene, name, "cell_flat", None)
    for key in ("cell_seen_s", "cell_expiry_s"):
        if need_array(scene, name, key, None).shape != flat.shape:
            raise FileFormatError(f"{name}: {key!r} and 'cell_flat' differ in length")
    g = scene.meta.get("grid")
    if not isinstance(g, dict) or not {"x0", "y0", "cell_m", "nx", "ny"} <= set(g):
        raise FileFormatError(f"{name}: the run has no cell grid")
    if flat.min() < 0 or flat.max() >= int(g["nx"]) * int(g["ny"]):
        raise FileFormatError(f"{name}: cell indices outside the grid")
    return int(flat.size)


def polyline(path: Any, n_max: int = 4000) -> FloatArray:
    """``(n, 2)`` points along an :class:`~aheadcover.geometry.path.ArcPath`."""
    spacing = max(0.25, float(path.total_length) / n_max)
    return np.asarray(path.position(path.sample(spacing)), dtype=float).reshape(-1, 2)


def trajectory_rows(plan: Any) -> FloatArray:
    """``(n, 4)`` rows ``t, x, y, heading`` of a plan, at most :data:`MAX_TRAJECTORY_ROWS`."""
    spacing = max(0.5, float(plan.distance_m) / (MAX_TRAJECTORY_ROWS - 2 * plan.path.n_pieces - 2))
    rows = np.asarray(plan.sample(spacing), dtype=float)
    if rows.shape[0] > MAX_TRAJECTORY_ROWS:  # many short pieces: keep the ends of each
        keep = np.unique(np.linspace(0, rows.shape[0] - 1, MAX_TRAJECTORY_ROWS).astype(np.int64))
        rows = rows[keep]
    return rows


def corridor_edges(corridor: Any) -> FloatArray:
    """Left edge, a NaN row, right edge: the corridor's outline as one polyline."""
    route = corridor.route
    s = np.linspace(0.0, corridor.length_m, int(min(4000, max(2, corridor.length_m / 0.5))))
    p, _, n = route.frame(s)
    h = 0.5 * corridor.width_m
    gap = np.full((1, 2), np.nan)
    return np.concatenate([p + h * n, gap, p - h * n])


def known_scene(result: Any, *, frame: LocalFrame | None = None, title: str = "",
                gv_track: FloatArray | None = None, deadline_track: FloatArray | None = None,
                notes: Sequence[str] = (), t_end_s: float | None = None,
                camera_footprint_m: float | None = None) -> Scene:
    """The scene of a known-route run: corridor, route, cells, plan(s), vehicle and deadline.

    Parameters
    ----------
    result : CoverageResult
        A simulated run (:func:`aheadcover.simulation.simulate.simulate`); one plan or a team.
    frame : LocalFrame, optional
        WGS84 origin of the local frame (the view is then drawn in lon/lat).
    title : str
        Shown at the top of the page.
    gv_track, deadline_track : (m, 3) arrays, optional
        Rows ``t, x, y`` of the vehicle (NaN: not on the route) and ``t, xl, yl, xr, yr`` of
        the deadline's ends when they did not keep the corridor's schedule (a live replay);
        default the schedule.
    notes : sequence of str
        Lines shown under the title (what the run assumed).
    t_end_s : float, optional
        End of the time slider [s]; default the later of the deadline's and the plan's ends.
    camera_footprint_m : float, optional
        The camera's own footprint when the run planned with a smaller, effective one (a
        tracking or wind margin, thesis 6.1.1): drawn around the UAV beside the planned one.
    """
    from aheadcover.plans.plan import TeamPlan

    ras = result.raster
    corridor = ras.corridor
    plans = result.plan.plans if isinstance(result.plan, TeamPlan) else (result.plan,)
    t_end = float(max(corridor.end_time_s, max(p.end_time_s for p in plans))
                  if t_end_s is None else t_end_s)
    times = np.linspace(0.0, t_end, TIME_SAMPLES)
    if gv_track is None:
        s_gv = np.asarray(corridor.gv_s(times), dtype=float)
        xy = np.asarray(corridor.route.position(np.clip(s_gv, 0.0, None)), dtype=float)
        xy[s_gv < 0] = np.nan  # not yet on the route
        gv_track = np.column_stack([times, xy])
    if deadline_track is None:
        p, _, n = corridor.route.frame(corridor.deadline_s(times))
        h = 0.5 * corridor.width_m
        deadline_track = np.column_stack([times, p + h * n, p - h * n])
    arrays: dict[str, np.ndarray] = {
        "route_xy": polyline(corridor.route.path),
        "corridor_xy": corridor_edges(corridor),
        "cell_flat": ras.flat.astype(np.int32),
        "cell_seen_s": np.asarray(result.cover_time_s, dtype=float),
        "cell_expiry_s": np.asarray(ras.expiry_s, dtype=float),
        "gv_track": np.asarray(gv_track, dtype=float),
        "deadline_track": np.asarray(deadline_track, dtype=float),
    }
    for k, p in enumerate(plans):
        arrays[f"uav{k}_rows"] = trajectory_rows(p)
    g = ras.grid
    summary = result.summary()
    meta = {
        "title": title or f"{result.plan.planner} at {result.plan.speed_mps:g} m/s",
        "notes": list(notes),
        "grid": {"x0": float(g.x0), "y0": float(g.y0), "cell_m": float(g.cell_m),
                 "nx": int(g.nx), "ny": int(g.ny)},
        "uavs": len(plans),
        "uav_speeds_mps": [float(p.speed_mps) for p in plans],
        "footprint_m": float(result.footprint_m),
        "camera_footprint_m": (None if camera_footprint_m is None
                               else float(camera_footprint_m)),
        "orientation": str(result.orientation),
        "t_end_s": t_end,
        "summary": {k: v for k, v in summary.items() if isinstance(v, (int, float, str))},
    }
    return Scene("known", meta, arrays, frame)


def mission_scene(mission: Any, *, title: str = "") -> Scene:
    """The scene of an exported mission: its items in order, with their commands.

    Parameters
    ----------
    mission : Mission
        As built by :func:`aheadcover.io.missions.build.mission_items` or read from a file.
    title : str
        Shown at the top of the page.
    """
    items = list(mission.items)
    frame = mission.frame
    xy = np.array([[it.x_m, it.y_m] for it in items], dtype=float).reshape(-1, 2)
    times = np.array([it.t_s for it in items], dtype=float)
    rows = [{"kind": it.kind, "command": int(it.command), "name": command_name(it.command),
             "params": [None if not np.isfinite(v) else float(v) for v in it.params],
             "hold_s": float(it.hold_s), "alt_m": float(it.alt_m),
             "text": describe_item(int(it.command), it.params, float(it.alt_m),
                                   float(it.hold_s), float(it.t_s))} for it in items]
    meta = {"title": title or f"mission: {len(items)} items", "notes": [],
            "items": rows, "home_xy_m": [float(v) for v in mission.home_xy_m],
            "altitude_m": float(mission.altitude_m), "speed_mps": float(mission.speed_mps),
            "vehicle": str(mission.vehicle)}
    return Scene("mission", meta, {"item_xy": xy, "item_t_s": times}, frame)


def describe_item(command: int, params: Sequence[float], alt_m: float, hold_s: float,
                  t_s: float) -> str:
    """What a mission item does, in words (``speed 24 m/s``, ``camera every 28 m``, …)."""
    from aheadcover.io.missions import build as mb

    p = [float(v) for v in params]
    ok = [np.isfinite(v) for v in p]
    when = f" at t = {t_s:.1f} s" if np.isfinite(t_s) else ""
    if command == mb.MAV_CMD_NAV_TAKEOFF:
        text = f"take off to {alt_m:g} m"
    elif command == mb.MAV_CMD_NAV_WAYPOINT:
        text = f"fly to, {alt_m:g} m" + (f", hold {hold_s:.1f} s" if hold_s > 0 else "")
    elif command == mb.MAV_CMD_NAV_LOITER_TIME:
        text = f"hold {hold_s:.1f} s, {alt_m:g} m"
    elif command == mb.MAV_CMD_DO_CHANGE_SPEED:
        text = f"speed {p[1]:g} m/s" if ok[1] else "speed change"
    elif command == mb.MAV_CMD_DO_SET_CAM_TRIGG_DIST:
        text = f"camera every {p[0]:g} m" if ok[0] and p[0] > 0 else "camera off"
    elif command == mb.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        text = "return to launch"
    elif command == MAV_CMD_NAV_LAND:
        text = "land"
    else:
        text = command_name(command)
    return text + when


def command_name(command: int) -> str:
    """``MAV_CMD`` name of a command number without its prefix (``NAV_WAYPOINT``), else the number."""
    from pymavlink.dialects.v20 import common

    entry = common.enums["MAV_CMD"].get(int(command))
    return entry.name.removeprefix("MAV_CMD_") if entry is not None else f"command {int(command)}"


def cell_states(scene: Scene, t: float) -> NDArray[np.int8]:
    """State of every cell of a known scene at time ``t``: 0 seen in time, 1 expired, 2 neither.

    :func:`~aheadcover.simulation.simulate.cell_states_at` of the scene's cells (the page
    computes the same from its sorted layer).
    """
    from aheadcover.simulation.simulate import cell_states_at

    return cell_states_at(scene.arrays["cell_seen_s"], scene.arrays["cell_expiry_s"], t)


#: ``MAV_CMD_NAV_LAND`` (a mission of another tool may end with it; aheadcover's never does).
MAV_CMD_NAV_LAND = 21
#: What a mission item does, by ``MAV_CMD`` (the rest show their command name); the kinds of
#: :class:`~aheadcover.io.missions.build.MissionItem`.
_KIND_OF_COMMAND = {16: "waypoint", 19: "wait", 20: "rtl", MAV_CMD_NAV_LAND: "land",
                    22: "takeoff", 178: "speed", 206: "camera"}


def mission_file_scene(path: str | Any) -> Scene:
    """The scene of a mission file: a QGroundControl ``.plan`` or a ``QGC WPL 110`` file.

    Positions are shown in a local frame at the mission's home (its planned home position, or
    row 0 of a WPL file). Any malformed file is a one-line
    :class:`~aheadcover.errors.FileFormatError`.
    """
    import json
    from pathlib import Path

    from aheadcover.errors import FileFormatError
    from aheadcover.io.inputs import read_input_bytes

    p = Path(path)
    rows: list[tuple[int, tuple[float, ...], float, float, float]] = []
    if p.suffix.lower() == ".plan":
        try:
            doc = json.loads(read_input_bytes(p, "mission").decode("utf-8"))
            mission = doc["mission"]
            home = [float(v) for v in mission["plannedHomePosition"][:3]]
            for it in mission["items"]:
                vals = [math_nan(v) for v in it["params"]]
                if len(vals) != 7:
                    raise ValueError("an item needs 7 params")
                rows.append((int(it["command"]), (vals[0], vals[1], vals[2], vals[3]),
                             vals[4], vals[5], vals[6]))
        except FileFormatError:
            raise
        except (ValueError, KeyError, TypeError, IndexError, UnicodeDecodeError) as exc:
            raise FileFormatError(f"{p} is not a QGroundControl plan file "
                                  f"({type(exc).__name__}: {exc})") from None
    else:
        from aheadcover.io.missions.formats import read_wpl

        msgs = read_wpl(p)
        if not msgs:
            raise FileFormatError(f"{p} holds no mission items: nothing to view")
        home = [float(msgs[0].x), float(msgs[0].y), float(msgs[0].z)]
        rows = [(int(m.command), (m.param1, m.param2, m.param3, m.param4), float(m.x),
                 float(m.y), float(m.z)) for m in msgs[1:]]
    if not rows:
        raise FileFormatError(f"{p} holds no mission items: nothing to view")
    try:
        frame = LocalFrame(home[0], home[1], home[2] if len(home) > 2 else 0.0)
    except ParameterError as exc:
        raise FileFormatError(f"{p}: home position: {exc}") from None
    from aheadcover.io.missions.build import POSITION_COMMANDS

    ll = np.array([[lon, lat] for _, _, lat, lon, _ in rows], dtype=float)
    cmds = np.array([r[0] for r in rows])
    has_pos = (np.isin(cmds, (*POSITION_COMMANDS, MAV_CMD_NAV_LAND))
               & np.all(np.isfinite(ll), axis=1) & np.any(ll != 0.0, axis=1))
    xy = np.full((len(rows), 2), np.nan)
    if has_pos.any():
        xy[has_pos] = frame.lonlat_to_xy(ll[has_pos])
    items = []
    for cmd, params, _, _, alt in rows:
        kind = _KIND_OF_COMMAND.get(cmd, "command")
        if kind == "camera":
            kind = "camera_on" if params[0] and params[0] > 0 else "camera_off"
        hold = float(params[0]) if cmd in (16, 19) and np.isfinite(params[0]) else 0.0
        height = float(alt) if np.isfinite(alt) else 0.0
        items.append({"kind": kind, "command": cmd, "name": command_name(cmd),
                      "params": [float(v) if np.isfinite(v) else None for v in params],
                      "hold_s": hold, "alt_m": height,
                      "text": describe_item(cmd, params, height, hold, float("nan"))})
    meta = {"title": f"{p.name}: {len(items)} mission items", "notes": [], "items": items,
            "home_xy_m": [0.0, 0.0]}
    return Scene("mission", meta, {"item_xy": xy, "item_t_s": np.full(len(rows), np.nan)}, frame)


def math_nan(v: Any) -> float:
    """A JSON number or null (QGC's NaN) as a float."""
    return float("nan") if v is None else float(v)
