"""Small hand-made worlds and independent (brute-force) checks for the selective tests."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from aheadcover.geometry.route import Route
from aheadcover.selective.environment import Environment


def small_world(with_route: bool = True) -> Environment:
    """1000 × 600 m, a straight route along y = 300 and five buildings near it."""
    obstacles = [
        box(300, 330, 360, 390),
        box(480, 200, 530, 265),
        Polygon([(650, 320), (720, 345), (680, 400)]),
        box(820, 230, 860, 280),
        Polygon([(560, 420), (620, 410), (600, 470), (570, 460)]),
    ]
    route = Route.from_polyline([(50.0, 300.0), (950.0, 300.0)]) if with_route else None
    return Environment((0.0, 0.0, 1000.0, 600.0), tuple(obstacles), (50.0, 300.0),
                       (950.0, 300.0), route=route, name="small")


def bent_world() -> Environment:
    """A route with a corner around one building (exercises curved corridors)."""
    obstacles = [box(380, 180, 470, 260), box(600, 330, 650, 420), box(250, 380, 300, 430)]
    route = Route.from_polyline([(60.0, 300.0), (420.0, 330.0), (900.0, 150.0)],
                                method="fillet", fillet_radius_m=80.0)
    return Environment((0.0, 0.0, 1000.0, 600.0), tuple(obstacles), (60.0, 300.0),
                       (900.0, 150.0), route=route, name="bent")


def line_of_sight(env: Environment, viewpoints: np.ndarray, x: np.ndarray,
                  y: np.ndarray) -> np.ndarray:
    """``(K, n)`` bool: segment from each viewpoint to each point misses every obstacle's
    interior (a direct segment-vs-obstacle test, independent of the visibility polygons)."""
    inner = env.obstacle_union.buffer(-1e-7)
    shapely.prepare(inner)
    out = np.empty((viewpoints.shape[0], x.size), dtype=bool)
    for k, (vx, vy) in enumerate(viewpoints):
        coords = np.empty((x.size, 2, 2))
        coords[:, 0, 0], coords[:, 0, 1] = vx, vy
        coords[:, 1, 0], coords[:, 1, 1] = x, y
        segs = shapely.linestrings(coords)
        out[k] = ~shapely.intersects(segs, inner)
    return out


def footprint_covered(lines: np.ndarray, angles: np.ndarray, f: float, x: np.ndarray,
                      y: np.ndarray, tol_m: float = 1e-6) -> np.ndarray:
    """Points inside some f × f footprint swept along the lines (shapely rectangles, an
    independent construction; no union, which GEOS gets wrong for abutting rectangles)."""
    out = np.zeros(np.asarray(x).shape, dtype=bool)
    for r in footprint_rectangles(lines, angles, f):
        out |= shapely.intersects_xy(r.buffer(tol_m, join_style="mitre"), x, y)
    return out


def footprint_rectangles(lines: np.ndarray, angles: np.ndarray, f: float) -> list[Polygon]:
    """The f × f footprint swept along each line, as a shapely rectangle."""
    rects = []
    for (p, q), th in zip(lines, angles, strict=True):
        u = np.array([math.cos(th), math.sin(th)])
        n = np.array([-u[1], u[0]])
        a = min(float(np.dot(p, u)), float(np.dot(q, u))) - f / 2
        b = max(float(np.dot(p, u)), float(np.dot(q, u))) + f / 2
        c = float(np.dot(p, n))
        rects.append(Polygon([a * u + (c - f / 2) * n, b * u + (c - f / 2) * n,
                              b * u + (c + f / 2) * n, a * u + (c + f / 2) * n]))
    return rects
