"""Limits that hold (issue 16): out-of-range sizes are one-line usage errors (exit 2), found
before any work starts, and the library refuses them too."""

from __future__ import annotations

import pytest

from aheadcover.cli import main
from aheadcover.errors import ParameterError
from aheadcover.limits import MAX_SEED, MAX_TRIALS, MAX_UAVS
from aheadcover.plans.conformal import TeamPlanner

ROUTE = ["--route", "r.geojson"]  # never read: the option is rejected first

# (argv, the option's name in the message); every value lies just outside its range
CASES = [
    (["route", "random", "--out", "x.geojson", "--seed", "-2"], "seed"),
    (["route", "random", "--out", "x.geojson", "--seed", str(MAX_SEED + 1)], "seed"),
    (["route", "random", "--out", "x.geojson", "--seed", "1.5"], "seed"),
    (["cover", *ROUTE, "--uavs", "0"], "uavs"),
    (["cover", *ROUTE, "--uavs", str(MAX_UAVS + 1)], "uavs"),
    (["cover", *ROUTE, "--uavs", "1000000000"], "uavs"),
    (["selective", "world", "--out", "w.geojson", "--seed", "-1"], "seed"),
    (["selective", "world", "--out", "w.geojson", "--obstacles", "-1"], "obstacles"),
    (["selective", "world", "--out", "w.geojson", "--obstacles", "1000000"], "obstacles"),
    (["selective", "plan", "--world", "w.geojson", "--frames", "0"], "frames"),
    (["optw", "solve", "x.txt", "--threads", "0"], "threads"),
    (["optw", "solve", "x.txt", "--seed", "-5"], "seed"),
    (["sweep", "min-speed-random", "--trials", str(10**12)], "trials"),
    (["sweep", "min-speed-random", "--trials", "0"], "trials"),
    (["sweep", "min-speed-random", "--workers", "0"], "workers"),
    (["sweep", "min-speed-random", "--first-seed", "-1"], "first-seed"),
    (["reproduce", "table-5.1", "--trials", str(MAX_TRIALS + 1)], "trials"),
]


@pytest.mark.parametrize(("argv", "name"), CASES, ids=[" ".join(a[:2] + a[-2:]) for a, _ in CASES])
def test_integer_options_out_of_range_are_one_line_usage_errors(argv, name, capsys, tmp_path,
                                                                monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1, err
    assert f"argument --{name}: {name} must be an integer" in err
    assert not list(tmp_path.iterdir())  # nothing was written


def test_integer_options_at_their_bounds_are_accepted(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["route", "random", "--out", "r.geojson", "--length", "300", "--seed",
                 str(MAX_SEED)]) == 0
    assert main(["route", "random", "--out", "r0.geojson", "--length", "300", "--seed", "0"]) == 0
    capsys.readouterr()


@pytest.mark.parametrize("n", [0, -3, MAX_UAVS + 1, 10**9])
def test_team_planner_refuses_team_sizes_outside_its_range(n):
    with pytest.raises(ParameterError, match=r"number of UAVs must be in \[1, 100\]"):
        TeamPlanner(n)


@pytest.mark.parametrize("value", ["1e-300", "0", "-1", "5e-5", "1e9", "nan"])
def test_min_speed_tolerance_outside_its_range_is_a_usage_error(value, capsys, tmp_path,
                                                                monkeypatch):
    """Issue 16 item 6: `--tolerance 1e-300` looped for ever."""
    monkeypatch.chdir(tmp_path)
    code = main(["min-speed", "--route", "r.geojson", "--width", "200", "--footprint", "25",
                 "--gv-speed", "1", "--tolerance", value])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "argument --tolerance: tolerance must be a number" in err


# ------------------------------------------ empty or absurd problems are errors (items 3, 7, 8)
COVER = ["--width", "200", "--footprint", "25", "--gv-speed", "1", "--uav-speed", "10"]


def _pieces_file(path, pieces):
    import json

    path.write_text(json.dumps({
        "type": "Feature", "properties": {"aheadcover:pieces": pieces},
        "geometry": {"type": "LineString", "coordinates": [[0, 0], [1, 0]]}}))
    return path


def _exit2(capsys, argv, needle):
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, (code, err)
    assert err.count("\n") == 1 or ("warning" in err and err.rstrip().splitlines()[-1]
                                    .startswith("aheadcover: error")), err
    assert needle in err, err
    return err


def test_a_corridor_with_no_cells_is_an_error_not_a_perfect_result(capsys, tmp_path):
    route = tmp_path / "r.geojson"
    assert main(["route", "straight", "--length", "300", "--out", str(route)]) == 0
    _exit2(capsys, ["cover", "--route", str(route), *COVER, "--cell", "5000"], "nothing to cover")
    _exit2(capsys, ["min-speed", "--route", str(route), "--width", "200", "--footprint", "25",
                    "--gv-speed", "1", "--cell", "5000"], "nothing to cover")


def test_route_pieces_far_from_the_origin_are_refused(capsys, tmp_path):
    p = _pieces_file(tmp_path / "far.geojson", [[1e300, 0, 0, 0, 100.0]])
    _exit2(capsys, ["cover", "--route", str(p), *COVER], "must lie within 1e+07 m")


def test_booleans_are_not_coordinates(capsys, tmp_path):
    p = tmp_path / "b.geojson"
    p.write_text('{"type": "LineString", "coordinates": [[true, 0], [300, false]]}')
    _exit2(capsys, ["cover", "--route", str(p), *COVER], "must be numbers")
    q = _pieces_file(tmp_path / "bp.geojson", [[0, 0, 0, 0, True]])
    _exit2(capsys, ["cover", "--route", str(q), *COVER], "aheadcover:pieces")


def test_a_route_that_turns_too_much_is_refused_before_splitting(capsys, tmp_path):
    """Item 3: 2 km of curvature 1e4 1/m would split into ~2e8 raster pieces (GiB)."""
    p = _pieces_file(tmp_path / "curly.geojson", [[0, 0, 0, 1e4, 2000.0]])
    _exit2(capsys, ["cover", "--route", str(p), *COVER], "would be split into")


@pytest.mark.parametrize("argv", [
    ["route", "random", "--max-curvature", "1e6"],
    ["route", "straight", "--length", "1e12"],
    ["route", "arc", "--angle-deg", "1e9"],
])
def test_route_generators_refuse_absurd_shapes(argv, capsys, tmp_path):
    code = main([*argv, "--out", str(tmp_path / "r.geojson")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert not (tmp_path / "r.geojson").exists()


@pytest.mark.parametrize(("argv", "name"), [
    (["cover", "--route", "r.geojson", "--width", "1e308", "--footprint", "25",
      "--gv-speed", "1", "--uav-speed", "10"], "width"),
    (["cover", "--route", "r.geojson", *COVER, "--cell", "1e-300"], "cell"),
    (["animate", "--route", "r.geojson", *COVER, "--fps", "1e-300", "--out", "a.gif"], "fps"),
    (["selective", "graph", "--world", "w.geojson", "--step", "1e-9"], "step"),
    (["route", "straight", "--length", "1e12", "--out", "r.geojson"], "length"),
    (["bounds", "known", "--width", "1e300", "--footprint", "1e-300", "--gv-speed", "1"],
     "width"),
])
def test_number_options_beyond_their_physical_range_are_usage_errors(argv, name, capsys,
                                                                     tmp_path, monkeypatch):
    """Issue 16 item 8: these were internal errors (OverflowError, ZeroDivisionError)."""
    monkeypatch.chdir(tmp_path)
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert f"argument --{name}: {name} must be in [" in err


def test_every_default_lies_in_its_range():
    import argparse

    from aheadcover.cli import build_parser

    def walk(parser):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub in action.choices.values():
                    yield from walk(sub)
            elif callable(action.type) and action.default not in (None, argparse.SUPPRESS):
                yield parser.prog, action
    checked = 0
    for _prog, action in walk(build_parser()):
        if isinstance(action.default, int | float) and not isinstance(action.default, bool):
            action.type(str(action.default))  # raises if the default is out of range
            checked += 1
    assert checked > 40


@pytest.mark.parametrize("address", ["not a url", "tcp://", "tcp://host", "http://h:8786",
                                     "tcp://h:0", "tcp://h:70000", "tcp://a b:8786", ""])
def test_a_malformed_dask_scheduler_address_is_refused_before_connecting(address, capsys,
                                                                         tmp_path):
    """Issue 16 item 9: `--scheduler 'not a url'` waited 60 s, then a 10-line traceback."""
    code = main(["sweep", "min-speed-random", "--executor", "dask", "--scheduler", address,
                 "--trials", "2", "--store", str(tmp_path / "s.sqlite"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "Dask scheduler" in err or "scheduler address" in err


@pytest.mark.parametrize("address", ["tcp://10.0.0.5:8786", "tls://sched.example.org:8786",
                                     "127.0.0.1:8786", "tcp://[::1]:8786", "node-7:8786"])
def test_well_formed_scheduler_addresses_pass_the_check(address):
    from aheadcover.experiments.executors import check_scheduler_address

    check_scheduler_address(address)


@pytest.mark.parametrize("option", ["--plan-out", "--plot", "--mission-out"])
def test_an_empty_output_name_is_a_usage_error_not_no_output(option, capsys, tmp_path,
                                                            monkeypatch):
    """Smaller items of issue 16: `--plan-out ""` was silently ignored."""
    monkeypatch.chdir(tmp_path)
    code = main(["cover", "--route", "r.geojson", *COVER, option, ""])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert f"argument {option}: needs a file name" in err


def test_animate_refuses_a_suffix_it_cannot_write_before_any_work(capsys, tmp_path):
    route = tmp_path / "r.geojson"
    assert main(["route", "straight", "--length", "300", "--out", str(route)]) == 0
    capsys.readouterr()
    code = main(["animate", "--route", str(route), *COVER, "--out", str(tmp_path / "a.txt")])
    err = capsys.readouterr().err
    assert code == 2 and "cannot write an animation as .txt" in err
    assert not (tmp_path / "a.txt").exists()


def test_json_output_is_valid_unicode_for_a_file_name_that_is_not_utf8(capsys, tmp_path,
                                                                       monkeypatch):
    """Smaller items of issue 16: a non-UTF-8 output name put a lone surrogate into --json."""
    import json
    import os

    monkeypatch.chdir(tmp_path)
    name = os.fsdecode(b"route-\xff.geojson")  # how Python hands such a name over: '\udcff'
    assert main(["route", "straight", "--length", "300", "--out", name, "--json"]) == 0
    out = capsys.readouterr().out
    out.encode("utf-8")  # no lone surrogate: encodable
    data = json.loads(out)
    assert "\ufffd" in json.dumps(data, ensure_ascii=False) or "\\ufffd" in out
    assert os.path.exists(os.fsencode(name))  # the file itself keeps its real name


def test_reproduce_into_an_existing_file_is_a_usage_error(capsys, tmp_path):
    """Issue 16 item 8: `reproduce --out FILE` was a FileExistsError (internal error)."""
    f = tmp_path / "existing.txt"
    f.write_text("x")
    code = main(["reproduce", "table-3.2", "--out", str(f), "--cell", "20"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "is a file" in err
    assert f.read_text() == "x"


def test_help_states_the_range_of_number_options(capsys):
    """Issue 16: ranges "documented in --help" — every number option's line names its range."""
    from aheadcover.cli import build_parser
    from aheadcover.limits import OPTION_RANGES

    with pytest.raises(SystemExit):
        build_parser().parse_args(["cover", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    lo, hi = OPTION_RANGES["width"]
    assert f"corridor width w [m] [range {lo:g} to {hi:g}]" in text
    assert "[range 0.001 to 10000]" in text  # --cell
