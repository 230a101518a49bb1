"""Every file reader, fed structured-but-wrong files, raises only AheadcoverError (one line).

Valid documents come from aheadcover's own writers (small ones, so that a mutation often hits
the structure and each example is fast); :mod:`._mutate` corrupts them. A reader may accept
a mutated file (many mutations leave a usable file) — the property is only that nothing but
an :class:`~aheadcover.errors.AheadcoverError` with a one-line message escapes.
"""

from __future__ import annotations

import functools
import json
import math
import sqlite3
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from aheadcover.geometry.route import Route
from aheadcover.io import camera, geodetic, geojson, gpx, kml, missions, plans, routes
from aheadcover.io.frame import LocalFrame
from aheadcover.optw import io as optw_io
from aheadcover.optw.generate import random_small_instance
from aheadcover.optw.instance import OPTWInstance
from aheadcover.selective.environment import Environment
from aheadcover.selective.graph import SelectiveGraph

from ._mutate import (
    Scratch,
    corrupted_text,
    examples,
    expect_clean_failure,
    file_bytes,
    json_file_bytes,
    mutated_json,
    weird_value,
)

DATA = Path(__file__).parents[1] / "optw" / "data"
SCRATCH = Scratch()
FRAME = LocalFrame(47.3769, 8.5417, 408.0)


def _route() -> Route:
    return Route.from_primitives([("straight", 60.0), ("arc", 200.0, math.pi / 3), ("straight", 40.0)])


@functools.cache
def route_geojson() -> dict[str, Any]:
    return routes.route_to_geojson(_route(), spacing_m=20.0)


@functools.cache
def route_csv() -> str:
    p = SCRATCH.dir / "valid_route.csv"
    routes.write_route(_route(), p, spacing_m=20.0)
    return p.read_text()


@functools.cache
def geo_route_text(suffix: str) -> str:
    p = SCRATCH.dir / f"valid_geo{suffix}"
    geodetic.write_geo_route(_route(), FRAME, p, spacing_m=25.0)
    return p.read_text()


@functools.cache
def geo_world() -> dict[str, Any]:
    from shapely.geometry import Polygon, box

    polys = [box(10, 10, 60, 40), Polygon([(100, 0), (150, 20), (120, 70)],
                                           [[(115, 20), (125, 20), (120, 30)]])]
    return geojson.world_to_wgs84_geojson(polys, FRAME)


@functools.cache
def plan_csv() -> str:
    rows = ["t_s,x_m,y_m,heading_rad"] + [f"{t:.6f},{5 * t:.6f},{t:.6f},0.100000000"
                                          for t in np.linspace(0.0, 10.0, 6)]
    return "\n".join(rows) + "\n"


@functools.cache
def environment_doc() -> dict[str, Any]:
    from ._mutate import small_world

    return small_world().to_geojson()


@functools.cache
def graph_doc() -> dict[str, Any]:
    from aheadcover.selective.pipeline import SelectiveParams, build_selective_graph

    from ._mutate import small_world

    res = build_selective_graph(small_world(), SelectiveParams(d_m=150.0, cell_m=10.0, step_m=20.0))
    return res.graph.to_dict()


@functools.cache
def optw_doc() -> dict[str, Any]:
    return random_small_instance(4, seed=1, n_finish=2).to_dict()


@functools.cache
def optw_text() -> str:
    # the first 6 customers of c101 (header N patched), a small but real benchmark file
    lines = (DATA / "c101.txt").read_text().splitlines()
    head = lines[0].split()
    head[2] = "6"
    return "\n".join([" ".join(head), lines[1], *lines[2:9]]) + "\n"


@functools.cache
def wpl_text() -> str:
    p = SCRATCH.dir / "valid.waypoints"
    rows = np.array([[0.0, 0.0, 0.0, 0.0], [10.0, 50.0, 0.0, 0.0], [20.0, 50.0, 50.0, 1.57]])
    missions.export_mission(rows, FRAME, p, altitude_m=40.0)
    return p.read_text()


@functools.cache
def track_text(kind: str) -> str:
    """A small valid GV track: CSV ``t_s,x_m,y_m``, CSV ``t_s,lat,lon`` or GPX with times."""
    t = np.arange(0.0, 12.0, 2.0)
    xy = np.column_stack([5.0 * t, 0.3 * t])
    if kind == "xy":
        return "t_s,x_m,y_m\n" + "".join(f"{a:g},{x:.3f},{y:.3f}\n"
                                          for a, (x, y) in zip(t, xy, strict=True))
    lonlat = FRAME.xy_to_lonlat(xy)
    if kind == "latlon":
        return "t_s,lat,lon\n" + "".join(f"{a:g},{la:.7f},{lo:.7f}\n"
                                          for a, (lo, la) in zip(t, lonlat, strict=True))
    pts = "".join(f'<trkpt lat="{la:.7f}" lon="{lo:.7f}"><time>2026-12-24T10:00:{int(a):02d}Z'
                  "</time></trkpt>" for a, (lo, la) in zip(t, lonlat, strict=True))
    return ('<?xml version="1.0"?><gpx version="1.1" creator="t" '
            'xmlns="http://www.topografix.com/GPX/1/1"><trk><trkseg>' + pts
            + "</trkseg></trk></gpx>")


# ---------------------------------------------------------------------- local-metre routes
@examples(60)
@given(data=json_file_bytes(route_geojson()))
def test_read_route_geojson(data: bytes) -> None:
    expect_clean_failure(routes.read_route, SCRATCH.write(data, "route.geojson"))


@examples(40)
@given(data=file_bytes(route_csv()))
def test_read_route_csv(data: bytes) -> None:
    expect_clean_failure(routes.read_route, SCRATCH.write(data, "route.csv"))


# ---------------------------------------------------------------------- WGS84 routes
@examples(60)
@given(data=json_file_bytes(json.loads(geo_route_text(".geojson"))),
       origin=st.sampled_from([None, FRAME]))
def test_read_geo_route_geojson(data: bytes, origin: LocalFrame | None) -> None:
    expect_clean_failure(geodetic.read_geo_route, SCRATCH.write(data, "geo.geojson"), origin)


@examples(40)
@given(suffix=st.sampled_from([".csv", ".gpx", ".kml"]), data=st.data())
def test_read_geo_route_text_formats(suffix: str, data: st.DataObject) -> None:
    raw = data.draw(file_bytes(geo_route_text(suffix)))
    path = SCRATCH.write(raw, "geo" + suffix)
    expect_clean_failure(geodetic.read_geo_route, path)


@examples(30)
@given(data=file_bytes(geo_route_text(".gpx")), kind=st.sampled_from(["auto", "trk", "rte"]))
def test_read_gpx(data: bytes, kind: str) -> None:
    expect_clean_failure(gpx.read_gpx_lonlat, SCRATCH.write(data, "track.gpx"), kind)


@examples(30)
@given(data=file_bytes(geo_route_text(".kml")))
def test_read_kml(data: bytes) -> None:
    expect_clean_failure(kml.read_kml_lonlat, SCRATCH.write(data, "line.kml"))


@examples(40)
@given(data=json_file_bytes(geo_world()), origin=st.sampled_from([None, FRAME]))
def test_read_geo_world(data: bytes, origin: LocalFrame | None) -> None:
    expect_clean_failure(geojson.read_geo_world, SCRATCH.write(data, "world.geojson"), origin)


@examples(40)
@given(doc=st.one_of(mutated_json(geo_world()), mutated_json(json.loads(geo_route_text(".geojson"))),
                     weird_value()))
def test_geojson_to_local(doc: Any) -> None:
    expect_clean_failure(geojson.geojson_to_local, doc)


@examples(30)
@given(doc=st.one_of(mutated_json(environment_doc()), weird_value()))
def test_geojson_to_wgs84(doc: Any) -> None:
    expect_clean_failure(geojson.geojson_to_wgs84, doc, FRAME)


@examples(30)
@given(text=st.one_of(st.text(max_size=30), st.sampled_from(
    ["47,8", "47,8,400", "nan,8", "91,8", "8,200", "1e400,0", "47,8,inf", ",", "47;8"])))
def test_local_frame_parse(text: str) -> None:
    expect_clean_failure(LocalFrame.parse, text)


# ---------------------------------------------------------------------- plans, missions
@examples(40)
@given(data=file_bytes(plan_csv()))
def test_read_plan_csv(data: bytes) -> None:
    expect_clean_failure(plans.read_plan_csv, SCRATCH.write(data, "plan.csv"))


@examples(30)
@given(data=file_bytes(wpl_text()))
def test_read_wpl(data: bytes) -> None:
    expect_clean_failure(missions.read_wpl, SCRATCH.write(data, "m.waypoints"))


@examples(40)
@given(rows=st.one_of(
    st.lists(st.lists(st.sampled_from([0.0, 1.0, 5.0, -3.0, 1e9, math.nan, math.inf, 1e308]),
                      min_size=4, max_size=4), min_size=0, max_size=5),
    weird_value()),
    altitude=st.sampled_from([40.0, 0.0, -5.0, math.nan, math.inf, 1e9]),
    fmt=st.sampled_from(["qgc-plan", "wpl", "geojson", "kml", "csv"]))
def test_export_mission_rows(rows: Any, altitude: float, fmt: str) -> None:
    expect_clean_failure(missions.export_mission, rows, FRAME, SCRATCH.dir / "mission.out", fmt,
                         altitude_m=altitude)


# ---------------------------------------------------------------------- camera
NUMS = st.one_of(st.none(), st.sampled_from([0.0, -1.0, 1e-300, 1e300, math.nan, math.inf, 60.0,
                                             179.9, 180.0, 360.0]),
                 st.floats(allow_nan=True, allow_infinity=True))


@examples(60)
@given(hfov=NUMS, vfov=NUMS, sensor=st.sampled_from([None, "nope", *camera.SENSOR_PRESETS]),
       altitude=NUMS, footprint=NUMS)
def test_camera_resolution(hfov: float | None, vfov: float | None, sensor: str | None,
                           altitude: float | None, footprint: float | None) -> None:
    cam = expect_clean_failure(camera.resolve_camera, hfov, vfov, sensor)
    expect_clean_failure(camera.resolve_footprint, cam, altitude, footprint)
    if cam is not None and altitude is not None:
        expect_clean_failure(cam.trigger_distance_m, altitude, 0.5)


# ---------------------------------------------------------------------- scenario files
@examples(60)
@given(data=st.one_of(corrupted_text(__import__("aheadcover.cli.scenario").cli.scenario.EXAMPLE),
                      st.binary(max_size=40)))
def test_scenario_argv(data: bytes) -> None:
    from aheadcover.cli import build_parser
    from aheadcover.cli.scenario import scenario_argv

    expect_clean_failure(scenario_argv, SCRATCH.write(data, "scenario.toml"), build_parser())


# ---------------------------------------------------------------------- selective worlds, graphs
@examples(40)
@given(data=json_file_bytes(environment_doc()))
def test_environment_load(data: bytes) -> None:
    expect_clean_failure(Environment.load, SCRATCH.write(data, "world_local.geojson"))


@examples(40)
@given(doc=st.one_of(mutated_json(graph_doc()), weird_value()))
def test_selective_graph_from_dict(doc: Any) -> None:
    expect_clean_failure(SelectiveGraph.from_dict, doc)


@examples(25)
@given(data=json_file_bytes(graph_doc()))
def test_selective_graph_load_json(data: bytes) -> None:
    expect_clean_failure(SelectiveGraph.load_json, SCRATCH.write(data, "graph.json"))


# ---------------------------------------------------------------------- OPTW instances
@examples(60)
@given(data=file_bytes(optw_text()))
def test_read_optw(data: bytes) -> None:
    expect_clean_failure(optw_io.read_optw, SCRATCH.write(data, "c101.txt"))


@examples(40)
@given(doc=st.one_of(mutated_json(optw_doc()), weird_value()))
def test_optw_from_dict(doc: Any) -> None:
    expect_clean_failure(OPTWInstance.from_dict, doc)


@examples(25)
@given(data=json_file_bytes(optw_doc()))
def test_optw_load_json(data: bytes) -> None:
    expect_clean_failure(OPTWInstance.load_json, SCRATCH.write(data, "inst.json"))


# ---------------------------------------------------------------------- result store
def _valid_store(path: Path) -> None:
    from aheadcover.experiments.store import ResultStore, TrialRecord

    path.unlink(missing_ok=True)
    for extra in ("-wal", "-shm"):
        Path(str(path) + extra).unlink(missing_ok=True)
    with ResultStore(path) as s:
        s.record_many([TrialRecord("e", "h", k, {"a": k}, "ok", {"x": 1.0 * k}, code_version="v",
                                   finished_at="2026-01-01T00:00:00") for k in range(3)])


SQL_MUTATIONS = st.sampled_from([
    ("UPDATE meta SET value = ? WHERE key = 'schema_version'", "value"),
    ("UPDATE trials SET params = ? WHERE seed = 1", "value"),
    ("UPDATE trials SET result = ? WHERE seed = 2", "value"),
    ("UPDATE trials SET seed = ? WHERE seed = 0", "value"),
    ("UPDATE trials SET wall_time_s = ? WHERE seed = 0", "value"),
    ("UPDATE trials SET attempts = ? WHERE seed = 0", "value"),
    ("UPDATE trials SET status = ? WHERE seed = 0", "value"),
    ("DROP TABLE meta", None),
    ("DROP TABLE trials", None),
])
SQL_VALUES = st.one_of(st.sampled_from(["x", "", "{", "[1]", "null", "1e400", "NaN", "99", "-1"]),
                       st.none(), st.integers(-5, 5), st.floats(allow_nan=True), st.text(max_size=5),
                       st.binary(max_size=4))


def _read_store(path: Path) -> None:
    from aheadcover.cli.experiments import results_show
    from aheadcover.experiments.store import ResultStore

    with ResultStore(path, create=False) as s:
        s.records()
        s.summary("e")
        s.table()
        s.export_csv(path.with_suffix(".csv"))
    results_show(str(path), None)


@examples(40)
@given(mutation=SQL_MUTATIONS, value=SQL_VALUES, cut=st.none() | st.integers(0, 8192),
       junk=st.none() | st.binary(min_size=1, max_size=32))
def test_result_store(mutation: tuple[str, str | None], value: Any, cut: int | None,
                      junk: bytes | None) -> None:
    path = SCRATCH.dir / "store.sqlite"
    _valid_store(path)
    sql, kind = mutation
    db = sqlite3.connect(path)
    try:
        db.execute(sql, (value,) if kind else ())
    except sqlite3.IntegrityError:  # e.g. a duplicate key: not a file a store can hold
        db.close()
        assume(False)
    db.commit()
    db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    db.close()
    if cut is not None or junk is not None:
        raw = path.read_bytes()
        cut = len(raw) if cut is None else min(cut, len(raw))
        path.write_bytes(raw[:cut] + (junk or b"") + raw[cut + len(junk or b""):])
    expect_clean_failure(_read_store, path)


@examples(30)
@given(doc=mutated_json({"experiment": "e", "param_hash": "h", "seed": 1, "params": {"a": 1},
                         "status": "ok", "result": {"x": 2.0}}))
def test_trial_record_from_dict(doc: Any) -> None:
    from aheadcover.experiments.store import TrialRecord

    assume(isinstance(doc, dict))  # the argument is a Mapping by contract
    expect_clean_failure(TrialRecord.from_dict, doc)


def test_result_store_damaged_page() -> None:
    """A store whose header is intact but whose table pages are garbage (found by atheris)."""
    path = SCRATCH.dir / "damaged.sqlite"
    _valid_store(path)
    raw = bytearray(path.read_bytes())
    assert len(raw) > 4096 + 200
    raw[4096:] = bytes((k * 37 + 11) % 256 for k in range(len(raw) - 4096))
    path.write_bytes(bytes(raw))
    from aheadcover.errors import FileFormatError
    from aheadcover.experiments.store import ResultStore, TrialRecord

    with pytest.raises(FileFormatError, match=r"damaged|not an aheadcover result store"):
        _read_store(path)

    def write() -> None:
        with ResultStore(path) as s:
            s.record(TrialRecord("e", "h", 9, {}, "ok", {}))

    expect_clean_failure(write)


#: A WGS84 CSV (found by atheris) whose one misplaced longitude makes the least-squares spline
#: oscillate: its fitted length was 1e15 m and the fit tried to allocate 2.6 PiB.
OSCILLATING_CSV = """\
lat,lon
47.376900000,8.541700000
47.376900000,8.541964815
47.376899999,8.542229631
47.376899997,8.542494446
47.376912158,8.188457028
47.376948478,8.543105153
47.377008468,8.543400171
47.377091316,8.543682942
47.377195902,8.543949643
47.377320812,8.544196666
47.377464356,8.544420672
47.377624593,8.544618631
47.377799358,8.544787867
"""


def test_oscillating_spline_is_a_route_error() -> None:
    from aheadcover.errors import FileFormatError

    path = SCRATCH.write(OSCILLATING_CSV.encode(), "oscillating.csv")
    with pytest.raises(FileFormatError, match="oscillates"):
        geodetic.read_geo_route(path)


# ---------------------------------------------------------------------- GV tracks (live)
@examples(40)
@given(kind=st.sampled_from(["xy", "latlon", "gpx"]), data=st.data())
def test_read_track(kind: str, data: st.DataObject) -> None:
    from aheadcover.live.track import read_track

    raw = data.draw(file_bytes(track_text(kind)))
    path = SCRATCH.write(raw, "track.gpx" if kind == "gpx" else "track.csv")
    expect_clean_failure(read_track, path)
