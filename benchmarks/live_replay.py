"""Per-fix time of the whole live path (issue 19): the route matcher and the live session.

Each fix of the GV goes through what a live run does with it: ``RouteMatcher.update`` on the
fix (the matcher's route is ``gv_route_of(corridor)``, as in ``deadline_feed``), then
``LiveSession.advance(t, s)`` with the matched progress (the planner's window advanced in its
steps, the new commitments made, the UAV given what it may fly). The time of that pair is
measured per fix; the fixes on which the planner's window advanced (its run was updated: those
carry the planning) are reported apart from the rest. For the planners of
``--feed-fix-planners`` (default conformal) the same is measured through
``LiveSession.feed_fix`` (the session's own GV tracker, what ``replay()`` now feeds noisy fixes
through) as a second path. Each row carries a hash of ``src/aheadcover/live/*.py``.

Routes of 2 km and 20 km (straights and quarter arcs, as ``live_matcher.py``), w = 400 m,
f = 100 m, planned v_gv = 5 m/s; the GV on a ±30 % sinusoid (``sine:0.3,60``) with σ = 3 m GPS
noise (seed 1), fixes at 1 Hz and 10 Hz; LiveOptions(gv_max_speed_mps = 6.5, max_range_m =
1500). The UAV flies at the offline minimum speed of Conformal for v_gv = 6.5 m/s on the route
(required coverage 0.995, the scoring cell), for both planners. A run that measures the whole
drive is then finished (not timed) and scored against the actual deadline.

Usage::

    .venv/bin/python benchmarks/live_replay.py [--planners conformal,trimmed] [--routes 2000,20000]
        [--rates 1,10] [--trimmed-limit-m M] [--cell M] [--out FILE]

``--trimmed-limit-m``: for trimmed and refined on routes longer than it, only the fixes up to that much
deadline progress are measured (default 3000 m; 0 measures the whole drive). JSON lines go to
``--out`` (default ``aheadcover-bench/replay.jsonl`` in the temporary directory), a markdown table to stdout.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from live_matcher import route_of_length  # a sibling script: benchmarks/ is on sys.path

from aheadcover.coverage import min_uav_speed
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.live.matching import RouteMatcher
from aheadcover.live.profiles import parse_profile
from aheadcover.live.replay import actual_raster, gv_route_of
from aheadcover.live.session import LiveOptions, LiveSession
from aheadcover.live.track import synthesize_fixes
from aheadcover.plans.base import for_live
from aheadcover.plans.registry import make_planner
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate

W, F, V = 400.0, 100.0, 5.0
PROFILE = "sine:0.3,60"
NOISE_M = 3.0
SEED = 1
MAX_RANGE_M = 1500.0
PATHS = ("matcher+advance", "feed_fix")


def live_source_sha() -> str:
    """Short hash of src/aheadcover/live/*.py as imported (the live code is being edited)."""
    import aheadcover.live as live

    h = hashlib.sha256()
    for f in sorted(Path(live.__file__).parent.glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:12]


def _route(length_m: float) -> Route:
    """The route of ``live_matcher.py``: 300-m straights and alternating 200-m quarter arcs."""
    return route_of_length(length_m)


class _TimedRun:
    """An online run that counts and times its updates (the planning the session asks for)."""

    def __init__(self, run: Any) -> None:
        self._run = run
        self.calls = 0
        self.seconds = 0.0

    @property
    def step_m(self) -> float:
        return float(self._run.step_m)

    def update(self, window: Any) -> Any:
        t0 = time.perf_counter()
        out = self._run.update(window)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        return out


def _stats(ms: np.ndarray) -> dict[str, Any]:
    if ms.size == 0:
        return {"n": 0, "median_ms": None, "p99_ms": None, "max_ms": None, "over_20ms": 0,
                "over_100ms": 0}
    return {"n": int(ms.size), "median_ms": round(float(np.median(ms)), 4),
            "p99_ms": round(float(np.percentile(ms, 99)), 4),
            "max_ms": round(float(ms.max()), 4), "over_20ms": int(np.sum(ms > 20.0)),
            "over_100ms": int(np.sum(ms > 100.0))}


def measure(corridor: Corridor, planner_name: str, v_uav: float, rate_hz: float,
            limit_m: float | None, cell_m: float, path: str = PATHS[0]) -> dict[str, Any]:
    """Time every fix of one drive (up to ``limit_m`` of deadline progress), then score it.

    ``path``: ``matcher+advance`` (a ``RouteMatcher`` on ``gv_route_of(corridor)``, then
    ``LiveSession.advance``) or ``feed_fix`` (``LiveSession.feed_fix``: the session's own GV
    tracker, what ``replay()`` feeds noisy fixes through).
    """
    motion = parse_profile(PROFILE, V, corridor.length_m, start_delay_s=corridor.delay_s)
    v_max = motion.max_speed_mps
    gv_route = gv_route_of(corridor)
    fixes = synthesize_fixes(gv_route, motion, rate_hz, gps_noise_m=NOISE_M, seed=SEED)
    matcher = RouteMatcher(gv_route, max_speed_mps=1.1 * v_max, gps_noise_m=NOISE_M)
    planner = for_live(make_planner(planner_name))  # refined: as `replay` and `live` fly it
    runs: list[_TimedRun] = []
    if hasattr(planner, "start_at"):  # refined: a run per speed, on the bound's schedule
        start_at = planner.start_at

        def timed_start_at(c: Corridor, v: float) -> _TimedRun:
            runs.append(_TimedRun(start_at(c, v)))
            return runs[-1]

        planner.start_at = timed_start_at
    else:
        start = planner.start

        def timed_start(c: Corridor) -> _TimedRun:
            runs.append(_TimedRun(start(c)))
            return runs[-1]

        planner.start = timed_start  # the session's run, counted and timed
    session = LiveSession(corridor, planner, v_uav,
                          LiveOptions(gv_max_speed_mps=v_max, max_range_m=MAX_RANGE_M))
    run = runs[0]
    total, match, plan_ms, advanced = [], [], [], []
    wall = time.perf_counter()
    whole = True
    for t, x, y in zip(fixes.t_s.tolist(), fixes.x_m.tolist(), fixes.y_m.tolist(), strict=True):
        calls, secs = run.calls, run.seconds
        t0 = time.perf_counter()
        if path == "feed_fix":
            session.feed_fix(t, x, y)
            t1 = t0
        else:
            fix = matcher.update(t, x, y)
            t1 = time.perf_counter()
            session.advance(t, fix.s_m)
        t2 = time.perf_counter()
        total.append(t2 - t0)
        match.append(t1 - t0)
        plan_ms.append(run.seconds - secs)
        advanced.append(run.calls > calls)
        if limit_m is not None and session.deadline_m >= limit_m:
            whole = False
            break
    wall = time.perf_counter() - wall
    ms = np.array(total) * 1e3
    adv = np.array(advanced, dtype=bool)
    row: dict[str, Any] = {
        "route_m": corridor.length_m, "planner": planner_name, "rate_hz": rate_hz, "path": path,
        "profile": PROFILE, "gps_noise_m": NOISE_M, "seed": SEED, "v_gv_planned": V,
        "gv_max_speed_mps": v_max, "v_uav_mps": v_uav, "fixes_in_drive": len(fixes),
        "whole_drive": whole, "measured_to_m": round(session.deadline_m, 1),
        "measured_s": round(float(fixes.t_s[len(total) - 1]), 1), "loop_wall_s": round(wall, 2),
        "all": _stats(ms), "advanced": _stats(ms[adv]), "rest": _stats(ms[~adv]),
        "window_steps": run.calls,
        "planner_update_ms_total": round(run.seconds * 1e3, 1),
        "matcher": _stats(np.array(match) * 1e3) if path != "feed_fix" else None,
        "planner_share_of_advanced": (round(float(np.sum(np.array(plan_ms)[adv]) * 1e3
                                                  / max(ms[adv].sum(), 1e-12)), 3)
                                      if adv.any() else None),
    }
    if whole:  # finish as replay() does (untimed) and score against the actual deadline
        dt, tt = 1.0 / rate_hz, float(fixes.t_s[-1])
        while not session.finished:
            tt += dt
            session.advance(tt, motion.end_m)
        ras = actual_raster(rasterize(corridor, cell_m), motion)
        res = simulate(session.plan(), ras).summary()
        row.update(live_coverage=res["coverage_fraction"], cells_expired=res["cells_expired"],
                   cells_unseen=res["cells_unseen"], cell_m=cell_m)
    return row


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--planners", default="conformal,trimmed")
    ap.add_argument("--routes", default="2000,20000", help="route lengths [m]")
    ap.add_argument("--rates", default="1,10", help="fix rates [Hz]")
    ap.add_argument("--trimmed-limit-m", type=float, default=3000.0)
    ap.add_argument("--cell", type=float, default=5.0, help="scoring cell [m]")
    ap.add_argument("--out", default=str(Path(tempfile.gettempdir()) / "aheadcover-bench"
                                         / "replay.jsonl"))
    ap.add_argument("--feed-fix-planners", default="conformal",
                    help="planners also measured through LiveSession.feed_fix")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    sha = live_source_sha()
    print(f"live source {sha}", file=sys.stderr, flush=True)
    for length in (float(x) for x in a.routes.split(",")):
        corridor = Corridor(_route(length), W, V, F)
        v_max = parse_profile(PROFILE, V, corridor.length_m).max_speed_mps
        fast = Corridor(corridor.route, W, v_max, F)
        t0 = time.perf_counter()
        v_uav = min_uav_speed(make_planner("conformal"), fast, rasterize(fast, a.cell),
                              required_fraction=0.995, tolerance_mps=0.05).min_uav_speed_mps
        print(f"{length:.0f} m: conformal min speed at v_gv = {v_max:g}: {v_uav} m/s "
              f"({time.perf_counter() - t0:.1f} s)", file=sys.stderr, flush=True)
        assert v_uav is not None
        for name in a.planners.split(","):
            limit = (a.trimmed_limit_m if name in ("trimmed", "refined") and a.trimmed_limit_m > 0
                     and length > a.trimmed_limit_m else None)
            paths = PATHS if name in a.feed_fix_planners.split(",") else PATHS[:1]
            for path in paths:
                for rate in (float(x) for x in a.rates.split(",")):
                    row = measure(corridor, name, v_uav, rate, limit, a.cell, path)
                    row["live_source_sha"] = sha
                    rows.append(row)
                    with out.open("a") as fh:
                        fh.write(json.dumps(row) + "\n")
                    print(json.dumps(row), file=sys.stderr, flush=True)
    print("| route | planner | path | rate | v_uav [m/s] | measured | fixes | median [ms] | p99 [ms] "
          "| max [ms] | > 20 / > 100 ms | advanced: n / median / p99 / max [ms] "
          "| rest: n / median / p99 / max [ms] | live coverage |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        al, ad, re = r["all"], r["advanced"], r["rest"]
        what = "whole drive" if r["whole_drive"] else f"first {r['measured_to_m']:.0f} m"
        cov = f"{100 * r['live_coverage']:.2f} %" if "live_coverage" in r else "—"
        print(f"| {r['route_m'] / 1000:g} km | {r['planner']} | {r['path']} | {r['rate_hz']:g} Hz "
              f"| {r['v_uav_mps']:.2f} | {what} ({r['measured_s']:.0f} s) | {al['n']} "
              f"| {al['median_ms']} | {al['p99_ms']} | {al['max_ms']} "
              f"| {al['over_20ms']} / {al['over_100ms']} "
              f"| {ad['n']} / {ad['median_ms']} / {ad['p99_ms']} / {ad['max_ms']} "
              f"| {re['n']} / {re['median_ms']} / {re['p99_ms']} / {re['max_ms']} | {cov} |")


if __name__ == "__main__":
    main()
