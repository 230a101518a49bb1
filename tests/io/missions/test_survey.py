"""Issue 22 item 8: a mission ready to fly as a survey — camera triggers by overlap, the start
time relative to the GV, and speeds the vehicle type's autopilots fly."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from aheadcover.cli import main
from aheadcover.io.camera import SENSOR_PRESETS
from aheadcover.io.missions.build import VEHICLE_SPEED_LIMITS, speed_warnings

ORIGIN = "47.397,8.545"
CAM_TRIGG_DIST = 206


def _route(tmp_path: Path) -> Path:
    p = tmp_path / "road.csv"
    p.write_text("x_m,y_m\n0,0\n1200,0\n1500,300\n")
    return p


def _cover(tmp_path: Path, capsys: pytest.CaptureFixture[str], *extra: str) -> dict:
    rc = main(["cover", "--route", str(_route(tmp_path)), "--width", "400", "--gv-speed", "5",
               "--origin", ORIGIN, "--cell", "10", "--json", *extra])
    out = capsys.readouterr().out
    assert rc == 0, out
    return json.loads(out)


def _items(path: Path) -> list[dict]:
    return json.loads(path.read_text())["mission"]["items"]


@pytest.mark.parametrize(("vehicle", "speed", "warned"), [
    ("multirotor", 15.0, False), ("multirotor", 20.0, False), ("multirotor", 35.0, True),
    ("fixed_wing", 15.0, False), ("fixed_wing", 8.0, True), ("fixed_wing", 25.0, True)])
def test_speed_warnings_follow_the_vehicle_types_autopilot_limits(vehicle: str, speed: float,
                                                                  warned: bool) -> None:
    got = speed_warnings(vehicle, [speed])
    assert bool(got) is warned
    if warned:
        assert len(got) == 1 and f"{speed:g} m/s" in got[0]
        assert VEHICLE_SPEED_LIMITS[vehicle][2] in got[0]  # names the parameters


def test_a_fast_multirotor_mission_is_written_with_a_warning(tmp_path: Path, capsys) -> None:
    out = tmp_path / "m.plan"
    d = _cover(tmp_path, capsys, "--footprint", "100", "--uav-speed", "35", "--altitude", "120",
               "--mission-out", str(out))
    assert any("MPC_XY_VEL_MAX" in n for n in d["mission"]["notes"])
    rc = main(["cover", "--route", str(_route(tmp_path)), "--width", "400", "--gv-speed", "5",
               "--origin", ORIGIN, "--cell", "10", "--footprint", "100", "--uav-speed", "35",
               "--altitude", "120", "--mission-out", str(out)])
    assert rc == 0
    assert "warning: a multirotor mission at 35 m/s" in capsys.readouterr().out
    ok = _cover(tmp_path, capsys, "--footprint", "100", "--uav-speed", "18", "--altitude", "120",
                "--mission-out", str(out))
    assert ok["mission"]["notes"] == []


@pytest.mark.parametrize("overlap", [None, 0.0, 0.3, 0.8])
def test_a_described_camera_is_triggered_at_the_spacing_of_the_overlap(tmp_path: Path, capsys,
                                                                       overlap: float | None) -> None:
    out = tmp_path / "survey.plan"
    extra = [] if overlap is None else ["--overlap", str(overlap)]
    d = _cover(tmp_path, capsys, "--sensor", "sony-a6000-16mm", "--altitude", "120",
               "--uav-speed", "18", "--mission-out", str(out), *extra)
    cam = SENSOR_PRESETS["sony-a6000-16mm"]
    f = float(cam.square_footprint_m(120.0))
    assert d["mission"]["items"] == len(_items(out))
    trig = [it for it in _items(out) if it.get("command") == CAM_TRIGG_DIST]
    on = [it["params"][0] for it in trig if it["params"][0] > 0]
    off = [it for it in trig if it["params"][0] == 0]
    assert on and len(on) == len(off)  # on over each sweep, off after it
    assert on == pytest.approx([f * (1.0 - (overlap or 0.0))] * len(on), rel=1e-9)
    assert all(it["params"][2] == 1 for it in trig if it["params"][0] > 0)  # trigger at once


def test_no_camera_no_triggers_and_overlap_alone_uses_the_footprint(tmp_path: Path, capsys) -> None:
    out = tmp_path / "m.plan"
    _cover(tmp_path, capsys, "--footprint", "100", "--uav-speed", "18", "--altitude", "120",
           "--mission-out", str(out))
    assert not [it for it in _items(out) if it.get("command") == CAM_TRIGG_DIST]
    _cover(tmp_path, capsys, "--footprint", "100", "--uav-speed", "18", "--altitude", "120",
           "--mission-out", str(out), "--overlap", "0.25")
    on = [it["params"][0] for it in _items(out)
          if it.get("command") == CAM_TRIGG_DIST and it["params"][0] > 0]
    assert on and set(on) == {75.0}


def test_export_triggers_need_the_footprint(tmp_path: Path, capsys) -> None:
    plan = tmp_path / "plan.csv"
    _cover(tmp_path, capsys, "--footprint", "100", "--uav-speed", "18", "--plan-out", str(plan))
    rc = main(["export", "--plan", str(plan), "--altitude", "120", "--out",
               str(tmp_path / "e.plan"), "--overlap", "0.5"])
    err = capsys.readouterr().err
    assert rc == 2 and "--overlap needs the footprint" in err and err.count("\n") == 1
    rc = main(["export", "--plan", str(plan), "--altitude", "120", "--out",
               str(tmp_path / "e.plan"), "--overlap", "0.5", "--footprint", "100"])
    assert rc == 0
    on = [it["params"][0] for it in _items(tmp_path / "e.plan")
          if it.get("command") == CAM_TRIGG_DIST and it["params"][0] > 0]
    assert on and set(on) == {50.0}


def test_the_mission_says_when_to_start_relative_to_the_gv(tmp_path: Path, capsys) -> None:
    out = tmp_path / "m.plan"
    d = _cover(tmp_path, capsys, "--footprint", "100", "--uav-speed", "18", "--altitude", "120",
               "--d-map", "300", "--startup-delay", "30", "--mission-out", str(out))
    st = d["mission"]["start"]
    assert st["gv_behind_route_start_m"] == 300.0 and st["gv_starts_s"] == 30.0
    assert st["gv_speed_mps"] == 5.0 and st["uav_leaves_first_waypoint_s"] >= 0.0
    rc = main(["cover", "--route", str(_route(tmp_path)), "--width", "400", "--gv-speed", "5",
               "--origin", ORIGIN, "--cell", "10", "--footprint", "100", "--uav-speed", "18",
               "--altitude", "120", "--d-map", "300", "--startup-delay", "30",
               "--mission-out", str(out)])
    text = capsys.readouterr().out
    assert rc == 0 and "the GV 300 m before it (--d-map), driving off at t = 30 s" in text
