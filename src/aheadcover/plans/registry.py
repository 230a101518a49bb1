"""The known-route planners by name, and one way to build them (the CLI, experiments, scripts).

:data:`PLANNERS` maps each name to a one-line description; :func:`make_planner` builds a
planner from its name and the options every planner shares, wrapped for a team of UAVs or for
Dubins turns when asked. Planner modules are imported only when their planner is built.
"""

from __future__ import annotations

import importlib
from typing import Any

from aheadcover.errors import ParameterError, check_choice
from aheadcover.limits import MAX_UAVS

#: Name → (module, class, description) of every known-route planner.
_CLASSES: dict[str, tuple[str, str, str]] = {
    "conformal": ("aheadcover.plans.conformal", "ConformalPlanner",
                  "the thesis's Algorithm 1: a lawn-mower conforming to the route (ch. 3)"),
    "trimmed": ("aheadcover.plans.trimmed", "TrimmedPlanner",
                "Algorithm 1 with partial traversals where the neighbours cover the rest "
                "(same window)"),
    "refined": ("aheadcover.plans.refined", "RefinedPlanner",
                "trimmed, with each tooth pair turned early online where the union of swaths "
                "allows"),
    "lawnmower": ("aheadcover.plans.lawnmower", "LawnmowerPlanner",
                  "a survey boustrophedon over the corridor's bounding strip, planned offline "
                  "(the naive baseline)"),
}
#: Every planner name with its one-line description, in the order the CLI lists them.
PLANNERS: dict[str, str] = {name: desc for name, (_, _, desc) in _CLASSES.items()}
#: Planners that accept a look-ahead window.
WINDOWED = ("conformal", "trimmed", "refined")


def planner_class(name: str) -> Any:
    """The class of planner ``name`` (imported on first use)."""
    module, cls, _ = _CLASSES[check_choice("planner", name, tuple(_CLASSES))]
    return getattr(importlib.import_module(module), cls)


def make_planner(name: str = "conformal", *, uavs: int = 1, turn_radius_m: float | None = None,
                 start_side: str = "left", lookahead_m: float | None = None) -> Any:
    """Planner ``name`` with the shared options.

    Parameters
    ----------
    name : str
        One of :data:`PLANNERS`.
    uavs : int
        Team size, 1 to :data:`~aheadcover.limits.MAX_UAVS`; more than one needs ``conformal``
        (:class:`~aheadcover.plans.conformal.TeamPlanner`, one lane each).
    turn_radius_m : float, optional
        Fly the plan with Dubins turns of this radius
        (:class:`~aheadcover.plans.turns.TurnAwarePlanner`; one UAV only).
    start_side : {'left', 'right'}
        Side of the corridor the first lane runs on.
    lookahead_m : float, optional
        The planner's look-ahead window [m] (default: the planner's own); not for
        ``lawnmower``, which plans the whole corridor.
    """
    check_choice("planner", name, tuple(_CLASSES))
    if isinstance(uavs, bool) or not isinstance(uavs, int) or not 1 <= uavs <= MAX_UAVS:
        raise ParameterError(f"uavs must be an integer in [1, {MAX_UAVS}], got {uavs!r}")
    if uavs != 1:
        if name != "conformal":
            raise ParameterError("--uavs K needs K >= 1 and --planner conformal")
        if turn_radius_m is not None:
            raise ParameterError("--turn-radius works with one UAV (--uavs 1)")
        from aheadcover.plans.conformal import TeamPlanner

        return TeamPlanner(uavs, start_side=start_side, lookahead_m=lookahead_m)
    cls = planner_class(name)
    planner = (cls(start_side=start_side, lookahead_m=lookahead_m) if name in WINDOWED
               else cls(start_side=start_side))
    if turn_radius_m is not None:
        from aheadcover.plans.turns import TurnAwarePlanner

        return TurnAwarePlanner(planner, turn_radius_m)
    return planner
