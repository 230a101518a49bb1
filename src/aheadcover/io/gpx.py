"""GPX 1.1 (and 1.0) tracks and routes, in and out (WGS84 degrees).

Reading takes the track points (``trk/trkseg/trkpt``) if the file has any, else
the route points (``rte/rtept``), each in document order; several segments or
tracks are joined into one line (a logger that lost the signal splits a drive
into segments). Elevations are ignored: plans are 2-D. Files are parsed with
:func:`aheadcover.io.safe_xml.parse_xml_file` (DOCTYPE/entities rejected).

Writing produces GPX 1.1 (``http://www.topografix.com/GPX/1/1``) with one track
segment or one route, atomically.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import FileFormatError, check_choice
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.frame import DEG_DECIMALS, validate_lonlat
from aheadcover.io.safe_xml import iter_local, local_name, parse_xml_file, serialise

GPX_NS = "http://www.topografix.com/GPX/1/1"
GPX_NAMESPACES = (GPX_NS, "http://www.topografix.com/GPX/1/0")


def gpx_root(path: Path, what: str) -> ET.Element:
    """The root ``<gpx>`` element of a GPX 1.0/1.1 file (safely parsed; ``what`` names it in errors).

    Raises
    ------
    FileFormatError
        If the file is not XML, its root is not ``<gpx>`` or its namespace is not GPX's.
    """
    root = parse_xml_file(path, what)
    if local_name(root.tag) != "gpx":
        raise FileFormatError(f"{path}: root element is <{local_name(root.tag)}>, not <gpx>")
    ns = root.tag[1:].split("}", 1)[0] if root.tag.startswith("{") else ""
    if ns and ns not in GPX_NAMESPACES:
        raise FileFormatError(f"{path}: unknown GPX namespace {ns!r}")
    return root


def read_gpx_lonlat(path: str | Path, kind: str = "auto") -> NDArray[np.float64]:
    """Points of a GPX track or route as ``(N, 2)`` longitude/latitude [deg].

    Parameters
    ----------
    path : path
        The GPX file.
    kind : {'auto', 'trk', 'rte'}
        ``'trk'``: track points; ``'rte'``: route points; ``'auto'``: track
        points if there are any, else route points.
    """
    check_choice("GPX point kind", kind, ("auto", "trk", "rte"))
    path = Path(path)
    root = gpx_root(path, "GPX")
    trkpts = iter_local(root, "trkpt")
    rtepts = iter_local(root, "rtept")
    if kind == "trk" or (kind == "auto" and trkpts):
        pts, tag = trkpts, "trkpt"
    else:
        pts, tag = rtepts, "rtept"
    if not pts:
        wanted = {"auto": "track or route points (trkpt/rtept)", "trk": "track points (trkpt)",
                  "rte": "route points (rtept)"}[kind]
        raise FileFormatError(f"{path}: GPX has no {wanted}")
    out = []
    for k, p in enumerate(pts):
        vals = []
        for attr in ("lon", "lat"):
            raw = p.get(attr)
            if raw is None:
                raise FileFormatError(f"{path}: {tag} {k} has no '{attr}' attribute")
            try:
                vals.append(float(raw))
            except ValueError:
                raise FileFormatError(f"{path}: {tag} {k} '{attr}' = {raw!r} is not a number"
                                      ) from None
        out.append(vals)
    if len(out) < 2:
        raise FileFormatError(f"{path}: GPX has {len(out)} {tag}; a route needs at least 2")
    return validate_lonlat(np.asarray(out, dtype=float), f"{path}: {tag}", order="named")


def gpx_document(lonlat_deg: ArrayLike, kind: str = "trk", name: str = "",
                 ele_m: ArrayLike | None = None) -> str:
    """GPX 1.1 text holding one track segment (``kind='trk'``) or one route (``'rte'``).

    Parameters
    ----------
    lonlat_deg : (N, 2) array_like
        Longitude, latitude [deg].
    kind : {'trk', 'rte'}
    name : str
        Track/route name.
    ele_m : (N,) array_like, optional
        Elevations [m] written as ``<ele>``.
    """
    check_choice("GPX kind", kind, ("trk", "rte"))
    ll = validate_lonlat(lonlat_deg, "GPX output", order="named")
    ET.register_namespace("", GPX_NS)

    def q(tag: str) -> str:
        return f"{{{GPX_NS}}}{tag}"

    root = ET.Element(q("gpx"), {"version": "1.1", "creator": "aheadcover"})
    container = ET.SubElement(root, q(kind))
    if name:
        ET.SubElement(container, q("name")).text = name
    parent = ET.SubElement(container, q("trkseg")) if kind == "trk" else container
    ele = None if ele_m is None else np.broadcast_to(np.asarray(ele_m, float), ll.shape[:1])
    for k, (lon, lat) in enumerate(ll):
        pt = ET.SubElement(parent, q("trkpt" if kind == "trk" else "rtept"),
                           {"lat": f"{lat:.{DEG_DECIMALS}f}", "lon": f"{lon:.{DEG_DECIMALS}f}"})
        if ele is not None:
            ET.SubElement(pt, q("ele")).text = f"{ele[k]:.3f}"
    return serialise(root)


def write_gpx(lonlat_deg: ArrayLike, path: str | Path, kind: str = "trk", name: str = "",
              ele_m: ArrayLike | None = None) -> None:
    """Write :func:`gpx_document` to ``path`` atomically."""
    write_text_atomic(path, gpx_document(lonlat_deg, kind, name, ele_m))
