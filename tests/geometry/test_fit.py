"""Route fitting (issue 21 item 4): lines, arcs and clothoids back from polylines and GPS tracks.

Acceptance of docs/planners.md, "Route fitting (issue 21 item 4)": the thesis routes and
routes with clothoid transitions, as the 0.5 m polylines aheadcover writes (CSV, read back)
and as GPS-like tracks (a fix every 5 m, N(0, 1 m) per axis, seeded).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy.spatial import cKDTree

from aheadcover.errors import ParameterError, RouteError
from aheadcover.geometry.fit import estimate_noise, fit_segments
from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import CURVATURE_TOLERANCE, Route
from aheadcover.io.routes import read_route, write_route
from aheadcover.routes.generators import random_route, thesis_route

WIDTH = 400.0
LIMIT = 2.0 / WIDTH


def clothoid_route(which: int) -> Route:
    """Lines and arcs joined by clothoids, as 1 m arcs of linearly varying curvature."""
    spec = {0: [(200, 0, 0), (120, 0, 1 / 250), (300, 1 / 250, 1 / 250),
                (200, 1 / 250, -1 / 300), (250, -1 / 300, -1 / 300), (100, -1 / 300, 0),
                (300, 0, 0)],
            1: [(150, 0, 0), (60, 0, -1 / 210), (200, -1 / 210, -1 / 210), (80, -1 / 210, 0),
                (100, 0, 0), (150, 0, 1 / 220), (150, 1 / 220, 1 / 220),
                (150, 1 / 220, -1 / 400), (300, -1 / 400, -1 / 400), (120, -1 / 400, 0),
                (200, 0, 0)]}[which]
    lengths: list[float] = []
    curvs: list[float] = []
    for length, a, b in spec:
        frac = (np.arange(length) + 0.5) / length
        lengths += [1.0] * length
        curvs += list(a + (b - a) * frac)
    return Route(ArcPath.from_lengths_curvatures(lengths, curvs).simplified(1e-4))


def truth(name: str) -> Route:
    return clothoid_route(int(name[-1])) if name.startswith("clothoid") else thesis_route(name)


def gps_track(route: Route, seed: int, spacing: float = 5.0, sigma: float = 1.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    s = np.arange(0.0, route.length_m + 1e-9, spacing)
    return route.position(s) + rng.normal(0.0, sigma, (s.size, 2))


def distances(fitted: Route, exact: Route) -> tuple[float, float]:
    """Largest and RMS distance of the fitted route from the exact one, both ways (max)."""
    a = fitted.position(np.linspace(0.0, fitted.length_m, 8001))
    b = exact.position(np.linspace(0.0, exact.length_m, 8001))
    d_ab, _ = cKDTree(exact.position(np.linspace(0.0, exact.length_m, 80001))).query(a)
    d_ba, _ = cKDTree(fitted.position(np.linspace(0.0, fitted.length_m, 80001))).query(b)
    return float(max(d_ab.max(), d_ba.max())), float(np.sqrt(np.mean(d_ab**2)))


CLEAN = ["straight", "r200", "r400", "r600", "r800", "r1000", "random", "spiral", "clothoid0",
         "clothoid1"]


@pytest.mark.parametrize("name", CLEAN)
def test_a_written_polyline_reads_back_as_its_route(name, tmp_path):
    """The 0.5 m CSV that ``aheadcover route`` writes (micrometre coordinates), read back:
    largest |curvature| within 1 %, inside ℙ, within 5 cm of the route, length within 0.1 %."""
    exact = truth(name)
    path = tmp_path / f"{name}.csv"
    write_route(exact, path)
    fitted = read_route(path)
    k_true = exact.max_abs_curvature()
    assert fitted.max_abs_curvature() == pytest.approx(k_true, rel=0.01, abs=1e-7)
    assert fitted.curvature_violations(WIDTH) == []
    worst, _ = distances(fitted, exact)
    assert worst < 0.05
    assert fitted.length_m == pytest.approx(exact.length_m, rel=1e-3)


@pytest.mark.parametrize("name", ["r200", "r400", "random"])
def test_exact_pieces_come_back_exactly(name, tmp_path):
    """Lines and arcs are recovered as themselves: as many pieces, the same curvatures (1e-4
    relative) and joins (within 1 cm along the route); the spline's r200 had 114 pieces up to
    31 % too tight."""
    exact = thesis_route(name)
    path = tmp_path / f"{name}.csv"
    write_route(exact, path)
    fitted = read_route(path)
    assert fitted.path.n_pieces == exact.path.n_pieces
    np.testing.assert_allclose(fitted.path.curvature, exact.path.curvature, rtol=1e-4,
                               atol=1e-8)
    np.testing.assert_allclose(fitted.path.s0, exact.path.s0, atol=0.01)
    kinds = [e.kind for e in fit_segments(exact.sample(0.5)).elements]
    assert kinds[0] == "line" and set(kinds[1:]) == {"arc"}


GPS = [("straight", 0.0), ("r200", 0.05), ("r400", 0.05), ("r600", 0.05), ("r1000", 0.05),
       ("random", 0.05), ("clothoid0", 0.05), ("clothoid1", 0.05), ("spiral", 0.15)]


@pytest.mark.parametrize(("name", "k_tol"), GPS)
def test_a_gps_track_is_smoothed_to_its_route(name, k_tol):
    """A fix every 5 m with σ = 1 m per axis: largest |curvature| within 5 % (the spiral,
    whose tightest curvature is at its very end, within 15 %), RMS distance from the true route
    below σ, length within 0.5 %; inside ℙ where the truth is at most 0.95 · 2/w."""
    exact = truth(name)
    for seed in (0, 1):
        fitted = Route.from_polyline(gps_track(exact, seed))
        k_true = exact.max_abs_curvature()
        assert fitted.max_abs_curvature() == pytest.approx(k_true, rel=k_tol, abs=1e-5), seed
        _, rms = distances(fitted, exact)
        assert rms < 1.0, seed
        assert fitted.length_m == pytest.approx(exact.length_m, rel=5e-3), seed
        if k_true <= 0.95 * LIMIT:
            assert fitted.curvature_violations(WIDTH) == [], seed


def test_the_noise_is_estimated_from_the_points():
    exact = thesis_route("random")
    assert estimate_noise(exact.sample(0.5)) < 1e-3
    for sigma in (0.3, 1.0, 3.0):
        assert estimate_noise(gps_track(exact, 7, sigma=sigma)) == pytest.approx(sigma, rel=0.2)
    fit = fit_segments(gps_track(exact, 7))
    assert fit.noise_m == pytest.approx(1.0, rel=0.2) and fit.rms_m == pytest.approx(1.0, rel=0.2)


def test_the_noise_sets_how_much_is_smoothed():
    """Told the points are noisy, the fit keeps only what stands out of that noise."""
    exact = thesis_route("random")
    pts = gps_track(exact, 3)
    honest = fit_segments(pts)
    assert fit_segments(pts, noise_m=20.0).path.n_pieces < honest.path.n_pieces
    assert [e.kind for e in fit_segments(pts, noise_m=1e4).elements] in (["line"], ["arc"])


def test_auto_fits_dense_polylines_and_fillets_sparse_waypoints():
    dense = thesis_route("r400").sample(2.0)
    auto = Route.from_polyline(dense)
    seg = Route.from_polyline(dense, method="segments")
    assert auto.path.n_pieces == seg.path.n_pieces == 4
    sparse = [[0, 0], [100, 0], [200, 100], [300, 100]]
    assert Route.from_polyline(sparse).max_abs_curvature() == pytest.approx(1 / 50)
    spline = Route.from_polyline(dense, method="spline")
    assert spline.path.n_pieces > 10  # still selectable
    with pytest.raises(ParameterError, match="'segments'"):
        Route.from_polyline(dense, method="circles")
    with pytest.raises(ParameterError):
        Route.from_polyline(dense, method="segments", noise_m=-1.0)


def test_a_polyline_that_doubles_back_is_a_one_line_route_error():
    out = np.c_[np.linspace(0, 100, 201), np.zeros(201)]
    back = np.c_[np.linspace(99.5, 50, 100), np.full(100, 0.2)]
    with pytest.raises(RouteError, match="doubles back") as err:
        Route.from_polyline(np.vstack([out, back]))
    assert "\n" not in str(err.value)
    spike = thesis_route("r400").sample(5.0)
    spike[40] += [0.0, 5000.0]
    with pytest.raises(RouteError, match="oscillates"):
        Route.from_polyline(spike, method="segments")


@pytest.mark.parametrize("pts", [[[0, 0]], [[0, 0], [0, 0]], [[0, 0], [np.nan, 1]],
                                 [[0, 0, 0], [1, 1, 1]], "abc", [[0, 0], [1e-12, 0]]])
def test_bad_points_are_route_errors(pts):
    with pytest.raises(RouteError):
        fit_segments(pts)


def test_few_points_still_give_a_route():
    r = Route.from_polyline([[0, 0], [10, 0], [20, 0.1], [30, 0.4]], method="segments")
    assert r.length_m == pytest.approx(30.0, abs=0.1)
    assert np.allclose(r.position(0.0), [0, 0], atol=0.05)


def test_the_curvature_class_has_a_small_relative_tolerance():
    just = Route.from_primitives([("straight", 100.0), ("arc", 200.0 * (1 - CURVATURE_TOLERANCE / 2),
                                                         1.0)])
    assert just.curvature_violations(WIDTH) == []
    over = Route.from_primitives([("straight", 100.0), ("arc", 199.0, 1.0)])
    (v,) = over.curvature_violations(WIDTH)
    assert v.excess_ratio == pytest.approx(200.0 / 199.0)


def test_a_2_km_polyline_of_4000_points_fits_in_well_under_a_second():
    pts = thesis_route("random").sample(0.5)
    assert 3900 < len(pts) < 4200
    fit_segments(pts)  # imports
    t = time.perf_counter()
    fit_segments(pts)
    assert time.perf_counter() - t < 1.5  # ~0.2 s on an idle core


def test_a_long_track_is_fitted_in_windows():
    """20 km of GPS (4000 fixes): the least squares runs in windows of a few elements, so
    time and memory grow linearly; the fit stays on the route."""
    exact = random_route(5, 1 / 200, length_m=20_000.0)
    fitted = Route.from_polyline(gps_track(exact, 0))
    _, rms = distances(fitted, exact)
    assert rms < 1.0
    assert fitted.length_m == pytest.approx(exact.length_m, rel=5e-3)
    assert fitted.max_abs_curvature() < 1.1 * exact.max_abs_curvature()
