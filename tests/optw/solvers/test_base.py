"""The phase loop of ``solvers/base.py``: it keeps an earlier phase's route when a later phase
fails numerically."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

from aheadcover.optw.solvers.base import EngineResult, SolveRequest, run_phases


class _Engine:
    """Reward and length solve; the idle phase is reported infeasible after fixing."""

    exact = True

    def __init__(self, idle_status: str) -> None:
        self.idle_status = idle_status
        self.fixed: list[tuple[str, float]] = []

    def run(self, phase: str, time_limit_s: float) -> EngineResult:
        if phase == "reward":
            return EngineResult("optimal", 10.0, 10.0, [0, 1, 2, 3])
        if phase == "length":
            return EngineResult("optimal", 5.0, 5.0, [0, 2, 1, 3])
        return EngineResult(self.idle_status, math.nan, math.nan, None)

    def fix(self, phase: str, value: float) -> None:
        self.fixed.append((phase, value))

    def hint(self, route: Sequence[int]) -> None:
        pass

    def reward_bound(self, objective_bound: float) -> float:
        return objective_bound


def _req() -> SolveRequest:
    return SolveRequest(formulation="thesis", time_limit_s=10.0,
                        phases=("reward", "length", "idle"), seed=0, threads=1,
                        deadline=time.monotonic() + 10.0)


def test_later_phase_infeasible_keeps_route_as_feasible() -> None:
    eng = _Engine("infeasible")
    out = run_phases(eng, None, _req(), method="fake")  # type: ignore[arg-type]
    assert out.route == (0, 2, 1, 3)  # the length phase's route, not the reward phase's
    assert out.status == "feasible"  # no optimality claim for the failed phase
    assert out.reward_bound == 10.0
    assert "'idle'" in out.message and "'length'" in out.message
    assert [p.name for p in out.phases] == ["reward", "length", "idle"]
    assert eng.fixed == [("reward", 10.0), ("length", 5.0)]


def test_all_phases_optimal_is_optimal() -> None:
    eng = _Engine("optimal")
    out = run_phases(eng, None, _req(), method="fake")  # type: ignore[arg-type]
    assert out.status == "optimal"


def test_reward_phase_infeasible_is_infeasible() -> None:
    class _Inf(_Engine):
        def run(self, phase: str, time_limit_s: float) -> EngineResult:
            return EngineResult("infeasible", math.nan, math.nan, None)

    out = run_phases(_Inf("optimal"), None, _req(), method="fake")  # type: ignore[arg-type]
    assert out.status == "infeasible" and out.route is None
