"""``aheadcover selective plan``: solve, fly and simulate from the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aheadcover.cli import main
from aheadcover.io.plans import read_plan_csv
from aheadcover.selective.environment import Environment
from aheadcover.selective.pipeline import SelectiveParams, build_selective_graph
from aheadcover.selective.plan import plan_selective
from selective._worlds import small_world

SMALL = ["--d", "150", "--step", "10", "--time-limit", "30", "--quiet"]


@pytest.fixture(scope="module")
def world(tmp_path_factory):  # type: ignore[no-untyped-def]
    path = tmp_path_factory.mktemp("world") / "small.geojson"
    small_world().save(path)
    return path


def test_plan_json_matches_the_library_and_writes_the_files(world, tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    png, csv = tmp_path / "plan.png", tmp_path / "plan.csv"
    rc = main(["selective", "plan", "--world", str(world), *SMALL, "--method", "exact-dnc",
               "--travel", "dubins", "--json", "--plot", str(png), "--plan-out", str(csv)])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    env = Environment.load(world)
    res = build_selective_graph(env, SelectiveParams(d_m=150.0, step_m=10.0, travel="dubins"))
    lib = plan_selective(res, "exact-dnc", time_limit_s=30.0)
    assert data["method"] == "exact-dnc" and data["travel_model"] == "dubins"
    assert data["reward"] == lib.reward and data["simulated_covered"] == lib.simulated_covered
    assert data["hidden_cells"] == res.hidden.n_hidden
    assert data["uav_distance_m"] == pytest.approx(lib.uav_distance_m, rel=1e-9)
    for key in ("subgraphs", "max_subgraph_variables", "solve_time_s", "status", "lateness_s"):
        assert key in data
    assert png.read_bytes()[:4] == b"\x89PNG"
    rows = read_plan_csv(csv)
    assert rows.shape[0] == data["plan_rows"] > 100
    seg = np.hypot(*np.diff(rows[:, 1:3], axis=0).T).sum()
    assert seg == pytest.approx(data["uav_distance_m"], rel=1e-3)


def test_plan_text_output_and_a_saved_graph(world, tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    graph = tmp_path / "graph.json"
    assert main(["selective", "graph", "--world", str(world), *SMALL, "--out", str(graph)]) == 0
    capsys.readouterr()
    assert main(["selective", "plan", "--world", str(world), "--graph", str(graph), *SMALL,
                 "--method", "dnc30"]) == 0
    text = capsys.readouterr().out.strip()
    assert len(text.splitlines()) == 1
    for word in ("dnc30", "reward", "hidden", "UAV", "subgraph", "variables", "solve"):
        assert word in text
    assert main(["selective", "plan", "--world", str(world), "--graph", str(graph), *SMALL,
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["graph_matches_world"] is True and data["graph"] == str(graph)


def test_plan_animation(world, tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    gif = tmp_path / "plan.gif"
    assert main(["selective", "plan", "--world", str(world), *SMALL, "--animate", str(gif),
                 "--frames", "3", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] == 3
    assert gif.read_bytes()[:3] == b"GIF"


@pytest.mark.parametrize("args, match", [
    (["--method", "dnc40"], "invalid choice"),
    (["--backend", "nosuch"], "invalid choice: 'nosuch' (choose from 'highs'"),
    (["--time-limit", "-1"], "time-limit"),
])
def test_bad_input_exits_2_with_one_line(world, capsys, args, match) -> None:  # type: ignore[no-untyped-def]
    rc = main(["selective", "plan", "--world", str(world), *SMALL, *args])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and match in err


def test_plan_needs_a_world(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["selective", "plan"]) == 2
    assert "selective plan needs --world FILE" in capsys.readouterr().err
