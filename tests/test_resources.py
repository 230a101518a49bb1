"""The memory model (issue 16, item 1): estimates before allocating, one limit, one-line refusals."""

from __future__ import annotations

import os
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest

from aheadcover import resources
from aheadcover.errors import ParameterError
from aheadcover.geometry.corridor import Corridor
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plotting.style import block_max
from aheadcover.resources import ResourceLimitError, check_memory, memory_limit, parse_size
from aheadcover.routes import generators as g
from aheadcover.simulation.raster import estimate_raster_bytes, rasterize
from aheadcover.simulation.simulate import simulate


@pytest.mark.parametrize("text, value", [
    ("4G", 4 * 1024**3), ("512M", 512 * 1024**2), ("512 MiB", 512 * 1024**2),
    ("2.5GB", 2_500_000_000), ("100000000", 100_000_000), ("1e9", 1_000_000_000),
    ("1t", 1024**4)])
def test_sizes_parse(text, value):
    assert parse_size(text) == value


@pytest.mark.parametrize("text", ["", "G", "4X", "-1G", "1G1", "nan", "inf", "10", "2P"])
def test_bad_or_absurd_sizes_are_refused(text):
    with pytest.raises(ParameterError, match="memory"):
        parse_size(text)


def test_the_limit_is_scoped_and_the_default_leaves_room():
    default = resources.current_memory_limit()
    assert resources.process_rss_bytes() < default
    with memory_limit(300 * 1024**2) as lim:
        assert lim == resources.current_memory_limit() == 300 * 1024**2
    assert resources.current_memory_limit() == default


def test_a_refusal_names_the_step_the_sizes_the_limit_and_a_way_out():
    with pytest.raises(ResourceLimitError) as exc:
        check_memory("a test step", 10 * 1024**3, "a 1×2 grid", "use less", 1024**3)
    msg = str(exc.value)
    assert "a test step needs about" in msg and "(a 1×2 grid)" in msg
    assert "over the memory limit of 1,024 MiB" in msg and msg.endswith("use less")
    assert isinstance(exc.value, ParameterError) and exc.value.exit_code == 2


def test_every_check_is_logged_when_asked(tmp_path, monkeypatch):
    log = tmp_path / "log.jsonl"
    monkeypatch.setenv(resources.ENV_RESOURCE_LOG, str(log))
    chk = check_memory("step", 1000, "d", "a", 10 * 1024**3)
    line = log.read_text().strip()
    assert f'"total_bytes": {chk.total_bytes}' in line and chk.total_bytes > 1000


@pytest.mark.parametrize("route, width, cell", [
    (g.s_curve(300.0), 400.0, 1.0),  # bounding box much larger than the corridor
    (g.straight(2000.0), 400.0, 0.5),  # corridor fills the grid
])
def test_the_raster_estimate_bounds_what_is_allocated(route, width, cell):
    """numpy's allocations (traced) during rasterising and simulating stay within the
    estimate and reach at least 60 % of it: the model counts the arrays that are made."""
    c = Corridor(route, width, 5.0, width / 2)
    need, _grid, _ = estimate_raster_bytes(c, cell)
    tracemalloc.start()
    try:
        res = simulate(ConformalPlanner().plan(c, 60.0), rasterize(c, cell))
        res.summary()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert 0.6 * need <= peak <= need


def test_the_advised_cell_fits_the_limit():
    c = Corridor(g.s_curve(300.0, 20000.0), 400.0, 5.0, 200.0)
    limit = resources.process_rss_bytes() + 600 * 1024**2
    with pytest.raises(ResourceLimitError, match=r"use a cell of at least ([\d.]+) m") as exc:
        rasterize(c, 0.25, memory_limit_bytes=limit)
    fit = float(str(exc.value).split("at least ")[1].split(" m")[0])
    need, _, _ = estimate_raster_bytes(c, fit)
    assert resources.process_rss_bytes() + need <= limit
    need_finer, _, _ = estimate_raster_bytes(c, 0.8 * fit)
    assert resources.process_rss_bytes() + need_finer > 0.8 * limit  # not wildly coarse


def _cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", "aheadcover", *args], capture_output=True,
                          text=True, timeout=300, env={**os.environ, **(env or {})})


def test_cli_refuses_over_max_memory_in_one_line(tmp_path):
    route = tmp_path / "r.geojson"
    assert _cli("route", "straight", "--out", str(route), "--length", "20000").returncode == 0
    base = ["cover", "--route", str(route), "--width", "400", "--footprint", "200",
            "--gv-speed", "5", "--uav-speed", "30", "--cell", "0.5"]
    r = _cli(*base, "--max-memory", "300M")
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "over the memory limit of 300 MiB" in r.stderr
    r = _cli(*base, env={resources.ENV_MAX_MEMORY: "300M"})
    assert r.returncode == 2 and "300 MiB" in r.stderr
    r = _cli(*base, "--max-memory", "lots")
    assert r.returncode == 2 and "--max-memory" in r.stderr


def test_cli_runs_that_fit_are_not_refused(tmp_path):
    route = tmp_path / "r.geojson"
    assert _cli("route", "straight", "--out", str(route), "--length", "500").returncode == 0
    r = _cli("cover", "--route", str(route), "--width", "100", "--footprint", "50",
             "--gv-speed", "5", "--uav-speed", "30", "--cell", "2", "--max-memory", "1G",
             "--json")
    assert r.returncode == 0, r.stderr


def test_block_max_keeps_the_worst_cell_visible():
    rng = np.random.default_rng(5)
    codes = np.full((5000, 3001), -1, dtype=np.int8)
    codes[1000:4000, 10:3000] = 0
    j, i = rng.integers(1000, 4000), rng.integers(10, 3000)
    codes[j, i] = 2
    small, k = block_max(codes, 2048)
    assert k == 3 and max(small.shape) <= 2048
    assert small[j // k, i // k] == 2 and np.count_nonzero(small == 2) == 1
    assert small.min() == -1
    same, k1 = block_max(codes[:100, :100], 2048)
    assert k1 == 1 and same is not None and np.array_equal(same, codes[:100, :100])


def test_an_address_space_cap_bounds_the_default_limit():
    """Under ``ulimit -v`` (RLIMIT_AS) the default limit stays below the cap: without this a
    run the estimate let through ended in a MemoryError (exit 1) instead of a refusal."""
    code = ("import resource; resource.setrlimit(resource.RLIMIT_AS, (2 * 1024**3,) * 2); "
            "from aheadcover import resources as r; print(r.default_memory_limit())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True).stdout
    assert int(out) < 2 * 1024**3


def test_an_animation_whose_frames_cannot_fit_is_refused_before_drawing(tmp_path):
    from aheadcover.plotting.animation import animate_coverage

    c = Corridor(g.straight(300.0), 100.0, 5.0, 50.0)
    res = simulate(ConformalPlanner().plan(c, 30.0), rasterize(c, 5.0))
    with memory_limit(resources.process_rss_bytes() + 100 * 1024**2), \
            pytest.raises(ResourceLimitError, match=r"animation of 10,000 frames .* fewer --frames"):
        animate_coverage(res, tmp_path / "a.gif", frames=10_000, dpi=150)
    assert not (tmp_path / "a.gif").exists()
