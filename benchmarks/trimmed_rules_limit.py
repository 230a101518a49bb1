"""How short can a plan be under the trimmed planner's rules? An offline beam search.

``docs/planners.md`` ("Session 4"): with the whole route known, keep the ``beam`` best partial
plans after every traversal, ranked by ``flight − λ·frontier``, where every traversal is one of
the planner's extents at its largest valid position (the same validity rules as online). The
shortest finished plan bounds what a better *choice* could give under the current *rules*.

    .venv/bin/python benchmarks/trimmed_rules_limit.py r200 --beam 6 --lam 5
    .venv/bin/python benchmarks/trimmed_rules_limit.py r200 --beam 1 --lam 5 --trim-step 16.667

Reads the planner's private state on purpose (a research tool, not an API). About 1.5 min per
state kept on r200 with both cores busy.
"""

from __future__ import annotations

import argparse
import time

from aheadcover.experiments.chapter3_planners import planner_corridor
from aheadcover.plans.base import RouteWindow
from aheadcover.plans.trimmed import TrimmedPlanner

_SEARCH_M = 400.0  # how far beyond the last traversal a position is searched [m]


def _snap(p: TrimmedPlanner) -> tuple:
    return (p._bands, p._s_last, p._lat_uav, p._pos_uav)


def _load(p: TrimmedPlanner, st: tuple) -> None:
    p._bands, p._s_last, p._lat_uav, p._pos_uav = st
    p._clear = {}


def shortest_plan_m(route_name: str, beam: int, lam: float,
                    trim_step_m: float | None = None) -> float:
    """Flight of the shortest plan the beam search finishes on a named route [m]."""
    c = planner_corridor(route_name)
    length = c.length_m
    pl = TrimmedPlanner(trim_step_m=trim_step_m)
    pl.reset(c)
    win = RouteWindow(c.route, length)
    states: list[tuple[float, tuple]] = [(0.0, _snap(pl))]
    finished: list[float] = []
    while states:
        nxt: list[tuple[float, tuple]] = []
        for cost, st in states:
            _load(pl, st)
            s_from = 0.0 if pl._s_last is None else pl._s_last
            if pl._s_last is None:  # the first traversal: full, from the start side
                cands = [e for e in pl._extents if e.lo_m < 0 < e.hi_m
                         and abs(e.start_m - pl._lat_uav) < 1e-6
                         and abs(e.hi_m - e.lo_m - 2 * pl._hf) < 1e-6]
            else:
                cands = pl._extents
            for e in cands:
                s_e, _found = pl._max_valid_s(win, e, s_from, min(length, s_from + _SEARCH_M),
                                              pl._edge_lat(e))
                if s_e is None or s_e <= s_from + 1e-3:
                    continue
                fin = (pl._final_position(win, e, s_from, s_e, length)
                       if pl._s_last is not None else None)
                at = fin if fin is not None else s_e
                conn = pl._connection(win, e, at) if pl._s_last is not None else None
                step_cost = (0.0 if conn is None else conn.total_length) + (e.hi_m - e.lo_m)
                _load(pl, st)
                pl._commit(win, e, at)
                if fin is not None:
                    finished.append(cost + step_cost)
                else:
                    nxt.append((cost + step_cost, _snap(pl)))
                _load(pl, st)

        def rank(x: tuple[float, tuple]) -> float:
            _load(pl, x[1])
            strip = pl._lat_uav if pl._at_edge(pl._lat_uav) else None
            return x[0] - lam * min(length, pl._frontier(win, pl._bands, strip))

        nxt.sort(key=rank)
        states = nxt[:beam]
    return min(finished)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("route", help="a planner_corridor route name, e.g. r200")
    ap.add_argument("--beam", type=int, default=6)
    ap.add_argument("--lam", type=float, default=5.0, help="ranking weight of the frontier")
    ap.add_argument("--trim-step", type=float, default=None, help="trim step [m] (default f/4)")
    a = ap.parse_args()
    t0 = time.perf_counter()
    best = shortest_plan_m(a.route, a.beam, a.lam, a.trim_step)
    print(f"{a.route} beam={a.beam} lam={a.lam:g} trim_step={a.trim_step}: "
          f"shortest plan {best:.0f} m ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
