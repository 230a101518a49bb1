import warnings

import numpy as np
import pytest

from aheadcover.errors import ParameterError, RouteError
from aheadcover.geometry.route import Route, RouteCurvatureWarning

PRIMS = [("straight", 300.0), ("arc", 200.0, np.pi / 2), ("straight", 300.0),
         ("arc", 400.0, -np.pi)]


def test_primitives_lengths_and_frame():
    r = Route.from_primitives(PRIMS)
    assert r.length_m == pytest.approx(600 + 100 * np.pi + 400 * np.pi)
    s = np.linspace(0, r.length_m, 101)
    _p, t, n = r.frame(s)
    assert np.allclose(np.hypot(*t.T), 1) and np.allclose(np.sum(t * n, -1), 0)
    # left normal is the tangent rotated +90°
    assert np.allclose(n, np.stack([-t[:, 1], t[:, 0]], -1))
    # the end of the first arc heads +y
    assert r.heading(300 + 100 * np.pi) == pytest.approx(np.pi / 2)
    assert r.curvature(400.0) == pytest.approx(1 / 200)
    assert r.curvature(r.length_m - 1) == pytest.approx(-1 / 400)


@pytest.mark.parametrize("decimals", [None, 3, 2])
def test_dense_polyline_gives_curvature_within_few_percent(decimals):
    exact = Route.from_primitives(PRIMS)
    s = np.linspace(0, exact.length_m, int(exact.length_m / 0.5) + 1)
    pts = exact.position(s)
    if decimals is not None:
        pts = np.round(pts, decimals)  # logged coordinates: mm or cm resolution
    fitted = Route.from_polyline(pts)
    assert fitted.length_m == pytest.approx(exact.length_m, rel=1e-3)
    # well inside each primitive (away from curvature jumps, smoothed over a knot span)
    for a, b, k in [(330, 600, 1 / 200), (1000, 2000, -1 / 400)]:
        q = np.linspace(a, b, 50)
        assert np.allclose(fitted.curvature(q), k, rtol=0.03), (a, b)
    q = np.linspace(20, 265, 30)  # clear of the smoothing span at the jump (s = 300)
    assert np.all(np.abs(fitted.curvature(q)) < 0.03 / 200)
    # the fitted curve stays on the original
    from scipy.spatial import cKDTree

    d, _ = cKDTree(exact.position(np.linspace(0, exact.length_m, 200001))).query(
        fitted.position(np.linspace(0, fitted.length_m, 3000)))
    assert d.max() < 0.5


def test_sparse_polyline_gets_fillets():
    r = Route.from_polyline([[0, 0], [100, 0], [200, 100], [300, 100]], fillet_radius_m=60)
    assert r.max_abs_curvature() == pytest.approx(1 / 60)
    # the fillet starts on the first leg and the route ends at the last vertex
    assert np.allclose(r.position(r.length_m), [300, 100])
    assert np.allclose(r.position(0), [0, 0])


def test_curvature_warning_names_where():
    r = Route.from_primitives([("straight", 100.0), ("arc", 150.0, 1.0), ("straight", 50.0)])
    with pytest.warns(RouteCurvatureWarning, match=r"s = 100\.0–250\.0 m.*radius 150\.0 m"):
        v = r.check_curvature(400.0)
    assert len(v) == 1 and v[0].excess_ratio == pytest.approx(200 / 150)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert r.check_curvature(300.0) == []


@pytest.mark.parametrize("pts", [[], [[0, 0]], [[0, 0], [0, 0]], [[0, 0], [np.nan, 1]],
                                 [[0, 0, 0], [1, 1, 1]], "abc"])
def test_bad_polylines(pts):
    with pytest.raises(RouteError):
        Route.from_polyline(pts)


def test_bad_primitives():
    with pytest.raises(ParameterError):
        Route.from_primitives([("arc", -5.0, 1.0)])
    with pytest.raises(RouteError):
        Route.from_primitives([("zigzag", 5.0)])
    with pytest.raises(RouteError):
        Route.from_primitives([])


def test_corner_is_rejected():
    from aheadcover.geometry.path import ArcPath

    with pytest.raises(RouteError, match="corner"):
        Route(ArcPath.from_pieces([ArcPath.line([0, 0], [10, 0]), ArcPath.line([10, 0], [10, 10])]))
