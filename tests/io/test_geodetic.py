"""LocalFrame round trips, WGS84 route/world readers and writers, and bad-input errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pymap3d
import pytest
from shapely.geometry import Polygon

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.geometry.route import Route
from aheadcover.io.geodetic import (
    LocalFrame,
    geojson_to_local,
    geojson_to_wgs84,
    read_csv_lonlat,
    read_geo_points,
    read_geo_route,
    read_geo_world,
    read_geojson_local,
    read_geojson_lonlat,
    route_to_wgs84_geojson,
    write_geo_route,
    write_geo_world,
    write_geojson_wgs84,
)

ORIGINS = [(47.3977419, 8.5455938, 488.0), (-33.8568, 151.2153, 0.0), (0.0, -78.5, 2850.0),
           (69.65, 18.96, 10.0), (-54.8, -68.3, 0.0)]


def _ring(radius_m: float, n: int = 72) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.stack([radius_m * np.cos(a), radius_m * np.sin(a)], axis=-1)


@pytest.mark.parametrize("origin", ORIGINS)
def test_enu_wgs84_enu_round_trip_within_1mm_over_20km(origin: tuple[float, float, float]) -> None:
    frame = LocalFrame(*origin)
    xy = np.concatenate([_ring(r) for r in (1.0, 1000.0, 10_000.0, 20_000.0)])
    # 3-D: exact inverse pair
    u = np.linspace(-40.0, 300.0, xy.shape[0])
    lat, lon, h = frame.to_geodetic(xy[:, 0], xy[:, 1], u)
    e, n, u2 = frame.to_enu(lat, lon, h)
    assert np.max(np.abs(np.stack([e, n, u2], -1) - np.column_stack([xy, u]))) < 1e-3
    # 2-D on the map surface, both ways
    back = frame.lonlat_to_xy(frame.xy_to_lonlat(xy))
    assert np.max(np.hypot(*(back - xy).T)) < 1e-3
    ll = frame.xy_to_lonlat(xy)
    assert np.max(np.abs(frame.xy_to_lonlat(frame.lonlat_to_xy(ll)) - ll)) < 1e-3 / 111_000


def test_surface_points_are_at_origin_height_and_dropping_u_would_fail(zurich: LocalFrame
                                                                       ) -> None:
    xy = _ring(20_000.0)
    lat, lon = zurich.xy_to_latlon(xy)
    # the surface inverse lands on the ellipsoid height of the origin …
    e, n, u = pymap3d.geodetic2enu(lat, lon, np.full(lat.shape, zurich.alt0_m), *ZURICH3(zurich))
    assert np.max(np.hypot(e - xy[:, 0], n - xy[:, 1])) < 1e-3
    assert np.all(u < -30.0)  # 20 km away the surface is ~31 m below the tangent plane
    # … whereas the tangent-plane inverse (u = 0) would be ~0.1 m off horizontally
    lat0, lon0, _ = zurich.to_geodetic(xy[:, 0], xy[:, 1])
    e0, n0, _ = zurich.to_enu(lat0, lon0)
    assert np.max(np.hypot(e0 - xy[:, 0], n0 - xy[:, 1])) > 0.05


def ZURICH3(frame: LocalFrame) -> tuple[float, float, float]:
    return frame.lat0_deg, frame.lon0_deg, frame.alt0_m


def test_local_distances_match_geodesic_distances(zurich: LocalFrame) -> None:
    # a 20 km east-west line: local length vs. the geodesic on the WGS84 ellipsoid
    xy = np.array([[-10_000.0, 0.0], [10_000.0, 0.0]])
    ll = zurich.xy_to_lonlat(xy)
    lat1, lon1 = math.radians(ll[0, 1]), math.radians(ll[0, 0])
    lat2, lon2 = math.radians(ll[1, 1]), math.radians(ll[1, 0])
    # Vincenty would be overkill: the geodesic is within 1e-6 of the chord here; check the
    # chord through ECEF, an independent computation
    p1 = np.array(pymap3d.geodetic2ecef(math.degrees(lat1), math.degrees(lon1), zurich.alt0_m))
    p2 = np.array(pymap3d.geodetic2ecef(math.degrees(lat2), math.degrees(lon2), zurich.alt0_m))
    chord = float(np.linalg.norm(p2 - p1))
    assert abs(chord - 20_000.0) / 20_000.0 < 1e-5


def test_frame_validation_and_parse() -> None:
    assert LocalFrame.parse("47.5, 8.25") == LocalFrame(47.5, 8.25)
    assert LocalFrame.parse("47.5,8.25,400").alt0_m == 400.0
    with pytest.raises(ParameterError, match=r"latitude 120 is outside.*swapped"):
        LocalFrame(120.0, 47.0)
    with pytest.raises(ParameterError, match="longitude 200"):
        LocalFrame(47.0, 200.0)
    with pytest.raises(ParameterError, match="LAT,LON"):
        LocalFrame.parse("47.5")
    with pytest.raises(ParameterError, match="numbers"):
        LocalFrame.parse("north,east")
    with pytest.raises(ParameterError, match="finite"):
        LocalFrame(float("nan"), 8.0)


# ---------------------------------------------------------------------- routes in
def _drawn_route_lonlat() -> np.ndarray:
    """A road-like polyline near Zürich drawn in degrees (not through LocalFrame)."""
    lat0, lon0 = 47.3977419, 8.5455938
    s = np.linspace(0.0, 1500.0, 61)
    north = s
    east = 150.0 * np.sin(s / 500.0)
    return np.stack([lon0 + east / (111_320.0 * math.cos(math.radians(lat0))),
                     lat0 + north / 111_132.0], axis=-1)


def _write_geojson(path: Path, coords: list[list[float]], wrap: str = "feature") -> None:
    geom = {"type": "LineString", "coordinates": coords}
    obj: dict = geom
    if wrap == "feature":
        obj = {"type": "Feature", "properties": {}, "geometry": geom}
    elif wrap == "collection":
        obj = {"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {}, "geometry": {"type": "Point",
                                                               "coordinates": coords[0]}},
            {"type": "Feature", "properties": {}, "geometry": geom}]}
    path.write_text(json.dumps(obj))


@pytest.mark.parametrize("wrap", ["bare", "feature", "collection"])
def test_geojson_route_in_local_metres(tmp_path: Path, wrap: str) -> None:
    ll = _drawn_route_lonlat()
    path = tmp_path / "road.geojson"
    _write_geojson(path, ll.tolist(), wrap)
    xy, frame = read_geo_points(path)
    assert (frame.lat0_deg, frame.lon0_deg) == (ll[0, 1], ll[0, 0])
    assert np.allclose(xy[0], 0.0)
    # against pymap3d directly
    e, n, _ = pymap3d.geodetic2enu(ll[:, 1], ll[:, 0], 0.0, ll[0, 1], ll[0, 0], 0.0)
    assert np.max(np.hypot(xy[:, 0] - e, xy[:, 1] - n)) < 1e-6
    # the drawing's own scale: north extent ~1500 m (the crude degree scale is within 0.5 %)
    assert abs(xy[-1, 1] - 1500.0) < 8.0
    route, _ = read_geo_route(path)
    assert isinstance(route, Route)
    assert abs(route.length_m - np.hypot(*np.diff(xy, axis=0).T).sum()) < 2.0


def test_csv_route_with_named_columns(tmp_path: Path) -> None:
    ll = _drawn_route_lonlat()
    path = tmp_path / "road.csv"
    path.write_text("name,Longitude,Latitude\n" + "".join(
        f"p{i},{float(lon)!r},{float(lat)!r}\n" for i, (lon, lat) in enumerate(ll)))
    assert np.array_equal(read_csv_lonlat(path), ll)
    origin = LocalFrame(47.39, 8.54)
    xy, frame = read_geo_points(path, origin)
    assert frame is origin
    assert np.allclose(frame.xy_to_lonlat(xy), ll, atol=1e-11)


def test_written_route_reads_back(tmp_path: Path, zurich: LocalFrame, curved_route: Route
                                  ) -> None:
    for ext in ("geojson", "gpx", "kml", "csv"):
        path = tmp_path / f"route.{ext}"
        write_geo_route(curved_route, zurich, path, spacing_m=5.0)
        xy, _ = read_geo_points(path, zurich)
        expect = curved_route.sample(5.0)
        assert xy.shape == expect.shape
        assert np.max(np.hypot(*(xy - expect).T)) < 1e-3, ext  # 1e-9 deg written
    feat = route_to_wgs84_geojson(curved_route, zurich)
    assert feat["properties"]["aheadcover:origin"] == [*ZURICH3(zurich)]
    # the GeoJSON export records its frame: read back without --origin, same local metres
    xy, frame = read_geo_points(tmp_path / "route.geojson")
    assert frame == zurich
    assert np.max(np.hypot(*(xy - curved_route.sample(5.0)).T)) < 1e-3


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize(("coords", "match"), [
    ([[47.39, 8.54], [47.40, 8.55]], None),  # swapped but both in range: a different place
    ([[120.5, 147.39], [120.6, 147.40]], r"coordinates: position 0 has latitude 147\.39, "
                                         r"outside \[-90, 90\]$"),
    ([[8.54, 95.0], [8.55, 95.1]], r"position 0 has latitude 95.*looks like \[latitude, "
                                   r"longitude\]"),
    ([[200.0, 47.0], [8.0, 47.0]], r"position 0 has longitude 200, outside \[-180, 180\]"),
    ([[8.54, 47.39]], r"1 position\(s\); at least 2"),
    ([], r"0 position\(s\)"),
    ([[8.54, "north"], [8.55, 47.4]], r"coordinates\[0\] must hold numbers"),
    ([[8.54], [8.55, 47.4]], r"coordinates\[0\] must be a \[longitude, latitude\]"),
])
def test_bad_geojson_routes(tmp_path: Path, coords: list, match: str | None) -> None:
    path = tmp_path / "bad.geojson"
    _write_geojson(path, coords, "bare")
    if match is None:
        read_geojson_lonlat(path)  # valid numbers: nothing to detect in the file alone
        return
    with pytest.raises(FileFormatError, match=match) as err:
        read_geojson_lonlat(path)
    assert "\n" not in str(err.value)


def test_swap_detected_against_the_origin(tmp_path: Path, zurich: LocalFrame) -> None:
    # [lat, lon] pairs near Zürich read as [lon, lat] land in Somalia: caught by the origin
    path = tmp_path / "swapped.geojson"
    _write_geojson(path, [[47.3977, 8.5456], [47.3990, 8.5460]])
    with pytest.raises(FileFormatError, match=r"km from the origin.*latitude and longitude look "
                                              r"swapped"):
        read_geo_points(path, zurich)
    far = tmp_path / "far.geojson"
    _write_geojson(far, [[2.35, 48.85], [2.36, 48.86]])  # Paris, 490 km: allowed
    read_geo_points(far, zurich)
    _write_geojson(far, [[-0.12, 51.5], [-0.13, 51.5]])  # London
    with pytest.raises(FileFormatError, match="wrong origin"):
        read_geo_points(far, zurich)


@pytest.mark.parametrize(("text", "match"), [
    ("", "not valid JSON"),
    ("{\"type\": \"Point\", \"coordinates\": [8, 47]}", "'Point' is not a LineString"),
    ("[1, 2]", "not a GeoJSON object"),
    ('{"type": "FeatureCollection", "features": []}', "found 0"),
    ('{"type": "Feature", "geometry": null}', "geometry must be a LineString"),
    ('{"type": "LineString", "coordinates": [[0, 0], [1, 1]], "crs": {"type": "name", '
     '"properties": {"name": "EPSG:2056"}}}', "not WGS84"),
])
def test_bad_geojson_files(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.geojson"
    path.write_text(text)
    with pytest.raises(FileFormatError, match=match):
        read_geojson_lonlat(path)


@pytest.mark.parametrize(("text", "match"), [
    ("x,y\n1,2\n3,4\n", "must name one latitude column"),
    ("lat,lon\n47.1,8.1\n", r"1 point\(s\)"),
    ("lat,lon\n47.1,8.1\n47.2,east\n", "line 3: lat and lon must be numbers"),
    ("lat,lon\n147.1,8.1\n47.2,8.2\n", "position 0 has latitude 147.1"),
    ("", "is empty"),
])
def test_bad_csv(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(FileFormatError, match=match):
        read_csv_lonlat(path)


def test_unknown_extension_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match=r"unknown WGS84 route file type '\.shp'"):
        read_geo_points(tmp_path / "x.shp")
    with pytest.raises(FileFormatError, match="route file not found"):
        read_geo_points(tmp_path / "x.geojson")


# ---------------------------------------------------------------------- worlds
def test_world_round_trip(tmp_path: Path, zurich: LocalFrame) -> None:
    block = Polygon([(100, 100), (300, 100), (300, 250), (100, 250)],
                    [[(150, 150), (180, 150), (180, 200), (150, 200)]])
    tower = Polygon(_ring(30.0) + np.array([1000.0, -500.0]))
    path = tmp_path / "world.geojson"
    write_geo_world([block, tower], zurich, path)
    obj = json.loads(path.read_text())
    assert [f["geometry"]["type"] for f in obj["features"]] == ["Polygon", "Polygon"]
    ext = np.asarray(obj["features"][0]["geometry"]["coordinates"][0])
    assert np.array_equal(ext[0], ext[-1])
    polys, frame = read_geo_world(path, zurich)
    assert frame is zurich
    for a, b in zip(polys, [block, tower], strict=True):
        assert a.hausdorff_distance(b) < 1e-3  # m, from the 1e-9 deg rounding
        assert len(a.interiors) == len(b.interiors)
    # without an origin: the one recorded in the file …
    assert read_geo_world(path)[1] == zurich
    # … and in a file from elsewhere, the first vertex
    del obj["aheadcover:origin"]
    path.write_text(json.dumps(obj))
    polys2, frame2 = read_geo_world(path)
    assert np.allclose(polys2[0].exterior.coords[0], 0.0, atol=1e-6)
    assert frame2.alt0_m == 0.0


@pytest.mark.parametrize(("geom", "match"), [
    ({"type": "LineString", "coordinates": [[8, 47], [8.1, 47]]}, "a world holds only Polygon"),
    ({"type": "Polygon", "coordinates": [[[8, 47], [8.1, 47], [8.1, 47.1], [8.0, 47.1]]]},
     "must end where it starts"),
    ({"type": "Polygon", "coordinates": [[[8, 47], [8.1, 47], [8, 47]]]},
     r"3 position\(s\); at least 4"),
    ({"type": "Polygon", "coordinates": [[[8, 47], [8.1, 47.1], [8.1, 47], [8, 47.1], [8, 47]]]},
     "not a valid polygon"),
    ({"type": "Polygon", "coordinates": [[[8, 47], [8.1, 47], [8.1, 95.5], [8, 47]]]},
     r"coordinates\[0\]: position 2 has latitude 95.5"),
    ({"type": "Polygon", "coordinates": []}, "non-empty list of linear rings"),
])
def test_bad_worlds(tmp_path: Path, geom: dict, match: str) -> None:
    path = tmp_path / "world.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": geom}]}))
    with pytest.raises(FileFormatError, match=match):
        read_geo_world(path)


# ---------------------------------------------------------------------- any GeoJSON document
def _local_world_doc() -> dict:
    """A world in the local-metre layout of selective.environment (kinds in properties)."""
    return {"type": "FeatureCollection", "aheadcover": {"format": "world", "name": "w"},
            "features": [
                {"type": "Feature", "properties": {"kind": "boundary"}, "geometry": {
                    "type": "Polygon", "coordinates": [[[0, 0], [3000, 0], [3000, 2000],
                                                        [0, 2000], [0, 0]]]}},
                {"type": "Feature", "properties": {"kind": "obstacle", "id": 0}, "geometry": {
                    "type": "Polygon", "coordinates": [[[500, 500], [600, 500], [600, 650],
                                                        [500, 500]]]}},
                {"type": "Feature", "properties": {"kind": "start"},
                 "geometry": {"type": "Point", "coordinates": [10.0, 1990.0]}},
                {"type": "Feature", "properties": {"kind": "route", "aheadcover:pieces": [
                    [10, 1990, 0, 0, 100]]}, "geometry": {
                        "type": "LineString", "coordinates": [[10, 1990, 5.0], [110, 1990, 5.0]]}},
                {"type": "Feature", "properties": {}, "geometry": {
                    "type": "GeometryCollection", "geometries": [
                        {"type": "MultiPoint", "coordinates": [[1, 2], [3, 4]]}]}}]}


def test_any_geojson_document_round_trips(tmp_path: Path, zurich: LocalFrame) -> None:
    doc = _local_world_doc()
    wgs = geojson_to_wgs84(doc, zurich)
    assert wgs["aheadcover:origin"] == [*ZURICH3(zurich)]
    assert "aheadcover:pieces" not in wgs["features"][3]["properties"]  # local-metre pieces
    assert wgs["features"][3]["geometry"]["coordinates"][0][2] == 5.0  # altitude kept
    lon, lat = wgs["features"][2]["geometry"]["coordinates"]
    assert (lat, lon) == pytest.approx(tuple(zurich.xy_to_lonlat([[10.0, 1990.0]])[0][::-1]))
    path = tmp_path / "world.geojson"
    write_geojson_wgs84(doc, zurich, path)
    back, frame = read_geojson_local(path)  # origin recorded in the file
    assert frame == zurich
    assert back["aheadcover"] == doc["aheadcover"] and "aheadcover:origin" not in back
    for f_in, f_out in zip(doc["features"], back["features"], strict=True):
        assert f_out["properties"].get("kind") == f_in["properties"].get("kind")

    def flat(c: object) -> list:
        return [c] if not isinstance(c[0], list) else [p for x in c for p in flat(x)]

    for k in range(4):
        a = np.asarray(flat(doc["features"][k]["geometry"]["coordinates"]), float)[:, :2]
        b = np.asarray(flat(back["features"][k]["geometry"]["coordinates"]), float)[:, :2]
        assert np.max(np.abs(a - b)) < 1e-3
    gc = back["features"][4]["geometry"]["geometries"][0]["coordinates"]
    assert np.allclose(gc, [[1, 2], [3, 4]], atol=1e-3)
    # another origin given explicitly wins over the recorded one
    other = LocalFrame(47.40, 8.55)
    _, f2 = geojson_to_local(json.loads(path.read_text()), other)
    assert f2 is other


@pytest.mark.parametrize(("doc", "match"), [
    ({"type": "Feature", "properties": {}, "geometry": {"type": "Point",
                                                       "coordinates": [8.5, 147.0]}},
     r"feature.geometry.coordinates: position 0 has latitude 147"),
    ({"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": {
        "type": "LineString", "coordinates": [[8.5, 47.3], [8.5, "n"]]}}]},
     r"features\[0\].geometry.coordinates\[1\] must hold numbers"),
    ({"type": "Feature", "geometry": {"type": "Circle", "coordinates": [8, 47]}},
     "unknown geometry type 'Circle'"),
    ({"type": "FeatureCollection", "features": [{"type": "Point"}]}, "is not a Feature"),
    ({"type": "FeatureCollection", "features": []}, "no positions"),
    ({"type": "Point", "coordinates": [8.5, 47.3], "aheadcover:origin": [147, 8]},
     "aheadcover:origin.*latitude 147"),
])
def test_bad_geojson_documents(doc: dict, match: str) -> None:
    origin = None if ("origin" in match or "no positions" in match) else LocalFrame(47.3, 8.5)
    with pytest.raises(FileFormatError, match=match):
        geojson_to_local(doc, origin)
    if origin is not None and "latitude" in match:  # without an origin: the first position
        with pytest.raises(FileFormatError, match="first position: position 0 has latitude"):
            geojson_to_local(doc)
