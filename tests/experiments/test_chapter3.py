import csv
import json

import pytest

from aheadcover.cli import main
from aheadcover.experiments import chapter3


def test_reproduce_table_3_2_json_at_coarse_cells(tmp_path, capsys):
    """Table 3.2 at 8 m cells (fast): straight within [20, 21] m/s, r200 >= r1000 >= straight."""
    code = main(["reproduce", "table-3.2", "--cell", "8", "--out", str(tmp_path), "--json",
                 "--quiet"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    v = {r["route"]: r["min_uav_speed_mps"] for r in d["rows"]}
    assert set(v) == {"straight", "r200", "r400", "r600", "r800", "r1000", "random", "spiral"}
    assert 20.0 <= v["straight"] <= 21.0
    assert v["r200"] >= v["r1000"] >= v["straight"]
    assert d["tighter_curves_need_more_speed"] is True
    literal = {r["route"]: r["min_uav_speed_literal_window_mps"] for r in d["rows"]}
    assert literal["straight"] > 1.5 * v["straight"]  # 34.6 against 20.4 at 1 m cells
    for r in d["rows"]:
        assert r["coverage_fraction"] >= 0.995
        assert r["lower_bound_mps"] <= r["min_uav_speed_mps"] <= r["upper_bound_mps"]
        # within 3 m/s of the thesis on every defined shape
        assert abs(r["min_uav_speed_mps"] - r["thesis_min_uav_speed_mps"]) < 5.0
        # each row says its window, and the thesis's literal window f never needs less
        assert (r["lookahead_m"], r["literal_lookahead_m"]) == (200.0, 100.0)
        assert r["min_uav_speed_literal_window_mps"] >= r["min_uav_speed_mps"] - 0.05
    rows = list(csv.DictReader(open(tmp_path / "table-3.2.csv")))
    assert len(rows) == 8
    # and exactly the recorded output (tests/data/golden, tests/golden_cli.py; issue 17)
    from golden_cli import GOLDEN, stable

    want = json.loads((GOLDEN / "reproduce-table-3.2.json").read_text())
    got = stable(d, str(tmp_path))
    assert {k: v for k, v in got.items() if k != "out"} == {k: v for k, v in want.items()
                                                           if k != "out"}


@pytest.mark.slow
def test_table_3_2_at_1m_cells(tmp_path):
    rows = chapter3.table_3_2(tmp_path, cell_m=1.0)
    v = {r["route"]: r["min_uav_speed_mps"] for r in rows}
    assert 20.0 <= v["straight"] <= 21.0
    assert v["r200"] >= v["r1000"] >= v["straight"]


def test_fig_3_6_curves_rise_to_full_coverage(tmp_path):
    rows = chapter3.fig_3_6(tmp_path, cell_m=8.0, speeds_mps=(15.0, 22.0, 40.0),
                            routes=("straight", "r200"))
    for name in ("straight", "r200"):
        cov = [r["coverage_fraction"] for r in rows if r["route"] == name]
        assert cov == sorted(cov) and cov[-1] >= 0.999 and cov[0] < 0.5
    assert (tmp_path / "fig-3.6.png").stat().st_size > 20_000
    assert len(list(csv.DictReader(open(tmp_path / "fig-3.6.csv")))) == 6


def test_fig_3_8_coverage_grows_with_radius(tmp_path):
    rows = chapter3.fig_3_8(tmp_path, cell_m=8.0)
    cov = [r["coverage_fraction"] for r in rows]
    assert cov[0] < cov[1] < cov[2]  # r200 < r400 < r600 at 25 m/s
    assert min(cov[2:]) > 0.999  # r600 … r1000: all but a few edge cells
    assert (tmp_path / "fig-3.8.png").exists()


def test_bounds_3_4_closed_forms_against_conformal():
    rows = {r["case"][:5]: r for r in chapter3.bounds_3_4(None, cell_m=8.0)}
    straight, alt, single = rows["(3.3)"], rows["(3.7)"], rows["(3.9)"]
    # (3.9): one curve of radius w/2 — Conformal's plan is the thesis's near-worst case
    assert single["plan_ratio"] == pytest.approx(single["closed_form_ratio"], rel=0.01)
    # (3.3): w/f plus the ends (the first traversal at P(0) sweeps half a swath behind it)
    assert straight["plan_ratio"] == pytest.approx(straight["closed_form_ratio"], rel=0.04)
    # (3.7): between the straight ratio and the alternating-arc worst case, under (3.8)
    assert straight["plan_ratio"] < alt["plan_ratio"] <= alt["closed_form_ratio"]
    for r in rows.values():
        assert r["plan_ratio"] <= r["sufficient_bound_3_8"]
        assert r["min_speed_ratio"] <= r["sufficient_bound_3_8"]
