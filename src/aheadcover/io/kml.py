"""KML 2.2 LineStrings in and out (WGS84 degrees).

KML ``<coordinates>`` hold whitespace-separated ``lon,lat[,alt]`` tuples (OGC KML
2.2, §16.9). Reading requires exactly one ``<LineString>`` in the file (so that
a route is never picked silently from several); elevations are ignored.
Files are parsed with :func:`aheadcover.io.safe_xml.parse_xml_file` (DOCTYPE
and entities rejected). Writing produces KML 2.2 (``http://www.opengis.net/kml/2.2``),
atomically.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import FileFormatError, check_choice
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.frame import DEG_DECIMALS, validate_lonlat
from aheadcover.io.safe_xml import iter_local, local_name, parse_xml_file, serialise

KML_NS = "http://www.opengis.net/kml/2.2"
#: KML altitude modes (OGC KML 2.2 ``kml:altitudeModeEnumType``).
ALTITUDE_MODES = ("clampToGround", "relativeToGround", "absolute")


def parse_coordinates(text: str | None, where: str) -> NDArray[np.float64]:
    """``"lon,lat[,alt] lon,lat[,alt] …"`` → ``(N, 3)`` array (alt NaN where absent)."""
    out = []
    for k, tup in enumerate((text or "").split()):
        parts = tup.split(",")
        if len(parts) not in (2, 3):
            raise FileFormatError(f"{where}: tuple {k} {tup[:40]!r} is not lon,lat[,alt]")
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            raise FileFormatError(f"{where}: tuple {k} {tup[:40]!r} holds a non-number") from None
        out.append(vals + [float("nan")] * (3 - len(vals)))
    return np.asarray(out, dtype=float).reshape(-1, 3)


def read_kml_lonlat(path: str | Path) -> NDArray[np.float64]:
    """The one LineString of a KML file as ``(N, 2)`` longitude/latitude [deg]."""
    path = Path(path)
    root = parse_xml_file(path, "KML")
    if local_name(root.tag) != "kml":
        raise FileFormatError(f"{path}: root element is <{local_name(root.tag)}>, not <kml>")
    lines = iter_local(root, "LineString")
    if len(lines) != 1:
        raise FileFormatError(f"{path}: expected exactly one <LineString>, found {len(lines)}")
    coords = [c for c in lines[0] if isinstance(c.tag, str) and local_name(c.tag) == "coordinates"]
    if not coords:
        raise FileFormatError(f"{path}: the <LineString> has no <coordinates>")
    where = f"{path}: LineString coordinates"
    pts = parse_coordinates(coords[0].text, where)
    if pts.shape[0] < 2:
        raise FileFormatError(f"{where}: {pts.shape[0]} position(s); a route needs at least 2")
    return validate_lonlat(pts[:, :2], where, order="lonlat")


def _coord_text(lonlat_deg: NDArray[np.float64], alt_m: NDArray[np.float64] | None) -> str:
    d = DEG_DECIMALS
    if alt_m is None:
        return " ".join(f"{lon:.{d}f},{lat:.{d}f}" for lon, lat in lonlat_deg)
    return " ".join(f"{lon:.{d}f},{lat:.{d}f},{a:.3f}"
                    for (lon, lat), a in zip(lonlat_deg, alt_m, strict=True))


class KmlDocument:
    """A small KML 2.2 document builder (``Document`` of ``Placemark`` elements)."""

    def __init__(self, name: str = "", description: str = "") -> None:
        ET.register_namespace("", KML_NS)
        self.root = ET.Element(self._q("kml"))
        self.doc = ET.SubElement(self.root, self._q("Document"))
        if name:
            ET.SubElement(self.doc, self._q("name")).text = name
        if description:
            ET.SubElement(self.doc, self._q("description")).text = description

    @staticmethod
    def _q(tag: str) -> str:
        return f"{{{KML_NS}}}{tag}"

    def _placemark(self, name: str, description: str) -> ET.Element:
        pm = ET.SubElement(self.doc, self._q("Placemark"))
        if name:
            ET.SubElement(pm, self._q("name")).text = name
        if description:
            ET.SubElement(pm, self._q("description")).text = description
        return pm

    def add_linestring(self, lonlat_deg: ArrayLike, name: str = "", description: str = "",
                       alt_m: ArrayLike | None = None,
                       altitude_mode: str = "clampToGround") -> None:
        """Add a LineString placemark (``alt_m`` [m] in ``altitude_mode``)."""
        check_choice("KML altitude mode", altitude_mode, ALTITUDE_MODES)
        ll = validate_lonlat(lonlat_deg, "KML output", order="lonlat")
        alt = None if alt_m is None else np.broadcast_to(np.asarray(alt_m, float), ll.shape[:1])
        ls = ET.SubElement(self._placemark(name, description), self._q("LineString"))
        ET.SubElement(ls, self._q("tessellate")).text = "1"
        ET.SubElement(ls, self._q("altitudeMode")).text = altitude_mode
        ET.SubElement(ls, self._q("coordinates")).text = _coord_text(ll, alt)

    def add_point(self, lon_deg: float, lat_deg: float, name: str = "", description: str = "",
                  alt_m: float | None = None, altitude_mode: str = "clampToGround") -> None:
        """Add a Point placemark."""
        check_choice("KML altitude mode", altitude_mode, ALTITUDE_MODES)
        ll = validate_lonlat([[lon_deg, lat_deg]], "KML output", order="lonlat")
        pt = ET.SubElement(self._placemark(name, description), self._q("Point"))
        ET.SubElement(pt, self._q("altitudeMode")).text = altitude_mode
        ET.SubElement(pt, self._q("coordinates")).text = _coord_text(
            ll, None if alt_m is None else np.asarray([alt_m], float))

    def text(self) -> str:
        """The document as indented KML text with an XML declaration."""
        return serialise(self.root)

    def write(self, path: str | Path) -> None:
        """Write :meth:`text` to ``path`` atomically."""
        write_text_atomic(path, self.text())


def write_kml_linestring(lonlat_deg: ArrayLike, path: str | Path, name: str = "",
                         alt_m: ArrayLike | None = None,
                         altitude_mode: str = "clampToGround",
                         points: Sequence[tuple[float, float, str]] = ()) -> None:
    """Write one LineString (and optional named points ``(lon, lat, name)``) to KML."""
    doc = KmlDocument(name)
    doc.add_linestring(lonlat_deg, name=name, alt_m=alt_m, altitude_mode=altitude_mode)
    for lon, lat, pname in points:
        doc.add_point(lon, lat, pname)
    doc.write(path)
