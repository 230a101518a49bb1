"""Sweep runner: executors agree, resume after SIGKILL, failed trials, limits, the run options.

Everything runs on the loopback interface with at most 2 worker processes. The executors'
own faults (dead workers, trials stuck in C) and the wall-clock limit are in test_executors.py.
"""

from __future__ import annotations

import dataclasses
import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from aheadcover.cli import experiments as cli_experiments
from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.experiments.executors import ExecutorSpec
from aheadcover.experiments.registry import get_sweep
from aheadcover.experiments.runner import RunOptions, run_sweep
from aheadcover.experiments.store import ResultStore

distributed = pytest.importorskip("distributed")

#: min-speed-random at toy size: ~0.03 s a trial, still a real bisection of a real plan
TINY_MIN_SPEED = {"length_m": 200.0, "cell_m": 50.0, "tolerance_mps": 4.0, "lead_in_m": 50.0}


def _rows(path: Path, experiment: str) -> dict[tuple[str, int], tuple[str, str]]:
    """Trial key -> (status, canonical result): what must agree between runs."""
    with ResultStore(path, create=False) as st:
        recs = st.records(experiment)
    keys = [r.key for r in recs]
    assert len(keys) == len(set(keys))
    return {r.key: (r.status, json.dumps(r.result, sort_keys=True)) for r in recs}


def _local(workers: int = 2) -> ExecutorSpec:
    return ExecutorSpec("local", workers=workers)


INLINE = ExecutorSpec("inline")


# ---------------------------------------------------------------------- agreement
def test_dask_cluster_gives_the_same_rows_as_local_processes(tmp_path, cluster):
    """Must-show: >= 200 trials on a 2-worker LocalCluster == the same sweep on local processes."""
    cl, _ = cluster
    run = RunOptions(trials=200, overrides=TINY_MIN_SPEED)
    sweep = get_sweep("min-speed-random")
    a = run_sweep(sweep, tmp_path / "local.sqlite", run=run, executor=_local())
    b = run_sweep(sweep, tmp_path / "dask.sqlite", run=run,
                  executor=ExecutorSpec("dask", scheduler=cl.scheduler_address))
    assert a["totals"]["ok"] == b["totals"]["ok"] == 200 and a["complete"] and b["complete"]
    ra, rb = _rows(tmp_path / "local.sqlite", "min-speed-random"), \
        _rows(tmp_path / "dask.sqlite", "min-speed-random")
    assert len(ra) == 200 and ra == rb
    assert a["table"] == b["table"]
    assert a["table"]["min_uav_speed_mps"]["n"] >= 150
    # rows came from both workers
    with ResultStore(tmp_path / "dask.sqlite", create=False) as st:
        assert len({r.worker for r in st.records()}) == 2


@pytest.mark.slow
def test_fig_3_6_grid_same_on_dask_and_local(tmp_path, cluster):
    cl, _ = cluster
    run = RunOptions(overrides={"cell_m": 16.0})
    a = run_sweep(get_sweep("coverage-speed"), tmp_path / "l.sqlite", run=run, executor=_local())
    b = run_sweep(get_sweep("coverage-speed"), tmp_path / "d.sqlite", run=run,
                  executor=ExecutorSpec("dask", scheduler=cl.scheduler_address))
    assert a["totals"]["ok"] == 208 and a["table"] == b["table"]
    assert _rows(tmp_path / "l.sqlite", "coverage-speed") == _rows(tmp_path / "d.sqlite",
                                                                   "coverage-speed")


def test_inline_local_and_dask_local_agree_and_resume_skips(tmp_path):
    noop, sixty = get_sweep("noop"), RunOptions(trials=60)
    a = run_sweep(noop, tmp_path / "i.sqlite", run=sixty, executor=INLINE)
    b = run_sweep(noop, tmp_path / "l.sqlite", run=sixty, executor=_local())
    c = run_sweep(noop, tmp_path / "d.sqlite", run=sixty,
                  executor=ExecutorSpec("dask-local", workers=2))
    assert a["table"] == b["table"] == c["table"] and a["table"]["trials"] == 60
    assert _rows(tmp_path / "i.sqlite", "noop") == _rows(tmp_path / "l.sqlite", "noop") == \
        _rows(tmp_path / "d.sqlite", "noop")
    again = run_sweep(noop, tmp_path / "l.sqlite", run=RunOptions(trials=80), executor=_local())
    assert (again["already_done"], again["ran"], again["totals"]["ok"]) == (60, 20, 80)
    assert run_sweep(noop, tmp_path / "l.sqlite", run=RunOptions(trials=80))["ran"] == 0


# ---------------------------------------------------------------------- kill -9 and resume
_SCRIPT = """
import sys
from aheadcover.experiments.executors import ExecutorSpec
from aheadcover.experiments.registry import get_sweep
from aheadcover.experiments.runner import RunOptions, run_sweep

if __name__ == "__main__":
    run_sweep(get_sweep("noop"), sys.argv[1],
              run=RunOptions(trials=int(sys.argv[2]), overrides={"work_s": 0.004}),
              executor=ExecutorSpec("local", workers=2))
"""


def _count(path: Path) -> int:
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=5)
        try:
            return int(con.execute("SELECT COUNT(*) FROM trials").fetchone()[0])
        finally:
            con.close()
    except sqlite3.Error:
        return 0


def _run_script(script: Path, store: Path, n: int, kill_at: int | None) -> int | None:
    proc = subprocess.Popen([sys.executable, str(script), str(store), str(n)],
                            start_new_session=True, stderr=subprocess.PIPE)
    try:
        if kill_at is None:
            _, err = proc.communicate(timeout=120)
            assert proc.returncode == 0, err.decode()
            return None
        deadline = time.monotonic() + 120
        while _count(store) < kill_at:
            assert proc.poll() is None, "sweep finished before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.002)
        proc.kill()  # SIGKILL to the runner only; its pool workers are orphaned
        proc.wait(timeout=10)
        return _count(store)
    finally:
        if proc.poll() is None:
            proc.kill()
        if proc.stderr:
            proc.stderr.close()
        # the orphaned pool workers notice that the runner is gone and exit
        t = time.monotonic() + 8
        while True:
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                break
            if time.monotonic() > t:
                os.killpg(proc.pid, signal.SIGKILL)
                raise AssertionError("pool workers outlived the killed runner")
            time.sleep(0.05)


def test_sigkill_at_random_points_then_rerun_gives_every_trial_once(tmp_path):
    """Must-show: SIGKILL the runner at a random point (twice), re-run: the same final table."""
    script = tmp_path / "sweep.py"
    script.write_text(textwrap.dedent(_SCRIPT))
    n = 300
    rng = random.Random()
    cut1 = rng.randint(20, 140)
    cut2 = rng.randint(cut1 + 20, 260)
    store = tmp_path / "killed.sqlite"
    got1 = _run_script(script, store, n, cut1)
    got2 = _run_script(script, store, n, cut2)
    assert got1 is not None and got2 is not None and cut1 <= got1 < got2 < n, (cut1, cut2, got1)
    _run_script(script, store, n, None)
    run = RunOptions(trials=n, overrides={"work_s": 0.004})
    ref = run_sweep(get_sweep("noop"), tmp_path / "ref.sqlite", run=run, executor=INLINE)
    assert _rows(store, "noop") == _rows(tmp_path / "ref.sqlite", "noop")
    resumed = run_sweep(get_sweep("noop"), store, run=run)
    assert resumed["ran"] == 0 and resumed["totals"]["ok"] == n
    assert resumed["table"] == ref["table"]


# ---------------------------------------------------------------------- failed trials, limits
def test_failing_trials_are_recorded_and_retried_on_request(tmp_path):
    path = tmp_path / "f.sqlite"
    run = RunOptions(trials=12, overrides={"fail_seeds": [3, 7]})
    r = run_sweep(get_sweep("noop"), path, run=run, executor=_local())
    assert r["totals"] == {"ok": 10, "error": 2, "timeout": 0, "crashed": 0}
    assert [f["seed"] for f in r["failures"]] == [3, 7] and r["retry_failed_hint"]
    assert r["failures"][0]["error"] == "RuntimeError: injected failure at seed 3"
    with ResultStore(path, create=False) as st:
        err = st.records("noop", ["error"])[0].error
    assert "Traceback" not in err.splitlines()[0] and "_noop_trial" in err
    assert run_sweep(get_sweep("noop"), path, run=run)["ran"] == 0  # failures are finished
    again = run_sweep(get_sweep("noop"), path, run=dataclasses.replace(run, retry_failed=True),
                      executor=INLINE)
    assert again["ran"] == 2 and again["totals"]["error"] == 2
    text = cli_experiments.format_sweep(r)
    assert "error 2" in text and "--retry-failed" in text


def test_wall_clock_limit_stops_trials_in_every_executor(tmp_path, cluster):
    cl, _ = cluster
    run = RunOptions(trials=2, overrides={"work_s": 5.0}, time_limit_s=0.2)
    for ex, kw in (("local", {"workers": 2}), ("dask", {"scheduler": cl.scheduler_address}),
                   ("inline", {})):
        t0 = time.monotonic()
        r = run_sweep(get_sweep("noop"), tmp_path / f"{ex}.sqlite", run=run,
                      executor=ExecutorSpec(ex, **kw))
        assert r["totals"]["timeout"] == 2, (ex, r["failures"])
        assert time.monotonic() - t0 < 4.0
        with ResultStore(tmp_path / f"{ex}.sqlite", create=False) as st:
            for rec in st.records():
                assert rec.time_limit_s == 0.2 and 0.19 < rec.wall_time_s < 1.0
                assert "wall-clock limit of 0.2 s" in rec.error


def test_solver_time_limit_is_honoured_and_reported(tmp_path, cluster):
    cl, _ = cluster
    for ex, kw in (("local", {"workers": 2}), ("dask", {"scheduler": cl.scheduler_address})):
        path = tmp_path / f"{ex}.sqlite"
        run_sweep(get_sweep("noop"), path,
                  run=RunOptions(trials=3, overrides={"work_s": 3.0}, solver_time_limit_s=0.05),
                  executor=ExecutorSpec(ex, **kw))
        with ResultStore(path, create=False) as st:
            for rec in st.records():
                assert rec.status == "ok" and rec.solver_time_limit_s == 0.05
                assert rec.result["hit_solver_time_limit"] is True
                assert rec.result["worked_s"] == 0.05 and rec.wall_time_s < 1.0
    with pytest.raises(ParameterError):
        run_sweep(get_sweep("coverage-speed"), tmp_path / "x.sqlite",
                  run=RunOptions(solver_time_limit_s=1.0))


# ------------------------------------------------ the CLI's functions (aheadcover.cli.experiments)
def test_sweep_command_results_show_and_export(tmp_path):
    store = tmp_path / "r.sqlite"
    d = cli_experiments.sweep_command("noop", trials=5, store=store, set_params=["fail_seeds=[4]"],
                             executor="inline")
    json.dumps(d)
    assert d["totals"]["ok"] == 4 and d["totals"]["error"] == 1
    s = cli_experiments.results_show(store, rows=2)
    (e,) = s["experiments"]
    assert (e["experiment"], e["trials"], e["ok"], e["error"]) == ("noop", 5, 4, 1)
    assert e["failures"][0]["seed"] == 4 and len(e["rows"]) == 2 and not e["mixed_code_versions"]
    assert "noop: 5 trials" in cli_experiments.format_results(s)
    x = cli_experiments.results_export(store, tmp_path / "out.csv", status="ok")
    assert (x["rows"], x["format"]) == (4, "csv")
    assert (tmp_path / "out.csv").read_text().count("\n") == 5
    if pytest.importorskip("pyarrow"):
        p = cli_experiments.results_export(store, tmp_path / "out.parquet", experiment="noop")
        assert (p["rows"], p["format"]) == (5, "parquet")
    with pytest.raises(ParameterError):
        cli_experiments.results_show(store, experiment="nope")
    with pytest.raises(FileFormatError):
        cli_experiments.results_show(tmp_path / "missing.sqlite")
    with pytest.raises(ParameterError):
        cli_experiments.sweep_command("noop", store=store, executor="dask")   # no scheduler
    with pytest.raises(ParameterError):
        cli_experiments.sweep_command("noop", store=store, tls_ca_file="ca.pem")
    with pytest.raises(ParameterError):
        cli_experiments.sweep_command("noop", store=store, set_params=["oops"])
    assert cli_experiments.parse_overrides(["a=1", "b=[1, 2]", "c=text"]) == {"a": 1, "b": [1, 2],
                                                                     "c": "text"}


def test_sweep_reduce_writes_tables_and_figures(tmp_path):
    r = run_sweep(get_sweep("min-speed-random"), tmp_path / "m.sqlite",
                  run=RunOptions(trials=3, overrides=TINY_MIN_SPEED, out=tmp_path / "out"),
                  executor=INLINE)
    t = r["table"]
    assert t["min_uav_speed_mps"]["n"] + t["no_speed_found"] == 3 and len(t["rows"]) == 3
    assert (tmp_path / "out" / "min-speed-random.csv").is_file()
    if t["min_uav_speed_mps"]["n"]:  # the histogram (plotting.chapter3), a real PNG
        assert (tmp_path / "out" / "min-speed-random.png").read_bytes()[:4] == b"\x89PNG"
    ov = {"cell_m": 50.0, "route": ["straight"], "uav_speed_mps": [15, 30]}
    c = run_sweep(get_sweep("coverage-speed"), tmp_path / "c.sqlite",
                  run=RunOptions(overrides=ov, out=tmp_path / "o2"), executor=INLINE)
    assert [row["uav_speed_mps"] for row in c["table"]["rows"]] == [15.0, 30.0]
    assert c["table"]["rows"][1]["coverage_fraction"] >= c["table"]["rows"][0]["coverage_fraction"]
    assert (tmp_path / "o2" / "coverage-speed.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "o2" / "coverage-speed.png").is_file()


# ---------------------------------------------------------------------- the run options
@pytest.mark.parametrize("kw", [
    {"trials": 0}, {"trials": 2.5}, {"trials": True}, {"first_seed": -1},
    {"first_seed": 2**32}, {"time_limit_s": 0.0}, {"time_limit_s": -1.0},
    {"time_limit_s": float("inf")}, {"time_limit_s": "default"}, {"solver_time_limit_s": 0.0},
    {"overrides": ["work_s=1"]},
])
def test_run_options_reject_bad_values(kw):
    with pytest.raises(ParameterError):
        RunOptions(**kw)


def test_run_options_are_read_only_and_keep_the_sweep_default_limit(tmp_path):
    given = {"work_s": 0.0}
    run = RunOptions(trials=2, overrides=given)
    given["work_s"] = 1.0  # a copy was kept
    assert run.overrides == {"work_s": 0.0} and run.time_limit_s == "sweep"
    with pytest.raises(TypeError):
        run.overrides["work_s"] = 2.0  # type: ignore[index]
    with pytest.raises(dataclasses.FrozenInstanceError):
        run.trials = 3  # type: ignore[misc]
    sweep = dataclasses.replace(get_sweep("noop"), time_limit_s=7.0)
    assert run_sweep(sweep, tmp_path / "s.sqlite", run=run, executor=INLINE)["time_limit_s"] == 7.0
    none = dataclasses.replace(run, time_limit_s=None)
    assert run_sweep(sweep, tmp_path / "n.sqlite", run=none, executor=INLINE)["time_limit_s"] is None


def test_run_sweep_takes_a_sweep_and_the_option_objects(tmp_path):
    with pytest.raises(ParameterError, match="get_sweep"):
        run_sweep("noop", tmp_path / "x.sqlite")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="RunOptions"):
        run_sweep(get_sweep("noop"), tmp_path / "x.sqlite", run={"trials": 2})  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="ExecutorSpec"):
        run_sweep(get_sweep("noop"), tmp_path / "x.sqlite", executor="inline")  # type: ignore[arg-type]
