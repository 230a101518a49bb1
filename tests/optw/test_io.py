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
