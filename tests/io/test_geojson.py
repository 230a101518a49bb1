"""WGS84 GeoJSON: route readers, worlds, any GeoJSON document both ways, and bad-input errors."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Polygon

from aheadcover.errors import FileFormatError
from aheadcover.io.frame import LocalFrame
from aheadcover.io.geojson import (
    geojson_to_local,
    geojson_to_wgs84,
    read_geo_world,
    read_geojson_local,
    read_geojson_lonlat,
    write_geo_world,
    write_geojson_wgs84,
)


# ---------------------------------------------------------------------- bad routes
@pytest.mark.parametrize(("coords", "match"), [
    ([[47.39, 8.54], [47.40, 8.55]], None),  # swapped but both in range: a different place
    ([[120.5, 147.39], [120.6, 147.40]], r"coordinates: position 0 has latitude 147\.39, "
                                         r"outside \[-90, 90\]$"),
    ([[8.54, 95.0], [8.55, 95.1]], r"position 0 has latitude 95.*looks like \[latitude, "
                                   r"longitude\]"),
    ([[200.0, 47.0], [8.0, 47.0]], r"position 0 has longitude 200, outside \[-180, 180\]"),
    ([[8.54, 47.39]], r"1 position\(s\); at least 2"),
    ([], r"0 position\(s\)"),
    ([[8.54, "north"], [8.55, 47.4]], r"coordinates\[0\] must be numbers"),
    ([[8.54], [8.55, 47.4]], r"coordinates\[0\] must be a \[longitude, latitude\]"),
])
def test_bad_geojson_routes(tmp_path: Path, coords: list, match: str | None,
                            write_geojson_line: Callable[..., None]) -> None:
    path = tmp_path / "bad.geojson"
    write_geojson_line(path, coords, "bare")
    if match is None:
        read_geojson_lonlat(path)  # valid numbers: nothing to detect in the file alone
        return
    with pytest.raises(FileFormatError, match=match) as err:
        read_geojson_lonlat(path)
    assert "\n" not in str(err.value)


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


# ---------------------------------------------------------------------- worlds
def test_world_round_trip(tmp_path: Path, zurich: LocalFrame, ring: Callable[..., np.ndarray]
                          ) -> None:
    block = Polygon([(100, 100), (300, 100), (300, 250), (100, 250)],
                    [[(150, 150), (180, 150), (180, 200), (150, 200)]])
    tower = Polygon(ring(30.0) + np.array([1000.0, -500.0]))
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
    assert wgs["aheadcover:origin"] == [zurich.lat0_deg, zurich.lon0_deg, zurich.alt0_m]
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
     r"features\[0\].geometry.coordinates\[1\] must be numbers"),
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
