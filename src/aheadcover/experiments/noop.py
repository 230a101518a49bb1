"""The ``noop`` sweep: trials that return their seed and a hash.

For the executors' overhead benchmark and the runner's tests (optional work and injected
faults).
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from aheadcover.experiments.store import canonical_json
from aheadcover.experiments.sweeps import Sweep

__all__ = ["SWEEPS"]


def _noop_trial(p: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """Return the seed and a hash of (params, seed); optional work and injected faults.

    ``work_s`` sleeps in short steps (as an anytime solver would work), capped by
    ``solver_time_limit_s``. Fault injection for tests: ``fail_seeds`` raise;
    ``exit_seeds`` kill their own worker process (SIGKILL) every time; ``c_loop_seeds``
    run a loop of ``c_loop_n`` iterations in C that no signal interrupts (hard limits).
    """
    if seed in p["fail_seeds"]:
        raise RuntimeError(f"injected failure at seed {seed}")
    if seed in p["exit_seeds"]:
        import os
        import signal

        os.kill(os.getpid(), signal.SIGKILL)
    if seed in p["c_loop_seeds"]:
        sum(range(int(p["c_loop_n"])))
    work = float(p["work_s"])
    limit = p["solver_time_limit_s"]
    budget = work if limit is None else min(work, float(limit))
    end = time.perf_counter() + budget
    while (left := end - time.perf_counter()) > 0:
        time.sleep(min(left, 0.005))
    digest = hashlib.sha256(f"{canonical_json(p)}|{seed}".encode()).hexdigest()
    return {"seed_echo": seed, "hash": digest, "worked_s": budget,
            "hit_solver_time_limit": limit is not None and work > float(limit)}


def _noop_reduce(rows: Sequence[Mapping[str, Any]], out: Path | None) -> dict[str, Any]:
    digest = hashlib.sha256("".join(sorted(str(r["hash"]) for r in rows)).encode()).hexdigest()
    return {"trials": len(rows), "digest": digest}


SWEEPS = (Sweep(
    "noop", "no-op trials (returns the seed and a hash): executor overhead and tests",
    _noop_trial,
    defaults={"work_s": 0.0, "solver_time_limit_s": None, "fail_seeds": [], "exit_seeds": [],
              "c_loop_seeds": [], "c_loop_n": 300_000_000},
    default_trials=100, reduce=_noop_reduce, solver_time_limit_key="solver_time_limit_s"),)
