"""Live coverage on the Table 3.2 routes for GVs off schedule (issue 19's table).

Every route of Table 3.2 (``THESIS_ROUTES``), w = 400 m, f = 100 m, planned v_gv = 5 m/s; for
each GV profile (the deadline's actual progress, ``parse_profile(spec, 5, L, start_delay_s =
Δt)``):

* ``constant``;
* ``sine:0.3,120`` — ±30 % sinusoid of period 120 s;
* ``stop-and-go:3,30`` — three 30-s stops;
* ``stop:150,60`` — one 60-s stop 150 s after departure;
* ``surge:800,1000,1.2`` — 200 m at 1.2× from 800 m;

and each feed — ``truth`` (the true deadline at 1 Hz), ``gps3`` (σ = 3 m GPS fixes at 1 Hz
through the session's own route matcher, ``LiveSession.feed_fix``, seed 0), ``gps3_drop10``
(the same with 10 % of the fixes dropped) —
``replay(corridor planned at 5, planner, v_uav, motion, rate_hz = 1, raster = the corridor's
at --cell, options = LiveOptions(gv_max_speed_mps = v_max, max_range_m = 1500))`` with
``v_max = motion.max_speed_mps`` and ``v_uav`` the offline minimum speed of the planner on a
corridor whose GV drives at ``v_max`` (same cell, required coverage 0.995, tolerance
0.05 m/s; cached per (route, planner, v_max) and read back from earlier rows). Reported: live
coverage and max UAV–GV distance, and the fixed schedule's (the offline plan timed for 5 m/s)
beside them; pass = live ≥ 99.5 % and live max distance ≤ 1500 m.

*Reuse of the planning.* A planner's commitments depend on the route's geometry only (the
window, not the GV's speed or time), and a live session advances the planner's window in the
same steps as the offline driver, so the session makes the offline plan's commitments (only
their times differ). The planner's online run is therefore *recorded* once per route — the
commitments of each window update — and every later run over that route (the minimum-speed
bisections, the fixed schedule, each live session) replays the record, checking that each
update comes at the recorded window. ``--fresh-live`` runs the planner for real in every
session (and for every fixed schedule) instead: the same numbers, the slow way (trimmed takes
about 40 s per plan on these 2 km routes).

Usage::

    .venv/bin/python benchmarks/live_profiles.py [--cell M] [--planners conformal,trimmed]
        [--routes r200,...] [--out FILE] [--retry-errors] [--fresh-live] [--table-only]
        [--compact]

Resumable: one JSON line per (route, planner, profile, feed, cell) is appended to ``--out``
(default ``aheadcover-bench/profiles.jsonl`` in the temporary directory) and the rows
already there are skipped (rows that raised too, unless ``--retry-errors``). Progress goes
to stderr; the markdown table of every row in the file to stdout at the end.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

from aheadcover.coverage import min_uav_speed
from aheadcover.geometry.corridor import Corridor
from aheadcover.live.profiles import parse_profile
from aheadcover.live.replay import replay
from aheadcover.live.session import LiveOptions
from aheadcover.plans.base import Commitment, collect_commitments
from aheadcover.plans.registry import make_planner, planner_class
from aheadcover.routes.generators import THESIS_ROUTES, thesis_route
from aheadcover.simulation.raster import CorridorRaster, rasterize

W, F, V = 400.0, 100.0, 5.0
MAX_RANGE_M = 1500.0
REQUIRED = 0.995
TOLERANCE_MPS = 0.05
RATE_HZ = 1.0
SEED = 0
PROFILES = ("constant", "sine:0.3,120", "stop-and-go:3,30", "stop:150,60", "surge:800,1000,1.2")
FEEDS: dict[str, dict[str, float]] = {
    "truth": {},
    "gps3": {"gps_noise_m": 3.0},
    "gps3_drop10": {"gps_noise_m": 3.0, "drop_fraction": 0.1},
}


def live_source_sha() -> str:
    """Short hash of src/aheadcover/live/*.py as imported (the live code is being edited)."""
    import aheadcover.live as live

    h = hashlib.sha256()
    for f in sorted(Path(live.__file__).parent.glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:12]


# ---------------------------------------------------------------------- recorded planning
class _RecordingRun:
    """A planner's online run, logging the window and the commitments of every update."""

    def __init__(self, run: Any) -> None:
        self._run = run
        self.log: list[tuple[float, tuple[Commitment, ...]]] = []

    @property
    def step_m(self) -> float:
        return float(self._run.step_m)

    def update(self, window: Any) -> list[Commitment]:
        out = list(self._run.update(window))
        self.log.append((float(window.known_m), tuple(out)))
        return out


class _ReplayedRun:
    """A recorded run played back: each update must come at the recorded window."""

    def __init__(self, step_m: float, log: list[tuple[float, tuple[Commitment, ...]]]) -> None:
        self.step_m = step_m
        self._log = log
        self._i = 0

    def update(self, window: Any) -> list[Commitment]:
        if self._i >= len(self._log):
            raise RuntimeError(f"update {self._i + 1} at {window.known_m!r} m: the recorded run "
                               f"had {len(self._log)} updates")
        known, out = self._log[self._i]
        if float(window.known_m) != known:
            raise RuntimeError(f"update {self._i + 1} at a window of {window.known_m!r} m, "
                               f"recorded at {known!r} m: the record does not apply")
        self._i += 1
        return list(out)


def reusing_planner(name: str) -> Any:
    """Planner ``name`` (defaults) whose online run is recorded once per route and replayed."""
    base = planner_class(name)

    class Reusing(base):  # type: ignore[misc, valid-type]
        def __init__(self) -> None:
            super().__init__()
            self._records: dict[tuple[int, float, float], tuple[float, list[Any]]] = {}
            self._routes: list[Any] = []  # keep the keyed routes alive

        def _record(self, corridor: Corridor) -> tuple[float, list[Any]]:
            key = (id(corridor.route), corridor.width_m, corridor.footprint_m)
            if key not in self._records:
                run = _RecordingRun(super().start(corridor))
                collect_commitments(run, corridor, self.default_lookahead_m(corridor),
                                    name=self.name)
                self._records[key] = (run.step_m, run.log)
                self._routes.append(corridor.route)
            return self._records[key]

        def start(self, corridor: Corridor) -> _ReplayedRun:
            return _ReplayedRun(*self._record(corridor))

        def commitments(self, corridor: Corridor, progress: Any = None) -> list[Commitment]:
            return [c for _, out in self._record(corridor)[1] for c in out]

    Reusing.__name__ = Reusing.__qualname__ = f"Reusing{base.__name__}"
    return Reusing()


# ---------------------------------------------------------------------- the sweep
def _key(row: dict[str, Any]) -> tuple[Any, ...]:
    return (row["route"], row["planner"], row["profile"], row["feed"], float(row["cell_m"]))


def _load(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    rows = []
    for line in path.read_text().splitlines():
        line = line.strip()
        if line:
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                print(f"skipping a malformed line of {path}: {line[:80]!r}", file=sys.stderr)
    return rows


class _Sweep:
    def __init__(self, cell: float, fresh: bool, known_speeds: dict[tuple[Any, ...], Any],
                 sha: str = "") -> None:
        self.sha = sha
        self.cell = cell
        self.fresh = fresh
        self._corridors: dict[str, Corridor] = {}
        self._rasters: dict[str, CorridorRaster] = {}
        self._planners: dict[str, Any] = {}
        self._speeds = known_speeds  # (route, planner, v_max, cell) -> (v_uav, coverage, s)

    def corridor(self, route: str) -> Corridor:
        if route not in self._corridors:
            self._corridors[route] = Corridor(thesis_route(route), W, V, F)
        return self._corridors[route]

    def raster(self, route: str) -> CorridorRaster:
        if route not in self._rasters:
            self._rasters[route] = rasterize(self.corridor(route), self.cell)
        return self._rasters[route]

    def planner(self, name: str) -> Any:
        """The planner of the offline minimum speeds (recorded run) — the same object always.

        ``refined``'s run depends on the UAV speed and the GV's bound, so it is never
        recorded; the trimmed plan under it is (the same record as ``trimmed``'s).
        """
        if name not in self._planners:
            if name == "refined":  # as `replay` and `live` fly it (the live decision lag)
                pl = make_planner("refined").for_live()
                pl.trimmed = self.planner("trimmed")
                self._planners[name] = pl
            else:
                self._planners[name] = reusing_planner(name)
        return self._planners[name]

    def live_planner(self, name: str) -> Any:
        return make_planner(name) if self.fresh else self.planner(name)

    def min_speed(self, route: str, name: str, v_max: float) -> tuple[float | None, float, float]:
        """Offline minimum speed for v_gv = ``v_max``: (speed, coverage there, seconds)."""
        key = (route, name, round(v_max, 9), self.cell)
        if key not in self._speeds:
            t0 = time.perf_counter()
            c = self.corridor(route)
            fast = Corridor(c.route, W, v_max, F)
            pl = self.planner(name)
            res = min_uav_speed(pl, fast, rasterize(fast, self.cell), required_fraction=REQUIRED,
                                tolerance_mps=TOLERANCE_MPS, plan_at=pl.plans_by_speed(fast))
            self._speeds[key] = (res.min_uav_speed_mps, res.coverage_fraction,
                                 time.perf_counter() - t0)
            print(f"    min speed {route} {name} v_gv={v_max:g}: {res.min_uav_speed_mps} m/s "
                  f"({self._speeds[key][2]:.1f} s)", file=sys.stderr, flush=True)
        return self._speeds[key]

    def row(self, route: str, name: str, profile: str, feed: str) -> dict[str, Any]:
        row: dict[str, Any] = {"route": route, "planner": name, "profile": profile, "feed": feed,
                               "cell_m": self.cell, "rate_hz": RATE_HZ, "seed": SEED,
                               "v_gv_planned": V, "max_range_m": MAX_RANGE_M,
                               "live_run": "fresh" if self.fresh else "recorded",
                               "live_source_sha": self.sha, **FEEDS[feed]}
        t0 = time.perf_counter()
        try:
            c = self.corridor(route)
            motion = parse_profile(profile, V, c.length_m, start_delay_s=c.delay_s)
            v_max = motion.max_speed_mps
            row["gv_max_speed_mps"] = v_max
            row["drive_s"] = motion.end_time_s
            v_uav, cov, _ = self.min_speed(route, name, v_max)
            row["v_uav_mps"] = v_uav
            row["offline_coverage_at_v_uav"] = cov
            if v_uav is None:
                raise RuntimeError(f"no UAV speed covers {REQUIRED} offline at v_gv = {v_max:g}")
            res = replay(c, self.live_planner(name), v_uav, motion, rate_hz=RATE_HZ,
                         raster=self.raster(route), seed=SEED,
                         options=LiveOptions(gv_max_speed_mps=v_max, max_range_m=MAX_RANGE_M),
                         **FEEDS[feed])
            row.update(res.summary())
        except Exception as exc:  # recorded in the row: the sweep goes on
            row["error"] = f"{type(exc).__name__}: {exc}"
            row["traceback"] = traceback.format_exc()
        row["wall_s"] = round(time.perf_counter() - t0, 3)
        return row


def _passes(r: dict[str, Any]) -> bool:
    return (r.get("coverage_fraction", 0.0) >= REQUIRED
            and r.get("max_uav_gv_distance_m", float("inf")) <= MAX_RANGE_M)


def table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of the last row per key, in the sweep's order."""
    last: dict[tuple[Any, ...], dict[str, Any]] = {}
    for r in rows:
        last[_key(r)] = r
    routes = {n: i for i, n in enumerate(THESIS_ROUTES)}
    order = {p: i for i, p in enumerate(PROFILES)}
    feeds = {f: i for i, f in enumerate(FEEDS)}

    def rank(r: dict[str, Any]) -> tuple[Any, ...]:
        return (r["cell_m"], r["planner"] != "conformal", r["planner"],
                routes.get(r["route"], 99), r["route"], order.get(r["profile"], 99), r["profile"],
                feeds.get(r["feed"], 99))

    out = ["| route | planner | profile | feed | v_max [m/s] | v_uav [m/s] | live cov | "
           "live expired / unseen | live max d [m] | fixed cov | fixed max d [m] | pass |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(last.values(), key=rank):
        head = (f"| {r['route']} | {r['planner']} | {r['profile']} | {r['feed']} "
                f"| {r.get('gv_max_speed_mps', float('nan')):.2f} ")
        if "error" in r:
            v = r.get("v_uav_mps")
            out.append(head + f"| {'—' if v is None else f'{v:.2f}'} "
                       f"| ERROR: {r['error'][:80]} | | | | | FAIL |")
            continue
        out.append(head + f"| {r['v_uav_mps']:.2f} | {100 * r['coverage_fraction']:.2f} % "
                   f"| {r['cells_expired']} / {r['cells_unseen']} "
                   f"| {r['max_uav_gv_distance_m']:.0f} "
                   f"| {100 * r['fixed_schedule_coverage_fraction']:.2f} % "
                   f"| {r['fixed_schedule_max_uav_gv_distance_m']:.0f} "
                   f"| {'pass' if _passes(r) else 'FAIL'} |")
    n = len(last)
    ok = sum(1 for r in last.values() if "error" not in r and _passes(r))
    out.append(f"\n{ok} of {n} rows pass (live ≥ {100 * REQUIRED:g} % and live max distance ≤ "
               f"{MAX_RANGE_M:g} m).")
    shas = sorted({str(r.get("live_source_sha", "?")) for r in last.values()})
    if len(shas) > 1:
        out.append(f"Rows from {len(shas)} versions of src/aheadcover/live: {', '.join(shas)}.")
    return "\n".join(out)


def compact_table(rows: list[dict[str, Any]]) -> str:
    """One line per (route, planner, profile): the live coverage of the three feeds side by side.

    The fixed schedule does not depend on the feed (it is scored against the same motion).
    """
    last: dict[tuple[Any, ...], dict[str, Any]] = {}
    for r in rows:
        last[_key(r)] = r
    groups: dict[tuple[Any, ...], dict[str, dict[str, Any]]] = {}
    for (route, planner, profile, feed, cell), r in last.items():
        groups.setdefault((cell, planner, route, profile), {})[feed] = r
    routes = {n: i for i, n in enumerate(THESIS_ROUTES)}
    order = {p: i for i, p in enumerate(PROFILES)}

    def rank(k: tuple[Any, ...]) -> tuple[Any, ...]:
        cell, planner, route, profile = k
        return (cell, planner != "conformal", planner, routes.get(route, 99), route,
                order.get(profile, 99), profile)

    def pct(r: dict[str, Any] | None) -> str:
        if r is None:
            return "—"
        if "error" in r:
            return "ERROR"
        mark = "" if _passes(r) else " ✗"
        return f"{100 * r['coverage_fraction']:.2f}{mark}"

    out = ["| route | planner | profile | v_max | v_uav | live % truth / gps3 / gps3+drop10 "
           "| live max d [m] | fixed % | fixed max d [m] |", "|---|---|---|---|---|---|---|---|---|"]
    for k in sorted(groups, key=rank):
        g = groups[k]
        ok = [r for r in g.values() if "error" not in r]
        any_r = ok[0] if ok else next(iter(g.values()))
        v_uav = any_r.get("v_uav_mps")
        d_live = max((r["max_uav_gv_distance_m"] for r in ok), default=float("nan"))
        fixed = (f"{100 * any_r['fixed_schedule_coverage_fraction']:.2f} "
                 f"| {any_r['fixed_schedule_max_uav_gv_distance_m']:.0f}" if ok else "— | —")
        out.append(f"| {k[2]} | {k[1]} | {k[3]} | {any_r.get('gv_max_speed_mps', float('nan')):.1f} "
                   f"| {'—' if v_uav is None else f'{v_uav:.2f}'} "
                   f"| {' / '.join(pct(g.get(f)) for f in FEEDS)} | {d_live:.0f} | {fixed} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cell", type=float, default=5.0, help="scoring cell side [m]")
    ap.add_argument("--planners", default="conformal,trimmed")
    ap.add_argument("--routes", default=",".join(THESIS_ROUTES))
    ap.add_argument("--out", default=str(Path(tempfile.gettempdir()) / "aheadcover-bench"
                                         / "profiles.jsonl"))
    ap.add_argument("--retry-errors", action="store_true", help="redo rows that raised")
    ap.add_argument("--fresh-live", action="store_true",
                    help="run the planner in every live session instead of the recorded run")
    ap.add_argument("--table-only", action="store_true", help="print the table of --out, run nothing")
    ap.add_argument("--compact", action="store_true",
                    help="the table with one line per (route, planner, profile), feeds side by side")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = _load(out)
    if a.table_only:
        print(compact_table(rows) if a.compact else table(rows))
        return 0
    done = {_key(r) for r in rows if a.retry_errors is False or "error" not in r}
    speeds = {(r["route"], r["planner"], round(r["gv_max_speed_mps"], 9), float(r["cell_m"])):
              (r["v_uav_mps"], r.get("offline_coverage_at_v_uav"), 0.0)
              for r in rows if r.get("v_uav_mps") is not None and "gv_max_speed_mps" in r}
    sha = live_source_sha()
    sweep = _Sweep(a.cell, a.fresh_live, speeds, sha)
    todo = [(rt, pl, pr, fd) for pl in a.planners.split(",") for rt in a.routes.split(",")
            for pr in PROFILES for fd in FEEDS if (rt, pl, pr, fd, a.cell) not in done]
    print(f"{len(todo)} rows to run ({len(done)} in {out}); live source {sha}", file=sys.stderr,
          flush=True)
    t_start = time.perf_counter()
    for i, (route, name, profile, feed) in enumerate(todo, 1):
        row = sweep.row(route, name, profile, feed)
        with out.open("a") as fh:
            fh.write(json.dumps(row) + "\n")
        rows.append(row)
        what = (f"ERROR {row['error']}" if "error" in row else
                f"live {100 * row['coverage_fraction']:.2f} % max d "
                f"{row['max_uav_gv_distance_m']:.0f} m, fixed "
                f"{100 * row['fixed_schedule_coverage_fraction']:.2f} %")
        print(f"[{i}/{len(todo)}] {route} {name} {profile} {feed}: {what} ({row['wall_s']:.1f} s, "
              f"{time.perf_counter() - t_start:.0f} s in all)", file=sys.stderr, flush=True)
    print(compact_table(rows) if a.compact else table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
