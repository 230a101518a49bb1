import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aheadcover.coverage import min_uav_speed
from aheadcover.geometry.corridor import Corridor
from aheadcover.kinematics.dubins import dubins_arcpath, dubins_lengths
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.turns import TurnAwarePlanner, with_dubins_transits
from aheadcover.routes.generators import thesis_route
from aheadcover.simulation.raster import rasterize

pose = st.tuples(st.floats(-80, 80), st.floats(-80, 80), st.floats(-np.pi, np.pi))


@settings(max_examples=60)
@given(pose, pose, st.floats(0.5, 40.0))
def test_dubins_arcpath_is_ompls_shortest_path(a, b, r):
    p = dubins_arcpath(a, b, r)
    if p is None:
        assert np.hypot(a[0] - b[0], a[1] - b[1]) < 1e-6
        return
    assert p.total_length == pytest.approx(dubins_lengths(a, b, r)[0], rel=1e-7, abs=1e-7)
    ex, ey, eh = p.end_pose()
    assert np.hypot(ex - b[0], ey - b[1]) < 1e-5
    assert abs(np.angle(np.exp(1j * (eh - b[2])))) < 1e-6
    assert p.n_pieces <= 3
    assert np.all((p.curvature == 0) | np.isclose(np.abs(p.curvature), 1 / r))
    # tangent-continuous: a Dubins path has no corners
    ends = p.piece_ends()
    assert np.allclose(np.angle(np.exp(1j * (p.heading0[1:] - ends[:-1, 2]))), 0, atol=1e-9)


def test_turn_aware_plan_keeps_traversals_and_costs_speed():
    c = Corridor(thesis_route("straight"), 400.0, 5.0, 100.0)
    plan = ConformalPlanner().plan(c, 30.0)
    smooth = with_dubins_transits(plan, 25.0)
    trav = [i for i, lab in enumerate(plan.labels) if lab == "traversal"]
    trav2 = [i for i, lab in enumerate(smooth.labels) if lab == "traversal"]
    assert len(trav) == len(trav2)
    for i, j in zip(trav, trav2, strict=True):
        assert plan.path.x0[i] == smooth.path.x0[j] and plan.path.y0[i] == smooth.path.y0[j]
        assert smooth.start_time_s[j] >= plan.start_time_s[i] - 1e-9  # never earlier
    assert smooth.distance_m > plan.distance_m
    ras = rasterize(c, 4.0)
    speeds = [min_uav_speed(p, c, ras, tolerance_mps=0.1).min_uav_speed_mps
              for p in (ConformalPlanner(), TurnAwarePlanner(ConformalPlanner(), 10.0),
                        TurnAwarePlanner(ConformalPlanner(), 50.0))]
    assert speeds[0] < speeds[1] < speeds[2]


def test_dubins_arcpath_on_long_legs_and_tiny_radius():
    """Legs of kilometres with a 1 m radius (the thesis's ch. 5 setting): exact pieces that end
    on the target pose and have OMPL's length (the sample read-back used to fail here)."""
    rng = np.random.default_rng(11)
    for _ in range(150):
        a = np.array([*rng.uniform(-50, 50, 2), rng.uniform(-np.pi, np.pi)])
        b = np.array([*rng.uniform(-3000, 3000, 2), rng.uniform(-np.pi, np.pi)])
        p = dubins_arcpath(a, b, 1.0)
        assert p.total_length == pytest.approx(dubins_lengths(a, b, 1.0)[0], rel=1e-9)
        ex, ey, eh = p.end_pose()
        assert np.hypot(ex - b[0], ey - b[1]) < 1e-6
        assert abs(np.angle(np.exp(1j * (eh - b[2])))) < 1e-6


@pytest.mark.parametrize("a, b", [
    ((0.0, 0.0, 3.0128266), (355.5287117, -51.3527484, 6.1555888)),
    ((0.0, 0.0, -2.6957987), (-292.43407945, -135.57266763, -2.68779827)),
])
def test_dubins_arcpath_where_the_sample_read_back_failed(a, b):
    """Two ~300 m legs with a 1 m radius where reading the word back from OMPL's samples
    and fitting lengths by least squares raised (before the closed form)."""
    p = dubins_arcpath(a, b, 1.0)
    assert p.total_length == pytest.approx(dubins_lengths(a, b, 1.0)[0], rel=1e-9)
    ex, ey, eh = p.end_pose()
    assert np.hypot(ex - b[0], ey - b[1]) < 1e-6
    assert abs(np.angle(np.exp(1j * (eh - b[2])))) < 1e-6
