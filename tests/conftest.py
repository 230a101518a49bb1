"""Shared fixtures and strategies."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

sys.path.insert(0, str(Path(__file__).parent))  # tests/reference.py

settings.register_profile("ci", derandomize=True, deadline=None, max_examples=25,
                          suppress_health_check=[HealthCheck.too_slow])
# scripts/fuzz: many more, random (not derandomised) examples; failures are kept in
# .hypothesis/ and replayed first on the next run (docs/quality.md)
settings.register_profile("fuzz", deadline=None,
                          max_examples=int(os.environ.get("AHEADCOVER_FUZZ_EXAMPLES", "2000")),
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.filter_too_much])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

from aheadcover.geometry.corridor import Corridor  # noqa: E402
from aheadcover.geometry.route import Route  # noqa: E402
from aheadcover.routes.generators import random_route  # noqa: E402

THESIS = {"width_m": 400.0, "footprint_m": 100.0, "gv_speed_mps": 5.0}


@pytest.fixture
def straight_corridor() -> Corridor:
    return Corridor(Route.straight(2000.0), **THESIS)


@pytest.fixture
def curvy_route() -> Route:
    return Route.from_primitives([("straight", 60.0), ("arc", 200.0, np.pi / 2),
                                  ("arc", 300.0, -np.pi / 3), ("straight", 40.0)])


def small_random_route(seed: int, width_m: float = 400.0, length_m: float = 900.0) -> Route:
    """A random route in the class P = {c <= 2/w}."""
    return random_route(seed, 2.0 / width_m, length_m, min_stretch_m=40.0, max_stretch_m=250.0,
                        lead_in_m=50.0)


def assert_fully_covered_at_own_minimum_speed(planner, route: Route, cell_m: float = 4.0) -> None:
    """Issue 3 target (c): every cell seen in time at 2w/f·v_gv and at the planner's own minimum
    speed for ``required_fraction = 1`` (no late and no never-seen cell)."""
    from aheadcover.coverage import min_uav_speed
    from aheadcover.simulation.raster import rasterize
    from aheadcover.simulation.simulate import simulate

    c = Corridor(route, **THESIS)
    ras = rasterize(c, cell_m)
    fast_v = 2 * c.width_m / c.footprint_m * c.gv_speed_mps
    fast = simulate(planner.plan(c, fast_v), ras).summary()
    assert fast["cells_unseen"] == 0 and fast["cells_expired"] == 0
    res = min_uav_speed(planner, c, ras, required_fraction=1.0, tolerance_mps=0.2)
    assert res.min_uav_speed_mps is not None and res.min_uav_speed_mps <= fast_v
    at_min = simulate(planner.plan(c, res.min_uav_speed_mps), ras).summary()
    assert at_min["cells_unseen"] == 0 and at_min["cells_expired"] == 0
    assert at_min["cells_covered"] == ras.n_cells
