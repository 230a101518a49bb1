"""WGS84 in and out: a local East-North-Up frame and geodetic route/world files.

aheadcover plans in local metres (``x`` east, ``y`` north). Routes and worlds
drawn on a map come in WGS84 longitude/latitude; :class:`LocalFrame` projects
them to the ENU tangent frame at an origin (the first route point, or one the
user gives) and back, with :mod:`pymap3d` (WGS84 ellipsoid, vectorised).

Horizontal points live on the ellipsoid-height surface ``h = alt0_m`` of the
origin, not on the tangent plane: a point 20 km from the origin lies about
31 m below the plane, and dropping that ``u`` would move it by ~10 cm on the
way back. :meth:`LocalFrame.xy_to_lonlat` therefore inverts on the surface (a
fixed-point iteration on ``u`` that converges by a factor ``d/R`` per step), so
``lonlat → xy → lonlat`` and ``xy → lonlat → xy`` both round-trip to well under
a millimetre over 20 km (tested).

Readers (GeoJSON, CSV here; GPX in :mod:`aheadcover.io.gpx`, KML in
:mod:`aheadcover.io.kml`) validate ranges and catch the usual latitude/longitude
swap with a one-line :class:`~aheadcover.errors.FileFormatError` naming the field.
GeoJSON positions are ``[longitude, latitude(, altitude)]`` (RFC 7946 §3.1.1).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pymap3d
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon

from aheadcover.errors import AheadcoverError, FileFormatError, ParameterError
from aheadcover.geometry.route import Route
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.inputs import parse_json, read_input_text

FloatArray = NDArray[np.float64]

#: Largest distance of a point from the frame origin [m]. The ENU tangent frame is
#: accurate far beyond this (scale error ~ (d/R)²/6 = 1e-4 at 500 km); the limit is
#: there to catch a wrong ``--origin`` or swapped latitude/longitude early.
MAX_LOCAL_RADIUS_M = 500_000.0

#: Fixed-point iterations of the surface inverse (each gains a factor ~d/R).
_SURFACE_ITERATIONS = 4

#: Decimal places of degrees written to GeoJSON/GPX/KML (1e-9 deg ≈ 0.1 mm).
DEG_DECIMALS = 9

#: Key under which WGS84 GeoJSON exports record their local frame ``[lat, lon, alt]``.
ORIGIN_KEY = "aheadcover:origin"

_LAT_NAMES = ("lat", "latitude", "lat_deg", "latitude_deg")
_LON_NAMES = ("lon", "lng", "long", "longitude", "lon_deg", "longitude_deg")


# ---------------------------------------------------------------------- the frame
@dataclass(frozen=True)
class LocalFrame:
    """A local East-North-Up frame at a WGS84 origin.

    Parameters
    ----------
    lat0_deg, lon0_deg : float
        Origin latitude and longitude [deg], WGS84.
    alt0_m : float
        Origin ellipsoidal height [m]; local horizontal points lie on the surface
        of this height. Missions use it as the home altitude (AMSL is taken equal
        to ellipsoidal height: aheadcover has no geoid model).
    """

    lat0_deg: float
    lon0_deg: float
    alt0_m: float = 0.0

    def __post_init__(self) -> None:
        lat = _finite("origin latitude", self.lat0_deg)
        lon = _finite("origin longitude", self.lon0_deg)
        alt = _finite("origin altitude", self.alt0_m)
        if not -90.0 <= lat <= 90.0:
            hint = " (latitude and longitude swapped?)" if -90.0 <= lon <= 90.0 else ""
            raise ParameterError(f"origin latitude {lat:g} is outside [-90, 90]{hint}")
        if not -180.0 <= lon <= 180.0:
            raise ParameterError(f"origin longitude {lon:g} is outside [-180, 180]")
        object.__setattr__(self, "lat0_deg", lat)
        object.__setattr__(self, "lon0_deg", lon)
        object.__setattr__(self, "alt0_m", alt)

    @classmethod
    def parse(cls, text: str) -> LocalFrame:
        """Parse ``"LAT,LON"`` or ``"LAT,LON,ALT"`` (degrees, metres), e.g. a ``--origin``."""
        parts = [p.strip() for p in str(text).split(",")]
        if len(parts) not in (2, 3):
            raise ParameterError(f"origin must be LAT,LON or LAT,LON,ALT, got {text!r}")
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            raise ParameterError(f"origin must be numbers LAT,LON[,ALT], got {text!r}") from None
        return cls(*vals)

    # ------------------------------------------------------------------ 3-D
    def to_enu(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_m: ArrayLike | None = None
               ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Geodetic → local ENU (vectorised).

        Parameters
        ----------
        lat_deg, lon_deg : array_like
            Latitude and longitude [deg].
        alt_m : array_like, optional
            Ellipsoidal height [m]; default the origin's ``alt0_m``.

        Returns
        -------
        e_m, n_m, u_m : ndarray
            East, north, up [m].
        """
        lat = np.asarray(lat_deg, dtype=float)
        lon = np.asarray(lon_deg, dtype=float)
        alt = np.full(np.broadcast(lat, lon).shape, self.alt0_m) if alt_m is None \
            else np.asarray(alt_m, dtype=float)
        e, n, u = pymap3d.geodetic2enu(lat, lon, alt, self.lat0_deg, self.lon0_deg, self.alt0_m)
        return np.asarray(e, float), np.asarray(n, float), np.asarray(u, float)

    def to_geodetic(self, e_m: ArrayLike, n_m: ArrayLike, u_m: ArrayLike | None = None
                    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Local ENU → geodetic (vectorised), the exact inverse of :meth:`to_enu`.

        Parameters
        ----------
        e_m, n_m : array_like
            East and north [m].
        u_m : array_like, optional
            Up [m] along the origin's normal; default 0 (the tangent plane). For
            points on the map surface use :meth:`xy_to_lonlat` instead.

        Returns
        -------
        lat_deg, lon_deg, alt_m : ndarray
            Latitude, longitude [deg], ellipsoidal height [m].
        """
        e = np.asarray(e_m, dtype=float)
        n = np.asarray(n_m, dtype=float)
        u = np.zeros(np.broadcast(e, n).shape) if u_m is None else np.asarray(u_m, dtype=float)
        lat, lon, alt = pymap3d.enu2geodetic(e, n, u, self.lat0_deg, self.lon0_deg, self.alt0_m)
        return np.asarray(lat, float), np.asarray(lon, float), np.asarray(alt, float)

    # ------------------------------------------------------------------ 2-D (map surface)
    def lonlat_to_xy(self, lonlat_deg: ArrayLike) -> FloatArray:
        """``(N, 2)`` longitude/latitude [deg] → ``(N, 2)`` local ``x`` east, ``y`` north [m].

        Points are taken at the origin's height ``alt0_m`` (elevations of route
        files are ignored: plans are 2-D).
        """
        ll = np.asarray(lonlat_deg, dtype=float).reshape(-1, 2)
        e, n, _ = self.to_enu(ll[:, 1], ll[:, 0])
        return np.stack([e, n], axis=-1)

    def xy_to_lonlat(self, xy_m: ArrayLike) -> FloatArray:
        """``(N, 2)`` local metres → ``(N, 2)`` longitude/latitude [deg] on the map surface.

        Finds the point at height ``alt0_m`` whose ENU east/north are ``xy``: the
        inverse of :meth:`lonlat_to_xy` (not of the tangent plane).
        """
        lat, lon = self.xy_to_latlon(xy_m)
        return np.stack([lon, lat], axis=-1)

    def xy_to_latlon(self, xy_m: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Local metres → ``(lat_deg, lon_deg)`` arrays on the surface ``h = alt0_m``."""
        xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
        if not np.all(np.isfinite(xy)):
            raise ParameterError("local coordinates must be finite")
        e, n = xy[:, 0], xy[:, 1]
        u = -(e**2 + n**2) / (2.0 * 6_371_000.0)  # first guess: the sphere's drop
        target_e, target_n = e, n
        for _ in range(_SURFACE_ITERATIONS):
            lat, lon, _ = self.to_geodetic(target_e, target_n, u)
            e2, n2, u2 = self.to_enu(lat, lon)  # the surface point below (e, n, u)
            # move the query so that the surface point lands on (e, n)
            target_e = target_e + (e - e2)
            target_n = target_n + (n - n2)
            u = u2
        lat, lon, _ = self.to_geodetic(target_e, target_n, u)
        return lat, lon

    def check_near(self, xy_m: FloatArray, what: str, lonlat_deg: FloatArray | None = None
                   ) -> None:
        """Raise :class:`FileFormatError` if a point is beyond :data:`MAX_LOCAL_RADIUS_M`.

        When the points given as ``lonlat_deg`` would be near the origin with
        latitude and longitude exchanged, the message says so.
        """
        d = np.hypot(xy_m[:, 0], xy_m[:, 1])
        if d.size == 0 or float(d.max()) <= MAX_LOCAL_RADIUS_M:
            return
        k = int(np.argmax(d))
        hint = "wrong origin?"
        if lonlat_deg is not None and np.all(np.abs(lonlat_deg[:, 0]) <= 90.0):
            swapped = self.lonlat_to_xy(lonlat_deg[:, ::-1])
            if float(np.hypot(swapped[:, 0], swapped[:, 1]).max()) <= MAX_LOCAL_RADIUS_M:
                hint = "latitude and longitude look swapped"
        raise FileFormatError(
            f"{what}: point {k} is {d[k] / 1000:.0f} km from the origin ({self.lat0_deg:.6f}, "
            f"{self.lon0_deg:.6f}); local frames are limited to {MAX_LOCAL_RADIUS_M / 1000:.0f} km "
            f"— {hint}")


# ---------------------------------------------------------------------- validation
def _finite(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return v


def validate_lonlat(lonlat_deg: ArrayLike, where: str, order: str = "lonlat") -> FloatArray:
    """Check ``(N, 2)`` longitude/latitude pairs [deg]; return them as a float array.

    Parameters
    ----------
    lonlat_deg : (N, 2) array_like
        Longitude, latitude [deg].
    where : str
        Prefix naming the file and field for error messages.
    order : {'lonlat', 'named'}
        ``'lonlat'``: the file stores positions as ``[lon, lat]`` (GeoJSON, KML),
        so a latitude beyond ±90 whose longitude would be a valid latitude is
        reported as a likely swap. ``'named'``: the file names its fields
        (GPX attributes, CSV headers), so only ranges are checked.
    """
    ll = np.asarray(lonlat_deg, dtype=float).reshape(-1, 2)
    bad = ~np.isfinite(ll).all(axis=1)
    if np.any(bad):
        raise FileFormatError(f"{where}: position {int(np.argmax(bad))} is not finite")
    lat_bad = np.abs(ll[:, 1]) > 90.0
    if np.any(lat_bad):
        k = int(np.argmax(lat_bad))
        msg = f"{where}: position {k} has latitude {ll[k, 1]:g}, outside [-90, 90]"
        if order == "lonlat" and abs(ll[k, 0]) <= 90.0:
            msg += ("; positions must be [longitude, latitude] — this looks like "
                    "[latitude, longitude]")
        raise FileFormatError(msg)
    lon_bad = np.abs(ll[:, 0]) > 180.0
    if np.any(lon_bad):
        k = int(np.argmax(lon_bad))
        raise FileFormatError(f"{where}: position {k} has longitude {ll[k, 0]:g}, "
                              "outside [-180, 180]")
    return ll


def _read_text(path: Path, what: str) -> str:
    return read_input_text(path, what)


def _load_json(path: Path, what: str) -> Any:
    text = _read_text(path, what)
    try:
        return parse_json(text, str(path))
    except json.JSONDecodeError as exc:
        raise FileFormatError(f"{path} is not valid JSON: {exc.msg} at line {exc.lineno}") from None


def _positions(coords: Any, where: str, min_points: int) -> FloatArray:
    """GeoJSON position list → ``(N, 2)`` lon/lat (altitude dropped), validated."""
    if not isinstance(coords, list):
        raise FileFormatError(f"{where} must be a list of [longitude, latitude] positions")
    out = []
    for k, c in enumerate(coords):
        if not isinstance(c, list) or len(c) < 2:
            raise FileFormatError(f"{where}[{k}] must be a [longitude, latitude] position")
        try:
            if isinstance(c[0], bool) or isinstance(c[1], bool):
                raise TypeError("a boolean is not a coordinate")
            out.append((float(c[0]), float(c[1])))
        except (TypeError, ValueError):
            raise FileFormatError(f"{where}[{k}] must hold numbers") from None
    if len(out) < min_points:
        raise FileFormatError(f"{where} has {len(out)} position(s); at least {min_points} needed")
    return validate_lonlat(np.asarray(out, dtype=float), where)


# ---------------------------------------------------------------------- GeoJSON routes
def read_geojson_lonlat(path: str | Path) -> FloatArray:
    """The LineString of a WGS84 GeoJSON file as ``(N, 2)`` longitude/latitude [deg].

    Accepts a bare LineString, a Feature with a LineString geometry, or a
    FeatureCollection holding exactly one LineString feature.
    """
    path = Path(path)
    obj = _load_json(path, "route")
    if not isinstance(obj, dict) or "type" not in obj:
        raise FileFormatError(f"{path}: not a GeoJSON object (no 'type')")
    kind = obj["type"]
    geom: Any
    if kind == "LineString":
        geom, where = obj, "coordinates"
    elif kind == "Feature":
        geom, where = obj.get("geometry"), "geometry.coordinates"
    elif kind == "FeatureCollection":
        feats = obj.get("features")
        if not isinstance(feats, list):
            raise FileFormatError(f"{path}: 'features' must be a list")
        idx = [i for i, f in enumerate(feats) if isinstance(f, dict)
               and isinstance(f.get("geometry"), dict)
               and f["geometry"].get("type") == "LineString"]
        if len(idx) != 1:
            raise FileFormatError(f"{path}: expected exactly one LineString feature, "
                                  f"found {len(idx)}")
        geom, where = feats[idx[0]]["geometry"], f"features[{idx[0]}].geometry.coordinates"
    else:
        raise FileFormatError(f"{path}: GeoJSON type {kind!r} is not a LineString route")
    if not isinstance(geom, dict) or geom.get("type") != "LineString":
        raise FileFormatError(f"{path}: the feature's geometry must be a LineString")
    _reject_crs(obj, path)
    return _positions(geom.get("coordinates"), f"{path}: {where}", 2)


def _reject_crs(obj: dict[str, Any], path: Path) -> None:
    crs = obj.get("crs")
    if crs is None:
        return
    name = json.dumps(crs)
    if "CRS84" not in name and "4326" not in name:
        raise FileFormatError(f"{path}: 'crs' {name[:60]} is not WGS84 longitude/latitude "
                              "(RFC 7946 GeoJSON is always WGS84)")


def read_csv_lonlat(path: str | Path) -> FloatArray:
    """A CSV with named latitude/longitude columns as ``(N, 2)`` longitude/latitude [deg].

    The header must name one latitude column (``lat``, ``latitude``, ``lat_deg``)
    and one longitude column (``lon``, ``lng``, ``long``, ``longitude``,
    ``lon_deg``), in any order and case; other columns are ignored.
    """
    path = Path(path)
    rows = list(csv.reader(io.StringIO(_read_text(path, "route"))))
    if not rows:
        raise FileFormatError(f"{path} is empty")
    header = [h.strip().lower() for h in rows[0]]
    ilat = [i for i, h in enumerate(header) if h in _LAT_NAMES]
    ilon = [i for i, h in enumerate(header) if h in _LON_NAMES]
    if len(ilat) != 1 or len(ilon) != 1:
        raise FileFormatError(f"{path}: CSV header must name one latitude column (lat) and one "
                              f"longitude column (lon), got {','.join(rows[0])!r}")
    out = []
    for n, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        try:
            out.append((float(row[ilon[0]]), float(row[ilat[0]])))
        except (IndexError, ValueError):
            raise FileFormatError(f"{path}, line {n}: lat and lon must be numbers") from None
    if len(out) < 2:
        raise FileFormatError(f"{path}: {len(out)} point(s); a route needs at least 2")
    return validate_lonlat(np.asarray(out), f"{path}", order="named")


def read_lonlat(path: str | Path) -> FloatArray:
    """Route points of any supported WGS84 file as ``(N, 2)`` longitude/latitude [deg].

    The format follows the extension: ``.geojson``/``.json``, ``.gpx`` (track or
    route), ``.kml`` (LineString), ``.csv`` (named lat/lon columns).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".geojson", ".json"):
        return read_geojson_lonlat(path)
    if suffix == ".csv":
        return read_csv_lonlat(path)
    if suffix == ".gpx":
        from aheadcover.io.gpx import read_gpx_lonlat
        return read_gpx_lonlat(path)
    if suffix == ".kml":
        from aheadcover.io.kml import read_kml_lonlat
        return read_kml_lonlat(path)
    raise FileFormatError(f"unknown WGS84 route file type {suffix!r} for {path}; use .geojson, "
                          ".gpx, .kml or .csv")


def read_geo_points(path: str | Path, origin: LocalFrame | None = None
                    ) -> tuple[FloatArray, LocalFrame]:
    """Route points of a WGS84 file in local metres, and the frame used.

    Parameters
    ----------
    path : path
        GeoJSON, GPX, KML or CSV (see :func:`read_lonlat`).
    origin : LocalFrame, optional
        The local frame; default: the one an aheadcover GeoJSON export recorded
        (``"aheadcover:origin"``), else the first route point at height 0.

    Returns
    -------
    xy_m : (N, 2) ndarray
        Points, ``x`` east and ``y`` north of the origin [m].
    frame : LocalFrame
    """
    ll = read_lonlat(path)
    if origin is None and Path(path).suffix.lower() in (".geojson", ".json"):
        origin = stored_origin(_load_json(Path(path), "route"))
    frame = origin if origin is not None else LocalFrame(float(ll[0, 1]), float(ll[0, 0]))
    xy = frame.lonlat_to_xy(ll)
    frame.check_near(xy, str(path), ll)
    return xy, frame


def read_geo_route(path: str | Path, origin: LocalFrame | None = None, **fit: Any
                   ) -> tuple[Route, LocalFrame]:
    """A WGS84 route file as a local :class:`Route` (fitted) and its frame.

    ``fit`` is passed to :meth:`Route.from_polyline` (``method``, ``knot_spacing_m``,
    ``fillet_radius_m``, …).
    """
    xy, frame = read_geo_points(path, origin)
    try:
        return Route.from_polyline(xy, **fit), frame
    except AheadcoverError as exc:
        raise FileFormatError(f"{path}: {exc}") from None


# ---------------------------------------------------------------------- GeoJSON out
def _round_deg(a: FloatArray) -> list[Any]:
    out: list[Any] = np.round(a, DEG_DECIMALS).tolist()
    return out


def lonlat_linestring_feature(lonlat_deg: ArrayLike, properties: dict[str, Any] | None = None,
                              alt_m: ArrayLike | None = None) -> dict[str, Any]:
    """A GeoJSON Feature with a WGS84 LineString (``[lon, lat(, alt)]`` positions)."""
    ll = np.asarray(lonlat_deg, dtype=float).reshape(-1, 2)
    coords = ll if alt_m is None else np.column_stack(
        [ll, np.broadcast_to(np.asarray(alt_m, float), ll.shape[:1])])
    return {"type": "Feature", "properties": dict(properties or {}),
            "geometry": {"type": "LineString", "coordinates": _round_deg(coords)}}


def route_to_wgs84_geojson(route: Route | ArrayLike, frame: LocalFrame,
                           spacing_m: float = 1.0,
                           properties: dict[str, Any] | None = None) -> dict[str, Any]:
    """A route (or ``(N, 2)`` local points) as a WGS84 GeoJSON LineString Feature.

    A :class:`Route` is sampled every ``spacing_m`` [m] (arcs are curves; a map
    needs vertices). The origin is kept in ``properties["aheadcover:origin"]``.
    """
    pts = route.sample(spacing_m) if isinstance(route, Route) else \
        np.asarray(route, dtype=float).reshape(-1, 2)
    props: dict[str, Any] = {ORIGIN_KEY: [frame.lat0_deg, frame.lon0_deg, frame.alt0_m]}
    if isinstance(route, Route):
        props["length_m"] = route.length_m
    props.update(properties or {})
    return lonlat_linestring_feature(frame.xy_to_lonlat(pts), props)


def write_geo_route(route: Route | ArrayLike, frame: LocalFrame, path: str | Path,
                    spacing_m: float = 1.0) -> None:
    """Write a route in WGS84: ``.geojson``/``.json``, ``.gpx`` (track), ``.kml`` or ``.csv``.

    Written atomically. CSV columns are ``lat,lon`` [deg].
    """
    path = Path(path)
    pts = route.sample(spacing_m) if isinstance(route, Route) else \
        np.asarray(route, dtype=float).reshape(-1, 2)
    suffix = path.suffix.lower()
    if suffix in (".geojson", ".json"):
        write_text_atomic(path, json.dumps(route_to_wgs84_geojson(route, frame, spacing_m)))
        return
    ll = frame.xy_to_lonlat(pts)
    if suffix == ".gpx":
        from aheadcover.io.gpx import write_gpx
        write_gpx(ll, path, kind="trk", name=path.stem)
    elif suffix == ".kml":
        from aheadcover.io.kml import write_kml_linestring
        write_kml_linestring(ll, path, name=path.stem)
    elif suffix == ".csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["lat", "lon"])
        for lon, lat in ll:
            w.writerow([f"{lat:.{DEG_DECIMALS}f}", f"{lon:.{DEG_DECIMALS}f}"])
        write_text_atomic(path, buf.getvalue())
    else:
        raise FileFormatError(f"unknown WGS84 route file type {suffix!r} for {path}; use "
                              ".geojson, .gpx, .kml or .csv")


# ---------------------------------------------------------------------- worlds
def _polygon_rings(coords: Any, where: str) -> list[FloatArray]:
    if not isinstance(coords, list) or not coords:
        raise FileFormatError(f"{where} must be a non-empty list of linear rings")
    rings = []
    for r, ring in enumerate(coords):
        ll = _positions(ring, f"{where}[{r}]", 4)
        if not np.allclose(ll[0], ll[-1], rtol=0.0, atol=1e-12):
            raise FileFormatError(f"{where}[{r}]: a linear ring must end where it starts "
                                  "(RFC 7946 §3.1.6)")
        rings.append(ll)
    return rings


def read_geo_world(path: str | Path, origin: LocalFrame | None = None
                   ) -> tuple[list[Polygon], LocalFrame]:
    """Obstacle polygons of a WGS84 GeoJSON world, in local metres.

    Parameters
    ----------
    path : path
        GeoJSON Polygon, MultiPolygon, Feature or FeatureCollection of those
        (other geometry types are an error, so that nothing is dropped silently).
    origin : LocalFrame, optional
        Use the route's frame here; default: the recorded ``"aheadcover:origin"``, else
        the first vertex of the first polygon.

    Returns
    -------
    polygons : list of shapely Polygon
        Obstacles in local metres (holes kept), in file order.
    frame : LocalFrame
    """
    path = Path(path)
    obj = _load_json(path, "world")
    if not isinstance(obj, dict) or "type" not in obj:
        raise FileFormatError(f"{path}: not a GeoJSON object (no 'type')")
    _reject_crs(obj, path)
    geoms: list[tuple[Any, str]] = []
    if obj["type"] == "FeatureCollection":
        feats = obj.get("features")
        if not isinstance(feats, list):
            raise FileFormatError(f"{path}: 'features' must be a list")
        for i, f in enumerate(feats):
            if not isinstance(f, dict) or not isinstance(f.get("geometry"), dict):
                raise FileFormatError(f"{path}: features[{i}] has no geometry object")
            geoms.append((f["geometry"], f"features[{i}].geometry"))
    elif obj["type"] == "Feature":
        geoms.append((obj.get("geometry"), "geometry"))
    else:
        geoms.append((obj, "geometry"))
    rings_ll: list[tuple[list[FloatArray], str]] = []
    for g, where in geoms:
        kind = g.get("type") if isinstance(g, dict) else None
        if kind == "Polygon":
            rings_ll.append((_polygon_rings(g.get("coordinates"), f"{path}: {where}.coordinates"),
                             where))
        elif kind == "MultiPolygon":
            parts = g.get("coordinates")
            if not isinstance(parts, list) or not parts:
                raise FileFormatError(f"{path}: {where}.coordinates must list polygons")
            for j, part in enumerate(parts):
                rings_ll.append((_polygon_rings(part, f"{path}: {where}.coordinates[{j}]"),
                                 where))
        else:
            raise FileFormatError(f"{path}: {where} is a {kind!r}; a world holds only Polygon "
                                  "or MultiPolygon obstacles")
    if not rings_ll:
        raise FileFormatError(f"{path}: no obstacle polygons")
    first = rings_ll[0][0][0][0]
    frame = origin or stored_origin(obj) or LocalFrame(float(first[1]), float(first[0]))
    polys = []
    for rings, where in rings_ll:
        xy = [frame.lonlat_to_xy(r) for r in rings]
        for r, ll in zip(xy, rings, strict=True):
            frame.check_near(r, f"{path}: {where}", ll)
        poly = Polygon(xy[0], xy[1:])
        if not poly.is_valid or poly.area <= 0.0:
            raise FileFormatError(f"{path}: {where} is not a valid polygon (self-intersecting "
                                  "or of zero area)")
        polys.append(poly)
    return polys, frame


def world_to_wgs84_geojson(polygons: Sequence[Polygon], frame: LocalFrame,
                           properties: Sequence[dict[str, Any]] | None = None
                           ) -> dict[str, Any]:
    """Obstacle polygons (local metres) as a WGS84 GeoJSON FeatureCollection.

    Exterior rings are written counter-clockwise and holes clockwise (RFC 7946
    §3.1.6).
    """
    from shapely.geometry.polygon import orient

    feats = []
    for i, poly in enumerate(polygons):
        p = orient(poly, sign=1.0)
        rings = [np.asarray(p.exterior.coords)[:, :2]] + \
                [np.asarray(r.coords)[:, :2] for r in p.interiors]
        coords = []
        for ring in rings:
            ll = frame.xy_to_lonlat(ring)
            ll[-1] = ll[0]  # closed exactly
            coords.append(_round_deg(ll))
        props = dict(properties[i]) if properties is not None else {}
        feats.append({"type": "Feature", "properties": props,
                      "geometry": {"type": "Polygon", "coordinates": coords}})
    return {"type": "FeatureCollection", "features": feats,
            ORIGIN_KEY: [frame.lat0_deg, frame.lon0_deg, frame.alt0_m]}


def write_geo_world(polygons: Sequence[Polygon], frame: LocalFrame, path: str | Path) -> None:
    """Write obstacle polygons to a WGS84 GeoJSON file, atomically."""
    write_text_atomic(path, json.dumps(world_to_wgs84_geojson(polygons, frame)))


# ---------------------------------------------------------------------- any GeoJSON document
_NESTING = {"Point": 0, "MultiPoint": 1, "LineString": 1, "MultiLineString": 2, "Polygon": 2,
            "MultiPolygon": 3}


def _map_positions(coords: Any, depth: int, fn: Any, where: str) -> Any:
    if depth == 0:
        if not isinstance(coords, list) or len(coords) < 2:
            raise FileFormatError(f"{where} must be a position [x, y(, z)]")
        return fn(coords, where)
    if not isinstance(coords, list):
        raise FileFormatError(f"{where} must be a list")
    return [_map_positions(c, depth - 1, fn, f"{where}[{k}]") for k, c in enumerate(coords)]


def _map_geometry(geom: Any, fn: Any, where: str) -> Any:
    if geom is None:
        return None
    if not isinstance(geom, dict):
        raise FileFormatError(f"{where} must be a geometry object")
    kind = geom.get("type")
    out = dict(geom)
    if kind == "GeometryCollection":
        parts = geom.get("geometries")
        if not isinstance(parts, list):
            raise FileFormatError(f"{where}.geometries must be a list")
        out["geometries"] = [_map_geometry(g, fn, f"{where}.geometries[{k}]")
                             for k, g in enumerate(parts)]
        return out
    if not isinstance(kind, str) or kind not in _NESTING:
        raise FileFormatError(f"{where}: unknown geometry type {kind!r}")
    out["coordinates"] = _map_positions(geom.get("coordinates"), _NESTING[kind], fn,
                                        f"{where}.coordinates")
    return out


def _map_document(doc: Any, fn: Any, source: str, strip_pieces: bool) -> dict[str, Any]:
    if not isinstance(doc, dict) or "type" not in doc:
        raise FileFormatError(f"{source}: not a GeoJSON object (no 'type')")
    out = {k: v for k, v in doc.items() if k not in ("crs", "bbox")}

    def feature(f: Any, where: str) -> dict[str, Any]:
        if not isinstance(f, dict) or f.get("type") != "Feature":
            raise FileFormatError(f"{where} is not a Feature")
        g = dict(f)
        g.pop("bbox", None)
        g["geometry"] = _map_geometry(f.get("geometry"), fn, f"{where}.geometry")
        props = f.get("properties")
        if strip_pieces and isinstance(props, dict) and "aheadcover:pieces" in props:
            g["properties"] = {k: v for k, v in props.items() if k != "aheadcover:pieces"}
        return g

    if doc["type"] == "FeatureCollection":
        feats = doc.get("features")
        if not isinstance(feats, list):
            raise FileFormatError(f"{source}: 'features' must be a list")
        out["features"] = [feature(f, f"{source}: features[{k}]") for k, f in enumerate(feats)]
    elif doc["type"] == "Feature":
        out = feature(doc, f"{source}: feature")
    else:
        out = _map_geometry(doc, fn, f"{source}: geometry")
    return out


def _first_position(doc: Any) -> list[Any] | None:
    if isinstance(doc, dict):
        if "coordinates" in doc:
            c = doc["coordinates"]
            while isinstance(c, list) and c and isinstance(c[0], list):
                c = c[0]
            return c if isinstance(c, list) and len(c) >= 2 else None
        for key in ("features", "geometries"):
            for f in doc.get(key) or []:
                p = _first_position(f)
                if p is not None:
                    return p
        return _first_position(doc.get("geometry"))
    return None


def stored_origin(doc: Any) -> LocalFrame | None:
    """The frame an aheadcover WGS84 export recorded (``"aheadcover:origin"``), if any."""
    if not isinstance(doc, dict):
        return None
    val = doc.get(ORIGIN_KEY)
    if val is None and isinstance(doc.get("properties"), dict):
        val = doc["properties"].get(ORIGIN_KEY)
    if val is None:
        return None
    if not (isinstance(val, list) and len(val) in (2, 3)):
        raise FileFormatError(f"'{ORIGIN_KEY}' must be [lat, lon, alt], got {val!r}")
    try:
        return LocalFrame(*(float(v) for v in val))
    except (TypeError, ValueError, ParameterError) as exc:
        raise FileFormatError(f"'{ORIGIN_KEY}': {exc}") from None


def geojson_to_local(doc: Any, origin: LocalFrame | None = None, source: str = "<geojson>"
                     ) -> tuple[dict[str, Any], LocalFrame]:
    """Any WGS84 GeoJSON document (``[lon, lat(, alt)]``) in local metres (``[x, y(, alt)]``).

    Every geometry of a FeatureCollection, Feature or bare geometry is projected;
    properties are kept, so a world in the local-metre layout of
    :class:`aheadcover.selective.environment.Environment` drawn in WGS84 reads with
    ``Environment.from_geojson(geojson_to_local(doc)[0])``. The frame is ``origin``,
    else the one the file recorded (``"aheadcover:origin"``), else the first position.
    Positions are validated (ranges, swapped latitude/longitude, distance from origin).
    """
    frame = origin or stored_origin(doc)
    if frame is None:
        first = _first_position(doc)
        if first is None:
            raise FileFormatError(f"{source}: no positions to place the origin at")
        try:
            ll = np.asarray([[float(first[0]), float(first[1])]])
        except (TypeError, ValueError):
            raise FileFormatError(f"{source}: the first position must hold numbers") from None
        ll = validate_lonlat(ll, f"{source}: first position")
        frame = LocalFrame(float(ll[0, 1]), float(ll[0, 0]))

    def to_local(pos: list[Any], where: str) -> list[Any]:
        try:
            ll = np.asarray([[float(pos[0]), float(pos[1])]])
        except (TypeError, ValueError):
            raise FileFormatError(f"{where} must hold numbers") from None
        validate_lonlat(ll, where)
        xy = frame.lonlat_to_xy(ll)
        frame.check_near(xy, where, ll)
        return [float(xy[0, 0]), float(xy[0, 1]), *pos[2:]]

    out = _map_document(doc, to_local, source, strip_pieces=False)
    out.pop(ORIGIN_KEY, None)
    if isinstance(out.get("properties"), dict):
        out["properties"] = {k: v for k, v in out["properties"].items() if k != ORIGIN_KEY}
    return out, frame


def geojson_to_wgs84(doc: Any, frame: LocalFrame, source: str = "<geojson>") -> dict[str, Any]:
    """Any local-metre GeoJSON document in WGS84, recording the frame as ``"aheadcover:origin"``.

    Exact route pieces (``properties["aheadcover:pieces"]``, local metres) are dropped:
    a WGS84 file may be edited elsewhere, and the LineString is what then counts.
    """
    def to_wgs84(pos: list[Any], where: str) -> list[Any]:
        try:
            xy = np.asarray([[float(pos[0]), float(pos[1])]])
        except (TypeError, ValueError):
            raise FileFormatError(f"{where} must hold numbers") from None
        if not np.all(np.isfinite(xy)):
            raise FileFormatError(f"{where} is not finite")
        frame.check_near(xy, where)
        ll = frame.xy_to_lonlat(xy)
        return [round(float(ll[0, 0]), DEG_DECIMALS), round(float(ll[0, 1]), DEG_DECIMALS),
                *pos[2:]]

    out = _map_document(doc, to_wgs84, source, strip_pieces=True)
    out[ORIGIN_KEY] = [frame.lat0_deg, frame.lon0_deg, frame.alt0_m]
    return out


def read_geojson_local(path: str | Path, origin: LocalFrame | None = None
                       ) -> tuple[dict[str, Any], LocalFrame]:
    """Read a WGS84 GeoJSON file and return it in local metres (see :func:`geojson_to_local`)."""
    path = Path(path)
    return geojson_to_local(_load_json(path, "GeoJSON"), origin, str(path))


def write_geojson_wgs84(doc: dict[str, Any], frame: LocalFrame, path: str | Path) -> None:
    """Write a local-metre GeoJSON document as WGS84 (see :func:`geojson_to_wgs84`), atomically."""
    write_text_atomic(path, json.dumps(geojson_to_wgs84(doc, frame, str(path))))
