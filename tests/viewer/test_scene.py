"""Scenes, run files and pages of the viewer, checked against the simulator (no browser)."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
from tests.helpers import small_random_route

from aheadcover.coverage import cover
from aheadcover.errors import FileFormatError
from aheadcover.geometry.corridor import Corridor
from aheadcover.io.frame import LocalFrame
from aheadcover.io.missions.build import mission_items
from aheadcover.io.missions.formats import write_qgc_plan, write_wpl
from aheadcover.plans.registry import make_planner
from aheadcover.plotting.animation import frame_states
from aheadcover.viewer import html as vhtml
from aheadcover.viewer.runfile import VERSION, load_run, save_run
from aheadcover.viewer.scene import cell_states, known_scene, mission_file_scene, mission_scene


def _run(seed: int, planner: str = "conformal", speed: float = 14.0, uavs: int = 1):
    route = small_random_route(seed, width_m=200.0, length_m=700.0)
    corridor = Corridor(route, width_m=200.0, gv_speed_mps=4.0, footprint_m=60.0, d_map_m=300.0)
    return cover(corridor, make_planner(planner, uavs=uavs), speed, cell_m=4.0)


@pytest.fixture(scope="module")
def result():
    return _run(11, "trimmed", 12.0)


def test_cell_states_are_the_simulators_at_every_time(result) -> None:
    scene = known_scene(result)
    t_end = scene.meta["t_end_s"]
    for t in np.linspace(0.0, t_end, 23):
        np.testing.assert_array_equal(cell_states(scene, float(t)), frame_states(result, float(t)))


def test_the_sorted_layer_gives_the_states_by_a_prefix(result) -> None:
    """The page's rule (the first k cells by change time have changed) is the simulator's."""
    scene = known_scene(result)
    layer = vhtml.cell_layer(scene)
    assert np.all(np.diff(layer["order_t"]) >= 0)
    rng = np.random.default_rng(3)
    for t in np.concatenate([[0.0, scene.meta["t_end_s"]], rng.uniform(0, 400, 20)]):
        k = int(np.searchsorted(layer["order_t"], t, side="right"))
        want = np.bincount(frame_states(result, float(t)), minlength=3)
        final = layer["final"][:k]
        assert np.count_nonzero(final == vhtml.SEEN) == want[0]
        assert np.count_nonzero(final != vhtml.SEEN) == want[1]
        assert layer["order_t"].size - k == want[2]


def test_final_states_distinguish_late_from_never_seen() -> None:
    res = _run(5, "conformal", 7.0)  # too slow: some cells seen late, some never
    layer = vhtml.cell_layer(known_scene(res))
    counts = np.bincount(layer["final"], minlength=3)
    assert counts[vhtml.SEEN] == np.count_nonzero(res.covered)
    assert counts[vhtml.LATE] == np.count_nonzero(res.expired)
    assert counts[vhtml.NEVER] == np.count_nonzero(res.unseen)
    assert counts[vhtml.LATE] > 0 or counts[vhtml.NEVER] > 0


def test_layer_pixels_place_each_cell_at_its_centre(result) -> None:
    scene = known_scene(result)
    layer = vhtml.cell_layer(scene)
    g = scene.meta["grid"]
    assert layer["block"] == 1
    pix = layer["pixel"]
    x = g["x0"] + (pix % layer["nx"] + 0.5) * g["cell_m"]
    y = g["y0"] + (pix // layer["nx"] + 0.5) * g["cell_m"]
    ras = result.raster
    # each layer pixel is the centre of one raster cell
    centres = {(round(a, 6), round(b, 6)) for a, b in zip(ras.x, ras.y, strict=True)}
    assert all((round(a, 6), round(b, 6)) in centres for a, b in zip(x, y, strict=True))


def test_big_grids_are_shown_in_blocks(monkeypatch, result) -> None:
    monkeypatch.setattr(vhtml, "MAX_LAYER_PIXELS", 5_000)
    layer = vhtml.cell_layer(known_scene(result))
    assert layer["block"] > 1 and layer["nx"] * layer["ny"] <= 5_000
    assert layer["pixel"].max() < layer["nx"] * layer["ny"]


def test_trajectories_follow_the_plan(result) -> None:
    scene = known_scene(result)
    rows = scene.arrays["uav0_rows"]
    t = np.linspace(rows[0, 0], rows[-1, 0], 400)
    x, y, _ = result.plan.pose_at(t)
    xi = np.interp(t, rows[:, 0], rows[:, 1])
    yi = np.interp(t, rows[:, 0], rows[:, 2])
    assert np.max(np.hypot(xi - x, yi - y)) < 0.5


def test_the_deadline_and_vehicle_tracks_are_the_schedule(result) -> None:
    scene = known_scene(result)
    c = result.raster.corridor
    d = scene.arrays["deadline_track"]
    for i in (0, 500, 1999):
        np.testing.assert_allclose(d[i, 1:].reshape(2, 2), c.deadline(float(d[i, 0])), atol=1e-6)
    gv = scene.arrays["gv_track"]
    before = c.gv_s(gv[:, 0]) < 0
    assert np.all(np.isnan(gv[before, 1])) and np.all(np.isfinite(gv[~before, 1]))


def test_run_file_round_trip(tmp_path, result) -> None:
    scene = known_scene(result, frame=LocalFrame(47.1, 8.5, 400.0), title="t", notes=["a", "b"])
    save_run(scene, tmp_path / "r.npz")
    back = load_run(tmp_path / "r.npz")
    assert back.kind == "known" and back.meta == json.loads(json.dumps(scene.meta))
    assert back.frame == scene.frame
    for k, a in scene.arrays.items():
        np.testing.assert_array_equal(back.arrays[k], a)


def _rewrite_header(src, dst, **changes) -> None:
    with np.load(src) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(arrays["__header__"].tobytes())
    header.update(changes)
    arrays["__header__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(dst, **arrays)


@pytest.mark.parametrize("damage", ["version", "format", "truncated", "empty", "text", "zip",
                                    "no-cells", "bad-index", "missing-uav"])
def test_bad_run_files_are_one_line_errors(tmp_path, result, damage) -> None:
    good = tmp_path / "good.npz"
    save_run(known_scene(result), good)
    bad = tmp_path / "bad.npz"
    if damage == "version":
        _rewrite_header(good, bad, version=VERSION + 1, written_by="aheadcover 9.0")
    elif damage == "format":
        _rewrite_header(good, bad, format="something-else")
    elif damage == "truncated":
        bad.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    elif damage == "empty":
        bad.write_bytes(b"")
    elif damage == "text":
        bad.write_text("t_s,x_m,y_m\n0,0,0\n")
    elif damage == "zip":
        with zipfile.ZipFile(bad, "w") as z:
            z.writestr("a.txt", "hello")
    else:
        with np.load(good) as z:
            arrays = {k: z[k] for k in z.files}
        if damage == "no-cells":
            for k in ("cell_flat", "cell_seen_s", "cell_expiry_s"):
                arrays[k] = arrays[k][:0]
        elif damage == "bad-index":
            arrays["cell_flat"] = arrays["cell_flat"] + 10**9
        else:
            del arrays["uav0_rows"]
        np.savez(bad, **arrays)
    with pytest.raises(FileFormatError) as exc:
        load_run(bad)
    msg = str(exc.value)
    assert "\n" not in msg and str(bad) in msg
    if damage == "version":
        assert "version" in msg and "aheadcover 9.0" in msg
    if damage in ("no-cells",):
        assert "empty run" in msg


def _page_data(text: str) -> dict:
    start = text.index('<script id="run-data" type="application/json">') + 46
    return json.loads(text[start:text.index("</script>", start)].replace("<\\/", "</"))


def test_page_is_self_contained_and_carries_binary_arrays(result) -> None:
    scene = known_scene(result, title="a </script> title & more")
    text = vhtml.render_html(scene)
    page = text.replace(vhtml._plotly_js().replace("</script", "<\\/script"), "")
    assert page.count("<script") == 3  # plotly, the data, the glue: nothing loaded from outside
    assert "src=" not in page and "<link" not in page
    assert "a &lt;/script&gt; title &amp; more" in text
    data = _page_data(text)
    layer = vhtml.cell_layer(scene)
    np.testing.assert_array_equal(vhtml.decode_array(data["arrays"]["layer_t"]), layer["order_t"])
    np.testing.assert_array_equal(vhtml.decode_array(data["arrays"]["layer_pixel"]),
                                  layer["pixel"])
    assert data["arrays"]["layer_pixel"]["delta"] and data["arrays"]["layer_t"]["shuffle"]
    assert data["tiles"] is None and data["lonlat"] is False
    assert "cell_seen_s" not in data["arrays"]  # the sorted layer replaces the raw cells


def test_wgs84_pages_are_in_lon_lat(result) -> None:
    frame = LocalFrame(48.137, 11.575, 520.0)
    data = vhtml.page_data(known_scene(result, frame=frame), tiles=vhtml.OSM_TILES)
    assert data["lonlat"] and data["tiles"] == vhtml.OSM_TILES
    ll = vhtml.decode_array(data["arrays"]["route_xy"])
    back = frame.lonlat_to_xy(ll)
    np.testing.assert_allclose(back, known_scene(result).arrays["route_xy"], atol=1e-4)
    kx, ky = data["scale"]
    assert kx == pytest.approx(1 / (111_320 * np.cos(np.radians(48.137))), rel=5e-3)
    assert ky == pytest.approx(1 / 111_200, rel=5e-3)


def test_write_html_leaves_nothing_on_a_bad_scene(tmp_path, result) -> None:
    scene = known_scene(result)
    broken = type(scene)("known", scene.meta, {k: v for k, v in scene.arrays.items()
                                               if k != "gv_track"})
    out = tmp_path / "v.html"
    with pytest.raises(FileFormatError):
        vhtml.write_html(broken, out)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def _mission(result):
    frame = LocalFrame(47.3977, 8.5456, 488.0)
    return mission_items(result.plan, frame, 60.0)


@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
def test_mission_files_read_back_as_the_mission(tmp_path, result, suffix) -> None:
    mission = _mission(result)
    path = tmp_path / f"m{suffix}"
    (write_qgc_plan if suffix == ".plan" else write_wpl)(mission, path)
    scene = mission_file_scene(path)
    direct = mission_scene(mission)
    assert [it["command"] for it in scene.meta["items"]] == \
        [it["command"] for it in direct.meta["items"]]
    assert [it["kind"] for it in scene.meta["items"]] == \
        [it["kind"] for it in direct.meta["items"]]
    a, b = scene.arrays["item_xy"], direct.arrays["item_xy"]
    both = np.isfinite(a[:, 0]) & np.isfinite(b[:, 0])
    assert both.sum() >= 0.9 * np.isfinite(b[:, 0]).sum()
    # positions in the home frame vs the plan's frame: the same points on the ground
    la = scene.frame.xy_to_lonlat(a[both])
    lb = direct.frame.xy_to_lonlat(b[both])
    np.testing.assert_allclose(la, lb, atol=2e-7)
    assert {it["name"] for it in scene.meta["items"]} >= {"NAV_WAYPOINT", "DO_CHANGE_SPEED"}


@pytest.mark.parametrize("content", ['{"fileType": "Plan"}', "not json", "",
                                     '{"mission": {"plannedHomePosition": [95, 8, 0], '
                                     '"items": [{"command": 16, "params": [0,0,0,0,1,2,3]}]}}',
                                     '{"mission": {"plannedHomePosition": [47, 8, 0], '
                                     '"items": []}}'])
def test_bad_mission_files_are_one_line_errors(tmp_path, content) -> None:
    p = tmp_path / "m.plan"
    p.write_text(content)
    with pytest.raises(FileFormatError) as exc:
        mission_file_scene(p)
    assert "\n" not in str(exc.value)


def test_teams_have_one_trajectory_per_uav() -> None:
    res = _run(8, "conformal", 9.0, uavs=2)
    scene = known_scene(res)
    assert scene.meta["uavs"] == 2 and {"uav0_rows", "uav1_rows"} <= set(scene.arrays)
    for k, p in enumerate(res.plan.plans):
        rows = scene.arrays[f"uav{k}_rows"]
        x, y, _ = p.pose_at(rows[:, 0])
        assert np.max(np.hypot(rows[:, 1] - x, rows[:, 2] - y)) < 1e-6


def test_page_size_per_cell(result) -> None:
    """Per cell the page carries a time, a pixel, a margin and a state, deflated: ≤ 12 bytes."""
    scene = known_scene(result)
    n = scene.arrays["cell_flat"].size
    size = len(vhtml.render_html(scene).encode())
    fixed = len(vhtml._plotly_js()) + 1_000_000  # plotly.js; trajectories, tracks, glue
    assert size <= fixed + 12 * n


@pytest.mark.parametrize(("dtype", "delta"), [("float64", False), ("float32", False),
                                              ("int32", False), ("int32", True),
                                              ("uint8", False), ("uint8", True)])
def test_encoded_arrays_decode_exactly(dtype, delta) -> None:
    rng = np.random.default_rng(7)
    if dtype.startswith("float"):
        cases = [np.sort(rng.uniform(0, 500, 3000)), rng.normal(size=(500, 4)), np.zeros(0),
                 np.array([np.inf, -np.inf, np.nan, 1e30, -0.0])]
    else:
        info = np.iinfo(dtype)
        cases = [np.sort(rng.integers(0, info.max, 3000)), rng.integers(0, 200, (500, 4)),
                 np.zeros(0, dtype=int), np.arange(100_000) // 7 % (info.max + 1),
                 np.array([info.max, info.min, 0, info.max])]
    for a in cases:
        a = np.asarray(a).astype(dtype)
        back = vhtml.decode_array(vhtml.encode_array(a, dtype, delta=delta))
        assert back.dtype == np.dtype(dtype) and back.shape == a.shape
        np.testing.assert_array_equal(back, a)
