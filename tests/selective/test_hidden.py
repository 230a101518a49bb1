"""Visibility and hidden cells (ch. 5.2): brute force, timing, readings, convergence."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import Point

from aheadcover.errors import ParameterError
from aheadcover.geometry.route import Route
from aheadcover.selective.environment import Environment
from aheadcover.selective.hidden import cell_times, compute_hidden
from aheadcover.selective.visibility import sample_arc_lengths, sample_visibility

from ._worlds import bent_world, line_of_sight, small_world

#: Cells this close to a sampled V(t) boundary may differ from the brute force (grazing rays
#: through obstacle vertices, decided by rounding in either method).
BOUNDARY_TOL_M = 1e-6


@pytest.mark.parametrize("world", [small_world(), bent_world()], ids=["straight", "bent"])
@pytest.mark.parametrize("cutoff", ["close", "open"])
def test_hidden_cells_match_brute_force_line_of_sight(world: Environment, cutoff: str) -> None:
    h = compute_hidden(world, world.route, d_m=150.0, cell_m=5.0, step_m=20.0, cutoff=cutoff)
    vis = h.visibility
    idx = np.flatnonzero(h.in_area)
    x, y = h.raster.x[idx], h.raster.y[idx]
    los = line_of_sight(world, vis.positions_m, x, y)            # (K, n)
    counts = vis.t_s[:, None] <= h.cutoff_s[idx][None, :] + 1e-9   # t_k in [0, cut-off]
    brute_hidden = ~np.any(los & counts, axis=0)
    assert brute_hidden.sum() > 50  # the worlds do hide something
    diff = np.flatnonzero(brute_hidden != h.hidden[idx])
    for j in diff:
        ks = np.flatnonzero(counts[:, j])
        d = min(vis.polygons[k].exterior.distance(Point(x[j], y[j])) for k in ks)
        assert d <= BOUNDARY_TOL_M, (x[j], y[j], d)
    assert diff.size <= 0.01 * idx.size


def test_cell_times_follow_chapter_5_timing() -> None:
    """Straight route along +x from x = 0: s* = x, t_close = (x − d)/V, t_open = t_close − d/V."""
    route = Route.straight(1000.0)
    env = Environment((-200, -300, 1200, 300), (), (0, 0), (1000, 0), route=route)
    h = compute_hidden(env, route, width_m=200.0, d_m=300.0, gv_speed_mps=2.0, cell_m=10.0,
                       step_m=50.0)
    x = h.raster.x
    np.testing.assert_allclose(h.t_close_s, (x - 300.0) / 2.0, atol=1e-9)
    np.testing.assert_allclose(h.t_open_s, (x - 600.0) / 2.0, atol=1e-9)
    # cells behind the deadline at t = 0 (s* < d) are not in A(T)
    assert not h.in_area[x < 300.0].any()
    assert h.in_area[(x > 300.0) & (np.abs(h.raster.y) < 100.0)].all()
    assert h.n_hidden == 0  # nothing to hide in an empty world
    assert h.t_max_s == pytest.approx(500.0)
    tc, to = cell_times(np.array([300.0]), 300.0, 2.0)
    assert tc[0] == 0.0 and to[0] == -150.0


def test_open_reading_hides_a_superset_and_is_clamped_at_start() -> None:
    world = small_world()
    a = compute_hidden(world, world.route, d_m=150.0, cell_m=5.0, step_m=10.0, cutoff="close")
    b = compute_hidden(world, world.route, d_m=150.0, cell_m=5.0, step_m=10.0, cutoff="open",
                       visibility=a.visibility)
    assert np.all(b.hidden >= a.hidden)
    assert b.n_hidden > a.n_hidden
    assert np.all(b.cutoff_s[b.in_area] >= 0.0)
    # empty world: the view from the start counts, so nothing is hidden even when t_open < 0
    route = Route.straight(800.0)
    empty = Environment((-100, -200, 900, 200), (), (0, 0), (800, 0), route=route)
    e = compute_hidden(empty, route, d_m=300.0, cell_m=10.0, step_m=50.0, cutoff="open")
    assert e.n_hidden == 0


def test_obstacle_interiors_are_not_hidden_cells() -> None:
    world = small_world()
    h = compute_hidden(world, world.route, d_m=150.0, cell_m=5.0, step_m=10.0)
    inside = shapely.intersects_xy(world.obstacle_union, h.raster.x, h.raster.y)
    assert inside.any() and not h.hidden[inside].any()
    g = compute_hidden(world, world.route, d_m=150.0, cell_m=5.0, step_m=10.0,
                       include_obstacle_cells=True, visibility=h.visibility)
    assert g.hidden[inside & g.in_area].all()


def test_hidden_area_converges_as_the_step_shrinks() -> None:
    """Nested samples: halving the step only adds views, so the hidden area never grows;
    successive changes shrink."""
    world = bent_world()
    steps = [80.0, 40.0, 20.0, 10.0, 5.0, 2.5]
    areas = []
    for st in steps:
        h = compute_hidden(world, world.route, d_m=150.0, cell_m=5.0, step_m=st)
        areas.append(h.hidden_area_m2)
    diffs = -np.diff(areas)
    assert np.all(diffs >= 0.0), areas
    assert diffs[-1] <= 0.25 * max(diffs[0], 1.0), areas
    assert areas[-2] - areas[-1] <= 0.02 * areas[-1], areas


def test_sample_arc_lengths_are_nested() -> None:
    a = sample_arc_lengths(1003.0, 10.0)
    b = sample_arc_lengths(1003.0, 5.0)
    assert set(a.tolist()) <= set(b.tolist())
    assert a[0] == 0.0 and a[-1] == 1003.0
    with pytest.raises(ParameterError):
        sample_arc_lengths(100.0, 0.0)


def test_visibility_polygons_are_star_shaped_around_the_vehicle() -> None:
    world = small_world()
    vis = sample_visibility(world, world.route, 100.0, 1.0)
    for p, poly in zip(vis.positions_m, vis.polygons, strict=True):
        assert poly.is_valid and poly.intersects(Point(p))
        assert not poly.buffer(-1e-6).intersects(world.obstacle_union.buffer(-1e-6))


@pytest.mark.parametrize("kwargs", [{"cell_m": 0.0}, {"width_m": -1.0}, {"d_m": 0.0},
                                    {"step_m": -5.0}, {"cutoff": "never"}])
def test_bad_parameters(kwargs) -> None:  # type: ignore[no-untyped-def]
    world = small_world()
    with pytest.raises(ParameterError):
        compute_hidden(world, world.route, **kwargs)


def test_clipping_visibility_to_the_corridor_hull_changes_nothing(world60) -> None:  # type: ignore[no-untyped-def]
    """V(t) computed in the corridor's convex hull only (fewer CGAL holes) gives the same
    hidden cells as V(t) in the whole world."""
    from aheadcover.routes.rrtstar import plan_route

    route = plan_route(world60).route
    full = sample_visibility(world60, route, 20.0, 1.0)
    clipped = sample_visibility(world60, route, 20.0, 1.0, width_m=200.0)
    a = compute_hidden(world60, route, visibility=full, step_m=20.0)
    b = compute_hidden(world60, route, visibility=clipped, step_m=20.0, raster=a.raster)
    assert a.n_hidden > 100
    np.testing.assert_array_equal(a.hidden, b.hidden)


def test_corridor_region_holds_every_corridor_cell(result60) -> None:  # type: ignore[no-untyped-def]
    """The clipping region must contain A(T), also on the outer side of tight fillets."""
    from aheadcover.selective.visibility import corridor_region

    tight = Route.from_polyline([(0.0, 0.0), (300.0, 0.0), (300.0, 300.0), (0.0, 320.0)],
                                method="fillet", fillet_radius_m=5.0)
    env = Environment((-400, -400, 800, 800), (), (0, 0), (0, 320), route=tight)
    for h in (result60.hidden, compute_hidden(env, tight, cell_m=5.0, step_m=50.0)):
        region = corridor_region(h.raster.corridor.route, 200.0)
        inside = shapely.intersects_xy(region, h.raster.x, h.raster.y)
        assert inside.all(), int((~inside).sum())
