"""The selective view (ch. 5): its scene against the pipeline's result, its run file, its page.

One small random world (14 buildings, a 900 m start-finish, not a world of the docs) is built,
solved, flown and simulated once; the scene is checked against that result, the page in
Debian's chromium (network off, as tests/viewer/test_browser.py) against the library at the
slider's start, middle and end, and ``selective plan --view-out / --run-out`` end to end.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from aheadcover.cli import main
from aheadcover.errors import FileFormatError
from aheadcover.io.frame import LocalFrame
from aheadcover.selective.environment import random_environment
from aheadcover.selective.pipeline import SelectiveParams, build_selective_graph
from aheadcover.selective.plan import plan_selective
from aheadcover.viewer import html as vhtml
from aheadcover.viewer.runfile import load_run, save_run
from aheadcover.viewer.scene import Scene
from aheadcover.viewer.selective import (
    LINE_DONE,
    LINE_MISSED,
    LINE_PENDING,
    hidden_states,
    selective_scene,
    state_counts,
    sweep_states,
)

WORLD = {"n_obstacles": 14, "seed": 77, "start_finish_m": 900.0, "margin_m": 150.0,
         "side_min_m": 30.0, "side_max_m": 120.0, "keepout_m": 40.0}
PARAMS = {"d_m": 150.0, "step_m": 10.0, "width_m": 150.0}
CLI = ["--d", "150", "--step", "10", "--width", "150", "--time-limit", "20", "--quiet"]
FRAME = LocalFrame(-41.2865, 174.7762, 20.0)


@pytest.fixture(scope="module")
def run():  # type: ignore[no-untyped-def]
    env = random_environment(**WORLD)  # type: ignore[arg-type]
    res = build_selective_graph(env, SelectiveParams(**PARAMS))  # type: ignore[arg-type]
    return res, plan_selective(res, "optimal", time_limit_s=20.0)


@pytest.fixture(scope="module")
def scene(run) -> Scene:  # type: ignore[no-untyped-def]
    return selective_scene(*run, notes=("a test world",))


def _expected_lines(run, t: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Line states at ``t`` straight from the graph and the flown timeline."""
    res, plan = run
    g = res.graph
    out = np.full(g.n_lines, LINE_PENDING)
    flown = set()
    for seg in plan.flight.segments:
        if seg.kind == "sweep":
            line = (seg.vertex - 1) // 2
            flown.add(line)
            if seg.end_s <= t:
                out[line] = LINE_DONE
    for line in range(g.n_lines):
        if line not in flown and max(g.close_s[2 * line + 1], g.close_s[2 * line + 2]) < t:
            out[line] = LINE_MISSED
    return out


# ---------------------------------------------------------------- the scene against the result
def test_scene_holds_the_pipelines_lines_windows_and_tour(run, scene) -> None:  # type: ignore[no-untyped-def]
    res, plan = run
    g, a, flight = res.graph, scene.arrays, plan.flight
    assert scene.kind == "selective" and g.n_lines == a["sweep_order"].size >= 5
    fw = 1 + 2 * np.arange(g.n_lines)
    np.testing.assert_array_equal(a["sweep_open_s"], np.column_stack([g.open_s[fw], g.open_s[fw + 1]]))
    np.testing.assert_array_equal(a["sweep_close_s"],
                                  np.column_stack([g.close_s[fw], g.close_s[fw + 1]]))
    np.testing.assert_array_equal(a["sweeps_xy"][0::3], g.entry_m[fw])
    np.testing.assert_array_equal(a["sweeps_xy"][1::3], g.exit_m[fw])
    assert np.all(np.isnan(a["sweeps_xy"][2::3]))
    np.testing.assert_array_equal(a["sweep_reward"], g.reward[fw])
    route = [int(v) for v in flight.route]
    assert 0 < len(route) - 2 < g.n_lines  # some lines flown, some not
    for j, v in enumerate(route[1:-1]):
        line = (v - 1) // 2
        assert a["sweep_order"][line] == j + 1 and a["sweep_dir"][line] == (0 if v % 2 else 1)
        start = flight.start_s[j + 1]
        assert a["sweep_flown_s"][line] == pytest.approx([start, start + g.service_s[v]])
    unflown = a["sweep_order"] == 0
    assert np.all(a["sweep_dir"][unflown] == -1) and np.all(np.isnan(a["sweep_flown_s"][unflown]))
    tour = a["tour_table"]
    np.testing.assert_array_equal(tour[:, 0], route)
    np.testing.assert_array_equal(tour[:, 1], g.pair[route])
    np.testing.assert_array_equal(tour[:, 2], flight.arrival_s)
    np.testing.assert_array_equal(tour[:, 3], flight.start_s)
    assert tour[:, 5].sum() == pytest.approx(flight.wait_s) and flight.wait_s > 10
    np.testing.assert_array_equal(tour[:, 6], flight.late_s)
    np.testing.assert_array_equal(a["tour_xy"], g.entry_m[route])
    assert scene.meta["summary"]["reward"] == plan.reward
    json.dumps(scene.meta, allow_nan=False)


def test_scene_uav_vehicle_and_cells_are_the_simulations(run, scene) -> None:  # type: ignore[no-untyped-def]
    res, plan = run
    a, hidden, env = scene.arrays, res.hidden, res.env
    rows = a["uav0_rows"]
    x, y, _ = plan.plan.pose_at(rows[:, 0])
    assert np.max(np.hypot(rows[:, 1] - x, rows[:, 2] - y)) < 1e-6
    assert rows[0, 0] == 0.0 and rows[-1, 0] == pytest.approx(plan.plan.end_time_s)
    assert np.all(np.diff(rows[:, 0]) >= -1e-9)
    gv = a["gv_track"]
    want = env.route.position(np.minimum(hidden.gv_speed_mps * gv[:, 0], env.route.length_m))
    np.testing.assert_allclose(gv[:, 1:], want, atol=1e-9)
    assert gv[-1, 0] == pytest.approx(scene.meta["t_end_s"])
    dl = a["deadline_track"]
    np.testing.assert_allclose(np.hypot(*(dl[:, 1:3] - dl[:, 3:5]).T), hidden.width_m)
    idx = hidden.hidden_index
    np.testing.assert_array_equal(a["hidden_flat"], hidden.raster.flat[idx])
    np.testing.assert_array_equal(a["hidden_close_s"], hidden.t_close_s[idx])
    np.testing.assert_array_equal(a["hidden_open_s"], hidden.t_open_s[idx])
    np.testing.assert_array_equal(a["hidden_seen_s"], plan.coverage.cover_time_s)
    assert np.count_nonzero(a["hidden_seen_s"] <= a["hidden_close_s"]) == plan.simulated_covered
    vis = hidden.in_area & ~hidden.hidden
    assert a["visible_flat"].size == np.count_nonzero(vis)
    np.testing.assert_array_equal(a["visible_seen_s"], hidden.first_seen_s[vis])
    obst = a["obstacles_xy"]
    assert np.count_nonzero(np.isnan(obst[:, 0])) == env.n_obstacles
    rings = np.split(obst, np.flatnonzero(np.isnan(obst[:, 0])) + 1)[:-1]
    for ring, ob in zip(rings, env.obstacle_arrays(), strict=True):
        np.testing.assert_allclose(ring[:-1][:len(ob)], ob)


def test_line_and_cell_states_follow_the_flight(run, scene) -> None:  # type: ignore[no-untyped-def]
    res, plan = run
    t_end = scene.meta["t_end_s"]
    close = res.hidden.t_close_s[res.hidden.hidden_index]
    cover = np.asarray(plan.coverage.cover_time_s)
    seen_states = set()
    for t in np.linspace(0.0, t_end, 41):
        np.testing.assert_array_equal(sweep_states(scene, float(t)), _expected_lines(run, t))
        done = cover <= np.minimum(t, close + 1e-9)
        cells = hidden_states(scene, float(t))
        assert np.array_equal(cells == 0, done) and np.array_equal(cells == 1, (close <= t) & ~done)
        seen_states |= set(sweep_states(scene, float(t)).tolist())
    assert seen_states == {LINE_DONE, LINE_PENDING, LINE_MISSED}
    end = state_counts(scene, t_end)
    assert end["done"] == plan.flight.route.size - 2 and end["pending"] == 0
    assert end["covered"] == plan.simulated_covered


# ---------------------------------------------------------------- run files
def test_run_file_round_trip_keeps_everything(run, tmp_path) -> None:  # type: ignore[no-untyped-def]
    scene = selective_scene(*run, frame=FRAME, title="round trip")
    path = tmp_path / "sel.npz"
    save_run(scene, path)
    back = load_run(path)
    assert back.kind == "selective" and back.meta == json.loads(json.dumps(scene.meta))
    assert back.frame is not None and back.frame.lat0_deg == FRAME.lat0_deg
    assert set(back.arrays) == set(scene.arrays)
    for k, v in scene.arrays.items():
        np.testing.assert_array_equal(back.arrays[k], v)
    data = vhtml.page_data(back)  # WGS84: every position in lon/lat
    ll = vhtml.decode_array(data["arrays"]["uav0_rows"])
    np.testing.assert_allclose(ll[:, 1:3], FRAME.xy_to_lonlat(scene.arrays["uav0_rows"][:, 1:3]))
    assert not any(k.startswith("cell_") for k in data["arrays"])


def _write_raw(path: Path, header: dict, arrays: dict) -> None:  # type: ignore[type-arg]
    blob = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez_compressed(path, __header__=blob, **arrays)


@pytest.mark.parametrize("change, match", [
    ({"sweeps_xy": np.empty((0, 2))}, "empty run"),
    ({"uav0_rows": np.empty((0, 4))}, "empty run"),
    ({"uav0_rows": np.zeros((5, 3))}, "'uav0_rows' has shape"),
    ({"sweep_close_s": np.zeros((2, 2))}, "differ in number"),
    ({"hidden_flat": np.array([10**9], dtype=np.int32), "hidden_open_s": np.zeros(1),
      "hidden_close_s": np.zeros(1), "hidden_seen_s": np.zeros(1)}, "outside the grid"),
    ({"tour_table": None}, "no 'tour_table'"),
])
def test_bad_selective_run_files_are_one_line_errors(scene, tmp_path, change, match) -> None:  # type: ignore[no-untyped-def]
    arrays = {k: v for k, v in scene.arrays.items() if k not in change or change[k] is not None}
    arrays.update({k: v for k, v in change.items() if v is not None})
    header = {"format": "aheadcover-run", "version": 1, "kind": "selective",
              "meta": json.loads(json.dumps(scene.meta)), "origin": None, "written_by": "test"}
    path = tmp_path / "bad.npz"
    _write_raw(path, header, arrays)
    with pytest.raises(FileFormatError, match=match) as exc:
        load_run(path)
    assert "\n" not in str(exc.value) and str(path) in str(exc.value)
    with pytest.raises(FileFormatError, match=match):
        save_run(Scene("selective", scene.meta, arrays), tmp_path / "never.npz")
    assert not (tmp_path / "never.npz").exists()


def test_a_truncated_selective_run_file_is_refused(scene, tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / "sel.npz"
    save_run(scene, path)
    data = path.read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(FileFormatError, match=r"truncated or damaged|not an aheadcover"):
        load_run(cut)
    with zipfile.ZipFile(path) as z:
        assert "__header__.npy" in z.namelist()


def test_the_page_sends_binary_arrays_not_cells_as_json(scene) -> None:  # type: ignore[no-untyped-def]
    data = vhtml.page_data(scene)
    meta = json.dumps(data["meta"])
    assert len(meta) < 4000  # no per-cell or per-row JSON
    assert {"hidden_flat", "visible_seen_s", "sweeps_xy", "tour_table"} <= set(data["arrays"])
    assert all(isinstance(a["b64"], str) for a in data["arrays"].values())
    np.testing.assert_array_equal(vhtml.decode_array(data["arrays"]["hidden_flat"]),
                                  scene.arrays["hidden_flat"])


# ---------------------------------------------------------------- the page in a browser
@pytest.fixture(scope="module")
def chromium():  # type: ignore[no-untyped-def]
    """tests/viewer/test_browser.py's browser (skips, or fails in CI, as it does)."""
    from tests.viewer import test_browser as tb

    with tb.sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=tb.CHROMIUM, args=tb.FLAGS)
        yield tb, b
        b.close()


@pytest.mark.parametrize("frame", [None, FRAME], ids=["local", "wgs84"])
def test_selective_page_matches_the_library(run, chromium, tmp_path, frame) -> None:  # type: ignore[no-untyped-def]
    tb, browser = chromium
    res, plan = run
    scene = selective_scene(res, plan, frame=frame)
    path = tmp_path / "sel.html"
    vhtml.write_html(scene, path)
    page = tb.Page(browser, path)
    route = res.env.route

    def geo(xy):  # type: ignore[no-untyped-def]
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        return xy if frame is None else frame.xy_to_lonlat(xy)

    metre = 1.0 if frame is None else 1.0 / 111_000
    try:
        times = []
        for where in ("start", "middle", "end"):
            st = page.slide(where)
            t = float(st["t"])
            times.append(t)
            x, y, _ = plan.plan.pose_at(t)
            assert np.hypot(st["uav"]["x"] - geo([x, y])[0, 0],
                            st["uav"]["y"] - geo([x, y])[0, 1]) < metre
            g = geo(route.position(min(res.hidden.gv_speed_mps * t, route.length_m)))[0]
            assert np.hypot(st["gv"]["x"] - g[0], st["gv"]["y"] - g[1]) < metre
            lines = np.bincount(_expected_lines(run, t), minlength=3)
            assert (st["done"], st["pending"], st["missed"]) == tuple(int(v) for v in lines)
            want = state_counts(scene, t)
            assert st["cells"]["covered"] == want["covered"]
            assert st["cells"]["closed_unseen"] == want["closed_unseen"]
            assert st["cells"]["open"] == want["open"]
            assert st["cells"]["vehicle_seen"] == want["vehicle_seen"]
            layer = page.page.evaluate("window.aheadcoverView.layerCounts()")
            assert (layer["covered"], layer["missed"], layer["open"]) == \
                (want["covered"], want["closed_unseen"], want["open"])
            img = page.shot()
            px, py = page.to_pixel(st["uav"]["x"], st["uav"]["y"])
            assert tb._near(img, px, py, tb.UAV, r=6), f"no UAV marker at {where}"
            assert page.page.locator("#n-done").inner_text() == str(st["done"])
        assert times[0] == 0.0 and 0 < times[1] < times[2] == pytest.approx(scene.meta["t_end_s"])
        mid = page.slide("middle")
        assert mid["doing"]["kind"] in ("transit", "wait", "sweep", "to finish", "at finish")
        assert page.errors == [] and page.requests == []
    finally:
        page.close()


# ---------------------------------------------------------------- the command line
@pytest.fixture(scope="module")
def world(tmp_path_factory):  # type: ignore[no-untyped-def]
    path = tmp_path_factory.mktemp("selworld") / "w.geojson"
    random_environment(**WORLD).save(path)  # type: ignore[arg-type]
    return path


def test_selective_plan_writes_the_view_and_the_run_file(run, world, tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    html, npz = tmp_path / "v.html", tmp_path / "r.npz"
    assert main(["selective", "plan", "--world", str(world), *CLI, "--view-out", str(html),
                 "--run-out", str(npz), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["view_out"] == str(html) and data["run_out"] == str(npz)
    assert html.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    back = load_run(npz)
    assert back.kind == "selective" and back.frame is None
    assert np.count_nonzero(back.arrays["hidden_seen_s"] <= back.arrays["hidden_close_s"]) \
        == data["simulated_covered"] == run[1].simulated_covered
    assert back.meta["summary"]["reward"] == data["reward"]
    again = tmp_path / "again.html"
    assert main(["view", str(npz), "--out", str(again), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["kind"] == "selective" and again.stat().st_size > 1e6
    assert main(["selective", "plan", "--world", str(world), *CLI, "--run-out", str(npz)]) == 0
    assert "wrote run file" in capsys.readouterr().out


def test_selective_view_options_are_checked_before_any_work(world, tmp_path, capsys,
                                                            monkeypatch) -> None:  # type: ignore[no-untyped-def]
    import aheadcover.selective.pipeline as pipeline

    def never(*args, **kw):  # type: ignore[no-untyped-def]
        raise AssertionError("the pipeline ran")

    monkeypatch.setattr(pipeline, "build_selective_graph", never)
    assert main(["selective", "plan", "--world", str(world), *CLI, "--view-out",
                 str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and ".html" in err
    assert main(["selective", "plan", "--world", str(world), *CLI, "--view-out",
                 str(tmp_path / "x.html"), "--tiles", "ftp://nope"]) == 2
    assert "--tiles" in capsys.readouterr().err
    assert main(["selective", "graph", "--world", str(world), *CLI, "--run-out",
                 str(tmp_path / "x.npz")]) == 2
    assert "options of selective plan" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_a_wgs84_world_gives_a_lonlat_run(world, tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    from aheadcover.io.geojson import geojson_to_wgs84

    geo = tmp_path / "w_wgs84.geojson"
    geo.write_text(json.dumps(geojson_to_wgs84(json.loads(world.read_text()), FRAME)))
    npz = tmp_path / "r.npz"
    assert main(["selective", "plan", "--world", str(geo), "--geo", *CLI, "--run-out",
                 str(npz)]) == 0
    back = load_run(npz)
    assert back.frame is not None
    assert (back.frame.lat0_deg, back.frame.lon0_deg) == (FRAME.lat0_deg, FRAME.lon0_deg)


def test_a_wgs84_world_gives_a_figure_in_lon_lat_too(world, tmp_path, capsys, monkeypatch
                                                       ) -> None:  # type: ignore[no-untyped-def]
    """``selective plan --geo --plot``: the figure of a lon/lat world carries lon/lat axes."""
    from aheadcover.io.geojson import geojson_to_wgs84
    from aheadcover.plotting import selective as psel

    figures = []
    real = psel.plot_selective_plan

    def keep(*a, **k):  # type: ignore[no-untyped-def]
        figures.append(real(*a, **k))
        return figures[-1]

    monkeypatch.setattr(psel, "plot_selective_plan", keep)
    geo = tmp_path / "w_wgs84.geojson"
    geo.write_text(json.dumps(geojson_to_wgs84(json.loads(world.read_text()), FRAME)))
    png = tmp_path / "plan.png"
    assert main(["selective", "plan", "--world", str(geo), "--geo", *CLI, "--plot",
                 str(png)]) == 0
    (fig,) = figures
    labels = {a.get_xlabel() or a.get_ylabel() for a in fig.axes[0].child_axes}
    assert labels == {"longitude [°]", "latitude [°]"} and png.stat().st_size > 10_000
