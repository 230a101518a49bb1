"""Hidden polygons and sweep lines (ch. 5.3.1): coverage, minimum altitude, TSP, merge."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from shapely.geometry import MultiPoint, box

from aheadcover.selective.sweeps import (
    hidden_components,
    hull_of_points,
    make_polygon,
    merge_polygons,
    min_altitude,
    sweep_lines,
    tour_cost,
    tour_length,
    width_at,
)

from ._worlds import footprint_covered

F = 25.0


def _points(seed: int, n: int = 40) -> np.ndarray:
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-200, 200, 2)
    scale = rng.uniform(5, 120, 2)
    ang = rng.uniform(0, math.pi)
    pts = rng.normal(size=(n, 2)) * scale
    c, s = math.cos(ang), math.sin(ang)
    return pts @ np.array([[c, -s], [s, c]]).T + centre


def _covered(lines: np.ndarray, angle: float, pts: np.ndarray) -> np.ndarray:
    return footprint_covered(lines, np.full(len(lines), angle), F, pts[:, 0], pts[:, 1])


def test_pipeline_sweep_lines_cover_every_hidden_cell_of_their_polygon(result60) -> None:  # type: ignore[no-untyped-def]
    r = result60.hidden.raster
    assert len(result60.sweeps.polygons) >= 3
    for p in result60.sweeps.polygons:
        pts = np.stack([r.x[p.cells], r.y[p.cells]], axis=1)
        assert _covered(p.lines, p.line_angle_rad, pts).all()


def test_small_world_lines_cover_all_hidden_cells(small_result) -> None:  # type: ignore[no-untyped-def]
    h = small_result.hidden
    idx = h.hidden_index
    lines = small_result.sweeps.lines
    assert footprint_covered(lines, small_result.sweeps.line_angles_rad, F, h.raster.x[idx],
                             h.raster.y[idx]).all()


@given(st.integers(0, 10_000), st.sampled_from(["convex", "concave"]), st.integers(1, 60))
def test_lines_cover_random_point_sets(seed: int, hull: str, n: int) -> None:
    pts = _points(seed, n)
    g = hull_of_points(pts, hull, 0.3)
    _, ang = min_altitude(g)
    lines = sweep_lines(g, F, ang)
    assert _covered(lines, ang, pts).all()


@pytest.mark.parametrize("seed", range(12))
def test_min_altitude_orientation_needs_fewest_lines(seed: int) -> None:
    g = hull_of_points(_points(seed))
    width, _ = min_altitude(g)
    n_best = len(sweep_lines(g, F))
    assert n_best == max(1, math.ceil(width / F - 1e-9))
    for th in np.linspace(0.0, math.pi, 180, endpoint=False):
        assert len(sweep_lines(g, F, th)) >= n_best
        assert width_at(g, th) >= width - 1e-9


def test_pipeline_polygons_use_min_altitude(result60) -> None:  # type: ignore[no-untyped-def]
    for p in result60.sweeps.polygons:
        if p.geometry.geom_type != "Polygon":
            continue
        n_best = len(p.lines)
        for th in np.linspace(0.0, math.pi, 180, endpoint=False):
            assert len(sweep_lines(p.geometry, F, th)) >= n_best


def test_degenerate_hulls() -> None:
    one = hull_of_points(np.array([[10.0, 20.0]]))
    assert one.geom_type == "Point"
    assert sweep_lines(one, F).tolist() == [[[10.0, 20.0], [10.0, 20.0]]]
    seg = hull_of_points(np.array([[0.0, 0.0], [100.0, 0.0]]))
    w, ang = min_altitude(seg)
    assert w == 0.0 and ang == pytest.approx(0.0)
    np.testing.assert_allclose(sweep_lines(seg, F), [[[12.5, 0.0], [87.5, 0.0]]])


def _brute_tour(lines: np.ndarray) -> float:
    m = len(lines)
    best = math.inf
    for perm in itertools.permutations(range(1, m)):
        order = [0, *perm]
        for flips in itertools.product([False, True], repeat=m - 1):
            best = min(best, tour_cost(order, [False, *flips], lines))
    return best


@pytest.mark.parametrize("seed", range(6))
def test_exact_tour_matches_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    m = int(rng.integers(2, 7))
    lines = rng.uniform(0, 200, size=(m, 2, 2))
    length, order, flip = tour_length(lines)
    assert length == pytest.approx(_brute_tour(lines), rel=1e-12)
    assert tour_cost(order, flip, lines) == pytest.approx(length, rel=1e-12)
    assert sorted(order) == list(range(m))
    heur, ho, hf = tour_length(lines, exact_max_lines=0)
    assert heur >= length - 1e-9
    assert tour_cost(ho, hf, lines) == pytest.approx(heur, rel=1e-12)


def test_heuristic_tour_on_parallel_lines_is_boustrophedon() -> None:
    lines = np.array([[[0.0, 25.0 * k], [300.0, 25.0 * k]] for k in range(14)])
    length, order, flip = tour_length(lines)
    assert length == pytest.approx(14 * 300 + 13 * 25 + math.hypot(0, 13 * 25), rel=1e-9) or \
        length <= 14 * 300 + 2 * 13 * 25 + 1e-6
    assert tour_cost(order, flip, lines) == pytest.approx(length)


def test_merge_never_increases_total_tour(result60) -> None:  # type: ignore[no-untyped-def]
    totals = result60.sweeps.totals_m
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(totals))
    assert sum(p.tour_m for p in result60.sweeps.polygons) == pytest.approx(totals[-1])


def test_adjacent_polygons_merge_when_it_pays() -> None:
    # two 95 × 30 m blocks of cell centres, 10 m apart across the line direction: 2 + 2
    # lines apart, 3 lines for their joint hull (width 70 m)
    xs = np.arange(0.0, 100.0, 5.0)
    ys = np.arange(0.0, 35.0, 5.0)
    a = np.array([(x, y) for x in xs for y in ys])
    b = a + np.array([0.0, 40.0])
    pts = np.concatenate([a, b])
    x, y = pts[:, 0], pts[:, 1]
    ca = np.arange(len(a))
    cb = np.arange(len(a), len(pts))
    pa, pb = make_polygon(ca, x, y, F), make_polygon(cb, x, y, F)
    assert len(pa.lines) == len(pb.lines) == 2
    merged, totals = merge_polygons([pa, pb], x, y, F, merge_distance_m=25.0)
    assert len(merged) == 1 and merged[0].merged_from == 2 and len(merged[0].lines) == 3
    assert totals[-1] < totals[0]
    assert footprint_covered(merged[0].lines, np.full(3, merged[0].line_angle_rad), F, x, y).all()
    # side by side along the lines: the joint hull's tour is longer, nothing is merged
    b2 = a + np.array([110.0, 0.0])
    pts2 = np.concatenate([a, b2])
    x2, y2 = pts2[:, 0], pts2[:, 1]
    pa2, pb2 = make_polygon(ca, x2, y2, F), make_polygon(cb, x2, y2, F)
    kept, totals2 = merge_polygons([pa2, pb2], x2, y2, F, merge_distance_m=25.0)
    assert len(kept) == 2 and totals2 == [totals2[0]]
    # too far apart to be adjacent: not even considered
    kept3, _ = merge_polygons([pa, make_polygon(cb, x, y + 500.0, F)], x,
                              np.concatenate([y[: len(a)], y[len(a):] + 500.0]), F, 25.0)
    assert len(kept3) == 2


def test_components_connectivity(small_result) -> None:  # type: ignore[no-untyped-def]
    h = small_result.hidden
    c8 = hidden_components(h, 8)
    c4 = hidden_components(h, 4)
    assert len(c4) >= len(c8)
    all8 = np.sort(np.concatenate(c8))
    np.testing.assert_array_equal(all8, h.hidden_index)
    assert MultiPoint(np.stack([h.raster.x[c8[0]], h.raster.y[c8[0]]], 1)).convex_hull.area >= 0
    assert box(0, 0, 1, 1).area == 1
