"""Compiled (numba) kernel of the simulator: scan each candidate polygon row by row and write
first-contact times straight into the cover array, with no candidate arrays in between.

The mathematics is that of :mod:`aheadcover.simulation.footprint` (the numpy reference
path), written per cell; ``tests/simulation/test_kernels.py`` checks the two agree cell by
cell. Numba is optional: :data:`AVAILABLE` is False when it cannot be imported, and the
simulator then uses the numpy path.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

try:  # pragma: no cover - exercised by whichever environment runs the tests
    import numba

    _jit: Any = numba.njit(cache=True, fastmath=False, nogil=True)
    AVAILABLE = True
except ImportError:  # pragma: no cover

    def _jit(fn: Any) -> Any:
        return fn

    AVAILABLE = False

TWO_PI = 2.0 * math.pi


@_jit
def _entry(lo: float, hi: float, phi0: float, sk: float, omega: float) -> float:
    """Time until the angle phi0 (moving with sign sk at rate omega) enters [lo, hi]."""
    width = hi - lo
    if (phi0 - lo) % TWO_PI <= width:
        return 0.0
    if sk > 0:
        return ((lo - phi0) % TWO_PI) / omega
    return ((phi0 - hi) % TWO_PI) / omega


@_jit
def _arc_general(vx: float, vy: float, r: float, hh: float, heading: bool, phi0: float,
                 sk: float, omega: float) -> float:
    """Six-interval solve: cos and sin of the relevant angle each bounded to an interval."""
    if heading:
        rho = math.hypot(vx, vy)
        psi = math.atan2(vy, vx)
        if rho <= 1e-12:
            return 0.0 if r <= hh else math.inf
        inv = 1.0 / rho
        clo, chi, slo, shi = (r - hh) * inv, (r + hh) * inv, -hh * inv, hh * inv
    else:
        psi = 0.0
        clo, chi, slo, shi = (vx - hh) / r, (vx + hh) / r, (vy - hh) / r, (vy + hh) / r
    if clo > 1.0 or chi < -1.0 or slo > 1.0 or shi < -1.0:
        return math.inf
    c1, c2 = max(clo, -1.0), min(chi, 1.0)
    s1, s2 = max(slo, -1.0), min(shi, 1.0)
    a1, a2 = math.acos(c2), math.acos(c1)
    b1, b2 = math.asin(s1), math.asin(s2)
    best = math.inf
    for ci in range(2):
        clow = a1 if ci == 0 else -a2
        chigh = a2 if ci == 0 else -a1
        for si in range(3):
            if si == 0:
                slow, shigh = b1, b2
            elif si == 1:
                slow, shigh = math.pi - b2, math.pi - b1
            else:
                slow, shigh = -math.pi - b2, -math.pi - b1
            lo = max(clow, slow)
            hi = min(chigh, shigh)
            if lo > hi:
                continue
            if heading:  # interval in δ = ψ - φ  ->  φ in [ψ - hi, ψ - lo]
                lo, hi = psi - hi, psi - lo
            t = _entry(lo, hi, phi0, sk, omega)
            if t < best:
                best = t
    return best


@_jit
def _contact(px: float, py: float, x0: float, y0: float, c: float, s: float, k: float,
             length: float, half: float, speed: float, heading: bool, cx: float, cy: float,
             phi0: float) -> float:
    """First contact time after the piece start [s]; inf if none (see footprint.first_contact).

    ``c, s`` are cos/sin of the start heading; ``cx, cy, phi0`` the centre and start angle of
    an arc (unused for lines) — per-piece constants hoisted out of the cell loop.
    """
    eps = 1e-9 * max(1.0, half)
    hh = half + eps
    dx = px - x0
    dy = py - y0
    if k == 0.0:
        if heading:
            a = dx * c + dy * s
            b = -dx * s + dy * c
            if abs(b) <= hh and a >= -hh and a <= length + hh:
                return min(max(a - half, 0.0), length) / speed
            return math.inf
        lo = 0.0
        hi = length / speed
        for comp, d in ((c, dx), (s, dy)):
            if abs(comp) > 1e-12:
                t1 = (d - hh) / (comp * speed)
                t2 = (d + hh) / (comp * speed)
                lo = max(lo, min(t1, t2))
                hi = min(hi, max(t1, t2))
            elif abs(d) > hh:
                return math.inf
        return lo if lo <= hi else math.inf
    r = 1.0 / abs(k)
    sk = 1.0 if k > 0 else -1.0
    vx = px - cx
    vy = py - cy
    omega = speed / r
    T = length / speed
    if heading and r >= half:
        rho = max(math.hypot(vx, vy), 1e-12)
        inv = 1.0 / rho
        c_lo = max((r - hh) * inv, -1.0)
        if c_lo > 1.0:
            return math.inf
        if (r + hh) * inv >= 1.0:
            d_min = 0.0
        else:
            d_min = math.acos((r + hh) * inv)
        d_max = min(math.asin(min(1.0, hh * inv)), math.acos(c_lo))
        if d_min > d_max:
            return math.inf
        psi = math.atan2(vy, vx)
        t = min(_entry(psi - d_max, psi - d_min, phi0, sk, omega),
                _entry(psi + d_min, psi + d_max, phi0, sk, omega))
    else:
        t = _arc_general(vx, vy, r, hh, heading, phi0, sk, omega)
    return t if t <= T * (1.0 + 1e-12) else math.inf


@_jit
def sweep_kernel(cover: NDArray[np.float64], lookup: NDArray[np.int32], cx: NDArray[np.float64],
                 cy: NDArray[np.float64], gx0: float, gy0: float, cell: float, nx: int, ny: int,
                 polys: NDArray[np.float64], owner: NDArray[np.intp],
                 x0: NDArray[np.float64], y0: NDArray[np.float64], h0: NDArray[np.float64],
                 kappa: NDArray[np.float64], length: NDArray[np.float64],
                 t_start: NDArray[np.float64], half: float, speed: float, heading: bool) -> int:
    """Scan every polygon; for each corridor cell inside, keep the earliest contact time.

    Returns the number of (cell, polygon) pairs tested.
    """
    tested = 0
    K = polys.shape[1]
    for p in range(polys.shape[0]):
        ymin = math.inf
        ymax = -math.inf
        for v in range(K):
            ymin = min(ymin, polys[p, v, 1])
            ymax = max(ymax, polys[p, v, 1])
        j0 = max(math.ceil((ymin - gy0) / cell - 0.5), 0)
        j1 = min(math.floor((ymax - gy0) / cell - 0.5), ny - 1)
        q = owner[p]
        c = math.cos(h0[q])
        s = math.sin(h0[q])
        kq = kappa[q]
        if kq != 0.0:
            ccx = x0[q] - s / kq
            ccy = y0[q] + c / kq
            phi0 = math.atan2(y0[q] - ccy, x0[q] - ccx)
        else:
            ccx = ccy = phi0 = 0.0
        for j in range(j0, j1 + 1):
            yc = gy0 + (j + 0.5) * cell
            xl = math.inf
            xr = -math.inf
            for v in range(K):
                ax, ay = polys[p, v, 0], polys[p, v, 1]
                w = v + 1 if v + 1 < K else 0
                bx, by = polys[p, w, 0], polys[p, w, 1]
                if (ay <= yc <= by) or (by <= yc <= ay):
                    if ay == by:
                        xl = min(xl, min(ax, bx))
                        xr = max(xr, max(ax, bx))
                    else:
                        x = ax + (yc - ay) * (bx - ax) / (by - ay)
                        xl = min(xl, x)
                        xr = max(xr, x)
            if xl > xr:
                continue
            i0 = max(math.ceil((xl - gx0) / cell - 0.5 - 1e-9), 0)
            i1 = min(math.floor((xr - gx0) / cell - 0.5 + 1e-9), nx - 1)
            base = j * nx
            if kq == 0.0 and heading:
                # a line with a heading-aligned footprint: along/across offsets are affine in i
                xc0 = gx0 + (i0 + 0.5) * cell - x0[q]
                dyr = yc - y0[q]
                a = xc0 * c + dyr * s
                b = -xc0 * s + dyr * c
                da = cell * c
                db = -cell * s
                ln = length[q]
                hh = half + 1e-9 * max(1.0, half)
                ts = t_start[q]
                for i in range(i0, i1 + 1):
                    idx = lookup[base + i]
                    if idx >= 0:
                        tested += 1
                        if abs(b) <= hh and a >= -hh and a <= ln + hh:
                            t = ts + min(max(a - half, 0.0), ln) / speed
                            if t < cover[idx]:
                                cover[idx] = t
                    a += da
                    b += db
                continue
            if kq != 0.0 and heading and 1.0 / abs(kq) >= half:
                # an arc (radius >= f/2), heading-aligned: δ = angle of the cell ahead of the
                # UAV about the centre; inside iff d_min <= |δ| <= d_max (see footprint._arc)
                r = 1.0 / abs(kq)
                sk = 1.0 if kq > 0 else -1.0
                hh = half + 1e-9 * max(1.0, half)
                u0x = (x0[q] - ccx) / r
                u0y = (y0[q] - ccy) / r
                omega = speed / r
                T = length[q] / speed
                ts = t_start[q]
                rmin2 = max(r - hh, 0.0) ** 2
                rmax2 = (r + hh) ** 2 + hh * hh
                vy = yc - ccy
                vx = gx0 + (i0 + 0.5) * cell - ccx
                for i in range(i0, i1 + 1):
                    idx = lookup[base + i]
                    if idx >= 0 and cover[idx] > ts:  # else nothing this piece does can help
                        tested += 1
                        rho2 = vx * vx + vy * vy
                        if rho2 >= rmin2 and rho2 <= rmax2 and rho2 > 0.0:
                            # angles as unit vectors: no asin/acos, one atan2 at most
                            rho = math.sqrt(rho2)
                            xs = min(1.0, hh / rho)  # sin of the sin-bound angle
                            yc_ = (r - hh) / rho  # cos of the cos-bound angle
                            if yc_ <= 0.0 or xs * xs + yc_ * yc_ <= 1.0:
                                smax, cmax = xs, math.sqrt(1.0 - xs * xs)
                            else:
                                cmax = min(1.0, yc_)
                                smax = math.sqrt(1.0 - cmax * cmax)
                            ro = (r + hh) / rho
                            if ro >= 1.0:
                                cmin, smin = 1.0, 0.0
                            else:
                                cmin, smin = ro, math.sqrt(1.0 - ro * ro)
                            # d_min <= d_max  <=>  cos d_min >= cos d_max
                            if cmin >= cmax:
                                dot = u0x * vx + u0y * vy
                                crs = sk * (u0x * vy - u0y * vx)
                                cabs = dot / rho  # cos |Δ|
                                if cmax <= cabs <= cmin:
                                    tau = 0.0
                                elif crs > 0.0 and cabs < cmax:  # Δ > d_max: enter at d_max
                                    tau = math.atan2(crs * cmax - dot * smax,
                                                     dot * cmax + crs * smax) / omega
                                elif cabs > cmin:  # |Δ| < d_min: enter the lower one at -d_min
                                    tau = math.atan2(crs * cmin + dot * smin,
                                                     dot * cmin - crs * smin) / omega
                                else:  # Δ < -d_max: once round, to d_max
                                    ang = math.atan2(crs * cmax - dot * smax,
                                                     dot * cmax + crs * smax)
                                    tau = (ang + TWO_PI if ang < 0.0 else ang) / omega
                                if tau <= T * (1.0 + 1e-12):
                                    t = ts + tau
                                    if t < cover[idx]:
                                        cover[idx] = t
                    vx += cell
                continue
            for i in range(i0, i1 + 1):
                idx = lookup[base + i]
                if idx < 0 or cover[idx] <= t_start[q]:
                    continue
                tested += 1
                t = _contact(cx[idx], cy[idx], x0[q], y0[q], c, s, kq, length[q], half, speed,
                             heading, ccx, ccy, phi0)
                t += t_start[q]
                if t < cover[idx]:
                    cover[idx] = t
    return tested
