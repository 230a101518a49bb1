"""The whole pipeline with the thesis defaults, the CLI entry points and the plot."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from aheadcover.cli.selective import graph_command, world_command
from aheadcover.errors import InputError, ParameterError
from aheadcover.selective.environment import Environment, random_environment
from aheadcover.selective.graph import SelectiveGraph
from aheadcover.selective.pipeline import (
    STAGES,
    SelectiveParams,
    build_selective_graph,
    params_of_graph,
)


def test_defaults_are_the_thesis_setting() -> None:
    p = SelectiveParams()
    assert (p.gv_speed_mps, p.uav_speed_mps, p.width_m, p.d_m, p.footprint_m) == \
        (1.0, 5.0, 200.0, 300.0, 25.0)
    assert p.turn_radius_m == 1.0 and p.cutoff == "close" and p.windows == "thesis"


def test_result_summary_is_consistent(result60) -> None:  # type: ignore[no-untyped-def]
    s = result60.summary()
    assert set(STAGES) == set(s["timings_s"])
    assert s["hidden_cells"] == result60.hidden.n_hidden > 0
    assert s["hidden_area_m2"] == pytest.approx(s["hidden_cells"] * 25.0)
    assert s["vertices"] == 2 * s["sweep_lines"] + 2
    assert s["polygons"] <= s["components"]
    json.dumps(s)
    assert result60.env.route is not None
    assert result60.rrt is not None and result60.rrt.stopped_by == "iterations"


def test_world_and_graph_commands(tmp_path) -> None:  # type: ignore[no-untyped-def]
    w = tmp_path / "world.geojson"
    out = world_command(40, 3002, w)
    assert out["obstacles"] == 40 and out["start_finish_distance_m"] == pytest.approx(3000.0)
    env = Environment.load(w)
    assert env.route is not None and env.seed == 3002
    g = tmp_path / "graph.json"
    params = SelectiveParams(cell_m=5.0, width_m=200, d_m=300, footprint_m=25, gv_speed_mps=1,
                             uav_speed_mps=5)
    s = graph_command(w, params, g)
    for key in ("hidden_cells", "hidden_area_m2", "polygons", "sweep_lines", "vertices",
                "edges"):
        assert key in s
    json.dumps(s)
    graph = SelectiveGraph.load_json(g)
    assert graph.n_vertices == s["vertices"] and graph.n_edges == s["edges"]
    assert params_of_graph(graph) == params  # the graph records what it was built with
    # the saved route is reused: same graph again
    again = graph_command(w, None, plot=tmp_path / "g.png")  # None: the thesis defaults
    assert again["edges"] == s["edges"]
    assert (tmp_path / "g.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(InputError):
        SelectiveParams(cell_m=-1.0)
    with pytest.raises(ParameterError, match="selective world needs --out"):
        world_command(3, 0, "")


def test_core_modules_do_not_import_matplotlib() -> None:
    code = ("import sys, aheadcover.selective.pipeline, aheadcover.routes.rrtstar; "
            "print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=60)
    assert out.stdout.strip() == "False"


def test_plot_returns_a_figure_and_writes_only_when_asked(result60, tmp_path) -> None:  # type: ignore[no-untyped-def]
    from matplotlib.figure import Figure

    from aheadcover.plotting.selective import plot_environment, plot_selective

    fig = plot_selective(result60)
    assert isinstance(fig, Figure)
    assert not list(tmp_path.iterdir())
    p = tmp_path / "sel.png"
    plot_selective(result60, p, zoom=True)
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    texts = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("hidden cells" in t for t in texts) and any("sweep lines" in t for t in texts)
    plot_environment(result60.env, tmp_path / "env.png")
    assert (tmp_path / "env.png").exists()


@pytest.mark.slow
def test_graph_sizes_span_table_5_1_range() -> None:
    """20–100 obstacles give graphs from a few to over a hundred vertices (Table 5.1)."""
    sizes = {}
    for n in (20, 60, 100):
        sizes[n] = [build_selective_graph(random_environment(n, seed=s)).graph.n_vertices
                    for s in range(4)]
    assert min(sizes[20]) < 40
    assert max(sizes[100]) > 80
    assert np.mean(sizes[100]) > np.mean(sizes[20])
