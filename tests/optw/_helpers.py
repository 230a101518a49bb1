"""Shared helpers of the OPTW tests."""

from __future__ import annotations

from pathlib import Path

from aheadcover.optw.generate import random_small_instance
from aheadcover.optw.instance import OPTWInstance
from aheadcover.optw.solvers.registry import available_backends

DATA = Path(__file__).parent / "data"

#: (backend, formulation) pairs of every installed exact backend.
EXACT_METHODS = [
    (b, f)
    for b, forms in (("highs", ("thesis", "strong")), ("gurobi", ("thesis", "strong")),
                     ("cpsat", ("circuit",)), ("dp", ("dssr",)))
    if b in available_backends()
    for f in forms
]


def small_instances() -> list[OPTWInstance]:
    """Random instances of <= 8 customers: pairs, several finishes, asymmetric travel."""
    out = []
    for seed in range(10):
        out.append(random_small_instance(8, seed, n_finish=1 + seed % 3,
                                         horizon_s=100.0 + 10.0 * (seed % 4)))
    out.append(random_small_instance(6, 99, n_finish=2, pair_fraction=1.0))
    out.append(random_small_instance(7, 98, n_finish=1, asymmetric=False, horizon_s=60.0))
    return out
