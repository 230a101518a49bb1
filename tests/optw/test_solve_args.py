"""solve() rejects bad arguments with a ParameterError before any backend runs."""

from __future__ import annotations

import pytest

from aheadcover.errors import ParameterError
from aheadcover.optw import solve
from aheadcover.optw.generate import random_instance

from ._helpers import small_instances

INSTANCES = small_instances()


@pytest.mark.parametrize("seed", [-2, 2**31, 1.5, "3", True])
def test_bad_seed_is_a_parameter_error(seed: object) -> None:
    inst = random_instance(3, 1)
    with pytest.raises(ParameterError, match="seed"):
        solve(inst, backend="highs", time_limit_s=5, seed=seed)  # type: ignore[arg-type]


@pytest.mark.parametrize(("kwargs", "match"), [
    (dict(backend="nope"), "not a valid backend"),
    (dict(backend="cpsat", formulation="thesis"), "not a valid formulation"),
    (dict(phases=("length",)), "start with 'reward'"),
    (dict(phases=("reward", "bogus")), "not a valid phase"),
    (dict(time_limit_s=0), "> 0"),
    (dict(threads=0), "threads"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        solve(INSTANCES[0], **kwargs)
