"""Time windows and rewards of the sweep lines (thesis ch. 5.3.1).

For sweep line ``i`` let ``T_i`` be the earliest close time of the hidden cells its
footprint covers (the cells "within f/2" of the line: the rectangle swept by the
``f × f`` footprint, see :func:`aheadcover.selective.sweeps.footprint_covers`). Then

* ``c_i = T_i − |L_i| / V_uav``  — latest start: the whole line is flown by ``T_i``;
* ``o_i = T_i − d / V_gv``       — earliest start (the open time of that cell);
* ``R_i`` = number of hidden cells the footprint covers along the line;
* service time ``s_i = |L_i| / V_uav``.

``o_i < c_i`` holds iff ``|L_i| < d · V_uav / V_gv``. The thesis says the length of a line
"is limited" so that it holds; here longer lines are **split** into equal pieces whose
footprints abut (piece ``j`` covers its own ``1/m`` of the line's coverage extent
``|L| + f``), so no cell is lost and no reward is counted twice at the joints except on
the shared boundary. Lines that cover no hidden cell are dropped (no reward).

``mode='directed'`` (an option) computes exact windows per direction of flight instead:
with the line started at ``u``, the footprint first reaches a cell at along-line distance
``x`` after ``max(0, x − f/2) / V_uav`` and leaves it after ``min(|L|, x + f/2) / V_uav``;
a cell counts when it is inside the footprint at some time in ``[t_open, t_close]``, so
``C = min(t_close − first/V)`` and ``O = max(t_open − last/V)`` per direction. Lines with
``O >= C`` in a direction are halved until both directions are feasible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aheadcover.errors import check_choice, check_positive
from aheadcover.selective.hidden import HiddenCells
from aheadcover.selective.sweeps import SweepSet, footprint_covers

__all__ = ["WINDOW_MODES", "SweepLines", "line_windows", "max_line_length_m", "split_line"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Window definitions: the thesis's (5.3.1) or exact per direction of flight.
WINDOW_MODES = ("thesis", "directed")
#: Lines processed per vectorised block (bounds the lines × cells matrix).
_BLOCK = 64
#: Deepest halving of a line in ``'directed'`` mode.
_MAX_DEPTH = 12


def max_line_length_m(d_m: float, gv_speed_mps: float, uav_speed_mps: float) -> float:
    """Longest line with ``o_i < c_i`` under the thesis windows: ``d · V_uav / V_gv`` [m].

    Lines must be strictly shorter.

    Examples
    --------
    >>> max_line_length_m(300.0, 1.0, 5.0)
    1500.0
    """
    return float(d_m) * check_positive("uav_speed_mps", uav_speed_mps) / check_positive(
        "gv_speed_mps", gv_speed_mps)


def split_line(p0: FloatArray, p1: FloatArray, angle_rad: float, footprint_m: float,
               pieces: int) -> FloatArray:
    """Split a line into ``pieces`` lines whose footprint coverages abut.

    The coverage extent ``[−f/2, |L| + f/2]`` (along the line, from ``p0``) is cut into
    ``pieces`` equal parts; each part of length ``P`` becomes a line of length ``P − f``
    inset ``f/2`` from both of its ends (a zero-length line at its middle if ``P < f``).

    Returns
    -------
    (pieces, 2, 2) array [m]
    """
    f = float(footprint_m)
    u = np.array([math.cos(angle_rad), math.sin(angle_rad)])
    p0 = np.asarray(p0, dtype=float)
    ln = float(np.dot(np.asarray(p1, dtype=float) - p0, u))
    cov = abs(ln) + f
    sign = 1.0 if ln >= 0 else -1.0
    part = cov / pieces
    out = np.empty((pieces, 2, 2))
    for j in range(pieces):
        a = -0.5 * f + j * part
        b = a + part
        if part >= f:
            s0, s1 = a + 0.5 * f, b - 0.5 * f
        else:
            s0 = s1 = 0.5 * (a + b)
        out[j, 0] = p0 + sign * s0 * u
        out[j, 1] = p0 + sign * s1 * u
    return out


@dataclass(frozen=True, eq=False)
class SweepLines:
    """Sweep lines with their windows and rewards (one row per line).

    Attributes
    ----------
    start_m, end_m : (n, 2) arrays
        Line end points [m]; the *forward* direction is start → end.
    angle_rad : (n,) array
        Line direction [rad].
    length_m : (n,) array
        ``|L_i|`` [m].
    polygon : (n,) int array
        Index of the hidden polygon the line belongs to.
    parent : (n,) int array
        Index of the unsplit line (in :attr:`SweepSet.lines`).
    close_min_s : (n,) array
        ``T_i``, earliest close time of the covered hidden cells [s].
    open_s, close_s : (n, 2) arrays
        Window of the service start per direction (column 0 forward, 1 backward) [s].
    reward : (n,) int array
        ``R_i``, hidden cells covered.
    service_s : (n,) array
        ``|L_i| / V_uav`` [s].
    cells_indptr, cells : int arrays
        CSR lists of the raster indices each line covers.
    mode : {'thesis', 'directed'}
    n_split, n_dropped : int
        Lines split, and lines dropped (no hidden cell, or no feasible window).
    """

    start_m: FloatArray
    end_m: FloatArray
    angle_rad: FloatArray
    length_m: FloatArray
    polygon: IntArray
    parent: IntArray
    close_min_s: FloatArray
    open_s: FloatArray
    close_s: FloatArray
    reward: IntArray
    service_s: FloatArray
    cells_indptr: IntArray
    cells: IntArray
    mode: str
    n_split: int
    n_dropped: int

    @property
    def n_lines(self) -> int:
        """Number of sweep lines."""
        return int(self.length_m.size)

    def line_cells(self, i: int) -> IntArray:
        """Raster indices of the hidden cells line ``i`` covers."""
        return self.cells[self.cells_indptr[i]:self.cells_indptr[i + 1]]

    @property
    def lines(self) -> FloatArray:
        """``(n, 2, 2)`` start and end of each line [m]."""
        return np.stack([self.start_m, self.end_m], axis=1)


def _directed_windows(lines: FloatArray, angles: FloatArray, covers: NDArray[np.bool_],
                      hx: FloatArray, hy: FloatArray, t_close: FloatArray,
                      t_open: FloatArray, f: float, v_uav: float) -> tuple[FloatArray,
                                                                            FloatArray]:
    """Exact (O, C) per line and direction; ``(n, 2)`` each (-inf/inf where no cell)."""
    n = lines.shape[0]
    o_mat = np.full((n, 2), -np.inf)
    c_mat = np.full((n, 2), np.inf)
    d = lines[:, 1] - lines[:, 0]
    ln = np.hypot(d[:, 0], d[:, 1])
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    for i in range(n):
        cells = np.flatnonzero(covers[i])
        if cells.size == 0:
            continue
        x = (hx[cells] - lines[i, 0, 0]) * u[i, 0] + (hy[cells] - lines[i, 0, 1]) * u[i, 1]
        for k, xx in enumerate((x, ln[i] - x)):
            first = np.clip(xx - 0.5 * f, 0.0, ln[i]) / v_uav
            last = np.clip(xx + 0.5 * f, 0.0, ln[i]) / v_uav
            c_mat[i, k] = float(np.min(t_close[cells] - first))
            o_mat[i, k] = float(np.max(t_open[cells] - last))
    return o_mat, c_mat


def _split_each(lines: FloatArray, angles: FloatArray, polys: NDArray[np.int64],
                parents: NDArray[np.int64], pieces: NDArray[np.int64], f: float
                ) -> tuple[FloatArray, FloatArray, NDArray[np.int64], NDArray[np.int64]]:
    """Line ``i`` split into ``pieces[i]`` (:func:`split_line`), its attributes repeated."""
    segs: list[FloatArray] = []
    ang: list[float] = []
    poly: list[int] = []
    parent: list[int] = []
    for i in range(lines.shape[0]):
        parts = (split_line(lines[i, 0], lines[i, 1], angles[i], f, int(pieces[i]))
                 if pieces[i] > 1 else lines[i:i + 1])
        for part in parts:
            segs.append(part)
            ang.append(float(angles[i]))
            poly.append(int(polys[i]))
            parent.append(int(parents[i]))
    return (np.asarray(segs, dtype=float).reshape(-1, 2, 2), np.asarray(ang, dtype=float),
            np.asarray(poly, dtype=np.int64), np.asarray(parent, dtype=np.int64))


def line_windows(sweeps: SweepSet, hidden: HiddenCells, uav_speed_mps: float = 5.0, *,
                 mode: str = "thesis") -> SweepLines:
    """Windows, rewards and service times of every sweep line, splitting long lines.

    Parameters
    ----------
    sweeps : SweepSet
        Lines of the hidden polygons.
    hidden : HiddenCells
        The hidden cells with their open/close times (and ``d``, ``V_gv``).
    uav_speed_mps : float
        ``V_uav`` [m/s].
    mode : {'thesis', 'directed'}
        Window definition (module docstring).

    Returns
    -------
    SweepLines
    """
    check_choice("window mode", mode, WINDOW_MODES)
    v_uav = check_positive("uav_speed_mps", uav_speed_mps)
    f = sweeps.footprint_m
    d, v_gv = hidden.d_m, hidden.gv_speed_mps
    l_max = max_line_length_m(d, v_gv, v_uav)
    base = sweeps.lines
    base_ang = sweeps.line_angles_rad
    base_poly = sweeps.line_polygon
    hid = hidden.hidden_index
    hx, hy = hidden.raster.x[hid], hidden.raster.y[hid]
    tc_h, to_h = hidden.t_close_s[hid], hidden.t_open_s[hid]

    # 1. split lines that are too long for o < c (thesis rule; directed mode refines below)
    pieces = np.ones(base.shape[0], dtype=np.int64)
    if mode == "thesis":
        ln = np.hypot(*(base[:, 1] - base[:, 0]).T)
        long_ = ln >= l_max
        pieces[long_] = np.floor((ln[long_] + f) / (l_max + f)).astype(np.int64) + 1
    n_split = int(np.count_nonzero(pieces > 1))
    lines, angles, polys, parents = _split_each(
        base, np.asarray(base_ang, dtype=float), np.asarray(base_poly, dtype=np.int64),
        np.arange(base.shape[0], dtype=np.int64), pieces, f)

    def covers_of(L: FloatArray, A: FloatArray) -> NDArray[np.bool_]:
        if L.shape[0] == 0:
            return np.zeros((0, hid.size), dtype=bool)
        return np.concatenate([footprint_covers(L[a:a + _BLOCK], f, hx, hy, A[a:a + _BLOCK])
                               for a in range(0, L.shape[0], _BLOCK)], axis=0)

    cov = covers_of(lines, angles)
    if mode == "directed":
        # 2. halve every line whose directed window is empty, until none is (or _MAX_DEPTH)
        o_mat, c_mat = _directed_windows(lines, angles, cov, hx, hy, tc_h, to_h, f, v_uav)
        for _ in range(_MAX_DEPTH):
            has = cov.any(axis=1)
            bad = has & np.any(o_mat >= c_mat, axis=1)
            lens = np.hypot(*(lines[:, 1] - lines[:, 0]).T)
            bad &= lens > 0
            if not bad.any():
                break
            n_split += int(bad.sum())
            lines, angles, polys, parents = _split_each(lines, angles, polys, parents,
                                                        np.where(bad, 2, 1), f)
            cov = covers_of(lines, angles)
            o_mat, c_mat = _directed_windows(lines, angles, cov, hx, hy, tc_h, to_h, f, v_uav)
    reward = cov.sum(axis=1).astype(np.int64)
    length = np.hypot(*(lines[:, 1] - lines[:, 0]).T) if lines.shape[0] else np.empty(0)
    if lines.shape[0] and hid.size:
        tmin = np.min(np.where(cov, tc_h[None, :], np.inf), axis=1)
    else:
        tmin = np.full(lines.shape[0], np.inf)
    if mode == "thesis":
        o1 = tmin - d / v_gv
        c1 = tmin - length / v_uav
        o_mat = np.stack([o1, o1], axis=1)
        c_mat = np.stack([c1, c1], axis=1)
    with np.errstate(invalid="ignore"):
        keep = (reward > 0) & np.all(o_mat < c_mat, axis=1)
    n_dropped = int((~keep).sum())
    idx = np.flatnonzero(keep)
    cov_k = cov[idx]
    rows, cols = np.nonzero(cov_k)
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=idx.size))]) \
        .astype(np.int64)
    cells = hid[cols].astype(np.int64)
    out = SweepLines(start_m=lines[idx, 0].copy(), end_m=lines[idx, 1].copy(),
                     angle_rad=angles[idx], length_m=length[idx], polygon=polys[idx],
                     parent=parents[idx], close_min_s=tmin[idx],
                     open_s=o_mat[idx].copy(), close_s=c_mat[idx].copy(), reward=reward[idx],
                     service_s=length[idx] / v_uav,
                     cells_indptr=indptr, cells=cells, mode=mode, n_split=n_split,
                     n_dropped=n_dropped)
    for a in (out.start_m, out.end_m, out.angle_rad, out.length_m, out.polygon, out.parent,
              out.close_min_s, out.open_s, out.close_s, out.reward, out.service_s,
              out.cells_indptr, out.cells):
        a.setflags(write=False)
    return out
