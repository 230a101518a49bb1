"""Fit lines, arcs and clothoids to a polyline (``Route.from_polyline(method='segments')``).

A route arrives as points; what the vehicle drove is lines, circular arcs and the transitions
between them. :func:`fit_segments` recovers them where the points show them, and gives an
honest (least-squares, never differenced) curvature where they do not:

1. **Noise.** The position noise ``σ`` per axis is estimated from the points
   (:func:`estimate_noise`), floored at :data:`NOISE_FLOOR_M`.
2. **Unrolling.** The points are smoothed into a reference curve (by an amount chosen from
   ``σ``; not at all for clean points) and written as arc length ``s`` and ``y``, their lateral
   offset plus the integral of the reference's heading, so that ``y'' = κ`` to first order: a
   line is linear in ``s``, an arc quadratic, a clothoid cubic.
3. **Segmentation.** A penalised dynamic programme (BIC) splits ``y(s)`` into quadratic (arc)
   and cubic (clothoid) segments.
4. **Refinement.** The segments become a tangent-continuous chain of *elements* (line, arc,
   clothoid run: curvature linear between evenly spaced knots, emitted as short arcs) whose
   curvatures, lengths and start pose are fitted by Levenberg–Marquardt to the orthogonal
   distances of all the points (analytic Jacobian), so the integrated path cannot drift away
   from them. Long routes are fitted in overlapping windows of :data:`WINDOW_ELEMENTS`
   elements: time and memory grow linearly with the points.
5. **Model selection.** Wald tests simplify (clothoid to arc, arc to line, equal arcs merged,
   clothoid ends tied to their neighbours' curvature), tests on the residuals refine (a
   curvature jump, kink or linear change), runs of elements are tried as one clothoid run;
   every change is refitted and kept by the BIC. Elements the points cannot resolve go.

docs/planners.md, "Route fitting (issue 21 item 4)", records the choices and what they achieve.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import RouteError
from aheadcover.geometry.path import ArcPath, FloatArray, advance

IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

#: Smallest position noise the fit assumes [m]: below it, model differences are invisible
#: (coordinates logged to the millimetre, or exact samples of lines and arcs).
NOISE_FLOOR_M = 1e-3
#: Half-width of the local quadratic fit that the noise estimate compares the points with [m].
WANDER_M = 25.0
#: Heading noise of a node that the smoothing length aims at [rad].
HEADING_NOISE_RAD = 0.03
#: Shortest node (the resolution of the segmentation, refined by the least squares) [m].
MIN_NODE_M = 2.0
#: Most nodes (a longer route gets longer nodes) and most points of the smoothing grid.
MAX_NODES = 20_000
MAX_GRID = 400_000
#: Longest segment of the dynamic programme [nodes]; longer pieces are split, then merged.
#: Its cost matrices are computed DP_BLOCK ends at a time.
DP_WINDOW = 256
DP_BLOCK = 64
#: BIC penalty per parameter of a segment, times log(number of points), and the parameters
#: a segment counts: an arc's quadratic and break; a clothoid's cubic, break and a premium
#: (a clothoid must beat arcs clearly: the least squares can still make an arc a clothoid).
BIC_PER_PARAMETER = 1.0
DP_ARC_PARAMETERS = 3.0
DP_CLOTHOID_PARAMETERS = 8.0
#: Elements fitted together by the least squares (the first half of a window is kept).
WINDOW_ELEMENTS = 12
#: Largest curvature step between the arcs of an emitted clothoid [1/m] (1 % of 2/w for the
#: thesis corridor w = 400 m), and the longest such arc [m].
CLOTHOID_STEP_PER_M = 5e-5
CLOTHOID_ARC_M = 10.0
MAX_CLOTHOID_ARCS = 64
#: A curvature (difference) within this many standard deviations of zero is dropped.
WALD_Z = 3.0
#: Consecutive node headings turning more than this mean the points double back [rad].
REVERSAL_RAD = 0.75 * np.pi
#: Rounds of refinement and model selection, and Levenberg–Marquardt iterations per window.
MAX_ROUNDS = 8
MAX_ITERATIONS = 40
#: The iterations stop when a step gains less than this fraction of the cost, or less than
#: this much χ² (in units of the noise).
STOP_RELATIVE = 1e-4
STOP_CHI2 = 0.01
#: Most knots of a clothoid run.
MAX_KNOTS = 65
#: An element whose curvature is less certain than this (one standard deviation) [1/m] is
#: merged into a neighbour (a clothoid run loses knots): the points do not resolve it.
RESOLUTION_PER_M = 1e-3
#: Standard deviation of the prior on every curvature [1/m] (a radius of 20 m): it only
#: binds a curvature that no point constrains.
KAPPA_PRIOR_PER_M = 0.05
#: Standard deviation of the prior on every element length, relative and absolute [m],
#: about its value when a window's least squares starts: a break between nearly equal
#: curvatures (which the points do not place) stays where it was.
LENGTH_PRIOR = 0.1
LENGTH_PRIOR_M = 2.0
#: Curvatures closer than this are taken as equal [1/m] (a radius of 100 km): see _cleanup.
EQUAL_CURVATURE_PER_M = 1e-5
#: Curvature jump below which neighbouring elements may be tried as one clothoid run [1/m].
SMOOTH_JUMP_PER_M = 2e-3
#: Smallest χ² gain (in units of the noise) for which an element is split or made a clothoid.
SPLIT_CHI2 = 16.0

LINE, ARC, CLOTHOID = 0, 1, 2
KIND_NAMES = ("line", "arc", "clothoid")


@dataclass(frozen=True)
class Element:
    """One fitted element: a line, an arc or a clothoid.

    Attributes
    ----------
    kind : {'line', 'arc', 'clothoid'}
        The shape.
    s_start_m, length_m : float
        Where the element starts along the fitted route, and its length [m].
    curvature_start_per_m, curvature_end_per_m : float
        Signed curvature at its two ends [1/m] (equal for lines and arcs).
    """

    kind: str
    s_start_m: float
    length_m: float
    curvature_start_per_m: float
    curvature_end_per_m: float


@dataclass(frozen=True)
class SegmentFit:
    """The result of :func:`fit_segments`.

    Attributes
    ----------
    path : ArcPath
        The fitted tangent-continuous path (clothoids as runs of short arcs).
    elements : tuple of Element
        The lines, arcs and clothoids it is made of.
    noise_m : float
        Estimated position noise per axis [m] (before the floor :data:`NOISE_FLOOR_M`).
    rms_m : float
        Root mean square orthogonal distance of the points from the path [m].
    """

    path: ArcPath
    elements: tuple[Element, ...]
    noise_m: float
    rms_m: float


def estimate_noise(points: ArrayLike) -> float:
    """Position noise per axis [m] of a polyline, robust to its curvature and to corners.

    The larger of two robust estimates (0 for fewer than 5 points):

    * *white*: each interior point's signed offset from the chord of its two neighbours is
      ``κh²/2`` plus noise; the difference of consecutive offsets cancels the curvature and
      has variance ``5σ²`` for evenly spaced points with independent noise ``σ`` per axis;
      the estimate is the normalised median absolute deviation of those differences;
    * *wander*: the normalised median absolute lateral offset of the points from the curve
      smoothed by local quadratics over ±:data:`WANDER_M` (or four spacings), which also
      sees noise correlated over a few fixes, as a real GPS track's is.

    Corners and curvature jumps are outliers to both medians.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[0] < 5:
        return 0.0
    chord = p[2:] - p[:-2]
    norm = np.hypot(chord[:, 0], chord[:, 1])
    rel = p[1:-1] - p[:-2]
    with np.errstate(invalid="ignore", divide="ignore"):
        off = (chord[:, 0] * rel[:, 1] - chord[:, 1] * rel[:, 0]) / norm
    off = off[np.isfinite(off)]
    if off.size < 3:
        return 0.0
    diff = np.diff(off)
    white = 1.4826 * float(np.median(np.abs(diff - np.median(diff)))) / np.sqrt(5.0)
    keep = np.concatenate([[True], np.hypot(*np.diff(p, axis=0).T) > 1e-9])
    return max(white, _wander(p[keep]))


def _wander(p: FloatArray) -> float:
    """Robust spread [m] of the points about their curve smoothed over ±WANDER_M."""
    if p.shape[0] < 5:
        return 0.0
    u = _chord_length(p)
    spacing = float(np.median(np.diff(u)))
    curve, s_pts = _smoothed(p, u, max(WANDER_M, 4.0 * spacing))
    if curve is p:
        return 0.0
    s_c = _chord_length(curve)
    j = np.clip(np.searchsorted(s_c, s_pts, side="right") - 1, 0, s_c.size - 2)
    t = curve[j + 1] - curve[j]
    with np.errstate(invalid="ignore", divide="ignore"):
        lat = (t[:, 0] * (p[:, 1] - curve[j, 1]) - t[:, 1] * (p[:, 0] - curve[j, 0])) / np.hypot(
            t[:, 0], t[:, 1])
    lat = lat[np.isfinite(lat)]
    return 1.4826 * float(np.median(np.abs(lat - np.median(lat)))) if lat.size else 0.0


# ---------------------------------------------------------------------- 1-2: smoothing, nodes
def _chord_length(pts: FloatArray) -> FloatArray:
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])


def _smoothed(pts: FloatArray, u: FloatArray, half_m: float) -> tuple[FloatArray, FloatArray]:
    """The curve smoothed over ``±half_m`` of chord length, and each point's arc length on it.

    Returns ``(grid points (G, 2), s at each input point)``; the points themselves when
    ``half_m`` is below their spacing.
    """
    spacing = float(np.median(np.diff(u)))
    if half_m <= spacing:
        return pts, u
    from scipy.signal import savgol_filter

    total = float(u[-1])
    step = max(min(spacing, half_m / 4.0), total / MAX_GRID)
    n = max(2, int(np.ceil(total / step)) + 1)
    grid = np.linspace(0.0, total, n)
    xy = np.stack([np.interp(grid, u, pts[:, 0]), np.interp(grid, u, pts[:, 1])], axis=1)
    win = 2 * round(half_m / (total / (n - 1))) + 1
    if win >= 5 and n > win:
        xy = savgol_filter(xy, win, 2, axis=0, mode="interp")
    s_grid = _chord_length(xy)
    return xy, np.interp(u, grid, s_grid)


@dataclass(frozen=True)
class _Unrolled:
    """The points in the frame of a reference curve, unrolled so that curvature is ``y''``.

    ``s`` is arc length along the reference and ``y = e + D(s)`` with ``e`` the lateral offset
    from the reference and ``D(s) = ∫_0^s (θ_ref - θ_ref(0))``: to first order in the offset
    and heading difference, a path of curvature ``κ(s)`` has ``y'' = κ`` — a line is linear in
    ``s``, an arc quadratic, a clothoid cubic — whatever the reference.
    """

    s: FloatArray
    y: FloatArray
    heading0: float
    total: float


def _unroll(curve: FloatArray, node_m: float, pts: FloatArray, s_guess: FloatArray) -> _Unrolled:
    s_c = _chord_length(curve)
    total = float(s_c[-1])
    _check_reversal(curve, s_c, node_m)
    n = max(2, int(np.ceil(total / max(node_m / 4.0, total / MAX_GRID))) + 1)
    rs = np.linspace(0.0, total, n)
    ref = np.stack([np.interp(rs, s_c, curve[:, 0]), np.interp(rs, s_c, curve[:, 1])], axis=1)
    d = np.diff(ref, axis=0)
    head = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    psi = head - head[0]
    g = total / (n - 1)
    dref = np.concatenate([[0.0], np.cumsum(psi * g)])
    s = s_guess.copy()
    for _ in range(2):
        j = np.clip(np.floor(s / g).astype(np.intp), 0, n - 2)
        rel = pts - ref[j]
        c, sn = np.cos(head[j]), np.sin(head[j])
        along = c * rel[:, 0] + sn * rel[:, 1]
        s = rs[j] + along
    lateral = -sn * rel[:, 0] + c * rel[:, 1]
    return _Unrolled(s, lateral + dref[j] + psi[j] * along, float(head[0]), total)


def _check_reversal(curve: FloatArray, s_c: FloatArray, node_m: float) -> None:
    """Raise if consecutive chords ``node_m`` long turn by more than :data:`REVERSAL_RAD`."""
    total = float(s_c[-1])
    bounds = np.linspace(0.0, total, max(1, round(total / node_m)) + 1)
    bx = np.interp(bounds, s_c, curve[:, 0])
    by = np.interp(bounds, s_c, curve[:, 1])
    heading = np.arctan2(np.diff(by), np.diff(bx))
    turn = np.angle(np.exp(1j * np.diff(heading)))
    bad = np.flatnonzero(np.abs(turn) > REVERSAL_RAD)
    if bad.size:
        raise RouteError(f"the polyline oscillates or doubles back near s = {bounds[bad[0] + 1]:.1f} m "
                         "(a reversal or cusp); use cleaner points or method 'fillet'")


# ---------------------------------------------------------------------- 3: segmentation
def _poly_rss(mom: list[FloatArray], tmom: list[FloatArray], u: FloatArray, deg: int
              ) -> FloatArray:
    """Residual sum of squares of weighted polynomial fits of degree ``deg``, from moments.

    ``mom[k] = Σ w d^k``, ``tmom[k] = Σ w y d^k`` and ``u = Σ w y²``, elementwise over arrays;
    inf where the fit is not determined. Cholesky of the Hankel matrix, unrolled.
    """
    n = deg + 1
    low: list[list[FloatArray]] = [[np.zeros(1)] * n for _ in range(n)]
    z: list[FloatArray] = []
    ok = np.ones(np.shape(u), dtype=bool)
    with np.errstate(invalid="ignore", divide="ignore"):
        for i in range(n):
            for j in range(i + 1):
                v = mom[i + j] - sum((low[i][k] * low[j][k] for k in range(j)), np.zeros(1))
                if i == j:
                    ok &= v > 1e-12 * np.maximum(mom[2 * i], 1e-300)
                    low[i][i] = np.sqrt(np.where(ok, v, 1.0))
                else:
                    low[i][j] = v / low[j][j]
            z.append((tmom[i] - sum((low[i][k] * z[k] for k in range(i)), np.zeros(1))) / low[i][i])
        rss = u - sum((zi * zi for zi in z), np.zeros(1))
    return np.where(ok, np.maximum(rss, 0.0), np.inf)


def _block_costs(s: FloatArray, y: FloatArray, w: FloatArray, b0: int, b1: int, min_span: float
                 ) -> tuple[FloatArray, FloatArray, int]:
    """Weighted RSS of a quadratic (arc) and a cubic (clothoid) fit of y(s) over nodes a..b.

    For every end b in [b0, b1) and start a > b - DP_WINDOW spanning at least ``min_span``:
    ``(arc, clothoid, a0)`` indexed ``[b - b0, a - a0]`` (inf where not allowed).
    """
    a0 = max(0, b0 - DP_WINDOW + 1)
    scale = max(float(s[b1 - 1] - s[a0]), 1e-9)
    d = (s[a0:b1] - s[b0]) / scale
    trend = (y[b1 - 1] - y[a0]) / max(float(d[-1] - d[0]), 1e-12)
    t = y[a0:b1] - y[b0] - trend * d
    ww = w[a0:b1]
    pre = [np.concatenate([[0.0], np.cumsum(v)]) for v in
           [ww * d**k for k in range(7)] + [ww * t * d**k for k in range(4)] + [ww * t * t]]
    rows = np.arange(b0, b1) - a0 + 1  # prefix index just past each end b
    cols = np.arange(b1 - a0)  # prefix index of each start a
    sums = [p[rows][:, None] - p[cols][None, :] for p in pre]
    n_nodes = rows[:, None] - cols[None, :]
    span = s[b0:b1][:, None] - s[a0:b1][None, :]
    allowed = (n_nodes >= 1) & (n_nodes <= DP_WINDOW) & (span >= min_span)
    arc = _poly_rss(sums[:7], sums[7:11], sums[11], 2)
    clo = _poly_rss(sums[:7], sums[7:11], sums[11], 3)
    return np.where(allowed, arc, np.inf), np.where(allowed, clo, np.inf), a0


def _segment(s: FloatArray, y: FloatArray, w: FloatArray, n_points: int, min_span: float
             ) -> list[tuple[int, int, int]]:
    """Penalised segmented least squares of y(s): ``[(first node, last node + 1, kind)]``.

    Kind ARC (y quadratic) or CLOTHOID (y cubic); ``w`` are the node weights in units of the
    noise (count / σ²). BIC: log(n_points) per parameter (polynomial and break).
    """
    m = s.size
    pen = BIC_PER_PARAMETER * np.log(max(n_points, 2))
    pen_arc, pen_clo = DP_ARC_PARAMETERS * pen, DP_CLOTHOID_PARAMETERS * pen
    best = np.full(m + 1, np.inf)
    best[0] = 0.0
    start = np.zeros(m + 1, dtype=np.intp)
    kind = np.zeros(m + 1, dtype=np.intp)
    for b0 in range(0, m, DP_BLOCK):
        b1 = min(m, b0 + DP_BLOCK)
        arc, clo, a0 = _block_costs(s, y, w, b0, b1, min_span)
        for b in range(b0, b1):
            prev = best[a0:b + 1]
            ca = prev + arc[b - b0, :b + 1 - a0] + pen_arc
            cc = prev + clo[b - b0, :b + 1 - a0] + pen_clo
            ia, ic = int(np.argmin(ca)), int(np.argmin(cc))
            if cc[ic] < ca[ia]:
                best[b + 1], start[b + 1], kind[b + 1] = cc[ic], a0 + ic, CLOTHOID
            else:
                best[b + 1], start[b + 1], kind[b + 1] = ca[ia], a0 + ia, ARC
    if not np.isfinite(best[m]):  # too few nodes for any fit: one element
        return [(0, m, ARC)]
    out: list[tuple[int, int, int]] = []
    end = m
    while end > 0:
        out.append((int(start[end]), end, int(kind[end])))
        end = int(start[end])
    return out[::-1]


# ---------------------------------------------------------------------- elements
@dataclass
class _Elements:
    """The chain being fitted: each element's kind, length and curvature at its knots.

    A line has the one knot 0, an arc one knot (its curvature), a clothoid run m + 1 knots
    evenly spaced along it, between which the curvature is linear (m = 1: one clothoid).
    """

    kind: IntArray
    length: FloatArray
    knots: list[FloatArray]
    #: Whether the curvature is continuous at the joint after each element (a clothoid
    #: meeting its neighbour at the neighbour's curvature).
    tied: BoolArray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    #: Wald statistics of the last refinement (NaN where not computed): clothoid curvature
    #: change, arc curvature, curvature difference to the next arc, and curvature jump at
    #: the joint after a clothoid or before one.
    z_change: FloatArray = field(default_factory=lambda: np.empty(0))
    z_curv: FloatArray = field(default_factory=lambda: np.empty(0))
    z_next: FloatArray = field(default_factory=lambda: np.empty(0))
    z_jump: FloatArray = field(default_factory=lambda: np.empty(0))
    #: Largest standard deviation of the element's knot curvatures [1/m].
    sd_max: FloatArray = field(default_factory=lambda: np.empty(0))

    def __post_init__(self) -> None:
        if self.tied.size != self.kind.size:
            self.tied = np.zeros(self.kind.size, dtype=bool)
        if self.z_jump.size != self.kind.size:
            self.reset_stats()

    def reset_stats(self) -> None:
        n = self.kind.size
        self.z_change, self.z_curv, self.z_next, self.z_jump, self.sd_max = (
            np.full(n, np.nan) for _ in range(5))

    def take(self, idx: IntArray) -> _Elements:
        """The elements ``idx`` (with their statistics)."""
        return _Elements(self.kind[idx].copy(), self.length[idx].copy(),
                         [self.knots[i].copy() for i in idx], self.tied[idx].copy(),
                         self.z_change[idx], self.z_curv[idx], self.z_next[idx],
                         self.z_jump[idx], self.sd_max[idx])

    def mean(self, e: int) -> float:
        """Mean curvature of element ``e`` (its turn over its length)."""
        k = self.knots[e]
        return float(k[0]) if k.size == 1 else float(0.5 * (k[:-1] + k[1:]).mean())

    def copy(self) -> _Elements:
        return _Elements(self.kind.copy(), self.length.copy(), [k.copy() for k in self.knots],
                         self.tied.copy())

    def enforce_ties(self) -> None:
        """Make the curvature continuous at every tied joint.

        A line pins it to 0, an arc already tied on its other side to its curvature; else
        the two sides meet at their mean.
        """
        n = self.kind.size
        self.tied[-1] = False
        for e in range(n - 1):
            if not self.tied[e]:
                continue
            a, b = self.kind[e], self.kind[e + 1]
            if CLOTHOID not in (a, b):
                self.tied[e] = False
                continue
            if a == LINE or b == LINE:
                v = 0.0
            elif a == ARC and e > 0 and self.tied[e - 1]:
                v = float(self.knots[e][0])
            else:
                v = 0.5 * float(self.knots[e][-1] + self.knots[e + 1][0])
            self.knots[e][-1] = v
            self.knots[e + 1][0] = v


def _nsub(knots: FloatArray, length: float) -> IntArray:
    """Arcs per segment of a clothoid run.

    Curvature steps at most :data:`CLOTHOID_STEP_PER_M`, arcs at most :data:`CLOTHOID_ARC_M`.
    """
    m = knots.size - 1
    n = np.maximum(np.ceil(np.abs(np.diff(knots)) / CLOTHOID_STEP_PER_M),
                   np.ceil(length / m / CLOTHOID_ARC_M))
    return np.clip(n, 1, MAX_CLOTHOID_ARCS).astype(np.intp)


def _pieces_of(kind: int, knots: FloatArray, length: float
               ) -> tuple[FloatArray, FloatArray, IntArray]:
    """Constant-curvature pieces of one element.

    ``(weight of the next knot, length fraction, segment)`` per piece; the piece curvature
    is ``(1 - w) knots[seg] + w knots[seg + 1]``.
    """
    if kind != CLOTHOID:
        return np.zeros(1), np.ones(1), np.zeros(1, dtype=np.intp)
    n = _nsub(knots, length)
    seg = np.repeat(np.arange(n.size), n)
    i = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    return (i + 0.5) / n[seg], 1.0 / (n.size * n[seg]), seg


def _expand(el: _Elements) -> tuple[FloatArray, FloatArray, IntArray]:
    """Curvature, length and element of every piece of the whole chain."""
    kap, ell, own = [], [], []
    for e in range(el.kind.size):
        w, frac, seg = _pieces_of(int(el.kind[e]), el.knots[e], float(el.length[e]))
        k = el.knots[e]
        kap.append(k[seg] * (1.0 - w) + (k[np.minimum(seg + 1, k.size - 1)] * w))
        ell.append(el.length[e] * frac)
        own.append(np.full(w.size, e, dtype=np.intp))
    return np.concatenate(kap), np.concatenate(ell), np.concatenate(own)


def _initial_elements(edges: FloatArray, sn: FloatArray, yn: FloatArray, wn: FloatArray,
                      heading0: float, segs: list[tuple[int, int, int]]
                      ) -> tuple[_Elements, FloatArray]:
    """Elements from the segments, and the heading at each boundary (``heading0 + y'``).

    ``edges`` is s at every segment boundary.
    """
    fits = []
    for a, b, k in segs:
        deg = min(3 if k == CLOTHOID else 2, b - a - 1)
        x = sn[a:b] - sn[a]
        coef = np.polyfit(x, yn[a:b], deg, w=np.sqrt(wn[a:b])) if deg >= 1 else np.zeros(2)
        fits.append((np.poly1d(coef), float(sn[a])))
    n = len(segs)
    slope = [(poly.deriv(), x0) for poly, x0 in fits]
    head = np.empty(n + 1)
    head[0] = slope[0][0](edges[0] - slope[0][1])
    head[-1] = slope[-1][0](edges[-1] - slope[-1][1])
    for i in range(1, n):
        head[i] = 0.5 * (slope[i - 1][0](edges[i] - slope[i - 1][1])
                         + slope[i][0](edges[i] - slope[i][1]))
    head += heading0
    length = np.diff(edges)
    mean_k = np.diff(head) / length
    kind = np.array([k for _, _, k in segs], dtype=np.intp)
    knots: list[FloatArray] = []
    for i, (poly, x0) in enumerate(fits):
        if kind[i] == CLOTHOID:
            curv = poly.deriv(2)
            k0, k1 = float(curv(edges[i] - x0)), float(curv(edges[i + 1] - x0))
            shift = mean_k[i] - 0.5 * (k0 + k1)
            knots.append(np.array([k0 + shift, k1 + shift]))
        else:
            knots.append(np.array([mean_k[i]]))
    return _Elements(kind, length, knots), head


# ---------------------------------------------------------------------- 4: the chain
@dataclass
class _Chain:
    """Constant-curvature pieces from a start pose."""

    x0: FloatArray
    y0: FloatArray
    h0: FloatArray
    kappa: FloatArray
    ell: FloatArray
    s0: FloatArray

    @classmethod
    def build(cls, kappa: FloatArray, ell: FloatArray, start: tuple[float, float, float]
              ) -> _Chain:
        turn = kappa * ell
        h0 = start[2] + np.concatenate([[0.0], np.cumsum(turn)[:-1]])
        chord = ell * np.sinc(turn / (2.0 * np.pi))
        hm = h0 + 0.5 * turn
        x0 = start[0] + np.concatenate([[0.0], np.cumsum(chord * np.cos(hm))[:-1]])
        y0 = start[1] + np.concatenate([[0.0], np.cumsum(chord * np.sin(hm))[:-1]])
        s0 = np.concatenate([[0.0], np.cumsum(ell)[:-1]])
        return cls(x0, y0, h0, kappa, ell, s0)

    def end_pose(self, piece: int) -> tuple[float, float, float]:
        x, y, h = advance(self.x0[piece], self.y0[piece], self.h0[piece], self.kappa[piece],
                          self.ell[piece])
        return float(x), float(y), float(h)

    def project(self, pts: FloatArray, s_guess: FloatArray) -> tuple[IntArray, FloatArray]:
        """Piece and offset into it of the foot of every point (first and last piece extended)."""
        last = self.kappa.size - 1
        k = np.clip(np.searchsorted(self.s0, s_guess, side="right") - 1, 0, last)
        tau = s_guess - self.s0[k]
        for _ in range(12):
            tau = self._foot(pts, k, tau)
            s_new = self.s0[k] + tau
            k_new = np.clip(np.searchsorted(self.s0, s_new, side="right") - 1, 0, last)
            if np.array_equal(k_new, k):
                break
            tau = s_new - self.s0[k_new]
            k = k_new
        lo = np.where(k == 0, -np.inf, 0.0)
        hi = np.where(k == last, np.inf, self.ell[k])
        return k, np.clip(tau, lo, hi)

    def _foot(self, pts: FloatArray, k: IntArray, tau: FloatArray) -> FloatArray:
        c, sn = np.cos(self.h0[k]), np.sin(self.h0[k])
        dx, dy = pts[:, 0] - self.x0[k], pts[:, 1] - self.y0[k]
        a, b = c * dx + sn * dy, -sn * dx + c * dy
        kap = self.kappa[k]
        alpha = np.arctan2(a * kap, 1.0 - b * kap)
        prev = kap * tau
        alpha = prev + np.angle(np.exp(1j * (alpha - prev)))
        small = np.abs(kap) * (np.abs(a) + np.abs(b)) < 1e-12
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(small, a, alpha / np.where(small, 1.0, kap))

    def geometry(self, pts: FloatArray, k: IntArray, tau: FloatArray
                 ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Residual (signed normal distance), foot point (N, 2) and foot heading."""
        x, y, h = advance(self.x0[k], self.y0[k], self.h0[k], self.kappa[k], tau)
        r = -(pts[:, 0] - x) * np.sin(h) + (pts[:, 1] - y) * np.cos(h)
        return r, np.stack([x, y], axis=1), h


def _moment(kappa: FloatArray, h0: FloatArray, tau: FloatArray) -> FloatArray:
    """``∫_0^tau v n(v) dv`` on a piece, n the left normal; ``(..., 2)``.

    It is the change of the point ``tau`` along the piece per unit change of its curvature.
    """
    z = kappa * tau
    small = np.abs(z) < 0.1
    zs = np.where(small, 1.0, z)
    ez = np.exp(1j * zs)
    g_big = ez / (1j * zs) + (ez - 1.0) / zs**2
    iz = 1j * z
    g_small = 0.5 + iz / 3 + iz**2 / 8 + iz**3 / 30 + iz**4 / 144 + iz**5 / 840 + iz**6 / 5760
    g = np.where(small, g_small, g_big)
    val = 1j * np.exp(1j * h0) * tau**2 * g
    return np.stack([val.real, val.imag], axis=-1)


def _dot(a: FloatArray, x: FloatArray) -> FloatArray:
    """``a @ x`` without threaded BLAS.

    A busy machine makes small threaded products a thousand times slower.
    """
    out: FloatArray = np.einsum("ij,j->i", a, x)
    return out


def _normal(jac: FloatArray, w: FloatArray) -> FloatArray:
    """``Jᵀ diag(w) J`` without threaded BLAS."""
    out: FloatArray = np.einsum("ij,ik->jk", jac * w[:, None], jac)
    return out


# ---------------------------------------------------------------------- the window problem
@dataclass
class _Window:
    """The least-squares problem of elements [e0, e1) and their points.

    The parameters ``x`` are the start (offset ``nu`` of the first point from the path, and
    heading) for the first window, every knot curvature of an arc or clothoid run, and every
    element length but the last (fixed: the points beyond it belong to the next window, or
    the route ends at the foot of its last point). Piece curvatures and lengths are linear in
    ``x``: ``kappa = dk x``, ``ell = dl x + ell_fixed``.
    """

    el: _Elements
    e0: int
    e1: int
    pts: FloatArray
    s_guess: FloatArray
    start: tuple[float, float, float] | None  # None: free (nu, theta0) about pts[0]
    first_point: FloatArray
    cols: list[tuple[str, int, int]] = field(default_factory=list)
    cache: dict[str, Any] = field(default_factory=dict)
    dk: FloatArray = field(default_factory=lambda: np.empty((0, 0)))
    dl: FloatArray = field(default_factory=lambda: np.empty((0, 0)))
    ell_fixed: FloatArray = field(default_factory=lambda: np.empty(0))
    k_fixed: FloatArray = field(default_factory=lambda: np.empty(0))
    owner: IntArray = field(default_factory=lambda: np.empty(0, dtype=np.intp))
    #: (element, knot) -> (column or -1, value if fixed)
    kmap: dict[tuple[int, int], tuple[int, float]] = field(default_factory=dict)

    def _knot_columns(self, e: int, kind: int) -> list[tuple[int, float]]:
        """Column (or fixed value) of every knot of element ``e``.

        A line's knot is fixed at 0; the first knot of an element tied to the one before
        shares that one's last knot (fixed, if that one is outside the window).
        """
        kn = self.el.knots[e]
        out: list[tuple[int, float]] = []
        for j in range(kn.size):
            if kind == LINE:
                out.append((-1, 0.0))
            elif j == 0 and e > 0 and self.el.tied[e - 1]:
                prev = self.kmap.get((e - 1, self.el.knots[e - 1].size - 1))
                out.append(prev if prev is not None else (-1, float(self.el.knots[e - 1][-1])))
            else:
                out.append((len(self.cols), 0.0))
                self.cols.append(("k", e, j))
            self.kmap[(e, j)] = out[-1]
        return out

    def __post_init__(self) -> None:
        if self.start is None:
            self.cols += [("nu", -1, 0), ("th0", -1, 0)]
        parts = []
        for e in range(self.e0, self.e1):
            kind = int(self.el.kind[e])
            kcols = self._knot_columns(e, kind)
            lcol = -1
            # the break between two clothoid runs is kept: the knots absorb it (a free break
            # between nearly equal curvatures is a flat valley that slows the iterations)
            joint = kind == CLOTHOID and self.el.kind[min(e + 1, self.e1 - 1)] == CLOTHOID
            if e != self.e1 - 1 and not joint:
                lcol = len(self.cols)
                self.cols.append(("L", e, 0))
            parts.append((e, kcols, lcol, *_pieces_of(kind, self.el.knots[e],
                                                      float(self.el.length[e]))))
        npc = sum(p[3].size for p in parts)
        self.dk, self.dl = np.zeros((npc, len(self.cols))), np.zeros((npc, len(self.cols)))
        self.ell_fixed, self.k_fixed = np.zeros(npc), np.zeros(npc)
        self.owner = np.zeros(npc, dtype=np.intp)
        row = 0
        for e, kcols, lcol, w, frac, seg in parts:
            rr = np.arange(row, row + w.size)
            for j, (col, val) in enumerate(kcols):
                weight = np.where(seg == j, 1.0 - w, 0.0) + np.where(seg + 1 == j, w, 0.0)
                if len(kcols) == 1:
                    weight = np.ones(w.size)
                if col >= 0:
                    self.dk[rr, col] += weight
                else:
                    self.k_fixed[rr] += weight * val
            if lcol >= 0:
                self.dl[rr, lcol] = frac
            else:
                self.ell_fixed[rr] = frac * self.el.length[e]
            self.owner[rr] = e - self.e0
            row += w.size

    def x0(self, nu: float, th0: float) -> FloatArray:
        out = []
        for name, e, j in self.cols:
            if name == "nu":
                out.append(nu)
            elif name == "th0":
                out.append(th0)
            elif name == "k":
                out.append(float(self.el.knots[e][j]))
            else:
                out.append(float(self.el.length[e]))
        return np.asarray(out, dtype=float)

    def prior(self, sigma: float, x0: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Weights (in residual² units) and means of weak priors on the parameters.

        Every knot curvature 0 with standard deviation :data:`KAPPA_PRIOR_PER_M`, every
        length its start value within :data:`LENGTH_PRIOR` of it plus :data:`LENGTH_PRIOR_M`
        (a break between nearly equal curvatures is free to move otherwise). They keep what no
        point constrains (a gap in the track, a cluster of points at a stop) from wandering,
        and are nothing beside what the points do constrain.
        """
        w = np.zeros(len(self.cols))
        mean = np.zeros(len(self.cols))
        for c, (name, _, _) in enumerate(self.cols):
            if name == "k":
                w[c] = (sigma / KAPPA_PRIOR_PER_M) ** 2
            elif name == "L":
                w[c] = (sigma / (LENGTH_PRIOR * x0[c] + LENGTH_PRIOR_M)) ** 2
                mean[c] = x0[c]
        return w, mean

    def lower(self) -> FloatArray:
        return np.array([1e-3 if n == "L" else -np.inf for n, _, _ in self.cols])

    def store(self, x: FloatArray) -> None:
        """Write ``x`` into the elements."""
        for (e, j), (col, val) in self.kmap.items():
            self.el.knots[e][j] = x[col] if col >= 0 else val
        for v, (name, e, _) in zip(x, self.cols, strict=True):
            if name == "L":
                self.el.length[e] = v

    def start_pose(self, x: FloatArray) -> tuple[tuple[float, float, float], float]:
        if self.start is not None:
            return self.start, 0.0
        nu, th0, p = float(x[0]), float(x[1]), self.first_point
        return (float(p[0] - nu * np.sin(th0)), float(p[1] + nu * np.cos(th0)), th0), nu

    def evaluate(self, x: FloatArray) -> dict[str, Any]:
        key = x.tobytes()
        if self.cache.get("key") != key:
            start, nu = self.start_pose(x)
            ell = np.maximum(_dot(self.dl, x) + self.ell_fixed, 1e-9)
            chain = _Chain.build(_dot(self.dk, x) + self.k_fixed, ell, start)
            k, tau = chain.project(self.pts, self.s_guess)
            r, foot, h = chain.geometry(self.pts, k, tau)
            self.cache = {"key": key, "start": start, "nu": nu, "chain": chain,
                          "k": k, "tau": tau, "r": r, "foot": foot, "h": h}
        return self.cache

    def residuals(self, x: FloatArray) -> FloatArray:
        r: FloatArray = self.evaluate(x)["r"]
        return r

    def jacobian(self, x: FloatArray) -> FloatArray:
        """Derivative of the residuals by ``x``: rigid motions of the path downstream."""
        ev = self.evaluate(x)
        ch: _Chain = ev["chain"]
        k: IntArray = ev["k"]
        foot: FloatArray = ev["foot"]
        h: FloatArray = ev["h"]
        t = np.stack([np.cos(h), np.sin(h)], axis=1)
        nrm = np.stack([-t[:, 1], t[:, 0]], axis=1)
        ncol, dk, dl = len(self.cols), self.dk, self.dl
        ex, ey, eh = advance(ch.x0, ch.y0, ch.h0, ch.kappa, ch.ell)
        mom = _moment(ch.kappa, ch.h0, ch.ell)
        tc = np.sum(t * foot, axis=1)
        u_terms = (nrm[:, 0], nrm[:, 1], tc, -t[:, 0], -t[:, 1])
        v_k = (mom[:, 0], mom[:, 1], ch.ell, ch.ell * ex, ch.ell * ey)
        v_l = (np.cos(eh), np.sin(eh), ch.kappa, ch.kappa * ex, ch.kappa * ey)
        jac = np.zeros((k.size, ncol))
        for u, a, b in zip(u_terms, v_k, v_l, strict=True):
            w = a[:, None] * dk + b[:, None] * dl
            cum = np.concatenate([np.zeros((1, ncol)), np.cumsum(w, axis=0)])
            jac -= u[:, None] * cum[k]
        own = _moment(ch.kappa[k], ch.h0[k], ev["tau"])
        jac -= np.sum(nrm * own, axis=1)[:, None] * dk[k]
        if self.start is None:
            th0, nu = ev["start"][2], ev["nu"]
            n0 = np.array([-np.sin(th0), np.cos(th0)])
            t0 = np.array([np.cos(th0), np.sin(th0)])
            c0 = np.array(ev["start"][:2])
            jac[:, 0] = -(nrm[:, 0] * n0[0] + nrm[:, 1] * n0[1])
            jac[:, 1] = nu * (nrm[:, 0] * t0[0] + nrm[:, 1] * t0[1]) - np.sum(t * (foot - c0), axis=1)
        return jac


def _inverse(a: FloatArray) -> FloatArray:
    """Inverse of a symmetric positive semi-definite matrix, regularised where singular."""
    n = a.shape[0]
    ridge = 1e-12 * max(float(np.max(np.abs(np.diag(a)))), 1e-300)
    try:
        inv = np.asarray(np.linalg.solve(a + ridge * np.eye(n), np.eye(n)), dtype=np.float64)
    except np.linalg.LinAlgError:
        inv = np.full((n, n), np.inf, dtype=np.float64)
    return inv


def _wald(win: _Window, x: FloatArray, sigma: float) -> None:
    """Store the Wald statistics of the window's elements in ``win.el``."""
    r = win.residuals(x)
    s2 = max(sigma, float(np.sqrt(np.mean(r * r)))) ** 2
    cov = _inverse(_normal(win.jacobian(x), np.ones(r.size)) + np.diag(win.prior(sigma, x)[0])) * s2
    el = win.el

    def z(e: int, j: int, f: int = -1, g: int = 0) -> float:
        """|knot (e, j) - knot (f, g)| over its standard deviation (knot (-1, 0) is zero)."""
        a, va = win.kmap[(e, j)]
        b, vb = win.kmap[(f, g)] if f >= 0 else (-1, 0.0)
        value = (x[a] if a >= 0 else va) - (x[b] if b >= 0 else vb)
        var = (cov[a, a] if a >= 0 else 0.0) + (cov[b, b] if b >= 0 else 0.0)
        if a >= 0 and b >= 0:
            var -= 2.0 * cov[a, b]
        return abs(float(value)) / float(np.sqrt(max(var, 1e-300)))

    for e in range(win.e0, win.e1):
        size = el.knots[e].size
        cols = [win.kmap[(e, j)][0] for j in range(size)]
        el.sd_max[e] = max((float(np.sqrt(max(cov[c, c], 0.0))) for c in cols if c >= 0),
                           default=0.0)
        if el.kind[e] == ARC:
            el.z_curv[e] = z(e, 0)
        elif el.kind[e] == CLOTHOID and size == 2:
            el.z_change[e] = z(e, 1, e, 0)
        if e + 1 >= win.e1:
            continue
        if el.kind[e] == ARC and el.kind[e + 1] == ARC:
            el.z_next[e] = z(e, 0, e + 1, 0)
        elif CLOTHOID in (el.kind[e], el.kind[e + 1]) and not el.tied[e]:
            el.z_jump[e] = z(e, size - 1, e + 1, 0)


def _solve(win: _Window, nu: float, th0: float, sigma: float) -> FloatArray:
    """Levenberg–Marquardt on the squared orthogonal distances (lengths kept positive)."""
    x = win.x0(nu, th0)
    if x.size == 0:
        return x
    lo = win.lower()
    x = np.maximum(x, lo)
    prior, mean = win.prior(sigma, x)
    r = win.residuals(x)
    if not np.all(np.isfinite(r)):
        raise RouteError("could not fit a smooth route to the points (the fit is not finite)")
    cost, lam = float(r @ r + prior @ ((x - mean) ** 2)), 1e-4
    for _ in range(MAX_ITERATIONS):
        jac = win.jacobian(x)
        a = _normal(jac, np.ones(r.size)) + np.diag(prior)
        g = np.einsum("ij,i->j", jac, r) + prior * (x - mean)
        diag = np.maximum(np.diag(a), 1e-300)
        for _ in range(12):
            try:
                step = np.linalg.solve(a + lam * np.diag(diag), -g)
            except np.linalg.LinAlgError:
                step = np.full(x.size, np.nan)
            xn = np.maximum(x + step, lo)
            rn = win.residuals(xn) if np.all(np.isfinite(xn)) else np.full(r.size, np.nan)
            cn = float(rn @ rn + prior @ ((xn - mean) ** 2)) if np.all(np.isfinite(rn)) else np.inf
            if cn <= cost:
                break
            lam *= 8.0
        else:
            break
        gain, x, r, cost = cost - cn, xn, rn, cn
        lam = max(lam / 5.0, 1e-9)
        if gain <= STOP_RELATIVE * cost + STOP_CHI2 * sigma**2:
            break
    return x


@dataclass
class _State:
    """The fit between rounds: elements, start (about the first point), point positions s."""

    el: _Elements
    nu: float
    th0: float
    s_pts: FloatArray

    def copy(self) -> _State:
        """A deep copy, with the elements' statistics."""
        el = self.el.take(np.arange(self.el.kind.size))
        return _State(el, self.nu, self.th0, self.s_pts.copy())


def _refine(state: _State, pts: FloatArray, sigma: float, heads: FloatArray,
            free: bool = False) -> FloatArray:
    """One pass of windowed least squares over all elements (in place).

    ``heads`` are the headings expected at the element boundaries; returns the fitted ones.

    Windows of :data:`WINDOW_ELEMENTS` elements are fitted in order and the first half of
    each is kept; the next window starts at the end of what was kept. With ``free``, every
    window starts instead at the foot of its own first point (a first pass over a long chain:
    no window inherits the drift of an unfitted one), and only the headings and shapes are
    kept.
    """
    el = state.el
    el.reset_stats()
    n_el = el.kind.size
    bnd = np.concatenate([[0.0], np.cumsum(el.length)])
    out = heads.copy()
    e0, start, fitted = 0, None, 0
    while True:
        e1 = min(n_el, e0 + WINDOW_ELEMENTS)
        lo = -np.inf if e0 == 0 else bnd[e0]
        hi = np.inf if e1 == n_el else bnd[e1]
        sel = np.flatnonzero((state.s_pts >= lo) & (state.s_pts < hi))
        own = free and e0 > 0 and sel.size > 0
        first = int(sel[np.argmin(state.s_pts[sel])]) if own else 0
        h = (heads[e0] if own else state.th0) if start is None or own else start[2]
        _absorb_headings(el, range(max(e0, 0 if own else fitted), e1), h, e0, heads)
        fitted = e1
        origin = float(state.s_pts[first]) if own else float(bnd[e0])
        win = _Window(el, e0, e1, pts[sel], state.s_pts[sel] - origin,
                      None if own else start, pts[first])
        x = _solve(win, 0.0 if own else state.nu, h if own else state.th0, sigma)
        win.store(x)
        ev = win.evaluate(x)
        if e0 == 0 and x.size:
            state.nu, state.th0 = ev["nu"], ev["start"][2]
        if sel.size > x.size and x.size and not free:
            _wald(win, x, sigma)
        out[e0:e1 + 1] = ev["start"][2] + np.concatenate(
            [[0.0], np.cumsum([el.mean(e) * el.length[e] for e in range(e0, e1)])])
        old_end = bnd[e1]
        bnd[e0:e1 + 1] = bnd[e0] + np.concatenate([[0.0], np.cumsum(el.length[e0:e1])])
        chain: _Chain = ev["chain"]
        state.s_pts[sel] = origin + chain.s0[ev["k"]] + ev["tau"] - (origin - bnd[e0])
        state.s_pts[state.s_pts >= hi] += bnd[e1] - old_end
        bnd[e1 + 1:] += bnd[e1] - old_end
        if e1 == n_el:
            break
        commit = e0 + max(1, (e1 - e0) // 2)
        start = chain.end_pose(int(np.flatnonzero(win.owner == commit - 1 - e0)[-1]))
        e0 = commit
    _end_at_last_point(state, bnd)
    return out


def _absorb_headings(el: _Elements, elements: range, heading: float, e0: int,
                     heads: FloatArray) -> None:
    """Turn every element of ``elements`` so that it ends at its heading in ``heads``.

    The chain starts at element ``e0`` with ``heading``.
    """
    h = heading
    for e in range(e0, elements.stop):
        if e in elements:
            _absorb_heading(el, e, h, heads)
        h += el.mean(e) * el.length[e]


def _end_at_last_point(state: _State, bnd: FloatArray) -> None:
    """End the chain at the foot of the last point.

    Elements wholly beyond it are dropped, then the last one stretched or cut, keeping its
    curvature along s (a clothoid run's knots are resampled, held constant beyond).
    """
    el = state.el
    s_end = float(state.s_pts[-1])
    keep = max(1, int(np.searchsorted(bnd[1:-1], s_end - MIN_NODE_M, side="right")) + 1)
    if keep < el.kind.size:
        el = state.el = el.take(np.arange(keep))
        el.tied[-1] = False
    new = max(s_end - float(bnd[keep - 1]), 1e-3)
    kn = el.knots[-1]
    if kn.size > 1:
        old = np.linspace(0.0, el.length[-1], kn.size)
        el.knots[-1] = np.interp(np.linspace(0.0, new, kn.size), old, kn)
    el.length[-1] = new


def _absorb_heading(el: _Elements, e: int, heading: float, heads: FloatArray) -> None:
    """Turn element ``e``, which starts at ``heading``, so that it ends at ``heads[e + 1]``."""
    el.knots[e] = el.knots[e] + (heads[e + 1] - heading) / el.length[e] - el.mean(e)


# ---------------------------------------------------------------------- 5: model selection
def _select(el: _Elements, min_len: float) -> _Elements | None:
    """Simplify by the Wald statistics; None if nothing changed."""
    out = el.copy()
    changed = False
    vague = el.sd_max > RESOLUTION_PER_M
    for e in range(out.kind.size):
        if vague[e] and out.kind[e] == CLOTHOID and out.knots[e].size > 2:
            out.knots[e], changed = out.knots[e][::2] if out.knots[e].size % 2 else \
                np.interp(np.linspace(0, 1, out.knots[e].size // 2 + 1),
                          np.linspace(0, 1, out.knots[e].size), out.knots[e]), True
            continue
        if out.kind[e] == CLOTHOID and (el.z_change[e] < WALD_Z or vague[e]):
            out.knots[e], out.kind[e], changed = np.array([el.mean(e)]), ARC, True
            out.tied[e] = False
            if e > 0:
                out.tied[e - 1] = False
        if out.kind[e] == ARC and el.z_curv[e] < WALD_Z:
            out.knots[e], out.kind[e], changed = np.zeros(1), LINE, True
    tie = (el.z_jump < WALD_Z) & ~out.tied
    tie[-1] = False
    if tie.any():
        out.tied |= tie
        changed = True
    out.enforce_ties()
    merged = _merge(out, el.z_next, min_len, vague & (out.kind != CLOTHOID))
    if merged is not None:
        return merged
    return out if changed else None


def _merge(el: _Elements, z_next: FloatArray, min_len: float, vague: BoolArray
           ) -> _Elements | None:
    """Merge short and undetermined (``vague``) elements, and equal arcs; None if none.

    A short or undetermined element goes into the neighbour of closer curvature.
    """
    n = el.kind.size
    if n < 2:
        return None
    simple = el.kind != CLOTHOID
    z = np.where((el.kind[:-1] == LINE) & (el.kind[1:] == LINE), 0.0, z_next[:-1])
    z = np.where(simple[:-1] & simple[1:], z, np.nan)
    bad = (el.length < min_len) | vague
    for e in np.flatnonzero(bad):  # into the neighbour of closer curvature
        left = abs(el.knots[e - 1][-1] - el.knots[e][0]) if e > 0 else np.inf
        right = abs(el.knots[e + 1][0] - el.knots[e][-1]) if e + 1 < n else np.inf
        z[e - 1 if left <= right else e] = -1.0
    want = np.flatnonzero(z < WALD_Z)
    if want.size == 0:
        return None
    taken = np.zeros(n, dtype=bool)
    keep = np.ones(n, dtype=bool)
    out = el.copy()
    for p in want[np.argsort(z[want], kind="stable")]:
        if taken[p] or taken[p + 1]:
            continue
        taken[p] = taken[p + 1] = True
        total = out.length[p] + out.length[p + 1]
        mean = (el.mean(p) * out.length[p] + el.mean(p + 1) * out.length[p + 1]) / total
        big = p if out.length[p] >= out.length[p + 1] else p + 1
        if bad[p] != bad[p + 1]:  # keep the determined shape, and the other's turn (bounded)
            big, small = (p + 1, p) if bad[p] else (p, p + 1)
            turn = float(np.clip(el.mean(small) * out.length[small], -0.5, 0.5))
            mean = (el.mean(big) * out.length[big] + turn) / total
        if out.kind[big] == CLOTHOID:
            out.knots[p] = el.knots[big] + mean - el.mean(big)
            out.kind[p] = CLOTHOID
        else:
            out.knots[p] = np.array([mean])
            out.kind[p] = LINE if (out.kind[p] == LINE and out.kind[p + 1] == LINE) else ARC
        out.length[p] = total
        out.tied[p] = out.tied[p + 1]
        keep[p + 1] = False
    idx = np.flatnonzero(keep)
    merged = _Elements(out.kind[idx], out.length[idx], [out.knots[i] for i in idx],
                       out.tied[idx])
    merged.enforce_ties()
    return merged


def _full_chain(state: _State, p: FloatArray) -> tuple[_Chain, IntArray, IntArray, FloatArray]:
    """The whole fitted chain, and for every point its piece, element and offset."""
    kappa, ell, own = _expand(state.el)
    start = (float(p[0, 0] - state.nu * np.sin(state.th0)),
             float(p[0, 1] + state.nu * np.cos(state.th0)), state.th0)
    chain = _Chain.build(kappa, ell, start)
    k, tau = chain.project(p, state.s_pts)
    return chain, k, own[k], tau


def _split(state: _State, p: FloatArray, sigma: float, min_len: float) -> _Elements | None:
    """Refine every element whose residuals show a curvature change; None if none.

    See :func:`_element_change`; every element is tested once a round.
    """
    el = state.el
    chain, k, owner, tau = _full_chain(state, p)
    r, _, _ = chain.geometry(p, k, tau)
    s = chain.s0[k] + tau
    starts = np.concatenate([[0.0], np.cumsum(el.length)[:-1]])
    order = np.argsort(owner, kind="stable")
    edges = np.concatenate([[0], np.cumsum(np.bincount(owner, minlength=el.kind.size))])
    kind: list[int] = []
    length: list[float] = []
    knots: list[FloatArray] = []
    tied: list[bool] = []
    changed = False
    for e in range(el.kind.size):
        idx = order[edges[e]:edges[e + 1]]
        new = _element_change(int(el.kind[e]), el.knots[e], float(el.length[e]),
                              (s[idx] - starts[e]) / el.length[e], r[idx], sigma, min_len,
                              p.shape[0])
        if new is None:
            new = [(int(el.kind[e]), float(el.length[e]), el.knots[e].copy(), False)]
        else:
            changed = True
        for i, (kd, ln, kn, tie) in enumerate(new):
            kind.append(kd)
            length.append(ln)
            knots.append(kn)
            tied.append(tie if i + 1 < len(new) else bool(el.tied[e]))
    if not changed:
        return None
    out = _Elements(np.array(kind, dtype=np.intp), np.array(length), knots, np.array(tied))
    out.enforce_ties()
    return out


def _element_change(kind: int, knots: FloatArray, length: float, x: FloatArray, r: FloatArray,
                    sigma: float, min_len: float, n_total: int
                    ) -> list[tuple[int, float, FloatArray, bool]] | None:
    """The element's replacement if its residuals show a change of curvature, else None.

    Near the fitted path a curvature change ``δκ(s)`` moves the path sideways by ``e(s)`` with
    ``e'' = δκ``, so the residuals ``r(x)`` of the element's points (``x = s / length``) are
    fitted by the element's own freedom (offset, heading, curvature: ``1, x, x²``, and ``x³``
    for a clothoid run) plus one of: a curvature jump at ``b`` (``(x - b)₊²``: two elements),
    a linear curvature (``x³``: a line or arc becomes a clothoid), a kink of a clothoid run at
    ``b`` (``(x - b)₊³``: two clothoid runs). The best candidate is taken if its χ² gain beats
    the BIC penalty (``log n`` per parameter for all ``n_total`` points, the break counting
    as one) and
    :data:`SPLIT_CHI2`.
    """
    n = x.size
    if n < 12 or length < 2.0 * min_len:
        return None
    base = [np.ones(n), x, x * x] + ([x**3] if kind == CLOTHOID else [])
    bmat = np.stack(base, axis=1)
    lim = max(min_len / length, 0.02)
    grid = np.linspace(lim, 1.0 - lim, 33) if lim < 0.5 else np.empty(0)
    cols = [np.maximum(x[:, None] - grid[None, :], 0.0) ** 2]
    names = [("jump", float(b)) for b in grid]
    if kind == CLOTHOID:
        cols.append(np.maximum(x[:, None] - grid[None, :], 0.0) ** 3)
        names += [("kink", float(b)) for b in grid]
    else:
        cols.append((x**3)[:, None])
        names.append(("cubic", 0.0))
    fmat = np.concatenate(cols, axis=1)
    gram = _normal(bmat, np.ones(n))
    try:
        beta = np.linalg.solve(gram, np.einsum("ij,i->j", bmat, r))
        proj = np.linalg.solve(gram, np.einsum("ij,ik->jk", bmat, fmat))
    except np.linalg.LinAlgError:
        return None
    rr = r - _dot(bmat, beta)
    q = fmat - np.einsum("ij,jk->ik", bmat, proj)
    with np.errstate(invalid="ignore", divide="ignore"):
        gain = (q.T @ rr) ** 2 / np.sum(q * q, axis=0) / sigma**2
    penalty = np.array([np.log(n_total) * (1.0 if nm == "cubic" else 2.0) for nm, _ in names])
    ok = np.isfinite(gain) & (gain > SPLIT_CHI2) & (gain > penalty)
    if not ok.any():
        return None
    best = int(np.argmax(np.where(ok, gain - penalty, -np.inf)))
    name, b = names[best]
    full = np.concatenate([bmat, fmat[:, best:best + 1]], axis=1)
    try:
        c = np.linalg.solve(_normal(full, np.ones(n)), np.einsum("ij,i->j", full, r))
    except np.linalg.LinAlgError:
        return None
    return _replacement(kind, knots, length, name, b, c)


def _replacement(kind: int, knots: FloatArray, length: float, name: str, b: float,
                 c: FloatArray) -> list[tuple[int, float, FloatArray, bool]]:
    """New elements after a curvature change found by :func:`_element_change`.

    ``c`` are the coefficients of the residual fit, in units of ``x = s / length``. Each new
    element comes with whether its curvature is continuous into the next (a kink is, a
    jump is not).
    """
    c3 = c[3] if kind == CLOTHOID else 0.0
    d = c[-1]

    def profile(xs: FloatArray, right: bool) -> FloatArray:
        base = np.interp(xs, np.linspace(0.0, 1.0, knots.size), knots)
        corr = 2.0 * c[2] + 6.0 * c3 * xs
        if name == "cubic":
            corr = corr + 6.0 * d * xs
        elif name == "jump" and right:
            corr = corr + 2.0 * d
        elif name == "kink" and right:
            corr = corr + 6.0 * d * (xs - b)
        # a correction turning the new piece by more than 0.2 rad is a poor start: clip it
        piece = length * (b if not right else 1.0 - b) if name != "cubic" else length
        limit = 0.2 / max(piece, 1e-9)
        out: FloatArray = base + np.clip(corr / length**2, -limit, limit)
        return out

    if name == "cubic":
        return [(CLOTHOID, length, profile(np.array([0.0, 1.0]), False), False)]
    if kind != CLOTHOID:
        return [(ARC, length * b, profile(np.array([0.5 * b]), False)[:1], False),
                (ARC, length * (1.0 - b), profile(np.array([0.5 * (1.0 + b)]), True)[:1], False)]
    m = knots.size - 1
    m_left = int(np.clip(round(m * b), 1, MAX_KNOTS - 1))
    m_right = int(np.clip(m - m_left, 1, MAX_KNOTS - 1))
    return [(CLOTHOID, length * b, profile(np.linspace(0.0, b, m_left + 1), False), name == "kink"),
            (CLOTHOID, length * (1.0 - b), profile(np.linspace(b, 1.0, m_right + 1), True), False)]


# ---------------------------------------------------------------------- the fit
def clean_points(points: ArrayLike, max_coordinate_m: float = np.inf) -> FloatArray:
    """``(N, 2)`` polyline vertices as floats, repeated points dropped; one-line errors.

    Raises :class:`RouteError` for non-numbers, another shape, fewer than 2 points, NaN or
    infinite values, coordinates beyond ``±max_coordinate_m``, or fewer than 2 distinct points.
    """
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise RouteError("route points must be numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise RouteError(f"route points must have shape (N, 2), got {pts.shape}")
    if pts.shape[0] < 2:
        raise RouteError(f"a route needs at least 2 points, got {pts.shape[0]}")
    if not np.all(np.isfinite(pts)):
        raise RouteError("route points contain NaN or infinite values")
    if np.any(np.abs(pts) > max_coordinate_m):
        raise RouteError(f"route points must lie within {max_coordinate_m:g} m of the origin "
                         "(local metres, x east and y north of an origin)")
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-9])
    out: FloatArray = pts[keep]
    if out.shape[0] < 2:
        raise RouteError("a route needs at least 2 distinct points")
    return out


def fit_segments(points: ArrayLike, *, noise_m: float | None = None) -> SegmentFit:
    """Fit a tangent-continuous chain of lines, arcs and clothoids to an ``(N, 2)`` polyline.

    Parameters
    ----------
    points : (N, 2) array_like
        Polyline vertices [m], in driving order, N >= 2 distinct.
    noise_m : float, optional
        Position noise per axis [m]; default :func:`estimate_noise` of the points. It sets
        the smoothing of the headings, the penalty of the segmentation and the significance
        of curvatures (never below :data:`NOISE_FLOOR_M`).

    Returns
    -------
    SegmentFit
        The path (starting at the foot of the first point, ending at the foot of the last),
        its elements, the noise estimate and the RMS distance of the points from the path.

    Raises
    ------
    RouteError
        For unusable points (too few, not finite) or points that double back on themselves.
    """
    pts = clean_points(points)
    origin = pts[0].copy()
    p = pts - origin
    u = _chord_length(p)
    noise = estimate_noise(p) if noise_m is None else float(noise_m)
    if not (np.isfinite(noise) and noise >= 0):
        raise RouteError(f"noise must be a finite number >= 0, got {noise_m!r}")
    sigma = max(noise, NOISE_FLOOR_M)
    spacing = float(np.median(np.diff(u)))
    half = (sigma * np.sqrt(spacing) / (2.0 * HEADING_NOISE_RAD)) ** (2.0 / 3.0)
    curve, s_pts = _smoothed(p, u, half)
    total = float(s_pts[-1])
    if not total > 1e-6:
        raise RouteError("the points do not go anywhere (a route needs some length)")
    node = min(max(MIN_NODE_M, spacing, total / MAX_NODES), total)
    unr = _unroll(curve, node, p, s_pts)
    m = max(1, round(unr.total / node))
    which = np.clip(np.floor(unr.s / (unr.total / m)).astype(np.intp), 0, m - 1)
    count = np.bincount(which, minlength=m).astype(float)
    used = np.flatnonzero(count > 0)
    sn = np.bincount(which, unr.s, minlength=m)[used] / count[used]
    yn = np.bincount(which, unr.y, minlength=m)[used] / count[used]
    # an element must be long enough for its curvature to be resolved: an isolated arc of
    # length L with points every h has curvature s.d. σ·sqrt(720 h / L) / L²
    resolve = (sigma * np.sqrt(720.0 * spacing) / RESOLUTION_PER_M) ** 0.4
    min_len = max(node, 2.0 * spacing, 0.5 * resolve) if total > 4 * node else 0.0
    segs = _segment(sn, yn, count[used] / sigma**2, p.shape[0], min_len - unr.total / m)
    edges = np.array([used[a] * unr.total / m for a, _, _ in segs] + [unr.total])
    edges[0] = 0.0
    el, heads = _initial_elements(edges, sn, yn, count[used], unr.heading0,
                                  [(a, b, k) for a, b, k in segs])
    s_pts = unr.s
    state = _State(el, 0.0, float(heads[0]), s_pts.copy())
    state = _search(state, p, sigma, min_len, heads)
    return _result(state, p, origin, noise)


def _bic(state: _State, p: FloatArray, sigma: float) -> float:
    """χ² of the points plus log(n) per free parameter (start, knots, lengths)."""
    chain, k, _, tau = _full_chain(state, p)
    r, _, _ = chain.geometry(p, k, tau)
    el = state.el
    n_par = 2 + el.kind.size - int(el.tied.sum()) + sum(
        kn.size for kd, kn in zip(el.kind, el.knots, strict=True) if kd != LINE)
    return float(np.sum(r * r)) / sigma**2 + float(np.log(p.shape[0])) * n_par


def _headings(state: _State, p: FloatArray, new: _Elements) -> FloatArray:
    """Headings of the current fit at the element boundaries of ``new``."""
    kappa, ell, _ = _expand(state.el)
    chain = _Chain.build(kappa, ell, (0.0, 0.0, state.th0))
    s = np.concatenate([[0.0], np.cumsum(new.length)])
    k = np.clip(np.searchsorted(chain.s0, s, side="right") - 1, 0, kappa.size - 1)
    out: FloatArray = chain.h0[k] + kappa[k] * (s - chain.s0[k])
    return out


def _search(state: _State, p: FloatArray, sigma: float, min_len: float, heads: FloatArray
            ) -> _State:
    """Rounds of refinement and model change while the BIC does not get worse.

    The changes, tried in order until one is kept: simplify by the Wald tests
    (:func:`_select`), refine where the residuals show a curvature change (:func:`_split`),
    make runs of lines and arcs clothoid runs (:func:`_smooth`). A simplification whose
    refitted BIC is worse by more than one parameter's worth, or a refinement that does not
    gain that much, is undone and the next kind is tried; the search ends when none is kept.
    """
    if state.el.kind.size > WINDOW_ELEMENTS:
        heads = _refine(state, p, sigma, heads, free=True)
    _refine(state, p, sigma, heads)
    best, best_bic = state.copy(), _bic(state, p, sigma)
    def simplify(st: _State) -> _Elements | None:
        return _select(st.el, min_len)

    def refine_where_needed(st: _State) -> _Elements | None:
        return _split(st, p, sigma, min_len)

    def smooth(st: _State) -> _Elements | None:
        return _smooth(st.el)

    # a simplification may cost up to one parameter's worth of BIC, a refinement must gain
    # that much: no change is kept on the edge of the noise
    log_n = float(np.log(p.shape[0]))
    moves = ((simplify, log_n), (refine_where_needed, -log_n), (smooth, log_n))
    for _ in range(MAX_ROUNDS):
        for move, margin in moves:
            new = move(state)
            if new is None:
                continue
            heads = _headings(state, p, new)
            state.el = new  # the lengths add up as before: the points' s stay valid
            _refine(state, p, sigma, heads)
            bic = _bic(state, p, sigma)
            if bic <= best_bic + margin:
                best, best_bic = state.copy(), min(best_bic, bic)
                break
            state = best.copy()
        else:
            new = _cleanup(state.el, min_len)
            if new is None:
                break
            heads = _headings(state, p, new)
            state.el = new
            _refine(state, p, sigma, heads)
            best, best_bic = state.copy(), _bic(state, p, sigma)
    return state


def _cleanup(el: _Elements, min_len: float) -> _Elements | None:
    """Remove, whatever the BIC says, what the points cannot resolve or makes no difference.

    None if nothing goes.

    Elements shorter than ``min_len`` or with a curvature less certain than
    :data:`RESOLUTION_PER_M` are merged into a neighbour; curvatures that differ by at most
    :data:`EQUAL_CURVATURE_PER_M` are made one (a clothoid an arc, neighbouring arcs one arc),
    and an arc of at most a tenth of it a line: such differences are below any planner's
    notice and only make the fit's structure hang on the last digits of the points.
    """
    out = el.copy()
    changed = False
    for e in range(out.kind.size):
        kn = out.knots[e]
        if out.kind[e] == CLOTHOID and kn.size == 2 and abs(kn[1] - kn[0]) <= EQUAL_CURVATURE_PER_M:
            out.knots[e], out.kind[e], changed = np.array([el.mean(e)]), ARC, True
            out.tied[e] = False
            if e > 0:
                out.tied[e - 1] = False
        if out.kind[e] == ARC and abs(out.knots[e][0]) <= 0.1 * EQUAL_CURVATURE_PER_M:
            out.knots[e], out.kind[e], changed = np.zeros(1), LINE, True
    out.enforce_ties()
    k = np.array([kn[0] for kn in out.knots])
    simple = out.kind != CLOTHOID
    equal = np.where(simple[:-1] & simple[1:] & (np.abs(np.diff(k)) <= EQUAL_CURVATURE_PER_M),
                     0.0, np.nan)
    vague = (el.sd_max > RESOLUTION_PER_M) & simple
    merged = _merge(out, np.concatenate([equal, [np.nan]]), min_len, vague)
    if merged is not None:
        return merged
    return out if changed else None


def _smooth(el: _Elements) -> _Elements | None:
    """Every run of three or more elements meeting at small jumps as one clothoid run.

    A staircase of arcs is often a continuously turning road. A jump is small when it is
    below :data:`SMOOTH_JUMP_PER_M` or half the curvature on either side. The run's knots
    sample the current curvature; None if there is no such run.
    """
    n = el.kind.size
    first = np.array([kn[0] for kn in el.knots])
    last = np.array([kn[-1] for kn in el.knots])
    jump = np.abs(first[1:] - last[:-1])
    small = jump <= np.maximum(SMOOTH_JUMP_PER_M, 0.5 * (np.abs(first[1:]) + np.abs(last[:-1])))
    edges = np.concatenate([[0], np.flatnonzero(~small) + 1, [n]])
    runs = [(int(a), int(b)) for a, b in itertools.pairwise(edges) if b - a >= 3]
    if not runs:
        return None
    kind, length, knots, tied = [], [], [], []
    prev = 0
    for a, b in runs:
        keep = range(prev, a)
        kind += [int(el.kind[i]) for i in keep]
        length += [float(el.length[i]) for i in keep]
        knots += [el.knots[i].copy() for i in keep]
        tied += [bool(el.tied[i]) for i in keep]
        total = float(el.length[a:b].sum())
        count = min(MAX_KNOTS, 1 + 2 * sum(max(1, el.knots[i].size - 1) for i in range(a, b)))
        at = np.linspace(0.0, total, count)
        start = np.concatenate([[0.0], np.cumsum(el.length[a:b])[:-1]])
        owner = np.clip(np.searchsorted(start, at, side="right") - 1, 0, b - a - 1)
        vals = [float(np.interp((x - start[o]) / el.length[a + o],
                                np.linspace(0.0, 1.0, el.knots[a + o].size), el.knots[a + o]))
                for x, o in zip(at, owner, strict=True)]
        kind.append(CLOTHOID)
        length.append(total)
        knots.append(np.array(vals))
        tied.append(False)
        prev = b
    kind += [int(el.kind[i]) for i in range(prev, n)]
    length += [float(el.length[i]) for i in range(prev, n)]
    knots += [el.knots[i].copy() for i in range(prev, n)]
    tied += [bool(el.tied[i]) for i in range(prev, n)]
    return _Elements(np.array(kind, dtype=np.intp), np.array(length), knots, np.array(tied))


def _result(state: _State, p: FloatArray, origin: FloatArray, noise: float) -> SegmentFit:
    el = state.el
    chain, k, _, tau = _full_chain(state, p)
    r, _, _ = chain.geometry(p, k, tau)
    s_end = float(chain.s0[k[-1]] + tau[-1])
    ell = chain.ell.copy()
    total = float(np.sum(ell))
    if s_end > total:
        ell[-1] += s_end - total
    if not total <= 2.0 * float(state.s_pts.max() - state.s_pts.min()) + 1e3:
        raise RouteError(f"the route fitted to the points oscillates ({total:.4g} m long); use "
                         "cleaner points or method 'fillet'")
    path = ArcPath(chain.x0 + origin[0], chain.y0 + origin[1], chain.h0, chain.kappa, ell)
    if s_end < total - 1e-9:
        if not s_end > 1e-6:
            raise RouteError("the points do not go anywhere (a route needs some length)")
        path = path.subpath(0.0, s_end)
    s_el = np.concatenate([[0.0], np.cumsum(el.length)[:-1]])
    elements = tuple(Element(KIND_NAMES[int(el.kind[e])], float(s_el[e]), float(el.length[e]),
                             float(el.knots[e][0]), float(el.knots[e][-1]))
                     for e in range(el.kind.size))
    return SegmentFit(path, elements, noise, float(np.sqrt(np.mean(r * r))))
