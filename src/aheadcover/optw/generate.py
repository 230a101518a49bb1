"""Random OPTW instances shaped like the sweep-line graphs of thesis section 5.3.

The ground vehicle drives a straight route from ``(0, 0)`` to ``(route_length_m, 0)`` at
``v_gv_mps``; the deadline runs ``d_m`` ahead of it. Each sweep line ``i`` (random centre in
the corridor of width ``w_m``, random heading and length) gets two directed vertices with
the window of 5.3.1: ``c_i = t_close - length/v_uav`` and ``o_i = t_close - d/v_gv`` where
``t_close = (x_min - d)/v_gv`` is the time the deadline reaches the line's first point.
The reward is the number of ``cell_m``-sized cells a pass covers (an integer); service and
travel times are Euclidean distance over ``v_uav_mps``. All times are rounded to 0.01 s so
that integer-time backends are exact.
"""

from __future__ import annotations

import numpy as np

from aheadcover.errors import ParameterError, check_positive
from aheadcover.optw.instance import OPTWInstance

__all__ = ["random_instance", "random_small_instance"]


def random_instance(n_lines: int, seed: int = 0, *, route_length_m: float = 3000.0,
                    w_m: float = 200.0, d_m: float = 300.0, v_gv_mps: float = 1.0,
                    v_uav_mps: float = 5.0, line_length_m: tuple[float, float] = (40.0, 200.0),
                    footprint_m: float = 25.0, cell_m: float = 5.0, n_finish: int = 1,
                    paired: bool = True) -> OPTWInstance:
    """A random thesis-like instance with ``2 * n_lines`` customers (``n_lines`` if not paired).

    Parameters
    ----------
    n_lines : int
        Number of sweep lines.
    seed : int
        Seed of the random generator (``numpy.random.default_rng``).
    route_length_m, w_m, d_m : float
        Route length, corridor width and deadline distance [m] (thesis 5.5: 3000, 200, 300).
    v_gv_mps, v_uav_mps : float
        Ground-vehicle and UAV speeds [m/s] (thesis 5.5: 1 and 5).
    line_length_m : (float, float)
        Range of sweep-line lengths [m]; lines are clipped so that ``o_i < c_i``.
    footprint_m, cell_m : float
        Footprint width ``f`` and cell size [m]; reward = ``ceil(length * f / cell^2)``.
    n_finish : int
        Number of finish locations along the route (5.3.4); the last is the route's end.
    paired : bool
        If True each line has two directed vertices (5.3.2), else one.
    """
    if n_lines < 0:
        raise ParameterError(f"n_lines must be >= 0, got {n_lines}")
    for name, val in (("route_length_m", route_length_m), ("w_m", w_m), ("d_m", d_m),
                      ("v_gv_mps", v_gv_mps), ("v_uav_mps", v_uav_mps)):
        check_positive(name, val)
    rng = np.random.default_rng(seed)
    max_len = min(line_length_m[1], 0.9 * d_m / v_gv_mps * v_uav_mps)
    lengths = rng.uniform(min(line_length_m[0], max_len), max_len, n_lines)
    x_lo = d_m + max_len * (0.5 + v_gv_mps / v_uav_mps)  # so that every c_i >= 0
    centre = np.column_stack([rng.uniform(x_lo, max(x_lo, route_length_m), n_lines),
                              rng.uniform(-w_m / 2, w_m / 2, n_lines)])
    heading = rng.uniform(0, np.pi, n_lines)
    half = 0.5 * lengths[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
    p, q = centre - half, centre + half
    t_close = (np.minimum(p[:, 0], q[:, 0]) - d_m) / v_gv_mps
    close = t_close - lengths / v_uav_mps
    open_ = np.maximum(0.0, t_close - d_m / v_gv_mps)
    reward = np.ceil(lengths * footprint_m / cell_m**2)
    if paired:
        starts = np.concatenate([p, q])
        ends = np.concatenate([q, p])
        rep = np.concatenate([np.arange(n_lines), np.arange(n_lines)])
        order = np.argsort(np.concatenate([2 * np.arange(n_lines), 2 * np.arange(n_lines) + 1]))
        starts, ends, rep = starts[order], ends[order], rep[order]
    else:
        starts, ends, rep = p, q, np.arange(n_lines)
    k = len(rep)
    finish_x = route_length_m * np.arange(1, n_finish + 1) / n_finish
    fin_pts = np.column_stack([finish_x, np.zeros(n_finish)])
    start_pts = np.vstack([[0.0, 0.0], starts, fin_pts])
    end_pts = np.vstack([[0.0, 0.0], ends, fin_pts])
    travel = np.linalg.norm(end_pts[:, None, :] - start_pts[None, :, :], axis=2) / v_uav_mps
    n = k + 1 + n_finish
    fin_idx = tuple(range(k + 1, n))
    o = np.concatenate([[0.0], open_[rep], np.zeros(n_finish)])
    c = np.concatenate([[0.0], close[rep], finish_x / v_gv_mps])
    s = np.concatenate([[0.0], lengths[rep] / v_uav_mps, np.zeros(n_finish)])
    r = np.concatenate([[0.0], reward[rep], np.zeros(n_finish)])
    pair = np.concatenate([[-1], rep, -np.ones(n_finish, dtype=int)])

    def q2(x: np.ndarray) -> np.ndarray:
        return np.round(x, 2)

    return OPTWInstance(open=q2(o), close=q2(c), service=q2(s), reward=r, travel=q2(travel),
                        pair=pair, finish=fin_idx, t_max=float(q2(c[-1])), start_time=0.0,
                        name=f"random-{n_lines}-{seed}")


def random_small_instance(n_customers: int, seed: int = 0, *, n_finish: int = 1,
                          pair_fraction: float = 0.5, horizon_s: float = 100.0,
                          asymmetric: bool = True, side_m: float = 30.0) -> OPTWInstance:
    """A small unstructured instance for brute-force checks.

    Random points in a ``side_m`` square (travel = distance, times a random factor in
    ``[1, 1.3)`` per ordered pair if ``asymmetric``), random windows inside
    ``[0, horizon_s]``, integer rewards 1–10, service 1–8 s, about ``pair_fraction`` of
    the customers grouped in pairs (two directions of one line), and ``n_finish``
    finishes with close times spread over the horizon. Times are rounded to 0.01 s.
    """
    rng = np.random.default_rng(seed)
    k = n_customers
    n = 1 + k + n_finish
    pts = rng.uniform(0.0, side_m, (n, 2))
    travel = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
    if asymmetric:
        travel = travel * rng.uniform(1.0, 1.3, (n, n))
    np.fill_diagonal(travel, 0.0)
    o = np.zeros(n)
    c = np.zeros(n)
    o[1:1 + k] = rng.uniform(0.0, 0.7 * horizon_s, k)
    c[1:1 + k] = np.minimum(o[1:1 + k] + rng.uniform(5.0, 0.5 * horizon_s, k), horizon_s)
    c[1 + k:] = horizon_s * np.arange(1, n_finish + 1) / n_finish
    if n_finish > 1:
        c[1 + k:-1] = np.maximum(c[1 + k:-1], 0.5 * horizon_s)
    s = np.zeros(n)
    s[1:1 + k] = rng.uniform(1.0, 8.0, k)
    r = np.zeros(n)
    r[1:1 + k] = rng.integers(1, 11, k)
    pair = -np.ones(n, dtype=np.int64)
    pair[1:1 + k] = np.arange(k)
    n_pairs = round(pair_fraction * k / 2)
    for p in range(n_pairs):
        pair[1 + 2 * p + 1] = pair[1 + 2 * p]
    return OPTWInstance(open=np.round(o, 2), close=np.round(c, 2), service=np.round(s, 2),
                        reward=r, travel=np.round(travel, 2), pair=pair,
                        finish=tuple(range(1 + k, n)), t_max=horizon_s, start_time=0.0,
                        name=f"small-{n_customers}-{seed}")
