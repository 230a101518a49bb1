"""The main job from every route format a map tool or a logger writes (issue 22, items 3 and 9).

Each file holds the same road in WGS84 at a seeded place on Earth — GeoJSON as geojson.io or
QGIS write it (no CRS mark: RFC 7946), a FeatureCollection with a marker beside the line, a
GPX track logged at 1 Hz, a GPX route of four clicked waypoints, KML, a ``lat,lon`` CSV — and
goes through ``min-speed`` and then ``cover --mission-out`` with no ``--geo`` and no
``--origin``: the answers must be those of the road, and the mission must lie on it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import LineString, MultiPoint

from aheadcover.cli import main
from aheadcover.io.frame import LocalFrame
from aheadcover.io.gpx import write_gpx
from aheadcover.io.kml import write_kml_linestring
from aheadcover.io.lonlat_csv import write_csv_lonlat
from aheadcover.routes.generators import random_route

W, F, V = 400.0, 100.0, 5.0  # the thesis's corridor and camera (ch. 3.5)
#: Mission items per km of route at the default chord error (issue 22's must-show).
MAX_ITEMS_PER_KM = 40.0
COMMON = ["--width", str(W), "--footprint", str(F), "--gv-speed", str(V), "--cell", "8",
          "--d-map", "100"]


def _place(seed: int) -> LocalFrame:
    rng = np.random.default_rng(seed)
    return LocalFrame(float(rng.uniform(-60, 60)), float(rng.uniform(-179, 179)))


def _files(d: Path, seed: int) -> dict[str, tuple[Path, np.ndarray]]:
    """Every format, each with the local points (in the frame at the file's first point)."""
    frame = _place(seed)
    road = random_route(seed, max_curvature_per_m=1.0 / W, length_m=1500.0, lead_in_m=150.0)
    track = road.sample(5.0)  # 1 Hz at 5 m/s
    ll = frame.xy_to_lonlat(track)
    corners = np.array([[0.0, 0.0], [700.0, 0.0], [700.0, 500.0], [1300.0, 900.0]])
    ll4 = frame.xy_to_lonlat(corners)
    feature = {"type": "Feature", "properties": {"name": "road", "stroke": "#555555"},
               "geometry": {"type": "LineString", "coordinates": ll.tolist()}}
    out: dict[str, tuple[Path, np.ndarray]] = {}
    p = d / "map-tool.geojson"
    p.write_text(json.dumps(feature, indent=2))
    out["geojson-feature"] = (p, track)
    p = d / "collection.geojson"
    p.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"marker-symbol": "car"},
         "geometry": {"type": "Point", "coordinates": ll[0].tolist()}}, feature]}))
    out["geojson-collection"] = (p, track)
    p = d / "track.gpx"
    write_gpx(ll, p, kind="trk", name="logged")
    out["gpx-track"] = (p, track)
    p = d / "clicked.gpx"
    write_gpx(ll4, p, kind="rte", name="clicked")
    out["gpx-route-4"] = (p, corners)
    p = d / "road.kml"
    write_kml_linestring(ll, p, name="road")
    out["kml"] = (p, track)
    p = d / "road.csv"
    write_csv_lonlat(ll, p)
    out["csv-latlon"] = (p, track)
    return out


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    code = main([*argv, "--json", *(["--quiet"] if argv[0] != "route" else [])])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


@pytest.mark.parametrize("seed", [3, 8])
@pytest.mark.parametrize("kind", ["geojson-feature", "geojson-collection", "gpx-track",
                                  "gpx-route-4", "kml", "csv-latlon"])
def test_each_format_min_speed_then_a_mission_on_the_road(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str, seed: int) -> None:
    path, local = _files(tmp_path, seed)[kind]
    length = float(np.sum(np.hypot(*np.diff(local, axis=0).T)))
    ms = _run(capsys, "min-speed", "--route", str(path), *COMMON, "--tolerance", "0.5")
    speed = ms["min_uav_speed_mps"]
    # the road's own answer: between the bounds of ch. 3 (not a 0 m route read as metres)
    assert ms["lower_bound_mps"] == pytest.approx(W / F * V)
    assert W / F * V * 0.85 <= speed <= 2 * W / F * V * 1.25, ms
    mission = tmp_path / "m.plan"
    wpl = tmp_path / "m.waypoints"
    cov = _run(capsys, "cover", "--route", str(path), *COMMON, "--uav-speed", f"{speed + 0.5}",
               "--altitude", "60", "--overlap", "0.2", "--mission-out", str(mission))
    assert cov["route_length_m"] == pytest.approx(length, rel=0.03 if kind == "gpx-route-4"
                                                  else 0.005)
    assert cov["coverage_fraction"] >= 0.99
    _run(capsys, "cover", "--route", str(path), *COMMON, "--uav-speed", f"{speed + 0.5}",
         "--altitude", "60", "--overlap", "0.2", "--mission-out", str(wpl))
    # the mission, read as QGroundControl's JSON and by pymavlink, lies in the corridor
    items = json.loads(mission.read_text())["mission"]["items"]
    wps = [i for i in items if i["command"] == 16]
    frame = LocalFrame(*_first_latlon(path, local))
    xy = frame.lonlat_to_xy(np.array([[i["params"][5], i["params"][4]] for i in wps]))
    corridor = LineString(local).buffer(W / 2 + 1.0)
    assert corridor.contains(MultiPoint(xy)), "a waypoint lies off the corridor"
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    n = loader.load(str(wpl))
    assert n >= len(wps)
    # camera triggers every f·(1 − overlap) over the sweeps
    trig = [i["params"][0] for i in items if i["command"] == 206 and i["params"][0] > 0]
    assert trig and all(t == pytest.approx(F * (1 - 0.2)) for t in trig)
    # compact: straight legs one item, arcs the fewest waypoints within 1 m (the default)
    per_km = len(items) / (length / 1000.0)
    assert per_km <= MAX_ITEMS_PER_KM, f"{len(items)} items on {length:.0f} m: {per_km:.1f}/km"


def _first_latlon(path: Path, local: np.ndarray) -> tuple[float, float]:
    """The file's first point (where the CLI puts the local frame), from the file itself."""
    from aheadcover.io.geodetic import read_lonlat

    ll = read_lonlat(path)
    return float(ll[0, 1]), float(ll[0, 0])


def test_a_metre_geojson_is_refused_not_planned_as_degrees(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The issue's case the other way round: metres in an unmarked GeoJSON file."""
    p = tmp_path / "metres.geojson"
    p.write_text(json.dumps({"type": "LineString",
                             "coordinates": [[0, 0], [900, 0], [900, 780]]}))
    code = main(["cover", "--route", str(p), *COMMON, "--uav-speed", "30"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "RFC 7946" in err, err


def test_route_writes_wgs84_for_map_tools_and_reads_back_exactly(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for suffix in (".geojson", ".gpx", ".kml", ".csv"):
        out = tmp_path / f"r400{suffix}"
        data = _run(capsys, "route", "thesis", "--name", "r400", "--origin", "47.37,8.54",
                    "--out", str(out))
        assert data["crs"] == "WGS84" and data["origin"][:2] == [47.37, 8.54]
        ms = _run(capsys, "cover", "--route", str(out), "--width", "400", "--footprint", "100",
                  "--gv-speed", "5", "--uav-speed", "30", "--cell", "8")
        assert ms["route_length_m"] == pytest.approx(2000.0, rel=2e-3)
    code = main(["route", "thesis", "--out", str(tmp_path / "x.gpx")])
    err = capsys.readouterr().err
    assert code == 2 and "--origin" in err and err.count("\n") == 1
