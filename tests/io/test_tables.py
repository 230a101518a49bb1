"""io.tables.write_rows_csv: every key in the header (first-seen order), list and dict cells as
JSON a reader can parse back — the one CSV writer of the library (issue 17)."""

import csv
import json

from aheadcover.io.tables import write_rows_csv


def test_rows_with_different_keys_and_json_cells(tmp_path):
    path = tmp_path / "t.csv"
    rows = [{"a": 1, "cuts": [10.0, 20.5]}, {"b": "x", "a": 2, "params": {"z": 1, "k": [1]}}]
    write_rows_csv(path, rows)
    got = list(csv.DictReader(path.open()))
    assert list(got[0]) == ["a", "cuts", "b", "params"]
    assert json.loads(got[0]["cuts"]) == [10.0, 20.5] and got[0]["b"] == ""
    assert got[1]["params"] == '{"k":[1],"z":1}' and got[1]["a"] == "2"


def test_json_cells_are_standard_json_with_numpy_numbers_as_numbers(tmp_path):
    import numpy as np

    path = tmp_path / "t.csv"
    write_rows_csv(path, [{"v": [np.int64(5), float("nan"), np.float32(0.5), float("inf")]}])
    cell = next(csv.DictReader(path.open()))["v"]
    assert cell == "[5,null,0.5,null]"
    assert json.loads(cell, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
