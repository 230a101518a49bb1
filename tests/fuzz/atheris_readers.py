"""Coverage-guided fuzzing of the file readers with atheris (libFuzzer), on demand.

Run through ``scripts/fuzz --atheris SECONDS`` (needs ``pip install '.[fuzz]'``). Each input's
first byte picks a reader, the rest is the file it reads. The property is the one of
``tests/fuzz/test_readers.py``: a reader returns or raises an
:class:`~aheadcover.errors.AheadcoverError` with a one-line message; any other exception is
a crash that libFuzzer reports with the input that caused it (saved as ``crash-*``).

The seed corpus is written by aheadcover's own writers (valid files of every format), so the
fuzzer starts from structured documents and mutates them.
"""

from __future__ import annotations

import atexit
import math
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import atheris

with atheris.instrument_imports(include=["aheadcover"]):
    from aheadcover.errors import AheadcoverError
    from aheadcover.experiments.store import ResultStore
    from aheadcover.geometry.route import Route
    from aheadcover.io import geodetic, geojson, gpx, kml, missions, plans, routes
    from aheadcover.io.frame import LocalFrame
    from aheadcover.optw.generate import random_small_instance
    from aheadcover.optw.instance import OPTWInstance
    from aheadcover.optw.io import read_optw
    from aheadcover.selective.environment import Environment
    from aheadcover.selective.graph import SelectiveGraph

FRAME = LocalFrame(47.3769, 8.5417, 408.0)
WORK = Path(tempfile.mkdtemp(prefix="aheadcover-atheris-"))
atexit.register(shutil.rmtree, WORK, ignore_errors=True)


def _scenario(p: Path) -> Any:
    from aheadcover.cli import build_parser
    from aheadcover.cli.scenario import scenario_argv

    return scenario_argv(p, build_parser())


def _store(p: Path) -> Any:
    with ResultStore(p, create=False) as s:
        return s.records()


#: name -> (file name, reader)
READERS: list[tuple[str, Callable[[Path], Any]]] = [
    ("route.geojson", routes.read_route),
    ("route.csv", routes.read_route),
    ("geo.geojson", geodetic.read_geo_route),
    ("geo.csv", geodetic.read_geo_route),
    ("geo.gpx", gpx.read_gpx_lonlat),
    ("geo.kml", kml.read_kml_lonlat),
    ("world.geojson", geojson.read_geo_world),
    ("plan.csv", plans.read_plan_csv),
    ("m.waypoints", missions.read_wpl),
    ("scenario.toml", _scenario),
    ("env.geojson", Environment.load),
    ("graph.json", SelectiveGraph.load_json),
    ("c101.txt", read_optw),
    ("inst.json", OPTWInstance.load_json),
    ("store.sqlite", _store),
]


def seeds(out: Path) -> None:
    """Write one valid file per reader into ``out`` (the seed corpus)."""
    from shapely.geometry import box

    from aheadcover.cli.scenario import EXAMPLE
    from aheadcover.experiments.store import TrialRecord

    route = Route.from_primitives([("straight", 60.0), ("arc", 200.0, math.pi / 3)])
    tmp = WORK / "seed"
    tmp.mkdir(exist_ok=True)
    files: dict[str, bytes] = {}
    routes.write_route(route, tmp / "r.geojson", spacing_m=20.0)
    routes.write_route(route, tmp / "r.csv", spacing_m=20.0)
    for suffix in (".geojson", ".csv", ".gpx", ".kml"):
        geodetic.write_geo_route(route, FRAME, tmp / f"g{suffix}", spacing_m=25.0)
    geojson.write_geo_world([box(0, 0, 40, 30), box(60, 0, 90, 50)], FRAME, tmp / "w.geojson")
    (tmp / "p.csv").write_text("t_s,x_m,y_m,heading_rad\n0,0,0,0\n10,50,0,0\n20,50,50,1.57\n")
    missions.export_mission(
        [[0.0, 0.0, 0.0, 0.0], [10.0, 50.0, 0.0, 0.0], [20.0, 50.0, 50.0, 1.57]], FRAME,
        tmp / "m.waypoints", altitude_m=40.0)
    env = Environment((0.0, 0.0, 300.0, 200.0), (box(100, 120, 140, 160),), (10.0, 100.0),
                      (290.0, 100.0), route=Route.from_polyline([(10.0, 100.0), (290.0, 100.0)]))
    env.save(tmp / "e.geojson")
    random_small_instance(4, seed=1).save_json(tmp / "i.json")
    SelectiveGraph(open_s=[0, 0, 0, 0], close_s=[0, 10, 10, 50], service_s=[0, 1, 1, 0],
                   reward=[0, 1, 1, 0], travel_s=[[0, 1, 1, 1]] * 4, pair=[-1, 0, 0, -1],
                   entry_m=[[0, 0]] * 4, exit_m=[[0, 0], [5, 0], [0, 0], [0, 0]],
                   heading_rad=[math.nan, 0, math.pi, math.nan], t_max_s=50.0,
                   uav_speed_mps=5.0).save_json(tmp / "gr.json")
    with ResultStore(tmp / "s.sqlite") as s:
        s.record(TrialRecord("e", "h", 1, {"a": 1}, "ok", {"x": 1.0}))
    data = Path(__file__).parents[1] / "optw" / "data" / "c101.txt"
    lines = data.read_text().splitlines()
    files = {
        "route.geojson": (tmp / "r.geojson").read_bytes(), "route.csv": (tmp / "r.csv").read_bytes(),
        "geo.geojson": (tmp / "g.geojson").read_bytes(), "geo.csv": (tmp / "g.csv").read_bytes(),
        "geo.gpx": (tmp / "g.gpx").read_bytes(), "geo.kml": (tmp / "g.kml").read_bytes(),
        "world.geojson": (tmp / "w.geojson").read_bytes(), "plan.csv": (tmp / "p.csv").read_bytes(),
        "m.waypoints": (tmp / "m.waypoints").read_bytes(),
        "scenario.toml": EXAMPLE.format(name="s.toml").encode(),
        "env.geojson": (tmp / "e.geojson").read_bytes(),
        "c101.txt": ("\n".join([lines[0].replace(" 100 ", " 5 "), *lines[1:8]]) + "\n").encode(),
        "inst.json": (tmp / "i.json").read_bytes(), "graph.json": (tmp / "gr.json").read_bytes(),
        "store.sqlite": (tmp / "s.sqlite").read_bytes(),
    }
    out.mkdir(parents=True, exist_ok=True)
    for k, (name, _) in enumerate(READERS):
        if name in files:
            (out / f"seed-{k:02d}-{name}").write_bytes(bytes([k]) + files[name])


def one_input(data: bytes) -> None:
    if not data:
        return
    name, reader = READERS[data[0] % len(READERS)]
    path = WORK / name
    path.write_bytes(data[1:])
    try:
        reader(path)
    except AheadcoverError as exc:
        msg = str(exc).strip()
        if not msg or "\n" in msg:
            raise AssertionError(f"{type(exc).__name__} message is not one line: {msg!r}") from exc


def main(argv: list[str]) -> None:
    if "--write-seeds" in argv:
        seeds(Path(argv[argv.index("--write-seeds") + 1]))
        return
    atheris.Setup(argv, one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main(sys.argv)
