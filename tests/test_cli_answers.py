"""What `min-speed` and `cover` tell a user (issue 22 items 7, 10): why, where, which files."""

from __future__ import annotations

import json

from aheadcover.cli import main
from aheadcover.geometry.route import Route
from aheadcover.io.routes import write_route


def test_full_coverage_that_the_plan_cannot_reach_is_explained(tmp_path, capsys):
    """Conformal on a curve leaves a sliver of the corridor's edge where the curvature
    changes that no footprint reaches (docs/thesis-notes.md §3.3): at any speed, a cell or so
    stays unseen. The answer says so and what to ask for."""
    route = tmp_path / "arc.geojson"
    write_route(Route.from_primitives([("straight", 300.0), ("arc", 400.0, 1.0),
                                       ("straight", 300.0)]), route)
    argv = ["min-speed", "--route", str(route), "--width", "400", "--footprint", "100",
            "--gv-speed", "5", "--cell", "10", "--required-coverage", "1"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "no speed up to" in text and "at any speed" in text
    assert "--required-coverage 0.99" in text and "--planner trimmed" in text
    assert main([*argv, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    top = d["at_max_speed"]
    assert d["min_uav_speed_mps"] is None and top["cells_unseen"] >= 1
    assert top["cells_expired"] == 0 and top["coverage_fraction"] > 0.999
    # what it suggests is an answer
    suggested = float(text.split("--required-coverage ")[1].split()[0])
    assert main([*argv[:-1], str(suggested)]) == 0
    assert "minimum UAV speed" in capsys.readouterr().out


def test_cover_says_where_what_footprint_and_which_files_it_wrote(tmp_path, capsys):
    """Issue 22 item 10: the origin, a footprint from the camera and every file written (a
    team's missions are two files)."""
    from aheadcover.io.frame import LocalFrame
    from aheadcover.io.geodetic import write_geo_route

    road = tmp_path / "road.gpx"
    write_geo_route(Route.from_primitives([("straight", 600.0), ("arc", 300.0, 0.6),
                                           ("straight", 400.0)]), LocalFrame(47.4, 8.5), road)
    argv = ["cover", "--route", str(road), "--width", "200", "--gv-speed", "5", "--uav-speed",
            "20", "--altitude", "80", "--sensor", "sony-a6000-16mm", "--cell", "10", "--uavs",
            "2", "--mission-out", str(tmp_path / "two.plan"), "--plan-out",
            str(tmp_path / "two.csv")]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].startswith("footprint ") and "from the camera at 80 m" in lines[1]
    assert lines[2].startswith("local frame origin 47.4")
    assert lines[3] == f"wrote plan CSV: {tmp_path / 'two_uav1.csv'}, {tmp_path / 'two_uav2.csv'}"
    assert lines[4].startswith(f"wrote mission: {tmp_path / 'two_uav1.plan'} (")
    assert (tmp_path / "two_uav2.plan").exists()


def test_each_bounds_command_lists_only_its_own_options(capsys):
    """Issue 22 item 10: `bounds known --help` used to list the predictive-only options."""
    assert main(["bounds", "known", "--help"]) == 0
    known = capsys.readouterr().out
    assert "--width" in known and "--d-map" not in known and "--rho" not in known
    assert main(["bounds", "predictive", "--help"]) == 0
    pred = capsys.readouterr().out
    assert "--d-map" in pred and "--rho" in pred
    assert main(["bounds", "predictive", "--width", "200", "--footprint", "100",
                 "--gv-speed", "5"]) == 2
    assert "--d-map, --rho" in capsys.readouterr().err


def test_selective_takes_d_map_the_name_cover_uses(tmp_path, capsys):
    """Issue 22 item 10: one name per concept (`selective --d` was `cover --d-map`)."""
    world = tmp_path / "w.geojson"
    assert main(["selective", "world", "--obstacles", "8", "--seed", "1", "--out", str(world),
                 "--quiet"]) == 0
    capsys.readouterr()
    outs = []
    for extra in (["--d-map", "150"], ["--d", "150"], []):  # the old name still works
        assert main(["selective", "graph", "--world", str(world), "--cell", "10", *extra,
                     "--json", "--quiet"]) == 0
        outs.append(json.loads(capsys.readouterr().out))
    keys = ("hidden_cells", "sweep_lines", "vertices", "t_max_s")
    assert [outs[0][k] for k in keys] == [outs[1][k] for k in keys]
    assert [outs[0][k] for k in keys] != [outs[2][k] for k in keys]  # the default d is 300 m
