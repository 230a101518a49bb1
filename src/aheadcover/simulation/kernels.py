"""Compiled (numba) kernel of the simulator: first-contact times straight into the cover array.

The kernel writes first-contact times straight into the cover array, row by row, with no
candidate arrays in between.

The mathematics is that of :mod:`aheadcover.geometry.footprint` (the numpy reference
path), written per cell; ``tests/simulation/test_kernels*.py`` check the two agree cell by
cell. Numba is optional: :data:`AVAILABLE` is False when it cannot be imported, and the
simulator then uses the numpy path.

Where the time goes (issue 2, BENCHMARKS.md): the common pieces — lines and arcs of radius
``>= f/2`` under a heading-aligned footprint — are scanned over their exact reach (a rectangle;
an annulus sector), not over the planner's enclosing polygons, and each row's corridor cells,
contiguous in the cover array, are solved by a branch-free loop that vectorises (an arc's
entry angle is one branch-free ``atan2``, :func:`_atan2`). Other pieces (north-up footprint,
arcs tighter than ``f/2``) keep the per-cell six-interval solve over their polygons.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aheadcover.geometry.path import ArcPath

try:  # pragma: no cover - exercised by whichever environment runs the tests
    import numba

    # error_model="numpy": no ZeroDivisionError checks, whose branches stop loops vectorising
    _jit: Any = numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy")
    _jit_inline: Any = numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy",
                                  inline="always")
    AVAILABLE = True
except ImportError:  # pragma: no cover

    def _jit(fn: Any) -> Any:
        return fn

    _jit_inline = _jit
    AVAILABLE = False

TWO_PI = 2.0 * math.pi
_PIO2 = 0.5 * math.pi
_PIO4 = 0.25 * math.pi
# atan on [-tan(pi/8), tan(pi/8)] as x + x·z·P(z)/Q(z), z = x², with the coefficients of
# Cephes' atan.c (relative error ~1e-16); _MOREBITS is the part of pi/4 a double drops
_P0, _P1, _P2, _P3, _P4 = (-8.750608600031904122785e-1, -1.615753718733365076637e1,
                           -7.500855792314704667340e1, -1.228866684490136173410e2,
                           -6.485021904942025371773e1)
_Q0, _Q1, _Q2, _Q3, _Q4 = (2.485846490142306297962e1, 1.650270098316988542046e2,
                           4.328810604912902668951e2, 4.853903996359136964868e2,
                           1.945506571482613964425e2)
_MOREBITS = 6.123233995736765886130e-17
#: Arcs solved as whole pieces process their cells in blocks of this many (the vector width
#: of the widest SIMD registers for float64), so the vectorised loop leaves no scalar remainder.
BLOCK = 8


def direct_pieces(curvature: NDArray[np.float64], half: float, heading: bool) -> NDArray[np.bool_]:
    """Pieces :func:`sweep_kernel` scans over their own exact reach, without polygons.

    Lines and arcs of radius ``>= f/2`` under a heading-aligned footprint; polygons are only
    needed for the other pieces.
    """
    k = np.asarray(curvature, dtype=float)
    if not heading:
        return np.zeros(k.shape, dtype=bool)
    out: NDArray[np.bool_] = (k == 0.0) | (np.abs(k) * half <= 1.0)
    return out


def polygons_for_kernel(path: ArcPath, half: float, heading: bool,
                        build: Callable[[ArcPath], tuple[NDArray[np.float64], NDArray[np.intp]]]
                        ) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Candidate polygons for the pieces that need them (not :func:`direct_pieces`).

    ``build`` makes ``(polys, owner)`` for a path (the simulator's
    ``footprint_candidate_polygons``); it is called on the sub-path of the pieces that need
    polygons, and the owners are mapped back to ``path``'s pieces. Returns contiguous
    ``(P, K, 2)`` polygons and their ``(P,)`` owners, ``P = 0`` when no piece needs one.
    """
    need = np.flatnonzero(~direct_pieces(path.curvature, half, heading))
    if need.size == 0:
        return np.zeros((0, 6, 2)), np.zeros(0, dtype=np.intp)
    sub = ArcPath(path.x0[need], path.y0[need], path.heading0[need], path.curvature[need],
                  path.length[need])
    polys, owner = build(sub)
    return np.ascontiguousarray(polys, dtype=float), need[owner].astype(np.intp)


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


@_jit_inline
def _atan2(y: float, x: float) -> float:
    """``math.atan2`` without branches (within a few ulp; ``_atan2(0, 0) = 0``).

    Range reduction to ``|u| <= tan(pi/8)`` by selects only, so a loop calling it vectorises;
    libm's atan2 is a call that does not.
    """
    ax = abs(x)
    ay = abs(y)
    mx = max(ax, ay)
    mn = min(ax, ay)
    big = mn > 0.66 * mx  # atan(a) = pi/4 + atan((a - 1)/(a + 1))
    num = mn - mx if big else mn
    den = mn + mx if big else mx
    den = den if den > 0.0 else 1.0
    u = num / den
    z = u * u
    p = (((_P0 * z + _P1) * z + _P2) * z + _P3) * z + _P4
    q = ((((z + _Q0) * z + _Q1) * z + _Q2) * z + _Q3) * z + _Q4
    a = u * (z * p / q) + u
    a = a + (_PIO4 + 0.5 * _MOREBITS) if big else a
    a = (_PIO2 - a) + _MOREBITS if ay > ax else a
    a = math.pi - a if x < 0.0 else a
    return -a if y < 0.0 else a


@_jit_inline
def _arc_tau(vx: float, vy: float, u0x: float, u0y: float, sk: float, r: float, hh: float,
             rmin2: float, rmax2: float, inv_omega: float, T: float) -> float:
    """Contact time after the piece start of the point ``(vx, vy)`` from the arc's centre.

    Heading-aligned square on an arc of radius ``r >= f/2``; ``u0`` is the unit vector from
    the centre to the UAV's start, ``sk`` the turn's sign, ``hh`` = f/2 (+ the tolerance),
    ``rmin2, rmax2`` the annulus the square sweeps, ``inv_omega`` = r/v, ``T`` the piece's
    duration. The point, at distance ρ, is inside iff ``d_min <= |Δ| <= d_max`` (Δ: its
    angle ahead of the UAV about the centre; see footprint._arc), and each bound is a linear
    test on ``(ρ cos Δ, ρ sin Δ)``: ``|ρ sin Δ| <= f/2`` (and ``cos Δ >= 0``) where the
    square's side bounds ``d_max``, ``ρ cos Δ >= r - f/2`` where its inner edge does,
    ``ρ cos Δ <= r + f/2`` for ``d_min`` (the outer corners) — exact to rounding at any
    radius, unlike squared cosines. The entry angle is a direction scaled by ρ, so a point
    costs one ``sqrt``, one branch-free atan2 and no other division. Returns inf when the
    point is never inside.
    """
    rho2 = vx * vx + vy * vy
    ok = (rho2 >= rmin2) & (rho2 <= rmax2) & (rho2 > 0.0)  # (then also d_min <= d_max)
    hh2 = hh * hh
    ri = r - hh
    ro = r + hh
    sin_bound = (ri <= 0.0) | (hh2 + ri * ri <= rho2)  # sin d_max = hh/ρ, else cos d_max = ri/ρ
    dot = u0x * vx + u0y * vy  # ρ cos Δ
    crs = sk * (u0x * vy - u0y * vx)  # ρ sin Δ
    ge_max = ((dot >= 0.0) & (abs(crs) <= hh)) if sin_bound else (dot >= ri)  # |Δ| <= d_max
    le_min = dot <= ro  # |Δ| >= d_min
    inside = ge_max & le_min
    ahead = (crs > 0.0) & (not ge_max)  # Δ > d_max: enters at d_max
    lower = (not le_min) & (not ahead)  # |Δ| < d_min: enters the lower interval at -d_min
    # else Δ < -d_max: enters at d_max once round. The entry angle e as ρ·(cos e, sin e) (a
    # direction; with ρ < hh on the side bound it is (0, hh), still the right direction)
    w = math.sqrt(max(rho2 - (ro * ro if lower else (hh2 if sin_bound else ri * ri)), 0.0))
    ce = ro if lower else (w if sin_bound else ri)
    se = w if lower else (hh if sin_bound else w)
    sg = 1.0 if lower else -1.0
    ang = _atan2(crs * ce + sg * dot * se, dot * ce - sg * crs * se)
    ang = ang + TWO_PI if (not lower) & (not ahead) & (ang < 0.0) else ang
    tau = 0.0 if inside else ang * inv_omega
    return tau if ok & (tau <= T * (1.0 + 1e-12)) else math.inf


@_jit_inline
def _corridor_run(lookup: NDArray[np.int32], base: int, i0: int, i1: int) -> tuple[int, int, bool]:
    """Trim columns ``i0..i1`` of a grid row to corridor cells; tell whether they are contiguous.

    Corridor cells are numbered in grid order, so the trimmed span is one slice of the cover
    array iff its end indices differ by its length.
    """
    while i0 <= i1 and lookup[base + i0] < 0:
        i0 += 1
    while i1 >= i0 and lookup[base + i1] < 0:
        i1 -= 1
    return i0, i1, i1 >= i0 and lookup[base + i1] - lookup[base + i0] == i1 - i0


@_jit_inline
def _line_row(cover: NDArray[np.float64], lookup: NDArray[np.int32], base: int, i0: int, i1: int,
              gx0: float, cell: float, dx0: float, dyr: float, c: float, s: float, ln: float,
              half: float, hh: float, inv_speed: float, ts: float) -> int:
    """Columns ``i0..i1`` of one grid row against a line, heading-aligned; returns cells tested.

    ``dx0`` is ``gx0 - x0``, ``dyr`` the row's ``y - y0``; along/across offsets are affine in
    the column, so the contiguous case is one vectorised loop.
    """
    i0, i1, contiguous = _corridor_run(lookup, base, i0, i1)
    if i0 > i1:
        return 0
    if contiguous:
        k0 = lookup[base + i0]
        seg = cover[k0:k0 + i1 - i0 + 1]
        first = i0 + 0.5
        for m in range(seg.size):
            dx = dx0 + (first + m) * cell
            a = dx * c + dyr * s
            b = -dx * s + dyr * c
            ok = (abs(b) <= hh) & (a >= -hh) & (a <= ln + hh)
            t = ts + min(max(a - half, 0.0), ln) * inv_speed
            seg[m] = min(seg[m], t if ok else math.inf)
        return seg.size
    tested = 0
    for i in range(i0, i1 + 1):
        idx = lookup[base + i]
        if idx >= 0:
            tested += 1
            dx = dx0 + (i + 0.5) * cell
            a = dx * c + dyr * s
            b = -dx * s + dyr * c
            if abs(b) <= hh and a >= -hh and a <= ln + hh:
                t = ts + min(max(a - half, 0.0), ln) * inv_speed
                if t < cover[idx]:
                    cover[idx] = t
    return tested


@_jit
def _line_piece(cover: NDArray[np.float64], lookup: NDArray[np.int32], gx0: float, gy0: float,
                cell: float, nx: int, ny: int, x0: float, y0: float, h0: float, ln: float,
                ts: float, half: float, speed: float) -> int:
    """All cells a line reaches (heading-aligned square): the rectangle ``(L + f) × f``.

    Each row's span is cut exactly from the rectangle's four sides (padded by a micrometre;
    the per-cell test decides). Returns the number of cells tested.
    """
    hh = half + 1e-9 * max(1.0, half)
    c = math.cos(h0)
    s = math.sin(h0)
    pad = 1e-6
    ylo = math.inf
    yhi = -math.inf
    for a in (-hh, ln + hh):
        for b in (-hh, hh):
            y = y0 + a * s + b * c
            ylo = min(ylo, y)
            yhi = max(yhi, y)
    j0 = max(math.ceil((ylo - pad - gy0) / cell - 0.5), 0)
    j1 = min(math.floor((yhi + pad - gy0) / cell - 0.5), ny - 1)
    xmin = gx0 - cell - x0  # the grid's extent in dx, to clamp unbounded sides
    xmax = gx0 + (nx + 1) * cell - x0
    inv_speed = 1.0 / speed
    inv_c = 1.0 / c if c != 0.0 else 0.0  # (reciprocals: no division per row)
    inv_s = 1.0 / s if s != 0.0 else 0.0
    tested = 0
    for j in range(j0, j1 + 1):
        dyr = gy0 + (j + 0.5) * cell - y0
        lo = xmin
        hi = xmax
        # along: -hh <= dx c + dyr s <= ln + hh
        if c != 0.0:
            e1 = (-hh - dyr * s) * inv_c
            e2 = (ln + hh - dyr * s) * inv_c
            lo = max(lo, min(e1, e2))
            hi = min(hi, max(e1, e2))
        elif dyr * s < -hh or dyr * s > ln + hh:
            continue
        # across: -hh <= dyr c - dx s <= hh
        if s != 0.0:
            e1 = (dyr * c - hh) * inv_s
            e2 = (dyr * c + hh) * inv_s
            lo = max(lo, min(e1, e2))
            hi = min(hi, max(e1, e2))
        elif abs(dyr * c) > hh:
            continue
        lo -= pad
        hi += pad
        if lo > hi:
            continue
        i0 = max(math.ceil((x0 + lo - gx0) / cell - 0.5), 0)
        i1 = min(math.floor((x0 + hi - gx0) / cell - 0.5), nx - 1)
        if i0 <= i1:
            tested += _line_row(cover, lookup, j * nx, i0, i1, gx0, cell, gx0 - x0, dyr, c, s, ln,
                                half, hh, inv_speed, ts)
    return tested


@_jit_inline
def _arc_row(cover: NDArray[np.float64], lookup: NDArray[np.int32], base: int, i0: int, i1: int,
             gx0: float, cell: float, ccx: float, vy: float, u0x: float, u0y: float, sk: float,
             r: float, hh: float, rmin2: float, rmax2: float, inv_omega: float, T: float,
             ts: float) -> int:
    """Columns ``i0..i1`` of one grid row against an arc (:func:`_arc_tau`); returns cells tested.

    Cells seen no later than the piece's start cannot gain and are trimmed off both ends
    (a min/max reduction, which vectorises, unlike a search loop); the rest is padded to
    whole blocks of :data:`BLOCK` cells from the same contiguous slice — solving extra
    corridor cells exactly changes nothing — so that the vector loop has no scalar remainder.
    """
    i0, i1, contiguous = _corridor_run(lookup, base, i0, i1)
    if i0 > i1:
        return 0
    if contiguous:
        k0 = lookup[base + i0]
        seg = cover[k0:k0 + i1 - i0 + 1]
        m0 = seg.size
        m1 = -1
        for m in range(seg.size):
            later = seg[m] > ts
            m0 = min(m0, m if later else seg.size)
            m1 = max(m1, m if later else -1)
        if m1 < m0:
            return 0
        extra = (m0 - m1 - 1) % BLOCK
        grow = min(extra, seg.size - 1 - m1)
        m1 += grow
        m0 = max(m0 - (extra - grow), 0)
        run = seg[m0:m1 + 1]
        first = i0 + m0 + 0.5
        for m in range(run.size):
            vx = gx0 + (first + m) * cell - ccx
            t = ts + _arc_tau(vx, vy, u0x, u0y, sk, r, hh, rmin2, rmax2, inv_omega, T)
            run[m] = min(run[m], t)
        return run.size
    tested = 0
    for i in range(i0, i1 + 1):
        idx = lookup[base + i]
        if idx >= 0 and cover[idx] > ts:
            tested += 1
            vx = gx0 + (i + 0.5) * cell - ccx
            t = ts + _arc_tau(vx, vy, u0x, u0y, sk, r, hh, rmin2, rmax2, inv_omega, T)
            if t < cover[idx]:
                cover[idx] = t
    return tested


@_jit
def _arc_piece(cover: NDArray[np.float64], lookup: NDArray[np.int32], gx0: float, gy0: float,
               cell: float, nx: int, ny: int, x0: float, y0: float, h0: float, kq: float,
               ln: float, ts: float, half: float, speed: float) -> int:
    """All cells an arc of radius ``>= f/2`` reaches (heading-aligned square); cells tested.

    The candidates are the annulus ``r - f/2 <= ρ <= sqrt((r + f/2)² + (f/2)²)`` about the
    centre within the angles the UAV sweeps, widened on both sides by the most a point of
    the square leads or trails it, ``atan2(f/2, r - f/2)`` (its inner corners). That sector
    is scanned in parts of at most 90°, each row's spans cut exactly from the two circles
    and the part's two sides (padded by 1e-7 relative; the per-cell test decides).
    """
    hh = half + 1e-9 * max(1.0, half)
    c = math.cos(h0)
    s = math.sin(h0)
    ccx = x0 - s / kq
    ccy = y0 + c / kq
    r = 1.0 / abs(kq)
    sk = 1.0 if kq > 0 else -1.0
    u0x = (x0 - ccx) / r
    u0y = (y0 - ccy) / r
    inv_omega = r / speed
    T = ln / speed
    rmin2 = max(r - hh, 0.0) ** 2
    rmax2 = (r + hh) ** 2 + hh * hh
    rho_in = math.sqrt(rmin2)
    rho_out = math.sqrt(rmax2)
    lead = math.atan2(hh, r - hh) + 1e-9
    theta = abs(kq) * ln
    span = min(theta + 2.0 * lead, TWO_PI)
    phi0 = math.atan2(u0y, u0x)
    a0 = phi0 - lead if sk > 0 else phi0 - theta - lead  # the sector [a0, a0 + span], anticlockwise
    n = max(1, math.ceil(span / _PIO2))
    step = span / n
    pad = 1e-7 * max(1.0, rho_out)
    xmin = gx0 - cell - ccx  # the grid's extent in vx, to clamp unbounded sides
    xmax = gx0 + (nx + 1) * cell - ccx
    tested = 0
    for w in range(n):
        a = a0 + w * step - 1e-9
        b = a0 + (w + 1) * step + 1e-9
        uax, uay = math.cos(a), math.sin(a)
        ubx, uby = math.cos(b), math.sin(b)
        cot_a = uax / uay if uay != 0.0 else 0.0  # the sides' x per unit y (no division per row)
        cot_b = ubx / uby if uby != 0.0 else 0.0
        ylo = min(rho_in * uay, rho_in * uby, rho_out * uay, rho_out * uby)
        yhi = max(rho_in * uay, rho_in * uby, rho_out * uay, rho_out * uby)
        if uax >= 0.0 and ubx <= 0.0:  # the part holds the outer circle's top ...
            yhi = rho_out
        if uax <= 0.0 and ubx >= 0.0:  # ... or its bottom
            ylo = -rho_out
        j0 = max(math.ceil((ccy + ylo - pad - gy0) / cell - 0.5), 0)
        j1 = min(math.floor((ccy + yhi + pad - gy0) / cell - 0.5), ny - 1)
        for j in range(j0, j1 + 1):
            vy = gy0 + (j + 0.5) * cell - ccy
            if abs(vy) > rho_out + pad:
                continue
            # the part's sides through the centre: cross(ua, v) >= 0 and cross(v, ub) >= 0
            lo = xmin
            hi = xmax
            if uay > 0.0:
                hi = min(hi, cot_a * vy)
            elif uay < 0.0:
                lo = max(lo, cot_a * vy)
            elif uax * vy < 0.0:
                continue
            if uby > 0.0:
                lo = max(lo, cot_b * vy)
            elif uby < 0.0:
                hi = min(hi, cot_b * vy)
            elif ubx * vy > 0.0:
                continue
            x2 = math.sqrt(max(rmax2 - vy * vy, 0.0)) + pad
            x1 = math.sqrt(rmin2 - vy * vy) - pad if vy * vy < rmin2 else 0.0
            base = j * nx
            for side in range(2):  # the ring's left and right spans (one span if x1 <= 0)
                if side == 0:
                    xl = -x2
                    xr = -x1 if x1 > 0.0 else x2
                elif x1 > 0.0:
                    xl = x1
                    xr = x2
                else:
                    break
                xl = max(xl, lo - pad)
                xr = min(xr, hi + pad)
                if xl > xr:
                    continue
                i0 = max(math.ceil((ccx + xl - gx0) / cell - 0.5), 0)
                i1 = min(math.floor((ccx + xr - gx0) / cell - 0.5), nx - 1)
                if i0 <= i1:
                    tested += _arc_row(cover, lookup, base, i0, i1, gx0, cell, ccx, vy, u0x, u0y,
                                       sk, r, hh, rmin2, rmax2, inv_omega, T, ts)
    return tested


@_jit
def sweep_kernel(cover: NDArray[np.float64], lookup: NDArray[np.int32], cx: NDArray[np.float64],
                 cy: NDArray[np.float64], gx0: float, gy0: float, cell: float, nx: int, ny: int,
                 polys: NDArray[np.float64], owner: NDArray[np.intp],
                 x0: NDArray[np.float64], y0: NDArray[np.float64], h0: NDArray[np.float64],
                 kappa: NDArray[np.float64], length: NDArray[np.float64],
                 t_start: NDArray[np.float64], half: float, speed: float, heading: bool) -> int:
    """Lower ``cover`` to each corridor cell's first contact time over all pieces of a plan.

    Pieces run in plan order (so that cells seen before a piece starts are skipped by it).
    The pieces of :func:`direct_pieces` are scanned over their exact reach and need no
    polygon (theirs, if given, are ignored); every other piece is scanned over its polygons
    ``polys[owner == q]`` with the per-cell solve. Returns the number of (cell, piece) pairs
    tested.
    """
    n = kappa.size
    P = polys.shape[0]
    K = polys.shape[1]
    # polygons grouped by piece (a counting sort)
    first = np.zeros(n + 1, np.intp)
    for p in range(P):
        first[owner[p] + 1] += 1
    for q in range(n):
        first[q + 1] += first[q]
    order = np.empty(P, np.intp)
    fill = first[:n].copy()
    for p in range(P):
        order[fill[owner[p]]] = p
        fill[owner[p]] += 1
    tested = 0
    for q in range(n):
        kq = kappa[q]
        ts = t_start[q]
        ln = length[q]
        if heading and kq == 0.0:
            tested += _line_piece(cover, lookup, gx0, gy0, cell, nx, ny, x0[q], y0[q], h0[q], ln,
                                  ts, half, speed)
            continue
        if heading and abs(kq) * half <= 1.0:
            tested += _arc_piece(cover, lookup, gx0, gy0, cell, nx, ny, x0[q], y0[q], h0[q], kq,
                                 ln, ts, half, speed)
            continue
        c = math.cos(h0[q])
        s = math.sin(h0[q])
        if kq != 0.0:
            ccx = x0[q] - s / kq
            ccy = y0[q] + c / kq
            phi0 = math.atan2(y0[q] - ccy, x0[q] - ccx)
        else:
            ccx = ccy = phi0 = 0.0
        for pp in range(first[q], first[q + 1]):
            p = order[pp]
            ymin = math.inf
            ymax = -math.inf
            for v in range(K):
                ymin = min(ymin, polys[p, v, 1])
                ymax = max(ymax, polys[p, v, 1])
            j0 = max(math.ceil((ymin - gy0) / cell - 0.5), 0)
            j1 = min(math.floor((ymax - gy0) / cell - 0.5), ny - 1)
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
                for i in range(i0, i1 + 1):
                    idx = lookup[base + i]
                    if idx < 0 or cover[idx] <= ts:
                        continue
                    tested += 1
                    t = _contact(cx[idx], cy[idx], x0[q], y0[q], c, s, kq, ln, half, speed,
                                 heading, ccx, ccy, phi0)
                    t += ts
                    if t < cover[idx]:
                        cover[idx] = t
    return tested
