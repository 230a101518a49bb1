"""Shared fixtures and strategies."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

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
from helpers import THESIS  # noqa: E402  (tests/ is on the path: pyproject's pythonpath)


@pytest.fixture
def straight_corridor() -> Corridor:
    return Corridor(Route.straight(2000.0), **THESIS)


@pytest.fixture
def curvy_route() -> Route:
    return Route.from_primitives([("straight", 60.0), ("arc", 200.0, np.pi / 2),
                                  ("arc", 300.0, -np.pi / 3), ("straight", 40.0)])
