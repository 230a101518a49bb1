"""Mission building: a timed local plan as MAVLink mission items, neutral of file format.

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
rows are simplified with Douglas–Peucker at the same tolerance, and so are a plan's chords
between the vertices where something happens (holds, camera switches): a route of many short
pieces keeps one leg per stretch that is straight within ``e``.

Camera: ``MAV_CMD_DO_SET_CAM_TRIGG_DIST`` (206) with the trigger distance (and
param3 = 1, one image at once) right after the waypoint where a sweep
('traversal', 'sweep' or 'route' piece) starts, and with distance 0 (stop) after
the waypoint where it ends. DO commands run when the preceding NAV item completes.

Around it: ``MAV_CMD_NAV_TAKEOFF`` (22) at home, and ``MAV_CMD_NAV_RETURN_TO_LAUNCH``
(20) at the end. Altitudes are relative to home (``MAV_FRAME_GLOBAL_RELATIVE_ALT``
= 3); commands without a position use ``MAV_FRAME_MISSION`` (2), as QGroundControl
writes them. Format facts and their sources: ``docs/missions-format.md``; the file
formats themselves are :mod:`aheadcover.io.missions.formats`.
"""


from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import ParameterError, check_choice, check_nonnegative, check_positive
from aheadcover.geometry.path import ArcPath, advance
from aheadcover.io.frame import LocalFrame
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

#: Default maximum distance of the planned path from the waypoint legs [m]. Under what a
#: GNSS-guided autopilot tracks to (1–2 m), 1 % of the thesis's 100 m footprint; it shortens
#: an arc of radius R by at most e/(3R) (0.4 % at R = 83 m). At 0.25 m a route fitted to a GPS
#: track kept a leg for every wiggle of its noise (46 items a km against 31: issue 22).
DEFAULT_MAX_CHORD_ERROR_M = 1.0
#: Plan pieces flown with the camera triggering.
DEFAULT_CAMERA_LABELS = ("traversal", "sweep", "route")
#: Where the camera triggers: ``'survey'`` from the first camera piece to the last, everything
#: between included (two camera items in all: a lawn-mower's transits run inside the corridor,
#: and their images cost only storage — on the thesis's r400 the mission shrinks from 68.5 to
#: 39.5 items a km); ``'sweeps'``: over camera pieces only (two items per sweep).
CAMERA_SPANS = ("survey", "sweeps")
#: Shorter gaps between pieces are not written as waits [s].
DEFAULT_MIN_WAIT_S = 0.05
#: Rows closer than this are one position when reconstructing waits from CSV rows [m].
ROW_POSITION_TOL_M = 1e-3
#: Relative speed change that makes a new DO_CHANGE_SPEED for CSV rows.
SPEED_CHANGE_REL = 0.01


#: Horizontal mission speeds the autopilots fly by default, per vehicle type [m/s], with the
#: parameters that set them: a multirotor mission is capped at 20 m/s by PX4
#: (``MPC_XY_VEL_MAX``, at most 20) and ArduCopter (``WPNAV_SPEED``, 10–2000 cm/s); a fixed
#: wing flies between ``FW_AIRSPD_MIN`` 10 and ``FW_AIRSPD_MAX`` 20 (PX4's defaults; ArduPlane:
#: ``AIRSPEED_MIN``/``AIRSPEED_MAX``, set per airframe).
VEHICLE_SPEED_LIMITS = {
    "multirotor": (0.0, 20.0, "PX4 MPC_XY_VEL_MAX and ArduCopter WPNAV_SPEED cap a mission at "
                              "20 m/s"),
    "fixed_wing": (10.0, 20.0, "PX4's default airspeed range is FW_AIRSPD_MIN 10 to "
                               "FW_AIRSPD_MAX 20 m/s (ArduPlane: AIRSPEED_MIN/AIRSPEED_MAX); "
                               "check your airframe's"),
}


def speed_warnings(vehicle: str, speeds_mps: Sequence[float]) -> list[str]:
    """What the vehicle type's autopilots will not fly of the mission's ``speeds_mps`` (one line each)."""
    lo, hi, why = VEHICLE_SPEED_LIMITS[vehicle]
    moving = [float(v) for v in speeds_mps if v > 0]
    if not moving:
        return []
    out = []
    top, low = max(moving), min(moving)
    name = vehicle.replace("_", "-")
    if top > hi + 1e-9:
        out.append(f"a {name} mission at {top:g} m/s is faster than autopilots fly by default "
                   f"({why}): the UAV will fall behind its schedule; lower --uav-speed, raise "
                   "the limit on the autopilot, or plan for another vehicle")
    if low < lo - 1e-9:
        out.append(f"a {name} mission at {low:g} m/s is slower than a fixed wing can fly by "
                   f"default ({why})")
    return out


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
        """Whether params 5–7 of the command are a position (waypoint, loiter, take-off)."""
        return self.command in POSITION_COMMANDS

    @property
    def name(self) -> str:
        """The ``MAV_CMD`` name without its prefix (e.g. ``NAV_WAYPOINT``), else the number."""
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
        """Plain values: the items per command, distances [m], duration [s], altitude, speed, home."""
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
                "home": [self.home_lat_deg, self.home_lon_deg, self.home_alt_m],
                "notes": list(self.notes)}


@dataclass
class _Vertex:
    x: float
    y: float
    t: float
    hold_s: float = 0.0
    camera_after: bool = False
    speed_after: float | None = None
    s: float = math.nan  # arc length along the plan's path [m]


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


def _camera_pieces(labels: Sequence[str], camera_labels: Sequence[str], span: str) -> list[bool]:
    """Whether the camera triggers on each plan piece (see :data:`CAMERA_SPANS`)."""
    cam = [lab in camera_labels for lab in labels]
    on = [i for i, c in enumerate(cam) if c]
    if span == "survey" and on:
        cam = [on[0] <= i <= on[-1] for i in range(len(cam))]
    return cam


def _vertices_from_plan(plan: Plan, max_chord_error_m: float, camera_labels: Sequence[str],
                        min_wait_s: float, camera_span: str = "survey") -> list[_Vertex]:
    p = plan.path
    v = plan.speed_mps
    n_sub = arc_chord_count(p.curvature, p.length, max_chord_error_m)
    ends = plan.piece_end_time_s()
    cam = _camera_pieces(plan.labels, camera_labels, camera_span)
    t0 = float(plan.start_time_s[0])
    first = _Vertex(float(p.x0[0]), float(p.y0[0]), min(0.0, t0), hold_s=max(0.0, t0),
                    camera_after=cam[0], speed_after=v, s=0.0)
    if first.hold_s < min_wait_s:
        first.hold_s = 0.0
    verts = [first]
    for i in range(p.n_pieces):
        n = int(n_sub[i])
        ds = p.length[i] * np.arange(1, n + 1) / n
        xs, ys, _ = advance(p.x0[i], p.y0[i], p.heading0[i], p.curvature[i], ds)
        ts = plan.start_time_s[i] + ds / v
        for x, y, t, d in zip(xs, ys, ts, ds, strict=True):
            verts.append(_Vertex(float(x), float(y), float(t), camera_after=cam[i],
                                 s=float(p.s0[i] + d)))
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
    return _simplified(verts, p, max_chord_error_m)


def _simplified(verts: list[_Vertex], path: ArcPath, e: float) -> list[_Vertex]:
    """Drop the vertices the path does not need within the chord error ``e``.

    Between two vertices where something happens (the ends, a hold, a camera switch) a
    Douglas–Peucker pass chooses among the per-piece chord points, measuring each candidate
    leg against the *true* path sampled every ``e/2`` (at most 0.5 m): a route of many short
    pieces (a fitted GPS track) keeps one leg per straight-enough stretch, and no point of the
    path is farther than ``e`` from the legs. A lone arc keeps its fewest equal chords.
    """
    if len(verts) <= 2:
        return verts
    s_all = path.sample(min(0.5 * e, 0.5))
    pts = path.position(s_all)
    tol = 0.98 * e  # the samples' own sagitta stays inside the rest
    sv = np.array([vx.s for vx in verts])
    xy = np.array([(vx.x, vx.y) for vx in verts])
    fixed = np.zeros(len(verts), dtype=bool)
    fixed[[0, -1]] = True
    for k in range(1, len(verts) - 1):
        fixed[k] = verts[k].hold_s > 0.0 or verts[k].camera_after != verts[k - 1].camera_after
    keep = fixed.copy()
    cuts = np.flatnonzero(fixed)
    for a0, b0 in itertools.pairwise(cuts):
        stack = [(int(a0), int(b0))]
        while stack:
            a, b = stack.pop()
            if b - a < 2:
                continue
            lo, hi = np.searchsorted(s_all, [sv[a], sv[b]])
            if _leg_deviation(pts[lo:hi + 1], xy[a], xy[b]) <= tol:
                continue
            m = a + 1 + int(np.argmax(_point_segment(xy[a + 1:b], xy[a], xy[b])))
            keep[m] = True
            stack += [(a, m), (m, b)]
    return [vx for vx, k in zip(verts, keep, strict=True) if k]


def _point_segment(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distance of each point ``p`` from the segment ``ab`` [m]."""
    seg = b - a
    rel = p - a
    n2 = float(seg @ seg)
    t = np.clip((rel @ seg) / n2, 0.0, 1.0) if n2 > 1e-24 else np.zeros(len(p))
    d: FloatArray = np.hypot(*(rel - t[:, None] * seg).T)
    return d


def _leg_deviation(p: FloatArray, a: FloatArray, b: FloatArray) -> float:
    return float(_point_segment(p, a, b).max()) if len(p) else 0.0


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


# ---------------------------------------------------------------------- options
@dataclass(frozen=True)
class MissionOptions:
    """How :func:`mission_items` turns a plan into mission items; checked when made.

    Attributes
    ----------
    max_chord_error_m : float
        Largest distance of the plan's path from the waypoint legs [m].
    home_xy_m : (float, float), optional
        Take-off/return position [m]; default the plan's first point.
    camera_trigger_m : float, optional
        Camera trigger distance over sweeps [m] (e.g.
        :meth:`aheadcover.io.camera.Camera.trigger_distance_m`); None: no camera items.
    camera_labels : tuple of str
        Plan piece labels flown with the camera on.
    camera_span : {'survey', 'sweeps'}
        ``'survey'`` (default): the camera triggers from the first such piece to the last,
        the pieces between included; ``'sweeps'``: on those pieces only
        (:data:`CAMERA_SPANS`).
    vehicle : {'multirotor', 'fixed_wing'}
    firmware : {'generic', 'ardupilot', 'px4'}
        Written as the ``.plan`` ``firmwareType``.
    wait_command : {'hold', 'loiter'}, optional
        How waits are written: NAV_WAYPOINT hold time, or NAV_LOITER_TIME;
        default 'hold' for multirotors, 'loiter' for fixed wings (see
        :attr:`waits_as`).
    loiter_radius_m : float
        NAV_LOITER_TIME radius [m] (0: the autopilot's default).
    acceptance_radius_m : float
        NAV_WAYPOINT acceptance radius [m] (0: the autopilot's default).
    min_wait_s : float
        Shorter waits are dropped [s].
    takeoff, return_to_launch : bool
        Start with NAV_TAKEOFF at home / end with NAV_RETURN_TO_LAUNCH.

    Raises
    ------
    ParameterError
        For a value out of range or not among the choices.
    """

    max_chord_error_m: float = DEFAULT_MAX_CHORD_ERROR_M
    home_xy_m: tuple[float, float] | None = None
    camera_trigger_m: float | None = None
    camera_labels: Sequence[str] = DEFAULT_CAMERA_LABELS
    camera_span: str = "survey"
    vehicle: str = "multirotor"
    firmware: str = "generic"
    wait_command: str | None = None
    loiter_radius_m: float = 0.0
    acceptance_radius_m: float = 0.0
    min_wait_s: float = DEFAULT_MIN_WAIT_S
    takeoff: bool = True
    return_to_launch: bool = True

    def __post_init__(self) -> None:
        check_choice("vehicle", self.vehicle, tuple(VEHICLE_TYPES))
        check_choice("camera span", self.camera_span, CAMERA_SPANS)
        check_choice("firmware", self.firmware, tuple(FIRMWARE_TYPES))
        check_choice("wait command", self.waits_as, ("hold", "loiter"))
        checked: dict[str, Any] = {
            "max_chord_error_m": check_positive("max chord error", self.max_chord_error_m),
            "camera_trigger_m": None if self.camera_trigger_m is None else
            check_positive("camera trigger distance", self.camera_trigger_m),
            "loiter_radius_m": check_nonnegative("loiter radius", self.loiter_radius_m),
            "acceptance_radius_m": check_nonnegative("acceptance radius",
                                                     self.acceptance_radius_m),
            "min_wait_s": check_nonnegative("min wait", self.min_wait_s),
            "camera_labels": tuple(self.camera_labels),
        }
        if self.home_xy_m is not None:
            checked["home_xy_m"] = (float(self.home_xy_m[0]), float(self.home_xy_m[1]))
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @property
    def waits_as(self) -> str:
        """``'hold'`` or ``'loiter'``: :attr:`wait_command`, or the vehicle's default."""
        return self.wait_command or ("loiter" if self.vehicle == "fixed_wing" else "hold")


# ---------------------------------------------------------------------- building items
def mission_items(plan: Plan | FloatArray, frame: LocalFrame, altitude_m: float,
                  options: MissionOptions | None = None) -> Mission:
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
    options : MissionOptions, optional
        Chord error, home, camera, vehicle, waits, take-off and return; default
        ``MissionOptions()``.

    Returns
    -------
    Mission
    """
    alt = check_positive("altitude", altitude_m)
    opts = MissionOptions() if options is None else options
    verts, distance, duration, speed, notes = _plan_vertices(plan, opts)
    xy = np.array([[vx.x, vx.y] for vx in verts])
    home = (float(xy[0, 0]), float(xy[0, 1])) if opts.home_xy_m is None else opts.home_xy_m
    frame.check_near(np.vstack([xy, [home]]), "plan")
    lat, lon = frame.xy_to_latlon(xy)
    hlat, hlon = frame.xy_to_latlon(np.array([home]))
    home_ll = (float(hlat[0]), float(hlon[0]))
    items = _item_list(verts, [(float(a), float(o)) for a, o in zip(lat, lon, strict=True)],
                       home, home_ll, alt, speed, opts)
    notes = [*notes, *speed_warnings(opts.vehicle, [speed, *(it.params[1] for it in items
                                                            if it.kind == "speed")])]
    return Mission(tuple(items), frame, home, home_ll[0], home_ll[1], frame.alt0_m, alt,
                   speed, opts.max_chord_error_m, opts.vehicle, opts.firmware, float(distance),
                   float(duration), tuple(notes))


def _plan_vertices(plan: Plan | FloatArray, opts: MissionOptions
                   ) -> tuple[list[_Vertex], float, float, float, list[str]]:
    """The vertices of a plan or of plan rows; also distance, duration, speed and notes."""
    e = opts.max_chord_error_m
    if isinstance(plan, Plan):
        verts = _vertices_from_plan(plan, e, opts.camera_labels, opts.min_wait_s,
                                    opts.camera_span)
        duration = plan.end_time_s - min(0.0, plan.start_time_s[0])
        return verts, plan.distance_m, duration, plan.speed_mps, []
    verts, distance, duration = _vertices_from_rows(plan, e, opts.min_wait_s)
    speeds = [vx.speed_after for vx in verts if vx.speed_after is not None]
    return verts, distance, duration, float(speeds[0]), [
        "from plan rows: no piece labels, camera on over the whole plan"]


def _item_list(verts: list[_Vertex], latlon: list[tuple[float, float]],
               home: tuple[float, float], home_ll: tuple[float, float], alt: float,
               speed: float, opts: MissionOptions) -> list[MissionItem]:
    """Take-off, speed, the vertices with their waits, camera switches and speed changes, RTL."""
    items: list[MissionItem] = []
    if opts.takeoff:
        items.append(MissionItem(MAV_CMD_NAV_TAKEOFF, MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                 (0.0, 0.0, 0.0, math.nan), home_ll[0], home_ll[1], alt,
                                 "takeoff", home[0], home[1]))
    current_speed = speed
    items.append(_speed_item(speed))
    trig = opts.camera_trigger_m
    camera_on = False
    for vx, (lat, lon) in zip(verts, latlon, strict=True):
        items.append(_nav_item(vx, lat, lon, alt, opts))
        t_leave = vx.t + vx.hold_s
        if trig is not None and vx.camera_after != camera_on:
            camera_on = vx.camera_after
            items.append(_camera_item(trig if camera_on else None, t_leave))
        if (vx.speed_after is not None
                and abs(vx.speed_after - current_speed) > SPEED_CHANGE_REL * current_speed):
            current_speed = vx.speed_after
            items.append(_speed_item(current_speed, t_leave))
    if trig is not None and camera_on:
        items.append(_camera_item(None, verts[-1].t))
    if opts.return_to_launch:
        items.append(MissionItem(MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_FRAME_MISSION,
                                 (0.0, 0.0, 0.0, 0.0), kind="rtl"))
    return items


def _nav_item(vx: _Vertex, lat: float, lon: float, alt: float, opts: MissionOptions
              ) -> MissionItem:
    """The waypoint of a vertex: a NAV_WAYPOINT (holding ``vx.hold_s``) or a NAV_LOITER_TIME."""
    if vx.hold_s > 0 and opts.waits_as == "loiter":
        return MissionItem(MAV_CMD_NAV_LOITER_TIME, MAV_FRAME_GLOBAL_RELATIVE_ALT,
                           (vx.hold_s, 0.0, opts.loiter_radius_m, 0.0), lat, lon, alt, "wait",
                           vx.x, vx.y, vx.t, vx.hold_s)
    return MissionItem(MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL_RELATIVE_ALT,
                       (vx.hold_s, opts.acceptance_radius_m, 0.0, math.nan), lat, lon, alt,
                       "wait" if vx.hold_s > 0 else "waypoint", vx.x, vx.y, vx.t, vx.hold_s)


def _camera_item(trigger_m: float | None, t_s: float) -> MissionItem:
    """DO_SET_CAM_TRIGG_DIST: on every ``trigger_m`` [m] (one image at once), or off (None)."""
    if trigger_m is None:
        return MissionItem(MAV_CMD_DO_SET_CAM_TRIGG_DIST, MAV_FRAME_MISSION, (0.0, 0.0, 0.0, 0.0),
                           kind="camera_off", t_s=t_s)
    return MissionItem(MAV_CMD_DO_SET_CAM_TRIGG_DIST, MAV_FRAME_MISSION,
                       (trigger_m, 0.0, 1.0, 0.0), kind="camera_on", t_s=t_s)


def _speed_item(speed_mps: float, t_s: float = math.nan) -> MissionItem:
    return MissionItem(MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION,
                       (float(SPEED_TYPE_GROUNDSPEED), float(speed_mps), -1.0, 0.0),
                       kind="speed", t_s=t_s)
