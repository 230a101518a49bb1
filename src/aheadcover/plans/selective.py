"""The flown UAV plan of a selective-coverage tour (thesis ch. 5.3–5.5).

An OPTW solution is a sequence of graph vertices with service start times. Each line
vertex is a *directed* sweep line: it is flown straight from ``entry_m`` to ``exit_m``
along ``heading_rad``. Between two lines the UAV follows the shortest Dubins path (OMPL,
:func:`aheadcover.kinematics.dubins.dubins_arcpath`) from the end pose of one line to the
start pose of the next — the thesis "adds a radius of 1 m to all turns" (ch. 5.5). The
start and finish are points without a heading: the UAV leaves the start with the heading
that makes the first Dubins transit shortest and reaches the finish with whatever heading
makes the last one shortest (it hovers there in both cases, so a heading costs nothing).

Timing: the UAV leaves the start at ``t = 0``. It starts each line at

``max(arrival, solver's service start, open time)``

hovering (a *wait*) where it arrives early. When the graph was built with the same travel
model (``'dubins'``, same radius) the arrivals are the solver's, so the flown start times
equal the solver's; when the graph was built with ``'straight'`` travel a Dubins transit is
longer and the UAV arrives later than the solver assumed. The delay then propagates, and a
line may start after its close time: :class:`FlownTour` reports that lateness
(``late_s``, ``max_lateness_s``); nothing is hidden or clipped.

The plan's pieces are labelled ``'transit'`` or ``'sweep'`` (the house label of a coverage
piece, the one :mod:`aheadcover.io.missions` turns the camera on for); the timeline
:attr:`FlownTour.segments` also lists the waits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import InputError, check_positive
from aheadcover.geometry.path import ArcPath
from aheadcover.plans.plan import Plan

__all__ = ["SEGMENT_KINDS", "FlownTour", "TimedSegment", "free_heading_transit", "selective_plan"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Kinds of :class:`TimedSegment`.
SEGMENT_KINDS = ("transit", "sweep", "wait")
#: Tolerance on positions [m] (line direction vs heading, zero-length lines).
_POS_TOL_M = 1e-6
#: Slack in time comparisons [s].
_TIME_TOL_S = 1e-6


@dataclass(frozen=True)
class TimedSegment:
    """One stretch of the flight timeline.

    Attributes
    ----------
    kind : {'transit', 'sweep', 'wait'}
    vertex : int
        Graph vertex the segment leads to (transit, wait) or flies (sweep).
    start_s, end_s : float
        Start and end time [s].
    length_m : float
        Distance flown [m] (0 for a wait).
    """

    kind: str
    vertex: int
    start_s: float
    end_s: float
    length_m: float

    def to_dict(self) -> dict[str, Any]:
        """The segment as plain values, one key per attribute."""
        return {"kind": self.kind, "vertex": self.vertex, "start_s": self.start_s,
                "end_s": self.end_s, "length_m": self.length_m}


@dataclass(frozen=True, eq=False)
class FlownTour:
    """A tour of the selective graph flown as a timed UAV path.

    Attributes
    ----------
    plan : Plan
        The timed path (pieces labelled ``'transit'`` / ``'sweep'``).
    route : (k,) int array
        Graph vertices in order, start first, finish last.
    arrival_s : (k,) array
        Flown arrival time at each route vertex [s] (0 at the start).
    start_s : (k,) array
        Flown service start [s]: ``max(arrival, solver start, open)`` (the finish: arrival).
    solver_start_s : (k,) array
        The service start times the plan was asked to keep [s].
    late_s : (k,) array
        ``max(0, start − close)`` per vertex [s]; at the finish ``max(0, arrival − T_max)``.
    transit_m : (k - 1,) array
        Length of the transit into each vertex after the start [m].
    graph_travel_m : (k - 1,) array
        The graph's travel length for the same legs (``travel_s · V_uav``) [m].
    segments : tuple of TimedSegment
        Transits, waits and sweeps in time order.
    turn_radius_m : float
        Dubins radius used [m].
    """

    plan: Plan
    route: IntArray
    arrival_s: FloatArray
    start_s: FloatArray
    solver_start_s: FloatArray
    late_s: FloatArray
    transit_m: FloatArray
    graph_travel_m: FloatArray
    segments: tuple[TimedSegment, ...]
    turn_radius_m: float

    @property
    def max_lateness_s(self) -> float:
        """Largest lateness over the lines and the finish [s] (0: every window kept)."""
        return float(self.late_s.max()) if self.late_s.size else 0.0

    @property
    def late_vertices(self) -> IntArray:
        """Route vertices served (or, the finish, reached) after their close time."""
        return self.route[self.late_s > _TIME_TOL_S]

    @property
    def finish_time_s(self) -> float:
        """Arrival at the finish [s]."""
        return float(self.arrival_s[-1])

    @property
    def wait_s(self) -> float:
        """Total hover time [s]."""
        return float(sum(s.end_s - s.start_s for s in self.segments if s.kind == "wait"))

    @property
    def extra_transit_m(self) -> float:
        """Flown transit length minus the graph's travel length, summed over the legs [m]."""
        return float(np.sum(self.transit_m - self.graph_travel_m))

    def summary(self) -> dict[str, Any]:
        """Plain values: distance [m], duration, wait and lateness [s], lines flown, late vertices."""
        return {
            "uav_distance_m": self.plan.distance_m,
            "duration_s": self.finish_time_s,
            "wait_s": self.wait_s,
            "sweep_lines_flown": int(self.route.size - 2),
            "lateness_s": self.max_lateness_s,
            "late_vertices": self.late_vertices.tolist(),
            "extra_transit_m": self.extra_transit_m,
            "turn_radius_m": self.turn_radius_m,
        }


def free_heading_transit(point: ArrayLike, pose: ArrayLike, radius_m: float
                         ) -> ArcPath | None:
    """Shortest curvature-bounded path from a point with a free heading to a pose.

    With the start heading free, the shortest Dubins path is a straight segment tangent to
    one of the two turning circles of ``pose`` followed by an arc of that circle (S C),
    whenever the point lies outside the circle; its length is
    ``sqrt(D² − ρ²) + ρ·φ`` with ``D`` the distance to the circle's centre and ``φ`` the
    arc angle from the tangent point to ``pose`` in the direction of motion. The shorter of
    the two circles is taken. Near the pose (or inside both circles) a path that turns
    first can be shorter, so the start heading is also searched numerically (OMPL's lengths
    at 72 headings, then a bounded Brent refinement) and the shorter path is returned.

    Parameters
    ----------
    point : (2,) array_like
        Start position [m]; its heading is free.
    pose : (3,) array_like
        ``(x_m, y_m, heading_rad)`` to reach.
    radius_m : float
        Minimum turning radius ``ρ`` [m].

    Returns
    -------
    ArcPath or None
        ``None`` if ``point`` is ``pose``'s position.
    """
    p = np.asarray(point, dtype=float).reshape(2)
    q = np.asarray(pose, dtype=float).reshape(3)
    rho = check_positive("turn radius", radius_m)
    if float(np.hypot(*(q[:2] - p))) <= _POS_TOL_M:
        return None
    th = float(q[2])
    best: tuple[float, float, float, float] | None = None  # length, h0, straight, turn
    for side in (1.0, -1.0):  # +1: arrive turning left (counter-clockwise), -1: right
        c = q[:2] + side * rho * np.array([-math.sin(th), math.cos(th)])
        dist = float(np.hypot(*(p - c)))
        if dist <= rho * (1 + 1e-9):
            continue
        phi = math.atan2(p[1] - c[1], p[0] - c[0])
        alpha = phi + side * math.acos(rho / dist)  # tangent point's angle on the circle
        tangent = c + rho * np.array([math.cos(alpha), math.sin(alpha)])
        straight = math.sqrt(dist * dist - rho * rho)
        beta = math.atan2(q[1] - c[1], q[0] - c[0])
        turn = math.fmod(side * (beta - alpha), 2 * math.pi) % (2 * math.pi)
        if turn > 2 * math.pi - 1e-12:
            turn = 0.0
        d = tangent - p
        h0 = math.atan2(d[1], d[0]) if straight > 0 else th - side * turn
        length = straight + rho * turn
        if best is None or length < best[0]:
            best = (length, h0, straight, side * turn)
    sc: ArcPath | None = None
    if best is not None:
        _, h0, straight, signed_turn = best
        lengths = [straight, rho * abs(signed_turn)]
        curv = [0.0, math.copysign(1.0 / rho, signed_turn) if signed_turn else 0.0]
        keep = [i for i in range(2) if lengths[i] > 1e-12]
        sc = ArcPath.from_lengths_curvatures([lengths[i] for i in keep],
                                             [curv[i] for i in keep], (p[0], p[1], h0))
    # near the pose a path that turns first (C C, C S C) can be shorter: search the start
    # heading numerically (72 headings, then a bounded Brent step) and keep the shorter
    from scipy.optimize import minimize_scalar

    from aheadcover.kinematics.dubins import dubins_lengths

    def lengths_at(h: FloatArray) -> FloatArray:
        free = np.column_stack([np.full(h.size, p[0]), np.full(h.size, p[1]), h])
        return dubins_lengths(free, np.repeat(q[None, :], h.size, axis=0), rho)

    grid = np.linspace(-np.pi, np.pi, 72, endpoint=False)
    vals = lengths_at(grid)
    k = int(np.argmin(vals))
    h_best, l_best = float(grid[k]), float(vals[k])
    step = 2 * np.pi / grid.size
    res = minimize_scalar(lambda h: float(lengths_at(np.array([h]))[0]),
                          bounds=(h_best - step, h_best + step), method="bounded",
                          options={"xatol": 1e-10})
    if res.fun < l_best:
        h_best, l_best = float(res.x), float(res.fun)
    if sc is not None and sc.total_length <= l_best + 1e-9:
        return sc
    return _dubins((p[0], p[1], h_best), q, rho)


def _dubins(a: ArrayLike, b: ArrayLike, radius_m: float) -> ArcPath | None:
    """The exact Dubins path between two poses (None if they coincide)."""
    from aheadcover.kinematics.dubins import dubins_arcpath

    out: ArcPath | None = dubins_arcpath(np.asarray(a, dtype=float), np.asarray(b, dtype=float),
                                         radius_m)
    return out


def _check_route(graph: Any, route: Sequence[int], start_times: Sequence[float]
                 ) -> tuple[IntArray, FloatArray]:
    r = np.asarray(route, dtype=np.int64).ravel()
    st = np.asarray(start_times, dtype=float).ravel()
    n = graph.n_vertices
    if r.size < 2 or r[0] != 0 or r[-1] != n - 1:
        raise InputError(f"a tour goes from vertex 0 to the finish {n - 1}; got {r.tolist()}")
    inner = r[1:-1]
    if np.any((inner < 1) | (inner > n - 2)):
        raise InputError("tour vertices must be line vertices between the start and finish")
    lines = graph.pair[inner]
    if np.unique(lines).size != lines.size:
        raise InputError("a tour flies each sweep line at most once")
    if st.shape != r.shape:
        raise InputError(f"need one start time per tour vertex ({r.size}), got {st.size}")
    if not np.all(np.isfinite(st)):
        raise InputError("start times must be finite")
    return r, st


def _transit(graph: Any, vtx: int, last: bool, here: FloatArray,
             pose: tuple[float, float, float] | None, rho: float) -> ArcPath | None:
    """The flight from ``here`` (heading ``pose``; None: free) to vertex ``vtx``'s entry.

    To a line: a Dubins path ending on the line's heading (from a free heading at the start).
    To the finish (``last``), whose heading is free: the reversed Dubins path from the finish
    to the flipped pose, or a straight line when the tour flew no line. None: no flight.
    """
    target = np.asarray(graph.entry_m[vtx], dtype=float)
    if last and pose is None:  # empty tour: straight to the finish
        dist = float(np.hypot(*(target - here)))
        return ArcPath.line(here, target) if dist > _POS_TOL_M else None
    if last:
        assert pose is not None  # reversed: from the finish (free) to the flipped pose
        back = free_heading_transit(target, (pose[0], pose[1], pose[2] + math.pi), rho)
        return back.reversed() if back is not None else None
    goal = (float(target[0]), float(target[1]), float(graph.heading_rad[vtx]))
    if pose is None:
        return free_heading_transit(here, goal, rho)
    return _dubins(pose, goal, rho)


def _sweep_line(graph: Any, vtx: int) -> ArcPath | None:
    """Vertex ``vtx``'s sweep line, entry to exit (None if it is a point).

    Raises :class:`InputError` if the entry-to-exit direction disagrees with its heading.
    """
    a = np.asarray(graph.entry_m[vtx], dtype=float)
    d = np.asarray(graph.exit_m[vtx], dtype=float) - a
    h_line = float(graph.heading_rad[vtx])
    length = float(np.hypot(*d))
    if length <= _POS_TOL_M:
        return None
    along = d[0] * math.cos(h_line) + d[1] * math.sin(h_line)
    if abs(along - length) > 1e-6 * max(1.0, length):
        raise InputError(f"vertex {vtx}: line direction disagrees with its heading")
    return ArcPath(np.array([a[0]]), np.array([a[1]]), np.array([h_line]), np.array([0.0]),
                   np.array([length]))


def selective_plan(graph: Any, route_vertices: Sequence[int], start_times: Sequence[float], *,
                   uav_speed_mps: float | None = None, turn_radius_m: float = 1.0) -> FlownTour:
    """Fly a tour of a :class:`~aheadcover.selective.graph.SelectiveGraph` (module docstring).

    Parameters
    ----------
    graph : SelectiveGraph
    route_vertices : sequence of int
        Vertices, ``0`` first and the finish last (an OPTW solution's ``route``).
    start_times : sequence of float
        Service start time the solver chose per route vertex [s] (``Solution.start_times``);
        the UAV never starts a line before it (nor before the line opens).
    uav_speed_mps : float, optional
        Flight speed [m/s]; default the graph's ``V_uav``.
    turn_radius_m : float
        Dubins turning radius of the transits [m] (1 m as the thesis).

    Returns
    -------
    FlownTour

    Raises
    ------
    InputError
        If the tour is not a start-to-finish sequence of distinct lines, or a line's
        entry-to-exit direction disagrees with its heading.
    """
    v = check_positive("UAV speed", uav_speed_mps if uav_speed_mps is not None
                       else graph.uav_speed_mps)
    rho = check_positive("turn radius", turn_radius_m)
    r, solver_st = _check_route(graph, route_vertices, start_times)
    k = r.size
    arrival = np.zeros(k)
    start = np.zeros(k)
    late = np.zeros(k)
    transit_m = np.zeros(k - 1)
    graph_m = graph.travel_s[r[:-1], r[1:]] * graph.uav_speed_mps
    pieces: list[ArcPath] = []
    labels: list[str] = []
    earliest: list[float] = []
    timeline: list[TimedSegment] = []
    t = float(solver_st[0])
    start[0] = arrival[0] = t
    pose: tuple[float, float, float] | None = None  # None: at the start, heading free
    here = np.asarray(graph.entry_m[0], dtype=float)
    for i in range(1, k):
        vtx = int(r[i])
        last = i == k - 1
        seg = _transit(graph, vtx, last, here, pose, rho)
        ln = seg.total_length if seg is not None else 0.0
        transit_m[i - 1] = ln
        if seg is not None:
            pieces.append(seg)
            labels.append("transit")
            earliest.append(t)
            timeline.append(TimedSegment("transit", vtx, t, t + ln / v, ln))
        t += ln / v
        arrival[i] = t
        if last:
            start[i] = t
            late[i] = max(0.0, t - float(graph.t_max_s))
            break
        # ---- wait, then the line
        begin = max(t, float(solver_st[i]), float(graph.open_s[vtx]))
        if begin > t + 1e-12:
            timeline.append(TimedSegment("wait", vtx, t, begin, 0.0))
        start[i] = begin
        late[i] = max(0.0, begin - float(graph.close_s[vtx]))
        line = _sweep_line(graph, vtx)
        if line is not None:
            pieces.append(line)
            labels.append("sweep")
            earliest.append(begin)
        b = np.asarray(graph.exit_m[vtx], dtype=float)
        length = float(np.hypot(*(b - np.asarray(graph.entry_m[vtx], dtype=float))))
        h_line = float(graph.heading_rad[vtx])
        timeline.append(TimedSegment("sweep", vtx, begin, begin + length / v, length))
        t = begin + length / v
        pose = (float(b[0]), float(b[1]), h_line)
        here = b
    if not pieces:
        raise InputError("the tour flies nothing (start and finish coincide and no lines)")
    plan = Plan.from_segments(pieces, labels, v, earliest, planner="selective")
    for arr in (r, arrival, start, solver_st, late, transit_m, graph_m):
        arr.setflags(write=False)
    return FlownTour(plan=plan, route=r, arrival_s=arrival, start_s=start,
                     solver_start_s=solver_st, late_s=late, transit_m=transit_m,
                     graph_travel_m=graph_m, segments=tuple(timeline), turn_radius_m=rho)
