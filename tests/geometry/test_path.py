import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from aheadcover.errors import RouteError
from aheadcover.geometry.path import ArcPath

pieces = st.lists(st.tuples(st.floats(1.0, 300.0), st.floats(-0.02, 0.02)), min_size=1,
                  max_size=6)


def _integrate(path: ArcPath, s_eval: np.ndarray) -> np.ndarray:
    """Independent reference: integrate x' = cos h, y' = sin h, h' = k piece by piece."""
    z = list(path.start_pose())
    out = np.empty((s_eval.size, 3))
    for i in range(path.n_pieces):
        a, b = path.s0[i], path.s0[i] + path.length[i]
        k = float(path.curvature[i])
        sel = (s_eval >= a) & ((s_eval < b) | (i == path.n_pieces - 1))
        sol = solve_ivp(lambda s, q, k=k: [np.cos(q[2]), np.sin(q[2]), k], (a, b), z,
                        t_eval=s_eval[sel] if sel.any() else None, rtol=1e-11, atol=1e-11,
                        dense_output=False)
        if sel.any():
            out[sel] = sol.y.T
        end = solve_ivp(lambda s, q, k=k: [np.cos(q[2]), np.sin(q[2]), k], (a, b), z,
                        rtol=1e-11, atol=1e-11)
        z = list(end.y[:, -1])
    return out


@settings(max_examples=10)
@given(pieces)
def test_closed_form_matches_ode(parts):
    lengths, curvs = zip(*parts, strict=True)
    path = ArcPath.from_lengths_curvatures(lengths, curvs, (3.0, -2.0, 0.7))
    s = np.linspace(0, path.total_length, 50)
    ref = _integrate(path, s)
    x, y, h = path.pose(s)
    assert np.max(np.hypot(x - ref[:, 0], y - ref[:, 1])) < 1e-5
    assert np.max(np.abs(h - ref[:, 2])) < 1e-7


@given(pieces, st.floats(0.05, 0.95), st.floats(0.0, 1.0))
def test_subpath_is_the_same_curve(parts, a, b):
    lengths, curvs = zip(*parts, strict=True)
    path = ArcPath.from_lengths_curvatures(lengths, curvs)
    L = path.total_length
    sa, sb = a * L * 0.5, a * L * 0.5 + max(1e-3, b * (L - a * L * 0.5))
    sb = min(sb, L)
    sub = path.subpath(sa, sb)
    assert sub.total_length == pytest.approx(sb - sa, rel=1e-12, abs=1e-9)
    s = np.linspace(0, sub.total_length, 17)
    assert np.allclose(sub.position(s), path.position(sa + s), atol=1e-8)


@given(pieces, st.floats(-50.0, 50.0))
def test_offset_is_parallel(parts, lat):
    lengths, curvs = zip(*parts, strict=True)
    path = ArcPath.from_lengths_curvatures(lengths, curvs)
    off = path.offset(lat)
    # every offset point is at distance |lat| from its base point along the normal
    s = np.linspace(0, path.total_length, 40)
    base = path.position(s)
    h = path.heading(s)
    n = np.stack([-np.sin(h), np.cos(h)], -1)
    # map s to the offset's arc length: ds_off = (1 - k lat) ds
    s_off = np.interp(s, np.concatenate([path.s0, [path.total_length]]),
                      np.concatenate([off.s0, [off.total_length]]))
    assert np.allclose(off.position(s_off), base + lat * n, atol=1e-7)


def test_offset_cusp_is_an_error():
    path = ArcPath.from_lengths_curvatures([10.0], [0.1])
    with pytest.raises(RouteError):
        path.offset(20.0)


@given(pieces)
def test_reversed_traces_the_same_points(parts):
    lengths, curvs = zip(*parts, strict=True)
    path = ArcPath.from_lengths_curvatures(lengths, curvs)
    rev = path.reversed()
    s = np.linspace(0, path.total_length, 25)
    assert np.allclose(rev.position(path.total_length - s), path.position(s), atol=1e-7)


def test_simplified_stays_within_tolerance():
    s = np.linspace(0, 2000, 2001)
    k = 1 / (1000 - 0.4 * s[:-1])
    fine = ArcPath.from_lengths_curvatures(np.diff(s), k)
    coarse = fine.simplified(0.002)
    assert coarse.n_pieces < fine.n_pieces / 10
    q = np.linspace(0, 2000, 4001)
    # drift is bounded by pieces × tol
    assert np.max(np.hypot(*(coarse.position(q) - fine.position(q)).T)) < coarse.n_pieces * 0.002
    assert coarse.total_length == pytest.approx(2000.0)
    assert coarse.end_pose()[2] == pytest.approx(fine.end_pose()[2], abs=1e-9)


@pytest.mark.parametrize("bad", [([0.0], [0.0]), ([np.nan], [0.0]), ([], [])])
def test_bad_pieces(bad):
    with pytest.raises(RouteError):
        ArcPath.from_lengths_curvatures(*bad)


@given(pieces, st.lists(st.floats(-50.0, 2000.0), min_size=0, max_size=40),
       st.sampled_from([(), (1,), (3, 2)]))
@settings(max_examples=60, deadline=None)
def test_fused_frame_is_bit_identical_to_pose(parts, s_list, shape):
    """ArcPath.frame (the planners' hot path) gives exactly what pose + cos/sin give, on any
    shape of query, at piece joins, at curvature 0 and beyond both ends."""
    lengths, curvs = zip(*parts, strict=True)
    path = ArcPath.from_lengths_curvatures(lengths, curvs, (3.0, -2.0, 0.7))
    joins = [*path.s0.tolist(), path.total_length]
    s = np.array((s_list + joins)[: int(np.prod(shape)) or 1] if shape else
                 (s_list + joins)[0], dtype=float)
    if shape:
        s = np.resize(s, shape)
    p, t, n = path.frame(s)
    x, y, h = path.pose(s)
    assert p.shape == t.shape == n.shape == (*np.shape(s), 2)
    np.testing.assert_array_equal(p, np.stack([x, y], -1))
    np.testing.assert_array_equal(t, np.stack([np.cos(h), np.sin(h)], -1))
    np.testing.assert_array_equal(n, np.stack([-np.sin(h), np.cos(h)], -1))
    big = np.linspace(-10.0, path.total_length + 10.0, 257)
    pb, _tb, _nb = path.frame(big)
    np.testing.assert_array_equal(pb, path.position(big))
