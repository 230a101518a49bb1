"""The compiled kernel agrees with the numpy reference path cell by cell."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.simulation import kernels
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate
from helpers import small_random_route
from reference import random_plan

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not installed")


def _same(a, b):
    fa, fb = np.isfinite(a.cover_time_s), np.isfinite(b.cover_time_s)
    assert np.array_equal(fa, fb)
    assert np.allclose(a.cover_time_s[fa], b.cover_time_s[fa], rtol=0, atol=1e-9)


@settings(max_examples=10)
@given(st.integers(0, 100_000), st.sampled_from(["heading", "north"]),
       st.sampled_from([2.0, 3.0]))
def test_numba_equals_numpy_on_random_plans(seed, orientation, cell):
    plan = random_plan(np.random.default_rng(seed), 10.0)  # lines, arcs, tight arcs, waits
    ras = rasterize(Corridor(Route.straight(1400.0, start=(-700.0, 0.0, 0.0)), 1400.0, 5.0, 30.0),
                    cell)
    for f in (30.0, 7.0):
        _same(simulate(plan, ras, f, orientation, engine="numba"),
              simulate(plan, ras, f, orientation, engine="numpy"))


@settings(max_examples=6)
@given(st.integers(0, 100_000))
def test_numba_equals_numpy_on_conformal_plans(seed):
    c = Corridor(small_random_route(seed), 400.0, 5.0, 100.0)
    ras = rasterize(c, 4.0)
    plan = ConformalPlanner().plan(c, 30.0)
    for o in ("heading", "north"):
        _same(simulate(plan, ras, orientation=o, engine="numba"),
              simulate(plan, ras, orientation=o, engine="numpy"))


def test_engine_option_is_checked(straight_corridor):
    from aheadcover.errors import ParameterError

    ras = rasterize(straight_corridor, 8.0)
    with pytest.raises(ParameterError, match="engine"):
        simulate(ConformalPlanner().plan(straight_corridor, 25.0), ras, engine="gpu")
