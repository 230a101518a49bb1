"""GPX and KML readers/writers: round trips, an independent GPX parser, and bad input."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.io.geodetic import read_geo_points
from aheadcover.io.gpx import gpx_document, read_gpx_lonlat, write_gpx
from aheadcover.io.kml import KML_NS, KmlDocument, read_kml_lonlat, write_kml_linestring

LL = np.array([[8.5455938, 47.3977419], [8.5471234, 47.3991111], [8.5502222, 47.4010001]])


def _gpx(body: str, ns: str = "http://www.topografix.com/GPX/1/1") -> str:
    return f'<?xml version="1.0"?>\n<gpx xmlns="{ns}" version="1.1" creator="t">{body}</gpx>'


def _pts(tag: str, ll: np.ndarray) -> str:
    return "".join(f'<{tag} lat="{lat!r}" lon="{lon!r}"><ele>400</ele></{tag}>'
                   for lon, lat in ll.tolist())


@pytest.mark.parametrize("kind", ["trk", "rte"])
def test_gpx_round_trip_and_independent_parser(tmp_path: Path, kind: str) -> None:
    gpxpy = pytest.importorskip("gpxpy")
    path = tmp_path / f"r.{kind}.gpx"
    write_gpx(LL, path, kind=kind, name="road", ele_m=[400, 401, 402])
    assert np.allclose(read_gpx_lonlat(path), LL, atol=1e-12)
    g = gpxpy.parse(path.read_text())
    pts = [p for t in g.tracks for s in t.segments for p in s.points] if kind == "trk" else \
        [p for r in g.routes for p in r.points]
    assert np.allclose([[p.longitude, p.latitude] for p in pts], LL, atol=1e-12)
    assert [p.elevation for p in pts] == [400, 401, 402]
    assert (g.tracks if kind == "trk" else g.routes)[0].name == "road"


def test_gpx_reads_segments_in_order_and_prefers_tracks(tmp_path: Path) -> None:
    path = tmp_path / "two.gpx"
    path.write_text(_gpx(f"<wpt lat='1' lon='1'/><rte>{_pts('rtept', LL[::-1])}</rte>"
                         f"<trk><trkseg>{_pts('trkpt', LL[:2])}</trkseg>"
                         f"<trkseg>{_pts('trkpt', LL[2:])}</trkseg></trk>"))
    assert np.array_equal(read_gpx_lonlat(path), LL)
    assert np.array_equal(read_gpx_lonlat(path, kind="rte"), LL[::-1])
    ten = tmp_path / "v10.gpx"
    ten.write_text(_gpx(f"<rte>{_pts('rtept', LL)}</rte>", "http://www.topografix.com/GPX/1/0"))
    assert np.array_equal(read_gpx_lonlat(ten), LL)
    xy, frame = read_geo_points(ten)
    assert frame.lat0_deg == LL[0, 1] and np.allclose(xy[0], 0.0)


@pytest.mark.parametrize(("text", "match"), [
    (_gpx("<wpt lat='47' lon='8'/>"), r"no track or route points \(trkpt/rtept\)"),
    (_gpx(""), "no track or route points"),
    (_gpx(f"<trk><trkseg>{_pts('trkpt', LL[:1])}</trkseg></trk>"), "1 trkpt; a route needs"),
    (_gpx("<trk><trkseg><trkpt lon='8'/><trkpt lat='47' lon='8'/></trkseg></trk>"),
     "trkpt 0 has no 'lat' attribute"),
    (_gpx("<rte><rtept lat='47' lon='8'/><rtept lat='47.1' lon='east'/></rte>"),
     r"rtept 1 'lon' = 'east' is not a number"),
    (_gpx("<rte><rtept lat='147' lon='8'/><rtept lat='47.1' lon='8'/></rte>"),
     r"rtept: position 0 has latitude 147, outside \[-90, 90\]$"),
    (_gpx("<rte><rtept lat='47' lon='188'/><rtept lat='47.1' lon='8'/></rte>"),
     "longitude 188"),
    ("<kml/>", "root element is <kml>, not <gpx>"),
    ("<gpx><trk>", "not well-formed XML"),
    ("", "empty GPX file"),
    ('<gpx xmlns="http://example.com/gpx"/>', "unknown GPX namespace"),
    ('<?xml version="1.0"?><!DOCTYPE gpx [<!ENTITY a "aaaaaaaaaa">]><gpx>&a;</gpx>',
     "DOCTYPE/ENTITY declarations are not accepted"),
    ('<?xml version="1.0"?><!DOCTYPE gpx SYSTEM "file:///etc/passwd"><gpx/>',
     "DOCTYPE/ENTITY declarations are not accepted"),
])
def test_bad_gpx(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.gpx"
    path.write_text(text)
    with pytest.raises(FileFormatError, match=match) as err:
        read_gpx_lonlat(path)
    assert "\n" not in str(err.value)


def test_gpx_kind_and_missing(tmp_path: Path) -> None:
    path = tmp_path / "r.gpx"
    write_gpx(LL, path, kind="rte")
    with pytest.raises(FileFormatError, match=r"no track points \(trkpt\)"):
        read_gpx_lonlat(path, kind="trk")
    with pytest.raises(ParameterError, match="not a valid GPX point kind"):
        read_gpx_lonlat(path, kind="wpt")
    with pytest.raises(FileFormatError, match="GPX file not found"):
        read_gpx_lonlat(tmp_path / "none.gpx")
    with pytest.raises(FileFormatError, match="latitude 95"):
        gpx_document([[8.0, 95.0]])


# ---------------------------------------------------------------------- KML
def _kml(body: str) -> str:
    return f'<?xml version="1.0"?><kml xmlns="{KML_NS}"><Document>{body}</Document></kml>'


def _coords(ll: np.ndarray, alt: bool = True) -> str:
    return " \n ".join(f"{lon!r},{lat!r}" + (",120" if alt else "") for lon, lat in ll.tolist())


def test_kml_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "r.kml"
    write_kml_linestring(LL, path, name="road", alt_m=[1, 2, 3], altitude_mode="absolute",
                         points=[(8.5, 47.4, "start")])
    assert np.allclose(read_kml_lonlat(path), LL, atol=1e-12)
    root = ET.parse(path).getroot()
    ns = {"k": KML_NS}
    assert root.find("k:Document/k:Placemark/k:LineString/k:altitudeMode", ns).text == "absolute"
    assert root.find("k:Document/k:Placemark/k:Point", ns) is not None
    tuples = root.find("k:Document/k:Placemark/k:LineString/k:coordinates", ns).text.split()
    assert [float(t.split(",")[2]) for t in tuples] == [1.0, 2.0, 3.0]
    assert float(tuples[0].split(",")[0]) == pytest.approx(LL[0, 0])  # lon first


def test_kml_reads_nested_linestring_with_and_without_altitude(tmp_path: Path) -> None:
    path = tmp_path / "n.kml"
    path.write_text(_kml(f"<Folder><Placemark><MultiGeometry><LineString><coordinates>"
                         f"{_coords(LL, alt=False)}</coordinates></LineString></MultiGeometry>"
                         f"</Placemark><Placemark><Point><coordinates>8,47</coordinates></Point>"
                         f"</Placemark></Folder>"))
    assert np.array_equal(read_kml_lonlat(path), LL)


@pytest.mark.parametrize(("text", "match"), [
    (_kml(""), r"expected exactly one <LineString>, found 0"),
    (_kml(f"<Placemark><LineString><coordinates>{_coords(LL)}</coordinates></LineString>"
          f"</Placemark><Placemark><LineString><coordinates>{_coords(LL)}</coordinates>"
          "</LineString></Placemark>"), "found 2"),
    (_kml("<Placemark><LineString></LineString></Placemark>"), "has no <coordinates>"),
    (_kml("<Placemark><LineString><coordinates> </coordinates></LineString></Placemark>"),
     r"0 position\(s\)"),
    (_kml("<Placemark><LineString><coordinates>8,47 8;47</coordinates></LineString>"
          "</Placemark>"), "tuple 1 '8;47' is not lon,lat"),
    (_kml("<Placemark><LineString><coordinates>47.39,8.54,0 47.40,95.1,0</coordinates>"
          "</LineString></Placemark>"), r"position 1 has latitude 95.1.*\[latitude, longitude\]"),
    ('<?xml version="1.0"?><!DOCTYPE kml [<!ENTITY x SYSTEM "file:///etc/passwd">]><kml>&x;</kml>',
     "DOCTYPE/ENTITY"),
    ("<gpx/>", "not <kml>"),
])
def test_bad_kml(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.kml"
    path.write_text(text)
    with pytest.raises(FileFormatError, match=match) as err:
        read_kml_lonlat(path)
    assert "\n" not in str(err.value)


def test_kml_builder_validates() -> None:
    doc = KmlDocument("x")
    with pytest.raises(ParameterError, match="not a valid KML altitude mode"):
        doc.add_linestring(LL, altitude_mode="relativeToSea")
    with pytest.raises(FileFormatError, match="latitude -95"):
        doc.add_point(8.0, -95.0)
    assert math.isfinite(float(LL[0, 0]))
