"""Chapter 3 beyond the thesis: Conformal against the trimmed and refined planners (issue 3).

* :func:`table_3_1` — Table 3.1's layout: UAV distance and coverage per speed, 20–30 m/s, on
  the w = 400 m, curvature 1/200 route (``r200``), Conformal beside the trimmed and refined
  planners (the thesis's hand-crafted plan is not reproducible: its figure is the only
  definition).
* :func:`planner_comparison` — minimum speed per Table 3.2 route for the three planners, with
  the lower bound ``w/f·v_gv`` and each speed as a ratio to it; also the speed each needs for
  *every* cell (``required_fraction = 1``), which Conformal never reaches.

Besides the Table 3.2 names, both accept ``'r200j150'``: an alternative reading of the
thesis's undefined r200 (:func:`r200_with_joins`, see ``docs/thesis-notes.md`` ch. 3.4.3).

Rows are plain dicts in SI units; given a folder, each function writes a CSV there.
Settings of ch. 3.5: v_gv = 5 m/s, w = 400 m, f = 100 m.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from aheadcover.coverage import min_uav_speed
from aheadcover.errors import ParameterError
from aheadcover.experiments.chapter3 import FOOTPRINT_M, GV_SPEED_MPS, WIDTH_M, _corridor
from aheadcover.experiments.entries import Entry, rows_of
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import Route
from aheadcover.io.tables import write_rows_csv
from aheadcover.plans.base import Planner, plans_by_speed
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.refined import RefinedPlanner
from aheadcover.plans.trimmed import TrimmedPlanner
from aheadcover.routes.generators import LEAD_IN_M, THESIS_LENGTH_M, THESIS_ROUTES
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate

Progress = Callable[[float], None] | None

#: Table 3.1 of the thesis: speed [m/s] -> (Conformal distance [m], %, hand-crafted distance [m], %).
TABLE_3_1 = {20: (8000, 22, 8000, 65), 21: (8400, 23, 8400, 89), 22: (8800, 28, 8800, 100),
             23: (9200, 35, 9027, 100), 24: (9600, 43, 9038, 100), 25: (10000, 53, 9040, 100),
             26: (10400, 70, 9036, 100), 27: (10800, 89, 9042, 100), 28: (11200, 99, 9044, 100),
             29: (11588, 100, 9038, 100), 30: (11781, 100, 9039, 100)}


def r200_with_joins(join_m: float = 150.0, radius_m: float = 200.0,
                    length_m: float = THESIS_LENGTH_M, lead_in_m: float = LEAD_IN_M) -> Route:
    """r200 read as 90° arcs of ``radius_m`` joined by ``join_m`` straights (alternating turns).

    The thesis does not define its r200. The project's ``r200`` (no joins) makes Conformal need
    31.5 m/s where the thesis reports 29; with 150 m joins Conformal needs 29.1 m/s (2 m cells),
    so this is the reading that reproduces the thesis's Conformal number.
    """
    lengths, curvs = [lead_in_m], [0.0]
    remaining, sign = length_m - lead_in_m, 1.0
    while remaining > 1e-9:
        piece = min(radius_m * np.pi / 2, remaining)
        lengths.append(piece)
        curvs.append(sign / radius_m)
        remaining -= piece
        sign = -sign
        if remaining > 1e-9 and join_m > 0:
            piece = min(join_m, remaining)
            lengths.append(piece)
            curvs.append(0.0)
            remaining -= piece
    return Route(ArcPath.from_lengths_curvatures(lengths, curvs))


#: Route names beyond Table 3.2's that :func:`table_3_1` and :func:`planner_comparison` accept.
ALTERNATIVE_ROUTES = ("r200j150",)


def planner_corridor(name: str) -> Corridor:
    """The ch. 3.5 corridor on a Table 3.2 route or on one of :data:`ALTERNATIVE_ROUTES`."""
    if name == "r200j150":
        return Corridor(r200_with_joins(150.0), WIDTH_M, GV_SPEED_MPS, FOOTPRINT_M)
    return _corridor(name)


def _flown_by_deadline_end_m(distance_m: float, speed_mps: float, end_time_s: float,
                             plan_end_time_s: float) -> float:
    """Distance flown until the plan ends or the deadline reaches the route end [m].

    The thesis's Table 3.1 distances are ``speed × 400 s`` while the UAV is still flying
    when the vehicle stops; the plan's own length otherwise.
    """
    if plan_end_time_s <= end_time_s:
        return distance_m
    return min(distance_m, speed_mps * end_time_s)


def table_3_1(out: Path | None = None, cell_m: float = 2.0, progress: Progress = None,
              speeds_mps: Sequence[float] = tuple(map(float, range(20, 31))),
              route: str = "r200") -> list[dict[str, Any]]:
    """UAV distance and coverage per speed, Conformal, trimmed and refined (Table 3.1's layout).

    Parameters
    ----------
    out : Path, optional
        Folder for ``table-3.1.csv``.
    cell_m : float
        Raster cell side [m].
    progress : callable, optional
        Called with the fraction done.
    speeds_mps : sequence of float
        UAV speeds [m/s]; default 20–30 as in the thesis.
    route : str
        Thesis route name; default ``'r200'`` (w = 400 m, radius 200 m).

    Returns
    -------
    list of dict
        One row per speed: ``uav_distance_m`` (the plan's length), ``flown_m`` (flown until
        the vehicle stops, the thesis's "distance"), ``coverage_fraction`` per planner, and
        the thesis's numbers where it has them.
    """
    c = planner_corridor(route)
    ras = rasterize(c, cell_m)
    planners: dict[str, Planner] = {"conformal": ConformalPlanner(), "trimmed": TrimmedPlanner(),
                                    "refined": RefinedPlanner()}
    plan_at = {name: plans_by_speed(pl, c) for name, pl in planners.items()}
    rows = []
    for k, v in enumerate(speeds_mps):
        row: dict[str, Any] = {"route": route, "uav_speed_mps": float(v), "cell_m": cell_m}
        for name in planners:
            plan = plan_at[name](float(v))
            res = simulate(plan, ras)
            row[f"{name}_uav_distance_m"] = plan.distance_m
            row[f"{name}_flown_m"] = _flown_by_deadline_end_m(plan.distance_m, float(v),
                                                               c.end_time_s, plan.end_time_s)
            row[f"{name}_coverage_fraction"] = res.coverage_fraction
        thesis = TABLE_3_1.get(round(v)) if float(v).is_integer() else None
        row["thesis_conformal_distance_m"] = None if thesis is None else thesis[0]
        row["thesis_conformal_coverage_fraction"] = None if thesis is None else thesis[1] / 100
        row["thesis_hand_crafted_distance_m"] = None if thesis is None else thesis[2]
        row["thesis_hand_crafted_coverage_fraction"] = None if thesis is None else thesis[3] / 100
        rows.append(row)
        if progress:
            progress((k + 1) / len(speeds_mps))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_rows_csv(out / "table-3.1.csv", rows)
    return rows


def planner_comparison(out: Path | None = None, cell_m: float = 2.0,
                       required_fraction: float = 0.995, tolerance_mps: float = 0.05,
                       routes: Sequence[str] = THESIS_ROUTES, progress: Progress = None,
                       full_coverage: bool = True,
                       planners: Sequence[str] = ("conformal", "trimmed", "refined"),
                       ) -> list[dict[str, Any]]:
    """Minimum UAV speed [m/s] per route type, Conformal, trimmed and refined, beside ``w/f·v_gv``.

    All planners see the same window (``2·f`` beyond the deadline) and are measured by the
    same simulator on the same raster. Writes ``planner-comparison.csv`` into ``out``.
    With ``full_coverage``, each row also has ``<planner>_min_uav_speed_full_mps``: the
    smallest speed at which *every* cell is seen in time (``None`` if none up to
    ``4·2w/f·v_gv``; Conformal's edge gaps are never seen at any speed), and
    ``<planner>_cells_unseen`` at 2w/f·v_gv.
    """
    lower = WIDTH_M / FOOTPRINT_M * GV_SPEED_MPS
    made: dict[str, Callable[[], Planner]] = {"conformal": ConformalPlanner,
                                               "trimmed": TrimmedPlanner,
                                               "refined": RefinedPlanner}
    unknown = [p for p in planners if p not in made]
    if unknown:
        raise ParameterError(f"unknown planner {unknown[0]!r} (choose from {', '.join(made)})")
    rows = []
    for k, name in enumerate(routes):
        planners_ = [(p, made[p]()) for p in planners]
        c = planner_corridor(name)
        ras = rasterize(c, cell_m)
        row: dict[str, Any] = {"route": name, "lower_bound_mps": lower, "cell_m": cell_m,
                               "required_fraction": required_fraction}
        for pname, pl in planners_:
            at = plans_by_speed(pl, c)  # the speed-independent geometry is planned once
            res = min_uav_speed(pl, c, ras, required_fraction=required_fraction,
                                tolerance_mps=tolerance_mps, plan_at=at)
            v = res.min_uav_speed_mps
            row[f"{pname}_min_uav_speed_mps"] = v
            row[f"{pname}_ratio_to_lower_bound"] = None if v is None else v / lower
            row[f"{pname}_coverage_fraction"] = res.coverage_fraction
            row[f"{pname}_distance_m"] = at(40.0).distance_m
            row[f"{pname}_distance_at_min_m"] = None if v is None else at(v).distance_m
            if full_coverage:
                fast = simulate(at(2 * lower), ras).summary()
                row[f"{pname}_cells_unseen"] = fast["cells_unseen"]
                row[f"{pname}_cells_expired"] = fast["cells_expired"]
                full = (min_uav_speed(pl, c, ras, required_fraction=1.0,
                                      tolerance_mps=tolerance_mps, plan_at=at)
                        if fast["cells_unseen"] == 0 else None)
                row[f"{pname}_min_uav_speed_full_mps"] = (None if full is None
                                                          else full.min_uav_speed_mps)
        rows.append(row)
        if progress:
            progress((k + 1) / len(routes))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_rows_csv(out / "planner-comparison.csv", rows)
    return rows


#: The entries of ``aheadcover reproduce`` (listed in
#: :data:`aheadcover.experiments.registry.MODULES`).
ENTRIES = (
    Entry("table-3.1", "Conformal vs the trimmed and refined planners on r200, 20-30 m/s",
          rows_of(table_3_1, 2.0), 2.0),
    Entry("planners-3.2", "minimum speed per route type: Conformal vs trimmed vs refined vs w/f·v_gv",
          rows_of(planner_comparison, 2.0), 2.0),
)
