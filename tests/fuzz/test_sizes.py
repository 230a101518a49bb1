"""Sizes and magnitudes (issue 16): any number in any option, files of any size, under a memory
cap — the CLI exits 0 or 2 within the cap and its time limit, never 1, never hangs.

Every example runs the real CLI in a child process whose address space is capped with
``resource.setrlimit(RLIMIT_AS)`` (:data:`CAP_BYTES`): a run that does not estimate its memory
before allocating ends in a MemoryError (exit 1) or is killed there, and fails the property.
Numbers are drawn log-uniformly over 20 orders of magnitude plus the edge values (0, negative,
NaN, inf, 1e308, 1e-300); files by their size (rows of a route, customers of an OPTW file, the
input-size cap itself).
"""

from __future__ import annotations

import math
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from ._mutate import Scratch, examples

SCRATCH = Scratch()
D = SCRATCH.dir
#: Address space of every child [bytes]: a few times what the interpreter and libraries map.
CAP_BYTES = 3 * 1024**3
#: Longest a child may take beyond its own time limit: the interpreter's start-up (1-2 s),
#: reading, and the work after a solve (checking, writing), on a shared noisy machine.
SLACK_S = 25.0
#: Longest any child may take (no time limit of its own).
MAX_S = 120.0

EDGE = ["0", "-1", "-0.0", "nan", "inf", "-inf", "1e308", "1e-300", "1e400"]


def _cap() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (CAP_BYTES, CAP_BYTES))
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)  # xdist workers ignore SIGINT; children must not


def number(lo: float, hi: float) -> st.SearchStrategy[str]:
    """A number between 10**lo and 10**hi (log-uniform), or an edge value."""
    return st.one_of(st.floats(lo, hi).map(lambda e: f"{10.0**e:.6g}"), st.sampled_from(EDGE))


def run_cli(args: list[str], limit_s: float = MAX_S, env: dict[str, str] | None = None
            ) -> subprocess.CompletedProcess[str]:
    t0 = time.monotonic()
    try:
        r = subprocess.run([sys.executable, "-m", "aheadcover", *args, "--quiet"],
                           capture_output=True, text=True, timeout=limit_s + SLACK_S,
                           preexec_fn=_cap, env={**os.environ, **(env or {})}, cwd=D)
    except subprocess.TimeoutExpired:
        raise AssertionError(f"no answer within {limit_s + SLACK_S:g} s: {args}") from None
    dt = time.monotonic() - t0
    assert r.returncode in (0, 2), f"exit {r.returncode} after {dt:.1f} s: {args}\n{r.stderr}"
    if r.returncode == 2:
        lines = [ln for ln in r.stderr.splitlines() if "warning:" not in ln]
        assert len(lines) == 1 and lines[0].startswith("aheadcover"), (args, r.stderr)
    return r


def _straight_csv(length: str, rows: int = 2) -> Path:
    p = D / f"line_{abs(hash((length, rows)))}.csv"
    try:
        L = float(length)
    except ValueError:
        L = 1.0
    xs = np.linspace(0.0, L if math.isfinite(L) else 1.0, max(rows, 2))
    p.write_text("x_m,y_m\n" + "".join(f"{x:.17g},0\n" for x in xs))
    return p


@examples(6)
@given(width=number(-1.5, 5.5), footprint=number(-3.5, 5.5), cell=number(-3.5, 4.5),
       gv=number(-3.5, 3.5), uav=number(-3.5, 4.5), length=number(-1, 7.5))
def test_cover_with_any_magnitudes(width, footprint, cell, gv, uav, length):
    route = _straight_csv(length)
    run_cli(["cover", "--route", str(route), "--width", width, "--footprint", footprint,
             "--cell", cell, "--gv-speed", gv, "--uav-speed", uav])


@examples(5)
@given(tol=number(-6, 2.5), max_speed=number(-1, 4.5), cell=number(-1, 3), width=number(0, 4))
def test_min_speed_with_any_magnitudes(tol, max_speed, cell, width):
    route = _straight_csv("800")
    run_cli(["min-speed", "--route", str(route), "--width", width, "--footprint", "100",
             "--gv-speed", "5", "--cell", cell, "--tolerance", tol, "--max-speed", max_speed])


@examples(5)
@given(curv=number(-5, 7), length=number(0, 8), seed=st.integers(-5, 2**33))
def test_random_routes_of_any_curvature_and_length_then_cover(curv, length, seed):
    out = D / f"rnd_{abs(hash((curv, length, seed)))}.geojson"
    r = run_cli(["route", "random", "--out", str(out), "--max-curvature", curv,
                 "--length", length, "--seed", str(seed)])
    if r.returncode == 0:
        run_cli(["cover", "--route", str(out), "--width", "200", "--footprint", "100",
                 "--gv-speed", "5", "--uav-speed", "30", "--cell", "5"])


@examples(5)
@given(rows=st.integers(2, 300_000), cap=st.sampled_from([None, "1000", "65536", "5000000"]))
def test_route_files_of_any_size(rows, cap):
    route = _straight_csv("3000", rows)
    env = {"AHEADCOVER_MAX_INPUT_BYTES": cap} if cap else None
    run_cli(["cover", "--route", str(route), "--width", "100", "--footprint", "50",
             "--gv-speed", "5", "--uav-speed", "30", "--cell", "5"], env=env)


def _optw_file(n: int, body: int) -> Path:
    """A benchmark file whose header says ``n`` customers and that holds ``body`` of them."""
    p = D / f"r{n}_{body}.txt"  # "r": a Solomon-style name, 1 decimal (optw.io.distance_decimals)
    if not p.exists():
        rng = np.random.default_rng(n)
        lines = [f"4 10 {n} 1", "0 200", "  0 50.00 50.00 0.00 0.00 0 0 0 1000"]
        for i in range(1, body + 1):
            o = int(rng.integers(0, 900))
            lines.append(f"  {i} {rng.uniform(0, 100):.2f} {rng.uniform(0, 100):.2f} "
                         f"{int(rng.integers(1, 10))}.00 {int(rng.integers(1, 30))}.00 1 1 1 "
                         f"{o} {min(1000, o + int(rng.integers(20, 200)))}")
        p.write_text("\n".join(lines) + "\n")
    return p


@examples(6)
@given(n=st.one_of(st.integers(1, 60), st.integers(60, 6000), st.integers(6000, 30_000)),
       truncated=st.booleans(), limit=st.floats(-2, 0.8).map(lambda e: 10.0**e),
       backend=st.sampled_from(["heuristic", "highs", "cpsat", "dp"]))
def test_optw_instances_of_any_size_end_within_the_time_limit(n, truncated, limit, backend):
    path = _optw_file(n, n // 2 if truncated else n)
    run_cli(["optw", "solve", str(path), "--backend", backend, "--time-limit", f"{limit:.4g}"],
            limit_s=limit)
