"""The command line as a user meets it: JSON on stdout, one-line errors, exit statuses."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from aheadcover.cli import main


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def route_file(tmp_path, capsys):
    p = tmp_path / "r.geojson"
    code, out, _ = run(capsys, "route", "s-curve", "--radius", "300", "--length", "900",
                       "--out", str(p), "--json")
    assert code == 0 and json.loads(out)["length_m"] == pytest.approx(900.0)
    return p


COMMON = ("--width", "400", "--footprint", "100", "--gv-speed", "5")


def test_cover_json_has_the_documented_keys(route_file, tmp_path, capsys):
    plan = tmp_path / "plan.csv"
    png = tmp_path / "cov.png"
    code, out, err = run(capsys, "cover", "--route", str(route_file), *COMMON, "--uav-speed",
                         "30", "--cell", "4", "--json", "--plan-out", str(plan), "--plot",
                         str(png))
    assert code == 0, err
    data = json.loads(out)  # exactly one JSON object
    for key in ("coverage_fraction", "cells_total", "cells_expired", "cells_unseen",
                "uav_distance_m", "gv_distance_m", "planner"):
        assert key in data
    assert data["cells_total"] == data["cells_covered"] + data["cells_expired"] + data[
        "cells_unseen"]
    assert png.stat().st_size > 10_000
    # the plan CSV rows are <= 0.5 m of flight apart and start with the header
    from aheadcover.io.plans import read_plan_csv

    rows = read_plan_csv(plan)
    step = np.hypot(*np.diff(rows[:, 1:3], axis=0).T)
    assert step.max() <= 0.5 + 1e-5  # CSV rounds to micrometres
    assert data["plan_rows"] == rows.shape[0]


def test_plan_csv_reproduces_coverage_independently(route_file, tmp_path, capsys):
    """Anyone can re-check coverage from plan.csv: sample it, test the footprint."""
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.io.plans import read_plan_csv
    from aheadcover.io.routes import read_route
    from aheadcover.simulation.raster import rasterize

    plan = tmp_path / "plan.csv"
    _code, out, _ = run(capsys, "cover", "--route", str(route_file), *COMMON, "--uav-speed", "35",
                       "--cell", "10", "--json", "--plan-out", str(plan))
    data = json.loads(out)
    rows = read_plan_csv(plan)
    ras = rasterize(Corridor(read_route(route_file), 400, 5, 100), 10.0)
    seen = np.full(ras.n_cells, np.inf)
    for t, x, y, h in rows:
        a = (ras.x - x) * np.cos(h) + (ras.y - y) * np.sin(h)
        b = -(ras.x - x) * np.sin(h) + (ras.y - y) * np.cos(h)
        hit = (np.abs(a) <= 50) & (np.abs(b) <= 50) & np.isinf(seen)
        seen[hit] = t
    frac = np.mean(seen <= ras.expiry_s + 0.5 / 35)
    assert frac == pytest.approx(data["coverage_fraction"], abs=0.002)


def test_min_speed_and_bounds(route_file, capsys):
    code, out, _ = run(capsys, "min-speed", "--route", str(route_file), *COMMON, "--cell", "8",
                       "--tolerance", "0.5", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["lower_bound_mps"] == 20.0 and d["upper_bound_mps"] == 40.0
    assert 20.0 <= d["min_uav_speed_mps"] <= 40.0
    code, out, _ = run(capsys, "bounds", "known", *COMMON, "--json")
    assert json.loads(out) == {"lower_bound_mps": 20.0, "upper_bound_mps": 40.0,
                               "lower_ratio": 4.0, "upper_ratio": 8.0}


@pytest.mark.parametrize("argv, needle", [
    (["cover", "--route", "missing.geojson", *COMMON, "--uav-speed", "20"], "not found"),
    (["cover", "--route", "x", "--width", "-4", "--footprint", "1", "--gv-speed", "1",
      "--uav-speed", "1"], "width must be a finite number > 0"),
    (["cover", "--route", "x", "--width", "nan", "--footprint", "1", "--gv-speed", "1",
      "--uav-speed", "1"], "width must be a finite number > 0"),
    (["cover", "--route", "x", *COMMON, "--uav-speed", "0"], "uav-speed must be"),
    (["cover", "--route", "x", *COMMON, "--uav-speed", "20", "--planner", "magic"],
     "invalid choice"),
    (["min-speed", "--route", "x", *COMMON, "--required-coverage", "2"], "(0, 1]"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_is_one_line_and_exit_2(argv, needle, capsys):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and needle in err
    assert "Traceback" not in err


@pytest.mark.parametrize("content, needle", [
    ("", "not valid JSON"),
    ('{"type": "Point", "coordinates": [0, 0]}', "not a LineString"),
    ('{"type": "LineString", "coordinates": [[0, 0]]}', "at least 2 points"),
    ('{"type": "LineString", "coordinates": [[0, 0], [0, 0]]}', "2 distinct points"),
    ('{"type": "LineString", "coordinates": [[0, 0], ["a", 1]]}', "must be numbers"),
])
def test_bad_route_files(tmp_path, capsys, content, needle):
    p = tmp_path / "bad.geojson"
    p.write_text(content)
    code, out, err = run(capsys, "cover", "--route", str(p), *COMMON, "--uav-speed", "20")
    assert code == 2 and out == "" and needle in err and err.count("\n") == 1


def test_bad_csv_route(tmp_path, capsys):
    p = tmp_path / "bad.csv"
    p.write_text("x,y\n0,0\n1,1\n")
    code, _, err = run(capsys, "cover", "--route", str(p), *COMMON, "--uav-speed", "20")
    assert code == 2 and "x_m and y_m" in err


def test_footprint_wider_than_corridor_is_handled_as_the_thesis_says(route_file, capsys):
    code, out, _ = run(capsys, "cover", "--route", str(route_file), "--width", "80",
                       "--footprint", "100", "--gv-speed", "5", "--uav-speed", "5", "--cell",
                       "4", "--json")
    assert code == 0 and json.loads(out)["coverage_fraction"] > 0.99
    code, out, _ = run(capsys, "bounds", "known", "--width", "80", "--footprint", "100",
                       "--gv-speed", "5", "--json")
    assert json.loads(out)["upper_bound_mps"] == 5.0


def test_curvature_warning_is_one_line(tmp_path, capsys):
    p = tmp_path / "tight.geojson"
    assert main(["route", "arc", "--radius", "100", "--out", str(p)]) == 0
    capsys.readouterr()
    code, out, err = run(capsys, "cover", "--route", str(p), *COMMON, "--uav-speed", "40",
                         "--cell", "8", "--json")
    assert code == 0 and json.loads(out)["curvature_violations"] == 1
    assert err.count("\n") == 1 and "warning: route leaves the curvature class" in err


def test_real_process_json_is_clean(route_file):
    """A fresh interpreter: --json stdout parses, nothing else on stdout, no traceback."""
    p = subprocess.run([sys.executable, "-m", "aheadcover", "cover", "--route", str(route_file),
                        *COMMON, "--uav-speed", "30", "--cell", "8", "--json"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    json.loads(p.stdout)
    p = subprocess.run([sys.executable, "-m", "aheadcover", "cover", "--route", "/nonexistent",
                        *COMMON, "--uav-speed", "30"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "Traceback" not in p.stderr and p.stderr.count("\n") == 1


def test_mission_out_and_export_read_back_with_pymavlink(route_file, tmp_path, capsys):
    from pymavlink import mavutil, mavwp

    plan_csv = tmp_path / "plan.csv"
    mission = tmp_path / "m.plan"
    code, out, err = run(capsys, "cover", "--route", str(route_file), *COMMON, "--uav-speed", "30",
                         "--cell", "8", "--json", "--plan-out", str(plan_csv), "--mission-out",
                         str(mission), "--origin", "47.397,8.545", "--altitude", "120")
    assert code == 0, err
    d = json.loads(out)
    assert d["mission"]["items"] > 10 and json.loads(mission.read_text())["fileType"] == "Plan"
    # waypoint legs follow the plan within 0.1 %
    assert d["mission"]["waypoint_distance_m"] == pytest.approx(d["uav_distance_m"], rel=1e-3)
    wpl = tmp_path / "m.waypoints"
    code, out, err = run(capsys, "export", "--plan", str(plan_csv), "--origin", "47.397,8.545",
                         "--altitude", "120", "--out", str(wpl), "--json")
    assert code == 0, err
    loader = mavwp.MAVWPLoader()
    n = loader.load(str(wpl))
    cmds = [loader.wp(i).command for i in range(n)]
    assert cmds.count(mavutil.mavlink.MAV_CMD_NAV_WAYPOINT) >= 10
    assert mavutil.mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH in cmds
    lat = [loader.wp(i).x for i in range(1, n) if loader.wp(i).command == 16]
    assert all(47.38 < v < 47.42 for v in lat)


def test_mission_needs_origin(route_file, tmp_path, capsys):
    code, _, err = run(capsys, "cover", "--route", str(route_file), *COMMON, "--uav-speed", "30",
                       "--cell", "8", "--mission-out", str(tmp_path / "m.plan"))
    assert code == 2 and "--origin" in err and err.count("\n") == 1


def test_selective_world_and_graph(tmp_path, capsys):
    world = tmp_path / "w.geojson"
    code, out, err = run(capsys, "selective", "world", "--obstacles", "30", "--seed", "2",
                         "--out", str(world), "--json")
    assert code == 0, err
    assert json.loads(out)["start_finish_distance_m"] == pytest.approx(3000.0)
    graph = tmp_path / "g.json"
    code, out, err = run(capsys, "selective", "graph", "--world", str(world), "--out", str(graph),
                         "--cell", "10", "--json", "--quiet")
    assert code == 0, err
    d = json.loads(out)
    for key in ("hidden_cells", "hidden_area_m2", "polygons", "sweep_lines", "vertices", "edges"):
        assert key in d
    assert d["vertices"] == 2 * d["sweep_lines"] + 2
    assert d["hidden_area_m2"] == pytest.approx(d["hidden_cells"] * 100.0)
    assert graph.exists()
    code, _, err = run(capsys, "selective", "graph", "--world", str(tmp_path / "none.geojson"))
    assert code == 2 and err.count("\n") == 1
    pytest.importorskip("pyvispoly", reason="the cgal extra (pyvispoly) is not installed")
    code, out, err = run(capsys, "selective", "graph", "--world", str(world), "--cell", "10",
                         "--visibility", "cgal", "--json", "--quiet")
    assert code == 0, err
    cgal = json.loads(out)
    for key in ("hidden_cells", "sweep_lines", "vertices", "edges"):
        assert cgal[key] == d[key], key


def test_animate_writes_a_gif_of_the_run(route_file, tmp_path, capsys):
    from PIL import Image

    gif = tmp_path / "run.gif"
    code, out, err = run(capsys, "animate", "--route", str(route_file), *COMMON, "--uav-speed",
                         "30", "--cell", "10", "--frames", "12", "--out", str(gif), "--json")
    assert code == 0, err
    assert json.loads(out)["frames"] == 12
    im = Image.open(gif)
    assert im.n_frames == 12 and im.size[0] >= 400
    # the last frame shows more dark (seen) pixels than the first
    im.seek(0)
    first = np.asarray(im.convert("L"))
    im.seek(11)
    last = np.asarray(im.convert("L"))
    assert (last < 100).sum() > (first < 100).sum() + 1000


def test_scenario_run_reproduces_the_flag_run_bit_for_bit(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["init", "--out", "scenario.toml"]) == 0
    capsys.readouterr()
    code, out_a, err = run(capsys, "run", "scenario.toml")
    assert code == 0, err
    plan_a = (tmp_path / "out" / "plan.csv").read_bytes()
    code, out_b, err = run(capsys, "cover", "--route", "route.geojson", "--width",
                           "400", "--footprint", "100", "--gv-speed", "5", "--d-map", "500",
                           "--uav-speed", "32", "--planner", "conformal", "--orientation",
                           "heading", "--cell", "2", "--plot", "out/coverage.png",
                           "--plan-out", "out/plan.csv", "--view-out", "out/run.html",
                           "--json")
    assert code == 0, err
    assert out_a == out_b
    assert (tmp_path / "out" / "plan.csv").read_bytes() == plan_a
    assert main(["init", "--out", "scenario.toml"]) == 2  # refuses to overwrite


def test_a_scenario_runs_under_its_own_memory_limit(tmp_path, capsys, monkeypatch):
    """``max_memory`` in a scenario limits its command as the flag does (it used to be checked
    and then ignored: only ``run``'s own limit applied)."""
    monkeypatch.chdir(tmp_path)
    assert main(["init", "--out", "scenario.toml"]) == 0
    capsys.readouterr()
    text = (tmp_path / "scenario.toml").read_text()
    text = re.sub(r"(?m)^cell = .*$", "cell = 0.5", text) + '\nmax_memory = "64M"\n'
    (tmp_path / "scenario.toml").write_text(text)
    code, _, err = run(capsys, "run", "scenario.toml")
    assert code == 2 and "needs about" in err and "64" in err, err


def test_a_scenario_command_with_a_time_limit_runs(tmp_path, capsys):
    """``optw solve`` reads the command's start for its time limit; through ``run`` it crashed
    with an AttributeError (the start was set on ``run``'s namespace only)."""
    inst = Path(__file__).parent / "optw" / "data" / "pr01.txt"
    (tmp_path / "s.toml").write_text(f'command = "optw"\naction = "solve"\nfile = "{inst}"\n'
                                     'backend = "heuristic"\ntime_limit = 2\njson = true\n')
    code, out, err = run(capsys, "run", str(tmp_path / "s.toml"))
    assert code == 0, err
    assert json.loads(out)["score"] > 0


def test_results_export_format_follows_the_extension(tmp_path, capsys):
    pytest.importorskip("pyarrow")
    store = tmp_path / "r.sqlite"
    code, _, err = run(capsys, "sweep", "noop", "--trials", "3", "--store", str(store),
                       "--executor", "inline", "--quiet")
    assert code == 0, err
    code, out, err = run(capsys, "results", "export", "--store", str(store), "--out",
                         str(tmp_path / "rows.parquet"), "--json")
    assert code == 0, err
    assert json.loads(out)["format"] == "parquet"
    assert (tmp_path / "rows.parquet").read_bytes()[:4] == b"PAR1"


@pytest.mark.parametrize("body, needle", [
    ('command = "cover"\nwidht = 4\n', "unknown key 'widht'"),
    ('command = "cover"\nroute = "r.geojson"\nwidth = "wide"\n', "key 'width'"),
    ('command = "cover"\nplanner = "magic"\nroute = "r"\n', "key 'planner' must be one of"),
    ('command = "cover"\njson = "yes"\n', "key 'json' must be true or false"),
    ('command = "fly"\n', "key 'command' must be one of"),
    ('command = "cover"\nwidth = [1, 2]\n', "must be a string or a number"),
    ('command = ', "not valid TOML"),
])
def test_bad_scenarios_name_the_key(tmp_path, capsys, body, needle):
    p = tmp_path / "s.toml"
    p.write_text(body)
    code, out, err = run(capsys, "run", str(p))
    assert code == 2 and out == "" and needle in err and err.count("\n") == 1


def test_wgs84_gpx_route_with_a_camera_preset_to_a_qgc_plan(tmp_path, capsys):
    """A GPX track near a real place, the footprint from altitude + sensor, a .plan out."""
    from aheadcover.io.camera import resolve_camera, resolve_footprint
    from aheadcover.io.frame import LocalFrame
    from aheadcover.io.gpx import write_gpx
    from aheadcover.routes.generators import thesis_route

    frame = LocalFrame(47.397, 8.545)
    route = thesis_route("r600")
    lonlat = frame.xy_to_lonlat(route.sample(2.0))
    gpx = tmp_path / "road.gpx"
    write_gpx(lonlat, gpx)
    _, f = resolve_footprint(resolve_camera(sensor="sony-a6000-16mm"), 120.0, None)
    mission = tmp_path / "m.plan"
    code, out, err = run(capsys, "cover", "--route", str(gpx), "--width", "400", "--gv-speed",
                         "5", "--uav-speed", "40", "--altitude", "120", "--sensor",
                         "sony-a6000-16mm", "--cell", "8", "--mission-out", str(mission),
                         "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["footprint_m"] == pytest.approx(f)
    assert d["gv_distance_m"] == pytest.approx(route.length_m, rel=2e-3)
    plan = json.loads(mission.read_text())
    home = plan["mission"]["plannedHomePosition"]
    assert home[0] == pytest.approx(47.397, abs=0.01) and home[1] == pytest.approx(8.545, abs=0.01)


def test_footprint_or_camera_is_needed(route_file, capsys):
    code, _, err = run(capsys, "cover", "--route", str(route_file), "--width", "400",
                       "--gv-speed", "5", "--uav-speed", "30")
    assert code == 2 and "footprint" in err and err.count("\n") == 1


def test_mp4_needs_ffmpeg_or_says_so(route_file, tmp_path, capsys):
    import shutil

    out = tmp_path / "run.mp4"
    code, _, err = run(capsys, "animate", "--route", str(route_file), *COMMON, "--uav-speed",
                       "30", "--cell", "10", "--frames", "4", "--out", str(out))
    if shutil.which("ffmpeg") is None:
        assert code == 2 and "ffmpeg" in err and not out.exists()
    else:
        assert code == 0 and out.stat().st_size > 1000


def test_optw_solve_benchmark_instance(capsys):
    """pr01 (Cordeau et al., m = 1): best-known score 308, proven optimal by the labelling DP."""
    from pathlib import Path

    pr01 = Path(__file__).parent / "optw" / "data" / "pr01.txt"
    code, out, err = run(capsys, "optw", "solve", str(pr01), "--backend", "dp", "--time-limit",
                         "60", "--json", "--quiet")
    assert code == 0, err
    d = json.loads(out)
    assert d["score"] == 308 and d["status"] == "optimal" and d["gap"] == 0
    assert d["route"][0] == 0 and d["route"][-1] == 0
    assert len(d["arrival_times"]) == len(d["route"])
    code, _, err = run(capsys, "optw", "solve", str(pr01) + ".missing")
    assert code == 2 and err.count("\n") == 1


def test_selective_graph_of_a_wgs84_world_equals_the_local_one(tmp_path, capsys, monkeypatch):
    from aheadcover.io.frame import LocalFrame
    from aheadcover.io.geojson import geojson_to_wgs84

    local = tmp_path / "w.geojson"
    assert main(["selective", "world", "--obstacles", "25", "--seed", "4", "--out",
                 str(local)]) == 0
    geo = tmp_path / "w_wgs84.geojson"
    doc = geojson_to_wgs84(json.loads(local.read_text()), LocalFrame(47.397, 8.545))
    geo.write_text(json.dumps(doc[0] if isinstance(doc, tuple) else doc))
    capsys.readouterr()
    _, out_a, _ = run(capsys, "selective", "graph", "--world", str(local), "--cell", "10",
                      "--json", "--quiet")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    code, out_b, err = run(capsys, "selective", "graph", "--world", str(geo), "--geo",
                           "--origin", "47.397,8.545", "--cell", "10", "--json", "--quiet")
    assert code == 0, err
    assert list((tmp_path / "tmp").iterdir()) == []  # the projected world is removed
    a, b = json.loads(out_a), json.loads(out_b)
    for k in ("hidden_cells", "polygons", "sweep_lines", "vertices", "edges"):
        assert a[k] == b[k]


def test_sweep_resumes_and_results_export(tmp_path, capsys):
    store = tmp_path / "r.sqlite"
    code, out, err = run(capsys, "sweep", "noop", "--trials", "12", "--store", str(store),
                         "--executor", "inline", "--json", "--quiet")
    assert code == 0, err
    code, out, err = run(capsys, "sweep", "noop", "--trials", "20", "--store", str(store),
                         "--executor", "inline", "--json", "--quiet")
    d = json.loads(out)
    assert code == 0 and json.dumps(d).count("12") >= 1  # 12 already stored, 8 run
    code, out, _ = run(capsys, "results", "export", "noop", "--store", str(store), "--out",
                       str(tmp_path / "r.csv"), "--json")
    assert code == 0 and json.loads(out)["rows"] == 20
    code, _, err = run(capsys, "results", "export", "--store", str(store))
    assert code == 2 and "--out" in err


@pytest.mark.parametrize("name", ["x\x1cy", "a\nb", "tab\there\u2028"])
def test_error_messages_stay_one_line_whatever_the_input(capsys, name):
    """Errors echo file names; a control character in one (``\\x1c`` splits lines for
    ``str.splitlines``; found by the long CLI fuzz) is escaped, not written raw."""
    code, _out, err = run(capsys, "run", name)
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith("aheadcover: error: scenario file")
    assert all(repr(c)[1:-1] in err for c in name if not c.isprintable())


def test_the_vehicle_choices_are_the_mission_builders_vehicles():
    from aheadcover.cli.known import VEHICLES, mission_vehicle
    from aheadcover.io.missions.build import VEHICLE_TYPES

    assert sorted(mission_vehicle(v) for v in VEHICLES) == sorted(VEHICLE_TYPES)


def test_cover_writes_a_fixed_wing_mission(tmp_path, capsys):
    """``--vehicle fixed-wing`` was offered but refused by the writer after all the planning
    (issue 22 item 2): the mission is a fixed wing's, its waits loiters (MAV_CMD 19)."""
    route = tmp_path / "r.csv"
    route.write_text("x_m,y_m\n0,0\n600,0\n")
    mission = tmp_path / "m.plan"
    code, _out, err = run(capsys, "cover", "--route", str(route), "--width", "200",
                         "--footprint", "100", "--gv-speed", "5", "--uav-speed", "200",
                         "--cell", "10", "--altitude", "100", "--origin", "47.4,8.5",
                         "--vehicle", "fixed-wing", "--mission-out", str(mission), "--json")
    assert code == 0, err
    plan = json.loads(mission.read_text())
    assert plan["mission"]["vehicleType"] == 1  # MAV_TYPE_FIXED_WING
    items = plan["mission"]["items"]
    # a UAV this fast waits for the window: as loiter time (19), never as a waypoint hold
    assert any(item["command"] == 19 for item in items)
    assert all(item["params"][0] == 0 for item in items if item["command"] == 16)
