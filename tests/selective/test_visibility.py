"""The built-in visibility sweep against brute-force line of sight and against CGAL (issue 25).

The built-in backend replaces pyvispoly (GPL through CGAL, Linux wheels only) as the default;
it must give the same visibility, point by point, as an independent segment test and as CGAL.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

from aheadcover.errors import ParameterError
from aheadcover.selective.environment import Environment, WorldError, random_environment
from aheadcover.selective.hidden import compute_hidden
from aheadcover.selective.visibility import (
    VisibilitySolver,
    corridor_region,
    sample_visibility,
    visibility_polygon,
)

from ._worlds import bent_world, line_of_sight, small_world


def _lattice_world() -> Environment:
    """Axis-aligned blocks on an integer lattice: viewpoints on the lattice see along edges,
    through pairs of corners and past corners that only touch a ray (every degenerate case)."""
    obstacles = (box(4, 4, 6, 6), box(8, 2, 9, 8), box(2, 7, 3, 8),
                 Polygon([(1, 1), (3, 1), (3, 3)]), box(6, 8, 7, 9))
    return Environment((0, 0, 10, 10), obstacles, (0.5, 0.5), (9.5, 9.5))


def _free_viewpoints(free: Polygon, rng: np.random.Generator, n: int) -> np.ndarray:
    x0, y0, x1, y1 = free.bounds
    out = []
    while len(out) < n:
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if free.contains(shapely.Point(x, y)):
            out.append((x, y))
    return np.array(out)


def _away_from(poly: Polygon, x: np.ndarray, y: np.ndarray, tol: float) -> np.ndarray:
    """Points farther than ``tol`` from the boundary of ``poly`` (rounding decides nearer)."""
    return shapely.distance(poly.boundary, shapely.points(x, y)) > tol


@pytest.mark.parametrize("world", [small_world, bent_world, _lattice_world])
def test_builtin_matches_brute_force_line_of_sight(world):
    env = world()
    solver = VisibilitySolver(env)
    rng = np.random.default_rng(7)
    x0, y0, x1, y1 = env.world.bounds
    views = _free_viewpoints(solver.free_space, rng, 12)
    if env.name == "":  # the lattice world: also viewpoints on lattice points (collinear rays)
        lattice = [(x, y) for x in np.arange(0.5, 10, 1.0) for y in np.arange(0.0, 10.1, 2.0)
                   if solver.free_space.contains(shapely.Point(x, y))]
        views = np.vstack([views, lattice])
    qx, qy = rng.uniform(x0, x1, 3000), rng.uniform(y0, y1, 3000)
    free = shapely.intersects_xy(solver.free_space, qx, qy)
    qx, qy = qx[free], qy[free]
    truth = line_of_sight(env, views, qx, qy)
    tol = 1e-6 * max(x1 - x0, y1 - y0)
    for k, (vx, vy) in enumerate(views):
        poly = solver.polygon(vx, vy)
        assert poly.is_valid, shapely.is_valid_reason(poly)
        got = shapely.intersects_xy(poly, qx, qy)
        far = _away_from(poly, qx, qy, tol)
        np.testing.assert_array_equal(got[far], truth[k][far], err_msg=f"view {k} ({vx}, {vy})")


def test_convex_free_space_is_all_visible():
    env = Environment((0, 0, 500, 300), (), (10, 10), (490, 290))
    poly = VisibilitySolver(env).polygon(123.4, 56.7)
    assert poly.symmetric_difference(env.world).area < 1e-9
    assert poly.area == pytest.approx(500 * 300, rel=1e-12)


def test_shadow_of_a_box_has_the_area_of_its_trapezoid():
    # viewpoint (5, 1), block [4, 6]²: the shadow above it is the trapezoid between the rays
    # through (4, 4) and (6, 4), widths 2 at y = 4 and 6 at y = 10, minus the block itself
    free = box(0, 0, 10, 10).difference(box(4, 4, 6, 6))
    poly = visibility_polygon(free, 5.0, 1.0)
    assert poly.area == pytest.approx(100 - 4 - ((2 + 6) / 2 * 6 - 4), rel=1e-12)


@pytest.mark.parametrize("where", [(50.0, 50.0), (-5.0, 3.0)])
def test_viewpoint_outside_the_free_space_is_a_world_error(where):
    env = Environment((0, 0, 100, 100), (box(40, 40, 60, 60),), (5, 5), (95, 95))
    with pytest.raises(WorldError, match="not in the free space"):
        VisibilitySolver(env).polygon(*where)


def test_unknown_backend_is_a_parameter_error():
    with pytest.raises(ParameterError, match="unknown visibility backend 'vtk'"):
        VisibilitySolver(small_world(), backend="vtk")


def test_cgal_backend_without_pyvispoly_says_how_to_install(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_pyvispoly(name, *args, **kwargs):
        if name == "pyvispoly":
            raise ImportError("no pyvispoly here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pyvispoly)
    with pytest.raises(ParameterError, match=r"aheadcover\[cgal\]"):
        VisibilitySolver(small_world(), backend="cgal")


# ----------------------------------------------------------------- against CGAL (Linux only)
@pytest.mark.parametrize("seed", range(4))
def test_builtin_matches_cgal_cell_by_cell_in_random_worlds(seed):
    pytest.importorskip("pyvispoly", reason="the cgal extra (pyvispoly) is not installed")
    rng = np.random.default_rng(100 + seed)
    env = random_environment(int(rng.integers(20, 101)), seed)
    ours, cgal = VisibilitySolver(env, backend="builtin"), VisibilitySolver(env, backend="cgal")
    x0, y0, x1, y1 = ours.free_space.bounds
    # a 10 m lattice of cell centres over the whole world
    gx, gy = np.meshgrid(np.arange(x0 + 5.0, x1, 10.0), np.arange(y0 + 5.0, y1, 10.0))
    gx, gy = gx.ravel(), gy.ravel()
    for vx, vy in _free_viewpoints(ours.free_space, rng, 6):
        a, b = ours.polygon(vx, vy), cgal.polygon(vx, vy)
        assert a.is_valid
        assert a.symmetric_difference(b).area <= 1e-9 * b.area
        diff = shapely.intersects_xy(a, gx, gy) != shapely.intersects_xy(b, gx, gy)
        # a disagreement may only be a cell centre on the boundary, decided by rounding
        assert not (diff & _away_from(b, gx, gy, 1e-6)).any()


def test_builtin_matches_cgal_on_the_lattice_world():
    pytest.importorskip("pyvispoly", reason="the cgal extra (pyvispoly) is not installed")
    env = _lattice_world()
    ours, cgal = VisibilitySolver(env, backend="builtin"), VisibilitySolver(env, backend="cgal")
    gx, gy = np.meshgrid(np.arange(0, 10.01, 0.25), np.arange(0, 10.01, 0.25))
    gx, gy = gx.ravel(), gy.ravel()
    n = 0
    for vx in np.arange(0.0, 10.01, 0.5):
        for vy in np.arange(0.0, 10.01, 0.5):
            if not ours.free_space.contains(shapely.Point(vx, vy)):
                continue
            a, b = ours.polygon(vx, vy), cgal.polygon(vx, vy)
            n += 1
            assert a.symmetric_difference(b).area <= 1e-12 * b.area, (vx, vy)
            # lattice points lie on edges and rays: compare with a 1e-9 m tolerance either way
            np.testing.assert_array_equal(shapely.intersects_xy(a.buffer(1e-9), gx, gy),
                                          shapely.intersects_xy(b.buffer(1e-9), gx, gy))
    assert n > 200


def test_hidden_cells_are_identical_with_either_backend():
    pytest.importorskip("pyvispoly", reason="the cgal extra (pyvispoly) is not installed")
    env = bent_world()
    route = env.route
    kw = dict(width_m=200.0, d_m=300.0, gv_speed_mps=1.0, footprint_m=25.0, cell_m=5.0)
    hidden = {}
    for backend in ("builtin", "cgal"):
        vis = sample_visibility(env, route, 10.0, 1.0, width_m=200.0, backend=backend)
        hidden[backend] = compute_hidden(env, route, visibility=vis, **kw)
    np.testing.assert_array_equal(hidden["builtin"].hidden, hidden["cgal"].hidden)
    np.testing.assert_array_equal(hidden["builtin"].first_seen_s, hidden["cgal"].first_seen_s)
    assert hidden["builtin"].hidden.sum() > 0


def test_clipped_region_keeps_visibility_inside_it():
    env = bent_world()
    region = corridor_region(env.route, 200.0)
    full, clipped = VisibilitySolver(env), VisibilitySolver(env, region)
    for vx, vy in env.route.position(np.linspace(0, env.route.length_m, 9)):
        a = full.polygon(vx, vy).intersection(region)
        b = clipped.polygon(vx, vy)
        assert a.symmetric_difference(b).area <= 1e-9 * b.area
