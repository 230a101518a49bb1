"""aheadcover: plan where a UAV must fly so the terrain ahead of a moving ground vehicle is seen in time.

The names below are the library's front door; everything else is reached through its module
(``aheadcover.plans.conformal``, ``aheadcover.selective.pipeline``, …). Two ways in, as
Fields2Cover has them:

* one call — :func:`cover` (plan and simulate at one speed) and :func:`min_uav_speed` (the
  smallest speed that covers the corridor), over a :class:`Corridor` and a planner from
  :func:`make_planner`;
* wire it yourself — a :class:`Route`, a :class:`Corridor`, a planner's
  :meth:`~aheadcover.plans.base.CorridorPlanner.plan`, :func:`rasterize` and
  :func:`simulate`, then :func:`export_mission` for an autopilot.

The names are imported on first use, so ``import aheadcover`` stays cheap (the command line
imports it on every run).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Public name → the module that defines it.
_EXPORTS: dict[str, str] = {
    # errors
    "AheadcoverError": "aheadcover.errors",
    "InputError": "aheadcover.errors",
    "ParameterError": "aheadcover.errors",
    "RouteError": "aheadcover.errors",
    "FileFormatError": "aheadcover.errors",
    "WindowError": "aheadcover.errors",
    "SolverError": "aheadcover.errors",
    # route and corridor
    "Route": "aheadcover.geometry.route",
    "Corridor": "aheadcover.geometry.corridor",
    # planners and plans
    "PLANNERS": "aheadcover.plans.registry",
    "make_planner": "aheadcover.plans.registry",
    "CorridorPlanner": "aheadcover.plans.base",
    "WindowPlanner": "aheadcover.plans.base",
    "plans_by_speed": "aheadcover.plans.base",
    "ConformalPlanner": "aheadcover.plans.conformal",
    "TeamPlanner": "aheadcover.plans.conformal",
    "TrimmedPlanner": "aheadcover.plans.trimmed",
    "RefinedPlanner": "aheadcover.plans.refined",
    "LawnmowerPlanner": "aheadcover.plans.lawnmower",
    "TurnAwarePlanner": "aheadcover.plans.turns",
    "ArcPolicyPlanner": "aheadcover.plans.predictive",
    "NaiveLawnmowerPlanner": "aheadcover.plans.predictive",
    "Plan": "aheadcover.plans.plan",
    "TeamPlan": "aheadcover.plans.plan",
    # simulation and the façade
    "rasterize": "aheadcover.simulation.raster",
    "simulate": "aheadcover.simulation.simulate",
    "CoverageResult": "aheadcover.simulation.simulate",
    "cover": "aheadcover.coverage",
    "min_uav_speed": "aheadcover.coverage",
    "MinSpeedResult": "aheadcover.coverage",
    # theory
    "known_route_speeds": "aheadcover.theory.known",
    # files and missions
    "read_route": "aheadcover.io.routes",
    "read_geo_route": "aheadcover.io.geodetic",
    "LocalFrame": "aheadcover.io.frame",
    "MissionOptions": "aheadcover.io.missions",
    "export_mission": "aheadcover.io.missions",
}

__all__ = [
    "PLANNERS",
    "AheadcoverError",
    "ArcPolicyPlanner",
    "ConformalPlanner",
    "Corridor",
    "CorridorPlanner",
    "CoverageResult",
    "FileFormatError",
    "InputError",
    "LawnmowerPlanner",
    "LocalFrame",
    "MinSpeedResult",
    "MissionOptions",
    "NaiveLawnmowerPlanner",
    "ParameterError",
    "Plan",
    "RefinedPlanner",
    "Route",
    "RouteError",
    "SolverError",
    "TeamPlan",
    "TeamPlanner",
    "TrimmedPlanner",
    "TurnAwarePlanner",
    "WindowError",
    "WindowPlanner",
    "__version__",
    "cover",
    "export_mission",
    "known_route_speeds",
    "make_planner",
    "min_uav_speed",
    "plans_by_speed",
    "rasterize",
    "read_geo_route",
    "read_route",
    "simulate",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'aheadcover' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


if TYPE_CHECKING:  # the same names for type checkers and IDEs
    from aheadcover.coverage import MinSpeedResult, cover, min_uav_speed
    from aheadcover.errors import (
        AheadcoverError,
        FileFormatError,
        InputError,
        ParameterError,
        RouteError,
        SolverError,
        WindowError,
    )
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.geometry.route import Route
    from aheadcover.io.frame import LocalFrame
    from aheadcover.io.geodetic import read_geo_route
    from aheadcover.io.missions import MissionOptions, export_mission
    from aheadcover.io.routes import read_route
    from aheadcover.plans.base import CorridorPlanner, WindowPlanner, plans_by_speed
    from aheadcover.plans.conformal import ConformalPlanner, TeamPlanner
    from aheadcover.plans.lawnmower import LawnmowerPlanner
    from aheadcover.plans.plan import Plan, TeamPlan
    from aheadcover.plans.predictive import ArcPolicyPlanner, NaiveLawnmowerPlanner
    from aheadcover.plans.refined import RefinedPlanner
    from aheadcover.plans.registry import PLANNERS, make_planner
    from aheadcover.plans.trimmed import TrimmedPlanner
    from aheadcover.plans.turns import TurnAwarePlanner
    from aheadcover.simulation.raster import rasterize
    from aheadcover.simulation.simulate import CoverageResult, simulate
    from aheadcover.theory.known import known_route_speeds
