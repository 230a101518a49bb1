"""GV reachable set (4.2)-(4.3), deadline set D(t) and its numeric boundary (ch. 4.2, app. A.1)."""

from __future__ import annotations

import numpy as np
import pytest

from aheadcover.errors import ParameterError
from aheadcover.kinematics.reachable import (
    deadline_boundary,
    deadline_endpoints,
    deadline_points,
    integrate_piecewise_curvature,
    movement_transform,
    polar_envelope,
    reachable_boundary,
    sample_random_paths,
    shifted_deadline_sets,
    tangent_deadlines,
    tangent_left_end_theta_max,
    turn_then_straight_poses,
)

# A small case that keeps the numeric boundary fast, and the thesis-sized one.
SMALL = {"length_m": 150.0, "width_m": 50.0, "rho_m": 20.0}
THESIS = {"length_m": 500.0, "width_m": 200.0, "rho_m": 20.0}


def euler_dubins(curvature_per_m, seg_length_m, n_steps=4000):
    """Forward-simulate x' = cos h, y' = sin h, h' = kappa from (0, 0, pi/2) by midpoint steps.

    Independent of the closed forms: loops over time steps, vectorised over paths.
    """
    kappa = np.atleast_2d(curvature_per_m)
    seg = np.atleast_2d(seg_length_m)
    n = kappa.shape[0]
    x, y, h = np.zeros(n), np.zeros(n), np.full(n, np.pi / 2)
    for j in range(kappa.shape[1]):
        ds = seg[:, j] / n_steps
        for _ in range(n_steps):
            hm = h + 0.5 * kappa[:, j] * ds
            x, y, h = x + ds * np.cos(hm), y + ds * np.sin(hm), h + kappa[:, j] * ds
    return np.stack([x, y, h], axis=-1)


@pytest.fixture(scope="module")
def small_boundary():
    return deadline_boundary(**SMALL, spacing_m=0.4)


@pytest.fixture(scope="module")
def thesis_boundary():
    return deadline_boundary(**THESIS)


# ----------------------------------------------------------------------------- (4.2)-(4.3)


@pytest.mark.parametrize("side", ["right", "left"])
def test_closed_form_boundary_matches_forward_simulation(side):
    rho, v, t = 20.0, 5.0, 30.0  # length 150 m
    length = v * t
    theta = np.linspace(0.0, length / rho, 13)
    sgn = 1.0 if side == "right" else -1.0
    kappa = np.stack([-sgn * np.ones_like(theta) / rho, np.zeros_like(theta)], -1)
    seg = np.stack([rho * theta, length - rho * theta], -1)
    sim = euler_dubins(kappa, seg, n_steps=3000)
    closed = reachable_boundary(theta, rho, v, t, mirror=(side == "left"))
    assert np.max(np.abs(closed - sim[:, :2])) < 1e-4
    poses = turn_then_straight_poses(theta, rho, length, side=side)
    assert np.max(np.abs(poses[:, :2] - sim[:, :2])) < 1e-4
    assert np.max(np.abs(np.angle(np.exp(1j * (poses[:, 2] - sim[:, 2]))))) < 1e-8


def test_printed_signs_put_the_vehicle_behind_itself():
    # As printed, theta = 0 gives (0, -v t): driving backwards from heading pi/2.
    printed = reachable_boundary([0.0, 0.3], 20.0, 5.0, 30.0, convention="printed")
    assert np.allclose(printed[0], [0.0, -150.0])
    sim = euler_dubins([[-1 / 20.0, 0.0]], [[20.0 * 0.3, 150.0 - 20.0 * 0.3]])
    assert np.linalg.norm(printed[1] - sim[0, :2]) > 100.0


def test_slope_a3_a4_holds_only_for_corrected_signs():
    # (A.3)-(A.4): d(x, y)/dtheta is parallel to (cos theta, -sin theta).
    rho, d = 20.0, 150.0
    th = np.linspace(0.1, 3.0, 7)
    eps = 1e-6
    for conv, should_hold in (("corrected", True), ("printed", False)):
        dq = (
            reachable_boundary(th + eps, rho, 1.0, d, convention=conv)
            - reachable_boundary(th - eps, rho, 1.0, d, convention=conv)
        ) / (2 * eps)
        unit = dq / np.linalg.norm(dq, axis=1, keepdims=True) * np.sign(d - rho * th)[:, None]
        ok = np.allclose(unit, np.stack([np.cos(th), -np.sin(th)], -1), atol=1e-6)
        assert ok is should_hold


def test_theta_out_of_range_is_rejected():
    with pytest.raises(ParameterError, match="theta_rad"):
        reachable_boundary([-0.1], 20.0, 5.0, 30.0)
    with pytest.raises(ParameterError, match="rho_m"):
        reachable_boundary([0.1], 0.0, 5.0, 30.0)


# ----------------------------------------------------------------------------- random paths


def test_piecewise_integration_matches_forward_simulation():
    rng = np.random.default_rng(7)
    kappa = rng.uniform(-1 / 20.0, 1 / 20.0, (5, 4))
    kappa[0, 1] = 0.0  # straight piece (sinc limit)
    seg = rng.uniform(5.0, 40.0, (5, 4))
    end, paths = integrate_piecewise_curvature(kappa, seg, n_path_points=50)
    sim = euler_dubins(kappa, seg, n_steps=2000)
    assert np.max(np.abs(end[:, :2] - sim[:, :2])) < 1e-4
    assert np.allclose(paths[:, -1], end[:, :2]) and np.allclose(paths[:, 0], 0.0)


def test_random_paths_are_seeded_curvature_bounded_and_have_the_length():
    a = sample_random_paths(300, 150.0, 20.0, 3, n_path_points=400)
    b = sample_random_paths(300, 150.0, 20.0, np.random.default_rng(3), n_path_points=400)
    assert np.array_equal(a.end_poses, b.end_poses)
    seg = np.diff(a.paths, axis=1)
    ds = np.linalg.norm(seg, axis=2)
    # chords of a length-150 path: total <= 150 and close to it
    assert np.all(ds.sum(axis=1) <= 150.0 + 1e-9) and np.all(ds.sum(axis=1) > 149.9)
    # points are equally spaced in arc length (step 150/399); consecutive chords turn by the mean
    # curvature over that step, so |turn| <= step / rho (and = for a full-curvature piece)
    step = 150.0 / 399
    ang = np.angle(np.exp(1j * np.diff(np.arctan2(seg[..., 1], seg[..., 0]), axis=1)))
    assert np.all(np.abs(ang) <= step / 20.0 * (1 + 1e-9))
    assert np.max(np.abs(ang)) > 0.99 * step / 20.0
    assert np.all(np.hypot(a.end_poses[:, 0], a.end_poses[:, 1]) <= 150.0 + 1e-9)


# ----------------------------------------------------------------------------- deadlines


def test_deadline_endpoints_are_normal_to_heading_and_w_apart():
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.normal(size=(50, 2)) * 100, rng.uniform(-np.pi, np.pi, 50)])
    left, right = deadline_endpoints(poses, 30.0)
    heading = np.column_stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])])
    assert np.allclose(np.linalg.norm(left - right, axis=1), 30.0)
    assert np.allclose(np.sum((left - right) * heading, axis=1), 0.0, atol=1e-9)
    assert np.allclose(0.5 * (left + right), poses[:, :2])
    # left is to the left: cross(heading, left - q) > 0
    rel = left - poses[:, :2]
    assert np.all(heading[:, 0] * rel[:, 1] - heading[:, 1] * rel[:, 0] > 0)
    assert deadline_points(poses, np.linspace(-15, 15, 5)).shape == (50, 5, 2)


def test_tangent_deadlines_a5_a8_are_the_deadlines_of_the_turn_then_straight_poses():
    d, w, rho = 150.0, 50.0, 20.0
    th = np.linspace(0.0, d / rho, 31)
    left, right = tangent_deadlines(th, rho, d, w)
    pl, pr = deadline_endpoints(turn_then_straight_poses(th, rho, d), w)
    assert np.allclose(left, pl) and np.allclose(right, pr)
    # as printed, the ends are w (not w/2) from the tangent point (and the point itself is wrong)
    lp, rp = tangent_deadlines(th, rho, d, w, convention="printed")
    assert np.allclose(np.linalg.norm(lp - rp, axis=1), 2 * w)


@pytest.mark.parametrize("criterion", ["height", "distance"])
@pytest.mark.parametrize(
    ("d", "w", "rho"), [(500.0, 200.0, 20.0), (150.0, 50.0, 20.0), (300, 40, 60)]
)
def test_theta_max_a16_maximises_the_left_end(criterion, d, w, rho):
    th = np.linspace(0.0, min(np.pi, d / rho), 200001)
    left, _ = tangent_deadlines(th, rho, d, w)
    value = left[:, 1] if criterion == "height" else np.hypot(left[:, 0], left[:, 1])
    brute = th[np.argmax(value)]
    assert tangent_left_end_theta_max(d, w, rho, criterion=criterion) == pytest.approx(
        brute, abs=2e-4
    )


def test_a14_is_not_the_derivative_of_the_printed_a13():
    # (A.13) D_y = rho sin - cos (vt - rho th) - w sin ; its derivative is
    # 2 rho cos + sin (vt - rho th) - w cos, not (A.14)'s rho cos + sin(..) - rho cos - w cos.
    rho, vt, w = 20.0, 500.0, 200.0
    th = np.linspace(0.05, 1.5, 9)

    def a13(t):
        return rho * np.sin(t) - np.cos(t) * (vt - rho * t) - w * np.sin(t)

    num = (a13(th + 1e-6) - a13(th - 1e-6)) / 2e-6
    right = 2 * rho * np.cos(th) + np.sin(th) * (vt - rho * th) - w * np.cos(th)
    a14 = rho * np.cos(th) + np.sin(th) * (vt - rho * th) - rho * np.cos(th) - w * np.cos(th)
    assert np.allclose(num, right, atol=1e-5)
    assert np.min(np.abs(num - a14)) > 1.0


# ----------------------------------------------------------------------------- numeric boundary


def test_polar_envelope_sectors():
    env = polar_envelope([[1.0, 0.0], [0.0, 2.0], [0.0, 3.0], [-1.0, -1e-9]], 4)
    assert env.tolist() == [1.0, -np.inf, 1.0, 3.0]


def test_boundary_contains_random_paths_and_random_extremal_paths(small_boundary):
    b = small_boundary
    d, w, rho = SMALL["length_m"], SMALL["width_m"], SMALL["rho_m"]
    rng = np.random.default_rng(11)
    pts = []
    for k in (1, 2, 3, 5, 8):
        rp = sample_random_paths(20000, d, rho, rng, n_segments=k, extreme_fraction=0.8)
        pts.append(deadline_points(rp.end_poses, np.linspace(-w / 2, w / 2, 5)).reshape(-1, 2))
    # turn-straight-turn paths with continuous random parameters (off the boundary's grid)
    n = 40000
    a = rng.uniform(0, 2 * np.pi, n)
    bb = rng.uniform(0, np.pi, n)
    scale = np.minimum(1.0, d / (rho * (a + bb)))
    a, bb = a * scale, bb * scale
    sgn = rng.choice([-1.0, 1.0], (n, 2))
    kappa = np.column_stack([sgn[:, 0], np.zeros(n), sgn[:, 1]]) / rho
    seg = np.column_stack([rho * a, d - rho * (a + bb), rho * bb])
    end, _ = integrate_piecewise_curvature(kappa, np.maximum(seg, 0.0))
    pts.append(np.concatenate(deadline_endpoints(end, w)))
    pts = np.concatenate(pts)
    assert b.tolerance_m < 0.1
    excess = b.excess_m(pts)
    assert excess.max() <= b.tolerance_m
    # and the boundary is attained: in every well-populated sector the farthest sample is close
    far = polar_envelope(pts, b.n_sectors)
    ok = np.isfinite(b.radius_m) & np.isfinite(far)
    assert np.max(np.abs(far[ok] - b.radius_m[ok])[far[ok] > 0.95 * b.max_radius_m]) < 2.0
    assert b.max_radius_m - far.max() < 0.05


def test_boundary_refinement_is_within_stated_tolerance(small_boundary):
    b = small_boundary
    finer = deadline_boundary(**SMALL, spacing_m=0.2, estimate_tolerance=False)
    diff = finer.radius_m - b.radius_m
    ok = np.isfinite(diff)
    assert np.all(diff[ok] >= -1e-9)  # nested grids: can only grow
    assert diff[ok].max() <= b.tolerance_m
    assert b.tolerance_m <= (b.radius_m - b.coarse_radius_m)[ok].max() + 1e-12


def test_interior_points_long_final_turns_and_ccc_add_nothing():
    d, w, rho = SMALL["length_m"], SMALL["width_m"], SMALL["rho_m"]
    base = deadline_boundary(d, w, rho, spacing_m=0.8, include_ccc=False, estimate_tolerance=False)
    rich = deadline_boundary(
        d,
        w,
        rho,
        spacing_m=0.8,
        n_interior=5,
        final_turn_max_rad=2 * np.pi,
        include_ccc=True,
        estimate_tolerance=False,
    )
    ok = np.isfinite(base.radius_m)
    assert np.array_equal(np.isfinite(rich.radius_m), ok)
    assert np.max(rich.radius_m[ok] - base.radius_m[ok]) <= 1e-9
    # turns-only paths (CCC) with random continuous angles stay inside the CSC boundary
    rng = np.random.default_rng(5)
    ang = rng.dirichlet(np.ones(3), 20000) * d / rho
    sgn = rng.choice([-1.0, 1.0], (20000, 1)) * np.array([1.0, -1.0, 1.0])
    end, _ = integrate_piecewise_curvature(sgn / rho, rho * ang)
    assert base.excess_m(np.concatenate(deadline_endpoints(end, w))).max() <= 0.05


def test_thesis_boundary_numbers(thesis_boundary):
    b = thesis_boundary
    assert b.tolerance_m < 0.1
    # farthest extent straight ahead, from the closed form d - rho acos(rho/(rho+w/2)) + sqrt(...)
    big = 20.0 + 100.0
    closed = 500.0 - 20.0 * np.arccos(20.0 / big) + np.sqrt(big**2 - 20.0**2)
    assert b.max_radius_m == pytest.approx(closed, abs=b.tolerance_m + 1e-6)
    top = b.argmax_points_m[np.nanargmax(b.radius_m)]
    assert abs(np.arctan2(top[1], top[0]) - np.pi / 2) < 2 * np.pi / b.n_sectors
    assert b.max_radius_m < 600.0  # strictly inside the upper bound (4.7)
    # left-right symmetry of the envelope (mirror sector j <-> n/2 - 1 - j)
    n = b.n_sectors
    j = np.arange(n)
    assert np.nanmax(np.abs(b.radius_m - b.radius_m[(n // 2 - 1 - j) % n])) < 1e-9
    assert 578.0 < b.forward_min_radius_m < 579.0


def test_boundary_of_thesis_contains_5000_random_paths(thesis_boundary):
    rp = sample_random_paths(5000, 500.0, 20.0, 42)
    pts = np.concatenate(deadline_endpoints(rp.end_poses, 200.0))
    assert thesis_boundary.contains(pts).all()


# ------------------------------------------------------------------------- movement (A.9)-(A.10)


def test_movement_transform_rotates_with_the_heading():
    pts = np.array([[0.0, 10.0], [3.0, 0.0]])
    same = movement_transform(pts, [[0.0, 0.0, np.pi / 2]])
    assert np.allclose(same[0], pts)
    # after a right turn by phi the heading is pi/2 - phi: points ahead rotate clockwise
    phi = 0.4
    pose = turn_then_straight_poses([phi], 20.0, 20.0 * phi)
    moved = movement_transform([[0.0, 10.0]], pose)[0, 0]
    assert np.allclose(
        moved, pose[0, :2] + 10.0 * np.array([np.cos(pose[0, 2]), np.sin(pose[0, 2])])
    )
    assert moved[0] > pose[0, 0]  # to the right of the new position


def test_shifted_sets_lie_in_the_deadline_set_of_the_longer_horizon(small_boundary):
    d, w, rho = SMALL["length_m"], SMALL["width_m"], SMALL["rho_m"]
    v, t_mov = 5.0, 2.0
    # the sector-maximum points are true deadline points; moved, they are deadline points of the
    # horizon d + v t_mov (paths concatenate), so the longer set's boundary must contain them
    pts = small_boundary.argmax_points_m[np.isfinite(small_boundary.radius_m)]
    poses, shifted = shifted_deadline_sets(pts, rho, v, t_mov, n_moves=31)
    longer = deadline_boundary(d + v * t_mov, w, rho, spacing_m=0.4)
    assert longer.excess_m(shifted.reshape(-1, 2)).max() <= longer.tolerance_m
    # straight move by m: the farthest point moves out by exactly m, as does the longer set's max
    straight = shifted[len(poses) // 2]
    assert np.hypot(*straight.T).max() == pytest.approx(
        small_boundary.max_radius_m + v * t_mov, abs=1e-3
    )
    assert longer.max_radius_m == pytest.approx(small_boundary.max_radius_m + v * t_mov, abs=0.05)
