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


@pytest.mark.parametrize("origin", [(48.1635, 11.5644), (-33.86, 151.21), (64.1, -21.9)])
def test_a_wgs84_run_gets_longitude_and_latitude_axes(origin, tmp_path):
    """Issue 22, item 9: figures of a run with a WGS84 frame read in lon/lat too; the secondary
    axes' values are the frame's own projection of the points they label."""
    from aheadcover.io.frame import LocalFrame

    frame = LocalFrame(*origin)
    route = Route.from_primitives([("straight", 800.0), ("arc", 400.0, np.pi / 2), ("straight", 600.0)])
    corridor = Corridor(route, 200.0, 2.0, 50.0)
    result = simulate(ConformalPlanner().plan(corridor, 30.0), rasterize(corridor, 10.0))
    fig = plot_coverage(result, path=tmp_path / "geo.png", frame=frame)
    main_ax = fig.axes[0]
    secondary = list(main_ax.child_axes)
    labels = {a.get_xlabel() or a.get_ylabel() for a in secondary}
    assert labels == {"longitude [°]", "latitude [°]"}
    top = next(a for a in secondary if a.get_xlabel())
    right = next(a for a in secondary if a.get_ylabel())
    x0, x1 = main_ax.get_xlim()
    y0, y1 = main_ax.get_ylim()
    lon_lim, lat_lim = top.get_xlim(), right.get_ylim()
    ll = frame.xy_to_lonlat(np.array([[x0, 0.5 * (y0 + y1)], [x1, 0.5 * (y0 + y1)]]))
    np.testing.assert_allclose(lon_lim, ll[:, 0], atol=1e-9)
    ll = frame.xy_to_lonlat(np.array([[0.5 * (x0 + x1), y0], [0.5 * (x0 + x1), y1]]))
    np.testing.assert_allclose(lat_lim, ll[:, 1], atol=1e-9)
    # without a frame: metres only
    plain = plot_coverage(result)
    assert not plain.axes[0].child_axes


def test_replay_figures_of_a_wgs84_run_read_in_lon_lat_too(tmp_path):
    """``replay --plot`` of a GPX drive: both maps (live and fixed schedule) carry lon/lat."""
    from aheadcover.io.frame import LocalFrame
    from aheadcover.live.profiles import parse_profile
    from aheadcover.live.replay import replay
    from aheadcover.plotting.live import plot_replay

    route = Route.from_primitives([("straight", 500.0), ("arc", 300.0, np.pi / 3),
                                   ("straight", 300.0)])
    corridor = Corridor(route, 200.0, 5.0, 50.0)
    motion = parse_profile("stop:60,20", 5.0, corridor.length_m, start_delay_s=corridor.delay_s)
    res = replay(corridor, ConformalPlanner(), 25.0, motion, cell_m=10.0)
    fig = plot_replay(res, path=tmp_path / "replay.png", frame=LocalFrame(59.91, 10.75))
    maps = [ax for ax in fig.axes if ax.child_axes]
    assert len(maps) == 2
    for ax in maps:
        assert {a.get_xlabel() or a.get_ylabel() for a in ax.child_axes} == {
            "longitude [°]", "latitude [°]"}
    assert (tmp_path / "replay.png").stat().st_size > 10_000
