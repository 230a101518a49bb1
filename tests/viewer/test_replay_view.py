"""Replays in the viewer: the known-route replay's page (the vehicle and the deadline where they
really were) and the ``unknown`` view of ``replay --route-known none`` (the GV's past, the set of
possible deadlines and its bounds, the arc policy), each checked against the replay's own result,
as scenes, run files, pages in a browser and through the command line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from aheadcover.cli import main
from aheadcover.errors import FileFormatError
from aheadcover.experiments.chapter4 import s_curve
from aheadcover.geometry.corridor import Corridor
from aheadcover.io.frame import LocalFrame
from aheadcover.io.routes import read_route, write_route
from aheadcover.kinematics.reachable import movement_transform
from aheadcover.live.profiles import parse_profile
from aheadcover.live.replay import replay, replay_unknown
from aheadcover.live.track import synthesize_fixes
from aheadcover.live.unknown import UnknownOptions
from aheadcover.plans.predictive import ArcPolicyPlanner
from aheadcover.plans.registry import make_planner
from aheadcover.theory.predictive import (
    arc_policy_radius,
    gap_free_arc_policy_speed,
    r_lower,
    r_upper,
)
from aheadcover.viewer.html import write_html
from aheadcover.viewer.replay import replay_scene as known_replay_scene
from aheadcover.viewer.replay import replay_tracks
from aheadcover.viewer.runfile import load_run, save_run
from aheadcover.viewer.unknown import deadline_set_boundary, unknown_scene

#: A known-route corridor (an L of 500 m and 350 m, the corner filleted by the reader).
KNOWN = ["--width", "100", "--footprint", "50", "--gv-speed", "5", "--d-map", "120",
         "--cell", "8", "--uav-speed", "20"]
#: The GV stops for 30 s at t = 45 s: it does not keep the schedule.
STOP = "stop:45,30"
#: An unknown-route corridor: an S of 55 m turns, where every bound of ch. 4 is defined.
UNKNOWN = ["--width", "100", "--footprint", "40", "--gv-speed", "5", "--d-map", "200",
           "--startup-delay", "0", "--cell", "10", "--uav-speed", "180", "--route-known", "none"]
GO = "stop-and-go:2,12"
UAV = (0x00, 0x72, 0xB2)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("routes")
    known = d / "ell.csv"
    known.write_text("x_m,y_m\n0,0\n500,0\n500,350\n")
    unknown = d / "s.geojson"
    write_route(s_curve(55.0, 760.0, 90.0, 60.0), unknown)
    return {"known": known, "unknown": unknown}


@pytest.fixture(scope="module")
def known(files):
    """A known-route replay whose GV stops, with the session's log (the truth it was fed)."""
    c = Corridor(read_route(files["known"]), width_m=100.0, gv_speed_mps=5.0, footprint_m=50.0,
                 d_map_m=120.0)
    motion = parse_profile(STOP, 5.0, c.length_m, start_delay_s=c.delay_s)
    log: list[dict] = []
    res = replay(c, make_planner("conformal"), 20.0, motion, cell_m=8.0, log=log.append)
    return res, [r for r in log if r["kind"] == "fix"]


@pytest.fixture(scope="module")
def unknown(files):
    """An unknown-route replay (the arc policy on exact fixes) of a GV that stops and goes."""
    c = Corridor(read_route(files["unknown"]), width_m=100.0, gv_speed_mps=5.0, footprint_m=40.0,
                 d_map_m=200.0, startup_delay_s=0.0)
    motion = parse_profile(GO, 5.0, c.length_m - c.d_map_m)
    fixes = synthesize_fixes(c.route, motion, 1.0, 0.0, 0.0, 7)
    res = replay_unknown(c, ArcPolicyPlanner(), 180.0, fixes, truth=motion, cell_m=10.0,
                         options=UnknownOptions(gps_noise_m=0.5))
    return res, fixes


@pytest.fixture(scope="module")
def uscene(unknown):
    return unknown_scene(unknown[0])


@pytest.fixture(scope="module")
def good_run(tmp_path_factory, uscene) -> Path:
    path = tmp_path_factory.mktemp("runs") / "good.npz"
    save_run(uscene, path)
    return path


# ---------------------------------------------------------------------- A: known-route replay
def test_the_replay_scene_has_the_actual_vehicle_and_deadline(known) -> None:
    res, fixes = known
    scene = known_replay_scene(res)
    c = res.live.raster.corridor
    gv, dl = scene.arrays["gv_track"], scene.arrays["deadline_track"]
    t_end = scene.meta["t_end_s"]
    assert gv[-1, 0] == pytest.approx(t_end) and t_end >= res.motion.end_time_s
    assert t_end > c.end_time_s  # the stop makes the run longer than the schedule
    # the scene's own rows are the replay's actual positions at their times
    want_gv, want_dl = replay_tracks(res, gv[:, 0])
    np.testing.assert_array_equal(gv, want_gv)
    np.testing.assert_array_equal(dl, want_dl)
    # ... which are where the session was told the GV and the deadline were, fix by fix
    t = np.array([r["t_s"] for r in fixes])
    g, d = replay_tracks(res, t)
    s_fed = np.array([r["s_m"] for r in fixes])
    assert np.all(np.isfinite(g[:, 1:]))  # on the lead-in too: the GV is drawn where it is
    assert np.any(s_fed < c.d_map_m)  # ... which the fixes do reach
    told = np.array([[r["x_m"], r["y_m"]] for r in fixes])
    np.testing.assert_allclose(g[:, 1:], told, atol=1e-6)
    centre = c.route.position(np.clip(s_fed, 0.0, c.length_m))
    np.testing.assert_allclose(0.5 * (d[:, 1:3] + d[:, 3:5]), centre, atol=1e-6)
    np.testing.assert_allclose(np.hypot(*(d[:, 1:3] - d[:, 3:5]).T), c.width_m)
    # the vehicle does not keep the schedule: it stands still through the stop, the schedule's
    # vehicle drives on; the cells expire with the actual deadline
    m = res.motion
    k = int(np.flatnonzero((m.v_start_mps == 0) & (m.v_end_mps == 0) & (np.diff(m.t_s) > 20))[0])
    assert m.t_s[k + 1] - m.t_s[k] == pytest.approx(30.0)
    stop = (t > m.t_s[k]) & (t < m.t_s[k + 1])
    assert np.count_nonzero(stop) >= 25
    assert np.ptp(g[stop, 1:], axis=0).max() < 1e-9 and np.ptp(d[stop, 1:], axis=0).max() < 1e-9
    sched = c.route.position(np.clip(c.deadline_s(t[stop]), 0.0, None))
    behind = np.hypot(*(centre[stop] - sched).T)
    assert np.all(np.diff(behind) > 4.0) and behind[-1] > 140.0
    np.testing.assert_array_equal(scene.arrays["cell_expiry_s"], res.live.raster.expiry_s)
    np.testing.assert_array_equal(scene.arrays["cell_seen_s"], res.live.cover_time_s)


def _browser_module():
    """The browser tests' helpers (importing them skips when there is no chromium)."""
    from tests.viewer import test_browser

    return test_browser


@pytest.fixture(scope="module")
def browser():
    tb = _browser_module()
    with tb.sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=tb.CHROMIUM, args=tb.FLAGS)
        yield b
        b.close()


def test_the_replay_page_shows_the_vehicle_and_deadline_where_they_were(browser, tmp_path,
                                                                        known) -> None:
    tb = _browser_module()
    res, _ = known
    scene = known_replay_scene(res, title="replay")
    path = tmp_path / "replay.html"
    write_html(scene, path)
    page = tb.Page(browser, path)
    try:
        times = []
        for where in ("start", "middle", "end"):
            st = page.slide_checking_cells(where, scene)
            t = float(st["t"])
            times.append(t)
            g, d = replay_tracks(res, np.array([t]))
            if np.isnan(g[0, 1]):
                assert st["gv"] is None
            else:
                assert math.hypot(st["gv"]["x"] - g[0, 1], st["gv"]["y"] - g[0, 2]) <= 1.0
            assert np.max(np.abs(np.array(st["deadline"]).ravel() - d[0, 1:])) <= 1.0
            x, y, _ = res.live.plan.pose_at(t)
            assert math.hypot(st["uav"][0]["x"] - float(x), st["uav"][0]["y"] - float(y)) <= 1.0
        assert times[0] == 0.0 and 0.0 < times[1] < times[2] == pytest.approx(scene.meta["t_end_s"])
        # in the middle of the run the vehicle has stopped: it is behind its schedule there
        mid = times[1]
        assert res.motion.progress_m(mid) < res.live.raster.corridor.deadline_s(mid) - 20.0
        assert page.errors == [] and page.requests == []
    finally:
        page.close()


# ---------------------------------------------------------------------- B: the unknown view
def test_the_unknown_scene_is_the_replays_result(unknown, uscene) -> None:
    res, fixes = unknown
    scene = uscene
    assert scene.kind == "unknown"
    plan = res.live.plan
    rows = scene.arrays["uav0_rows"]
    t = np.linspace(rows[0, 0], rows[-1, 0], 500)
    x, y, _ = plan.pose_at(t)
    assert np.max(np.hypot(np.interp(t, rows[:, 0], rows[:, 1]) - x,
                           np.interp(t, rows[:, 0], rows[:, 2]) - y)) < 0.5
    # the GV's track goes through its fixes (exact here), and stands during the stops
    gv = scene.arrays["gv_track"]
    gx, gy = (np.interp(fixes.t_s, gv[:, 0], gv[:, k]) for k in (1, 2))
    assert np.max(np.hypot(gx - fixes.x_m, gy - fixes.y_m)) < 0.2
    c = res.live.raster.corridor
    dl = scene.arrays["deadline_track"]
    s = np.clip(res.motion.progress_m(dl[:, 0]) + c.d_map_m, 0.0, c.length_m)
    np.testing.assert_allclose(0.5 * (dl[:, 1:3] + dl[:, 3:5]), c.route.position(s), atol=1e-6)
    for key, want in (("cell_seen_s", res.live.cover_time_s),
                      ("cell_expiry_s", res.live.raster.expiry_s)):
        np.testing.assert_array_equal(scene.arrays[key], want)
    assert scene.meta["summary"]["coverage_fraction"] == res.summary()["coverage_fraction"]
    assert scene.meta["summary"]["cells_premapped"] == res.n_premapped


def test_the_deadline_sets_and_bounds_are_ch4s(unknown, uscene) -> None:
    res, _ = unknown
    scene = uscene
    c = res.live.raster.corridor
    b = scene.meta["bounds"]
    d, w, f, rho = c.d_map_m, c.width_m, c.footprint_m, 55.0
    assert b["rho_m"] == pytest.approx(rho)  # the route's tightest turn
    assert b["r_upper_m"] == r_upper(d, w) and b["r_lower_m"] == pytest.approx(r_lower(d, w, rho))
    assert b["arc_radius_m"] == arc_policy_radius(r_upper(d, w), f)
    assert b["gap_free_uav_speed_mps"] == pytest.approx(gap_free_arc_policy_speed(
        r_upper(d, w), f, rho, 5.0))
    assert b["r_lower_m"] < b["r_set_forward_min_m"] <= b["r_set_max_m"] <= b["r_upper_m"]
    # each sample is the library's boundary carried to the GV's pose (A.9)-(A.10) ...
    boundary = deadline_set_boundary(d, w, rho)
    xy, start = scene.arrays["deadline_set_xy"], scene.arrays["deadline_set_start"]
    poses = scene.arrays["deadline_set_track"]
    assert start.size == poses.shape[0] + 1 and poses.shape[0] >= 100
    assert poses[0, 0] == 0.0 and poses[-1, 0] == pytest.approx(scene.meta["t_end_s"])
    dl = scene.arrays["deadline_track"]
    for i in range(0, poses.shape[0], 7):
        got = xy[start[i]:start[i + 1] - 1]
        np.testing.assert_allclose(got, movement_transform(boundary.polyline(), poses[i, 1:])[0],
                                   atol=1e-9)
        # ... and holds the actual deadline then: both its ends are possible deadline points
        t, px, py, h = poses[i]
        k = int(np.argmin(np.abs(dl[:, 0] - t)))
        ends = dl[k, 1:].reshape(2, 2) - (px, py)
        rot = math.pi / 2 - h  # back to the GV at the origin heading north
        rel = ends @ np.array([[math.cos(rot), math.sin(rot)], [-math.sin(rot), math.cos(rot)]])
        assert np.all(boundary.contains(rel, tolerance_m=3.0)), f"sample {i}"
        assert np.all(np.hypot(*rel.T) <= b["r_upper_m"] + 1e-6)


def test_an_unknown_run_file_reads_back_as_it_was_written(tmp_path, unknown) -> None:
    res, _ = unknown
    scene = unknown_scene(res, frame=LocalFrame(52.52, 13.405, 35.0), title="u", notes=["n"])
    save_run(scene, tmp_path / "u.npz")
    back = load_run(tmp_path / "u.npz")
    assert back.kind == "unknown" and back.frame == scene.frame
    assert back.meta == json.loads(json.dumps(scene.meta))
    assert set(back.arrays) == set(scene.arrays)
    for k, a in scene.arrays.items():
        np.testing.assert_array_equal(back.arrays[k], a)


@pytest.mark.parametrize("damage", ["no-uav-rows", "no-gv-track", "empty-gv-track", "no-cells",
                                    "bad-set-index", "no-bounds", "no-uav"])
def test_empty_or_bad_unknown_run_files_are_one_line_errors(tmp_path, good_run, damage) -> None:
    with np.load(good_run) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(arrays["__header__"].tobytes())
    if damage == "no-uav-rows":
        arrays["uav0_rows"] = arrays["uav0_rows"][:0]
    elif damage == "no-gv-track":
        del arrays["gv_track"]
    elif damage == "empty-gv-track":
        arrays["gv_track"] = arrays["gv_track"][:0]
    elif damage == "no-cells":
        for k in ("cell_flat", "cell_seen_s", "cell_expiry_s"):
            arrays[k] = arrays[k][:0]
    elif damage == "bad-set-index":
        arrays["deadline_set_start"] = arrays["deadline_set_start"][::-1].copy()
    elif damage == "no-bounds":
        del header["meta"]["bounds"]
    else:
        header["meta"]["uavs"] = 0
    arrays["__header__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    bad = tmp_path / "bad.npz"
    np.savez(bad, **arrays)
    with pytest.raises(FileFormatError) as exc:
        load_run(bad)
    msg = str(exc.value)
    assert "\n" not in msg and str(bad) in msg
    if damage in ("no-uav-rows", "empty-gv-track", "no-cells", "no-uav"):
        assert "empty run" in msg


def _geo(frame):
    def geo(xy):
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        return xy if frame is None else frame.xy_to_lonlat(xy)
    return geo


@pytest.mark.parametrize("frame", [None, LocalFrame(-41.2865, 174.7762, 10.0)],
                         ids=["local", "wgs84"])
def test_the_unknown_page_follows_the_run(browser, tmp_path, unknown, frame) -> None:
    tb = _browser_module()
    res, _ = unknown
    scene = unknown_scene(res, frame=frame, title="unknown")
    path = tmp_path / "unknown.html"
    write_html(scene, path)
    page = tb.Page(browser, path)
    geo = _geo(frame)
    metre = 1.0 if frame is None else 1.0 / 111_000
    c = res.live.raster.corridor
    poses = scene.arrays["deadline_set_track"]
    try:
        times = []
        for where in ("start", "middle", "end"):
            st = page.slide_checking_cells(where, scene)
            t = float(st["t"])
            times.append(t)
            x, y, _ = res.live.plan.pose_at(t)
            got = np.array([st["uav"]["x"], st["uav"]["y"]])
            assert np.hypot(*(got - geo([float(x), float(y)])[0])) <= metre
            s = float(np.clip(res.motion.progress_m(t), 0.0, c.length_m))
            g = geo(c.route.position(s))[0]
            assert np.hypot(st["gv"]["x"] - g[0], st["gv"]["y"] - g[1]) <= metre
            i = int(np.argmin(np.abs(poses[:, 0] - t)))
            assert st["deadline_set"]["index"] == i
            assert st["deadline_set"]["t"] == pytest.approx(poses[i, 0])
            assert st["distance_m"] == pytest.approx(
                math.hypot(float(x) - c.route.position(s)[0], float(y) - c.route.position(s)[1]),
                abs=1.0)
            img = page.shot()
            px, py = page.to_pixel(st["uav"]["x"], st["uav"]["y"])
            assert tb._near(img, px, py, UAV, r=6), f"no UAV marker at {where}"
        assert times[0] == 0.0 and 0.0 < times[1] < times[2] == pytest.approx(scene.meta["t_end_s"])
        assert page.errors == [] and page.requests == []
    finally:
        page.close()


# ---------------------------------------------------------------------- the command line
def _main(capsys, argv: list[str]) -> tuple[int, dict, str]:
    code = main([*argv, "--json"])
    out = capsys.readouterr()
    return code, (json.loads(out.out) if code == 0 else {}), out.err


@pytest.mark.parametrize("mode", ["known", "unknown"])
def test_replay_writes_its_page_and_run_file_and_view_reads_it(tmp_path, capsys, files,
                                                                mode) -> None:
    extra = [*KNOWN, "--gv-profile", STOP] if mode == "known" else [*UNKNOWN, "--gv-profile", GO]
    html, run = tmp_path / "v.html", tmp_path / "r.npz"
    code, d, err = _main(capsys, ["replay", "--route", str(files[mode]), *extra, "--view-out",
                                  str(html), "--run-out", str(run)])
    assert code == 0, err
    assert d["view_out"] == str(html) and d["run_out"] == str(run)
    assert html.stat().st_size == d["view_bytes"] and run.stat().st_size > 1000
    scene = load_run(run)
    assert scene.kind == mode
    assert scene.meta["summary"]["coverage_fraction"] == d["coverage_fraction"]
    if mode == "unknown":
        assert scene.meta["bounds"]["gap_free_uav_speed_mps"] == pytest.approx(
            d["gap_free_speed_mps"])
    again = tmp_path / "again.html"
    code, v, err = _main(capsys, ["view", str(run), "--out", str(again)])
    assert code == 0, err
    assert v["kind"] == mode and again.stat().st_size == v["view_bytes"]
    text = again.read_text()
    assert text.count("<script") == 3 and f'"kind":"{mode}"' in text


@pytest.mark.parametrize("mode", ["known", "unknown"])
def test_a_view_that_is_not_html_is_refused_before_any_work(tmp_path, capsys, files, monkeypatch,
                                                             mode) -> None:
    import aheadcover.live.replay as live_replay

    def never(*args, **kwargs):
        raise AssertionError("the replay ran")

    monkeypatch.setattr(live_replay, "replay", never)
    monkeypatch.setattr(live_replay, "replay_unknown", never)
    extra = KNOWN if mode == "known" else UNKNOWN
    run = tmp_path / "r.npz"
    code = main(["replay", "--route", str(files[mode]), *extra, "--view-out",
                 str(tmp_path / "x.png"), "--run-out", str(run)])
    err = capsys.readouterr().err
    assert code == 2 and "--view-out" in err and ".html" in err
    assert len(err.strip().splitlines()) == 1 and not run.exists()
