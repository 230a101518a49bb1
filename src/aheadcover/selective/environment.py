"""The planar environment of thesis ch. 5.2: a rectangular world with polygonal obstacles.

An :class:`Environment` holds the world rectangle, the obstacles ``O_1 … O_m`` (buildings,
assumed taller than the ground vehicle's line of sight), the start and finish of the ground
vehicle and, optionally, its route. Coordinates are local metres (x east, y north).

Random worlds follow ch. 5.5: 20 to 100 obstacles, start and finish a constant 3000 m apart
(top left to bottom right, as in Fig. 5.4), seeded; obstacles never overlap each other (a
gap is kept so that the visibility polygon's holes are disjoint) and keep clear of the start
and the finish. The thesis does not give obstacle shapes or sizes: buildings are rotated
rectangles with sides drawn uniformly from ``[side_min_m, side_max_m]`` (see
``docs/thesis-notes.md``, chapter 5, for the choice and the graph sizes it gives).

Files are GeoJSON FeatureCollections (RFC 7946 layout, but local metres instead of WGS84):
the world rectangle and each obstacle as ``Polygon`` features, start and finish as ``Point``
features and the route as a ``LineString`` (with the exact route pieces beside it, as
written by :func:`aheadcover.io.routes.route_to_geojson`). Each feature's
``properties["kind"]`` says what it is.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Point, Polygon, box
from shapely.geometry.polygon import orient
from shapely.validation import explain_validity

from aheadcover.errors import FileFormatError, InputError, ParameterError, check_positive
from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import Route
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.inputs import has_bool, parse_json, read_input_text
from aheadcover.io.routes import PIECES_KEY, route_to_geojson

__all__ = [
    "THESIS_START_FINISH_M",
    "WORLD_FORMAT",
    "Environment",
    "WorldError",
    "random_environment",
]

#: Start–finish distance of the thesis's simulations (ch. 5.5) [m].
THESIS_START_FINISH_M = 3000.0
#: ``format`` member of a world GeoJSON document.
WORLD_FORMAT = "aheadcover-world"
_WORLD_VERSION = 1


class WorldError(InputError):
    """An environment is unusable: invalid obstacle, start or finish inside an obstacle, etc."""


FloatArray = NDArray[np.float64]


def _as_point(name: str, value: ArrayLike) -> tuple[float, float]:
    try:
        if has_bool(value):
            raise TypeError("a boolean is not a coordinate")
        p = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise WorldError(f"{name} must be two numbers (x, y) in metres") from None
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise WorldError(f"{name} must be two finite numbers (x, y) in metres, got {value!r}")
    return float(p[0]), float(p[1])


def _as_obstacle(k: int, value: Any) -> Polygon:
    """A valid, counter-clockwise, hole-free obstacle polygon (holes are filled)."""
    if isinstance(value, Polygon):
        poly = value
    else:
        try:
            ring = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise WorldError(f"obstacle {k}: vertices must be numbers") from None
        if ring.ndim != 2 or ring.shape[1] != 2 or ring.shape[0] < 3:
            raise WorldError(f"obstacle {k}: needs at least 3 (x, y) vertices, got shape "
                             f"{ring.shape}")
        if not np.all(np.isfinite(ring)):
            raise WorldError(f"obstacle {k}: vertices contain NaN or infinite values")
        poly = Polygon(ring)
    if poly.is_empty:
        raise WorldError(f"obstacle {k}: polygon is empty")
    if not poly.is_valid:
        raise WorldError(f"obstacle {k}: invalid polygon ({explain_validity(poly)}); "
                         "obstacles must be simple (not self-intersecting)")
    if poly.area <= 0.0:
        raise WorldError(f"obstacle {k}: polygon has zero area")
    # a courtyard enclosed by a building is invisible from outside: fill interior rings
    return orient(Polygon(poly.exterior), sign=1.0)


@dataclass(frozen=True, eq=False)
class Environment:
    """World rectangle, obstacles, start, finish and (optionally) the ground vehicle's route.

    Parameters
    ----------
    bounds_m : (xmin, ymin, xmax, ymax)
        The world rectangle [m].
    obstacles : sequence of shapely Polygon or (K, 2) arrays
        Obstacle outlines [m]. Each must be a simple polygon; interior rings are filled.
        Obstacles may overlap or touch each other (they are united for visibility) and may
        stick out of the world (they are clipped to it).
    start_m, finish_m : (2,) array_like
        Start and finish of the ground vehicle [m]; inside the world, outside every obstacle.
    route : Route, optional
        The ground vehicle's route (e.g. from :func:`aheadcover.routes.rrtstar.plan_route`).
    name : str
        Free-form label.
    seed : int, optional
        Seed the world was generated with (kept in files for provenance).

    Raises
    ------
    WorldError
        On a degenerate world rectangle, an invalid obstacle, or a start/finish outside the
        world or inside an obstacle.
    """

    bounds_m: tuple[float, float, float, float]
    obstacles: tuple[Polygon, ...]
    start_m: tuple[float, float]
    finish_m: tuple[float, float]
    route: Route | None = None
    name: str = ""
    seed: int | None = None
    _union: Any = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        setv = object.__setattr__
        try:
            b = tuple(float(v) for v in self.bounds_m)
        except (TypeError, ValueError):
            raise WorldError("bounds_m must be four numbers (xmin, ymin, xmax, ymax)") from None
        if len(b) != 4 or not all(math.isfinite(v) for v in b) or b[2] <= b[0] or b[3] <= b[1]:
            raise WorldError(f"bounds_m must be (xmin, ymin, xmax, ymax) with xmin < xmax and "
                             f"ymin < ymax, got {self.bounds_m!r}")
        setv(self, "bounds_m", b)
        obs = tuple(_as_obstacle(k, o) for k, o in enumerate(self.obstacles))
        setv(self, "obstacles", obs)
        setv(self, "start_m", _as_point("start", self.start_m))
        setv(self, "finish_m", _as_point("finish", self.finish_m))
        if self.route is not None and not isinstance(self.route, Route):
            raise WorldError("route must be a Route")
        world = box(*b)
        union = shapely.union_all(obs) if obs else shapely.Polygon()
        union = union.intersection(world)
        shapely.prepare(union)
        setv(self, "_union", union)
        for nm, p in (("start", self.start_m), ("finish", self.finish_m)):
            pt = Point(p)
            if not world.contains(pt):
                raise WorldError(f"{nm} {p} is outside the world {b}")
            if union.intersects(pt):
                k = next(i for i, o in enumerate(obs) if o.intersects(pt))
                raise WorldError(f"{nm} {p} lies inside (or on) obstacle {k}")

    # ------------------------------------------------------------------ queries
    @property
    def n_obstacles(self) -> int:
        """Number of obstacles."""
        return len(self.obstacles)

    @property
    def world(self) -> Polygon:
        """The world rectangle as a polygon."""
        return box(*self.bounds_m)

    @property
    def obstacle_union(self) -> Any:
        """Union of the obstacles clipped to the world (prepared shapely geometry)."""
        return self._union

    @property
    def start_finish_distance_m(self) -> float:
        """Straight-line distance from the start to the finish [m]."""
        return float(math.dist(self.start_m, self.finish_m))

    def free_space(self) -> Polygon:
        """The free space: the connected part of world minus obstacles that holds the start.

        Exterior counter-clockwise, holes clockwise (the orientation CGAL needs).
        """
        free = self.world.difference(self._union)
        if free.geom_type == "MultiPolygon":
            start = Point(self.start_m)
            parts = [g for g in free.geoms if g.intersects(start)]
            free = parts[0] if parts else max(free.geoms, key=lambda g: g.area)
        return orient(free, sign=1.0)

    def with_route(self, route: Route | None) -> Environment:
        """A copy of this environment with ``route`` attached."""
        return replace(self, route=route)

    def obstacle_arrays(self) -> list[FloatArray]:
        """Exterior vertices of each obstacle, ``(K, 2)`` arrays without the closing vertex."""
        return [np.asarray(o.exterior.coords, dtype=float)[:-1] for o in self.obstacles]

    # ------------------------------------------------------------------ GeoJSON
    def to_geojson(self) -> dict[str, Any]:
        """The environment as a GeoJSON FeatureCollection in local metres."""
        feats: list[dict[str, Any]] = [_feature("boundary", shapely.geometry.mapping(self.world))]
        for k, o in enumerate(self.obstacles):
            feats.append(_feature("obstacle", shapely.geometry.mapping(o), id=k))
        feats.append(_feature("start", {"type": "Point", "coordinates": list(self.start_m)}))
        feats.append(_feature("finish", {"type": "Point", "coordinates": list(self.finish_m)}))
        if self.route is not None:
            rf = route_to_geojson(self.route, spacing_m=1.0)
            rf["properties"]["kind"] = "route"
            feats.append(rf)
        doc: dict[str, Any] = {
            "type": "FeatureCollection",
            "aheadcover": {"format": WORLD_FORMAT, "version": _WORLD_VERSION,
                           "crs": "local metres (x east, y north)", "name": self.name,
                           "seed": self.seed},
            "features": feats,
        }
        plain: dict[str, Any] = _plain(doc)
        return plain

    def save(self, path: str | Path) -> None:
        """Write the environment as GeoJSON (atomically)."""
        write_text_atomic(path, json.dumps(self.to_geojson()))

    @classmethod
    def from_geojson(cls, doc: Any, source: str = "<geojson>") -> Environment:
        """Read an environment from a GeoJSON FeatureCollection (see the module docstring).

        Raises
        ------
        FileFormatError
            If the document is not a FeatureCollection of the expected features.
        WorldError
            If the world it describes is invalid (e.g. a self-intersecting obstacle).
        """
        if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
            raise FileFormatError(f"{source}: not a GeoJSON FeatureCollection")
        feats = doc.get("features")
        if not isinstance(feats, list):
            raise FileFormatError(f"{source}: 'features' must be a list")
        raw_meta = doc.get("aheadcover")
        meta: dict[str, Any] = raw_meta if isinstance(raw_meta, dict) else {}
        boundary: list[Any] = []
        obstacles: list[Any] = []
        start: list[Any] = []
        finish: list[Any] = []
        route_feat: list[dict[str, Any]] = []
        for k, f in enumerate(feats):
            if not isinstance(f, dict) or not isinstance(f.get("geometry"), dict):
                raise FileFormatError(f"{source}: feature {k} has no geometry")
            raw_props = f.get("properties")
            props: dict[str, Any] = raw_props if isinstance(raw_props, dict) else {}
            kind = props.get("kind")
            geom = f["geometry"]
            gtype = geom.get("type")
            coords = geom.get("coordinates")
            if kind is None:  # plain GeoJSON: polygons are obstacles, a line is the route
                kind = {"Polygon": "obstacle", "LineString": "route"}.get(str(gtype))
            expected = {"boundary": "Polygon", "obstacle": "Polygon", "start": "Point",
                        "finish": "Point", "route": "LineString"}
            if not isinstance(kind, str) or kind not in expected:
                raise FileFormatError(f"{source}: feature {k} has unknown kind {kind!r} "
                                      f"(geometry {gtype!r})")
            if gtype != expected[kind]:
                raise FileFormatError(f"{source}: feature {k} ({kind}) must be a "
                                      f"{expected[kind]}, got {gtype!r}")
            if kind in ("boundary", "obstacle"):
                ring = _ring(coords, f"{source}: feature {k} ({kind})")
                (boundary if kind == "boundary" else obstacles).append(ring)
            elif kind in ("start", "finish"):
                pt = _coords(coords, f"{source}: feature {k} ({kind})")
                if pt.shape != (2,) and pt.shape != (3,):
                    raise FileFormatError(f"{source}: feature {k} ({kind}) needs [x, y]")
                (start if kind == "start" else finish).append(pt[:2])
            else:
                route_feat.append(f)
        for nm, lst in (("boundary", boundary), ("start", start), ("finish", finish)):
            if len(lst) != 1:
                raise FileFormatError(f"{source}: expected exactly one {nm} feature, "
                                      f"found {len(lst)}")
        if len(route_feat) > 1:
            raise FileFormatError(f"{source}: more than one route LineString")
        ring = boundary[0]
        bounds = (float(ring[:, 0].min()), float(ring[:, 1].min()),
                  float(ring[:, 0].max()), float(ring[:, 1].max()))
        route = _route_from_feature(route_feat[0], source) if route_feat else None
        seed = meta.get("seed")
        return cls(bounds, tuple(obstacles), tuple(start[0]), tuple(finish[0]), route=route,
                   name=str(meta.get("name", "") or ""),
                   seed=int(seed) if isinstance(seed, int) else None)

    @classmethod
    def load(cls, path: str | Path) -> Environment:
        """Read an environment written by :meth:`save` (or any GeoJSON of that layout)."""
        p = Path(path)
        text = read_input_text(p, "world")
        try:
            doc = parse_json(text, str(p))
        except json.JSONDecodeError as exc:
            raise FileFormatError(f"{p}: invalid JSON ({exc.msg} at line {exc.lineno})") from None
        return cls.from_geojson(doc, source=str(p))


def _feature(kind: str, geometry: dict[str, Any], **props: Any) -> dict[str, Any]:
    return {"type": "Feature", "properties": {"kind": kind, **props}, "geometry": geometry}


def _plain(obj: Any) -> Any:
    """Tuples → lists, numpy scalars → Python numbers (JSON-ready)."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _coords(value: Any, where: str) -> FloatArray:
    try:
        if has_bool(value):
            raise TypeError("a boolean is not a coordinate")
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise FileFormatError(f"{where}: coordinates must be numbers") from None
    if not np.all(np.isfinite(arr)):
        raise FileFormatError(f"{where}: coordinates contain NaN or infinite values")
    return arr


def _ring(value: Any, where: str) -> FloatArray:
    """The exterior ring of a GeoJSON Polygon as an ``(K, 2)`` array (closing vertex dropped)."""
    if not isinstance(value, list) or not value:
        raise FileFormatError(f"{where}: Polygon coordinates must be a list of rings")
    ring = _coords(value[0], where)
    if ring.ndim != 2 or ring.shape[1] not in (2, 3) or ring.shape[0] < 3:
        raise FileFormatError(f"{where}: a ring needs at least 3 [x, y] positions")
    ring = ring[:, :2]
    if ring.shape[0] > 3 and np.array_equal(ring[0], ring[-1]):
        ring = ring[:-1]
    return ring


def _route_from_feature(feat: dict[str, Any], source: str) -> Route:
    props = feat.get("properties") or {}
    pieces = props.get(PIECES_KEY)
    try:
        if pieces is not None:
            arr = np.asarray(pieces, dtype=float)
            if arr.ndim != 2 or arr.shape[1] != 5:
                raise FileFormatError(f"{source}: route {PIECES_KEY} must be rows of 5 numbers")
            return Route(ArcPath(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4]))
        pts = _coords(feat["geometry"].get("coordinates"), f"{source}: route")
        if pts.ndim != 2:
            raise FileFormatError(f"{source}: route LineString needs [x, y] positions")
        return Route.from_polyline(pts[:, :2])
    except FileFormatError:
        raise
    except (InputError, ValueError, TypeError) as exc:
        raise FileFormatError(f"{source}: unusable route: {exc}") from None


# ---------------------------------------------------------------------- random worlds
def random_environment(
    n_obstacles: int,
    seed: int,
    *,
    start_finish_m: float = THESIS_START_FINISH_M,
    margin_m: float = 250.0,
    side_min_m: float = 50.0,
    side_max_m: float = 220.0,
    gap_m: float = 10.0,
    keepout_m: float = 60.0,
    min_passage_m: float = 25.0,
    max_attempts: int = 200,
) -> Environment:
    """A random world as in ch. 5.5 (Fig. 5.4): start top left, finish bottom right.

    The world is a square of side ``start_finish_m / √2 + 2·margin_m``; the start and finish
    sit ``margin_m`` in from opposite corners, ``start_finish_m`` apart. Obstacles are
    rectangles of sides uniform in ``[side_min_m, side_max_m]`` with uniform centre and
    heading, placed by rejection: each lies inside the world, at least ``gap_m`` from every
    other obstacle and at least ``keepout_m`` from the start and the finish, and an obstacle
    is rejected if, with every obstacle grown by ``min_passage_m / 2``, it would cut the
    start off from the finish (so a vehicle needing a passage of ``min_passage_m`` can always
    get through; the RRT* default clearance of 10 m needs more than 20 m).

    Parameters
    ----------
    n_obstacles : int
        Number of obstacles m (the thesis uses 20 to 100), >= 0.
    seed : int
        Seed of the NumPy generator; the same seed gives the same world.
    start_finish_m, margin_m, side_min_m, side_max_m, gap_m, keepout_m, min_passage_m : float
        Distances [m] as described above.
    max_attempts : int
        Placement attempts per obstacle before giving up.

    Raises
    ------
    ParameterError
        On non-positive sizes or when the obstacles do not fit.

    Examples
    --------
    >>> env = random_environment(20, seed=1)
    >>> env.n_obstacles, round(env.start_finish_distance_m, 6)
    (20, 3000.0)
    >>> random_environment(0, seed=1).n_obstacles
    0
    """
    if isinstance(n_obstacles, bool) or not isinstance(n_obstacles, int | np.integer):
        raise ParameterError(f"number of obstacles must be an integer, got {n_obstacles!r}")
    if n_obstacles < 0:
        raise ParameterError(f"number of obstacles must be >= 0, got {n_obstacles}")
    dist = check_positive("start_finish_m", start_finish_m)
    margin = check_positive("margin_m", margin_m)
    lo = check_positive("side_min_m", side_min_m)
    hi = check_positive("side_max_m", side_max_m)
    if hi < lo:
        raise ParameterError(f"side_max_m ({hi}) must be >= side_min_m ({lo})")
    gap = float(gap_m)
    if not (gap >= 0 and math.isfinite(gap)):
        raise ParameterError(f"gap_m must be >= 0, got {gap_m!r}")
    keep = check_positive("keepout_m", keepout_m)
    side = dist / math.sqrt(2.0) + 2.0 * margin
    start = (margin, side - margin)
    finish = (side - margin, margin)
    rng = np.random.default_rng(seed)
    world = box(0.0, 0.0, side, side)
    keep_zone = shapely.union_all([Point(start).buffer(keep), Point(finish).buffer(keep)])
    half_pass = 0.5 * check_positive("min_passage_m", min_passage_m)
    boundary_zone = world.exterior.buffer(half_pass)
    placed: list[Polygon] = []
    grown_pass: list[Polygon] = []
    for k in range(n_obstacles):
        for _ in range(max_attempts):
            cx, cy = rng.uniform(0.0, side, size=2)
            a, b = rng.uniform(lo, hi, size=2)
            th = rng.uniform(0.0, math.pi)
            poly = _rectangle(cx, cy, a, b, th)
            if not world.contains(poly) or poly.intersects(keep_zone):
                continue
            grown = poly.buffer(gap, join_style="mitre") if gap > 0 else poly
            if any(grown.intersects(q) for q in placed):
                continue
            # an obstacle can only cut the start off the finish if its grown outline
            # touches another grown obstacle or the world's edge
            gp = poly.buffer(half_pass, quad_segs=4)
            if (gp.intersects(boundary_zone) or any(gp.intersects(q) for q in grown_pass)) \
                    and not _connected(world, [*grown_pass, gp], start, finish):
                continue
            placed.append(poly)
            grown_pass.append(gp)
            break
        else:
            raise ParameterError(f"could not place obstacle {k + 1} of {n_obstacles} after "
                                 f"{max_attempts} attempts; use fewer or smaller obstacles")
    return Environment((0.0, 0.0, side, side), tuple(placed), start, finish,
                       name=f"random-{n_obstacles}-seed{seed}", seed=int(seed))


def _connected(world: Polygon, blocks: list[Polygon], a: tuple[float, float],
               b: tuple[float, float]) -> bool:
    """Whether ``a`` and ``b`` lie in one component of ``world`` minus ``blocks``."""
    free = world.difference(shapely.union_all(blocks))
    pa, pb = Point(a), Point(b)
    parts = list(free.geoms) if hasattr(free, "geoms") else [free]
    return any(g.intersects(pa) and g.intersects(pb) for g in parts)


def _rectangle(cx: float, cy: float, a: float, b: float, theta: float) -> Polygon:
    c, s = math.cos(theta), math.sin(theta)
    local = np.array([[-a, -b], [a, -b], [a, b], [-a, b]]) * 0.5
    rot = np.array([[c, -s], [s, c]])
    pts = local @ rot.T + np.array([cx, cy])
    return orient(Polygon(pts), sign=1.0)


def obstacles_from_arrays(arrays: Sequence[ArrayLike]) -> tuple[Polygon, ...]:
    """Validated obstacle polygons from ``(K, 2)`` vertex arrays [m]."""
    return tuple(_as_obstacle(k, a) for k, a in enumerate(arrays))
