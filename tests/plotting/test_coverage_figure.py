"""The coverage figure draws every UAV of a team, one colour each (issue 25)."""

from __future__ import annotations

import matplotlib.colors as mcolors
import numpy as np
import pytest

from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.conformal import ConformalPlanner, TeamPlanner
from aheadcover.plotting.coverage import PLAN, UAV_COLOURS, plot_coverage, uav_colour
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate


def _dashed_lines(fig):
    ax = fig.axes[0]
    return [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]


@pytest.mark.parametrize("n", [2, 3])
def test_team_plan_is_drawn_one_colour_per_uav(n, tmp_path):
    route = Route.from_primitives([("straight", 500.0), ("arc", 500.0, np.pi / 3), ("straight", 300.0)])
    corridor = Corridor(route, 200.0, 2.0, 25.0)
    team = TeamPlanner(n).plan(corridor, 30.0)
    result = simulate(team, rasterize(corridor, 5.0))
    fig = plot_coverage(result, path=tmp_path / "team.png")
    lines = _dashed_lines(fig)
    assert len(lines) == n
    colours = [mcolors.to_hex(ln.get_color()) for ln in lines]
    assert len(set(colours)) == n
    assert [ln.get_label() for ln in lines] == [f"UAV {k + 1}" for k in range(n)]
    # each line is that UAV's own track, not a copy of the first
    for ln, plan in zip(lines, team.plans, strict=True):
        rows = plan.sample(max(1.0, plan.distance_m / 20000))
        np.testing.assert_allclose(ln.get_xdata(), rows[:, 1])
        np.testing.assert_allclose(ln.get_ydata(), rows[:, 2])
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert {f"UAV {k + 1}" for k in range(n)} <= set(legend)
    assert (tmp_path / "team.png").stat().st_size > 10_000


def test_single_plan_keeps_the_plan_colour():
    corridor = Corridor(Route.straight(800.0), 200.0, 2.0, 25.0)
    result = simulate(ConformalPlanner().plan(corridor, 30.0), rasterize(corridor, 5.0))
    (line,) = _dashed_lines(plot_coverage(result))
    assert mcolors.to_hex(line.get_color()) == PLAN.lower()
    assert line.get_label() == "UAV plan"


def test_uav_colours_cycle_and_differ_from_the_unseen_colour():
    from aheadcover.plotting.coverage import UNSEEN

    assert uav_colour(0, 1) == PLAN
    assert uav_colour(len(UAV_COLOURS), 9) == UAV_COLOURS[0]
    assert UNSEEN not in UAV_COLOURS and len(set(UAV_COLOURS)) == len(UAV_COLOURS)
