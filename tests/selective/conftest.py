"""Fixtures of the selective-coverage tests."""

from __future__ import annotations

import pytest

from aheadcover.selective.environment import Environment, random_environment
from aheadcover.selective.pipeline import SelectiveParams, SelectiveResult, build_selective_graph

from ._worlds import small_world


@pytest.fixture(scope="session")
def small_env() -> Environment:
    return small_world()


@pytest.fixture(scope="session")
def world60() -> Environment:
    return random_environment(60, seed=3004)


@pytest.fixture(scope="session")
def result60(world60: Environment) -> SelectiveResult:
    """The full pipeline with the thesis defaults on a 60-obstacle world."""
    return build_selective_graph(world60, SelectiveParams())


@pytest.fixture(scope="session")
def small_result(small_env: Environment) -> SelectiveResult:
    return build_selective_graph(small_env, SelectiveParams(d_m=150.0, cell_m=5.0,
                                                            step_m=10.0))
