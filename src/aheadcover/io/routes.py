"""Route files: GeoJSON (WGS84 as RFC 7946 defines it, or marked local metres), CSV, GPX, KML.

Which coordinates a file holds follows from the file (:func:`route_file_is_wgs84`): GPX and
KML are WGS84; a CSV is WGS84 with named latitude/longitude columns and local metres with
``x_m,y_m``; a GeoJSON file is WGS84 longitude/latitude unless it is marked as local metres
(:mod:`aheadcover.io.pieces`). Written GeoJSON carries the exact constant-curvature pieces
beside a densely sampled LineString, so a route written by aheadcover reads back exactly,
while any other GIS tool sees an ordinary LineString. Files from elsewhere (LineString only,
or CSV) are fitted with :meth:`~aheadcover.geometry.route.Route.from_polyline`.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from aheadcover.errors import AheadcoverError, FileFormatError
from aheadcover.geometry.route import Route
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.inputs import has_bool, parse_json, read_input_text
from aheadcover.io.pieces import (
    LOCAL_CRS,
    PIECES_KEY,
    feature_properties,
    geojson_is_local,
    pieces_of,
    route_from_pieces,
)

if TYPE_CHECKING:
    from aheadcover.io.frame import LocalFrame

__all__ = ["LOCAL_CRS", "PIECES_KEY", "read_route", "route_file_is_wgs84", "route_to_geojson",
           "write_route"]
#: Spacing of the LineString written beside the exact pieces [m].
WRITE_SPACING_M = 0.5


def route_to_geojson(route: Route, spacing_m: float = WRITE_SPACING_M,
                     properties: dict[str, Any] | None = None) -> dict[str, Any]:
    """A GeoJSON Feature in local metres (marked so) with the sampled LineString and the pieces."""
    pts = route.sample(spacing_m)
    props = {"crs": LOCAL_CRS, "length_m": route.length_m, PIECES_KEY: pieces_of(route)}
    props.update(properties or {})
    return {"type": "Feature", "properties": props,
            "geometry": {"type": "LineString", "coordinates": np.round(pts, 6).tolist()}}


def write_route(route: Route, path: str | Path, frame: LocalFrame | None = None,
                **kwargs: Any) -> None:
    """Write a route, atomically: WGS84 with ``frame``, else local metres.

    With ``frame`` (the WGS84 position of the local origin): ``.geojson``/``.json`` (RFC 7946
    longitude/latitude, the exact pieces and the origin kept), ``.gpx`` (a track), ``.kml``
    or ``.csv`` (``lat,lon``). Without: ``.geojson``/``.json`` marked as local metres, or
    ``.csv`` (``x_m,y_m``); GPX and KML need a frame.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if frame is not None:
        from aheadcover.io.geodetic import write_geo_route

        write_geo_route(route, frame, path, kwargs.get("spacing_m", 1.0))
        return
    if suffix in (".geojson", ".json"):
        write_text_atomic(path, json.dumps(route_to_geojson(route, **kwargs)))
    elif suffix == ".csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["x_m", "y_m"])
        for x, y in route.sample(kwargs.get("spacing_m", WRITE_SPACING_M)):
            w.writerow([f"{x:.6f}", f"{y:.6f}"])
        write_text_atomic(path, buf.getvalue())
    elif suffix in (".gpx", ".kml"):
        raise FileFormatError(f"{path}: a {suffix} route is WGS84; give the origin of the local "
                              "frame (--origin LAT,LON)")
    else:
        raise FileFormatError(f"unknown route file type {suffix!r} for {path}; use .geojson, "
                              ".csv, .gpx or .kml")


def route_file_is_wgs84(path: str | Path) -> bool:
    """Whether a route file holds WGS84 positions (else local metres).

    GPX and KML: yes. CSV: when its header names a latitude and a longitude column rather
    than ``x_m``/``y_m``. GeoJSON: unless marked as local metres (:mod:`aheadcover.io.pieces`),
    since RFC 7946 GeoJSON is WGS84 longitude/latitude. An unreadable file answers as its
    reader will then fail (GeoJSON: WGS84).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".gpx", ".kml"):
        return True
    if suffix == ".csv":
        try:
            head = read_input_text(path, "route").lstrip("\ufeff").splitlines()[:1]
        except AheadcoverError:
            return False
        names = {h.strip().lower() for h in next(csv.reader(head), [])}
        from aheadcover.io.lonlat_csv import LAT_NAMES, LON_NAMES

        return ("x_m" not in names and bool(names & set(LAT_NAMES))
                and bool(names & set(LON_NAMES)))
    if suffix in (".geojson", ".json"):
        try:
            obj = parse_json(read_input_text(path, "route"), str(path))
        except (AheadcoverError, json.JSONDecodeError):
            return True
        return not geojson_is_local(obj)
    return False


def read_route(path: str | Path, **fit: Any) -> Route:
    """Read a route from GeoJSON (a LineString, Feature or collection), CSV, GPX or KML.

    Local-metre files (:func:`route_file_is_wgs84`) are read as they are; WGS84 files are
    put in the local frame at the origin the file recorded, else at its first point
    (:func:`aheadcover.io.geodetic.read_geo_route` also returns that frame, and takes another
    origin). ``fit`` is passed to :meth:`Route.from_polyline` for files without exact pieces.
    Raises :class:`FileFormatError` (one line) for unreadable or malformed files.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if route_file_is_wgs84(path):
        from aheadcover.io.geodetic import read_geo_route

        return read_geo_route(path, **fit)[0]
    text = read_input_text(path, "route")
    try:
        if suffix == ".csv":
            return Route.from_polyline(_csv_points(text, path), **fit)
        return _route_from_geojson_text(text, path, fit)
    except FileFormatError:
        raise
    except AheadcoverError as exc:
        raise FileFormatError(f"{path}: {exc}") from None


def _route_from_geojson_text(text: str, path: Path, fit: dict[str, Any]) -> Route:
    try:
        obj = parse_json(text, str(path))
    except json.JSONDecodeError as exc:
        raise FileFormatError(f"{path} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    feat = _find_linestring(obj, path)
    pieces = feature_properties(obj).get(PIECES_KEY)
    if pieces is not None:
        return route_from_pieces(pieces, str(path))
    coords = feat["geometry"].get("coordinates")
    if not isinstance(coords, list) or not all(isinstance(c, list) and len(c) >= 2
                                               for c in coords):
        raise FileFormatError(f"{path}: LineString coordinates must be a list of [x, y] pairs")
    try:
        if has_bool(coords):
            raise TypeError("a boolean is not a coordinate")
        pts = np.asarray([c[:2] for c in coords], dtype=float)
    except (TypeError, ValueError):
        raise FileFormatError(f"{path}: LineString coordinates must be numbers") from None
    return Route.from_polyline(pts, **fit)


def _find_linestring(obj: Any, path: Path) -> dict[str, Any]:
    if not isinstance(obj, dict) or "type" not in obj:
        raise FileFormatError(f"{path}: not a GeoJSON object")
    kind = obj["type"]
    if kind == "LineString":
        return {"type": "Feature", "properties": {}, "geometry": obj}
    if kind == "Feature":
        geom = obj.get("geometry")
        if not isinstance(geom, dict) or geom.get("type") != "LineString":
            raise FileFormatError(f"{path}: the feature's geometry must be a LineString")
        return obj
    if kind == "FeatureCollection":
        raw = obj.get("features")
        if not isinstance(raw, list):
            raise FileFormatError(f"{path}: 'features' must be a list")
        feats = [f for f in raw if isinstance(f, dict)
                 and isinstance(f.get("geometry"), dict)
                 and f["geometry"].get("type") == "LineString"]
        if len(feats) != 1:
            raise FileFormatError(f"{path}: expected exactly one LineString feature, "
                                  f"found {len(feats)}")
        return feats[0]
    raise FileFormatError(f"{path}: GeoJSON type {kind!r} is not a LineString route")


def _csv_points(text: str, path: Path) -> np.ndarray:
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise FileFormatError(f"{path} is empty")
    header = [h.strip().lower() for h in rows[0]]
    if "x_m" not in header or "y_m" not in header:
        raise FileFormatError(f"{path}: CSV header must name columns x_m and y_m, got "
                              f"{','.join(rows[0])!r}")
    ix, iy = header.index("x_m"), header.index("y_m")
    pts = []
    for n, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        try:
            x, y = float(row[ix]), float(row[iy])
        except (IndexError, ValueError):
            raise FileFormatError(f"{path}, line {n}: x_m and y_m must be numbers") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise FileFormatError(f"{path}, line {n}: x_m and y_m must be finite")
        pts.append((x, y))
    return np.asarray(pts, dtype=float).reshape(-1, 2)
