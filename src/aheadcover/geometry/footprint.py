"""When a square footprint flown along a line or an arc first contains a point.

The UAV carries a square ``f × f`` footprint centred on it, oriented along its
heading (``'heading'``, the default) or fixed north-up (``'north'``). For a piece
flown at speed ``v`` from ``τ = 0`` to ``τ = length/v`` the first contact time is
computed in closed form for every candidate point at once:

* lines, heading-aligned: the swept region is the rectangle ``(L + f) × f``;
* lines, north-up: the intersection of two linear intervals in ``τ``;
* arcs: containment is ``cos δ ∈ [a, b]`` and ``sin δ ∈ [c, d]`` for an angle
  ``δ`` that moves linearly in time, i.e. a union of at most 6 angle intervals;
  the first entry into any of them is the answer.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

ORIENTATIONS = ("heading", "north")

_TWO_PI = 2.0 * np.pi


def first_contact(
    px: FloatArray, py: FloatArray,
    x0: FloatArray, y0: FloatArray, h0: FloatArray, kappa: FloatArray, length: FloatArray,
    half: float, speed: float, orientation: str = "heading",
) -> FloatArray:
    """Time after the piece start [s] at which the footprint first contains each point.

    All arrays are per candidate (point, piece). ``half`` is ``f/2`` [m]. Returns
    NaN where the point is never inside the footprint during the piece.
    """
    out = np.full(px.shape, np.nan)
    line = kappa == 0
    if np.any(line):
        out[line] = _line(px[line], py[line], x0[line], y0[line], h0[line], length[line],
                          half, speed, orientation)
    arc = ~line
    if np.any(arc):
        if orientation == "heading":  # split the fast common case (radius > f/2) from the rest
            wide = arc & (np.abs(kappa) * half <= 1.0)
            for sel in (wide, arc & ~wide):
                if np.any(sel):
                    out[sel] = _arc(px[sel], py[sel], x0[sel], y0[sel], h0[sel], kappa[sel],
                                    length[sel], half, speed, orientation)
            return out
        out[arc] = _arc(px[arc], py[arc], x0[arc], y0[arc], h0[arc], kappa[arc], length[arc],
                        half, speed, orientation)
    return out


def _line(px: FloatArray, py: FloatArray, x0: FloatArray, y0: FloatArray, h0: FloatArray,
          length: FloatArray, half: float, speed: float, orientation: str) -> FloatArray:
    c, s = np.cos(h0), np.sin(h0)
    dx, dy = px - x0, py - y0
    eps = 1e-9 * max(1.0, half)
    T = length / speed
    if orientation == "heading":
        a = dx * c + dy * s
        b = -dx * s + dy * c
        ok = (np.abs(b) <= half + eps) & (a >= -half - eps) & (a <= length + half + eps)
        tau = np.clip(a - half, 0.0, length) / speed
        return np.where(ok, tau, np.nan)
    lo = np.zeros_like(px)
    hi = T.copy()
    for d, comp in ((dx, c), (dy, s)):
        moving = np.abs(comp) > 1e-12
        vc = np.where(moving, comp * speed, 1.0)
        t1 = (d - half - eps) / vc
        t2 = (d + half + eps) / vc
        a = np.where(moving, np.minimum(t1, t2), np.where(np.abs(d) <= half + eps, -np.inf, np.inf))
        b = np.where(moving, np.maximum(t1, t2), np.where(np.abs(d) <= half + eps, np.inf, -np.inf))
        lo = np.maximum(lo, a)
        hi = np.minimum(hi, b)
    return np.where(lo <= hi, lo, np.nan)


def _angle_set(cos_lo: FloatArray, cos_hi: FloatArray, sin_lo: FloatArray, sin_hi: FloatArray
               ) -> tuple[FloatArray, FloatArray]:
    """Intervals ``(n, 6)`` lo/hi in ``[-π, π]`` where cos ∈ [cos_lo, cos_hi] and sin ∈ [sin_lo, sin_hi]."""
    c1 = np.clip(cos_lo, -1.0, 1.0)
    c2 = np.clip(cos_hi, -1.0, 1.0)
    s1 = np.clip(sin_lo, -1.0, 1.0)
    s2 = np.clip(sin_hi, -1.0, 1.0)
    c_ok = (cos_lo <= 1.0) & (cos_hi >= -1.0) & (c1 <= c2)
    s_ok = (sin_lo <= 1.0) & (sin_hi >= -1.0) & (s1 <= s2)
    a1, a2 = np.arccos(c2), np.arccos(c1)  # cos-set: [a1, a2] ∪ [-a2, -a1]
    b1, b2 = np.arcsin(s1), np.arcsin(s2)  # sin-set: [b1, b2] ∪ [π-b2, π-b1] (and -2π shift)
    cos_iv = ((a1, a2), (-a2, -a1))
    sin_iv = ((b1, b2), (np.pi - b2, np.pi - b1), (-np.pi - b2, -np.pi - b1))
    los, his = [], []
    for clo, chi in cos_iv:
        for slo, shi in sin_iv:
            lo = np.maximum(clo, slo)
            hi = np.minimum(chi, shi)
            ok = c_ok & s_ok & (lo <= hi)
            los.append(np.where(ok, lo, np.nan))
            his.append(np.where(ok, hi, np.nan))
    return np.stack(los, -1), np.stack(his, -1)


def _arc(px: FloatArray, py: FloatArray, x0: FloatArray, y0: FloatArray, h0: FloatArray,
         kappa: FloatArray, length: FloatArray, half: float, speed: float,
         orientation: str) -> FloatArray:
    sk = np.sign(kappa)
    r = 1.0 / np.abs(kappa)
    cx = x0 - np.sin(h0) / kappa
    cy = y0 + np.cos(h0) / kappa
    phi0 = np.arctan2(y0 - cy, x0 - cx)  # angle of the UAV about the centre
    vx, vy = px - cx, py - cy
    eps = 1e-9 * max(1.0, half)
    hh = half + eps
    omega = speed / r  # angular rate [rad/s]; the angle moves by sk*omega*τ
    T = length / speed
    if orientation == "heading" and np.all(r >= half):
        # common case (radius > f/2): cos δ > 0 inside the square, so the set is the two
        # intervals ±[δ_min, δ_max], δ_max = min(asin(f/2ρ), acos((r - f/2)/ρ)),
        # δ_min = acos(min(1, (r + f/2)/ρ)) (the outer corners)
        rho = np.hypot(vx, vy)
        psi = np.arctan2(vy, vx)
        inv = 1.0 / np.maximum(rho, 1e-12)
        c_lo = np.maximum((r - hh) * inv, -1.0)
        d_max = np.minimum(np.arcsin(np.minimum(1.0, hh * inv)), np.arccos(np.minimum(1.0, c_lo)))
        d_min = np.arccos(np.minimum(1.0, (r + hh) * inv))
        ok = (c_lo <= 1.0) & (d_min <= d_max)
        lo_phi = np.stack([psi - d_max, psi + d_min], -1)
        hi_phi = np.stack([psi - d_min, psi + d_max], -1)
        lo_phi[~ok] = np.nan
        hi_phi[~ok] = np.nan
    elif orientation == "heading":
        rho = np.hypot(vx, vy)
        psi = np.arctan2(vy, vx)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.where(rho > 0, 1.0 / rho, np.inf)
        # δ = ψ − φ: |ρ sin δ| <= f/2 and |ρ cos δ − r| <= f/2
        lo_d, hi_d = _angle_set((r - hh) * inv, (r + hh) * inv, -hh * inv, hh * inv)
        at_centre = rho <= 1e-12
        # a point at the centre is inside iff r <= f/2 (then always, whatever δ)
        full = at_centre & (r <= hh)
        lo_d = np.where(at_centre[:, None], np.where(full[:, None], -np.pi, np.nan), lo_d)
        hi_d = np.where(at_centre[:, None], np.where(full[:, None], np.pi, np.nan), hi_d)
        # φ-interval = ψ − [hi, lo]
        lo_phi = psi[:, None] - hi_d
        hi_phi = psi[:, None] - lo_d
    else:
        # |cx + r cos φ − px| <= f/2 and |cy + r sin φ − py| <= f/2
        lo_phi, hi_phi = _angle_set((vx - hh) / r, (vx + hh) / r, (vy - hh) / r, (vy + hh) / r)
    width = hi_phi - lo_phi
    p0 = phi0[:, None]
    inside = np.mod(p0 - lo_phi, _TWO_PI) <= width
    # distance (in the direction of motion) to the interval's entry edge
    fwd = np.where(sk[:, None] > 0, np.mod(lo_phi - p0, _TWO_PI), np.mod(p0 - hi_phi, _TWO_PI))
    tau = np.where(inside, 0.0, fwd / omega[:, None])
    tau = np.where(np.isnan(lo_phi), np.inf, tau)
    best = tau.min(axis=1)
    return np.where(best <= T * (1 + 1e-12), best, np.nan)
