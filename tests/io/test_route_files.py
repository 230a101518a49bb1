import json

import numpy as np
import pytest

from aheadcover.errors import FileFormatError
from aheadcover.io.frame import LocalFrame
from aheadcover.io.pieces import LOCAL_CRS
from aheadcover.io.routes import read_route, route_file_is_wgs84, write_route
from aheadcover.routes.generators import random_route, spiral


@pytest.mark.parametrize("route", [random_route(3), spiral()])
def test_geojson_round_trip_is_exact(tmp_path, route):
    p = tmp_path / "r.geojson"
    write_route(route, p)
    back = read_route(p)
    s = np.linspace(0, route.length_m, 777)
    assert np.array_equal(back.position(s), route.position(s))
    # other tools see an ordinary LineString sampled every 0.5 m
    obj = json.loads(p.read_text())
    assert obj["geometry"]["type"] == "LineString"
    assert len(obj["geometry"]["coordinates"]) >= route.length_m / 0.5


def test_csv_and_bare_linestring_are_fitted(tmp_path):
    route = random_route(5)
    for name in ("r.csv", "bare.geojson"):
        p = tmp_path / name
        write_route(route, p)
        if name.endswith(".geojson"):  # drop the exact pieces, keep the local-metre mark
            obj = json.loads(p.read_text())
            p.write_text(json.dumps({"type": "Feature", "properties": {"crs": LOCAL_CRS},
                                     "geometry": obj["geometry"]}))
        back = read_route(p)
        assert back.length_m == pytest.approx(route.length_m, rel=1e-3)
        s = np.linspace(0, 1, 500)
        d = np.hypot(*(back.position(s * back.length_m) - route.position(s * route.length_m)).T)
        assert d.max() < 1.0


def test_feature_collection_needs_one_linestring(tmp_path):
    p = tmp_path / "fc.geojson"
    line = {"type": "Feature", "properties": {"crs": LOCAL_CRS},
            "geometry": {"type": "LineString", "coordinates": [[0, 0], [100, 0]]}}
    p.write_text(json.dumps({"type": "FeatureCollection", "features": [line, line]}))
    with pytest.raises(FileFormatError, match="exactly one LineString"):
        read_route(p)
    p.write_text(json.dumps({"type": "FeatureCollection", "features": [line]}))
    assert read_route(p).length_m == pytest.approx(100.0)


def test_unknown_suffix_and_unwritable(tmp_path):
    with pytest.raises(FileFormatError):
        write_route(random_route(1), tmp_path / "r.txt")
    with pytest.raises(FileFormatError):
        write_route(random_route(1), "/proc/forbidden/r.geojson")


def test_read_route_reads_gpx_and_kml_like_the_geo_reader(tmp_path) -> None:
    """Issue 22 item 9: ``read_route('road.gpx')`` used to fail with 'not valid JSON'."""
    from pathlib import Path

    from aheadcover.geometry.route import Route
    from aheadcover.io.frame import LocalFrame
    from aheadcover.io.geodetic import read_geo_route, write_geo_route

    track = Path(__file__).resolve().parents[1] / "data" / "tracks" / "barefoot_munich_x0001-001.gpx"
    route = read_route(track)
    same, _frame = read_geo_route(track)
    assert route.length_m == pytest.approx(same.length_m) and route.length_m > 10_000
    # a KML written from a known route reads back in the frame of its first point
    frame = LocalFrame(47.3977419, 8.5455938, 488.0)
    truth = Route.from_primitives([("straight", 600.0), ("arc", 400.0, 1.0), ("straight", 300.0)])
    kml = tmp_path / "road.kml"
    write_geo_route(truth, frame, kml, spacing_m=5.0)
    back = read_route(kml)
    assert back.length_m == pytest.approx(truth.length_m, rel=0.01)
    assert np.allclose(back.position(0.0), (0.0, 0.0), atol=1e-3)  # its own first point (fitted)


# ------------------------------------------- RFC 7946: GeoJSON is WGS84 unless marked (issue 22)
ORIGINS = [LocalFrame(48.137, 11.575), LocalFrame(-33.86, 151.21, 40.0), LocalFrame(64.1, -21.9)]


def _lonlat(route, frame, spacing=5.0):
    return frame.xy_to_lonlat(route.sample(spacing))


@pytest.mark.parametrize("frame", ORIGINS)
@pytest.mark.parametrize("wrap", ["bare", "feature", "collection", "collection+points", "3d"])
def test_wgs84_geojson_is_read_as_lonlat_without_being_told(tmp_path, frame, wrap):
    """What geojson.io, QGIS and every map tool write: [lon, lat] with no CRS mark."""
    route = random_route(11)
    ll = _lonlat(route, frame)
    coords = [[*p, 12.5] for p in ll.tolist()] if wrap == "3d" else ll.tolist()
    line = {"type": "LineString", "coordinates": coords}
    feat = {"type": "Feature", "properties": {"name": "road"}, "geometry": line}
    doc = {"bare": line, "feature": feat, "3d": feat,
           "collection": {"type": "FeatureCollection", "features": [feat]},
           "collection+points": {"type": "FeatureCollection", "features": [
               {"type": "Feature", "properties": {}, "geometry": {
                   "type": "Point", "coordinates": ll[0].tolist()}}, feat]}}[wrap]
    p = tmp_path / "road.geojson"
    p.write_text(json.dumps(doc))
    assert route_file_is_wgs84(p)
    back = read_route(p)
    assert back.length_m == pytest.approx(route.length_m, rel=2e-3)
    # the same shape, in the frame at the file's first point
    start = route.position(0.0)
    s = np.linspace(0, 1, 300)
    d = np.hypot(*(back.position(s * back.length_m) - (route.position(s * route.length_m)
                                                       - start)).T)
    assert d.max() < 2.0


@pytest.mark.parametrize("suffix", [".geojson", ".gpx", ".kml", ".csv"])
def test_routes_written_with_an_origin_are_wgs84_and_read_back(tmp_path, suffix):
    route, frame = spiral(), ORIGINS[1]
    p = tmp_path / f"r{suffix}"
    write_route(route, p, frame)
    assert route_file_is_wgs84(p)
    if suffix == ".geojson":
        obj = json.loads(p.read_text())
        lon, lat = obj["geometry"]["coordinates"][0][:2]
        assert abs(lat - frame.lat0_deg) < 0.05 and abs(lon - frame.lon0_deg) < 0.05
        from aheadcover.io.geodetic import read_geo_route

        exact, f2 = read_geo_route(p)  # exact pieces in the recorded frame
        assert (f2.lat0_deg, f2.lon0_deg) == (frame.lat0_deg, frame.lon0_deg)
        np.testing.assert_allclose(exact.path.length, route.path.length)
        np.testing.assert_allclose(exact.position(np.linspace(0, route.length_m, 50)),
                                   route.position(np.linspace(0, route.length_m, 50)), atol=1e-9)
    else:
        text = p.read_text()
        assert "x_m" not in text
    back = read_route(p)
    assert back.length_m == pytest.approx(route.length_m, rel=2e-3)


def test_local_metre_files_stay_local(tmp_path):
    route = random_route(4)
    marked = tmp_path / "m.geojson"
    write_route(route, marked)  # no origin: marked as local metres
    assert not route_file_is_wgs84(marked)
    assert read_route(marked).length_m == route.length_m
    legacy = tmp_path / "old.geojson"  # an earlier version's file: pieces, no mark, no origin
    obj = json.loads(marked.read_text())
    del obj["properties"]["crs"]
    legacy.write_text(json.dumps(obj))
    assert not route_file_is_wgs84(legacy)
    assert read_route(legacy).length_m == route.length_m
    csv_local = tmp_path / "xy.csv"
    write_route(route, csv_local)
    assert not route_file_is_wgs84(csv_local)


@pytest.mark.parametrize("coords", [[[0, 0], [1500, 0]], [[200.0, 1990.0], [300.0, 1990.0]],
                                    [[10, 5000, 3.0], [-400, 5000, 3.0]]])
def test_bare_metres_in_geojson_are_refused_with_the_reason(tmp_path, coords):
    p = tmp_path / "metres.geojson"
    p.write_text(json.dumps({"type": "LineString", "coordinates": coords}))
    with pytest.raises(FileFormatError, match="RFC 7946") as err:
        read_route(p)
    assert "\n" not in str(err.value) and "x_m,y_m" in str(err.value)


def test_gpx_and_kml_need_an_origin_to_be_written(tmp_path):
    for suffix in (".gpx", ".kml"):
        with pytest.raises(FileFormatError, match="--origin"):
            write_route(spiral(), tmp_path / f"r{suffix}")


def test_a_local_metre_file_read_as_wgs84_says_it_is_marked_local(tmp_path):
    from aheadcover.io.geodetic import read_geo_route

    p = tmp_path / "m.geojson"
    write_route(random_route(4), p)
    with pytest.raises(FileFormatError, match=r"marked as local metres.*without --geo") as err:
        read_geo_route(p)
    assert "\n" not in str(err.value)
