"""Visibility polygons V(t) of the ground vehicle along its route (thesis ch. 5.2, Fig. 5.2).

``V(t)`` is the set of points visible from ``P(t)``: the exact visibility polygon of the
viewpoint in the free space (the world rectangle with the obstacles as holes), computed by
CGAL through pyvispoly. The route is sampled every ``step_m`` of arc length; the sample at
arc length ``s`` is the ground vehicle's position at time ``t = s / v_gv``.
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

from aheadcover.errors import check_positive
from aheadcover.geometry.route import Route
from aheadcover.selective.environment import Environment, WorldError

__all__ = ["VisibilitySamples", "VisibilitySolver", "corridor_region", "sample_arc_lengths",
           "sample_visibility"]

FloatArray = NDArray[np.float64]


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


class VisibilitySolver:
    """Exact visibility polygons in an environment's free space (CGAL via pyvispoly).

    Parameters
    ----------
    env : Environment
        The world; the free space is the part of the world rectangle outside the obstacles
        that holds the start (outer boundary counter-clockwise, holes clockwise).
    region : shapely Polygon, optional
        A **convex** region holding every viewpoint and every point that will be queried
        (e.g. the convex hull of the corridor). The free space is clipped to it: a segment
        between two points of a convex region stays inside it, so obstacles outside cannot
        block it and visibility inside the region is unchanged, while CGAL has fewer holes
        to process.
    """

    def __init__(self, env: Environment, region: Polygon | None = None) -> None:
        from pyvispoly import Point, PolygonWithHoles, VisibilityPolygonCalculator
        from pyvispoly import Polygon as VPolygon

        self._Point = Point
        if region is None:
            free = env.free_space()
        else:
            free = env.world.intersection(region.convex_hull).difference(env.obstacle_union)
            if free.geom_type != "Polygon":
                parts = [g for g in getattr(free, "geoms", []) if g.geom_type == "Polygon"]
                if not parts:
                    raise WorldError("the visibility region holds no free space")
                free = max(parts, key=lambda g: g.area)
            free = orient(free, sign=1.0)
        self.free_space = free

        def ring(coords: Any) -> Any:
            pts = np.asarray(coords, dtype=float)[:-1]
            return VPolygon([Point(float(x), float(y)) for x, y in pts])

        outer = ring(free.exterior.coords)
        holes = [ring(h.coords) for h in free.interiors]
        try:
            self._calc = VisibilityPolygonCalculator(PolygonWithHoles(outer, holes))
        except RuntimeError as exc:
            raise WorldError(f"cannot build the visibility structure of the free space: "
                             f"{exc}") from None

    def polygon(self, x_m: float, y_m: float) -> Polygon:
        """The visibility polygon of the viewpoint ``(x_m, y_m)`` as a shapely Polygon.

        Raises
        ------
        WorldError
            If the viewpoint is not in the free space (inside an obstacle or outside).
        """
        try:
            vp = self._calc.compute_visibility_polygon(self._Point(float(x_m), float(y_m)))
        except RuntimeError as exc:
            raise WorldError(f"viewpoint ({x_m:.3f}, {y_m:.3f}) is not in the free space "
                             f"({exc})") from None
        pts = [(float(p.x()), float(p.y())) for p in vp.boundary()]
        return Polygon(pts)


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
                      width_m: float | None = None) -> VisibilitySamples:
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
    solver = VisibilitySolver(env, region)
    polys = tuple(solver.polygon(x, y) for x, y in pos)
    for a in (s, pos):
        a.setflags(write=False)
    t = s / v
    t.setflags(write=False)
    return VisibilitySamples(s_m=s, t_s=t, positions_m=pos, polygons=polys, step_m=float(step_m))
