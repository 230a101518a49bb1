"""``aheadcover view`` and ``--view-out`` / ``--run-out`` of cover and min-speed, end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aheadcover.cli.main import main
from aheadcover.viewer.html import decode_array
from aheadcover.viewer.runfile import load_run


def _page_data(path) -> dict:
    text = path.read_text()
    start = text.index('<script id="run-data" type="application/json">') + 46
    return json.loads(text[start:text.index("</script>", start)].replace("<\\/", "</"))


@pytest.fixture
def route(tmp_path):
    p = tmp_path / "s.csv"
    assert main(["route", "s-curve", "--radius", "150", "--out", str(p)]) == 0
    return p


COVER = ["--width", "200", "--footprint", "60", "--gv-speed", "4", "--cell", "4", "--quiet"]


def test_cover_writes_the_view_and_the_run_file(tmp_path, route, capsys) -> None:
    out, run = tmp_path / "v.html", tmp_path / "r.npz"
    capsys.readouterr()
    assert main(["cover", "--route", str(route), *COVER, "--uav-speed", "12", "--view-out",
                 str(out), "--run-out", str(run), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["view_out"] == str(out) and data["run_out"] == str(run)
    assert data["view_bytes"] == out.stat().st_size
    scene = load_run(run)
    assert scene.kind == "known" and scene.arrays["cell_flat"].size == data["cells_total"]
    page = _page_data(out)
    assert page["meta"]["summary"]["coverage_fraction"] == pytest.approx(
        data["coverage_fraction"])
    assert decode_array(page["arrays"]["layer_t"]).size == data["cells_total"]
    again = tmp_path / "again.html"
    assert main(["view", str(run), "--out", str(again)]) == 0
    assert "known view of" in capsys.readouterr().out
    assert _page_data(again)["arrays"]["layer_t"] == page["arrays"]["layer_t"]


def test_wgs84_runs_are_viewed_in_lon_lat(tmp_path, capsys) -> None:
    gpx = tmp_path / "r.gpx"
    assert main(["route", "s-curve", "--radius", "150", "--origin", "60.17,24.94",
                 "--out", str(gpx)]) == 0
    out = tmp_path / "v.html"
    assert main(["cover", "--route", str(gpx), *COVER, "--uav-speed", "12",
                 "--view-out", str(out), "--tiles", "osm"]) == 0
    page = _page_data(out)
    assert page["lonlat"] and page["tiles"].startswith("https://tile.openstreetmap.org/")
    ll = decode_array(page["arrays"]["route_xy"])
    assert np.all(np.abs(ll[:, 0] - 24.94) < 0.05) and np.all(np.abs(ll[:, 1] - 60.17) < 0.05)


def test_a_tracking_error_puts_the_camera_footprint_in_the_page(tmp_path, route, capsys) -> None:
    out = tmp_path / "w.html"
    assert main(["cover", "--route", str(route), *COVER, "--uav-speed", "12",
                 "--tracking-error", "6", "--view-out", str(out)]) == 0
    meta = _page_data(out)["meta"]
    assert meta["footprint_m"] == pytest.approx(54.0) and meta["camera_footprint_m"] == 60.0
    assert any("tracking error 6 m" in n for n in meta["notes"])


def test_min_speed_views_the_run_at_its_answer(tmp_path, route, capsys) -> None:
    out = tmp_path / "m.html"
    capsys.readouterr()
    assert main(["min-speed", "--route", str(route), *COVER, "--planner", "trimmed",
                 "--view-out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    page = _page_data(out)
    assert page["meta"]["uav_speeds_mps"] == [pytest.approx(data["min_uav_speed_mps"])]
    assert page["meta"]["title"].startswith("min-speed: trimmed")


def test_missions_are_viewed_from_their_files(tmp_path, route, capsys) -> None:
    plan = tmp_path / "m.plan"
    assert main(["cover", "--route", str(route), *COVER, "--uav-speed", "12", "--origin",
                 "47.4,8.5", "--altitude", "50", "--mission-out", str(plan)]) == 0
    out = tmp_path / "m.html"
    capsys.readouterr()
    assert main(["view", str(plan), "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["kind"] == "mission" and data["wgs84"] is True
    items = json.loads(plan.read_text())["mission"]["items"]
    assert len(_page_data(out)["meta"]["items"]) == len(items)


@pytest.mark.parametrize("bad", ["empty", "text", "truncated", "png"])
def test_bad_inputs_are_one_line_and_write_nothing(tmp_path, route, capsys, bad) -> None:
    run = tmp_path / "r.npz"
    assert main(["cover", "--route", str(route), *COVER, "--uav-speed", "12",
                 "--run-out", str(run)]) == 0
    src = tmp_path / "in.npz"
    if bad == "empty":
        src.write_bytes(b"")
    elif bad == "text":
        src.write_text("hello\n")
    elif bad == "truncated":
        src.write_bytes(run.read_bytes()[:1000])
    else:
        src = run
    out = tmp_path / ("v.png" if bad == "png" else "v.html")
    capsys.readouterr()
    assert main(["view", str(src), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("aheadcover: error: ")
    assert "Traceback" not in err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        {"s.csv", "r.npz", src.name})


def test_bad_view_options_are_refused_before_any_planning(tmp_path, route, capsys) -> None:
    for extra in (["--view-out", str(tmp_path / "x.png")],
                  ["--view-out", str(tmp_path / "x.html"), "--tiles", "ftp://x/{z}/{x}/{y}"],
                  ["--view-out", str(tmp_path / "x.html"), "--tiles", "https://t/{z}.png"]):
        capsys.readouterr()
        assert main(["cover", "--route", str(route), *COVER, "--uav-speed", "12",
                     *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and ("--view-out" in err or "--tiles" in err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv"]


def test_a_mission_file_that_is_not_one(tmp_path, capsys) -> None:
    for name, text in (("a.plan", "{]"), ("b.waypoints", "QGC WPL 110\n0\t1\n")):
        p = tmp_path / name
        p.write_text(text)
        capsys.readouterr()
        assert main(["view", str(p), "--out", str(tmp_path / "v.html")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and name in err
    assert not (tmp_path / "v.html").exists()


def test_a_run_with_nothing_to_show_is_a_warning_not_a_failure(tmp_path, capsys) -> None:
    """``--view-out`` of a run that has nothing to show keeps the command's result."""
    import argparse

    from aheadcover.cli.view import write_views
    from aheadcover.viewer.scene import Scene

    empty = Scene("known", {"grid": {"x0": 0, "y0": 0, "cell_m": 1, "nx": 1, "ny": 1},
                            "uavs": 1}, {"cell_flat": np.zeros(0, dtype=np.int32)})
    args = argparse.Namespace(view_out=str(tmp_path / "v.html"), run_out=str(tmp_path / "r.npz"),
                              tiles="none")
    data: dict = {}
    write_views(args, lambda: empty, data)
    err = capsys.readouterr().err
    assert err.startswith("aheadcover: warning: no view or run file written") and \
        err.count("\n") == 1
    assert "empty run" in data["view_skipped"] and list(tmp_path.iterdir()) == []
