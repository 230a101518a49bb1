"""WGS84 GeoJSON in and out: LineString routes, obstacle worlds and any GeoJSON document.

GeoJSON positions are ``[longitude, latitude(, altitude)]`` (RFC 7946 §3.1.1) and
always WGS84: a ``crs`` member naming anything else is an error. Readers validate
ranges and catch the usual latitude/longitude swap with a one-line
:class:`~aheadcover.errors.FileFormatError` naming the field. Exports record their
local frame under ``"aheadcover:origin"`` (:data:`ORIGIN_KEY`) as ``[lat, lon, alt]``,
so that reading them back without an origin gives the same local metres.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.geometry.route import Route
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.frame import DEG_DECIMALS, FloatArray, LocalFrame, validate_lonlat
from aheadcover.io.inputs import parse_json, read_input_text
from aheadcover.io.pieces import LOCAL_CRS, PIECES_KEY, geojson_is_local, pieces_of

#: Key under which WGS84 GeoJSON exports record their local frame ``[lat, lon, alt]``.
ORIGIN_KEY = "aheadcover:origin"


# ---------------------------------------------------------------------- positions
def _load_json(path: Path, what: str) -> Any:
    text = read_input_text(path, what)
    try:
        return parse_json(text, str(path))
    except json.JSONDecodeError as exc:
        raise FileFormatError(f"{path} is not valid JSON: {exc.msg} at line {exc.lineno}") from None


def load_geojson(path: str | Path) -> Any:
    """The parsed JSON of a route file; a one-line :class:`FileFormatError` if it is not JSON."""
    return _load_json(Path(path), "route")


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
            raise FileFormatError(f"{where}[{k}] must be numbers") from None
    if len(out) < min_points:
        raise FileFormatError(f"{where} has {len(out)} position(s); at least {min_points} points "
                              "needed")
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
    try:
        return _positions(geom.get("coordinates"), f"{path}: {where}", 2)
    except FileFormatError as exc:
        if geojson_is_local(obj):
            raise FileFormatError(f"{exc}: the file is marked as local metres "
                                  f"(properties.crs = {LOCAL_CRS!r}); read it without --geo"
                                  ) from None
        if not _metre_like(geom.get("coordinates")):
            raise
        raise FileFormatError(f"{exc}. GeoJSON is WGS84 [longitude, latitude] (RFC 7946); a "
                              "route in local metres is a CSV x_m,y_m, or a Feature with "
                              f"properties.crs = {LOCAL_CRS!r}") from None


def _metre_like(coords: Any) -> bool:
    """Whether positions hold a number beyond ±360: no angle, most likely metres."""
    try:
        arr = np.asarray([c[:2] for c in coords], dtype=float)
    except (TypeError, ValueError, IndexError, KeyError):
        return False
    return bool(arr.size and np.nanmax(np.abs(arr)) > 360.0)


def _reject_crs(obj: dict[str, Any], path: Path) -> None:
    crs = obj.get("crs")
    if crs is None:
        return
    name = json.dumps(crs)
    if "CRS84" not in name and "4326" not in name:
        raise FileFormatError(f"{path}: 'crs' {name[:60]} is not WGS84 longitude/latitude "
                              "(RFC 7946 GeoJSON is always WGS84)")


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
    needs vertices). The origin is kept in ``properties["aheadcover:origin"]``, and a route's
    exact pieces (local metres at that origin) in ``properties["aheadcover:pieces"]``, so
    the file reads back exactly (:func:`aheadcover.io.geodetic.read_geo_route`).
    """
    pts = route.sample(spacing_m) if isinstance(route, Route) else \
        np.asarray(route, dtype=float).reshape(-1, 2)
    props: dict[str, Any] = {ORIGIN_KEY: [frame.lat0_deg, frame.lon0_deg, frame.alt0_m]}
    if isinstance(route, Route):  # the exact pieces, in the frame at the origin
        props["length_m"] = route.length_m
        props[PIECES_KEY] = pieces_of(route)
    props.update(properties or {})
    return lonlat_linestring_feature(frame.xy_to_lonlat(pts), props)

def write_geojson_route(route: Route | ArrayLike, frame: LocalFrame, path: str | Path,
                        spacing_m: float = 1.0) -> None:
    """Write :func:`route_to_wgs84_geojson` to ``path``, atomically."""
    write_text_atomic(path, json.dumps(route_to_wgs84_geojson(route, frame, spacing_m)))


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


def read_geojson_origin(path: str | Path) -> LocalFrame | None:
    """The frame recorded in a GeoJSON file (see :func:`stored_origin`), if any."""
    return stored_origin(_load_json(Path(path), "route"))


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
            raise FileFormatError(f"{where} must be numbers") from None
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
            raise FileFormatError(f"{where} must be numbers") from None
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
