"""OPTW benchmark instances pr01–pr10 (m = 1): score vs best known within a time limit.

Each run is the CLI command (one process per run, so nothing is shared between runs)::

    aheadcover optw solve benchmarks/optw/data/prNN.txt --format righini-salani \
        --backend B [--method M] --time-limit 60 --threads 1 --json --quiet

Usage::

    .venv/bin/python benchmarks/optw/bench_pr.py --time-limit 60 \
        --methods heuristic/lns dp/hybrid --out benchmarks/optw/results_pr.json

Prints a markdown table (instance, N, best known, method, score, gap, status, bound, time)
and the average gap per method; writes every run as JSON.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
ROOT = HERE.parents[1]

#: Best-known scores, m = 1, with their source (see README.md in this directory).
BEST_KNOWN = {"pr01": 308, "pr02": 404, "pr03": 394, "pr04": 489, "pr05": 595, "pr06": 591,
              "pr07": 298, "pr08": 463, "pr09": 493, "pr10": 594}
CUSTOMERS = {"pr01": 48, "pr02": 96, "pr03": 144, "pr04": 192, "pr05": 240, "pr06": 288,
             "pr07": 72, "pr08": 144, "pr09": 216, "pr10": 288}


def _cli() -> list[str]:
    exe = Path(sys.executable).with_name("aheadcover")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "aheadcover"]


def run_one(name: str, method: str, limit: float, threads: int) -> dict:
    """Run the CLI on one instance with ``method`` = ``backend[/formulation]``."""
    backend, _, form = method.partition("/")
    # the instance by its path in the repository (the command runs at ROOT), so that the
    # recorded command names no machine's folders
    cmd = [*_cli(), "optw", "solve", str((DATA / f"{name}.txt").relative_to(ROOT)),
           "--format", "righini-salani",
           "--backend", backend, "--time-limit", f"{limit:g}", "--threads", str(threads),
           "--json", "--quiet"]
    if form:
        cmd += ["--method", form]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd=ROOT)
    rec = json.loads(out.stdout)
    rec.update(method=method, best_known=BEST_KNOWN[name], n_customers=CUSTOMERS[name],
               gap_best=(BEST_KNOWN[name] - rec["score"]) / BEST_KNOWN[name],
               command=" ".join(cmd[1:]))
    return rec


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", nargs="+", default=sorted(BEST_KNOWN))
    ap.add_argument("--methods", nargs="+", default=["heuristic/lns", "dp/hybrid"])
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    runs = []
    for name in args.instances:
        for m in args.methods:
            rec = run_one(name, m, args.time_limit, args.threads)
            runs.append(rec)
            print(f"# {name} {m}: {rec['score']:g} ({rec['status']}) {rec['runtime_s']:.1f}s",
                  file=sys.stderr, flush=True)
            if args.out is not None:  # keep partial results
                args.out.write_text(json.dumps({"runs": runs}, indent=1))
    print("| instance | N | best known | method | score | gap to best known | status | bound "
          "| time [s] |")
    print("|---|---:|---:|---|---:|---:|---|---:|---:|")
    for r in runs:
        bound = "—" if r["bound"] is None else f"{r['bound']:g}"
        print(f"| {r['instance']} | {r['n_customers']} | {r['best_known']} | {r['method']} | "
              f"{r['score']:g} | {100 * r['gap_best']:.2f} % | {r['status']} | {bound} | "
              f"{r['runtime_s']:.1f} |")
    print()
    for m in args.methods:
        g = [r["gap_best"] for r in runs if r["method"] == m]
        print(f"average gap to best known, {m}: {100 * statistics.mean(g):.2f} % "
              f"({len(g)} instances)")
    if args.out is not None:
        meta = {"command": " ".join(sys.argv), "python": platform.python_version(),
                "machine": platform.machine(), "time_limit_s": args.time_limit}
        args.out.write_text(json.dumps({"meta": meta, "runs": runs}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
