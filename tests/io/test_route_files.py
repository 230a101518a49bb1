import json

import numpy as np
import pytest

from aheadcover.errors import FileFormatError
from aheadcover.io.routes import read_route, write_route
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
        if name.endswith(".geojson"):
            obj = json.loads(p.read_text())
            p.write_text(json.dumps(obj["geometry"]))  # drop the exact pieces
        back = read_route(p)
        assert back.length_m == pytest.approx(route.length_m, rel=1e-3)
        s = np.linspace(0, 1, 500)
        d = np.hypot(*(back.position(s * back.length_m) - route.position(s * route.length_m)).T)
        assert d.max() < 1.0


def test_feature_collection_needs_one_linestring(tmp_path):
    p = tmp_path / "fc.geojson"
    line = {"type": "Feature", "geometry": {"type": "LineString",
                                            "coordinates": [[0, 0], [100, 0]]}}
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
