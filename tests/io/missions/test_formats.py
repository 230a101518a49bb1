"""Mission files (io/missions/formats.py), checked by reading every file back with an
independent, real parser.

* ``.plan``: MAVSDK's C++ QGroundControl importer (fixture ``mavsdk_import``), plus the
  key/type rules of QGroundControl's own loader (``MissionController::_loadJsonMissionFileV2``,
  ``MissionItem::load``, ``PlanMasterController::loadFromFile``) re-stated as a check.
* ``QGC WPL 110``: pymavlink's ``mavwp.MAVWPLoader``.

The "must show" of issue 7: a route drawn in WGS84 near a real place (Zürich) goes in
as GeoJSON and as GPX, is planned in local metres, and comes out as ``.plan`` and WPL
whose waypoints, read back, lie in the corridor, follow the plan's order, and add up
to the plan's distance within 0.1 %.
"""

from __future__ import annotations

import csv
import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from shapely.geometry import LineString, MultiPoint

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.io.camera import preset
from aheadcover.io.frame import LocalFrame
from aheadcover.io.geodetic import read_geo_route
from aheadcover.io.gpx import write_gpx
from aheadcover.io.kml import KML_NS
from aheadcover.io.missions import build as B
from aheadcover.io.missions import formats as F
from aheadcover.io.missions.build import MissionOptions
from aheadcover.io.plans import read_plan_csv, write_plan_csv
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.plan import Plan

from ._helpers import length, polyline_distance

WIDTH_M, GV_MPS, FOOT_M, UAV_MPS = 400.0, 5.0, 100.0, 25.0


# ---------------------------------------------------------------------- helpers
def _plan_checks(plan: Plan, mission: B.Mission, wp_xy: np.ndarray, route: Route,
                 pos_tol_m: float) -> None:
    """Waypoints read back (local metres) against the plan: corridor, order, distance."""
    wps = mission.plan_waypoints()
    assert wp_xy.shape == (len(wps), 2)
    corridor = LineString(route.sample(1.0)).buffer(WIDTH_M / 2)
    assert corridor.contains(MultiPoint(wp_xy)), "a waypoint lies outside the corridor"
    # order and timing: waypoint k is where the plan is at the waypoint's planned time
    t = np.array([w.t_s for w in wps])
    assert np.all(np.diff(t) > 0)
    px, py, _ = plan.pose_at(t)
    assert np.max(np.hypot(px - wp_xy[:, 0], py - wp_xy[:, 1])) < pos_tol_m
    # distances match the local plan within 0.1 %
    assert abs(length(wp_xy) - plan.distance_m) / plan.distance_m < 1e-3
    # every point of the plan is within the chord error (plus read-back rounding)
    dense = plan.sample(2.0)[:, 1:3]
    assert np.max(polyline_distance(dense, wp_xy)) < mission.max_chord_error_m + pos_tol_m


def _wpl_items(path: Path) -> list[Any]:
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    n = loader.load(str(path))
    return [loader.wp(i) for i in range(n)]


def _drawn_road_lonlat() -> np.ndarray:
    """A 2.4 km road north-east out of Zürich-Irchel, drawn in degrees.

    A straight kilometre, a gentle 1.2 km left bend (radius ~1.9 km), then straight —
    vertices every 20 m, as a GPS logger or a map tool would give.
    """
    lat0, lon0 = 47.3977419, 8.5455938
    s = np.arange(0.0, 2400.0 + 1e-9, 20.0)
    heading = np.where(s < 1000.0, 0.0, np.minimum(s - 1000.0, 1200.0) / 1900.0)
    ds = np.diff(s, prepend=0.0)
    east = np.cumsum(ds * np.sin(np.pi / 4 - heading))
    north = np.cumsum(ds * np.cos(np.pi / 4 - heading))
    return np.stack([lon0 + east / (111_320.0 * math.cos(math.radians(lat0))),
                     lat0 + north / 111_132.0], axis=-1)


@pytest.fixture(scope="module")
def road_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    ll = _drawn_road_lonlat()
    d = tmp_path_factory.mktemp("road")
    gj = d / "road.geojson"
    gj.write_text(json.dumps({"type": "Feature", "properties": {"name": "Irchel road"},
                              "geometry": {"type": "LineString", "coordinates": ll.tolist()}}))
    gpx = d / "road.gpx"
    write_gpx(ll, gpx, kind="trk", name="Irchel road")
    return {"geojson": gj, "gpx": gpx}


# ---------------------------------------------------------------------- the must-show
@pytest.fixture(scope="module", params=["geojson", "gpx"])
def road_export(request: pytest.FixtureRequest, road_files: dict[str, Path],
                tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The road read from GeoJSON or GPX, planned, and exported as .plan and WPL."""
    route, frame = read_geo_route(road_files[request.param])
    assert frame.lat0_deg == pytest.approx(47.3977419)
    plan = ConformalPlanner().plan(Corridor(route, WIDTH_M, GV_MPS, FOOT_M), UAV_MPS)
    assert np.any(plan.path.curvature != 0.0)  # the bend gives arcs to chord
    cam = preset("sony-a6000-16mm")
    alt = float(cam.altitude_for_footprint_m(FOOT_M))
    trig = cam.trigger_distance_m(alt)
    out = tmp_path_factory.mktemp(f"export-{request.param}")
    mission = F.export_mission(plan, frame, out / "mission.plan", altitude_m=alt,
                               options=MissionOptions(camera_trigger_m=trig))
    assert F.export_mission(plan, frame, out / "mission.waypoints", altitude_m=alt,
                            options=MissionOptions(camera_trigger_m=trig)
                            ).items == mission.items
    return {"route": route, "frame": frame, "plan": plan, "mission": mission, "alt": alt,
            "plan_path": out / "mission.plan", "wpl_path": out / "mission.waypoints"}


def test_wgs84_route_to_plan_read_back_by_mavsdk(
        road_export: dict[str, Any], mavsdk_import: Callable[[Path, str], list[Any]]) -> None:
    mission, frame, alt = road_export["mission"], road_export["frame"], road_export["alt"]
    got = mavsdk_import(road_export["plan_path"], "px4")  # PX4: no home item inserted
    assert len(got) == len(mission.items)
    assert [g.command for g in got] == [it.command for it in mission.items]
    assert [g.frame for g in got] == [it.frame for it in mission.items]
    assert [g.seq for g in got] == list(range(len(got)))
    for g, it in zip(got, mission.items, strict=True):
        if it.has_position:
            assert g.x == round(it.lat_deg * 1e7) and g.y == round(it.lon_deg * 1e7)
            assert abs(g.x * 1e-7 - it.lat_deg) <= 0.5e-7 + 1e-12
            assert abs(g.y * 1e-7 - it.lon_deg) <= 0.5e-7 + 1e-12
            assert g.z == pytest.approx(alt, rel=1e-6)
        for k in range(4):
            want = it.params[k]
            have = getattr(g, f"param{k + 1}")
            assert (math.isnan(have) and math.isnan(want)) or have == pytest.approx(want,
                                                                                   rel=1e-6)
    nav = [g for g, it in zip(got, mission.items, strict=True) if it.kind in ("waypoint", "wait")]
    xy = frame.lonlat_to_xy(np.array([[g.y * 1e-7, g.x * 1e-7] for g in nav]))
    _plan_checks(road_export["plan"], mission, xy, road_export["route"], pos_tol_m=0.02)


def test_wgs84_route_to_wpl_read_back_by_pymavlink(road_export: dict[str, Any]) -> None:
    mission, frame = road_export["mission"], road_export["frame"]
    rows = _wpl_items(road_export["wpl_path"])  # row 0 = home
    assert len(rows) == len(mission.items) + 1
    home = rows[0]
    assert (home.seq, home.current, home.frame, home.command) == (0, 1, B.MAV_FRAME_GLOBAL, 16)
    assert abs(home.x - mission.home_lat_deg) < 1e-6 and home.z == pytest.approx(frame.alt0_m)
    assert [r.command for r in rows[1:]] == [it.command for it in mission.items]
    assert [r.frame for r in rows[1:]] == [it.frame for it in mission.items]
    for r, it in zip(rows[1:], mission.items, strict=True):
        if it.has_position:
            assert abs(r.x - it.lat_deg) <= 5e-7 + 1e-12 and abs(r.y - it.lon_deg) <= 5e-7 + 1e-12
        assert r.param1 == pytest.approx(it.params[0], abs=5e-7)
    nav_rows = [r for r, it in zip(rows[1:], mission.items, strict=True)
                if it.kind in ("waypoint", "wait")]
    xy = frame.lonlat_to_xy(np.array([[r.y, r.x] for r in nav_rows]))
    _plan_checks(road_export["plan"], mission, xy, road_export["route"], pos_tol_m=0.12)


@pytest.fixture(scope="module")
def csv_export(tmp_path_factory: pytest.TempPathFactory, curved_plan: Plan) -> dict[str, Any]:
    """``aheadcover export --plan plan.csv``: rows in, .plan and WPL out."""
    d = tmp_path_factory.mktemp("csv-export")
    write_plan_csv(curved_plan, d / "plan.csv")
    rows = read_plan_csv(d / "plan.csv")
    frame = LocalFrame(47.3977419, 8.5455938, 488.0)
    out = d / "out"
    mission = F.export_mission(rows, frame, out / "m.plan", altitude_m=100.0,
                               options=MissionOptions(camera_trigger_m=90.0))
    F.export_mission(rows, frame, out / "m.waypoints", altitude_m=100.0,
                     options=MissionOptions(camera_trigger_m=90.0))
    assert sorted(p.name for p in out.iterdir()) == ["m.plan", "m.waypoints"]  # no temp files
    return {"mission": mission, "frame": frame, "out": out}


def test_export_from_plan_csv_read_back_by_mavsdk(
        csv_export: dict[str, Any], curved_route: Route, curved_plan: Plan,
        mavsdk_import: Callable[[Path, str], list[Any]]) -> None:
    mission, frame = csv_export["mission"], csv_export["frame"]
    got = mavsdk_import(csv_export["out"] / "m.plan", "px4")
    assert [g.command for g in got] == [it.command for it in mission.items]
    nav = [g for g, it in zip(got, mission.items, strict=True) if it.kind in ("waypoint", "wait")]
    xy = frame.lonlat_to_xy(np.array([[g.y * 1e-7, g.x * 1e-7] for g in nav]))
    _plan_checks(curved_plan, mission, xy, curved_route, pos_tol_m=0.02)


def test_export_from_plan_csv_read_back_by_pymavlink(
        csv_export: dict[str, Any], curved_route: Route, curved_plan: Plan) -> None:
    mission, frame = csv_export["mission"], csv_export["frame"]
    wpl = _wpl_items(csv_export["out"] / "m.waypoints")[1:]
    assert [r.command for r in wpl] == [it.command for it in mission.items]
    nav = [r for r, it in zip(wpl, mission.items, strict=True) if it.kind in ("waypoint", "wait")]
    xy = frame.lonlat_to_xy(np.array([[r.y, r.x] for r in nav]))
    _plan_checks(curved_plan, mission, xy, curved_route, pos_tol_m=0.12)


def test_geojson_and_gpx_give_the_same_local_route(road_files: dict[str, Path]) -> None:
    r1, f1 = read_geo_route(road_files["geojson"])
    r2, f2 = read_geo_route(road_files["gpx"])
    assert f1 == f2
    assert abs(r1.length_m - r2.length_m) < 1e-3
    assert np.max(np.abs(r1.sample(10.0) - r2.sample(10.0))) < 1e-3


def test_mavsdk_for_ardupilot_inserts_home(tmp_path: Path, zurich: LocalFrame,
                                          straight_plan: Plan,
                                          mavsdk_import: Callable[[Path, str], list[Any]]
                                          ) -> None:
    path = tmp_path / "m.plan"
    mission = F.export_mission(straight_plan, zurich, path, altitude_m=60.0,
                               options=MissionOptions(firmware="ardupilot"))
    got = mavsdk_import(path, "ardupilot")
    assert len(got) == len(mission.items) + 1
    assert got[0].x == round(mission.home_lat_deg * 1e7)
    assert got[0].z == pytest.approx(zurich.alt0_m)
    assert [g.command for g in got[1:]] == [it.command for it in mission.items]


def test_plan_file_follows_qgc_loader_rules(tmp_path: Path, zurich: LocalFrame,
                                            curved_plan: Plan) -> None:
    """QGC's own load rules, re-stated from its source (see docs/missions-format.md)."""
    path = tmp_path / "m.plan"
    F.export_mission(curved_plan, zurich, path, altitude_m=80.0,
                     options=MissionOptions(camera_trigger_m=70.0))
    plan = json.loads(path.read_text())
    # PlanMasterController::loadFromFile + JsonHelper::validateExternalQGCJsonFile
    assert plan["fileType"] == "Plan" and plan["version"] == 1
    assert isinstance(plan["groundStation"], str)
    for key in ("mission", "geoFence", "rallyPoints"):
        assert isinstance(plan[key], dict)
    assert plan["geoFence"] == {"circles": [], "polygons": [], "version": 2}
    assert plan["rallyPoints"] == {"points": [], "version": 2}
    mission = plan["mission"]
    # MissionController::_loadJsonMissionFileV2 (mission version 2)
    assert mission["version"] == 2
    assert isinstance(mission["items"], list) and mission["items"]
    assert isinstance(mission["firmwareType"], int)
    for key in ("vehicleType", "cruiseSpeed", "hoverSpeed", "globalPlanAltitudeMode"):
        assert isinstance(mission[key], int | float)
    home = mission["plannedHomePosition"]
    assert len(home) == 3 and all(isinstance(v, float) for v in home)
    assert home == pytest.approx([zurich.lat0_deg + 0.0013489, zurich.lon0_deg, 488.0], abs=1e-4)
    for seq, item in enumerate(mission["items"], start=1):
        # MissionItem::load: required keys and types; 7 params, first four double or null
        assert item["type"] == "SimpleItem"
        assert isinstance(item["frame"], int) and isinstance(item["command"], int)
        assert isinstance(item["autoContinue"], bool)
        assert item["doJumpId"] == seq
        assert len(item["params"]) == 7
        assert all(p is None or isinstance(p, int | float) for p in item["params"])
        # SimpleMissionItem::load: the altitude keys come all three or none
        alt_keys = {"Altitude", "AltitudeMode", "AMSLAltAboveTerrain"} & set(item)
        assert alt_keys in (set(), {"Altitude", "AltitudeMode", "AMSLAltAboveTerrain"})
        if alt_keys:
            assert item["AltitudeMode"] == 1 and item["frame"] == B.MAV_FRAME_GLOBAL_RELATIVE_ALT
            assert item["Altitude"] == item["params"][6] == 80.0
    assert "NaN" not in path.read_text()


def test_plan_and_wpl_match_each_other(tmp_path: Path, zurich: LocalFrame,
                                       curved_plan: Plan,
                                       mavsdk_import: Callable[[Path, str], list[Any]]) -> None:
    a, b = tmp_path / "m.plan", tmp_path / "m.waypoints"
    options = MissionOptions(camera_trigger_m=50.0)
    F.export_mission(curved_plan, zurich, a, altitude_m=90.0, options=options)
    F.export_mission(curved_plan, zurich, b, altitude_m=90.0, options=options)
    got = mavsdk_import(a, "px4")
    rows = _wpl_items(b)[1:]
    assert [g.command for g in got] == [r.command for r in rows]
    for g, r in zip(got, rows, strict=True):
        assert abs(g.x * 1e-7 - r.x) < 1e-6 and abs(g.y * 1e-7 - r.y) < 1e-6


# ---------------------------------------------------------------------- other formats
def test_geojson_kml_csv_exports(tmp_path: Path, zurich: LocalFrame, curved_plan: Plan) -> None:
    mission = B.mission_items(curved_plan, zurich, 70.0, MissionOptions(camera_trigger_m=40.0))
    wps = mission.plan_waypoints()
    for ext in ("geojson", "kml", "csv"):
        assert F.write_mission(mission, tmp_path / f"m.{ext}") == ext
    gj = json.loads((tmp_path / "m.geojson").read_text())
    line = np.asarray(gj["features"][0]["geometry"]["coordinates"])
    assert gj["features"][0]["properties"]["kind"] == "mission_path"
    assert line.shape == (len(wps), 3) and np.all(line[:, 2] == 70.0)
    assert np.max(np.abs(line[:, 1] - [w.lat_deg for w in wps])) < 1e-9  # [lon, lat] order
    xy = zurich.lonlat_to_xy(line[:, :2])
    assert abs(length(xy) - curved_plan.distance_m) / curved_plan.distance_m < 1e-3
    points = [f for f in gj["features"] if f["geometry"]["type"] == "Point"]
    assert points[0]["properties"]["kind"] == "home"
    assert len(points) == 1 + sum(it.has_position for it in mission.items)

    root = ET.parse(tmp_path / "m.kml").getroot()
    ns = {"k": KML_NS}
    coords = root.find(".//k:LineString/k:coordinates", ns).text.split()
    assert len(coords) == len(wps)
    lon, lat, alt = (float(v) for v in coords[0].split(","))
    assert (lon, lat, alt) == (pytest.approx(wps[0].lon_deg), pytest.approx(wps[0].lat_deg), 70.0)
    assert root.find(".//k:LineString/k:altitudeMode", ns).text == "relativeToGround"

    with (tmp_path / "m.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert tuple(table[0]) == F.CSV_HEADER
    assert len(table) == len(mission.items) + 1 and table[0]["kind"] == "home"
    assert [int(r["command"]) for r in table[1:]] == [it.command for it in mission.items]


def test_format_selection(tmp_path: Path, zurich: LocalFrame, straight_plan: Plan) -> None:
    assert F.format_for_path("x.PLAN") == "qgc-plan"
    assert F.format_for_path("x.waypoints") == "wpl"
    assert F.format_for_path("x.out", "kml") == "kml"
    with pytest.raises(ParameterError, match=r"cannot tell the mission format from '\.out'"):
        F.export_mission(straight_plan, zurich, tmp_path / "x.out", altitude_m=50.0)
    assert not (tmp_path / "x.out").exists()
    with pytest.raises(ParameterError, match="not a valid mission format"):
        F.format_for_path("x.plan", "mavlink")


def test_read_wpl_rejects_foreign_headers(tmp_path: Path, zurich: LocalFrame,
                                          straight_plan: Plan) -> None:
    good = tmp_path / "m.waypoints"
    mission = F.export_mission(straight_plan, zurich, good, altitude_m=50.0)
    assert len(F.read_wpl(good)) == len(mission.items) + 1
    assert good.read_text().splitlines()[0] == "QGC WPL 110"
    bad = tmp_path / "bad.waypoints"
    bad.write_text(good.read_text().replace("QGC WPL 110", "QGC WPL 120", 1))
    with pytest.raises(FileFormatError, match="Unsupported waypoint format 'QGC WPL 120'"):
        F.read_wpl(bad)
    with pytest.raises(FileFormatError, match="not found"):
        F.read_wpl(tmp_path / "none.waypoints")
