"""HiGHS solves with different thread counts in one process (its global scheduler)."""

from __future__ import annotations

from aheadcover.optw import solve
from aheadcover.optw.generate import random_instance


def test_thread_count_may_change_between_solves() -> None:
    inst = random_instance(6, 3, v_uav_mps=3.0)
    results = [solve(inst, backend="highs", time_limit_s=30, threads=t) for t in (1, 2, 1)]
    assert [r.status for r in results] == ["optimal"] * 3, [r.message for r in results]
    assert len({r.reward for r in results}) == 1
