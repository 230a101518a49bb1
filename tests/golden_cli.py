"""The README tour of the CLI at coarse cells, as recorded JSON (tests/data/golden/), so that a
restructuring shows any change of behaviour (issue 17: "no behaviour change").

    .venv/bin/python tests/golden_cli.py record    # write tests/data/golden/*.json (review the diff)

``tests/test_cli_golden.py`` runs the same commands and compares. Fields that measure time or
name the temporary folder are left out (:func:`stable`).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

GOLDEN = Path(__file__).resolve().parent / "data" / "golden"
ROOT = Path(__file__).resolve().parents[1]

#: (name, argv) in order: later commands read what earlier ones wrote.
TOUR: list[tuple[str, list[str]]] = [
    ("route", ["route", "s-curve", "--radius", "200", "--out", "r200.geojson", "--json"]),
    ("cover", ["cover", "--route", "r200.geojson", "--width", "400", "--footprint", "100",
               "--gv-speed", "5", "--uav-speed", "35", "--cell", "8", "--plan-out", "plan.csv",
               "--json", "--quiet"]),
    ("min-speed", ["min-speed", "--route", "r200.geojson", "--width", "400", "--footprint",
                   "100", "--gv-speed", "5", "--cell", "8", "--json", "--quiet"]),
    ("bounds-known", ["bounds", "known", "--width", "400", "--footprint", "100", "--gv-speed",
                      "5", "--json"]),
    ("bounds-predictive", ["bounds", "predictive", "--d-map", "500", "--width", "200",
                           "--footprint", "100", "--rho", "20", "--gv-speed", "5", "--json"]),
    ("cover-mission", ["cover", "--route", "r200.geojson", "--width", "400", "--footprint",
                       "100", "--gv-speed", "5", "--uav-speed", "35", "--cell", "8",
                       "--mission-out", "mission.plan", "--origin", "47.397,8.545",
                       "--altitude", "120", "--json", "--quiet"]),
    ("export", ["export", "--plan", "plan.csv", "--origin", "47.397,8.545", "--altitude", "120",
                "--out", "mission.waypoints", "--json"]),
    ("selective-world", ["selective", "world", "--obstacles", "20", "--seed", "3", "--out",
                         "world.geojson", "--json", "--quiet"]),
    ("selective-graph", ["selective", "graph", "--world", "world.geojson", "--out", "graph.json",
                         "--cell", "10", "--json", "--quiet"]),
    ("reproduce-table-3.2", ["reproduce", "table-3.2", "--cell", "8", "--out", "t32", "--json",
                             "--quiet"]),
    ("optw-pr01", ["optw", "solve", str(ROOT / "benchmarks/optw/data/pr01.txt"), "--backend",
                   "dp", "--time-limit", "60", "--json", "--quiet"]),
]

#: Keys whose values are wall-clock measurements or vary with the machine.
VOLATILE = ("runtime_s", "solve_time_s", "wall_time_s", "timings_s", "time_s", "elapsed_s",
            "phases", "rrt_time_s", "bound", "gap", "command")


def stable(value: Any, tmp: str) -> Any:
    """``value`` without volatile keys, the temporary folder replaced by ``<tmp>``, floats
    rounded to 9 significant digits."""
    if isinstance(value, dict):
        return {k: stable(v, tmp) for k, v in value.items() if k not in VOLATILE}
    if isinstance(value, list):
        return [stable(v, tmp) for v in value]
    if isinstance(value, str):
        return value.replace(tmp, "<tmp>").replace(str(ROOT), "<root>")
    if isinstance(value, float) and math.isfinite(value):
        return float(f"{value:.9g}")
    return value


def run_tour(python: str = sys.executable, env: dict[str, str] | None = None,
             skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """Every command of :data:`TOUR` (but ``skip``) in one temporary folder; name -> stable
    JSON output."""
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, argv in TOUR:
            if name in skip:
                continue
            proc = subprocess.run([python, "-m", "aheadcover", *argv], cwd=tmp, text=True,
                                  capture_output=True, env={**os.environ, **(env or {})})
            if proc.returncode != 0:
                raise RuntimeError(f"{name}: exit {proc.returncode}: {proc.stderr.strip()}")
            out[name] = stable(json.loads(proc.stdout), tmp)
    return out


if __name__ == "__main__":
    if sys.argv[1:] != ["record"]:
        sys.exit(__doc__)
    GOLDEN.mkdir(parents=True, exist_ok=True)
    for name, data in run_tour().items():
        (GOLDEN / f"{name}.json").write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    print(f"wrote {len(TOUR)} files to {GOLDEN}")
