"""Mission export: a timed local plan as MAVLink mission items, in QGC, WPL, GeoJSON, KML, CSV.

The thesis's plans are *time-parametrised*: the UAV flies every piece at one
speed and hovers where it must (the selective plan waits at sweep starts,
ch. 5.3). A MAVLink mission cannot say "be here at t", so the timing is carried
by what autopilots do execute:

* ``MAV_CMD_DO_CHANGE_SPEED`` (178) sets the plan speed (ground speed) after take-off,
  and again wherever a plan given as CSV rows changes speed;
* every wait (a gap between one piece's end and the next piece's start, or a
  delayed first piece) becomes a hold at that waypoint: ``MAV_CMD_NAV_WAYPOINT``
  (16) with param1 = hold time [s] (multirotors), or ``MAV_CMD_NAV_LOITER_TIME``
  (19) for fixed wings (``wait_command='loiter'``);
* the plan clock starts (t = 0) when the vehicle reaches the first plan waypoint;
  each item keeps its planned time ``t_s`` for the GeoJSON/KML/CSV exports.

Geometry: lines become one leg; an arc of radius ``R`` and turn ``θ`` becomes
``n = ceil(θ / φ)`` equal chords with ``φ = 2 acos(1 − e/R)``, so no point of the
arc is farther than the stated maximum chord error ``e`` (default
:data:`DEFAULT_MAX_CHORD_ERROR_M`) from the waypoint path. Plans read from CSV
rows are simplified with Douglas–Peucker at the same tolerance.

Camera: ``MAV_CMD_DO_SET_CAM_TRIGG_DIST`` (206) with the trigger distance (and
param3 = 1, one image at once) right after the waypoint where a sweep
('traversal', 'sweep' or 'route' piece) starts, and with distance 0 (stop) after
the waypoint where it ends. DO commands run when the preceding NAV item completes.

Around it: ``MAV_CMD_NAV_TAKEOFF`` (22) at home, and ``MAV_CMD_NAV_RETURN_TO_LAUNCH``
(20) at the end. Altitudes are relative to home (``MAV_FRAME_GLOBAL_RELATIVE_ALT``
= 3); commands without a position use ``MAV_FRAME_MISSION`` (2), as QGroundControl
writes them. Format facts and their sources: ``docs/missions-format.md``.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import FileFormatError, ParameterError, check_choice, check_positive
from aheadcover.geometry.path import advance
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.geodetic import DEG_DECIMALS, LocalFrame
from aheadcover.io.inputs import read_input_bytes
from aheadcover.plans.plan import Plan

FloatArray = NDArray[np.float64]

# ---------------------------------------------------------------------- MAVLink numbers
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LOITER_TIME = 19
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_DO_SET_CAM_TRIGG_DIST = 206

MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3

SPEED_TYPE_GROUNDSPEED = 1

#: ``MAV_AUTOPILOT`` values for the ``.plan`` ``firmwareType``.
FIRMWARE_TYPES = {"generic": 0, "ardupilot": 3, "px4": 12}
#: ``MAV_TYPE`` values for the ``.plan`` ``vehicleType``.
VEHICLE_TYPES = {"multirotor": 2, "fixed_wing": 1}

COMMAND_NAMES = {
    MAV_CMD_NAV_WAYPOINT: "NAV_WAYPOINT",
    MAV_CMD_NAV_LOITER_TIME: "NAV_LOITER_TIME",
    MAV_CMD_NAV_RETURN_TO_LAUNCH: "NAV_RETURN_TO_LAUNCH",
    MAV_CMD_NAV_TAKEOFF: "NAV_TAKEOFF",
    MAV_CMD_DO_CHANGE_SPEED: "DO_CHANGE_SPEED",
    MAV_CMD_DO_SET_CAM_TRIGG_DIST: "DO_SET_CAM_TRIGG_DIST",
}
#: Commands whose params 5–7 are a position.
POSITION_COMMANDS = (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_TIME, MAV_CMD_NAV_TAKEOFF)

#: Default maximum distance of the flown arc from the waypoint chords [m]. Well
#: under GNSS accuracy; it shortens an arc of radius R by at most e/(3R) (0.1 % at
#: R = 83 m).
DEFAULT_MAX_CHORD_ERROR_M = 0.25
#: Plan pieces flown with the camera triggering.
DEFAULT_CAMERA_LABELS = ("traversal", "sweep", "route")
#: Shorter gaps between pieces are not written as waits [s].
DEFAULT_MIN_WAIT_S = 0.05
#: Rows closer than this are one position when reconstructing waits from CSV rows [m].
ROW_POSITION_TOL_M = 1e-3
#: Relative speed change that makes a new DO_CHANGE_SPEED for CSV rows.
SPEED_CHANGE_REL = 0.01

#: Export formats and the file extensions that select them.
FORMATS = ("qgc-plan", "wpl", "geojson", "kml", "csv")
EXTENSIONS = {".plan": "qgc-plan", ".waypoints": "wpl", ".wpl": "wpl", ".txt": "wpl",
              ".geojson": "geojson", ".json": "geojson", ".kml": "kml", ".csv": "csv"}


# ---------------------------------------------------------------------- value types
@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item, neutral of file format.

    Attributes
    ----------
    command : int
        ``MAV_CMD`` value.
    frame : int
        ``MAV_FRAME`` value.
    params : tuple of 4 float
        param1–param4 (NaN where the autopilot should keep its default).
    lat_deg, lon_deg : float
        Position [deg] (0 for commands without one).
    alt_m : float
        Altitude above home [m] (0 for commands without one).
    kind : str
        ``'takeoff'``, ``'speed'``, ``'waypoint'``, ``'wait'``, ``'camera_on'``,
        ``'camera_off'`` or ``'rtl'``.
    x_m, y_m : float
        Local position [m] (NaN for commands without one).
    t_s : float
        Plan time at which the vehicle reaches this item [s] (NaN before the plan
        starts and for RTL). For waits, the arrival time; it leaves ``hold_s`` later.
    hold_s : float
        Time spent at this item [s].
    """

    command: int
    frame: int
    params: tuple[float, float, float, float]
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0
    kind: str = ""
    x_m: float = math.nan
    y_m: float = math.nan
    t_s: float = math.nan
    hold_s: float = 0.0
    autocontinue: bool = True

    @property
    def has_position(self) -> bool:
        return self.command in POSITION_COMMANDS

    @property
    def name(self) -> str:
        return COMMAND_NAMES.get(self.command, str(self.command))


@dataclass(frozen=True)
class Mission:
    """A mission built from a plan: items plus what the file formats need.

    Attributes
    ----------
    items : tuple of MissionItem
        In flight order, home excluded.
    frame : LocalFrame
        The plan's local frame.
    home_xy_m : (float, float)
        Home (take-off and return) position [m].
    home_lat_deg, home_lon_deg, home_alt_m : float
        Home in WGS84; ``home_alt_m`` is the frame's ``alt0_m`` (AMSL ≈ ellipsoidal).
    altitude_m : float
        Flight altitude above home [m].
    speed_mps : float
        Plan speed set after take-off [m/s].
    max_chord_error_m : float
        Largest distance of the planned path from the waypoint legs [m].
    vehicle, firmware : str
        Keys of :data:`VEHICLE_TYPES` and :data:`FIRMWARE_TYPES`.
    plan_distance_m, plan_duration_s : float
        Length and duration of the plan the mission was built from.
    """

    items: tuple[MissionItem, ...]
    frame: LocalFrame
    home_xy_m: tuple[float, float]
    home_lat_deg: float
    home_lon_deg: float
    home_alt_m: float
    altitude_m: float
    speed_mps: float
    max_chord_error_m: float
    vehicle: str = "multirotor"
    firmware: str = "generic"
    plan_distance_m: float = math.nan
    plan_duration_s: float = math.nan
    notes: tuple[str, ...] = field(default_factory=tuple)

    def plan_waypoints(self) -> list[MissionItem]:
        """The waypoint/wait items that trace the plan (take-off excluded), in order."""
        return [it for it in self.items if it.kind in ("waypoint", "wait")]

    def plan_waypoints_xy_m(self) -> FloatArray:
        """``(N, 2)`` local positions of :meth:`plan_waypoints` [m]."""
        return np.array([[it.x_m, it.y_m] for it in self.plan_waypoints()]).reshape(-1, 2)

    def summary(self) -> dict[str, Any]:
        cmds: dict[str, int] = {}
        for it in self.items:
            cmds[it.name] = cmds.get(it.name, 0) + 1
        wp = self.plan_waypoints_xy_m()
        return {"items": len(self.items), "commands": cmds,
                "waypoint_distance_m": float(np.hypot(*np.diff(wp, axis=0).T).sum())
                if len(wp) > 1 else 0.0,
                "plan_distance_m": self.plan_distance_m, "plan_duration_s": self.plan_duration_s,
                "altitude_m": self.altitude_m, "speed_mps": self.speed_mps,
                "max_chord_error_m": self.max_chord_error_m,
                "home": [self.home_lat_deg, self.home_lon_deg, self.home_alt_m]}


@dataclass
class _Vertex:
    x: float
    y: float
    t: float
    hold_s: float = 0.0
    camera_after: bool = False
    speed_after: float | None = None


# ---------------------------------------------------------------------- geometry helpers
def arc_chord_count(curvature_per_m: Any, length_m: Any, max_chord_error_m: float
                    ) -> NDArray[np.int64]:
    """Equal chords per piece so that the arc is within ``max_chord_error_m`` of them.

    For radius ``R = 1/|κ|`` a chord spanning a turn ``φ`` deviates from its arc by
    the sagitta ``R (1 − cos(φ/2))``; the largest allowed turn is therefore
    ``φ = 2 acos(1 − e/R)`` (capped at π/2), and a piece turning ``|κ| L`` needs
    ``ceil(|κ| L / φ)`` chords. Lines need one.
    """
    e = check_positive("max chord error", max_chord_error_m)
    k = np.abs(np.asarray(curvature_per_m, dtype=float))
    L = np.asarray(length_m, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(k > 0, np.minimum(e * k, 1.0), 0.0)
        phi = np.minimum(2.0 * np.arccos(1.0 - ratio), math.pi / 2.0)
        n = np.where(k > 0, np.ceil(k * L / np.where(phi > 0, phi, 1.0) - 1e-12), 1.0)
    return np.maximum(1, n).astype(np.int64)


def _douglas_peucker(pts: FloatArray, tol_m: float) -> NDArray[np.intp]:
    """Indices of the points kept by Douglas–Peucker (first and last always kept)."""
    n = pts.shape[0]
    if n <= 2:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        seg = pts[b] - pts[a]
        rel = pts[a + 1:b] - pts[a]
        seg_len = float(np.hypot(*seg))
        if seg_len < 1e-12:
            d = np.hypot(rel[:, 0], rel[:, 1])
        else:
            t = np.clip((rel @ seg) / seg_len**2, 0.0, 1.0)
            d = np.hypot(*(rel - t[:, None] * seg).T)
        k = int(np.argmax(d))
        if d[k] > tol_m:
            m = a + 1 + k
            keep[m] = True
            stack.append((a, m))
            stack.append((m, b))
    return np.flatnonzero(keep)


def _vertices_from_plan(plan: Plan, max_chord_error_m: float, camera_labels: Sequence[str],
                        min_wait_s: float) -> list[_Vertex]:
    p = plan.path
    v = plan.speed_mps
    n_sub = arc_chord_count(p.curvature, p.length, max_chord_error_m)
    ends = plan.piece_end_time_s()
    cam = [lab in camera_labels for lab in plan.labels]
    t0 = float(plan.start_time_s[0])
    first = _Vertex(float(p.x0[0]), float(p.y0[0]), min(0.0, t0), hold_s=max(0.0, t0),
                    camera_after=cam[0], speed_after=v)
    if first.hold_s < min_wait_s:
        first.hold_s = 0.0
    verts = [first]
    for i in range(p.n_pieces):
        n = int(n_sub[i])
        ds = p.length[i] * np.arange(1, n + 1) / n
        xs, ys, _ = advance(p.x0[i], p.y0[i], p.heading0[i], p.curvature[i], ds)
        ts = plan.start_time_s[i] + ds / v
        for x, y, t in zip(xs, ys, ts, strict=True):
            verts.append(_Vertex(float(x), float(y), float(t), camera_after=cam[i]))
        last = verts[-1]
        if i + 1 < p.n_pieces:
            gap = float(plan.start_time_s[i + 1] - ends[i])
            last.hold_s = gap if gap >= min_wait_s else 0.0
            last.camera_after = cam[i + 1]
            # drop a join between two collinear lines with nothing happening at it
            prev_cam = verts[-2].camera_after if len(verts) >= 2 else cam[i]
            if (last.hold_s == 0.0 and p.curvature[i] == 0.0 and p.curvature[i + 1] == 0.0
                    and cam[i + 1] == prev_cam and len(verts) >= 2
                    and abs(math.remainder(float(p.heading0[i + 1] - p.heading0[i]),
                                           2 * math.pi)) < 1e-9):
                verts.pop()
        else:
            last.camera_after = False
    return verts


def _vertices_from_rows(rows: FloatArray, max_chord_error_m: float, min_wait_s: float
                        ) -> tuple[list[_Vertex], float, float]:
    """Rows ``(t, x, y, heading)`` → vertices; also (distance, duration) of the rows."""
    try:
        rows = np.asarray(rows, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError("plan rows must be an (N >= 2, 4) array of numbers") from None
    if rows.ndim != 2 or rows.shape[1] < 3 or rows.shape[0] < 2:
        raise ParameterError("plan rows must be an (N >= 2, 4) array of t_s, x_m, y_m, heading")
    if not np.all(np.isfinite(rows[:, :3])):
        raise ParameterError("plan rows must be finite")
    if np.any(np.diff(rows[:, 0]) < -1e-9):
        raise ParameterError("plan row times must not decrease")
    t, xy = rows[:, 0], rows[:, 1:3]
    step = np.hypot(*np.diff(xy, axis=0).T)
    # collapse runs of (almost) equal positions: arrival = first time, departure = last
    new = np.concatenate([[True], step > ROW_POSITION_TOL_M])
    start_idx = np.flatnonzero(new)
    end_idx = np.concatenate([start_idx[1:] - 1, [len(t) - 1]])
    pts = xy[start_idx]
    t_arr = t[start_idx]
    t_dep = t[end_idx]
    if pts.shape[0] < 2:
        raise ParameterError("plan rows do not move: a mission needs at least two positions")
    hold = t_dep - t_arr
    hold = np.where(hold >= min_wait_s, hold, 0.0)
    seg_len = np.hypot(*np.diff(pts, axis=0).T)
    seg_dt = t_arr[1:] - t_dep[:-1]
    if np.any(seg_dt <= 0):
        k = int(np.argmax(seg_dt <= 0))
        raise ParameterError(f"plan rows jump {seg_len[k]:.3g} m in no time at t = "
                             f"{t_arr[k + 1]:.6g} s")
    seg_speed = seg_len / seg_dt
    # mandatory vertices: ends, waits, and where the speed changes
    mandatory = np.zeros(pts.shape[0], dtype=bool)
    mandatory[[0, -1]] = True
    mandatory |= hold > 0
    rel = np.abs(np.diff(seg_speed)) / np.maximum(seg_speed[1:], 1e-12)
    mandatory[1:-1] |= rel > SPEED_CHANGE_REL
    cuts = np.flatnonzero(mandatory)
    keep: list[int] = []
    for a, b in itertools.pairwise(cuts):
        sub = _douglas_peucker(pts[a:b + 1], max_chord_error_m) + a
        keep.extend(int(k) for k in (sub if not keep else sub[1:]))
    kept = np.asarray(keep)
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    # the plan clock starts at 0: rows that begin later begin with a wait (Plan.pose_at holds
    # the UAV at its first position before the first piece)
    if t_arr[0] > 0.0:
        hold[0] = t_dep[0] if t_dep[0] >= min_wait_s else 0.0
        t_arr = t_arr.copy()
        t_arr[0] = 0.0
    verts = []
    for j, k in enumerate(kept):
        speed = None
        if j + 1 < len(kept):
            k2 = kept[j + 1]
            # speed of the leg: arc length of the rows over the moving time
            moving = float(t_arr[k2] - t_dep[k] - (t_dep[k + 1:k2] - t_arr[k + 1:k2]).sum())
            speed = float((cum[k2] - cum[k]) / moving)
        verts.append(_Vertex(float(pts[k, 0]), float(pts[k, 1]), float(t_arr[k]),
                             hold_s=float(hold[k]), camera_after=j + 1 < len(kept),
                             speed_after=speed))
    return verts, float(cum[-1]), float(t[-1] - min(0.0, t[0]))


# ---------------------------------------------------------------------- building items
def mission_items(
    plan: Plan | FloatArray,
    frame: LocalFrame,
    altitude_m: float,
    *,
    max_chord_error_m: float = DEFAULT_MAX_CHORD_ERROR_M,
    home_xy_m: tuple[float, float] | None = None,
    camera_trigger_m: float | None = None,
    camera_labels: Sequence[str] = DEFAULT_CAMERA_LABELS,
    vehicle: str = "multirotor",
    firmware: str = "generic",
    wait_command: str | None = None,
    loiter_radius_m: float = 0.0,
    acceptance_radius_m: float = 0.0,
    min_wait_s: float = DEFAULT_MIN_WAIT_S,
    takeoff: bool = True,
    return_to_launch: bool = True,
) -> Mission:
    """Build the mission items of a plan.

    Parameters
    ----------
    plan : Plan or (N, 4) array
        A :class:`Plan`, or plan CSV rows ``t_s, x_m, y_m, heading_rad`` (as read by
        :func:`aheadcover.io.plans.read_plan_csv`); from rows, waits are
        reconstructed from repeated positions and, rows having no labels, the
        camera triggers over the whole plan.
    frame : LocalFrame
        The frame the plan's local metres are in.
    altitude_m : float
        Flight altitude above home [m].
    max_chord_error_m : float
        Largest distance of the plan's path from the waypoint legs [m].
    home_xy_m : (float, float), optional
        Take-off/return position [m]; default the plan's first point.
    camera_trigger_m : float, optional
        Camera trigger distance over sweeps [m] (e.g.
        :meth:`aheadcover.io.camera.Camera.trigger_distance_m`); None: no camera items.
    camera_labels : sequence of str
        Plan piece labels flown with the camera on.
    vehicle : {'multirotor', 'fixed_wing'}
    firmware : {'generic', 'ardupilot', 'px4'}
        Written as the ``.plan`` ``firmwareType``.
    wait_command : {'hold', 'loiter'}, optional
        How waits are written: NAV_WAYPOINT hold time, or NAV_LOITER_TIME;
        default 'hold' for multirotors, 'loiter' for fixed wings.
    loiter_radius_m : float
        NAV_LOITER_TIME radius [m] (0: the autopilot's default).
    acceptance_radius_m : float
        NAV_WAYPOINT acceptance radius [m] (0: the autopilot's default).
    min_wait_s : float
        Shorter waits are dropped [s].
    takeoff, return_to_launch : bool
        Start with NAV_TAKEOFF at home / end with NAV_RETURN_TO_LAUNCH.

    Returns
    -------
    Mission
    """
    alt = check_positive("altitude", altitude_m)
    check_choice("vehicle", vehicle, tuple(VEHICLE_TYPES))
    check_choice("firmware", firmware, tuple(FIRMWARE_TYPES))
    wait_command = wait_command or ("loiter" if vehicle == "fixed_wing" else "hold")
    check_choice("wait command", wait_command, ("hold", "loiter"))
    e = check_positive("max chord error", max_chord_error_m)
    trig = None if camera_trigger_m is None else check_positive("camera trigger distance",
                                                                camera_trigger_m)
    for name, val in (("loiter radius", loiter_radius_m),
                      ("acceptance radius", acceptance_radius_m), ("min wait", min_wait_s)):
        if not (math.isfinite(float(val)) and float(val) >= 0.0):
            raise ParameterError(f"{name} must be a finite number >= 0, got {val!r}")

    notes: list[str] = []
    if isinstance(plan, Plan):
        verts = _vertices_from_plan(plan, e, tuple(camera_labels), min_wait_s)
        distance, duration = plan.distance_m, plan.end_time_s - min(0.0, plan.start_time_s[0])
        speed = plan.speed_mps
    else:
        verts, distance, duration = _vertices_from_rows(plan, e, min_wait_s)
        speeds = [vx.speed_after for vx in verts if vx.speed_after is not None]
        speed = float(speeds[0])
        notes.append("from plan rows: no piece labels, camera on over the whole plan")
    xy = np.array([[vx.x, vx.y] for vx in verts])
    home = (float(xy[0, 0]), float(xy[0, 1])) if home_xy_m is None else \
        (float(home_xy_m[0]), float(home_xy_m[1]))
    frame.check_near(np.vstack([xy, [home]]), "plan")
    lat, lon = frame.xy_to_latlon(xy)
    hlat, hlon = frame.xy_to_latlon(np.array([home]))

    nan = math.nan
    items: list[MissionItem] = []
    if takeoff:
        items.append(MissionItem(MAV_CMD_NAV_TAKEOFF, MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                 (0.0, 0.0, 0.0, nan), float(hlat[0]), float(hlon[0]), alt,
                                 "takeoff", home[0], home[1]))
    current_speed = speed
    items.append(_speed_item(speed))
    camera_on = False
    for j, vx in enumerate(verts):
        if vx.hold_s > 0 and wait_command == "loiter":
            nav = MissionItem(MAV_CMD_NAV_LOITER_TIME, MAV_FRAME_GLOBAL_RELATIVE_ALT,
                              (vx.hold_s, 0.0, float(loiter_radius_m), 0.0), float(lat[j]),
                              float(lon[j]), alt, "wait", vx.x, vx.y, vx.t, vx.hold_s)
        else:
            nav = MissionItem(MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL_RELATIVE_ALT,
                              (vx.hold_s, float(acceptance_radius_m), 0.0, nan), float(lat[j]),
                              float(lon[j]), alt, "wait" if vx.hold_s > 0 else "waypoint",
                              vx.x, vx.y, vx.t, vx.hold_s)
        items.append(nav)
        t_leave = vx.t + vx.hold_s
        if trig is not None and vx.camera_after != camera_on:
            camera_on = vx.camera_after
            items.append(MissionItem(MAV_CMD_DO_SET_CAM_TRIGG_DIST, MAV_FRAME_MISSION,
                                     (trig if camera_on else 0.0, 0.0, 1.0 if camera_on else 0.0,
                                      0.0), kind="camera_on" if camera_on else "camera_off",
                                     t_s=t_leave))
        if (vx.speed_after is not None
                and abs(vx.speed_after - current_speed) > SPEED_CHANGE_REL * current_speed):
            current_speed = vx.speed_after
            items.append(_speed_item(current_speed, t_leave))
    if trig is not None and camera_on:
        items.append(MissionItem(MAV_CMD_DO_SET_CAM_TRIGG_DIST, MAV_FRAME_MISSION,
                                 (0.0, 0.0, 0.0, 0.0), kind="camera_off", t_s=verts[-1].t))
    if return_to_launch:
        items.append(MissionItem(MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_FRAME_MISSION,
                                 (0.0, 0.0, 0.0, 0.0), kind="rtl"))
    return Mission(tuple(items), frame, home, float(hlat[0]), float(hlon[0]), frame.alt0_m, alt,
                   speed, e, vehicle, firmware, float(distance), float(duration), tuple(notes))


def _speed_item(speed_mps: float, t_s: float = math.nan) -> MissionItem:
    return MissionItem(MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION,
                       (float(SPEED_TYPE_GROUNDSPEED), float(speed_mps), -1.0, 0.0),
                       kind="speed", t_s=t_s)


# ---------------------------------------------------------------------- QGroundControl .plan
def _json_num(v: float) -> float | None:
    """QGC writes NaN params as JSON null (JsonHelper: "Null type signals a NaN")."""
    return None if math.isnan(v) else float(v)


def qgc_plan_dict(mission: Mission) -> dict[str, Any]:
    """The mission as a QGroundControl Plan file object (file version 1, mission version 2).

    Keys as QGC's "Plan File Format" page documents and as ``MissionItem::save``
    and ``SimpleMissionItem::save`` write them: each item is a ``SimpleItem``
    with ``autoContinue``, ``command``, ``doJumpId`` (its sequence number, from 1;
    home is 0), ``frame``, ``params`` (7 values; NaN as null); items with a
    position also carry ``Altitude``, ``AltitudeMode`` (1 = relative to home) and
    ``AMSLAltAboveTerrain`` (null).
    """
    items = []
    for seq, it in enumerate(mission.items, start=1):
        d: dict[str, Any] = {}
        if it.has_position:
            d.update({"AMSLAltAboveTerrain": None, "Altitude": it.alt_m, "AltitudeMode": 1})
        d.update({
            "autoContinue": bool(it.autocontinue),
            "command": int(it.command),
            "doJumpId": seq,
            "frame": int(it.frame),
            "params": [_json_num(p) for p in it.params] + ([it.lat_deg, it.lon_deg, it.alt_m]
                                                           if it.has_position else [0, 0, 0]),
            "type": "SimpleItem",
        })
        items.append(d)
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "aheadcover",
        "mission": {
            "cruiseSpeed": mission.speed_mps,
            "firmwareType": FIRMWARE_TYPES[mission.firmware],
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": mission.speed_mps,
            "items": items,
            "plannedHomePosition": [mission.home_lat_deg, mission.home_lon_deg,
                                    mission.home_alt_m],
            "vehicleType": VEHICLE_TYPES[mission.vehicle],
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }


def write_qgc_plan(mission: Mission, path: str | Path) -> None:
    """Write a QGroundControl ``.plan`` file (JSON), atomically."""
    write_text_atomic(path, json.dumps(qgc_plan_dict(mission), indent=4, allow_nan=False) + "\n")


# ---------------------------------------------------------------------- QGC WPL 110
def _wpl_messages(mission: Mission) -> list[Any]:
    from pymavlink import mavutil

    def msg(seq: int, frame: int, cmd: int, current: int, p: Sequence[float], x: float,
            y: float, z: float) -> Any:
        args = [0, 0, seq, frame, cmd, current, 1, *(float(v) for v in p), x, y, z]
        if mavutil.mavlink20():
            args.append(0)  # MAV_MISSION_TYPE_MISSION
        return mavutil.mavlink.MAVLink_mission_item_message(*args)

    out = [msg(0, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, 1, (0, 0, 0, 0), mission.home_lat_deg,
               mission.home_lon_deg, mission.home_alt_m)]
    for seq, it in enumerate(mission.items, start=1):
        out.append(msg(seq, it.frame, it.command, 0, it.params, it.lat_deg, it.lon_deg, it.alt_m))
    return out


def write_wpl(mission: Mission, path: str | Path) -> None:
    """Write a ``QGC WPL 110`` waypoint file with pymavlink's ``mavwp``, atomically.

    Row 0 is home (``MAV_FRAME_GLOBAL``, altitude AMSL), rows 1… the mission items.
    pymavlink formats numbers with ``%f``: positions are rounded to 1e-6 deg
    (≤ 0.11 m).
    """
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    for m in _wpl_messages(mission):
        loader.add(m)
    with tempfile.TemporaryDirectory(prefix="aheadcover-wpl-") as tmp:
        tmp_path = Path(tmp) / "mission.waypoints"
        loader.save(str(tmp_path))
        text = tmp_path.read_text(encoding="utf-8")
    write_text_atomic(path, text)


def read_wpl(path: str | Path) -> list[Any]:
    """Mission items of a ``QGC WPL`` file, read with pymavlink's ``mavwp`` (row 0 = home).

    Returns pymavlink ``MISSION_ITEM`` messages (``seq``, ``frame``, ``command``,
    ``param1``–``param4``, ``x`` = lat, ``y`` = lon, ``z`` = alt).
    """
    from pymavlink import mavwp

    path = Path(path)
    read_input_bytes(path, "waypoint")  # a regular file under the size cap, before mavwp reads it
    loader = mavwp.MAVWPLoader()
    try:
        loader.load(str(path))
    except (mavwp.MAVWPError, ValueError, OSError) as exc:
        msg = getattr(exc, "message", None) or str(exc)
        raise FileFormatError(f"{path}: {msg}") from None
    return [loader.wp(i) for i in range(loader.count())]


# ---------------------------------------------------------------------- GeoJSON, KML, CSV
def mission_geojson_dict(mission: Mission) -> dict[str, Any]:
    """The mission as a WGS84 GeoJSON FeatureCollection.

    One LineString of the plan waypoints (``[lon, lat, alt above home]``), then
    a Point per position item and for home, with the command, hold time and
    planned time in the properties.
    """
    wps = mission.plan_waypoints()
    r = DEG_DECIMALS
    line = [[round(it.lon_deg, r), round(it.lat_deg, r), it.alt_m] for it in wps]
    feats: list[dict[str, Any]] = [{
        "type": "Feature",
        "properties": {"kind": "mission_path", "altitude_m": mission.altitude_m,
                       "altitude_reference": "home", "speed_mps": mission.speed_mps,
                       "max_chord_error_m": mission.max_chord_error_m,
                       "plan_distance_m": mission.plan_distance_m,
                       "plan_duration_s": mission.plan_duration_s},
        "geometry": {"type": "LineString", "coordinates": line}},
        {"type": "Feature", "properties": {"kind": "home", "seq": 0,
                                           "alt_amsl_m": mission.home_alt_m},
         "geometry": {"type": "Point", "coordinates": [round(mission.home_lon_deg, r),
                                                       round(mission.home_lat_deg, r)]}}]
    for seq, it in enumerate(mission.items, start=1):
        if not it.has_position:
            continue
        feats.append({"type": "Feature",
                      "properties": {"kind": it.kind, "seq": seq, "command": it.name,
                                     "hold_s": it.hold_s,
                                     "t_s": None if math.isnan(it.t_s) else it.t_s},
                      "geometry": {"type": "Point", "coordinates": [
                          round(it.lon_deg, r), round(it.lat_deg, r), it.alt_m]}})
    return {"type": "FeatureCollection", "features": feats,
            "aheadcover:origin": [mission.frame.lat0_deg, mission.frame.lon0_deg,
                                  mission.frame.alt0_m]}


def write_mission_geojson(mission: Mission, path: str | Path) -> None:
    """Write :func:`mission_geojson_dict` atomically."""
    write_text_atomic(path, json.dumps(mission_geojson_dict(mission), allow_nan=False))


def write_mission_kml(mission: Mission, path: str | Path) -> None:
    """Write the mission as KML: the waypoint path (``relativeToGround``) and key points.

    Points: home, the first and last plan waypoint, every wait, every camera
    switch. KML's ``relativeToGround`` is above the terrain below each point, a
    close stand-in for "above home" over flat ground.
    """
    from aheadcover.io.kml import KmlDocument

    doc = KmlDocument("aheadcover mission",
                      f"altitude {mission.altitude_m:g} m above home, speed "
                      f"{mission.speed_mps:g} m/s, max chord error {mission.max_chord_error_m:g} m")
    wps = mission.plan_waypoints()
    doc.add_linestring([[it.lon_deg, it.lat_deg] for it in wps], name="mission path",
                       alt_m=[it.alt_m for it in wps], altitude_mode="relativeToGround")
    doc.add_point(mission.home_lon_deg, mission.home_lat_deg, "home")
    last_pos: MissionItem | None = None
    for seq, it in enumerate(mission.items, start=1):
        if it.has_position:
            last_pos = it
            if it.kind == "wait" or it is wps[0] or it is wps[-1]:
                label = f"{seq}: wait {it.hold_s:.1f} s" if it.kind == "wait" else f"{seq}"
                doc.add_point(it.lon_deg, it.lat_deg, label, f"t = {it.t_s:.2f} s",
                              it.alt_m, "relativeToGround")
        elif it.kind in ("camera_on", "camera_off") and last_pos is not None:
            doc.add_point(last_pos.lon_deg, last_pos.lat_deg, f"{seq}: {it.kind}",
                          f"t = {it.t_s:.2f} s", last_pos.alt_m, "relativeToGround")
    doc.write(path)


CSV_HEADER = ("seq", "command", "name", "frame", "param1", "param2", "param3", "param4",
              "lat_deg", "lon_deg", "alt_m", "kind", "t_s", "x_m", "y_m")


def write_mission_csv(mission: Mission, path: str | Path) -> None:
    """Write one CSV row per item (row ``seq = 0`` is home, altitude AMSL), atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_HEADER)
    d = DEG_DECIMALS
    w.writerow([0, MAV_CMD_NAV_WAYPOINT, "HOME", MAV_FRAME_GLOBAL, 0, 0, 0, 0,
                f"{mission.home_lat_deg:.{d}f}", f"{mission.home_lon_deg:.{d}f}",
                f"{mission.home_alt_m:.3f}", "home", "", f"{mission.home_xy_m[0]:.6f}",
                f"{mission.home_xy_m[1]:.6f}"])
    for seq, it in enumerate(mission.items, start=1):
        pos = it.has_position
        w.writerow([seq, it.command, it.name, it.frame, *(f"{p:g}" for p in it.params),
                    f"{it.lat_deg:.{d}f}" if pos else "", f"{it.lon_deg:.{d}f}" if pos else "",
                    f"{it.alt_m:.3f}" if pos else "", it.kind,
                    "" if math.isnan(it.t_s) else f"{it.t_s:.6f}",
                    f"{it.x_m:.6f}" if pos else "", f"{it.y_m:.6f}" if pos else ""])
    write_text_atomic(path, buf.getvalue())


# ---------------------------------------------------------------------- one call
def format_for_path(path: str | Path, fmt: str | None = None) -> str:
    """The export format named by ``fmt``, or chosen by the extension of ``path``."""
    if fmt is not None:
        return check_choice("mission format", fmt, FORMATS)
    suffix = Path(path).suffix.lower()
    if suffix not in EXTENSIONS:
        raise ParameterError(f"cannot tell the mission format from {suffix or 'no extension'!r}"
                             f" of {path}; use one of {', '.join(sorted(EXTENSIONS))} or give "
                             "--format")
    return EXTENSIONS[suffix]


def write_mission(mission: Mission, path: str | Path, fmt: str | None = None) -> str:
    """Write ``mission`` in ``fmt`` (default: from the extension); return the format used."""
    fmt = format_for_path(path, fmt)
    {"qgc-plan": write_qgc_plan, "wpl": write_wpl, "geojson": write_mission_geojson,
     "kml": write_mission_kml, "csv": write_mission_csv}[fmt](mission, path)
    return fmt


def export_mission(plan: Plan | FloatArray, frame: LocalFrame, path: str | Path,
                   fmt: str | None = None, *, altitude_m: float, **options: Any) -> Mission:
    """Build the mission of ``plan`` and write it to ``path``.

    Parameters
    ----------
    plan : Plan or (N, 4) array
        A plan, or plan CSV rows (see :func:`mission_items`).
    frame : LocalFrame
        The frame of the plan's local metres (e.g. ``LocalFrame.parse(--origin)``).
    path : path
        Output file.
    fmt : {'qgc-plan', 'wpl', 'geojson', 'kml', 'csv'}, optional
        Default from the extension: ``.plan``, ``.waypoints`` (or ``.wpl``,
        ``.txt``), ``.geojson``/``.json``, ``.kml``, ``.csv``.
    altitude_m : float
        Flight altitude above home [m].
    **options
        Passed to :func:`mission_items`.

    Returns
    -------
    Mission
        What was written.
    """
    fmt = format_for_path(path, fmt)  # fail before building
    mission = mission_items(plan, frame, altitude_m, **options)
    write_mission(mission, path, fmt)
    return mission
