"""The executors against the dummy ``noop`` sweep, without any chapter: the Executor interface,
the ExecutorSpec checks, the wall-clock limit, and the faults (dead workers, trials stuck in C).

Everything runs on the loopback interface with at most 2 worker processes.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from typing import Any

import pytest

from aheadcover.errors import ParameterError
from aheadcover.experiments import executors
from aheadcover.experiments.executors import (
    EXECUTORS,
    Executor,
    ExecutorSpec,
    trial_spec,
    wall_clock_limit,
)
from aheadcover.experiments.noop import SWEEPS as NOOP_SWEEPS
from aheadcover.experiments.runner import RunOptions, run_sweep
from aheadcover.experiments.store import ResultStore, TrialRecord

distributed = pytest.importorskip("distributed")

(NOOP,) = NOOP_SWEEPS


def _specs(n: int, **overrides: Any) -> list[dict[str, Any]]:
    return [trial_spec(NOOP, t, i, None) for i, t in enumerate(NOOP.expand(n, overrides))]


def _results(records: Sequence[TrialRecord]) -> dict[int, tuple[str, str]]:
    return {r.seed: (r.status, json.dumps(r.result, sort_keys=True)) for r in records}


# ---------------------------------------------------------------------- no chapter
_NO_CHAPTER_SCRIPT = """
import json, sys, tempfile
from pathlib import Path
from aheadcover.experiments.executors import ExecutorSpec
from aheadcover.experiments.noop import SWEEPS
from aheadcover.experiments.runner import RunOptions, run_sweep

if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as d:
        for name in ("inline", "local"):
            r = run_sweep(SWEEPS[0], Path(d) / f"{name}.sqlite", run=RunOptions(trials=4),
                          executor=ExecutorSpec(name, workers=1))
            assert r["totals"]["ok"] == 4, r
    print(json.dumps(sorted(m for m in sys.modules if m.startswith("aheadcover.experiments"))))
"""


def test_the_runner_and_executors_run_a_sweep_without_importing_any_chapter(tmp_path):
    script = tmp_path / "no_chapter.py"
    script.write_text(_NO_CHAPTER_SCRIPT)
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    loaded = json.loads(res.stdout)
    assert "aheadcover.experiments.executors" in loaded and "aheadcover.experiments.runner" in loaded
    assert not [m for m in loaded if m.startswith("aheadcover.experiments.chapter")], loaded
    assert "aheadcover.experiments.registry" not in loaded


# ---------------------------------------------------------------------- the interface
@pytest.mark.parametrize("name", ["inline", "local", "dask-local"])
def test_every_executor_runs_trial_specs_to_the_same_records(name):
    specs = _specs(6)
    ref = _results([TrialRecord.from_dict(executors.execute_trial(s)) for s in specs])
    ex = EXECUTORS[name](ExecutorSpec(name, workers=2))
    assert isinstance(ex, Executor) and ex.name == name
    try:
        got = list(ex.run(specs))
    finally:
        info = ex.describe()
        ex.close()
    assert _results(got) == ref and len(got) == 6
    assert info["executor"] == name and info["workers"] == (1 if name == "inline" else 2)


def test_the_executors_are_found_by_name_and_share_one_interface():
    assert tuple(EXECUTORS) == ("local", "dask", "dask-local", "inline")
    assert Executor.__abstractmethods__ == frozenset({"run", "close", "describe"})

    class RunsOnly(Executor):
        def run(self, specs: Sequence[dict[str, Any]]) -> Iterator[TrialRecord]:
            yield from ()

    with pytest.raises(TypeError, match="abstract"):
        RunsOnly()  # type: ignore[abstract]


def test_the_cli_offers_exactly_the_executors():
    from aheadcover.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for command in ("sweep", "reproduce"):
        opt = next(a for a in sub.choices[command]._actions if a.dest == "executor")
        assert tuple(opt.choices) == tuple(EXECUTORS), command


@pytest.mark.parametrize("kw", [
    {"name": "threads"}, {"name": "local", "workers": 0}, {"name": "local", "workers": 2.5},
    {"name": "local", "workers": True}, {"name": "local", "max_worker_failures": -1},
    {"name": "local", "hard_grace_s": -1.0}, {"name": "local", "hard_grace_s": float("nan")},
    {"name": "dask-local", "connect_timeout_s": 0.0}, {"name": "inline", "client": object()},
    {"name": "dask"}, {"name": "dask", "scheduler": "not a url"},
])
def test_executor_spec_rejects_bad_values(kw):
    with pytest.raises(ParameterError):
        ExecutorSpec(**kw)


def test_executor_spec_takes_good_values():
    assert ExecutorSpec().name == "local" and ExecutorSpec("local", workers=3).workers == 3
    assert ExecutorSpec("dask", scheduler="tcp://10.0.0.5:8786").scheduler == "tcp://10.0.0.5:8786"
    assert ExecutorSpec("dask", client=object()).client is not None  # no address needed
    assert ExecutorSpec("inline", hard_grace_s=0.0).hard_grace_s == 0.0


# ---------------------------------------------------------------------- wall-clock limit
_THREAD_LIMIT_SCRIPT = """
import json, threading, time
from aheadcover.experiments import executors
from aheadcover.experiments.executors import wall_clock_limit
out = {}
def body():
    try:
        with wall_clock_limit(0.1):
            t = time.monotonic() + 3
            while time.monotonic() < t:
                pass
        out["r"] = "finished"
    except executors.TrialTimeout:
        out["r"] = "timeout"
    with wall_clock_limit(0.5):   # disarmed cleanly: nothing fires later
        pass
    time.sleep(0.7)
    out["after"] = "ok"
th = threading.Thread(target=body)
th.start()
th.join(5)
out["alive"] = th.is_alive()
print(json.dumps(out))
"""


def test_wall_clock_limit_in_a_thread_uses_an_async_exception():
    # in a fresh interpreter: under coverage's tracer the limit is deliberately not armed
    res = subprocess.run([sys.executable, "-c", _THREAD_LIMIT_SCRIPT], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout) == {"r": "timeout", "after": "ok", "alive": False}


def test_wall_clock_limit_is_not_armed_in_a_traced_thread():
    import threading

    out = {}

    def tracer(frame, event, arg):
        return tracer

    def body():
        sys.settrace(tracer)
        try:
            with pytest.warns(RuntimeWarning, match="not armed"), wall_clock_limit(0.05):
                time.sleep(0.2)
            out["r"] = "finished"
        except executors.TrialTimeout:
            out["r"] = "timeout"
        finally:
            sys.settrace(None)

    th = threading.Thread(target=body)
    th.start()
    th.join(10)
    assert not th.is_alive() and out == {"r": "finished"}


# ---------------------------------------------------------------------- faults
def test_trial_stuck_in_c_is_killed_at_the_hard_limit(tmp_path):
    r = run_sweep(NOOP, tmp_path / "h.sqlite",
                  run=RunOptions(trials=6, time_limit_s=0.2,
                                 overrides={"c_loop_seeds": [2], "c_loop_n": 10**10}),
                  executor=ExecutorSpec("local", workers=2, hard_grace_s=0.3))
    assert r["totals"] == {"ok": 5, "error": 0, "timeout": 1, "crashed": 0}
    assert r["failures"][0]["seed"] == 2 and "worker killed" in r["failures"][0]["error"]
    assert r["pool_rebuilds"] >= 1 and r["wall_time_s"] < 10


def test_local_worker_killed_mid_sweep_is_retried(tmp_path):
    path = tmp_path / "w.sqlite"
    killed: list[int] = []

    def kill_one(rec):
        if not killed and rec.worker:
            pid = int(rec.worker.rsplit(":", 1)[1])
            killed.append(pid)
            os.kill(pid, signal.SIGKILL)

    run = RunOptions(trials=60, overrides={"work_s": 0.01})
    r = run_sweep(NOOP, path, run=run, executor=ExecutorSpec("local", workers=2),
                  on_record=kill_one)
    assert killed and r["totals"]["ok"] == 60 and r["pool_rebuilds"] >= 1
    ref = run_sweep(NOOP, tmp_path / "ref.sqlite", run=run, executor=ExecutorSpec("inline"))
    with ResultStore(path, create=False) as a, ResultStore(tmp_path / "ref.sqlite",
                                                           create=False) as b:
        assert _results(a.records("noop")) == _results(b.records("noop"))
    assert r["table"] == ref["table"]


def test_trial_that_always_kills_its_worker_is_recorded_as_crashed(tmp_path):
    r = run_sweep(NOOP, tmp_path / "c.sqlite",
                  run=RunOptions(trials=5, overrides={"exit_seeds": [1]}),
                  executor=ExecutorSpec("local", workers=2, max_worker_failures=1))
    assert r["totals"] == {"ok": 4, "error": 0, "timeout": 0, "crashed": 1}
    assert r["failures"][0]["seed"] == 1 and "died 2 times" in r["failures"][0]["error"]


def test_a_trial_running_beside_a_crashing_one_is_not_blamed(tmp_path):
    """Seed 0 works 0.5 s beside seed 1, which kills its own worker: only the trial whose worker
    died while it ran alone is blamed. The old rule blamed every trial running at a death, which
    made the test above fail in CI when an innocent trial ran beside seed 1 twice; that timing is
    not forced here, so this pins the outcome, not the race."""
    r = run_sweep(NOOP, tmp_path / "n.sqlite",
                  run=RunOptions(trials=2, overrides={"exit_seeds": [1], "work_s": 0.5}),
                  executor=ExecutorSpec("local", workers=2, max_worker_failures=1))
    assert r["totals"] == {"ok": 1, "error": 0, "timeout": 0, "crashed": 1}
    assert [f["seed"] for f in r["failures"]] == [1]


def _seed_of(key: str) -> int:
    """The seed in a task key ``aheadcover-EXPERIMENT-HASH-SEED-TOKEN-ATTEMPT``."""
    return int(str(key).split("-")[-3])


def test_dask_worker_killed_mid_sweep_still_completes(tmp_path, cluster):
    """Must-show: SIGKILL one Dask worker mid-sweep; the nanny restarts it, Dask re-runs its trials.

    The victim is killed only once the scheduler has trials on it (its ``processing`` set, read
    just before the kill): those are the trials Dask must run again, whatever the timing. (A kill
    timed by the row count alone once found the worker idle, so there was nothing to re-run.)
    """
    cl, client = cluster
    pids = client.run(os.getpid)           # {worker address: pid}
    address, victim = min(pids.items(), key=lambda kv: kv[1])
    state: dict[str, Any] = {"n": 0, "doomed": set()}

    def kill_when_busy(rec):
        state["n"] += 1
        if state["n"] < 30 or state["doomed"]:
            return
        on_victim = client.processing([address]).get(address, [])
        if on_victim:  # else try again at the next row
            state["doomed"] = {_seed_of(k) for k in on_victim}
            os.kill(victim, signal.SIGKILL)

    path = tmp_path / "dk.sqlite"
    run = RunOptions(trials=150, overrides={"work_s": 0.1})
    r = run_sweep(NOOP, path, run=run,
                  executor=ExecutorSpec("dask", scheduler=cl.scheduler_address),
                  on_record=kill_when_busy)
    assert state["doomed"], "the victim never had a trial to kill"
    assert r["complete"] and r["totals"]["ok"] == 150
    run_sweep(NOOP, tmp_path / "ref.sqlite", run=run, executor=ExecutorSpec("inline"))
    with ResultStore(path, create=False) as a, ResultStore(tmp_path / "ref.sqlite",
                                                           create=False) as b:
        recs = a.records("noop")
        assert _results(recs) == _results(b.records("noop"))
    assert any(rec.worker.endswith(f":{victim}") for rec in recs)  # it was working when it died
    # the trials Dask re-ran after the death say so (issue 16, item 11); the others ran once
    reran = {rec.seed for rec in recs if rec.attempts >= 2}
    assert reran & state["doomed"], (reran, state["doomed"])
    assert sorted(rec.attempts for rec in recs)[len(recs) // 2] == 1
    client.wait_for_workers(2, timeout=60)  # the nanny brought it back


@pytest.mark.slow
def test_dask_gives_up_on_a_trial_that_kills_every_worker(tmp_path, cluster):
    cl, client = cluster
    r = run_sweep(NOOP, tmp_path / "dc.sqlite",
                  run=RunOptions(trials=4, overrides={"exit_seeds": [2]}),
                  executor=ExecutorSpec("dask", scheduler=cl.scheduler_address))
    assert r["totals"]["crashed"] == 1 and r["totals"]["ok"] == 3
    client.wait_for_workers(2, timeout=60)
