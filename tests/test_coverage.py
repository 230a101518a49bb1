import pytest

from aheadcover.coverage import min_uav_speed
from aheadcover.errors import ParameterError
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.lawnmower import LawnmowerPlanner
from aheadcover.simulation.raster import rasterize


def test_straight_min_speed_matches_thesis(straight_corridor):
    """Table 3.2 control case: between 20 (theory, w/f·v_gv) and 21 m/s (thesis simulation)."""
    res = min_uav_speed(ConformalPlanner(), straight_corridor, cell_m=1.0, tolerance_mps=0.05)
    assert 20.0 <= res.min_uav_speed_mps <= 21.0
    assert res.lower_bound_mps == pytest.approx(20.0)
    assert res.upper_bound_mps == pytest.approx(40.0)
    assert res.coverage_fraction >= res.required_fraction
    # the answer is a threshold: just below it the requirement fails
    below = [fr for v, fr in res.evaluations if v < res.min_uav_speed_mps]
    assert below and max(v for v, _ in res.evaluations if v < res.min_uav_speed_mps) >= (
        res.min_uav_speed_mps - 0.05 - 1e-9)
    assert all(fr < res.required_fraction for v, fr in res.evaluations
               if v < res.min_uav_speed_mps)


def test_strict_full_coverage_needs_the_startup_margin(straight_corridor):
    """Every cell (fraction 1): after the thesis's delay Δt = f/v_gv the second traversal's far
    end is the last to be reached in time: its corner cell at lateral ℓ, δ past the swath
    boundary, is seen at (w + ℓ + (w - f)/2 - f/2)/v = (500 + ℓ)/v and expires at 30 + δ/5 s,
    so v* = (500 + ℓ)/(30 + δ/5) — 23.24 m/s for the 1 m cells' ℓ = 199.5, δ = 0.5
    (docs/thesis-notes.md, ch. 3.2)."""
    ras = rasterize(straight_corridor, 1.0)
    res = min_uav_speed(ConformalPlanner(), straight_corridor, ras, required_fraction=1.0,
                        tolerance_mps=0.02)
    assert res.min_uav_speed_mps == pytest.approx(699.5 / 30.1, abs=0.03)


def test_tighter_curves_need_more_speed():
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.routes.generators import thesis_route

    speeds = {}
    for name in ("straight", "r200", "r1000"):
        c = Corridor(thesis_route(name), 400.0, 5.0, 100.0)
        speeds[name] = min_uav_speed(ConformalPlanner(), c, cell_m=4.0,
                                     tolerance_mps=0.25).min_uav_speed_mps
    assert speeds["r200"] > speeds["r1000"] > speeds["straight"]


def test_lawnmower_search_and_bad_fraction(straight_corridor):
    res = min_uav_speed(LawnmowerPlanner(), straight_corridor, cell_m=4.0, tolerance_mps=0.2)
    assert 18.0 < res.min_uav_speed_mps <= 21.0
    with pytest.raises(ParameterError):
        min_uav_speed(LawnmowerPlanner(), straight_corridor, cell_m=4.0, required_fraction=1.5)


def test_a_billion_cell_raster_is_refused_before_allocating(straight_corridor):
    """A 10⁹-cell request is refused before any large allocation, with the estimate."""
    import tracemalloc

    tracemalloc.start()
    with pytest.raises(ParameterError, match=r"needs about [\d.,]+ (MiB|GiB) .* over the memory limit"):
        rasterize(straight_corridor, 0.028)  # 2000 m × 400 m at 2.8 cm: ~1.0e9 cells
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 50 * 1024**2  # nothing near the ~60 GB the raster would need


# ------------------------------------------------- the search always ends (issue 16, item 6)
@pytest.mark.parametrize("tol", [1e-300, 5e-5, 0.0])
def test_a_tolerance_finer_than_any_uav_holds_is_refused(straight_corridor, tol):
    with pytest.raises(ParameterError, match="tolerance must be"):
        min_uav_speed(ConformalPlanner(), straight_corridor, cell_m=10.0, tolerance_mps=tol)


@pytest.mark.parametrize("threshold", [20.0 + 1e-7, 23.456789012345, 39.99999999])
def test_the_bisection_ends_within_its_step_cap_at_the_finest_tolerance(
        straight_corridor, monkeypatch, threshold):
    """A step function of the speed stands in for the simulator; at the finest tolerance the
    search ends within the bracket evaluations plus MAX_BISECTION_STEPS, and the answer is
    within that tolerance above the threshold."""
    from types import SimpleNamespace

    import aheadcover.coverage as speed
    from aheadcover.limits import MAX_BISECTION_STEPS, MIN_TOLERANCE_MPS

    calls = []

    def fake(plan, raster, orientation="heading", progress=None):
        calls.append(plan.speed_mps)
        return SimpleNamespace(coverage_fraction=1.0 if plan.speed_mps >= threshold else 0.5)

    monkeypatch.setattr(speed, "simulate", fake)
    ras = rasterize(straight_corridor, 20.0)
    res = min_uav_speed(ConformalPlanner(), straight_corridor, raster=ras,
                        tolerance_mps=MIN_TOLERANCE_MPS)
    assert threshold <= res.min_uav_speed_mps <= threshold + MIN_TOLERANCE_MPS
    assert len(calls) <= 2 + MAX_BISECTION_STEPS


def test_cover_is_the_plan_simulated_on_the_corridor_raster():
    """The façade computes exactly what the two steps compute, and plans at the given speed."""
    import numpy as np

    from aheadcover.coverage import cover
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.geometry.route import Route
    from aheadcover.plans.trimmed import TrimmedPlanner
    from aheadcover.simulation.simulate import simulate

    # 600 m: the trimmed planner plans three times here, seconds each on 2 km (issue 21)
    straight_corridor = Corridor(Route.straight(600.0), 400.0, 5.0, 100.0)
    for planner, speed in ((ConformalPlanner(), 24.0), (TrimmedPlanner(), 21.5)):
        ras = rasterize(straight_corridor, 8.0)
        want = simulate(planner.plan(straight_corridor, speed), ras)
        got = cover(straight_corridor, planner, speed, cell_m=8.0)
        np.testing.assert_array_equal(got.cover_time_s, want.cover_time_s)
        assert got.plan.speed_mps == speed and got.summary() == want.summary()
        again = cover(straight_corridor, planner, speed, raster=ras, orientation="north")
        assert again.raster is ras and again.orientation == "north"


@pytest.mark.parametrize("threshold", [3.0, 7.123456, 9.999])
def test_bisect_speed_finds_a_monotone_threshold_to_its_tolerance(threshold):
    from aheadcover.coverage import bisect_speed

    calls = []

    def ok(v):
        calls.append(v)
        return v >= threshold

    v = bisect_speed(ok, 1.0, 10.0, 0.01)
    assert threshold <= v <= threshold + 0.01 and ok(v)
    assert len(calls) - 1 <= 10  # ceil(log2(9 / 0.01)) halvings


def test_bisect_speed_always_ends():
    """A tolerance of 0 ends at the step cap; without a cap in reach, once the bracket is one
    floating-point step wide — with a speed that succeeded, just above the threshold."""
    import math

    from aheadcover.coverage import bisect_speed
    from aheadcover.limits import MAX_BISECTION_STEPS

    n = [0]

    def ok(v):
        n[0] += 1
        return v >= math.pi

    v = bisect_speed(ok, 1.0, 10.0, 0.0)
    assert n[0] == MAX_BISECTION_STEPS and 0 <= v - math.pi <= 9.0 / 2**MAX_BISECTION_STEPS
    n[0] = 0
    v = bisect_speed(ok, 1.0, 10.0, 0.0, max_steps=10_000)
    assert v == math.nextafter(math.pi, math.inf) or v == math.pi
    assert n[0] < 60  # 9 / 2**k reaches the spacing of doubles near pi (4.4e-16) by k = 55
