"""Sweep runner: executors agree, resume after SIGKILL, faults (errors, timeouts, dead workers).

Everything runs on the loopback interface with at most 2 worker processes.
"""

from __future__ import annotations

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
from aheadcover.experiments import runner
from aheadcover.experiments.registry import get_sweep
from aheadcover.experiments.runner import run_sweep, wall_clock_limit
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


@pytest.fixture(scope="module")
def cluster():
    """A 2-worker LocalCluster on loopback; a trial survives one worker death (tests)."""
    import dask

    with dask.config.set({"distributed.scheduler.allowed-failures": 2}):
        cl = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=None, host="127.0.0.1", silence_logs=50)
    client = distributed.Client(cl, set_as_default=False)
    client.wait_for_workers(2, timeout=60)
    yield cl, client
    client.close()
    cl.close()


# ---------------------------------------------------------------------- agreement
def test_dask_cluster_gives_the_same_rows_as_local_processes(tmp_path, cluster):
    """Must-show: >= 200 trials on a 2-worker LocalCluster == the same sweep on local processes."""
    cl, _ = cluster
    kw = {"trials": 200, "overrides": TINY_MIN_SPEED}
    a = run_sweep(get_sweep("min-speed-random"), tmp_path / "local.sqlite", executor="local", workers=2, **kw)
    b = run_sweep(get_sweep("min-speed-random"), tmp_path / "dask.sqlite", executor="dask",
                  scheduler=cl.scheduler_address, **kw)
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
    ov = {"cell_m": 16.0}
    a = run_sweep(get_sweep("coverage-speed"), tmp_path / "l.sqlite", overrides=ov, workers=2)
    b = run_sweep(get_sweep("coverage-speed"), tmp_path / "d.sqlite", overrides=ov, executor="dask",
                  scheduler=cl.scheduler_address)
    assert a["totals"]["ok"] == 208 and a["table"] == b["table"]
    assert _rows(tmp_path / "l.sqlite", "coverage-speed") == _rows(tmp_path / "d.sqlite",
                                                                   "coverage-speed")


def test_inline_local_and_dask_local_agree_and_resume_skips(tmp_path):
    a = run_sweep(get_sweep("noop"), tmp_path / "i.sqlite", trials=60, executor="inline")
    b = run_sweep(get_sweep("noop"), tmp_path / "l.sqlite", trials=60, executor="local", workers=2)
    c = run_sweep(get_sweep("noop"), tmp_path / "d.sqlite", trials=60, executor="dask-local", workers=2)
    assert a["table"] == b["table"] == c["table"] and a["table"]["trials"] == 60
    assert _rows(tmp_path / "i.sqlite", "noop") == _rows(tmp_path / "l.sqlite", "noop") == \
        _rows(tmp_path / "d.sqlite", "noop")
    again = run_sweep(get_sweep("noop"), tmp_path / "l.sqlite", trials=80, executor="local", workers=2)
    assert (again["already_done"], again["ran"], again["totals"]["ok"]) == (60, 20, 80)
    assert run_sweep(get_sweep("noop"), tmp_path / "l.sqlite", trials=80)["ran"] == 0


# ---------------------------------------------------------------------- kill -9 and resume
_SCRIPT = """
import sys
from aheadcover.experiments.registry import get_sweep
from aheadcover.experiments.runner import run_sweep

if __name__ == "__main__":
    run_sweep(get_sweep("noop"), sys.argv[1], trials=int(sys.argv[2]), executor="local", workers=2,
              overrides={"work_s": 0.004})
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
    ref = run_sweep(get_sweep("noop"), tmp_path / "ref.sqlite", trials=n, executor="inline",
                    overrides={"work_s": 0.004})
    assert _rows(store, "noop") == _rows(tmp_path / "ref.sqlite", "noop")
    resumed = run_sweep(get_sweep("noop"), store, trials=n, overrides={"work_s": 0.004})
    assert resumed["ran"] == 0 and resumed["totals"]["ok"] == n
    assert resumed["table"] == ref["table"]


# ---------------------------------------------------------------------- faults
def test_failing_trials_are_recorded_and_retried_on_request(tmp_path):
    path = tmp_path / "f.sqlite"
    ov = {"fail_seeds": [3, 7]}
    r = run_sweep(get_sweep("noop"), path, trials=12, overrides=ov, workers=2)
    assert r["totals"] == {"ok": 10, "error": 2, "timeout": 0, "crashed": 0}
    assert [f["seed"] for f in r["failures"]] == [3, 7] and r["retry_failed_hint"]
    assert r["failures"][0]["error"] == "RuntimeError: injected failure at seed 3"
    with ResultStore(path, create=False) as st:
        err = st.records("noop", ["error"])[0].error
    assert "Traceback" not in err.splitlines()[0] and "_noop_trial" in err
    assert run_sweep(get_sweep("noop"), path, trials=12, overrides=ov)["ran"] == 0  # failures are finished
    again = run_sweep(get_sweep("noop"), path, trials=12, overrides=ov, retry_failed=True, executor="inline")
    assert again["ran"] == 2 and again["totals"]["error"] == 2
    text = cli_experiments.format_sweep(r)
    assert "error 2" in text and "--retry-failed" in text


def test_wall_clock_limit_stops_trials_in_every_executor(tmp_path, cluster):
    cl, _ = cluster
    ov = {"work_s": 5.0}
    for ex, kw in (("local", {"workers": 2}), ("dask", {"scheduler": cl.scheduler_address}),
                   ("inline", {})):
        t0 = time.monotonic()
        r = run_sweep(get_sweep("noop"), tmp_path / f"{ex}.sqlite", trials=2, overrides=ov, executor=ex,
                      time_limit_s=0.2, **kw)
        assert r["totals"]["timeout"] == 2, (ex, r["failures"])
        assert time.monotonic() - t0 < 4.0
        with ResultStore(tmp_path / f"{ex}.sqlite", create=False) as st:
            for rec in st.records():
                assert rec.time_limit_s == 0.2 and 0.19 < rec.wall_time_s < 1.0
                assert "wall-clock limit of 0.2 s" in rec.error


def test_trial_stuck_in_c_is_killed_at_the_hard_limit(tmp_path):
    r = run_sweep(get_sweep("noop"), tmp_path / "h.sqlite", trials=6, workers=2, time_limit_s=0.2,
                  hard_grace_s=0.3, overrides={"c_loop_seeds": [2], "c_loop_n": 10**10})
    assert r["totals"] == {"ok": 5, "error": 0, "timeout": 1, "crashed": 0}
    assert r["failures"][0]["seed"] == 2 and "worker killed" in r["failures"][0]["error"]
    assert r["pool_rebuilds"] >= 1 and r["wall_time_s"] < 10


def test_solver_time_limit_is_honoured_and_reported(tmp_path, cluster):
    cl, _ = cluster
    for ex, kw in (("local", {"workers": 2}), ("dask", {"scheduler": cl.scheduler_address})):
        path = tmp_path / f"{ex}.sqlite"
        run_sweep(get_sweep("noop"), path, trials=3, overrides={"work_s": 3.0}, solver_time_limit_s=0.05,
                  executor=ex, **kw)
        with ResultStore(path, create=False) as st:
            for rec in st.records():
                assert rec.status == "ok" and rec.solver_time_limit_s == 0.05
                assert rec.result["hit_solver_time_limit"] is True
                assert rec.result["worked_s"] == 0.05 and rec.wall_time_s < 1.0
    with pytest.raises(ParameterError):
        run_sweep(get_sweep("coverage-speed"), tmp_path / "x.sqlite", solver_time_limit_s=1.0)


def test_local_worker_killed_mid_sweep_is_retried(tmp_path):
    path = tmp_path / "w.sqlite"
    killed: list[int] = []

    def kill_one(rec):
        if not killed and rec.worker:
            pid = int(rec.worker.rsplit(":", 1)[1])
            killed.append(pid)
            os.kill(pid, signal.SIGKILL)

    r = run_sweep(get_sweep("noop"), path, trials=60, overrides={"work_s": 0.01}, workers=2,
                  on_record=kill_one)
    assert killed and r["totals"]["ok"] == 60 and r["pool_rebuilds"] >= 1
    ref = run_sweep(get_sweep("noop"), tmp_path / "ref.sqlite", trials=60, overrides={"work_s": 0.01},
                    executor="inline")
    assert _rows(path, "noop") == _rows(tmp_path / "ref.sqlite", "noop")
    assert r["table"] == ref["table"]


def test_trial_that_always_kills_its_worker_is_recorded_as_crashed(tmp_path):
    r = run_sweep(get_sweep("noop"), tmp_path / "c.sqlite", trials=5, workers=2, max_worker_failures=1,
                  overrides={"exit_seeds": [1]})
    assert r["totals"] == {"ok": 4, "error": 0, "timeout": 0, "crashed": 1}
    assert r["failures"][0]["seed"] == 1 and "died 2 times" in r["failures"][0]["error"]


def test_a_trial_running_beside_a_crashing_one_is_not_blamed(tmp_path):
    """Seed 0 works 0.5 s beside seed 1, which kills its own worker: only the trial whose worker
    died while it ran alone is blamed. The old rule blamed every trial running at a death, which
    made the test above fail in CI when an innocent trial ran beside seed 1 twice; that timing is
    not forced here, so this pins the outcome, not the race."""
    r = run_sweep(get_sweep("noop"), tmp_path / "n.sqlite", trials=2, workers=2, max_worker_failures=1,
                  overrides={"exit_seeds": [1], "work_s": 0.5})
    assert r["totals"] == {"ok": 1, "error": 0, "timeout": 0, "crashed": 1}
    assert [f["seed"] for f in r["failures"]] == [1]


def test_dask_worker_killed_mid_sweep_still_completes(tmp_path, cluster):
    """Must-show: SIGKILL one Dask worker mid-sweep; the nanny restarts it, Dask re-runs its trial."""
    cl, client = cluster
    pids = client.run(os.getpid)           # {worker address: pid}
    victim = sorted(pids.values())[0]
    state = {"n": 0, "killed": False}

    def kill_at_30(rec):
        state["n"] += 1
        if state["n"] == 30 and not state["killed"]:
            os.kill(victim, signal.SIGKILL)
            state["killed"] = True

    path = tmp_path / "dk.sqlite"
    # trials of 0.1 s keep each worker busy but for the scheduler's round trips, so the kill
    # finds the victim running a trial (with 0.02-s trials it was idle in a fresh-clone run,
    # and nothing was re-run to count)
    r = run_sweep(get_sweep("noop"), path, trials=150, overrides={"work_s": 0.1}, executor="dask",
                  scheduler=cl.scheduler_address, on_record=kill_at_30)
    assert state["killed"] and r["complete"] and r["totals"]["ok"] == 150
    run_sweep(get_sweep("noop"), tmp_path / "ref.sqlite", trials=150, overrides={"work_s": 0.1},
              executor="inline")
    assert _rows(path, "noop") == _rows(tmp_path / "ref.sqlite", "noop")
    with ResultStore(path, create=False) as st:
        workers = {r.worker for r in st.records()}
    assert any(w.endswith(f":{victim}") for w in workers)  # it was working when it died
    with ResultStore(path, create=False) as st:
        attempts = [r.attempts for r in st.records()]
    # the trials Dask re-ran after the death say so (issue 16, item 11); the others ran once
    assert max(attempts) >= 2 and sorted(attempts)[len(attempts) // 2] == 1
    client.wait_for_workers(2, timeout=60)  # the nanny brought it back


@pytest.mark.slow
def test_dask_gives_up_on_a_trial_that_kills_every_worker(tmp_path, cluster):
    cl, client = cluster
    r = run_sweep(get_sweep("noop"), tmp_path / "dc.sqlite", trials=4, executor="dask",
                  scheduler=cl.scheduler_address, overrides={"exit_seeds": [2]})
    assert r["totals"]["crashed"] == 1 and r["totals"]["ok"] == 3
    client.wait_for_workers(2, timeout=60)


_THREAD_LIMIT_SCRIPT = """
import json, threading, time
from aheadcover.experiments import runner
from aheadcover.experiments.runner import wall_clock_limit
out = {}
def body():
    try:
        with wall_clock_limit(0.1):
            t = time.monotonic() + 3
            while time.monotonic() < t:
                pass
        out["r"] = "finished"
    except runner.TrialTimeout:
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
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-c", _THREAD_LIMIT_SCRIPT], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout) == {"r": "timeout", "after": "ok", "alive": False}


def test_wall_clock_limit_is_not_armed_in_a_traced_thread():
    import sys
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
        except runner.TrialTimeout:
            out["r"] = "timeout"
        finally:
            sys.settrace(None)

    th = threading.Thread(target=body)
    th.start()
    th.join(10)
    assert not th.is_alive() and out == {"r": "finished"}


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
    r = run_sweep(get_sweep("min-speed-random"), tmp_path / "m.sqlite", trials=3, executor="inline",
                  overrides=TINY_MIN_SPEED, out=tmp_path / "out")
    t = r["table"]
    assert t["min_uav_speed_mps"]["n"] + t["no_speed_found"] == 3 and len(t["rows"]) == 3
    assert (tmp_path / "out" / "min-speed-random.csv").is_file()
    if t["min_uav_speed_mps"]["n"]:  # the histogram (plotting.chapter3), a real PNG
        assert (tmp_path / "out" / "min-speed-random.png").read_bytes()[:4] == b"\x89PNG"
    c = run_sweep(get_sweep("coverage-speed"), tmp_path / "c.sqlite", executor="inline", out=tmp_path / "o2",
                  overrides={"cell_m": 50.0, "route": ["straight"], "uav_speed_mps": [15, 30]})
    assert [row["uav_speed_mps"] for row in c["table"]["rows"]] == [15.0, 30.0]
    assert c["table"]["rows"][1]["coverage_fraction"] >= c["table"]["rows"][0]["coverage_fraction"]
    assert (tmp_path / "o2" / "coverage-speed.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "o2" / "coverage-speed.png").is_file()
