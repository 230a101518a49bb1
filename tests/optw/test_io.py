"""Benchmark reader (Righini–Salani / Montemanni–Gambardella text format)."""

from __future__ import annotations

import math

import pytest

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.optw import solve
from aheadcover.optw.io import benchmark_record, distance_decimals, parse_optw, read_optw

from ._helpers import DATA


def test_pr01_fields(pr01):
    assert pr01.n == 48 + 2
    assert pr01.t_max == 1000.0
    assert pr01.finish == (49,)
    # vertex 1: "1 -29.730 64.136 2 12 4 1 15 354 509"
    assert (pr01.service[1], pr01.reward[1], pr01.open[1], pr01.close[1]) == (2, 12, 354, 509)
    # vertex 13 has a = 2 ignored values: "13 -76.672 99.341 2 9 2 2 5 10 368 528"
    assert (pr01.open[13], pr01.close[13]) == (368, 528)
    # travel = Euclidean distance truncated to two decimals (Cordeau)
    d = math.hypot(-29.730 - -10.442, 64.136 - 19.999)
    assert pr01.travel[0, 1] == math.floor(d * 100) / 100
    assert pr01.travel[0, 1] <= d < pr01.travel[0, 1] + 0.01
    assert pr01.travel[1, 49] == pr01.travel[1, 0]  # the finish is a copy of the depot


def test_c101_one_decimal(c101):
    assert c101.n == 102 and c101.t_max == 1236.0
    d = math.hypot(45 - 40, 68 - 50)
    assert c101.travel[0, 1] == math.floor(d * 10) / 10


def test_truncation_of_exact_distances():
    text = "1 1 1 1\n0 0\n0 0 0 0 0 0 0 0 100\n1 3 4 1 5 0 0 0 100\n"
    inst = parse_optw(text, decimals=1)
    assert inst.travel[0, 1] == 5.0  # not 4.9 from floating error


@pytest.mark.parametrize(("text", "match"), [
    ("", "expected a header"),
    ("1 2 3\n0 0\n0 0 0 0 0 0 0 0 1\n", "first line"),
    ("1 1 2 1\n0 0\n0 0 0 0 0 0 0 0 100\n1 3 4 1 5 0 0 0 100\n", "expected N \\+ 1"),
    ("1 1 1 1\n0 0\n0 0 0 0 0 0 0 0 100\n1 3 4 1 5 0 2 0 0 100\n", "expected 9 \\+ a"),
    ("1 1 1 1\n0 0\n0 0 0 0 0 0 0 0 100\n1 3 x 1 5 0 0 0 100\n", "non-numeric"),
    ("1 1 1 1\n0 0\n0 0 0 0 0 0 0 0 100\n7 3 4 1 5 0 0 0 100\n", "vertex id"),
    ("1 1 1 1\n0 0\n0 0 0 0 0 0 0 0 100\n1 3 4 1 5 0 0 90 10\n", "opens after it closes"),
    ("1 1 1 1\n0 0 0\n0 0 0 0 0 0 0 0 100\n1 3 4 1 5 0 0 0 100\n", "second line"),
])
def test_malformed_input_gives_one_line_file_format_error(text, match):
    with pytest.raises(FileFormatError, match=match) as info:
        parse_optw(text, decimals=2)
    assert "\n" not in str(info.value)


def test_decimals_from_name():
    assert distance_decimals("pr07.txt") == 2
    assert distance_decimals("c101.txt") == 1
    assert distance_decimals("rc204.txt") == 1
    with pytest.raises(ParameterError):
        distance_decimals("foo.txt")
    with pytest.raises(FileFormatError):
        read_optw(DATA / "missing.txt")


def test_benchmark_record_maps_depot(c101):
    sol = solve(c101, backend="heuristic", time_limit_s=1.0)
    rec = benchmark_record(c101, sol)
    assert rec["route"][0] == 0 and rec["route"][-1] == 0
    assert 101 not in rec["route"]
    assert len(rec["arrival_times"]) == len(rec["route"])
    assert rec["score"] == sol.reward and rec["status"] == "feasible"


def _grid_file(n: int = 8, seed: int = 5) -> str:
    """A small benchmark-format file with coordinates whose distances have many decimals."""
    import numpy as np

    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 50, (n + 1, 2)).round(2)
    rows = [f"1 {n} {n} 1", "0 0",
            f"0 {xy[0, 0]:.2f} {xy[0, 1]:.2f} 0 0 0 0 0 400"]
    for i in range(1, n + 1):
        rows.append(f"{i} {xy[i, 0]:.2f} {xy[i, 1]:.2f} 2 {1 + i % 5} 0 0 0 400")
    return "\n".join(rows) + "\n"


def test_the_distance_rule_of_a_name_or_of_what_is_given():
    from aheadcover.optw.io import distance_rule

    assert distance_rule("pr07.txt") == ("truncate", 2, "name")
    assert distance_rule("C101.TXT") == ("truncate", 1, "name")
    assert distance_rule("my-depot.txt") == ("none", None, "default")
    assert distance_rule("my-depot.txt", 3) == ("truncate", 3, "given")
    assert distance_rule("pr07.txt", rounding="round") == ("round", 2, "given")
    assert distance_rule("pr07.txt", rounding="none") == ("none", None, "given")
    assert distance_rule("x.txt", 0, "round") == ("round", 0, "given")
    for bad in ({"rounding": "round"}, {"decimals": 2, "rounding": "none"}, {"decimals": -1},
                {"decimals": 12}, {"rounding": "ceil"}):
        with pytest.raises(ParameterError) as info:
            distance_rule("x.txt", **bad)
        assert "\n" not in str(info.value)


@pytest.mark.parametrize(("rounding", "decimals"), [("truncate", 1), ("truncate", 2),
                                                    ("round", 1), ("round", 0), ("none", None)])
def test_travel_times_follow_the_rule(rounding, decimals):
    """Against the distances computed independently, pair by pair."""
    text = _grid_file()
    inst = parse_optw(text, decimals, "x.txt", rounding=rounding)
    body = [ln.split() for ln in text.splitlines()[2:]]
    xy = [(float(r[1]), float(r[2])) for r in body]
    for i in range(len(xy)):
        for j in range(len(xy)):
            d = math.dist(xy[i], xy[j])
            if rounding == "none":
                want = d
            elif rounding == "truncate":
                want = math.floor(d * 10**decimals + 1e-9) / 10**decimals
            else:
                want = round(d * 10**decimals) / 10**decimals
            assert inst.travel[i, j] == pytest.approx(want, abs=1e-12)


def test_optw_solve_reads_any_file_name_and_says_which_rule(tmp_path, capsys):
    """Issue 24 item 6: a benchmark file under another name is solved (exact distances by
    default, with a warning; --decimals as the sets have it), and --json says which rule."""
    import json
    import shutil

    from aheadcover.cli import main

    text = _grid_file(9, 11)
    (tmp_path / "pr99.txt").write_text(text)
    shutil.copy(tmp_path / "pr99.txt", tmp_path / "depot-north.txt")
    runs = {}
    for name, extra in (("pr99.txt", []), ("depot-north.txt", ["--decimals", "2"]),
                        ("depot-north.txt", [])):
        capsys.readouterr()
        code = main(["optw", "solve", str(tmp_path / name), "--backend", "dp",
                     "--time-limit", "20", "--json", *extra])
        out = capsys.readouterr()
        assert code == 0, out.err
        runs[(name, bool(extra))] = (json.loads(out.out), out.err)
    named, _ = runs[("pr99.txt", False)]
    given, _ = runs[("depot-north.txt", True)]
    exact, warned = runs[("depot-north.txt", False)]
    assert named["distances"] == {"rounding": "truncate", "decimals": 2, "source": "name"}
    assert given["distances"] == {"rounding": "truncate", "decimals": 2, "source": "given"}
    assert exact["distances"] == {"rounding": "none", "decimals": None, "source": "default"}
    assert named["status"] == given["status"] == "optimal"
    assert given["score"] == named["score"] and given["route"] == named["route"]
    assert "named as no benchmark set" in warned and warned.count("\n") == 1
    assert exact["score"] <= named["score"] + 1e-9  # exact travel is never shorter


def test_decimals_are_refused_for_a_json_instance(tmp_path, capsys):
    from aheadcover.cli import main
    from aheadcover.optw.generate import random_small_instance

    p = tmp_path / "i.json"
    random_small_instance(6, 1).save_json(p)
    assert main(["optw", "solve", str(p), "--decimals", "2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--decimals" in err
