"""Mission items (io/missions/build.py): arcs as chords within the stated error, waits, speeds
and camera switches on the plan's schedule, plans from CSV rows, and the options' checks."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.io.frame import LocalFrame
from aheadcover.io.missions import build as B
from aheadcover.io.missions import formats as F
from aheadcover.io.missions.build import MissionOptions
from aheadcover.io.plans import read_plan_csv, write_plan_csv
from aheadcover.plans.plan import Plan

from ._helpers import length, polyline_distance


# ---------------------------------------------------------------------- geometry
@pytest.mark.parametrize(("radius_m", "turn_rad", "error_m"), [
    (20.0, 2 * np.pi, 0.25), (150.0, np.pi / 2, 0.25), (1900.0, 0.6, 0.05), (50.0, 1.0, 5.0),
    (10.0, 3.0, 30.0)])
def test_arcs_become_chords_within_the_stated_error(zurich: LocalFrame, radius_m: float,
                                                    turn_rad: float, error_m: float) -> None:
    arc = ArcPath.from_lengths_curvatures([100.0, radius_m * turn_rad, 80.0],
                                          [0.0, 1.0 / radius_m, 0.0], (0.0, 0.0, 0.3))
    plan = Plan.from_segments([arc], ["traversal"], 12.0)
    mission = B.mission_items(plan, zurich, 50.0, MissionOptions(max_chord_error_m=error_m))
    wp = mission.plan_waypoints_xy_m()
    dense = plan.sample(0.05)[:, 1:3]
    dev = polyline_distance(dense, wp)
    assert dev.max() <= error_m + 1e-9
    n = int(B.arc_chord_count(1.0 / radius_m, radius_m * turn_rad, error_m))
    # at most start, line end, n arc chords, line end: fewer where a leg within the error
    # spans a join (a wide error over a tight arc)
    assert len(wp) <= n + 3
    assert len(wp) == n + 3 or error_m >= 5.0
    if n > 1 and error_m < radius_m * (1 - math.cos(math.pi / 4)):
        # n is the fewest (unless the pi/2 cap per chord binds): n - 1 would exceed the error
        sag = radius_m * (1 - math.cos(turn_rad / (2 * (n - 1))))
        assert sag > error_m
    assert B.arc_chord_count(0.0, 1e6, error_m) == 1


def test_straight_plan_waypoints_are_the_corners(zurich: LocalFrame, straight_plan: Plan
                                                 ) -> None:
    mission = B.mission_items(straight_plan, zurich, 100.0)
    wp = mission.plan_waypoints_xy_m()
    ends = straight_plan.path.piece_ends()[:, :2]
    expect = np.vstack([[straight_plan.path.x0[0], straight_plan.path.y0[0]], ends])
    assert np.allclose(wp, expect, atol=1e-9)
    assert length(wp) == pytest.approx(straight_plan.distance_m, rel=1e-12)


# ---------------------------------------------------------------------- timing and commands
def _selective_like_plan() -> Plan:
    """Three sweeps with time windows: the UAV waits at two sweep starts (ch. 5.3)."""
    segs = [ArcPath.line((0, 0), (200, 0)), ArcPath.line((200, 0), (200, 150)),
            ArcPath.line((200, 150), (0, 150)), ArcPath.line((0, 150), (0, 300)),
            ArcPath.line((0, 300), (300, 300))]
    labels = ["sweep", "transit", "sweep", "transit", "sweep"]
    return Plan.from_segments(segs, labels, 10.0, earliest_start_s=[5.0, 0, 60.0, 0, 100.0])


def test_waits_speed_and_schedule(zurich: LocalFrame) -> None:
    plan = _selective_like_plan()
    mission = B.mission_items(plan, zurich, 40.0, MissionOptions(camera_trigger_m=30.0))
    kinds = [it.kind for it in mission.items]
    assert kinds[:2] == ["takeoff", "speed"] and kinds[-1] == "rtl"
    speed = mission.items[1]
    assert speed.params == (B.SPEED_TYPE_GROUNDSPEED, 10.0, -1.0, 0.0)
    waits = [it for it in mission.items if it.kind == "wait"]
    # sweep 1 may start at 5 s; sweep 2 at 60 s, reached at 40 s; sweep 3 at 100 s, reached at 95
    assert [w.hold_s for w in waits] == pytest.approx([5.0, 20.0, 5.0])
    assert sum(w.hold_s for w in waits) == pytest.approx(plan.wait_s)
    assert all(w.params[0] == w.hold_s for w in waits)  # NAV_WAYPOINT param1 = hold [s]
    # the schedule: leaving a waypoint at t + hold, arriving at the next leg / speed later
    wps = mission.plan_waypoints()
    for a, b in itertools.pairwise(wps):
        leg = math.hypot(b.x_m - a.x_m, b.y_m - a.y_m)
        assert b.t_s == pytest.approx(a.t_s + a.hold_s + leg / plan.speed_mps)
    assert wps[-1].t_s + wps[-1].hold_s == pytest.approx(plan.end_time_s)
    # by default the camera triggers over the survey: on after the first sweep's start (its
    # hold), off after the last sweep's end, the transits between included
    cams = [(i, it) for i, it in enumerate(mission.items) if it.command ==
            B.MAV_CMD_DO_SET_CAM_TRIGG_DIST]
    assert [it.kind for _, it in cams] == ["camera_on", "camera_off"]
    on, off = (mission.items[i - 1] for i, _ in cams)
    assert (on.x_m, on.y_m) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert cams[0][1].t_s == pytest.approx(on.t_s + on.hold_s)
    assert (off.x_m, off.y_m) == pytest.approx((300.0, 300.0), abs=1e-9)
    # with camera_span='sweeps' it goes on right after each sweep start, off after its end
    mission = B.mission_items(plan, zurich, 40.0, MissionOptions(camera_trigger_m=30.0,
                                                                 camera_span="sweeps"))
    cams = [(i, it) for i, it in enumerate(mission.items) if it.command ==
            B.MAV_CMD_DO_SET_CAM_TRIGG_DIST]
    assert [it.kind for _, it in cams] == ["camera_on", "camera_off"] * 3
    for i, it in cams:
        before = mission.items[i - 1]
        assert before.has_position
        if it.kind == "camera_on":
            assert it.params[:3] == (30.0, 0.0, 1.0)
            assert it.t_s == pytest.approx(before.t_s + before.hold_s)
        else:
            assert it.params[0] == 0.0
    on_xy = [(mission.items[i - 1].x_m, mission.items[i - 1].y_m) for i, it in cams
             if it.kind == "camera_on"]
    assert np.allclose(on_xy, [(0.0, 0.0), (200.0, 150.0), (0.0, 300.0)], atol=1e-9)


def test_fixed_wing_waits_are_loiters(tmp_path: Path, zurich: LocalFrame) -> None:
    plan = _selective_like_plan()
    mission = B.mission_items(plan, zurich, 120.0,
                              MissionOptions(vehicle="fixed_wing", loiter_radius_m=60.0))
    loiters = [it for it in mission.items if it.command == B.MAV_CMD_NAV_LOITER_TIME]
    assert [it.params[0] for it in loiters] == pytest.approx([5.0, 20.0, 5.0])
    assert all(it.params[2] == 60.0 for it in loiters)
    path = tmp_path / "fw.plan"
    F.write_qgc_plan(mission, path)
    obj = json.loads(path.read_text())["mission"]
    assert obj["vehicleType"] == 1
    assert sum(1 for it in obj["items"] if it["command"] == 19) == 3


def test_plan_rows_reconstruct_waits_and_path(tmp_path: Path, zurich: LocalFrame,
                                              curved_plan: Plan) -> None:
    for plan in (_selective_like_plan(), curved_plan):
        csv_path = tmp_path / "plan.csv"
        write_plan_csv(plan, csv_path)
        rows = read_plan_csv(csv_path)
        exact = B.mission_items(plan, zurich, 50.0)
        from_rows = B.mission_items(rows, zurich, 50.0)
        assert [w.hold_s for w in from_rows.items if w.kind == "wait"] == pytest.approx(
            [w.hold_s for w in exact.items if w.kind == "wait"], abs=1e-5)
        wp = from_rows.plan_waypoints_xy_m()
        dense = plan.sample(1.0)[:, 1:3]
        assert polyline_distance(dense, wp).max() <= from_rows.max_chord_error_m + 1e-5
        assert abs(length(wp) - plan.distance_m) / plan.distance_m < 1e-3
        assert from_rows.speed_mps == pytest.approx(plan.speed_mps, rel=1e-6)
        assert sum(1 for it in from_rows.items if it.kind == "speed") == 1
        t = np.array([w.t_s for w in from_rows.plan_waypoints()])
        px, py, _ = plan.pose_at(t)
        assert np.max(np.hypot(px - wp[:, 0], py - wp[:, 1])) < 1e-4
        assert from_rows.notes


def test_rows_with_a_speed_change_get_a_second_speed_command(zurich: LocalFrame) -> None:
    t = np.array([0.0, 10.0, 20.0, 25.0])
    xy = np.array([[0.0, 0.0], [100.0, 0.0], [200.0, 0.0], [300.0, 0.0]])
    rows = np.column_stack([t, xy, np.zeros(4)])
    mission = B.mission_items(rows, zurich, 30.0, MissionOptions(camera_trigger_m=10.0))
    speeds = [it for it in mission.items if it.kind == "speed"]
    assert [s.params[1] for s in speeds] == pytest.approx([10.0, 20.0])
    i = mission.items.index(speeds[1])
    assert mission.items[i - 1].x_m == pytest.approx(200.0)  # changed where the rows did


# ---------------------------------------------------------------------- options
def test_bad_options_and_rows(zurich: LocalFrame, straight_plan: Plan) -> None:
    bad = [(0.0, {}, "altitude must be a finite number > 0"),
           (50.0, {"vehicle": "blimp"}, "not a valid vehicle"),
           (50.0, {"wait_command": "sleep"}, "not a valid wait command"),
           (50.0, {"max_chord_error_m": -1.0}, "max chord error"),
           (50.0, {"camera_trigger_m": float("nan")}, "camera trigger distance"),
           (50.0, {"loiter_radius_m": -3.0}, "loiter radius"),
           (50.0, {"home_xy_m": (9e5, 0.0)}, "km from the origin")]
    for altitude, kwargs, match in bad:
        with pytest.raises((ParameterError, FileFormatError), match=match):
            B.mission_items(straight_plan, zurich, altitude, MissionOptions(**kwargs))
    with pytest.raises(ParameterError, match="do not move"):
        B.mission_items(np.array([[0, 1, 1, 0], [5, 1, 1, 0.0]]), zurich, 50.0)
    with pytest.raises(ParameterError, match="jump"):
        B.mission_items(np.array([[0, 0, 0, 0], [0, 100, 0, 0.0]]), zurich, 50.0)
    with pytest.raises(ParameterError, match=r"\(N >= 2, 4\)"):
        B.mission_items(np.zeros((1, 4)), zurich, 50.0)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"vehicle": "boat"}, r"^'boat' is not a valid vehicle, must be one of 'multirotor', "
                          r"'fixed_wing'$"),
    ({"firmware": "inav"}, "'inav' is not a valid firmware"),
    ({"wait_command": "hover"}, "'hover' is not a valid wait command"),
    ({"vehicle": "fixed_wing", "wait_command": "sleep"}, "not a valid wait command"),
    ({"max_chord_error_m": 0.0}, r"^max chord error must be a finite number > 0, got 0\.0$"),
    ({"camera_trigger_m": -5.0}, "camera trigger distance must be a finite number > 0"),
    ({"loiter_radius_m": math.inf}, "loiter radius must be a finite number >= 0, got inf"),
    ({"acceptance_radius_m": -0.5}, "acceptance radius must be a finite number >= 0"),
    ({"min_wait_s": "soon"}, "min wait must be a number, got 'soon'"),
    ({"camera_span": "always"}, "'always' is not a valid camera span, must be one of 'survey', "
                                "'sweeps'"),
], ids=["vehicle", "firmware", "wait", "fixed-wing-wait", "chord", "camera", "loiter",
        "acceptance", "min-wait", "camera-span"])
def test_mission_options_reject_a_bad_value_when_made(kwargs: dict, match: str) -> None:
    with pytest.raises(ParameterError, match=match) as err:
        MissionOptions(**kwargs)
    assert isinstance(err.value, ValueError) and "\n" not in str(err.value)


def test_mission_options_keep_checked_values() -> None:
    opts = MissionOptions(max_chord_error_m=1, camera_labels=["sweep"], home_xy_m=(1, 2),
                          min_wait_s=0)
    assert type(opts.max_chord_error_m) is float and opts.max_chord_error_m == 1.0
    assert opts.camera_labels == ("sweep",) and opts.home_xy_m == (1.0, 2.0)
    assert opts == MissionOptions(max_chord_error_m=1.0, camera_labels=("sweep",),
                                  home_xy_m=(1.0, 2.0), min_wait_s=0.0)
    assert hash(opts) == hash(MissionOptions(max_chord_error_m=1.0, camera_labels=("sweep",),
                                             home_xy_m=(1.0, 2.0), min_wait_s=0.0))
    assert MissionOptions().waits_as == "hold"
    assert MissionOptions(vehicle="fixed_wing").waits_as == "loiter"
    assert MissionOptions(vehicle="fixed_wing", wait_command="hold").waits_as == "hold"
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.vehicle = "fixed_wing"  # type: ignore[misc]


@pytest.mark.parametrize("seed", [3, 11])
def test_a_route_of_many_short_pieces_gives_few_items_and_honours_the_chord_error(
        zurich: LocalFrame, seed: int) -> None:
    """A route fitted to a noisy GPS track has a piece every few metres; the mission keeps one
    leg per straight-enough stretch: at most 40 items per km at the default error, fewer as
    the error grows, and never a point of the path farther than the error from the legs."""
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.geometry.route import Route
    from aheadcover.plans.conformal import ConformalPlanner

    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2000.0, 400)
    xy = np.c_[t, 150.0 * np.sin(t / 300.0)] + rng.normal(0.0, 1.5, (t.size, 2))
    route = Route.from_polyline(xy)
    assert route.path.n_pieces > 100
    plan = ConformalPlanner().plan(Corridor(route, 200.0, 5.0, 100.0), 20.0)
    counts = []
    for e in (0.25, B.DEFAULT_MAX_CHORD_ERROR_M, 3.0):
        m = B.mission_items(plan, zurich, 50.0, MissionOptions(max_chord_error_m=e))
        wp = m.plan_waypoints_xy_m()
        assert polyline_distance(plan.sample(0.05)[:, 1:3], wp).max() <= e + 1e-6
        counts.append(len(m.items))
    assert counts[1] <= 40 * route.length_m / 1000.0
    assert counts[0] > counts[1] > counts[2]


@pytest.mark.parametrize(("name", "per_km"), [
    ("straight", 40.0), ("r1000", 40.0), ("r800", 40.0), ("r600", 40.0), ("r400", 40.0),
    ("spiral", 40.0), ("random", 45.0), ("r200", 50.0)])
def test_survey_missions_stay_within_a_bounded_number_of_items_per_km(
        zurich: LocalFrame, name: str, per_km: float) -> None:
    """Issue 22: at most 40 items a km of route (w = 400, f = 100, the default chord error) on
    the Table 3.2 routes (measured 23.5 straight … 39.5 r400 and spiral), more only where the
    route sits on ℙ's limit for long: random 44, r200 49 (quarter arcs of radius w/2: the
    outer-edge transits are arcs of radius w, one chord every √(8·w·e) = 57 m)."""
    from aheadcover.plans.conformal import ConformalPlanner
    from aheadcover.routes.generators import thesis_route

    route = thesis_route(name)
    plan = ConformalPlanner().plan(Corridor(route, 400.0, 5.0, 100.0), 30.0)
    mission = B.mission_items(plan, zurich, 100.0, MissionOptions(camera_trigger_m=80.0))
    per = len(mission.items) / (route.length_m / 1000.0)
    assert per <= per_km, (name, per)
    cams = [it for it in mission.items if it.command == B.MAV_CMD_DO_SET_CAM_TRIGG_DIST]
    assert len(cams) == 2
