"""Sweep runner benchmarks (issue 8): per-trial overhead per executor, 1 -> 2 worker speed-up.

    .venv/bin/python benchmarks/bench_runner.py            # ~3 min on 2 busy cores
    .venv/bin/python benchmarks/bench_runner.py --quick    # smaller, ~1 min

Overhead: no-op trials through ``run_sweep`` end to end (expansion, store look-up, executor,
one SQLite commit per row). Startup cancels out: overhead = (T(n2) - T(n1)) / (n2 - n1), the
median of ``--repeat`` pairs. ``dask`` is an already running 2-worker LocalCluster (the
deployed case: workers on other machines); ``dask-local`` adds the cluster's start-up.

Speed-up: ``min-speed-random`` (the real Monte-Carlo sweep, 16 m cells) with 1 and 2
workers on the local executor and on Dask LocalClusters of 1 and 2 workers, in the same run,
interleaved (local 1, Dask 1, local 2, Dask 2, repeated ``--speedup-repeat`` times).
Every timed sweep is preceded by a warm-up of other seeds so imports and the numba cache
load are not timed. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from aheadcover.experiments.executors import ExecutorSpec
from aheadcover.experiments.registry import get_sweep
from aheadcover.experiments.runner import RunOptions, run_sweep


def _timed(store: Path, sweep: str, run: RunOptions, executor: ExecutorSpec) -> float:
    t = time.perf_counter()
    r = run_sweep(get_sweep(sweep), store, run=run, executor=executor)
    dt = time.perf_counter() - t
    assert r["totals"]["ok"] == r["trials"], r["failures"][:3]
    return dt


def overhead(tmp: Path, executor: ExecutorSpec, n1: int, n2: int, repeat: int
             ) -> tuple[float, float]:
    """(ms per trial, startup s) for no-op trials."""
    per, start = [], []
    name = executor.name
    for k in range(repeat):
        t1 = _timed(tmp / f"{name}-{k}-a.sqlite", "noop", RunOptions(trials=n1, reduce=False),
                    executor)
        t2 = _timed(tmp / f"{name}-{k}-b.sqlite", "noop", RunOptions(trials=n2, reduce=False),
                    executor)
        slope = (t2 - t1) / (n2 - n1)
        per.append(1e3 * slope)
        start.append(t1 - n1 * slope)
    return statistics.median(per), statistics.median(start)


def speedup_run(tmp: Path, tag: str, trials: int, executor: ExecutorSpec) -> float:
    ov = {"cell_m": 16.0}
    _timed(tmp / f"warm-{tag}.sqlite", "min-speed-random",
           RunOptions(trials=2, first_seed=10_000, overrides=ov, reduce=False), executor)
    return _timed(tmp / f"{tag}.sqlite", "min-speed-random",
                  RunOptions(trials=trials, overrides=ov, reduce=False), executor)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=None)
    ap.add_argument("--trials", type=int, default=None, help="min-speed-random trials")
    ap.add_argument("--speedup-repeat", type=int, default=1, help="rounds of the speed-up runs")
    ap.add_argument("--skip-overhead", action="store_true")
    a = ap.parse_args(argv)
    n1, n2 = (100, 500) if a.quick else (200, 1500)
    repeat = a.repeat or (1 if a.quick else 3)
    trials = a.trials or (8 if a.quick else 20)

    import dask
    from distributed import Client, LocalCluster

    def cluster(n: int) -> tuple[LocalCluster, Client]:
        with dask.config.set({"distributed.scheduler.allowed-failures": 3}):
            cl = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                              dashboard_address=None, host="127.0.0.1", silence_logs=50)
        c = Client(cl, set_as_default=False)
        c.wait_for_workers(n)
        return cl, c

    rows = []
    speed: dict[str, list[float]] = {"local1": [], "local2": [], "dask1": [], "dask2": []}
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        if not a.skip_overhead:
            rows.append(("inline", 1, *overhead(tmp, ExecutorSpec("inline"), n1, n2, repeat)))
            rows.append(("local", 2, *overhead(tmp, ExecutorSpec("local", workers=2), n1, n2,
                                               repeat)))
        cl1, c1 = cluster(1)
        cl2, c2 = cluster(2)
        try:
            if not a.skip_overhead:
                rows.append(("dask (running cluster)", 2,
                             *overhead(tmp, ExecutorSpec("dask", client=c2), n1, n2, repeat)))
                rows.append(("dask-local (own cluster)", 2,
                             *overhead(tmp, ExecutorSpec("dask-local", workers=2), n1, n2, 1)))
            # interleaved, so load from other jobs on the machine hits every variant alike
            for k in range(a.speedup_repeat):
                for tag, where in (("local1", ExecutorSpec("local", workers=1)),
                                   ("dask1", ExecutorSpec("dask", client=c1)),
                                   ("local2", ExecutorSpec("local", workers=2)),
                                   ("dask2", ExecutorSpec("dask", client=c2))):
                    speed[tag].append(speedup_run(tmp, f"{tag}-{k}", trials, where))
        finally:
            for c, cl in ((c1, cl1), (c2, cl2)):
                c.close()
                cl.close()
    local1, local2, dask1, dask2 = (statistics.median(speed[t])
                                    for t in ("local1", "local2", "dask1", "dask2"))

    out = sys.stdout
    if rows:
        out.write(f"no-op trials, overhead from {n1} vs {n2} trials, median of {repeat}\n\n")
        out.write("| executor | workers | overhead per trial [ms] | start-up [s] |\n"
                  "|---|---|---|---|\n")
        for name, w, ms, st in rows:
            out.write(f"| {name} | {w} | {ms:.2f} | {st:.2f} |\n")
    out.write(f"\nmin-speed-random, {trials} trials, 16 m cells (warm workers), median of "
              f"{a.speedup_repeat} interleaved rounds\n\n")
    out.write("| executor | 1 worker [s] | 2 workers [s] | speed-up |\n|---|---|---|---|\n")
    out.write(f"| local | {local1:.1f} | {local2:.1f} | {local1 / local2:.2f}× |\n")
    out.write(f"| dask | {dask1:.1f} | {dask2:.1f} | {dask1 / dask2:.2f}× |\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
