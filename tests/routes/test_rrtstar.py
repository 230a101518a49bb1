"""RRT* routes among obstacles (ch. 5.5): collision-free, smooth, seeded, clear errors."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, box

from aheadcover.errors import RouteError
from aheadcover.routes.rrtstar import RouteNotFoundError, RRTStarOptions, plan_route
from aheadcover.selective.environment import Environment, random_environment


@pytest.fixture(scope="module")
def world() -> Environment:
    return random_environment(80, seed=3001)


@pytest.fixture(scope="module")
def planned(world: Environment):  # type: ignore[no-untyped-def]
    return plan_route(world, RRTStarOptions(seed=5))


def test_route_is_collision_free_with_clearance(world, planned) -> None:  # type: ignore[no-untyped-def]
    route = planned.route
    pts = route.sample(0.5)
    d = shapely.distance(shapely.points(pts), world.obstacle_union)
    assert d.min() >= 0.5 * 10.0 - 1e-6
    assert planned.min_clearance_m == pytest.approx(d.min(), abs=0.3)
    # the RRT* polyline itself keeps the full clearance (exact segment tests)
    raw = LineString(planned.raw_path_m)
    assert raw.distance(world.obstacle_union) >= 10.0 * np.cos(np.pi / 32) - 1e-6


def test_route_is_smooth_curvature_bounded_and_arc_length(world, planned) -> None:  # type: ignore[no-untyped-def]
    route = planned.route
    assert route.max_abs_curvature() <= 1.0 / planned.fillet_radius_used_m * (1 + 1e-9)
    np.testing.assert_allclose(route.position(0.0), world.start_m, atol=1e-6)
    np.testing.assert_allclose(route.position(route.length_m), world.finish_m, atol=1e-6)
    s = np.linspace(0.0, route.length_m, 4001)
    step = np.hypot(*np.diff(route.position(s), axis=0).T)
    np.testing.assert_allclose(step, s[1] - s[0], rtol=1e-3)  # |dP/ds| = 1
    assert route.length_m <= planned.shortcut_length_m + 1e-6 <= planned.rrt_cost_m + 1e-6


def test_same_seed_same_route_and_other_seed_differs(world, planned) -> None:  # type: ignore[no-untyped-def]
    again = plan_route(world, RRTStarOptions(seed=5))
    np.testing.assert_array_equal(again.raw_path_m, planned.raw_path_m)
    assert again.stopped_by == "iterations"
    other = plan_route(world, RRTStarOptions(seed=6))
    assert other.raw_path_m.shape != planned.raw_path_m.shape or \
        not np.array_equal(other.raw_path_m, planned.raw_path_m)


def test_unreachable_finish_is_a_clear_error() -> None:
    # the finish sits in a walled courtyard whose gaps are narrower than 2 × clearance
    walls = (box(700, 700, 900, 710), box(700, 890, 900, 900), box(700, 715, 710, 885),
             box(890, 715, 900, 885))
    env = Environment((0, 0, 1000, 1000), walls, (100, 100), (800, 800))
    with pytest.raises(RouteNotFoundError, match="no collision-free route") as ei:
        plan_route(env, RRTStarOptions(max_iterations=300))
    assert isinstance(ei.value, RouteError) and "\n" not in str(ei.value)


def test_start_too_close_to_an_obstacle() -> None:
    env = Environment((0, 0, 1000, 1000), (box(100, 100, 200, 200),), (95, 150), (900, 900))
    with pytest.raises(RouteNotFoundError, match="within the clearance"):
        plan_route(env)


def test_wall_clock_limit_stops_the_search() -> None:
    env = Environment((0, 0, 1000, 1000), (box(450, 0, 550, 900),), (100, 100), (900, 100))
    res = plan_route(env, RRTStarOptions(max_iterations=10_000_000, time_limit_s=0.3))
    assert res.stopped_by == "time"
    assert res.planner_time_s < 2.0
    assert LineString(res.route.sample(1.0)).distance(env.obstacle_union) >= 5.0 - 1e-6


def test_no_nanobind_leak_warnings_at_exit() -> None:
    code = textwrap.dedent("""
        from shapely.geometry import box
        from aheadcover.selective.environment import Environment
        from aheadcover.routes.rrtstar import plan_route, RRTStarOptions
        env = Environment((0, 0, 1000, 1000), (box(450, 0, 550, 900),), (100, 100), (900, 100))
        r = plan_route(env, RRTStarOptions(max_iterations=200))
        print(round(r.route.length_m))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True)
    assert "leaked" not in out.stderr
    assert out.stdout.strip().isdigit()  # nothing else on stdout (OMPL logs silenced)
