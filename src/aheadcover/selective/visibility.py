"""Visibility polygons V(t) of the ground vehicle along its route (thesis ch. 5.2, Fig. 5.2).

``V(t)`` is the set of points visible from ``P(t)``: the exact visibility polygon of the
viewpoint in the free space (the world rectangle with the obstacles as holes), computed by
this module's exact rotational sweep or, optionally, by CGAL through pyvispoly. The route is
sampled every ``step_m`` of arc length; the sample at arc length ``s`` is the ground
vehicle's position at time ``t = s / v_gv``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from aheadcover.errors import ParameterError, check_positive
from aheadcover.geometry.route import Route
from aheadcover.selective.environment import Environment, WorldError

__all__ = ["BACKENDS", "VisibilitySamples", "VisibilitySolver", "corridor_region",
           "sample_arc_lengths", "sample_visibility", "visibility_polygon"]

FloatArray = NDArray[np.float64]

try:  # pragma: no cover - exercised by whichever environment runs the tests
    import numba

    _jit: Any = numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy")
except ImportError:  # pragma: no cover

    def _jit(fn: Any) -> Any:
        return fn


def sample_arc_lengths(length_m: float, step_m: float) -> FloatArray:
    """Arc lengths ``0, step, 2·step, …`` and the end ``length_m`` [m].

    The samples of ``step / 2`` contain those of ``step`` (nested), so refining the step can
    only add views.

    Examples
    --------
    >>> sample_arc_lengths(10.0, 4.0).tolist()
    [0.0, 4.0, 8.0, 10.0]
    >>> sample_arc_lengths(8.0, 4.0).tolist()
    [0.0, 4.0, 8.0]
    """
    length = float(length_m)
    step = check_positive("visibility step", step_m)
    k = math.floor(length / step + 1e-9)
    s = np.arange(k + 1, dtype=float) * step
    if length - s[-1] > 1e-9 * max(1.0, length):
        s = np.append(s, length)
    return s


#: Visibility backends: the built-in exact rotational sweep (default, no extra dependency) and
#: CGAL's through pyvispoly (the optional ``cgal`` extra; GPL through CGAL, Linux wheels only).
BACKENDS = ("builtin", "cgal")


def _free_space(env: Environment, region: Polygon | None) -> Polygon:
    """The free space, clipped to the convex ``region`` (largest part), oriented CCW/CW."""
    if region is None:
        return env.free_space()
    free = env.world.intersection(region.convex_hull).difference(env.obstacle_union)
    if free.geom_type != "Polygon":
        parts = [g for g in getattr(free, "geoms", []) if g.geom_type == "Polygon"]
        if not parts:
            raise WorldError("the visibility region holds no free space")
        free = max(parts, key=lambda g: g.area)
    return orient(free, sign=1.0)


class VisibilitySolver:
    """Exact visibility polygons in an environment's free space.

    Parameters
    ----------
    env : Environment
        The world; the free space is the part of the world rectangle outside the obstacles
        that holds the start (outer boundary counter-clockwise, holes clockwise).
    region : shapely Polygon, optional
        A **convex** region holding every viewpoint and every point that will be queried
        (e.g. the convex hull of the corridor). The free space is clipped to it: a segment
        between two points of a convex region stays inside it, so obstacles outside cannot
        block it and visibility inside the region is unchanged, while the solver has fewer
        holes to process.
    backend : {"builtin", "cgal"}
        ``"builtin"`` (default): this module's exact rotational sweep (:func:`visibility_polygon`,
        compiled with numba). ``"cgal"``: CGAL's triangular-expansion visibility through
        pyvispoly (``pip install 'aheadcover[cgal]'``; GPL; Linux wheels only). The two agree
        point by point up to floating-point rounding at the boundary
        (``tests/selective/test_visibility.py``).
    """

    def __init__(self, env: Environment, region: Polygon | None = None,
                 backend: str = "builtin") -> None:
        if backend not in BACKENDS:
            raise ParameterError(f"unknown visibility backend {backend!r}; use one of "
                                 + ", ".join(BACKENDS))
        self.backend = backend
        self.free_space = _free_space(env, region)
        if backend == "cgal":
            self._calc = _cgal_calculator(self.free_space)
        else:
            self._rings = _rings(self.free_space)
            shapely.prepare(self.free_space)

    def polygon(self, x_m: float, y_m: float) -> Polygon:
        """The visibility polygon of the viewpoint ``(x_m, y_m)`` as a shapely Polygon.

        Raises
        ------
        WorldError
            If the viewpoint is not in the free space (inside an obstacle or outside).
        """
        x, y = float(x_m), float(y_m)
        if self.backend == "cgal":
            return _cgal_polygon(self._calc, x, y)
        if not self.free_space.contains(shapely.Point(x, y)):
            raise WorldError(f"viewpoint ({x:.3f}, {y:.3f}) is not in the free space")
        return Polygon(_sweep(x, y, *self._rings))


def visibility_polygon(free_space: Polygon, x_m: float, y_m: float) -> Polygon:
    """Exact visibility polygon of ``(x_m, y_m)`` in ``free_space`` (a polygon with holes).

    The set of points ``q`` whose segment to the viewpoint stays in the closed free space,
    computed by a rotational sweep over the boundary's vertices: for the ray towards each
    vertex, the first boundary crossing just clockwise and just counter-clockwise of it
    (points on the ray counted on one side, then on the other: the limits on both sides of a
    vertex that casts a shadow). Between two consecutive vertex directions the nearest edge
    is the same one, so the visibility polygon is those limit points in angular order.
    O(n·m) for n vertices and m edges, compiled with numba.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> free = box(0, 0, 10, 10).difference(box(4, 4, 6, 6))
    >>> round(visibility_polygon(free, 5.0, 1.0).area, 6)  # 96 m² free, 20 m² in the shadow
    76.0
    """
    poly = orient(free_space, sign=1.0)
    if not poly.contains(shapely.Point(float(x_m), float(y_m))):
        raise WorldError(f"viewpoint ({float(x_m):.3f}, {float(y_m):.3f}) is not in the free space")
    return Polygon(_sweep(float(x_m), float(y_m), *_rings(poly)))


def _rings(free: Polygon) -> tuple[FloatArray, FloatArray, NDArray[np.int64], NDArray[np.int64]]:
    """Vertex coordinates and edge endpoint indices of every ring of ``free``."""
    xs, ys, ea, eb = [], [], [], []
    n0 = 0
    for ring in (free.exterior, *free.interiors):
        pts = np.asarray(ring.coords, dtype=float)[:-1]
        k = pts.shape[0]
        xs.append(pts[:, 0])
        ys.append(pts[:, 1])
        idx = np.arange(n0, n0 + k, dtype=np.int64)
        ea.append(idx)
        eb.append(np.roll(idx, -1))
        n0 += k
    return (np.concatenate(xs), np.concatenate(ys), np.concatenate(ea), np.concatenate(eb))


@_jit
def _first_crossings(px: float, py: float, vx: FloatArray, vy: FloatArray,
                     ea: NDArray[np.int64], eb: NDArray[np.int64]) -> tuple[FloatArray, FloatArray]:
    """Along the ray from p to each vertex, the first boundary crossing: ``(cw, ccw)``.

    In units of the distance to that vertex: ``(cw, ccw)`` with points on the ray counted as
    lying counter-clockwise of it (the ray nudged clockwise), then as clockwise (nudged CCW).

    An edge crosses the nudged ray when its endpoints lie on different sides of it; a vertex
    only touched by the boundary (both edges on one side) blocks neither limit on that side.
    """
    n = vx.shape[0]
    m = ea.shape[0]
    cw = np.empty(n)
    ccw = np.empty(n)
    rel = 1e-12  # |cross| below rel·|d|·|q - p| counts as on the ray (rounding of collinearity)
    for i in range(n):
        dx = vx[i] - px
        dy = vy[i] - py
        dn = math.sqrt(dx * dx + dy * dy)
        best_cw = np.inf
        best_ccw = np.inf
        for j in range(m):
            ax = vx[ea[j]] - px
            ay = vy[ea[j]] - py
            bx = vx[eb[j]] - px
            by = vy[eb[j]] - py
            ca = dx * ay - dy * ax
            cb = dx * by - dy * bx
            if abs(ca) <= rel * dn * math.sqrt(ax * ax + ay * ay):
                ca = 0.0
            if abs(cb) <= rel * dn * math.sqrt(bx * bx + by * by):
                cb = 0.0
            x_cw = (ca >= 0.0) != (cb >= 0.0)
            x_ccw = (ca > 0.0) != (cb > 0.0)
            if not (x_cw or x_ccw):
                continue
            ex = bx - ax
            ey = by - ay
            den = dx * ey - dy * ex
            if den == 0.0:
                continue
            t = (ax * ey - ay * ex) / den
            if t <= 1e-12:
                continue
            if x_cw and t < best_cw:
                best_cw = t
            if x_ccw and t < best_ccw:
                best_ccw = t
        cw[i] = best_cw
        ccw[i] = best_ccw
    return cw, ccw


def _sweep(px: float, py: float, vx: FloatArray, vy: FloatArray, ea: NDArray[np.int64],
           eb: NDArray[np.int64]) -> FloatArray:
    """Vertices (counter-clockwise) of the visibility polygon of ``(px, py)``."""
    cw, ccw = _first_crossings(px, py, vx, vy, ea, eb)
    if not (np.isfinite(cw).all() and np.isfinite(ccw).all()):
        raise WorldError(f"viewpoint ({px:.3f}, {py:.3f}) is not enclosed by the free space")
    dx, dy = vx - px, vy - py
    dist = np.hypot(dx, dy)
    visible = np.maximum(cw, ccw) >= 1.0 - 1e-9  # rays to hidden vertices add no corner
    dx, dy, dist, cw, ccw = dx[visible], dy[visible], dist[visible], cw[visible], ccw[visible]
    order = np.argsort(np.arctan2(dy, dx), kind="stable")
    ux, uy = dx[order] / dist[order], dy[order] / dist[order]
    r_cw, r_ccw = (cw * dist)[order], (ccw * dist)[order]
    # vertices in one direction (collinear with the viewpoint) give one pair of limits
    same = (np.abs(ux[1:] * uy[:-1] - uy[1:] * ux[:-1]) <= 1e-12) & (ux[1:] * ux[:-1]
                                                                     + uy[1:] * uy[:-1] > 0)
    first = np.concatenate(([True], ~same))
    ux, uy, r_cw, r_ccw = ux[first], uy[first], r_cw[first], r_ccw[first]
    r = np.stack([r_cw, r_ccw], axis=1)
    pts = np.stack([px + ux[:, None] * r, py + uy[:, None] * r], axis=-1).reshape(-1, 2)
    scale = 1e-9 * max(1.0, float(np.abs(pts).max()))
    keep = np.ones(pts.shape[0], dtype=bool)
    keep[1:] = np.hypot(*(pts[1:] - pts[:-1]).T) > scale
    if keep.sum() > 1 and np.hypot(*(pts[-1] - pts[0])) <= scale:
        keep[-1] = False  # the last limit closes onto the first
    return pts[keep]


def _cgal_calculator(free: Polygon) -> Any:
    try:
        from pyvispoly import Point, PolygonWithHoles, VisibilityPolygonCalculator
        from pyvispoly import Polygon as VPolygon
    except ImportError:
        raise ParameterError("the 'cgal' visibility backend needs pyvispoly: "
                             "pip install 'aheadcover[cgal]' (Linux)") from None

    def ring(coords: Any) -> Any:
        pts = np.asarray(coords, dtype=float)[:-1]
        return VPolygon([Point(float(x), float(y)) for x, y in pts])

    outer = ring(free.exterior.coords)
    holes = [ring(h.coords) for h in free.interiors]
    try:
        return VisibilityPolygonCalculator(PolygonWithHoles(outer, holes))
    except RuntimeError as exc:
        raise WorldError(f"cannot build the visibility structure of the free space: "
                         f"{exc}") from None


def _cgal_polygon(calc: Any, x: float, y: float) -> Polygon:
    from pyvispoly import Point

    try:
        vp = calc.compute_visibility_polygon(Point(x, y))
    except RuntimeError as exc:
        raise WorldError(f"viewpoint ({x:.3f}, {y:.3f}) is not in the free space "
                         f"({exc})") from None
    return Polygon([(float(p.x()), float(p.y())) for p in vp.boundary()])


@dataclass(frozen=True, eq=False)
class VisibilitySamples:
    """The ground vehicle's views along its route.

    Attributes
    ----------
    s_m : (K,) array
        Arc length of each viewpoint [m], increasing.
    t_s : (K,) array
        Time the ground vehicle is there, ``s / v_gv`` [s].
    positions_m : (K, 2) array
        Viewpoints ``P(t)`` [m].
    polygons : tuple of shapely Polygon
        ``V(t)`` of each viewpoint.
    step_m : float
        Sampling step along the route [m].
    """

    s_m: FloatArray
    t_s: FloatArray
    positions_m: FloatArray
    polygons: tuple[Polygon, ...]
    step_m: float

    @property
    def n_samples(self) -> int:
        """Number of viewpoints ``K``."""
        return int(self.s_m.size)


def corridor_region(route: Route, width_m: float, margin_m: float = 1.0) -> Polygon:
    """A convex polygon holding every point within ``width_m / 2`` of the route.

    The convex hull of the route sampled every 1 m, grown by ``w/2 + margin_m``. The hull's
    chords cut a curve's outer side by at most the sagitta ``1 / (8 R)`` m (2.5 mm at
    R = 50 m); the buffer's chords lose ``(w/2)(1 − cos(π/64))`` (0.12 m at w = 200 m); the
    margin covers both.
    """
    hw = 0.5 * check_positive("width_m", width_m) + float(margin_m)
    hull = shapely.MultiPoint(route.sample(1.0)).convex_hull
    return hull.buffer(hw, quad_segs=16)


def sample_visibility(env: Environment, route: Route, step_m: float, gv_speed_mps: float,
                      width_m: float | None = None, backend: str = "builtin") -> VisibilitySamples:
    """Visibility polygons from the route every ``step_m`` of arc length.

    Parameters
    ----------
    env : Environment
        The world.
    route : Route
        The ground vehicle's route ``P``.
    step_m : float
        Sampling step [m] (a time step of ``step_m / gv_speed_mps`` seconds).
    gv_speed_mps : float
        Ground vehicle speed ``V_gv`` [m/s].
    width_m : float, optional
        Corridor width ``w`` [m]. When given, visibility is computed only inside the convex
        hull of the corridor (the route grown by ``w/2`` plus 1 m): exact for every point
        of that hull (:func:`corridor_region`), and faster. The polygons then stop there.
    backend : {"builtin", "cgal"}
        Visibility solver (:class:`VisibilitySolver`).

    Returns
    -------
    VisibilitySamples

    Raises
    ------
    WorldError
        If a sampled route point lies inside an obstacle.
    """
    v = check_positive("gv_speed_mps", gv_speed_mps)
    s = sample_arc_lengths(route.length_m, step_m)
    pos = np.asarray(route.position(s), dtype=float).reshape(-1, 2)
    region = None if width_m is None else corridor_region(route, width_m)
    solver = VisibilitySolver(env, region, backend)
    polys = tuple(solver.polygon(x, y) for x, y in pos)
    for a in (s, pos):
        a.setflags(write=False)
    t = s / v
    t.setflags(write=False)
    return VisibilitySamples(s_m=s, t_s=t, positions_m=pos, polygons=polys, step_m=float(step_m))
