"""Time windows and rewards (ch. 5.3.1), the OPTW graph (ch. 5.3.2) and its exports."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.kinematics.dubins import dubins_length_matrix, dubins_lengths, dubins_path
from aheadcover.optw.io import parse_optw
from aheadcover.selective.graph import SelectiveGraph, build_graph
from aheadcover.selective.pipeline import SelectiveParams, build_selective_graph
from aheadcover.selective.windows import line_windows, max_line_length_m, split_line

from ._worlds import footprint_covered, footprint_rectangles, small_world


def _independent_windows(res) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
    """R_i and T_i from shapely rectangles over all hidden cells."""
    h = res.hidden
    idx = h.hidden_index
    x, y = h.raster.x[idx], h.raster.y[idx]
    L = res.lines
    rects = footprint_rectangles(L.lines, L.angle_rad, res.params.footprint_m)
    import shapely

    R = np.empty(L.n_lines)
    T = np.empty(L.n_lines)
    for i, r in enumerate(rects):
        inside = shapely.intersects_xy(r.buffer(1e-6, join_style="mitre"), x, y)
        R[i] = inside.sum()
        T[i] = h.t_close_s[idx][inside].min()
    return R, T


def test_windows_rewards_follow_5_3_1(result60) -> None:  # type: ignore[no-untyped-def]
    L = result60.lines
    p = result60.params
    assert L.n_lines > 10
    R, T = _independent_windows(result60)
    np.testing.assert_array_equal(L.reward, R)
    np.testing.assert_allclose(L.close_min_s, T, atol=1e-9)
    np.testing.assert_allclose(L.close_s[:, 0], T - L.length_m / p.uav_speed_mps, atol=1e-9)
    np.testing.assert_allclose(L.open_s[:, 0], T - p.d_m / p.gv_speed_mps, atol=1e-9)
    assert np.all(L.open_s < L.close_s)  # o_i < c_i for every line
    np.testing.assert_allclose(L.service_s, L.length_m / p.uav_speed_mps)


def test_long_lines_are_split_so_that_o_is_below_c(small_env) -> None:  # type: ignore[no-untyped-def]
    # d·V_uav/V_gv = 40 m: most lines are too long and must be split
    res = build_selective_graph(small_env, SelectiveParams(d_m=40.0, uav_speed_mps=1.0,
                                                           cell_m=5.0, step_m=10.0))
    L = res.lines
    assert L.n_split > 0
    assert np.all(L.length_m < max_line_length_m(40.0, 1.0, 1.0))
    assert np.all(L.open_s < L.close_s)
    # the pieces still cover every hidden cell
    h = res.hidden
    idx = h.hidden_index
    assert footprint_covered(L.lines, L.angle_rad, 25.0, h.raster.x[idx], h.raster.y[idx]).all()


def test_split_line_pieces_abut() -> None:
    pieces = split_line(np.array([0.0, 0.0]), np.array([175.0, 0.0]), 0.0, 25.0, 4)
    # coverage [-12.5, 187.5] cut in 4 parts of 50 m -> lines of 25 m
    np.testing.assert_allclose(pieces[:, :, 0], [[0, 25], [50, 75], [100, 125], [150, 175]])
    np.testing.assert_allclose(pieces[:, :, 1], 0.0)


def test_directed_windows_are_exact_per_direction(small_env) -> None:  # type: ignore[no-untyped-def]
    res = build_selective_graph(small_env, SelectiveParams(d_m=150.0, step_m=10.0,
                                                           windows="directed"))
    L, h = res.lines, res.hidden
    f, v = 25.0, 5.0
    assert np.all(L.open_s < L.close_s)
    for i in range(L.n_lines):
        cells = L.line_cells(i)
        u = np.array([math.cos(L.angle_rad[i]), math.sin(L.angle_rad[i])])
        for k, (p0, p1) in enumerate(((L.start_m[i], L.end_m[i]), (L.end_m[i], L.start_m[i]))):
            ln = L.length_m[i]
            du = (p1 - p0) / ln if ln > 0 else u
            x = (h.raster.x[cells] - p0[0]) * du[0] + (h.raster.y[cells] - p0[1]) * du[1]
            first = np.clip(x - f / 2, 0, ln) / v
            last = np.clip(x + f / 2, 0, ln) / v

            tc, to = h.t_close_s[cells], h.t_open_s[cells]

            def ok(u0: float, first=first, last=last, tc=tc, to=to) -> bool:  # type: ignore[no-untyped-def]
                return bool(np.all((u0 + first <= tc + 1e-9) & (u0 + last >= to - 1e-9)))
            assert ok(L.open_s[i, k]) and ok(L.close_s[i, k])
            assert ok(0.5 * (L.open_s[i, k] + L.close_s[i, k]))
            assert not ok(L.open_s[i, k] - 1e-3) and not ok(L.close_s[i, k] + 1e-3)


def _edges_brute(g: SelectiveGraph) -> np.ndarray:
    n = g.n_vertices
    out = np.zeros((n, n), dtype=bool)
    for a in range(n - 1):            # nothing leaves the finish
        for b in range(1, n):          # nothing enters the start
            if a == b or (g.pair[a] >= 0 and g.pair[a] == g.pair[b]):
                continue
            oa = 0.0 if a == 0 else g.open_s[a]
            sa = 0.0 if a == 0 else g.service_s[a]
            cb = g.t_max_s if b == n - 1 else g.close_s[b]
            out[a, b] = oa + sa + g.travel_s[a, b] <= cb
    return out


def test_graph_edges_are_exactly_the_admissible_ones(result60) -> None:  # type: ignore[no-untyped-def]
    g = result60.graph
    L = result60.lines
    assert g.n_vertices == 2 * L.n_lines + 2
    np.testing.assert_array_equal(g.edges, _edges_brute(g))
    # structure: v_{2i-1} forward and v_{2i} backward along line i, travel end -> start
    for i in range(L.n_lines):
        a, b = 2 * i + 1, 2 * i + 2
        np.testing.assert_allclose(g.entry_m[a], L.start_m[i])
        np.testing.assert_allclose(g.entry_m[b], L.end_m[i])
        assert g.pair[a] == g.pair[b] == i
    ex, en = g.exit_m, g.entry_m
    d = np.hypot(ex[:, None, 0] - en[None, :, 0], ex[:, None, 1] - en[None, :, 1])
    np.fill_diagonal(d, 0.0)
    # the default travel is Dubins (§2.2): never shorter than straight, straight from the start
    # and into the finish (no heading there); travel='straight' is the straight distance
    assert g.travel_model == "dubins"
    assert np.all(g.travel_s >= d / 5.0 - 1e-9)
    np.testing.assert_allclose(g.travel_s[0], d[0] / 5.0)
    np.testing.assert_allclose(g.travel_s[:, -1], d[:, -1] / 5.0)
    straight = build_graph(L, result60.env.start_m, result60.env.finish_m, g.t_max_s, 5.0,
                           travel="straight")
    np.testing.assert_allclose(straight.travel_s, d / 5.0)
    np.testing.assert_array_equal(straight.edges, _edges_brute(straight))
    assert g.t_max_s == pytest.approx(result60.env.route.length_m / 1.0)


def test_dubins_graph_edges_and_travel(small_env) -> None:  # type: ignore[no-untyped-def]
    base = build_selective_graph(small_env, SelectiveParams(d_m=150.0, step_m=10.0,
                                                            travel="straight"))
    dub = build_graph(base.lines, small_env.start_m, small_env.finish_m, base.graph.t_max_s,
                      5.0, travel="dubins", turn_radius_m=1.0)
    assert np.all(dub.travel_s >= base.graph.travel_s - 1e-9)
    np.testing.assert_array_equal(dub.edges, _edges_brute(dub))
    assert dub.n_edges <= base.graph.n_edges


def test_dubins_lengths_known_cases() -> None:
    r = 10.0
    assert dubins_lengths([0, 0, 0], [50, 0, 0], r)[0] == pytest.approx(50.0)
    assert dubins_lengths([0, 0, 0], [0, 2 * r, math.pi], r)[0] == pytest.approx(math.pi * r)
    # asymmetric: straight ahead vs behind
    m = dubins_length_matrix([[0, 0, 0], [-20, 0, 0]], [[-20, 0, 0], [0, 0, 0]], r)
    assert m[0, 0] > 20.0 + 2 * math.pi * r - 1e-6 and m[1, 1] == pytest.approx(20.0)
    pts = dubins_path([0, 0, 0], [30, 30, math.pi / 2], r, step_m=0.05)
    poly = float(np.hypot(*np.diff(pts[:, :2], axis=0).T).sum())
    assert poly == pytest.approx(dubins_lengths([0, 0, 0], [30, 30, math.pi / 2], r)[0],
                                 rel=1e-3)


def test_graph_json_round_trip(result60, tmp_path) -> None:  # type: ignore[no-untyped-def]
    g = result60.graph
    p = tmp_path / "g.json"
    g.save_json(p)
    back = SelectiveGraph.load_json(p)
    for nm in ("open_s", "close_s", "service_s", "reward", "travel_s", "pair", "entry_m",
               "exit_m"):
        np.testing.assert_array_equal(getattr(back, nm), getattr(g, nm))
    np.testing.assert_array_equal(np.isnan(back.heading_rad), np.isnan(g.heading_rad))
    assert back.t_max_s == g.t_max_s and back.n_edges == g.n_edges
    json.loads(p.read_text())


@pytest.mark.parametrize("text, match", [
    ("[1, 2]", "not an aheadcover-selective-graph"),
    ('{"format": "aheadcover-selective-graph", "version": 9}', "unsupported"),
    ('{"format": "aheadcover-selective-graph", "version": 1, "open_s": [0, 0]}', "malformed"),
    ("{", "invalid JSON"),
])
def test_malformed_graph_json(tmp_path, text: str, match: str) -> None:  # type: ignore[no-untyped-def]
    p = tmp_path / "g.json"
    p.write_text(text)
    with pytest.raises(FileFormatError, match=match):
        SelectiveGraph.load_json(p)


def test_to_optw_instance_has_the_same_edges(result60) -> None:  # type: ignore[no-untyped-def]
    g = result60.graph
    inst = g.to_optw_instance()
    assert inst.n == g.n_vertices and inst.finish == (g.n_vertices - 1,)
    np.testing.assert_array_equal(inst.admissible_edges(), g.edges)
    np.testing.assert_array_equal(inst.pair, g.pair)
    assert inst.reward_total == pytest.approx(g.reward.sum())
    assert inst.t_max == pytest.approx(g.t_max_s)


def _point_graph() -> SelectiveGraph:
    """Zero-length lines, start = finish, straight travel: fits the Righini–Salani format."""
    pts = np.array([[100.0, 0.0], [0.0, 200.0], [300.0, 400.0]])
    n = len(pts)
    depot = np.array([0.0, 0.0])
    entry = np.vstack([depot, np.repeat(pts, 2, axis=0), depot])
    nv = 2 * n + 2
    o = np.concatenate([[0.0], np.repeat([10.0, 20.0, 30.0], 2), [0.0]])
    c = np.concatenate([[0.0], np.repeat([500.0, 600.0, 900.0], 2), [1000.0]])
    s = np.concatenate([[0.0], np.repeat([3.0, 4.0, 5.0], 2), [0.0]])
    R = np.concatenate([[0.0], np.repeat([7.0, 8.0, 9.0], 2), [0.0]])
    d = np.hypot(entry[:, None, 0] - entry[None, :, 0], entry[:, None, 1] - entry[None, :, 1])
    pair = np.concatenate([[-1], np.repeat(np.arange(n), 2), [-1]])
    return SelectiveGraph(open_s=o, close_s=c, service_s=s, reward=R, travel_s=d / 2.0,
                          pair=pair, entry_m=entry, exit_m=entry, heading_rad=np.zeros(nv),
                          t_max_s=1000.0, uav_speed_mps=2.0)


def test_righini_salani_export_round_trips_through_the_reader() -> None:
    g = _point_graph()
    assert g.righini_salani_fit() == []
    inst = parse_optw(g.to_righini_salani(), decimals=2, name="export")
    assert inst.n == g.n_lines + 2
    np.testing.assert_allclose(inst.open[1:-1], g.open_s[1:-1:2])
    np.testing.assert_allclose(inst.close[1:-1], g.close_s[1:-1:2])
    np.testing.assert_allclose(inst.service[1:-1], g.service_s[1:-1:2])
    np.testing.assert_allclose(inst.reward[1:-1], g.reward[1:-1:2])
    sel = np.concatenate([[0], np.arange(1, g.n_vertices - 1, 2), [g.n_vertices - 1]])
    np.testing.assert_allclose(inst.travel, g.travel_s[np.ix_(sel, sel)], atol=0.01)
    assert inst.t_max == pytest.approx(1000.0)


def test_righini_salani_refuses_a_graph_that_does_not_fit(result60) -> None:  # type: ignore[no-untyped-def]
    g = result60.graph
    why = g.righini_salani_fit()
    assert any("start and finish" in w for w in why)
    with pytest.raises(ParameterError, match="does not fit"):
        g.to_righini_salani()
    inst = parse_optw(g.to_righini_salani(approximate=True), decimals=2)
    assert inst.n == g.n_lines + 2


def test_empty_graph_when_nothing_is_hidden() -> None:
    from aheadcover.geometry.route import Route
    from aheadcover.selective.environment import Environment

    route = Route.straight(1000.0)
    env = Environment((-100, -200, 1100, 200), (), (0, 0), (1000, 0), route=route)
    res = build_selective_graph(env, SelectiveParams(step_m=50.0))
    assert res.hidden.n_hidden == 0 and res.graph.n_vertices == 2
    assert res.graph.edges[0, 1] and res.graph.n_edges == 1
    inst = res.graph.to_optw_instance()
    assert inst.n == 2
    assert line_windows(res.sweeps, res.hidden).n_lines == 0
    assert small_world().n_obstacles == 5


def test_load_instance_reads_every_optw_file_kind(tmp_path) -> None:
    """selective.graph.load_instance (what `optw solve FILE` reads): a benchmark text file, an
    OPTWInstance JSON, a selective graph JSON — the same instance each way."""
    from aheadcover.errors import ParameterError
    from aheadcover.selective.graph import load_instance

    g = _point_graph()
    ref = g.to_optw_instance()
    g.save_json(tmp_path / "graph.json")
    ref.save_json(tmp_path / "inst.json")
    (tmp_path / "pr99.txt").write_text(g.to_righini_salani())  # pr: Cordeau, 2 decimals
    for path in ("graph.json", "inst.json"):
        got = load_instance(tmp_path / path)
        assert got.n == ref.n and np.allclose(got.travel, ref.travel)
        assert np.allclose(got.reward, ref.reward) and np.allclose(got.close, ref.close)
    txt = load_instance(tmp_path / "pr99.txt")  # one vertex per line (points), 2 decimals
    assert txt.n == g.n_lines + 2 and txt.name == "pr99"
    assert load_instance(tmp_path / "pr99.txt", "righini-salani", decimals=1).n == txt.n
    with pytest.raises(ParameterError, match="not a valid OPTW file format"):
        load_instance(tmp_path / "pr99.txt", "xml")
