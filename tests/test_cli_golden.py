"""The README tour's JSON outputs are what they were recorded as (tests/data/golden/, written by
``tests/golden_cli.py record``): restructuring the code changes no behaviour unnoticed. A
deliberate change re-records the files in the same commit, where the diff shows it."""

from __future__ import annotations

import json

import pytest

from golden_cli import GOLDEN, TOUR, run_tour

#: Checked elsewhere against its recorded output, in a run the suite makes anyway (60 s):
#: tests/experiments/test_chapter3.py::test_reproduce_table_3_2_json_at_coarse_cells.
ELSEWHERE = ("reproduce-table-3.2",)


@pytest.fixture(scope="module")
def tour():
    return run_tour(skip=ELSEWHERE)


@pytest.mark.parametrize("name", [name for name, _ in TOUR if name not in ELSEWHERE])
def test_the_tour_output_is_the_recorded_one(tour, name):
    want = json.loads((GOLDEN / f"{name}.json").read_text())
    assert tour[name] == want
