"""Size and speed of the HTML viewer's pages (issue 23: ≤ 15 MB for a 2 km run at 2 m cells,
≥ 20 frames/s in the browser on this machine).

    .venv/bin/python benchmarks/viewer.py                    # r200 and spiral at 2 m and 1 m
    .venv/bin/python benchmarks/viewer.py --runs r200:2 --repeats 5

Each case plans and simulates a thesis route (w = 400 m, f = 100 m, v_gv = 5 m/s, the trimmed
planner at 26 m/s — what ``aheadcover cover ... --view-out`` writes), writes the page, opens it in
Debian's chromium (headless, Playwright, the flags of tests/viewer/test_browser.py, 1280×800)
and measures: the page size, the time from opening the file to a drawn first frame, and the
frame rate while the play button runs the whole run for 3 s (frames drawn ÷ wall time, each
frame one requestAnimationFrame step: cells repainted, the layer image encoded, the moving
traces redrawn), with the last frame's split (cells / image / plot [ms]). Medians over
``--repeats`` page loads. One JSON line per case, then a markdown table.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from aheadcover.coverage import cover
from aheadcover.experiments.chapter3_planners import planner_corridor
from aheadcover.plans.registry import make_planner
from aheadcover.viewer.html import write_html
from aheadcover.viewer.scene import known_scene

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]

PLAY = """async () => {
  const v = window.aheadcoverView; const f0 = v.frames; const t0 = performance.now();
  v.play(); await new Promise(r => setTimeout(r, 3000)); v.pause(); await v.drawn;
  return [(v.frames - f0) / (performance.now() - t0) * 1000, v.timing];
}"""


def measure(path: Path, repeats: int) -> dict[str, float]:
    """Median load time [s] and frame rate [1/s] of the page over ``repeats`` fresh loads."""
    from playwright.sync_api import sync_playwright

    loads, fps, split = [], [], []
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path="/usr/bin/chromium", args=FLAGS)
        for _ in range(repeats):
            ctx = b.new_context(viewport={"width": 1280, "height": 800}, offline=True)
            page = ctx.new_page()
            t0 = time.perf_counter()
            page.goto(path.as_uri())
            page.wait_for_function("window.aheadcoverView && window.aheadcoverView.ready",
                                   timeout=120_000)
            loads.append(time.perf_counter() - t0)
            rate, timing = page.evaluate(PLAY)
            fps.append(rate)
            split.append(timing)
            ctx.close()
        b.close()
    last = split[len(split) // 2]
    return {"load_s": statistics.median(loads), "fps": statistics.median(fps),
            "fps_min": min(fps), "cells_ms": last["cells_ms"], "image_ms": last["image_ms"],
            "plot_ms": last["plot_ms"]}


def main() -> None:
    """Run the cases and print JSON lines and a table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default="r200:2,r200:1,spiral:2",
                    help="route:cell_m pairs (default r200:2,r200:1,spiral:2)")
    ap.add_argument("--repeats", type=int, default=3, help="page loads per case (default 3)")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.runs.split(","):
            name, cell = case.split(":")
            corridor = planner_corridor(name)
            res = cover(corridor, make_planner("trimmed"), 26.0, cell_m=float(cell))
            scene = known_scene(res)
            path = Path(tmp) / f"{name}_{cell}.html"
            size = write_html(scene, path)
            g = res.raster.grid
            row = {"route": name, "cell_m": float(cell), "cells": res.raster.n_cells,
                   "grid": f"{g.nx}x{g.ny}", "mb": size / 1e6, **measure(path, args.repeats)}
            print(json.dumps(row), flush=True)
            rows.append(row)
    print("\n| route | cell | cells | grid | page [MB] | load [s] | frames/s (median, min) "
          "| last frame: cells / image / plot [ms] |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['route']} | {r['cell_m']:g} m | {r['cells']:,} | {r['grid']} | "
              f"{r['mb']:.1f} | {r['load_s']:.1f} | {r['fps']:.0f}, {r['fps_min']:.0f} | "
              f"{r['cells_ms']:.1f} / {r['image_ms']:.1f} / {r['plot_ms']:.1f} |")


if __name__ == "__main__":
    main()
