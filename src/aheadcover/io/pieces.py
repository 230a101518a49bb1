"""The exact route pieces aheadcover keeps inside the GeoJSON files it writes, and the CRS marker.

A written route Feature carries its constant-curvature pieces in
``properties["aheadcover:pieces"]`` (``[x0, y0, heading0, curvature, length]`` per piece, in
local metres) beside the sampled LineString, so it reads back exactly while any GIS tool sees
an ordinary LineString. In a WGS84 file (RFC 7946, the default of every map tool) the pieces
are in the local frame at ``properties["aheadcover:origin"]``. A file in local metres says so
in ``properties["crs"]`` (:data:`LOCAL_CRS`): without that mark a GeoJSON file is WGS84
longitude/latitude, as RFC 7946 defines it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from aheadcover.errors import FileFormatError
from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import Route
from aheadcover.io.inputs import has_bool

PIECES_KEY = "aheadcover:pieces"
#: ``properties["crs"]`` of a GeoJSON route in local metres (written by aheadcover without an
#: origin); any other GeoJSON is WGS84 longitude/latitude (RFC 7946).
LOCAL_CRS = "local metres (x east, y north)"
#: The origin key of a WGS84 file (the same as :data:`aheadcover.io.geojson.ORIGIN_KEY`).
ORIGIN_KEY = "aheadcover:origin"


def pieces_of(route: Route) -> list[list[float]]:
    """The route's pieces as ``[x0, y0, heading0, curvature, length]`` rows (local metres)."""
    p = route.path
    rows: list[list[float]] = np.stack([p.x0, p.y0, p.heading0, p.curvature, p.length],
                                       axis=-1).tolist()
    return rows


def route_from_pieces(pieces: Any, where: str) -> Route:
    """The exact route of a ``"aheadcover:pieces"`` value; a one-line error names ``where``."""
    try:
        arr = np.empty((0, 0)) if has_bool(pieces) else np.asarray(pieces, dtype=float)
    except (TypeError, ValueError, OverflowError):
        arr = np.empty((0, 0))
    if arr.ndim != 2 or arr.shape[1] != 5 or arr.shape[0] == 0:
        raise FileFormatError(f"{where}: '{PIECES_KEY}' must be a list of [x0, y0, heading0, "
                              "curvature, length] rows")
    return Route(ArcPath(*arr.T))


def feature_properties(obj: Any) -> dict[str, Any]:
    """The properties of the route Feature of a GeoJSON document (``{}`` if none is found)."""
    if not isinstance(obj, dict):
        return {}
    feat: Any = obj
    if obj.get("type") == "FeatureCollection" and isinstance(obj.get("features"), list):
        lines = [f for f in obj["features"] if isinstance(f, dict)
                 and isinstance(f.get("geometry"), dict)
                 and f["geometry"].get("type") == "LineString"]
        feat = lines[0] if len(lines) == 1 else {}
    props = feat.get("properties") if isinstance(feat, dict) else None
    return props if isinstance(props, dict) else {}


def geojson_is_local(obj: Any) -> bool:
    """Whether a GeoJSON route document is in local metres, not WGS84 (RFC 7946).

    Local: marked ``properties["crs"] == LOCAL_CRS``, or carrying exact pieces without an
    origin (the files of aheadcover before WGS84 output). Everything else is WGS84.
    """
    props = feature_properties(obj)
    if props.get("crs") == LOCAL_CRS:
        return True
    return PIECES_KEY in props and ORIGIN_KEY not in props and not (
        isinstance(obj, dict) and ORIGIN_KEY in obj)
