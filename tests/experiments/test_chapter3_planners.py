"""Issue 3 reproductions: Table 3.1 layout and the planner comparison (coarse cells)."""

import pytest

from aheadcover.errors import ParameterError
from aheadcover.experiments.chapter3_planners import planner_comparison, table_3_1


def test_table_3_1_rows_and_trimmed_is_shorter(tmp_path):
    rows = table_3_1(tmp_path, cell_m=8.0, speeds_mps=(22.0, 30.0))
    assert [r["uav_speed_mps"] for r in rows] == [22.0, 30.0]
    assert (tmp_path / "table-3.1.csv").is_file()
    for r in rows:
        assert r["trimmed_uav_distance_m"] < r["conformal_uav_distance_m"]
        assert r["trimmed_flown_m"] <= r["trimmed_uav_distance_m"] + 1e-9
        assert r["thesis_conformal_distance_m"] is not None
    # more speed never loses coverage; at both speeds trimmed covers more than Conformal
    # (our r200 needs 31.5 m/s with Conformal, the thesis's route 29: not complete at 30)
    for name in ("conformal", "trimmed"):
        assert rows[1][f"{name}_coverage_fraction"] >= rows[0][f"{name}_coverage_fraction"]
    for r in rows:
        assert r["trimmed_coverage_fraction"] > r["conformal_coverage_fraction"]
        assert r["refined_uav_distance_m"] <= r["trimmed_uav_distance_m"] + 1e-9


def test_comparison_reports_ratios_to_the_lower_bound(tmp_path):
    rows = planner_comparison(tmp_path, cell_m=8.0, tolerance_mps=0.2, routes=("straight",),
                              full_coverage=False)
    r = rows[0]
    assert r["lower_bound_mps"] == pytest.approx(20.0)
    assert r["trimmed_min_uav_speed_mps"] <= r["conformal_min_uav_speed_mps"] + 0.2
    assert r["trimmed_ratio_to_lower_bound"] == pytest.approx(r["trimmed_min_uav_speed_mps"] / 20.0)
    # a finite route gets the start-up delay for free, so slightly below 1 is possible
    assert 0.9 < r["trimmed_ratio_to_lower_bound"] < 1.1
    assert r["refined_min_uav_speed_mps"] <= r["trimmed_min_uav_speed_mps"] + 0.2
    assert r["refined_distance_at_min_m"] > 0
    assert (tmp_path / "planner-comparison.csv").is_file()
    with pytest.raises(ParameterError):
        planner_comparison(routes=("straight",), planners=("nope",))


@pytest.mark.slow
def test_comparison_reports_the_speeds_for_every_cell(tmp_path):
    """With ``full_coverage``: the speed for 100 % of the cells, never below the 99.5 % one,
    and the cells never seen at 2w/f·v_gv (none for trimmed and refined on the straight)."""
    r = planner_comparison(tmp_path, cell_m=8.0, tolerance_mps=0.2, routes=("straight",))[0]
    for name in ("trimmed", "refined"):
        full = r[f"{name}_min_uav_speed_full_mps"]
        assert full is not None and full >= r[f"{name}_min_uav_speed_mps"] - 0.2
        assert r[f"{name}_cells_unseen"] == 0
