"""Chapter 4.4 on routes the UAV does not know: naive fails, the arc policy's bounds hold."""

import csv

import numpy as np
import pytest

from aheadcover.experiments import chapter4 as ch4
from aheadcover.kinematics.reachable import deadline_boundary
from aheadcover.plans.predictive import ArcPolicyPlanner, NaiveLawnmowerPlanner, gv_start_time_s
from aheadcover.theory.predictive import predictive_bounds

CELL_M = 20.0


@pytest.fixture(scope="module")
def fig_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig44")
    return out, ch4.fig_4_4(out, cell_m=CELL_M)


@pytest.fixture(scope="module")
def boundary():
    return deadline_boundary(ch4.D_MAP_M, ch4.WIDTH_M, ch4.RHO_M, estimate_tolerance=False)


@pytest.mark.parametrize("name", ch4.ROUTES)
def test_test_routes_are_drivable_and_leave_the_premapped_disc(name):
    route = ch4.ch4_route(name)
    assert route.max_abs_curvature() <= 1.0 / ch4.RHO_M * (1 + 1e-9)
    assert route.length_m == pytest.approx(ch4.ROUTE_LENGTH_M)
    c = ch4.ch4_corridor(route)
    ras, n_pre = ch4.responsible_raster(c, CELL_M)
    assert ras.n_cells > 0.3 * (ras.n_cells + n_pre)
    r0 = ch4.premap_radius_m()
    assert r0 == pytest.approx(ch4.D_MAP_M + ch4.WIDTH_M / 2 + 2 * ch4.FOOTPRINT_M)
    assert np.all(np.hypot(ras.x, ras.y) > r0)


def test_speeds_of_section_4_4():
    sp = ch4.ch4_speeds()
    assert sp["thesis_4_5_necessary_mps"] == pytest.approx(90.72, abs=0.01)
    assert sp["thesis_4_8_sufficient_mps"] == pytest.approx(374.31, abs=0.01)
    assert sp["sufficient_gap_free_mps"] == pytest.approx(396.85, abs=0.01)
    assert sp["area_rate_lower_mps"] < sp["thesis_4_5_necessary_mps"] < sp["thesis_4_8_sufficient_mps"]


def test_fig_4_4_naive_fails_off_the_straight_and_the_bounds_bracket_the_arc_policy(fig_rows):
    out, rows = fig_rows
    by = {(r["route"], r["planner"], round(r["uav_speed_mps"], 3)): r for r in rows}
    sp = ch4.ch4_speeds()
    v_nec, v_suf = round(sp["thesis_4_5_necessary_mps"], 3), round(sp["sufficient_gap_free_mps"], 3)
    for name in ch4.ROUTES:
        naive = by[(name, "naive-lawnmower", 300.0)]
        # the naive lawn mower at 300 m/s covers only the straight route
        assert naive["complete"] is (name == "straight")
        if name != "straight":
            assert naive["coverage_fraction"] < 0.8
        # necessary speed: the arc policy below it misses cells on every route
        low = by[(name, "arc-policy", v_nec)]
        assert low["cells_expired"] + low["cells_unseen"] > 0.2 * low["cells_total"]
        # sufficient speed: every cell of every test route seen before the deadline reaches it
        high = by[(name, "arc-policy", v_suf)]
        assert high["complete"] and high["cells_total"] > 500
    csv_rows = list(csv.DictReader(open(out / "fig-4.4.csv")))
    assert len(csv_rows) == 3 * len(ch4.ROUTES)
    assert (out / "fig-4.4.png").stat().st_size > 50_000


def test_naive_failure_does_not_depend_on_speed():
    """The naive planner covers the expected corridor only: 3x the speed sees the same cells."""
    c = ch4.ch4_corridor(ch4.ch4_route("turn"))
    ras, _ = ch4.responsible_raster(c, CELL_M)
    a = ch4.run_case(NaiveLawnmowerPlanner(), c, ras, 300.0)
    b = ch4.run_case(NaiveLawnmowerPlanner(), c, ras, 900.0)
    assert a.coverage_fraction < 0.8
    assert np.array_equal(a.covered, b.covered)


@pytest.mark.parametrize("name", ["s-curve-rho", "random-5"])
def test_at_the_sufficient_speed_every_possible_deadline_is_already_mapped(name, boundary):
    """Sufficiency on *any* route, not only the test routes: at sampled times every point inside the
    outer boundary of the possible deadlines 𝒟(t) of the GV's current pose has been seen."""
    c = ch4.ch4_corridor(ch4.ch4_route(name))
    sp = ch4.ch4_speeds()
    t0 = gv_start_time_s(c)
    times = np.linspace(t0 + 60.0, c.end_time_s - 1.0, 6)
    # the speed `bounds predictive` calls sufficient is the one simulated here
    v_suf = predictive_bounds(ch4.D_MAP_M, ch4.WIDTH_M, ch4.FOOTPRINT_M, ch4.RHO_M,
                              ch4.GV_SPEED_MPS, boundary=boundary)["sufficient_uav_speed_mps"]
    assert v_suf == pytest.approx(sp["sufficient_gap_free_mps"], rel=1e-12)
    plan = ArcPolicyPlanner().plan(c, v_suf)
    rows = ch4.unmapped_possible_deadlines(plan, c, times, boundary=boundary, cell_m=CELL_M)
    assert sum(r["cells_checked"] for r in rows) > 2000
    assert all(r["cells_unmapped"] == 0 for r in rows)
    # and the check can fail: the thesis's pass rate (one pass per f) leaves possible deadlines
    # unmapped at the thesis's sufficient speed
    thesis = ArcPolicyPlanner(pass_rate="thesis").plan(c, sp["thesis_4_8_sufficient_mps"])
    bad = ch4.unmapped_possible_deadlines(thesis, c, times, boundary=boundary, cell_m=CELL_M)
    assert sum(r["cells_unmapped"] for r in bad) > 0


def test_arc_policy_minimum_speed_on_the_straight_route_lies_between_the_bounds():
    """Bisection on the straight route: above the necessary speed (4.5), below (4.8) without the
    rotation term (with gap-free passes: 170.4 m/s)."""
    c = ch4.ch4_corridor(ch4.ch4_route("straight"))
    ras, _ = ch4.responsible_raster(c, CELL_M)
    sp = ch4.ch4_speeds()
    v_min, evals = ch4.min_success_speed(ArcPolicyPlanner(), c, ras, 0.5 * sp["thesis_4_5_necessary_mps"],
                                         sp["sufficient_gap_free_mps"], tolerance_mps=5.0)
    c_fac = 1.158460654713
    no_rotation = (c_fac * np.pi * sp["arc_radius_m"] + ch4.FOOTPRINT_M) / ch4.FOOTPRINT_M
    assert v_min is not None
    assert sp["thesis_4_5_necessary_mps"] < v_min <= no_rotation * ch4.GV_SPEED_MPS
    assert len(evals) >= 4


@pytest.mark.slow
def test_arc_speed_table_every_route_between_the_bounds(tmp_path):
    rows = ch4.arc_speed_table(tmp_path, cell_m=10.0)
    for r in rows:
        assert r["thesis_4_5_necessary_mps"] < r["arc_min_speed_mps"] <= r["sufficient_gap_free_mps"]
        assert r["arc_coverage_below_thesis_4_5"] < 1.0
        assert (r["naive_coverage_at_300_mps"] == 1.0) is (r["route"] == "straight")
    assert (tmp_path / "ch4-speeds.csv").exists()
