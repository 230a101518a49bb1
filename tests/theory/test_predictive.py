"""Bounds of ch. 4.2-4.3 and appendix A.2-A.3, checked against sampling and the numeric boundary."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from aheadcover.errors import ParameterError
from aheadcover.kinematics.reachable import (
    deadline_boundary,
    deadline_endpoints,
    reachable_boundary,
    sample_random_paths,
)
from aheadcover.theory.predictive import (
    arc_policy_radius,
    arc_policy_speed,
    deadline_end_distance,
    farthest_deadline_distance,
    lower_bound_angle,
    necessary_uav_speed,
    predictive_bounds,
    r_lower,
    r_upper,
    string_free_length,
    tangent_shell_side_extent,
    validate_predictive_parameters,
    worked_example_ratio,
    worked_example_rho,
)

GRID = [
    (d, w, rho)
    for d, w, rho in itertools.product(
        [100.0, 200.0, 500.0, 1000.0, 3000.0], [20.0, 50.0, 200.0, 600.0], [5.0, 20.0, 50.0]
    )
    if string_free_length(d, w, rho) >= 2 * rho
]
KEYS = {
    "r_lower_m",
    "r_upper_m",
    "r_exact_min_m",
    "r_exact_max_m",
    "necessary_uav_speed_mps",
    "sufficient_uav_speed_mps",
}


@pytest.fixture(scope="module")
def thesis():
    """The worked example d_map = 500, w = 200 with f = 100 (ch. 4.4) and rho = 20."""
    b = deadline_boundary(500.0, 200.0, 20.0)
    return b, predictive_bounds(500.0, 200.0, 100.0, 20.0, 5.0, boundary=b)


# ----------------------------------------------------------------------------- (4.4), A.2, A.3


def test_L_is_the_distance_to_the_deadline_end_at_top_dead_centre():
    d, w = 500.0, 200.0
    left, right = deadline_endpoints([[0.0, d, np.pi / 2]], w)
    assert deadline_end_distance(d, w) == pytest.approx(np.linalg.norm(left))
    assert deadline_end_distance(d, w) == pytest.approx(np.linalg.norm(right))
    assert deadline_end_distance(d, w, reading="printed") > np.linalg.norm(left) + 9.0


@pytest.mark.parametrize(("d", "w", "rho"), GRID)
def test_string_geometry_of_a2_is_the_x_axis_crossing_of_the_reachable_boundary(d, w, rho):
    # the string of length L wrapping the turning circle is (4.2)-(4.3) with v t = L; with the exact
    # angle of A.2 it meets the x-axis at x = r_D
    L = deadline_end_distance(d, w)
    theta = lower_bound_angle(string_free_length(d, w, rho), rho, method="exact")
    x, y = reachable_boundary([np.pi / 2 + theta], rho, 1.0, L)[0]
    assert abs(y) < 1e-7 * L
    assert x == pytest.approx(r_lower(d, w, rho, method="exact"), rel=1e-9)


@pytest.mark.parametrize(("d", "w", "rho"), GRID)
def test_small_angle_lemma_a31_underestimates(d, w, rho):
    free = string_free_length(d, w, rho)
    th_small = lower_bound_angle(free, rho)
    th_exact = lower_bound_angle(free, rho, method="exact")
    assert th_exact <= th_small + 1e-12  # the small-angle root is an upper bound of the angle
    assert r_lower(d, w, rho) <= r_lower(d, w, rho, method="exact") + 1e-9
    # (4.4) in closed form equals the A.19 form with the (A.18) angle
    closed = rho + np.sqrt(rho**2 + (free / 2 + np.sqrt(free * free - 4 * rho * rho) / 2) ** 2)
    assert r_lower(d, w, rho) == pytest.approx(closed, rel=1e-12)


def test_small_angle_error_is_small_when_d_map_dominates():
    rel = [
        1 - r_lower(d, w, rho) / r_lower(d, w, rho, method="exact")
        for d, w, rho in GRID
        if d >= 20 * rho
    ]
    assert max(rel) < 1e-3


@pytest.mark.parametrize(("d", "w", "rho"), GRID)
def test_corrected_r_lower_fits_in_the_tangent_deadlines(d, w, rho):
    # r_D is defined as the largest forward arc inside the set of tangent deadlines: with the
    # corrected L it is <= the tangent deadlines' extent on the x-axis
    assert r_lower(d, w, rho) <= tangent_shell_side_extent(d, w, rho) + 1e-9


def test_printed_r_lower_pokes_out_of_the_tangent_deadlines():
    assert (
        r_lower(500.0, 200.0, 20.0, reading="printed")
        > tangent_shell_side_extent(500.0, 200.0, 20.0) + 5.0
    )


def test_r_lower_below_the_numeric_nearest_forward_extent(thesis):
    b, out = thesis
    assert out["r_lower_m"] <= b.forward_min_radius_m - b.tolerance_m
    assert out["r_lower_printed_m"] <= b.forward_min_radius_m - b.tolerance_m
    assert out["r_lower_m"] < out["r_exact_min_m"]


@pytest.mark.parametrize(("d", "w", "rho"), [(150.0, 50.0, 20.0), (120.0, 100.0, 10.0)])
def test_r_lower_below_the_numeric_nearest_forward_extent_small(d, w, rho):
    b = deadline_boundary(d, w, rho, spacing_m=0.8)
    assert r_lower(d, w, rho) <= b.forward_min_radius_m - b.tolerance_m
    assert r_upper(d, w) >= b.max_radius_m + b.tolerance_m


# ----------------------------------------------------------------------------- (4.7)


@pytest.mark.parametrize(
    ("d", "w", "rho"), [(500.0, 200.0, 20.0), (150.0, 50.0, 20.0), (60.0, 80.0, 30.0)]
)
def test_every_sampled_deadline_endpoint_is_within_r_upper(d, w, rho):
    rp = sample_random_paths(5000, d, rho, 5)
    pts = np.concatenate(deadline_endpoints(rp.end_poses, w))
    assert np.hypot(pts[:, 0], pts[:, 1]).max() <= r_upper(d, w)
    assert np.hypot(pts[:, 0], pts[:, 1]).max() <= farthest_deadline_distance(d, w, rho) + 1e-9


def test_farthest_extent_closed_form_matches_numeric_boundary(thesis):
    b, out = thesis
    assert out["r_farthest_closed_form_m"] == pytest.approx(b.max_radius_m, abs=b.tolerance_m)
    assert out["r_exact_max_m"] < out["r_upper_m"] - 9.0


# ----------------------------------------------------------------------------- speeds


def test_necessary_speed_balances_demand_and_mapping_rates():
    # (4.6): f v_uav = pi r_D v_gv ; the demand rate from a polyline half circle of radius r
    r, f, v = 480.0, 100.0, 5.0
    a = np.linspace(0, np.pi, 100001)
    arc = np.sum(np.hypot(np.diff(r * np.cos(a)), np.diff(r * np.sin(a))))
    assert necessary_uav_speed(r, f, v) * f == pytest.approx(arc * v, rel=1e-8)


def _first_forward_violation(radius_m, r_outer, f, v=1.0, n_pass=60):
    """1-D forward check of the arc policy: pass k maps [R - f/2, R + f/2] ahead of the GV's
    position at the start of the pass, at the latest at its end; a point must be mapped before it
    comes within r_outer of the GV. Returns the smallest margin [m] over sampled points."""
    T = f / v
    margins = []
    for k in range(n_pass):
        gv0 = v * k * T
        pts = gv0 + np.linspace(radius_m - f / 2, radius_m + f / 2, 201)
        mapped_at = (k + 1) * T  # worst case: at the end of the pass
        margins.append(np.min(pts - (v * mapped_at + r_outer)))
    return min(margins)


def test_arc_radius_3f_over_2_is_the_smallest_that_works():
    r_outer, f = 600.0, 100.0
    R = arc_policy_radius(r_outer, f)
    assert R == 750.0
    assert _first_forward_violation(R, r_outer, f) >= -1e-9
    assert _first_forward_violation(R - 1.0, r_outer, f) < 0.0
    # consecutive passes tile the forward direction without gaps
    lo = [k * f + R - f / 2 for k in range(3)]
    hi = [k * f + R + f / 2 for k in range(3)]
    assert all(np.isclose(hi[k], lo[k + 1]) for k in range(2))


def test_arc_pass_ground_path_is_at_most_pi_R_plus_f():
    # UAV on a half circle of radius R around a GV that advances f during the pass
    R, f = 750.0, 100.0
    s = np.linspace(0.0, 1.0, 200001)
    x = R * np.cos(np.pi * s)
    y = R * np.sin(np.pi * s) + f * s
    ground = np.sum(np.hypot(np.diff(x), np.diff(y)))
    assert np.pi * R < ground <= np.pi * R + f
    assert arc_policy_speed(600.0, f, 1e12, 1.0) == pytest.approx((np.pi * R + f) / f, rel=1e-9)


def test_rotation_term_keeps_the_uav_on_the_rotating_arc():
    # GV turning at v/rho: a point fixed at radius R in the GV frame moves at R v / rho
    R, rho, v, dt = 750.0, 20.0, 5.0, 1e-4
    ang = v * dt / rho
    p0, p1 = np.array([R, 0.0]), R * np.array([np.cos(ang), np.sin(ang)])
    extra = arc_policy_speed(600.0, 100.0, rho, v) - arc_policy_speed(
        600.0, 100.0, rho, v, include_rotation=False
    )
    assert extra == pytest.approx(np.linalg.norm(p1 - p0) / dt, rel=1e-6)


def test_worked_example_readings():
    # corrected: f = 100 (the footprint of ch. 4.4) and rho = 20 give 62.1 ~ 60 ...
    assert worked_example_ratio(100.0, 20.0) == pytest.approx(62.06, abs=0.01)
    rho = worked_example_rho(100.0)
    assert rho == pytest.approx(21.16, abs=0.01)
    assert worked_example_ratio(100.0, rho) == pytest.approx(60.0)
    # ... without rotation 60 needs f = 34.7 m
    assert worked_example_ratio(34.7, None) == pytest.approx(60.0, abs=0.05)
    # printed (pi twice): even without rotation the ratio exceeds 60 for every f below 134 m
    assert np.isnan(worked_example_rho(100.0, reading="printed"))
    assert worked_example_ratio(133.0, None, reading="printed") > 60.0
    assert worked_example_rho(150.0, reading="printed") > 500.0


# ----------------------------------------------------------------------------- predictive_bounds


def test_predictive_bounds_keys_and_order(thesis):
    """The answer first, every key explained (PREDICTIVE_KEYS, printed by --help), and the
    orders that must hold between the radii and between proven and thesis speeds."""
    from aheadcover.theory.keys import PREDICTIVE_KEYS

    _, out = thesis
    assert list(out) == list(PREDICTIVE_KEYS)
    assert list(out)[:2] == ["necessary_uav_speed_mps", "sufficient_uav_speed_mps"]
    assert KEYS <= set(out)
    assert out["r_lower_m"] <= out["r_exact_min_m"] <= out["r_exact_max_m"] <= out["r_upper_m"]
    assert out["thesis_4_5_necessary_uav_speed_mps"] <= out["thesis_4_5_necessary_uav_speed_exact_mps"]
    assert out["thesis_4_8_sufficient_uav_speed_exact_mps"] \
        <= out["thesis_4_8_sufficient_uav_speed_mps"] < out["sufficient_uav_speed_mps"]
    # the proven necessary speed is below the thesis's unproven (4.5), and the bound without the
    # f-per-metre premise below that
    assert out["necessary_uav_speed_any_footprint_motion_mps"] < out["necessary_uav_speed_mps"] \
        < out["thesis_4_5_necessary_uav_speed_mps"]
    assert out["sufficient_speed_ratio"] == pytest.approx(
        out["sufficient_uav_speed_mps"] / 5.0, rel=1e-12)
    assert out["r_lower_third_reading_m"] == pytest.approx(476.3, abs=0.05)  # issue 18 item 5
    assert all(isinstance(v, float) for v in out.values())


@pytest.mark.parametrize(("d", "w", "rho"), [(500.0, 200.0, 20.0), (500.0, 300.0, 20.0),
                                             (800.0, 150.0, 50.0), (300.0, 400.0, 10.0)])
def test_the_proven_necessary_speed_rests_on_a_width_the_gv_can_reach(d, w, rho):
    """necessary = W v_gv / f with W the deadline set's width across the heading. W must not
    exceed the true width (else the bound would not be proven). The widest path: a quarter turn
    at rho, a straight, and a partial turn back by pi/2 - phi, phi = asin(rho / (rho + w/2)),
    after which the deadline segment's far end lies rho + d - pi rho + rho phi
    + (rho + w/2) cos(phi) to the side (628.35 m for d = 500, w = 300, rho = 20). W must match
    that witness from below within the boundary's tolerance, and never exceed it (a W inflated
    by a metre fails) — nor the trivial cap d + w/2 (no deadline point is farther)."""
    b = deadline_boundary(d, w, rho)
    out = predictive_bounds(d, w, 100.0, rho, 5.0, boundary=b)
    width = out["deadline_set_width_m"]
    phi = math.asin(rho / (rho + w / 2.0))
    side = rho + d - math.pi * rho + rho * phi + (rho + w / 2.0) * math.cos(phi)
    assert 2.0 * (side - b.spacing_m) <= width <= 2.0 * side + 1e-3
    assert width <= 2.0 * (d + w / 2.0)
    # every point behind W is a possible deadline: within d + w/2 of the GV, as the maximum says
    pts = b.argmax_points_m[np.all(np.isfinite(b.argmax_points_m), axis=1)]
    assert np.all(np.hypot(pts[:, 0], pts[:, 1]) <= d + w / 2.0 + 1e-9)
    assert out["necessary_uav_speed_mps"] == pytest.approx(width * 5.0 / 100.0, rel=1e-12)
    assert out["necessary_uav_speed_any_footprint_motion_mps"] == pytest.approx(
        width * 5.0 / (100.0 * math.sqrt(2.0)), rel=1e-12)


def test_bounds_predictive_help_names_every_key(capsys):
    from aheadcover.cli import main
    from aheadcover.theory.keys import PREDICTIVE_KEYS

    assert main(["bounds", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for key, what in PREDICTIVE_KEYS.items():
        assert f"{key}: {' '.join(what.split())}" in text


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"rho_m": 0.0}, "rho_m"),
        ({"rho_m": -5.0}, "rho_m"),
        ({"width_m": 0.0}, "width_m"),
        ({"width_m": -1.0}, "width_m"),
        ({"d_map_m": 30.0}, "d_map_m"),  # < rho pi / 2 = 31.4
        ({"footprint_m": 200.0}, "footprint_m"),  # f >= w
        ({"footprint_m": 0.0}, "footprint_m"),
        ({"gv_speed_mps": 0.0}, "gv_speed_mps"),
        ({"d_map_m": float("nan")}, "d_map_m"),
        ({"rho_m": "abc"}, "rho_m"),
    ],
)
def test_bad_input_raises_one_line_parameter_error(kwargs, name):
    args = {
        "d_map_m": 500.0,
        "width_m": 200.0,
        "footprint_m": 100.0,
        "rho_m": 20.0,
        "gv_speed_mps": 5.0,
    }
    args.update(kwargs)
    with pytest.raises(ParameterError) as err:
        validate_predictive_parameters(**args)
    msg = str(err.value)
    assert name in msg and "\n" not in msg
    with pytest.raises(ParameterError, match=name):
        predictive_bounds(**args)


def test_small_angle_estimate_undefined_below_2_rho():
    # l = L - pi rho / 2 = 34.8 m is in [pi/2 rho, 2 rho): the string reaches the x-axis (exact
    # angle exists) but (A.18) has no real root
    assert 0.5 * np.pi * 20.0 < string_free_length(66.0, 10.0, 20.0) < 40.0
    with pytest.raises(ParameterError, match="d_map_m"):
        r_lower(66.0, 10.0, 20.0)
    assert r_lower(66.0, 10.0, 20.0, method="exact") > 0.0
    # l < pi/2 rho: the string never reaches the x-axis
    with pytest.raises(ParameterError, match="d_map_m"):
        r_lower(60.0, 10.0, 20.0, method="exact")
