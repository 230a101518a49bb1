"""The CLI on random command lines: exit 0 or 2, never an uncaught exception.

Command lines are drawn from the real parser (:func:`aheadcover.cli.build_parser`): a
subcommand, its positional choices, and a random subset of its options, each with a value
that is usually sensible and often not (negative, NaN, ``1e400``, unicode, a missing file, a
directory where a file belongs, a corrupt file). ``main(argv)`` runs in-process. The property:
the exit status is 0 or 2 (a deliberate :class:`~aheadcover.errors.SolverError` may give 1
with an ``aheadcover: error:`` line), and an exit-2 run prints exactly one line on stderr
besides one-line warnings.

Heavy work is kept out by the values offered: tiny routes and worlds, cells of 5-20 m,
few animation frames, short solver limits. ``sweep``, ``reproduce`` and ``demo`` run
minutes of real work whatever their options and are left out (their inputs are the
experiment registry, not files; the runner and store have tests of their own).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import os
import time
import warnings
from pathlib import Path
from typing import Any

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from aheadcover.cli import build_parser, main
from aheadcover.geometry.route import Route
from aheadcover.io import geodetic, geojson, routes
from aheadcover.io.frame import LocalFrame

from ._mutate import Scratch, examples

SCRATCH = Scratch()
D = SCRATCH.dir
SKIP = {"sweep", "reproduce", "demo"}
#: Longest a single fuzzed command may take [s]; longer means a value pool lets heavy work in.
MAX_SECONDS = 60.0


def _prepare() -> dict[str, list[str]]:
    """Input files of every kind (valid, corrupt, missing, a directory) in the scratch dir."""
    from aheadcover.experiments.store import ResultStore, TrialRecord
    from aheadcover.optw.generate import random_small_instance

    frame = LocalFrame(47.3769, 8.5417, 408.0)
    route = Route.from_primitives([("straight", 80.0), ("arc", 300.0, math.pi / 4), ("straight", 60.0)])
    routes.write_route(route, D / "route.geojson", spacing_m=5.0)
    routes.write_route(Route.straight(150.0), D / "straight.csv", spacing_m=5.0)
    geodetic.write_geo_route(route, frame, D / "route.gpx", spacing_m=10.0)
    geodetic.write_geo_route(route, frame, D / "route_wgs84.geojson", spacing_m=10.0)
    (D / "corrupt.geojson").write_text('{"type": "LineString", "coordinates": [[0, 0], [1e400, "x"]]}')
    (D / "empty.csv").write_text("")
    (D / "binary.kml").write_bytes(b"\x80\x81<kml")
    (D / "adir").mkdir(exist_ok=True)
    (D / "plan.csv").write_text("t_s,x_m,y_m,heading_rad\n0,0,0,0\n10,50,0,0\n20,50,50,1.57\n")
    (D / "bad_plan.csv").write_text("t_s,x_m,y_m,heading_rad\n0,0,0,0\n-5,nan,0,0\n")

    from ._mutate import small_world

    env = small_world()
    env.save(D / "world.geojson")
    geojson.write_geojson_wgs84(env.to_geojson(), frame, D / "world_wgs84.geojson")
    inst = random_small_instance(4, seed=2, n_finish=1)
    inst.save_json(D / "inst.json")
    lines = (Path(__file__).parents[1] / "optw" / "data" / "c101.txt").read_text().splitlines()
    head = lines[0].split()
    head[2] = "5"
    (D / "c_tiny.txt").write_text("\n".join([" ".join(head), lines[1], *lines[2:8]]) + "\n")
    (D / "c_bad.txt").write_text("4 10 100 1\n0 200\n 0 40 50 0 0 0 0 0 1236\n")
    with ResultStore(D / "results.sqlite") as s:
        s.record_many([TrialRecord("demo", "h", k, {"a": k}, "ok" if k else "error", {"x": k},
                                   code_version="v") for k in range(3)])
    (D / "not_a_store.sqlite").write_bytes(b"SQLite format 3\x00" + b"\x00" * 50)
    (D / "scenario.toml").write_text(
        'command = "route"\nkind = "straight"\nlength = 300.0\nout = "scen_out.geojson"\njson = true\n')
    (D / "scenario_cover.toml").write_text(
        f'command = "cover"\nroute = "route.geojson"\nwidth = 100.0\nfootprint = 25.0\n'
        f'gv_speed = 5.0\nuav_speed = 30.0\ncell = 10.0\nplot = "{D}/scen.png"\n')
    (D / "scenario_bad.toml").write_text('command = "cover"\nwidth = "wide"\n[table]\nx = 1\n')
    common_bad = ["missing.geojson", "adir", "corrupt.geojson", "empty.csv", "binary.kml", ""]
    return {
        "route": ["route.geojson", "straight.csv", "route.gpx", "route_wgs84.geojson", *common_bad],
        "plan": ["plan.csv", "bad_plan.csv", "missing.csv", "adir", "binary.kml"],
        "world": ["world.geojson", "world_wgs84.geojson", "corrupt.geojson", "missing.geojson",
                  "adir"],
        "file": ["inst.json", "c_tiny.txt", "c_bad.txt", "world.geojson", "corrupt.geojson",
                 "binary.kml", "missing.txt", "adir", "pr_missing.txt"],
        "store": ["results.sqlite", "not_a_store.sqlite", "missing.sqlite", "adir", "plan.csv"],
        "scenario": ["scenario.toml", "scenario_cover.toml", "scenario_bad.toml", "missing.toml",
                     "adir", "binary.kml"],
        "out": ["out.geojson", "out.csv", "out.json", "out.gif", "out.png", "out.svg", "out.plan",
                "out.waypoints", "out.kml", "out.txt", "new_dir/sub/out.geojson", "adir",
                "out.unknown", "missing.geojson/x.csv"],
    }


FILES = _prepare()
for _k in ("plot", "plan_out", "mission_out"):
    FILES[_k] = FILES["out"]

#: Numbers a positive option may get: small sensible values first, then wrong ones.
WEIRD_NUMBERS = ["91,8", "8,200", "47,8,9,9", "-1", "0", "nan", "inf", "-inf", "1e400", "1e-300", "abc",
                 "", "ü", "1e308", "--"]
SENSIBLE: dict[str, list[str]] = {
    "length": ["150", "300"], "radius": ["100", "300"], "angle_deg": ["45", "-90", "400"],
    "turn_deg": ["30", "90"], "lead_in": ["0", "20"], "start_radius": ["500"], "end_radius": ["200"],
    "max_curvature": ["0.005"], "seed": ["0", "3", "-2"], "width": ["60", "100", "200"],
    "footprint": ["25", "50"], "gv_speed": ["2", "5"], "uav_speed": ["30", "60"],
    "d_map": ["0", "50", "500"], "cell": ["5", "10", "20"], "lookahead": ["0", "50"],
    "startup_delay": ["0", "5"], "turn_radius": ["20"], "uavs": ["1", "2", "0", "-1"],
    "tracking_error": ["0", "5", "30"], "hfov": ["60", "90"], "vfov": ["45"], "altitude": ["30", "80"],
    "frames": ["2", "3"], "fps": ["5"], "required_coverage": ["0.5", "0.9", "1"],
    "tolerance": ["1", "3"], "max_speed": ["40", "80"], "rho": ["20", "100"],
    "obstacles": ["0", "2", "5", "-3"], "d": ["100", "150"], "step": ["10", "20"],
    "time_limit": ["1", "2"], "threads": ["1", "2", "0", "-1"], "max_chord_error": ["1", "0.1"],
    "origin": ["47.3,8.5", "47.3,8.5,400"],
    "method": ["strong", "thesis", "circuit", "ils", "nope"], "status": ["ok", "error", "x"],
    "name": ["r200", "straight", "nope"], "experiment": ["demo", "none"],
}


def _sensible(dest: str) -> list[str]:
    return SENSIBLE.get(dest, ["1", "10"])


def _is_path(a: argparse.Action) -> bool:
    return a.dest in FILES


#: How many of the first entries of each FILES list are valid inputs (or writable outputs).
VALID_FILES = {"route": 4, "plan": 1, "world": 2, "file": 3, "store": 1, "scenario": 2, "out": 11,
               "plot": 11, "plan_out": 11, "mission_out": 11}


@st.composite
def value_for(draw: st.DrawFn, a: argparse.Action, weird: bool) -> str:
    """A value for option or positional ``a``: a sensible one, or (``weird``) a wrong one."""
    if _is_path(a):
        if not weird:
            return str(D / draw(st.sampled_from(FILES[a.dest][: VALID_FILES[a.dest]])))
        return draw(st.one_of(st.sampled_from([str(D / f) for f in FILES[a.dest]]),
                              st.text(max_size=5)))
    if a.choices is not None:
        choices = [str(c) for c in a.choices if c != "gurobi"]  # gurobi: size-limited licence
        return draw(st.sampled_from(["", "nope", "ü", "-1"] if weird else choices))
    if not weird:
        return draw(st.sampled_from(_sensible(a.dest)))
    return draw(st.one_of(st.sampled_from(WEIRD_NUMBERS), st.text(max_size=4)))


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    p = build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return {k: v for k, v in sub.choices.items() if k not in SKIP}


SUBPARSERS = _subparsers()

#: Options pinned (unless the example overrides them) so a run stays small.
PINNED = {"footprint": "25", "cell": "10", "frames": "2", "time_limit": "1", "obstacles": "3",
          "tolerance": "2", "step": "20", "d": "150", "length": "300", "width": "100"}


@st.composite
def argv_for(draw: st.DrawFn, name: str) -> list[str]:
    """A command line for subcommand ``name``: sensible values, with 0-2 wrong ones.

    A third of the examples are clean (every required option, sensible values), so the
    commands also run to the end and write their outputs; the rest carry one or two wrong
    values, a missing required option, or a stray word.
    """
    sub = SUBPARSERS[name]
    actions = [a for a in sub._actions if not isinstance(a, argparse._HelpAction)]
    positionals = [a for a in actions if not a.option_strings]
    opts = [a for a in actions if a.option_strings]
    chosen_opts = [a for a in opts if a.required or a.dest in PINNED or draw(st.integers(0, 5)) == 0]
    fault = draw(st.sampled_from(["none", "none", "values", "values", "values", "missing", "extra"]))
    slots = positionals + [a for a in chosen_opts if a.nargs != 0]
    weird: set[int] = set()
    if fault == "values" and slots:
        weird = {id(a) for a in draw(st.lists(st.sampled_from(slots), min_size=1, max_size=2,
                                              unique_by=id))}
    required = [a for a in chosen_opts if a.required]
    if fault == "missing" and required:
        drop = draw(st.sampled_from(required))
        chosen_opts = [a for a in chosen_opts if a is not drop]
    argv = [name] + [draw(value_for(a, id(a) in weird)) for a in positionals]
    chosen: dict[str, list[str]] = {}
    for a in chosen_opts:
        flag = a.option_strings[-1]
        if a.nargs == 0:
            chosen[flag] = [flag]
        elif a.dest in PINNED and id(a) not in weird and draw(st.integers(0, 2)):
            chosen[flag] = [flag, PINNED[a.dest]]
        else:
            chosen[flag] = [flag, draw(value_for(a, id(a) in weird))]
    if name == "selective" and draw(st.integers(0, 3)):
        chosen["--no-route"] = ["--no-route"]  # RRT* on a 3 km world takes seconds
    for flag in draw(st.permutations(list(chosen))):
        argv += chosen[flag]
    if fault == "extra":
        argv += draw(st.sampled_from([["--bogus"], ["stray"], ["--json", "--json"], ["--"]]))
    return argv


@contextlib.contextmanager
def _isolated() -> Any:
    out, err = io.StringIO(), io.StringIO()
    show = warnings.showwarning
    try:
        with contextlib.chdir(D), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
                warnings.catch_warnings():
            warnings.simplefilter("default")
            yield out, err
    finally:
        warnings.showwarning = show


def check_cli(argv: list[str]) -> tuple[int, str]:
    """Run ``main(argv)``; assert the exit-status and stderr property; return (status, stderr)."""
    t0 = time.perf_counter()
    with _isolated() as (_out, err):
        code = main(argv)
    took = time.perf_counter() - t0
    text = err.getvalue()
    lines = [ln for ln in text.splitlines() if ln.strip() and "warning:" not in ln]
    assert "internal error" not in text, f"{argv}: {text}"
    assert code in (0, 1, 2), f"{argv}: exit {code}: {text}"
    if code == 1:  # only a deliberate SolverError (e.g. no solution within the time limit)
        assert lines and lines[-1].startswith("aheadcover: error:"), f"{argv}: {text}"
    if code == 2:
        assert len(lines) == 1, f"{argv}: stderr is not one line: {text!r}"
    assert took < MAX_SECONDS, f"{argv} took {took:.1f} s: tighten the value pools"
    return code, text


COMMANDS = sorted(SUBPARSERS)


def known_bug(argv: list[str]) -> bool:
    """Command lines that hit a reported bug in a module this suite's author does not own.

    None at present (``optw solve --seed -2`` was one: fixed in optw/solve.py). Add an entry
    here, with the bug's description, only while its fix is pending.
    """
    return False


@examples(150)
@given(data=st.data(), name=st.sampled_from(COMMANDS))
def test_cli_random_argv(data: st.DataObject, name: str) -> None:
    argv = data.draw(argv_for(name), label="argv")
    assume(not known_bug(argv))
    check_cli(argv)


@pytest.mark.slow
@examples(1500)
@given(data=st.data(), name=st.sampled_from(COMMANDS))
def test_cli_random_argv_long(data: st.DataObject, name: str) -> None:
    """The same property with 10x the examples (minutes; scripts/fuzz or ``-m slow``)."""
    argv = data.draw(argv_for(name), label="argv")
    assume(not known_bug(argv))
    check_cli(argv)


@examples(30)
@given(argv=st.lists(st.one_of(st.sampled_from(["--help", "-h", "--version", "--json", "cover",
                                                "route", "optw", "x", "", "--", "-"]),
                               st.text(max_size=6)), max_size=4))
def test_cli_garbage_argv(argv: list[str]) -> None:
    """Arbitrary words: argparse's own exit (0 for --help/--version, 2 otherwise) or a clean 2."""
    code, _ = check_cli(argv)
    assert code in (0, 2)


def test_cli_known_good_commands_still_succeed() -> None:
    """The value pools hold working commands (so the fuzz does not only exercise errors)."""
    ok = [
        ["route", "straight", "--length", "200", "--out", str(D / "good.geojson")],
        ["bounds", "known", "--width", "400", "--footprint", "100", "--gv-speed", "5"],
        ["cover", "--route", str(D / "route.geojson"), "--width", "100", "--footprint", "25",
         "--gv-speed", "5", "--uav-speed", "30", "--cell", "10"],
        ["optw", "solve", str(D / "inst.json"), "--backend", "dp", "--time-limit", "5"],
        ["results", "show", "--store", str(D / "results.sqlite")],
        ["run", str(D / "scenario.toml")],
    ]
    for argv in ok:
        assert check_cli(argv)[0] == 0, argv
    assert (D / "good.geojson").is_file() and os.path.getsize(D / "good.geojson") > 0
