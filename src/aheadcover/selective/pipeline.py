"""The whole ch. 5 geometry pipeline in one call, and the functions behind the CLI.

``environment → RRT* route → visibility → hidden cells → hulls and sweep lines → merge →
windows → OPTW graph``. :func:`build_selective_graph` runs every stage with one
:class:`SelectiveParams` and returns a :class:`SelectiveResult` holding each stage's output
and its wall time. The commands ``aheadcover selective world|graph|plan`` are in
:mod:`aheadcover.cli.selective`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aheadcover.defaults import (
    SELECTIVE_CELL_M,
    SELECTIVE_D_M,
    SELECTIVE_FOOTPRINT_M,
    SELECTIVE_GV_SPEED_MPS,
    SELECTIVE_STEP_M,
    SELECTIVE_TURN_RADIUS_M,
    SELECTIVE_UAV_SPEED_MPS,
    SELECTIVE_WIDTH_M,
)
from aheadcover.errors import ParameterError, check_choice, check_positive
from aheadcover.io.jsonvalues import json_safe
from aheadcover.routes.rrtstar import RRTStarOptions, RRTStarResult, plan_route
from aheadcover.selective.environment import Environment
from aheadcover.selective.graph import TRAVEL_MODELS, SelectiveGraph, build_graph
from aheadcover.selective.hidden import CUTOFFS, HiddenCells, compute_hidden
from aheadcover.selective.sweeps import (
    HULLS,
    HiddenPolygon,
    SweepSet,
    hidden_components,
    hull_of_points,
    make_polygon,
    merge_polygons,
)
from aheadcover.selective.visibility import BACKENDS as VISIBILITY_BACKENDS
from aheadcover.selective.visibility import VisibilitySamples, sample_visibility
from aheadcover.selective.windows import WINDOW_MODES, SweepLines, line_windows

__all__ = ["STAGES", "SelectiveParams", "SelectiveResult", "build_selective_graph", "load_result",
           "params_of_graph"]

#: Stage names, in order, as reported in :attr:`SelectiveResult.timings_s`.
STAGES = ("rrtstar", "visibility", "hidden", "hulls", "sweeps", "merge", "graph")

#: Progress hook: called with the stage name when a stage starts.
ProgressHook = Callable[[str], None]


@dataclass(frozen=True)
class SelectiveParams:
    """Parameters of the selective pipeline; the defaults are the thesis's (ch. 5.5).

    Attributes
    ----------
    cell_m : float
        Cell side [m] (the thesis does not state one; 5 m = f / 5).
    width_m : float
        Corridor width ``w`` [m] (200).
    d_m : float
        Deadline distance ``d`` [m] (300).
    footprint_m : float
        Footprint side ``f`` = sweep-line spacing [m] (25).
    gv_speed_mps, uav_speed_mps : float
        ``V_gv`` (1) and ``V_uav`` (5) [m/s].
    step_m : float
        Visibility sampling step along the route [m].
    cutoff : {'close', 'open'}
        Hidden-cell cut-off reading (see :mod:`aheadcover.selective.hidden`).
    hull : {'convex', 'concave'}
    concave_ratio : float
    merge : bool
    merge_distance_m : float, optional
        Adjacency distance of the greedy merge [m]; default ``f``.
    windows : {'thesis', 'directed'}
        Time-window definition (see :mod:`aheadcover.selective.windows`).
    travel : {'straight', 'dubins'}
        Graph travel costs: Dubins paths of ``turn_radius_m`` (default, as §2.2 says the
        thesis's costs were), or straight lines.
    turn_radius_m : float
        Dubins radius [m] (the thesis adds 1 m turns).
    include_obstacle_cells : bool
    visibility : {'builtin', 'cgal'}
        Visibility solver (:class:`~aheadcover.selective.visibility.VisibilitySolver`); both
        exact, the same polygons up to rounding.
    rrt : RRTStarOptions
    """

    cell_m: float = SELECTIVE_CELL_M
    width_m: float = SELECTIVE_WIDTH_M
    d_m: float = SELECTIVE_D_M
    footprint_m: float = SELECTIVE_FOOTPRINT_M
    gv_speed_mps: float = SELECTIVE_GV_SPEED_MPS
    uav_speed_mps: float = SELECTIVE_UAV_SPEED_MPS
    step_m: float = SELECTIVE_STEP_M
    cutoff: str = "close"
    hull: str = "convex"
    concave_ratio: float = 0.3
    merge: bool = True
    merge_distance_m: float | None = None
    windows: str = "thesis"
    travel: str = "dubins"  # §2.2: turns cost as Dubins paths (a flown plan is then never late)
    turn_radius_m: float = SELECTIVE_TURN_RADIUS_M
    include_obstacle_cells: bool = False
    visibility: str = "builtin"
    rrt: RRTStarOptions = field(default_factory=RRTStarOptions)

    def __post_init__(self) -> None:
        for nm in ("cell_m", "width_m", "d_m", "footprint_m", "gv_speed_mps", "uav_speed_mps",
                   "step_m", "turn_radius_m"):
            check_positive(nm, getattr(self, nm))
        check_choice("cutoff", self.cutoff, CUTOFFS)
        check_choice("hull", self.hull, HULLS)
        check_choice("window mode", self.windows, WINDOW_MODES)
        check_choice("travel model", self.travel, TRAVEL_MODELS)
        check_choice("visibility backend", self.visibility, VISIBILITY_BACKENDS)
        if not (0.0 <= self.concave_ratio <= 1.0):
            raise ParameterError(f"concave_ratio must be in [0, 1], got {self.concave_ratio!r}")
        if self.merge_distance_m is not None and not self.merge_distance_m >= 0:
            raise ParameterError(f"merge_distance_m must be >= 0, got {self.merge_distance_m!r}")

    def to_dict(self) -> dict[str, Any]:
        """Every parameter as plain values (the RRT* options as a nested dict)."""
        d = asdict(self)
        return d


@dataclass(frozen=True, eq=False)
class SelectiveResult:
    """Every stage's output of :func:`build_selective_graph`.

    Attributes
    ----------
    env : Environment
        The world, with the route attached.
    rrt : RRTStarResult or None
        The planner's result (None when the world already had a route).
    visibility : VisibilitySamples
    hidden : HiddenCells
    sweeps : SweepSet
    lines : SweepLines
    graph : SelectiveGraph
    params : SelectiveParams
    timings_s : dict
        Wall time of each stage in :data:`STAGES` [s].
    """

    env: Environment
    rrt: RRTStarResult | None
    visibility: VisibilitySamples
    hidden: HiddenCells
    sweeps: SweepSet
    lines: SweepLines
    graph: SelectiveGraph
    params: SelectiveParams
    timings_s: dict[str, float]

    def summary(self) -> dict[str, Any]:
        """The numbers the CLI prints."""
        g = self.graph
        return {
            "hidden_cells": self.hidden.n_hidden,
            "hidden_area_m2": self.hidden.hidden_area_m2,
            "corridor_area_m2": self.hidden.area_m2,
            "components": len(self.sweeps.components),
            "polygons": len(self.sweeps.polygons),
            "sweep_lines": g.n_lines,
            "vertices": g.n_vertices,
            "edges": g.n_edges,
            "reward_total": float(self.lines.reward.sum()),
            "lines_split": self.lines.n_split,
            "lines_dropped": self.lines.n_dropped,
            "route_length_m": self.env.route.length_m if self.env.route else None,
            "t_max_s": g.t_max_s,
            "timings_s": dict(self.timings_s),
        }


def build_selective_graph(env: Environment, params: SelectiveParams | None = None, *,
                          progress: ProgressHook | None = None,
                          replan: bool = False) -> SelectiveResult:
    """Run the ch. 5 pipeline on a world.

    Parameters
    ----------
    env : Environment
        The world. If it has a route it is used, unless ``replan``.
    params : SelectiveParams, optional
    progress : callable, optional
        Called with each stage name as it starts.
    replan : bool
        Plan a new RRT* route even if the world has one.

    Returns
    -------
    SelectiveResult
    """
    p = params or SelectiveParams()
    tick = progress or (lambda stage: None)
    timings: dict[str, float] = {}

    def timed(stage: str, fn: Callable[[], Any]) -> Any:
        tick(stage)
        t0 = time.perf_counter()
        out = fn()
        timings[stage] = time.perf_counter() - t0
        return out

    rrt: RRTStarResult | None = None
    if env.route is None or replan:
        rrt = timed("rrtstar", lambda: plan_route(env, p.rrt))
        env = env.with_route(rrt.route)
    else:
        timings["rrtstar"] = 0.0
    route = env.route
    assert route is not None
    vis: VisibilitySamples = timed(
        "visibility", lambda: sample_visibility(env, route, p.step_m, p.gv_speed_mps,
                                                p.width_m, p.visibility))
    hidden: HiddenCells = timed("hidden", lambda: compute_hidden(
        env, route, width_m=p.width_m, d_m=p.d_m, gv_speed_mps=p.gv_speed_mps,
        footprint_m=p.footprint_m, cell_m=p.cell_m, cutoff=p.cutoff,
        include_obstacle_cells=p.include_obstacle_cells, visibility=vis))
    x, y = hidden.raster.x, hidden.raster.y

    def hulls() -> tuple[list[Any], list[Any]]:
        comps = hidden_components(hidden)
        geoms = [hull_of_points(np.stack([x[c], y[c]], axis=1), p.hull, p.concave_ratio)
                 for c in comps]
        return comps, geoms

    comps, geoms = timed("hulls", hulls)
    polys: list[HiddenPolygon] = timed("sweeps", lambda: [
        make_polygon(c, x, y, p.footprint_m, p.hull, p.concave_ratio, geometry=g)
        for c, g in zip(comps, geoms, strict=True)])
    totals = [float(sum(q.tour_m for q in polys))]
    if p.merge and len(polys) > 1:
        dist = p.footprint_m if p.merge_distance_m is None else float(p.merge_distance_m)
        polys, totals = timed("merge", lambda: merge_polygons(
            polys, x, y, p.footprint_m, dist, p.hull, p.concave_ratio))
    else:
        timings["merge"] = 0.0
    tc = hidden.t_close_s
    polys = sorted(polys, key=lambda q: (float(tc[q.cells].min()), int(q.cells[0])))
    sweeps = SweepSet(polygons=polys, components=comps, totals_m=totals,
                      footprint_m=p.footprint_m)

    def graph() -> tuple[SweepLines, SelectiveGraph]:
        lines = line_windows(sweeps, hidden, p.uav_speed_mps, mode=p.windows)
        info = {"params": json_safe(p.to_dict()), "world": env.name,
                "hidden_cells": hidden.n_hidden, "polygons": len(polys),
                "lines_split": lines.n_split, "lines_dropped": lines.n_dropped}
        g = build_graph(lines, route.position(0.0), route.position(route.length_m),
                        hidden.t_max_s, p.uav_speed_mps, travel=p.travel,
                        turn_radius_m=p.turn_radius_m, gv_speed_mps=p.gv_speed_mps,
                        d_m=p.d_m, footprint_m=p.footprint_m, name=env.name, info=info)
        return lines, g

    lines, g = timed("graph", graph)
    timings = {k: timings.get(k, 0.0) for k in STAGES}
    return SelectiveResult(env=env, rrt=rrt, visibility=vis, hidden=hidden, sweeps=sweeps,
                           lines=lines, graph=g, params=p, timings_s=timings)


def params_of_graph(graph: SelectiveGraph) -> SelectiveParams | None:
    """The :class:`SelectiveParams` a saved graph was built with, or None if it does not record them.

    They are read from ``graph.info['params']``.
    """
    raw = graph.info.get("params") if isinstance(graph.info, dict) else None
    if not isinstance(raw, dict):
        return None
    known = set(SelectiveParams.__dataclass_fields__)
    kw = {k: v for k, v in raw.items() if k in known}
    rrt = kw.pop("rrt", None)
    if isinstance(rrt, dict):
        kw["rrt"] = RRTStarOptions(**{k: v for k, v in rrt.items()
                                      if k in RRTStarOptions.__dataclass_fields__})
    return SelectiveParams(**kw)


def load_result(world: str | Path, **kwargs: Any) -> SelectiveResult:
    """Convenience: load a world file and run :func:`build_selective_graph`."""
    env = Environment.load(world)
    return build_selective_graph(env, SelectiveParams(**kwargs))

