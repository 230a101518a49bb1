"""One experiment runner: sweeps of independent trials on local processes or Dask (issue 8).

A sweep (:mod:`aheadcover.experiments.sweeps`) expands into trials; each trial is a pure
function of its parameters and seed. :func:`run_sweep` skips the trials already in the
result store (:mod:`aheadcover.experiments.store`), runs the rest on an executor
(:mod:`aheadcover.experiments.executors`), stores each row as it arrives (one SQLite commit per
trial), then reduces the finished rows into the sweep's tables and figures. Re-running the same
command after Ctrl-C, ``kill -9``, a crashed worker or a reboot resumes where it stopped; every
trial ends up in the store exactly once.

What to run of the sweep is a :class:`RunOptions` (trials, seeds, limits, overrides, retries,
the reduction), where to run it an :class:`~aheadcover.experiments.executors.ExecutorSpec`
(its faults and limits are described in :mod:`aheadcover.experiments.executors`). The runner
knows no chapter: it takes a :class:`~aheadcover.experiments.sweeps.Sweep`, and
:func:`aheadcover.experiments.registry.get_sweep` finds one by name.

Solver time limits are trial parameters (the sweep's ``solver_time_limit_key``), so every
executor passes them alike; each row reports the limit it ran under.

Library code does not print: progress goes to the ``progress(fraction)`` callback and
each stored row to ``on_record(record)``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

from aheadcover.errors import ParameterError, check_positive
from aheadcover.experiments.executors import (
    ExecutorSpec,
    TrialSpec,
    check_count,
    code_version,
    open_executor,
    trial_spec,
)
from aheadcover.experiments.store import (
    FAILED_STATUSES,
    STATUSES,
    ResultStore,
    TrialRecord,
    run_lock,
)
from aheadcover.experiments.sweeps import Sweep, Trial
from aheadcover.limits import MAX_SEED

__all__ = ["ExecutorSpec", "RunOptions", "failure_summary", "run_sweep"]

Progress = Callable[[float], None] | None
OnRecord = Callable[[TrialRecord], None] | None

#: :func:`run_sweep`'s default executor: local processes, as many as CPUs.
LOCAL = ExecutorSpec("local")


@dataclass(frozen=True)
class RunOptions:
    """What :func:`run_sweep` runs of a sweep, and what it makes of the rows.

    Parameters
    ----------
    trials : int, optional
        Seeds per seeded parameter point (default: the sweep's).
    overrides : mapping
        New values for the sweep's parameters or grid axes (kept as a read-only copy).
    first_seed : int
        First seed (seeds are ``first_seed … first_seed + trials - 1``), 0 … ``MAX_SEED``.
    time_limit_s : float, None or "sweep"
        Wall-clock limit of one trial [s]; ``"sweep"`` (the default) the sweep's own;
        ``None`` for none.
    solver_time_limit_s : float, optional
        The solver time limit handed to trials (sweeps with a ``solver_time_limit_key``).
    retry_failed : bool
        Run again the stored trials whose status is ``error``, ``timeout`` or ``crashed``.
    out : path, optional
        Folder for the sweep's figures and CSV.
    reduce : bool
        Compute the sweep's tables (off for benchmarks).
    """

    trials: int | None = None
    overrides: Mapping[str, Any] = field(default_factory=dict)
    first_seed: int = 0
    time_limit_s: float | Literal["sweep"] | None = "sweep"
    solver_time_limit_s: float | None = None
    retry_failed: bool = False
    out: str | Path | None = None
    reduce: bool = True

    def __post_init__(self) -> None:
        if self.trials is not None:
            check_count("trials", self.trials, 1)
        check_count("first_seed", self.first_seed, 0, MAX_SEED)
        if not isinstance(self.overrides, Mapping):
            raise ParameterError(f"overrides must be a mapping of parameter names to values, "
                                 f"got {type(self.overrides).__name__}")
        object.__setattr__(self, "overrides", MappingProxyType(dict(self.overrides)))
        if isinstance(self.time_limit_s, str):
            if self.time_limit_s != "sweep":
                raise ParameterError(f"time_limit_s must be a number of seconds, None or "
                                     f"'sweep', got {self.time_limit_s!r}")
        elif self.time_limit_s is not None:
            object.__setattr__(self, "time_limit_s",
                               check_positive("time_limit_s", self.time_limit_s))
        if self.solver_time_limit_s is not None:
            object.__setattr__(self, "solver_time_limit_s",
                               check_positive("solver_time_limit_s", self.solver_time_limit_s))

    def trials_of(self, sweep: Sweep) -> tuple[list[Trial], float | None]:
        """The trials of ``sweep`` under these options and the wall-clock limit of one trial [s].

        Each key once, in the sweep's order.
        """
        ov = dict(self.overrides)
        if self.solver_time_limit_s is not None:
            if sweep.solver_time_limit_key is None:
                raise ParameterError(f"sweep {sweep.name} has no solver time limit")
            ov[sweep.solver_time_limit_key] = float(self.solver_time_limit_s)
        limit = sweep.time_limit_s if self.time_limit_s == "sweep" else self.time_limit_s
        if limit is not None and not float(limit) > 0:
            raise ParameterError(f"time limit must be > 0 s, got {limit!r}")
        trials = sweep.expand(self.trials, ov, self.first_seed)
        return list({t.key: t for t in trials}.values()), None if limit is None else float(limit)


def failure_summary(r: TrialRecord) -> dict[str, Any]:
    """A failed trial in brief: seed, parameters, status, the first line of its error."""
    return {"seed": r.seed, "param_hash": r.param_hash, "params": r.params, "status": r.status,
            "error": (r.error or "").splitlines()[0] if r.error else None,
            "worker": r.worker, "wall_time_s": r.wall_time_s}


@dataclass
class _Ran:
    """What one run did: records per status, their summed trial time, the executor's description."""

    counts: dict[str, int]
    trial_time_s: float
    executor: dict[str, Any]


def _execute(specs: Sequence[TrialSpec], st: ResultStore, spec: ExecutorSpec,
             n_done: int, n_total: int, progress: Progress, on_record: OnRecord) -> _Ran:
    """Run ``specs`` on the executor of ``spec``, storing each record as it arrives."""
    ran = _Ran(dict.fromkeys(STATUSES, 0), 0.0, {"executor": spec.name, "workers": None})
    if not specs:
        if progress is not None:
            progress(1.0)
        return ran
    executor = open_executor(spec)
    ok = False
    try:
        for rec in executor.run(specs):
            st.record(rec)
            ran.counts[rec.status] += 1
            ran.trial_time_s += rec.wall_time_s
            n_done += 1
            if on_record is not None:
                on_record(rec)
            if progress is not None:
                progress(n_done / n_total)
        ok = True
    finally:
        ran.executor = executor.describe()
        executor.close(abort=not ok)
    return ran


def run_sweep(sweep: Sweep, store: str | Path = "results.sqlite", *,
              run: RunOptions = RunOptions(), executor: ExecutorSpec = LOCAL,
              progress: Progress = None, on_record: OnRecord = None) -> dict[str, Any]:
    """Run the trials of ``sweep`` not yet in ``store``; reduce all finished ones.

    Parameters
    ----------
    sweep : Sweep
        The sweep (by name: :func:`aheadcover.experiments.registry.get_sweep`).
    store : path
        SQLite result store (created if missing).
    run : RunOptions
        Trials, seeds, limits, overrides, retries and the reduction.
    executor : ExecutorSpec
        Where the trials run (``ExecutorSpec("dask", scheduler="tcp://HOST:8786")`` …).
    progress : callable, optional
        ``progress(fraction)`` after each stored trial.
    on_record : callable, optional
        ``on_record(record)`` after each stored trial (in the calling thread).

    Returns
    -------
    dict
        ``experiment``, ``store``, ``executor`` (and what the executor reports about itself),
        counts (``trials``, ``already_done``, ``ran``, ``this_run`` and ``totals`` per status),
        ``complete``, ``failures`` (the first 50: seed, params, status, first error line),
        ``wall_time_s``, ``trial_time_s`` (sum over this run), ``code_version`` and ``table``
        (the sweep's reduction of the ``ok`` rows).
    """
    if not isinstance(sweep, Sweep):  # the runner knows no chapter: resolve names outside it
        raise ParameterError(f"run_sweep takes a Sweep (aheadcover.experiments.registry."
                             f"get_sweep({sweep!r})), got {type(sweep).__name__}")
    if not isinstance(run, RunOptions) or not isinstance(executor, ExecutorSpec):
        raise ParameterError("run_sweep takes run=RunOptions(…) and executor=ExecutorSpec(…)")
    all_trials, limit = run.trials_of(sweep)
    t_start = time.perf_counter()
    with run_lock(store), ResultStore(store) as st:
        done = st.finished(sweep.name)
        todo = [t for t in all_trials if t.key not in done
                or (run.retry_failed and done[t.key] in FAILED_STATUSES)]
        n_total = len(all_trials)
        specs = [trial_spec(sweep, t, i, limit) for i, t in enumerate(todo)]
        ran = _execute(specs, st, executor, n_total - len(todo), n_total, progress, on_record)
        wall = time.perf_counter() - t_start
        wanted = {t.key for t in all_trials}
        recs = {r.key: r for r in st.records(sweep.name) if r.key in wanted}
    order = {t.key: i for i, t in enumerate(all_trials)}
    finished = sorted(recs.values(), key=lambda r: order[r.key])
    totals = dict.fromkeys(STATUSES, 0)
    for r in finished:
        totals[r.status] += 1
    failed = [r for r in finished if r.status != "ok"]
    table: dict[str, Any] | None = None
    if run.reduce and sweep.reduce is not None:
        rows = [{**r.params, "seed": r.seed, **(r.result or {})}
                for r in finished if r.status == "ok"]
        table = sweep.reduce(rows, None if run.out is None else Path(run.out))
    return {
        "experiment": sweep.name, "store": str(store), **ran.executor,
        "trials": n_total, "already_done": n_total - len(todo), "ran": sum(ran.counts.values()),
        "this_run": ran.counts, "totals": totals, "complete": len(finished) == n_total,
        "failures_total": len(failed), "failures": [failure_summary(r) for r in failed[:50]],
        "retry_failed_hint": bool(failed) and not run.retry_failed,
        "wall_time_s": wall, "trial_time_s": ran.trial_time_s, "time_limit_s": limit,
        "code_version": code_version(), "table": table,
    }
