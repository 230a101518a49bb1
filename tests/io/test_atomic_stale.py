"""Killed writers and SIGTERM (issue 16, item 12): SIGTERM behaves like Ctrl-C, and the
temporary file a SIGKILLed writer leaves is removed by the next write of the same file —
only that one: never a live writer's, another host's or a file we did not name."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from aheadcover.io.atomic import remove_stale_temporaries, write_text_atomic


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def _host() -> str:
    import re

    return re.sub(r"[^A-Za-z0-9_.-]", "_", socket.gethostname() or "host")


def test_next_write_removes_only_temporaries_of_dead_writers_on_this_host(tmp_path):
    target = tmp_path / "plan.csv"
    dead = tmp_path / f".plan.csv.aheadcover~{_host()}~{_dead_pid()}~abc123.tmp"
    alive = tmp_path / f".plan.csv.aheadcover~{_host()}~{os.getppid()}~def456.tmp"
    other_host = tmp_path / f".plan.csv.aheadcover~elsewhere-node~{_dead_pid()}~x.tmp"
    other_file = tmp_path / f".route.csv.aheadcover~{_host()}~{_dead_pid()}~y.tmp"
    not_ours = tmp_path / ".plan.csv.abc.tmp"
    for p in (dead, alive, other_host, other_file, not_ours):
        p.write_bytes(b"partial" * 1000)
    write_text_atomic(target, "t_s,x_m,y_m,heading_rad\n")
    assert target.read_text() == "t_s,x_m,y_m,heading_rad\n"
    assert not dead.exists()
    assert alive.exists() and other_host.exists() and other_file.exists() and not_ours.exists()
    assert remove_stale_temporaries(target) == []


def test_a_sigkilled_writer_leaves_a_recognisable_temporary_that_the_next_run_removes(tmp_path):
    target = tmp_path / "big.bin"
    code = (
        "import sys, time\n"
        "from aheadcover.io import atomic\n"
        "real = atomic.os.fsync\n"
        "def slow(fd):\n"
        "    print('writing', flush=True); time.sleep(60)\n"
        "atomic.os.fsync = slow\n"
        f"atomic.write_bytes_atomic({str(target)!r}, b'x' * 5_000_000)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "writing"
    proc.kill()
    proc.wait()
    left = [p for p in tmp_path.iterdir() if p.name.startswith(".big.bin.aheadcover~")]
    assert len(left) == 1 and left[0].stat().st_size == 5_000_000  # the partial file
    assert not target.exists()
    write_text_atomic(target, "done")
    assert target.read_text() == "done"
    assert [p.name for p in tmp_path.iterdir()] == ["big.bin"]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_stops_a_long_command_like_ctrl_c(tmp_path, sig):
    """`timeout`, Slurm and `docker stop` send SIGTERM: the same one-line stop as Ctrl-C."""
    route = tmp_path / "r.geojson"
    subprocess.run([sys.executable, "-m", "aheadcover.cli", "route", "s-curve", "--length",
                    "3000", "--out", str(route)], check=True, capture_output=True)
    out = tmp_path / "plan.csv"
    proc = subprocess.Popen(
        [sys.executable, "-m", "aheadcover.cli", "min-speed", "--route", str(route), "--width",
         "400", "--footprint", "25", "--gv-speed", "5", "--cell", "1", "--planner", "trimmed",
         "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        # a pytest-xdist worker ignores SIGINT, and a child inherits that: give it the default
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(4.0)  # well inside the run (it takes minutes)
    assert proc.poll() is None
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if sig == signal.SIGTERM:
        assert proc.returncode == 128 + signal.SIGTERM
        assert err.strip().splitlines()[-1] == ("aheadcover: terminated (SIGTERM); finished "
                                                "work is kept")
    else:
        assert proc.returncode == 130
        assert err.strip().splitlines()[-1] == "aheadcover: interrupted"
    assert "Traceback" not in err
    assert not out.exists()
    assert not [p for p in Path(tmp_path).iterdir() if ".aheadcover~" in p.name]
