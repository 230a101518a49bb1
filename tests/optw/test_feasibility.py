"""The independent route checker."""

from __future__ import annotations

import numpy as np
import pytest

from aheadcover.optw.feasibility import check_route, evaluate_route
from aheadcover.optw.instance import OPTWInstance


@pytest.fixture
def inst():
    # 0 start, 1-2 directions of line 7, 3 own line, 4-5 finishes (close 20 and 50)
    travel = np.array([
        [0, 2, 2, 5, 9, 9],
        [2, 0, 1, 3, 4, 4],
        [2, 1, 0, 3, 4, 4],
        [5, 3, 3, 0, 2, 2],
        [9, 9, 9, 9, 0, 0],
        [9, 9, 9, 9, 0, 0],
    ], dtype=float)
    travel[0, 3] = np.inf
    return OPTWInstance(open=[0, 4, 0, 10, 0, 0], close=[0, 6, 30, 15, 20, 50],
                        service=[1, 2, 2, 1, 0, 0], reward=[0, 5, 5, 3, 0, 0], travel=travel,
                        pair=[-1, 7, 7, 3, -1, -1], finish=(4, 5), t_max=40.0)


def test_earliest_start_schedule(inst):
    ev = evaluate_route(inst, [0, 1, 3, 5])
    assert ev.feasible, ev.violations
    # leave start at 0 + s0 = 1, arrive at 1 at 3, wait to 4, serve 2 -> 6, arrive 3 at 9,
    # wait to 10, serve 1 -> 11, arrive at finish 5 at 13
    np.testing.assert_allclose(ev.arrival, [0, 3, 9, 13])
    np.testing.assert_allclose(ev.start, [0, 4, 10, 13])
    assert ev.reward == 8
    assert ev.length == 2 + 2 + 3 + 1 + 2  # travel + customer service, (5.10)
    assert ev.finish_time == 13


@pytest.mark.parametrize(("route", "match"), [
    ([0], "at least the start"),
    ([0, 9], "does not exist"),
    ([1, 4], "not at the start"),
    ([0, 1], "not a finish"),
    ([0, 4, 1, 5], "inside the route"),
    ([0, 2, 2, 5], "visited twice"),
    ([0, 1, 2, 5], "line 7 flown twice"),
    ([0, 3, 5], "no edge 0 -> 3"),
])
def test_each_violation_is_reported(inst, route, match):
    viol = check_route(inst, route)
    assert any(match in v for v in viol), viol


def test_late_service_start(inst):
    tight = inst.with_changes(open=[0, 0, 0, 10, 0, 0], close=[0, 2.5, 30, 15, 20, 50])
    viol = check_route(tight, [0, 1, 5])  # arrives at 3 > close 2.5
    assert len(viol) == 1 and "after close 2.5" in viol[0]


def test_finish_close_and_budget(inst):
    assert check_route(inst, [0, 1, 3, 4]) == []  # finish 4 closes at 20, reached at 13
    late = inst.with_changes(t_max=12.0)
    assert any("latest finish" in v for v in check_route(late, [0, 1, 3, 5]))
    early = inst.with_changes(close=[0, 6, 30, 15, 12, 50])
    assert any("finish 4" in v for v in check_route(early, [0, 1, 3, 4]))


def test_given_start_times(inst):
    assert check_route(inst, [0, 1, 3, 5], [0, 4, 10, 13]) == []
    assert check_route(inst, [0, 1, 3, 5], [0, 5, 12, 15]) == []  # waiting longer is fine
    bad = check_route(inst, [0, 1, 3, 5], [0, 3.5, 10, 13])
    assert any("before max(arrival, open)" in v for v in bad)
    assert any("shape" in v for v in check_route(inst, [0, 1, 3, 5], [0, 4]))
