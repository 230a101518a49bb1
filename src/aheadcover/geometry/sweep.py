"""Regions swept along an :class:`ArcPath`, and exact point-in-sweep solves.

Two sweeps matter in this project:

* the **deadline sweep** of a route: the normal segment of half-width ``w/2`` at
  every route point; a point's sweep parameter is the first ``s`` whose normal
  segment contains it (thesis ch. 3.2, the corridor A and expiry time t_exp);
* the **footprint sweep** of a UAV segment (see :mod:`aheadcover.geometry.footprint`).

For scan conversion each (short) piece gets an enclosing polygon of 6 vertices;
the exact membership test is done per candidate point in closed form.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from aheadcover.geometry.path import ArcPath, advance

FloatArray = NDArray[np.float64]

#: Subdivision used for scan conversion: max turning per piece [rad] and max length [m].
RASTER_MAX_TURN_RAD = np.radians(5.0)


def sweep_polygons(path: ArcPath, half_width: float | FloatArray) -> FloatArray:
    """Enclosing polygons ``(n_pieces, 6, 2)`` of the band of half-width ``half_width``.

    ``half_width`` is a scalar or one value per piece.

    The band of a piece is the union of its normal segments of half-width
    ``half_width``. The polygon is ``[L0, L_mid, L1, R1, R_mid, R0]`` (L = left
    side). On a side that bulges away from the centre of curvature (the outer
    side, or a side beyond the centre when the curvature exceeds
    ``1/half_width``) the middle vertex is the intersection of the side's end
    tangents; on a side that bulges towards the centre, it is the chord midpoint.
    Either way the polygon contains the band. Pieces should turn by a few degrees
    at most (see :meth:`ArcPath.split_for_raster`); the construction is valid
    for turns below 180°.
    """
    hw = np.broadcast_to(np.asarray(half_width, dtype=float), path.length.shape)
    k = path.curvature
    h0 = path.heading0
    turn = k * path.length
    x1, y1, h1 = advance(path.x0, path.y0, h0, k, path.length)
    xm, ym, hm = advance(path.x0, path.y0, h0, k, 0.5 * path.length)
    p0 = np.stack([path.x0, path.y0], -1)
    p1 = np.stack([x1, y1], -1)
    n0 = np.stack([-np.sin(h0), np.cos(h0)], -1)
    n1 = np.stack([-np.sin(h1), np.cos(h1)], -1)
    nm = np.stack([-np.sin(hm), np.cos(hm)], -1)
    curved = k != 0
    with np.errstate(divide="ignore"):
        r = np.where(curved, 1.0 / np.where(curved, k, 1.0), 0.0)  # signed radius
    centre = np.stack([xm, ym], -1) + r[:, None] * nm  # centre of curvature (if curved)
    cos_half = np.cos(0.5 * turn)
    out = np.empty((path.n_pieces, 6, 2))
    for side, (ia, im, ib) in ((1.0, (0, 1, 2)), (-1.0, (5, 4, 3))):
        lat = side * hw
        a = p0 + lat[:, None] * n0
        b = p1 + lat[:, None] * n1
        factor = 1.0 - k * lat  # side radius / route radius (signed)
        bulge = curved & ((factor > 1.0) | (factor < 0.0))
        apex = np.where(bulge[:, None], centre + ((lat - r) / cos_half)[:, None] * nm,
                        0.5 * (a + b))
        out[:, ia], out[:, im], out[:, ib] = a, apex, b
    return out


def solve_deadline_sweep(
    px: FloatArray, py: FloatArray, path: ArcPath, piece: NDArray[np.int64],
    half_width: float, tol: float = 1e-9,
) -> tuple[FloatArray, FloatArray]:
    """Sweep parameter and lateral offset of points within given pieces.

    For each point ``(px[i], py[i])`` and piece ``piece[i]`` of ``path``, find the
    arc length ``s`` within the piece whose normal line passes through the point
    with lateral offset ``|l| <= half_width`` (left positive). If several exist
    (only possible beyond a centre of curvature, i.e. outside ℙ), the smallest.

    Returns
    -------
    s, lateral : arrays
        ``s`` is NaN where the point is not swept by that piece.
    """
    x0 = path.x0[piece]
    y0 = path.y0[piece]
    h0 = path.heading0[piece]
    k = path.curvature[piece]
    ln = path.length[piece]
    s0 = path.s0[piece]
    dx = px - x0
    dy = py - y0
    c, s = np.cos(h0), np.sin(h0)
    slack = tol * np.maximum(1.0, ln)
    hw = half_width * (1.0 + 1e-12) + tol
    out_s = np.full(px.shape, np.nan)
    out_l = np.full(px.shape, np.nan)

    line = k == 0
    if np.any(line):
        a = dx[line] * c[line] + dy[line] * s[line]
        lat = -dx[line] * s[line] + dy[line] * c[line]
        ok = (a >= -slack[line]) & (a <= ln[line] + slack[line]) & (np.abs(lat) <= hw)
        out_s[line] = np.where(ok, s0[line] + np.clip(a, 0, ln[line]), np.nan)
        out_l[line] = np.where(ok, lat, np.nan)

    arc = ~line
    if np.any(arc):
        ka = k[arc]
        r = 1.0 / np.abs(ka)
        sk = np.sign(ka)
        # centre of curvature: P0 + n0 / k
        cx = x0[arc] - s[arc] / ka
        cy = y0[arc] + c[arc] / ka
        vx = px[arc] - cx
        vy = py[arc] - cy
        rho = np.hypot(vx, vy)
        psi = np.arctan2(vy, vx)
        phi0 = np.arctan2(y0[arc] - cy, x0[arc] - cx)
        span = ln[arc] / r
        ang_tol = slack[arc] / r
        best_s = np.full(rho.shape, np.inf)
        best_l = np.full(rho.shape, np.nan)
        for branch_rho, shift in ((rho, 0.0), (-rho, np.pi)):
            d = np.mod(sk * (psi + shift - phi0) + ang_tol, 2 * np.pi) - ang_tol
            lat = sk * (r - branch_rho)
            ok = (d <= span + ang_tol) & (np.abs(lat) <= hw)
            sig = np.clip(d, 0.0, span) * r
            better = ok & (sig < best_s)
            best_s = np.where(better, sig, best_s)
            best_l = np.where(better, lat, best_l)
        found = np.isfinite(best_s)
        out_s[arc] = np.where(found, s0[arc] + best_s, np.nan)
        out_l[arc] = np.where(found, best_l, np.nan)
    return out_s, out_l
