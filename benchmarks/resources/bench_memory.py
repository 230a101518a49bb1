"""Memory estimates against measured peaks (issue 16): `cover`, `min-speed`, `selective plan`
and `optw solve`, three sizes each.

Every command runs in its own process with ``AHEADCOVER_RESOURCE_LOG`` set; the estimate of a
run is the largest ``total_bytes`` of its checks (the process's memory at the check plus the
step's estimated extra peak), the measurement the kernel's peak RSS of that process
(``os.wait4``). Prints a Markdown table; exits 1 when an estimate is more than 25 % off.

    .venv/bin/python benchmarks/resources/bench_memory.py [--quick]
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

TOLERANCE = 0.25
EXE = [sys.executable, "-m", "aheadcover"]


def _optw_file(path: Path, n: int) -> None:
    rng = np.random.default_rng(n)
    xy = rng.uniform(0, 100, (n, 2))
    o = rng.uniform(0, 900, n)
    w = rng.uniform(20, 200, n)
    lines = [f"4 10 {n} 1", "0 200", "  0 50.00 50.00 0.00 0.00 0 0 0 1000"]
    lines += [f"  {i + 1} {xy[i, 0]:.2f} {xy[i, 1]:.2f} {rng.integers(1, 10)}.00 "
              f"{rng.integers(1, 30)}.00 1 1 1 {o[i]:.0f} {min(1000, o[i] + w[i]):.0f}"
              for i in range(n)]
    path.write_text("\n".join(lines) + "\n")


def run(args: list[str], log: Path) -> tuple[int, float, int, float]:
    """(estimate bytes, seconds, peak RSS bytes, exit status) of one command."""
    log.unlink(missing_ok=True)
    env = {**os.environ, "AHEADCOVER_RESOURCE_LOG": str(log)}
    t0 = time.perf_counter()
    p = subprocess.Popen([*EXE, *args, "--quiet"], env=env, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    dt = time.perf_counter() - t0
    err = p.stderr.read().decode() if p.stderr else ""
    if status != 0:
        raise SystemExit(f"{' '.join(args)} failed: {err.strip()}")
    checks = [json.loads(ln) for ln in log.read_text().splitlines()] if log.exists() else []
    est = max((c["total_bytes"] for c in checks), default=0)
    return est, dt, usage.ru_maxrss * 1024, os.waitstatus_to_exitcode(status)


def main() -> int:
    quick = "--quick" in sys.argv
    tmp = Path(tempfile.mkdtemp(prefix="bench_memory_"))
    log = tmp / "log.jsonl"
    subprocess.run([*EXE, "route", "s-curve", "--radius", "300", "--out", str(tmp / "s.geojson")],
                   check=True, capture_output=True)
    subprocess.run([*EXE, "route", "thesis", "--name", "r200", "--out", str(tmp / "r200.geojson")],
                   check=True, capture_output=True)
    subprocess.run([*EXE, "selective", "world", "--seed", "1", "--out", str(tmp / "w.geojson")],
                   check=True, capture_output=True)
    for n in (300, 1000, 2000):
        _optw_file(tmp / f"r{n}.txt", n)
    cover = ["cover", "--route", str(tmp / "s.geojson"), "--width", "400", "--footprint", "200",
             "--gv-speed", "5", "--uav-speed", "30"]
    mins = ["min-speed", "--route", str(tmp / "r200.geojson"), "--width", "400",
            "--footprint", "200", "--gv-speed", "5"]
    sel = ["selective", "plan", "--world", str(tmp / "w.geojson"), "--backend", "heuristic",
           "--time-limit", "20"]
    cases = [
        *[(f"cover, {c} m cells", [*cover, "--cell", c]) for c in ("1", "0.5", "0.25")],
        *[(f"min-speed, {c} m cells", [*mins, "--cell", c]) for c in ("2", "1", "0.5")],
        *[(f"selective plan, {c} m cells", [*sel, "--cell", c]) for c in ("5", "2", "1")],
        *[(f"optw solve {b}, {n} customers", ["optw", "solve", str(tmp / f"r{n}.txt"),
                                              "--backend", b, "--time-limit", "20"])
          for n in (300, 1000, 2000) for b in ("heuristic", "highs")],
    ]
    if quick:
        cases = cases[::3]
    print("| run | estimate | peak RSS | estimate ÷ peak | time |")
    print("|---|---:|---:|---:|---:|")
    bad = 0
    for name, args in cases:
        est, dt, peak, _ = run(args, log)
        ratio = est / peak
        ok = abs(ratio - 1.0) <= TOLERANCE
        bad += not ok
        print(f"| {name} | {est / 2**20:,.0f} MiB | {peak / 2**20:,.0f} MiB | "
              f"{ratio:.2f}{'' if ok else ' ✗'} | {dt:.1f} s |", flush=True)
    print(f"\n{len(cases) - bad} of {len(cases)} within ±{100 * TOLERANCE:.0f} %")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
