"""The planner registry: every name builds its planner; the shared options and their limits."""

from __future__ import annotations

import pytest

from aheadcover.errors import ParameterError
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.plans.registry import PLANNERS, make_planner, planner_class


@pytest.mark.parametrize("name", list(PLANNERS))
def test_every_name_builds_a_planner_of_that_name_that_plans(name):
    p = make_planner(name, start_side="right")
    assert isinstance(p, planner_class(name)) and p.name == name
    plan = p.plan(Corridor(Route.straight(300.0), 100.0, 5.0, 50.0), 30.0)
    assert plan.distance_m > 0


def test_teams_and_turns_wrap_the_planner():
    from aheadcover.plans.conformal import TeamPlanner
    from aheadcover.plans.turns import TurnAwarePlanner

    assert isinstance(make_planner("conformal", uavs=3), TeamPlanner)
    assert isinstance(make_planner("trimmed", turn_radius_m=20.0), TurnAwarePlanner)


@pytest.mark.parametrize("kw, match", [
    ({"name": "trimmed", "uavs": 2}, "needs K >= 1 and --planner conformal"),
    ({"uavs": 2, "turn_radius_m": 10.0}, "one UAV"),
    ({"uavs": 0}, r"uavs must be an integer in \[1, 100\]"),
    ({"uavs": 101}, r"\[1, 100\]"), ({"uavs": True}, r"\[1, 100\]"),
    ({"name": "zigzag"}, "not a valid planner"),
])
def test_bad_combinations_are_refused(kw, match):
    with pytest.raises(ParameterError, match=match):
        make_planner(**kw)


def test_the_cli_offers_exactly_the_registry():
    from aheadcover.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    planner = next(a for a in sub.choices["cover"]._actions if a.dest == "planner")
    assert tuple(planner.choices) == tuple(PLANNERS)


def test_the_cli_offers_exactly_the_optw_formats():
    from aheadcover.cli import OPTW_FORMATS
    from aheadcover.optw.io import FORMATS

    assert OPTW_FORMATS == FORMATS


def test_the_cli_offers_exactly_the_optw_backends():
    from aheadcover.cli import build_parser
    from aheadcover.cli.selective import OPTW_BACKENDS
    from aheadcover.optw.solvers import BACKENDS

    assert set(OPTW_BACKENDS) == set(BACKENDS)
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for command in ("optw", "selective"):
        backend = next(a for a in sub.choices[command]._actions if a.dest == "backend")
        assert set(backend.choices) == set(BACKENDS), command
