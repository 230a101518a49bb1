"""One runner per store (issue 16, item 11): a second sweep on a store in use is refused at
once, naming the holder, instead of redoing every trial with the last writer winning."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from aheadcover.cli import main
from aheadcover.experiments.executors import ExecutorSpec
from aheadcover.experiments.registry import get_sweep
from aheadcover.experiments.runner import RunOptions, run_sweep
from aheadcover.experiments.store import ResultStore, StoreBusyError, run_lock


def test_a_second_lock_on_a_store_is_refused_and_names_the_holder(tmp_path):
    store = tmp_path / "r.sqlite"
    with run_lock(store):
        with pytest.raises(StoreBusyError, match=rf"in use by another sweep \(pid {os.getpid()} "
                                                 r"on [^)]+\)"):
            with run_lock(store):
                pass
    with run_lock(store):  # released: free again
        pass


def test_a_sweep_on_a_store_in_use_stops_before_running_anything(tmp_path):
    store = tmp_path / "r.sqlite"
    with run_lock(store), pytest.raises(StoreBusyError):
        run_sweep(get_sweep("noop"), store, run=RunOptions(trials=5),
                  executor=ExecutorSpec("inline"))
    summary = run_sweep(get_sweep("noop"), store, run=RunOptions(trials=5),
                        executor=ExecutorSpec("inline"))
    assert summary["already_done"] == 0 and summary["ran"] == 5  # the refused run did nothing
    with ResultStore(store, create=False) as st:
        assert len(st.finished("noop")) == 5


def test_the_cli_reports_a_busy_store_in_one_line(tmp_path, capsys):
    store = tmp_path / "r.sqlite"
    with run_lock(store):
        code = main(["sweep", "noop", "--trials", "3", "--store", str(store), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "in use by another sweep" in err


def test_a_killed_holder_leaves_no_lock(tmp_path):
    """flock is dropped by the kernel when its process dies, even by SIGKILL."""
    store = tmp_path / "r.sqlite"
    code = ("import sys, time\n"
            "from aheadcover.experiments.store import run_lock\n"
            f"with run_lock({str(store)!r}):\n"
            "    print('locked', flush=True); time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "locked"
    with pytest.raises(StoreBusyError, match=f"pid {proc.pid} "):
        with run_lock(store):
            pass
    proc.kill()
    proc.wait()
    with run_lock(store):  # the lock file is still there, the lock is not
        pass
