import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aheadcover.geometry.corridor import Corridor
from aheadcover.kinematics.dubins import dubins_arcpath, dubins_lengths
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.turns import TurnAwarePlanner, with_dubins_transits
from aheadcover.routes.generators import thesis_route
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.speed import min_uav_speed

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
