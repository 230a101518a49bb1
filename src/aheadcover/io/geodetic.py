"""WGS84 route files of any supported type: read into local metres, write from them.

The file type follows the extension, and each type has a module of its own:
``.geojson``/``.json`` :mod:`aheadcover.io.geojson`, ``.gpx`` :mod:`aheadcover.io.gpx`,
``.kml`` :mod:`aheadcover.io.kml`, ``.csv`` (named lat/lon columns)
:mod:`aheadcover.io.lonlat_csv`. All of them stand on :mod:`aheadcover.io.frame`
(:class:`~aheadcover.io.frame.LocalFrame`, the projection to local metres, and the check of
longitude/latitude pairs); this module only dispatches between them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from aheadcover.errors import AheadcoverError, FileFormatError
from aheadcover.geometry.route import Route
from aheadcover.io.frame import FloatArray, LocalFrame
from aheadcover.io.geojson import (
    load_geojson,
    read_geojson_lonlat,
    read_geojson_origin,
    stored_origin,
    write_geojson_route,
)
from aheadcover.io.gpx import read_gpx_lonlat, write_gpx
from aheadcover.io.kml import read_kml_lonlat, write_kml_linestring
from aheadcover.io.lonlat_csv import read_csv_lonlat, write_csv_lonlat
from aheadcover.io.pieces import PIECES_KEY, feature_properties, route_from_pieces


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
        return read_gpx_lonlat(path)
    if suffix == ".kml":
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
        origin = read_geojson_origin(path)
    frame = origin if origin is not None else LocalFrame(float(ll[0, 1]), float(ll[0, 0]))
    xy = frame.lonlat_to_xy(ll)
    frame.check_near(xy, str(path), ll)
    return xy, frame


def read_geo_route(path: str | Path, origin: LocalFrame | None = None, **fit: Any
                   ) -> tuple[Route, LocalFrame]:
    """A WGS84 route file as a local :class:`Route` (fitted) and its frame.

    ``fit`` is passed to :meth:`Route.from_polyline` (``method``, ``knot_spacing_m``,
    ``fillet_radius_m``, …). A GeoJSON file aheadcover wrote (exact pieces and their origin)
    reads back exactly, unless ``origin`` names another frame (then its LineString is fitted).
    """
    exact = _exact_geojson_route(Path(path), origin)
    if exact is not None:
        return exact
    xy, frame = read_geo_points(path, origin)
    try:
        return Route.from_polyline(xy, **fit), frame
    except AheadcoverError as exc:
        raise FileFormatError(f"{path}: {exc}") from None


#: Largest distance between a file's recorded origin and ``origin`` taken as the same frame [m].
SAME_ORIGIN_M = 0.01


def _exact_geojson_route(path: Path, origin: LocalFrame | None
                         ) -> tuple[Route, LocalFrame] | None:
    """The exact pieces of an aheadcover WGS84 GeoJSON route in its recorded frame, if usable."""
    if path.suffix.lower() not in (".geojson", ".json"):
        return None
    doc = load_geojson(path)
    pieces = feature_properties(doc).get(PIECES_KEY)
    stored = stored_origin(doc) or stored_origin(feature_properties(doc))
    if pieces is None or stored is None:
        return None
    if origin is not None:
        xy = origin.lonlat_to_xy(np.array([[stored.lon0_deg, stored.lat0_deg]]))
        if float(np.hypot(*xy[0])) > SAME_ORIGIN_M:
            return None
    return route_from_pieces(pieces, str(path)), stored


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
        write_geojson_route(route, frame, path, spacing_m)
        return
    ll = frame.xy_to_lonlat(pts)
    if suffix == ".gpx":
        write_gpx(ll, path, kind="trk", name=path.stem)
    elif suffix == ".kml":
        write_kml_linestring(ll, path, name=path.stem)
    elif suffix == ".csv":
        write_csv_lonlat(ll, path)
    else:
        raise FileFormatError(f"unknown WGS84 route file type {suffix!r} for {path}; use "
                              ".geojson, .gpx, .kml or .csv")
