"""A Conformal plan that trims overlap: traversals of chosen extent, chosen greedily (issue 3).

Algorithm 1 (:mod:`aheadcover.plans.conformal`) flies every traversal across the
whole corridor and spaces traversals by the corridor edge that diverges fastest.
On a curve the traversals converge towards the inner edge, so their swaths
overlap there (up to half of every swath on an arc of radius ``w/2``, where the
inner edge is a single point). This planner keeps the Conformal geometry — every
traversal is a segment of the route normal, transits follow the parallel curve —
and the same window, but it may fly only *part* of a normal when the rest of
that normal's swath would only cover ground that the neighbouring traversals
cover anyway (thesis 6.3.2, "eliminating unnecessary coverage overlap").

Coverage bookkeeping is analytic, with a sampled check where the analytic rules
are not enough. The corridor's cross-section
``[−w/2, w/2]`` is split into lateral *bands*, each remembering the last
traversal (a route normal at arc length ``s_j``) whose swath spans it. A
candidate traversal at ``s`` whose swath spans the lateral interval ``C`` is
valid when, for every band ``[u, v]``:

* inside ``C``: the band's corners on the two normals (laterals ``u`` and ``v``)
  are at most ``f`` apart — the quadrilateral between two normals is then
  covered by the two swaths (the argument of Theorem 3.3.1, applied per band);
* outside ``C``: the corners are at most ``f/2`` apart — the old swath alone
  then reaches every point of the band swept before ``s``;

where a band touches the corridor edge, points sampled along the edge curve
between the two normals (at most ``_EDGE_SPACING_M`` apart) lie inside one of the two swath
rectangles — along and across, since an inner edge bulges past the chord of two swath
ends; and (the *sampled
coverage test*, :meth:`TrimmedPlanner._gap`) every sampled corridor point between
the last traversal and the candidate lies inside the swath *rectangle* of a
traversal that last spanned a band, or of the candidate. The rectangles are
unclipped, so the test sees where the corridor edge curves past ``±w/2`` of an
old normal — at inflections, where the corner rules pass but the old swath ends
short of the edge (the edge gaps Algorithm 1 and the first version of this
planner left; ``docs/thesis-notes.md`` ch. 3.3). The samples are ``w/32`` apart
across, dense near both edges, 16 per gap along, plus extra normals just around
every jump of curvature. Edge ends of traversals (and edge transits) lie
``overshoot_m`` (default ``f²/(32·w)``) beyond ``±(w − f)/2``, so a swath
reaches slightly past an inner edge that curves away between two traversals.

*Rim transits:* when the candidate is reached by an edge-following transit from the
traversal that last spanned a band touching that edge, the transit's strip (``f/2`` either
side of it) sweeps the band's edge part, so the corner rule there is taken at the strip's
inner boundary (:meth:`TrimmedPlanner._strip_laterals`). On tight curves this gives a comb:
teeth in pairs from the outer edge, the edge flown between them.

Each traversal's position is the largest valid ``s`` within the window, found
like Algorithm 1's step 2 (sampling, then Brent's method); among the candidate
extents and directions the planner takes the one with the least flight per metre
of predicted coverage frontier advanced (:meth:`TrimmedPlanner._frontier`).

Other differences from Algorithm 1: the first traversal is placed where its own
swath reaches back to ``P(0)`` (Algorithm 1 puts it *at* ``P(0)``, so half of
its swath lies behind the start), and the last where its swath reaches the
route end (the cheapest of the full traversals that can, counting the transit
to it).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from aheadcover.errors import ParameterError, RouteError, SolverError, check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.plans.base import Commitment, RouteWindow, WindowPlanner
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.plan import Plan

FloatArray = NDArray[np.float64]

#: Relative tolerance on lateral comparisons [m per m of width].
_LAT_TOL = 1e-9
#: Normals sampled between two traversals by the coverage test.
_GAP_SAMPLES = 16
#: A jump of curvature (times w) that gets :meth:`TrimmedPlanner._knot_samples`.
_KNOT_JUMP = 0.05
#: Offsets of the extra samples from a curvature jump [m].
_KNOT_OFFSETS_M = np.array([-4.0, -2.0, -1.0, -0.5, 0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0,
                            4.0, 5.0, 6.0, 8.0])
#: Largest route spacing of the edge points of the corner/edge rule [m].
_EDGE_SPACING_M = 0.5
#: Most edge points per band and candidate position.
_EDGE_MAX_SAMPLES = 512
#: Consecutive traversals that may advance less than 1 µm before planning is abandoned.
_MAX_STALLED = 8
#: Margin by which every sampled point must lie inside a swath rectangle, across it [m].
_GAP_MARGIN_M = 0.05
#: Most entries of the edge-point cache (one step needs a few hundred).
_EDGE_CACHE = 2048
#: Positions in the first part of a sampled search (then twice as many per part).
_FIRST_PART = 8
#: Leave out candidates whose score bound shows they cannot be chosen (False: refine every
#: candidate; the same plans, slower — ``tests/plans/test_trimmed.py`` compares the two).
_PRUNE = True
#: Shortest piece :meth:`ArcPath.subpath` keeps [m] (a join closer to the end is not inside).
_PIECE_TOL_M = 1e-12


@dataclass(frozen=True)
class _Band:
    """Lateral interval ``[lo_m, hi_m]`` last spanned by the normal at ``s_m``.

    ``virtual`` marks the start line ``D(0)``, which no swath covers.
    """

    lo_m: float
    hi_m: float
    s_m: float
    virtual: bool = False
    #: lateral range of that traversal's swath rectangle on its own normal (unclipped)
    rect_lo_m: float = 0.0
    rect_hi_m: float = 0.0


@dataclass(frozen=True)
class _Extent:
    """A traversal's flown lateral extent ``[lo_m, hi_m]`` on its normal and its direction."""

    lo_m: float
    hi_m: float
    forward: bool  # True: flown lo -> hi

    @property
    def start_m(self) -> float:
        return self.lo_m if self.forward else self.hi_m

    @property
    def end_m(self) -> float:
        return self.hi_m if self.forward else self.lo_m


@dataclass(frozen=True)
class _Choice:
    extent: _Extent
    s_m: float
    cost_m: float
    advance_m: float


class TrimmedPlanner(WindowPlanner):
    """Conformal traversals with trimmed extents, chosen greedily within the window.

    Parameters
    ----------
    start_side : {'left', 'right'}
        Side the first traversal starts from (as :class:`ConformalPlanner`).
    trim_step_m : float, optional
        Spacing of the lateral positions a trimmed traversal may end at [m];
        default ``f/6`` (finer than f/4 helps on tight curves: docs/planners.md, "Session 4").
        ``inf`` (or any value ``>= w``) disables trimming.
    lookahead_m : float, optional
        Route known beyond the deadline [m]; default ``2·f``, as Conformal.
    search_step_m : float, optional
        Sampling step of the position search [m]; default ``min(f, w)/50``.
    edge_samples : int
        Points sampled on each corridor edge between two traversals for the
        edge-gap test.
    overshoot_m : float, optional
        How far a traversal's edge end (and the edge transits) lie beyond
        ``±(w − f)/2`` [m], so that its swath reaches past the corridor edge;
        default ``f²/(32·w)`` (0.78 m for the thesis's w, f): the largest gap between
        an inner corridor edge of radius ``r − w/2`` and the chord of two Conformal-spaced
        swath ends, ``f²/8·(r − w/2)/(r + w/2)²``, maximised over ``r`` (at ``r = 3w/2``).
        Must be in ``[0, f/2)``.
    """

    name = "trimmed"

    def __init__(self, start_side: str = "left", trim_step_m: float | None = None,
                 lookahead_m: float | None = None, search_step_m: float | None = None,
                 edge_samples: int = 12, overshoot_m: float | None = None) -> None:
        super().__init__(start_side, lookahead_m, search_step_m)
        self.trim_step_m = None if trim_step_m is None else check_positive("trim step",
                                                                           trim_step_m)
        self.edge_samples = int(edge_samples)
        self.overshoot_m = None if overshoot_m is None else float(overshoot_m)
        if self.edge_samples < 2:
            raise ParameterError(f"edge_samples must be >= 2, got {edge_samples!r}")

    def plans_by_speed(self, corridor: Corridor, progress: Callable[[float], None] | None = None,
                       *, commitments: Sequence[Commitment] | None = None
                       ) -> Callable[[float], Plan]:
        """The plan at any speed: the geometry does not depend on it, only the timing does.

        For ``f >= w`` every planner flies the route: the plan is Conformal's.
        """
        if corridor.footprint_m >= corridor.width_m:
            conformal = ConformalPlanner(start_side=self.start_side,
                                         lookahead_m=self.default_lookahead_m(corridor))
            return conformal.plans_by_speed(corridor, progress)
        return super().plans_by_speed(corridor, progress, commitments=commitments)

    def start(self, corridor: Corridor) -> _TrimmedRun:
        """A new trimmed plan over ``corridor`` (parameters only; no route access yet)."""
        if corridor.footprint_m >= corridor.width_m:
            raise ParameterError("trimming needs a footprint narrower than the corridor "
                                 "(for f >= w every planner flies the route)")
        w, f = corridor.width_m, corridor.footprint_m
        over = f**2 / (32.0 * w) if self.overshoot_m is None else self.overshoot_m
        if not 0.0 <= over < 0.5 * f:
            raise ParameterError(f"overshoot must be in [0, f/2) = [0, {0.5 * f:g}) m, "
                                 f"got {over!r}")
        return _TrimmedRun(w, f, float(over), self.edge_samples,
                           side=1.0 if self.start_side == "left" else -1.0,
                           trim_step_m=self.trim_step_m if self.trim_step_m is not None else f / 6.0,
                           step_m=self.search_step(corridor))


def _along(px: FloatArray, py: FloatArray, nx: FloatArray, ny: FloatArray, o: FloatArray,
           u: FloatArray, lat: FloatArray) -> FloatArray:
    """``(p + l·n − o)·u`` for normals ``(p, n)`` (shape S) and laterals ``l``: shape ``(*S, m)``.

    ``o`` and ``u`` broadcast against ``p[..., :]`` (a point and a direction, or one per
    normal).
    """
    ux, uy = u[..., 0], u[..., 1]
    base = (px - o[..., 0]) * ux + (py - o[..., 1]) * uy
    rate = nx * ux + ny * uy
    out: FloatArray = base[..., None] + rate[..., None] * lat
    return out


def _outside_rect(q: FloatArray, p: FloatArray, t: FloatArray, n: FloatArray,
                  lo_m: float, hi_m: float, half_f: float) -> FloatArray:
    """How far points ``q`` lie outside a normal's swath rectangle [m] (``<= 0``: inside).

    The rectangle is ``± half_f`` along the tangent ``t`` at ``p`` and ``[lo_m, hi_m]``
    along the normal ``n``; arrays broadcast.
    """
    rel = q - p
    rx, ry = rel[..., 0], rel[..., 1]
    across = rx * n[..., 0] + ry * n[..., 1]
    along = rx * t[..., 0] + ry * t[..., 1]
    out: FloatArray = np.maximum(np.abs(along) - half_f,
                                 np.maximum(lo_m - across, across - hi_m))
    return out


class _Samples:
    """The state of a trimmed plan in progress and the sample points its rules read.

    The bands, the last traversal and the frames of committed normals belong to one plan; the
    samples (edge points, coverage-test normals, curvature jumps) are cached until the bands
    change (:meth:`_Search._forget`), since every candidate of a step asks for the same ones.
    """

    def __init__(self, w: float, f: float, overshoot: float, edge_samples: int) -> None:
        self._w, self._f, self._overshoot = w, f, overshoot
        self.edge_samples = edge_samples
        self._bands: list[_Band] = [_Band(-0.5 * w, 0.5 * w, 0.0, virtual=True)]
        self._s_last: float | None = None
        #: frames of committed traversals' normals (:meth:`_frame1`)
        self._frames: dict[float, tuple[FloatArray, FloatArray, FloatArray]] = {}
        #: :meth:`_sample_laterals` of the current bands
        self._lat_cache: tuple[tuple[tuple[float, float], ...], FloatArray] | None = None
        #: curvature jumps of the window's route after a position (:meth:`_knot_samples`)
        self._knots: dict[tuple[float, float], FloatArray] = {}
        #: :meth:`_edge_points` and :meth:`_gap_samples` of the current bands
        self._edge_cache: dict[tuple[Any, ...], tuple[FloatArray, FloatArray | None]] = {}
        self._gap_cache: dict[tuple[Any, ...], tuple[FloatArray, ...]] = {}

    @property
    def _hf(self) -> float:
        """Lateral of a traversal's edge end and of the edge transits: ``(w − f)/2 + overshoot``."""
        return 0.5 * (self._w - self._f) + self._overshoot

    def _frame1(self, window: RouteWindow,
                s_m: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``window.frame([s_m])`` of a committed traversal's normal, computed once per plan.

        The band rules ask for the same few normals thousands of times per step; they lie
        behind the window's end, so caching them reads nothing the window does not show.
        """
        out = self._frames.get(s_m)
        if out is None:
            out = window.frame(np.array([s_m]))
            self._frames[s_m] = out
        return out

    def _edge_points(self, window: RouteWindow, band: _Band, edge: float, s: FloatArray,
                     kk: int) -> tuple[FloatArray, FloatArray | None]:
        """Edge points from the band's normal to each ``s``, and their excess over its rectangle.

        The excess is None for a virtual band. Cached until the bands change.
        """
        key = (band.s_m, band.rect_lo_m, band.rect_hi_m, band.virtual, edge, kk, s.tobytes())
        hit = self._edge_cache.get(key)
        if hit is None:
            if len(self._edge_cache) > _EDGE_CACHE:
                self._edge_cache.clear()
            frac = (np.arange(1, kk) / kk)[None, :]
            pe, _te, ne = window.frame(band.s_m + frac * (s[:, None] - band.s_m))
            q = pe + edge * ne
            d_old = None
            if not band.virtual:
                pj, tj, nj = self._frame1(window, band.s_m)
                d_old = _outside_rect(q, pj[0], tj[0], nj[0], band.rect_lo_m, band.rect_hi_m,
                                      0.5 * self._f)
            hit = self._edge_cache[key] = (q, d_old)
        return hit

    def _sample_laterals(self) -> FloatArray:
        """Laterals of the sampled coverage test: every ``w/32``, dense near both edges [m].

        The outermost are ``2·_GAP_MARGIN_M`` inside the edges: a full traversal's rectangle
        ends exactly at the edge, so a point on it could never be inside by the margin.
        """
        key = tuple((b.lo_m, b.hi_m) for b in self._bands)
        if self._lat_cache is not None and self._lat_cache[0] == key:
            return self._lat_cache[1]
        h = 0.5 * self._w
        near = h - self._w * np.array([0.0, 0.00125, 0.0025, 0.005, 0.0075, 0.0125, 0.01875,
                                       0.025, 0.0375, 0.05, 0.0625, 0.075, 0.1, 0.125])
        bounds = [x for b in self._bands for x in (b.lo_m, b.hi_m)]
        lat = np.concatenate([np.linspace(-h, h, 33), near, -near, bounds])
        inner = h - 2.0 * _GAP_MARGIN_M  # the edge itself is the rectangles' boundary
        out: FloatArray = np.unique(np.clip(lat, -inner, inner))
        self._lat_cache = (key, out)
        return out

    def _knot_samples(self, window: RouteWindow, s_a: float, s_b: float) -> FloatArray:
        """Extra normals for :meth:`_gap` close to jumps of curvature in ``(s_a, s_b)`` [m].

        Where the curvature jumps, the corridor edge leaves a swath rectangle fastest (at a
        collapsed inner edge it starts from a point); evenly spaced samples step over that.
        Jumps up to ``−min(_KNOT_OFFSETS_M)`` behind ``s_a`` count too.
        """
        if s_b <= s_a + 1e-9:
            return np.zeros(0)
        s_0 = max(0.0, s_a + float(_KNOT_OFFSETS_M.min()) - 1.0)  # a jump just behind s_a
        knots = self._jumps(window, s_0)
        # the jumps strictly inside (s_0, s_b), as on the route's part up to s_b
        knots = knots[knots < s_b - _PIECE_TOL_M]
        if knots.size == 0:
            return np.zeros(0)
        pts = (knots[:, None] + _KNOT_OFFSETS_M[None, :]).ravel()
        return np.unique(pts[(pts > s_a) & (pts <= s_b)])

    def _jumps(self, window: RouteWindow, s_0: float) -> FloatArray:
        """Positions of the jumps of curvature in ``(s_0, window end)`` [m], once per window."""
        key = (s_0, window.known_m)
        out = self._knots.get(key)
        if out is None:
            if len(self._knots) > 64:
                self._knots.clear()
            out = np.zeros(0)
            if window.known_m > s_0:
                sub = window.subpath(s_0, window.known_m)
                if sub.n_pieces >= 2:
                    jump = np.abs(np.diff(sub.curvature)) * self._w > _KNOT_JUMP
                    out = s_0 + sub.s0[1:][jump]
            self._knots[key] = out
        return out

    def _gap_samples(self, window: RouteWindow, s_a: float, s_b: FloatArray, s_max: float | None,
                     lat: FloatArray) -> tuple[FloatArray, ...]:
        """The sample normals of :meth:`_gap` and the samples' excess over the committed swaths.

        ``px, py, nx, ny`` have shape ``(n, k)``, the excess ``(n, k, m)`` (read only: shared).
        Cached until the bands change: every candidate of a step asks for the same ones.
        """
        key = (s_a, s_b.tobytes(), s_max, lat.tobytes())
        hit = self._gap_cache.get(key)
        if hit is not None:
            return hit
        if len(self._gap_cache) > _EDGE_CACHE:
            self._gap_cache.clear()
        half_f = 0.5 * self._f
        frac = np.arange(1, _GAP_SAMPLES + 1) / _GAP_SAMPLES
        sig = s_a + frac[None, :] * (s_b[:, None] - s_a)           # (n, k)
        extra = self._knot_samples(window, s_a, float(s_b.max()) if s_max is None else s_max)
        if extra.size:
            sig = np.concatenate([sig, np.minimum(extra[None, :], s_b[:, None])], axis=1)
        p, _t, n = window.frame(sig)
        # a sample is q = p + l·n; its coordinates in a rectangle's frame (origin o, axes u, v)
        # are (p − o)·u + l·(n·u): per normal, not per sample (the (n, k, m) arrays are cheap)
        px, py, nx, ny = p[..., 0], p[..., 1], n[..., 0], n[..., 1]
        d = np.full((*sig.shape, lat.size), np.inf)
        seen: set[float] = set()
        for b in self._bands:
            if b.virtual or b.s_m in seen:
                continue
            seen.add(b.s_m)
            pj, tj, nj = self._frame1(window, b.s_m)
            a = np.abs(_along(px, py, nx, ny, pj[0], tj[0], lat)) - half_f
            c = _along(px, py, nx, ny, pj[0], nj[0], lat)
            d = np.minimum(d, np.maximum(a, np.maximum(b.rect_lo_m - c, c - b.rect_hi_m)
                                         + _GAP_MARGIN_M))
        d.setflags(write=False)
        out = self._gap_cache[key] = (px, py, nx, ny, d)
        return out


class _BandRules(_Samples):
    """The coverage rules over the bands of a trimmed plan in progress (module docstring).

    The state the rules read — the bands, the last traversal, the frames of committed
    normals — belongs to one plan: :class:`_TrimmedRun` extends this class with the search.
    """

    def _coverage(self, e: _Extent) -> tuple[float, float]:
        """Lateral interval spanned by the swath of a traversal of extent ``e`` [m]."""
        h = 0.5 * self._w
        return max(-h, e.lo_m - 0.5 * self._f), min(h, e.hi_m + 0.5 * self._f)

    def _split(self, c_lo: float, c_hi: float) -> list[tuple[_Band, bool]]:
        """Bands cut at ``c_lo``/``c_hi``, each flagged inside ``[c_lo, c_hi]`` or not."""
        tol = _LAT_TOL * self._w
        out: list[tuple[_Band, bool]] = []
        for b in self._bands:
            cuts = sorted({b.lo_m, b.hi_m, *(x for x in (c_lo, c_hi) if b.lo_m + tol < x
                                            < b.hi_m - tol)})
            for lo, hi in itertools.pairwise(cuts):
                mid = 0.5 * (lo + hi)
                out.append((_Band(lo, hi, b.s_m, b.virtual, b.rect_lo_m, b.rect_hi_m),
                            c_lo - tol <= mid <= c_hi + tol))
        return out

    def _excess(self, window: RouteWindow, s: FloatArray, e: _Extent,
                edge_transit_lat: float | None, s_max: float | None = None) -> FloatArray:
        """Largest violation of the band rules for a traversal of extent ``e`` at each ``s`` [m].

        ``<= 0`` means valid. ``edge_transit_lat`` is the lateral of an edge-following
        transit flown on the way (its side's edge needs no gap test). The density of the edge
        and knot samples follows the largest position, ``s_max`` (default ``max(s)``): a grid
        evaluated in parts with the whole grid's ``s_max`` gets the values of one call.
        """
        f = self._f
        h = 0.5 * self._w
        c_lo, c_hi = self._coverage(e)
        p, t, n = window.frame(s)
        g = np.full(s.shape, -np.inf)
        k = self.edge_samples
        for band, inside in self._split(c_lo, c_hi):
            if band.virtual and not inside:
                return np.full(s.shape, np.inf)
            limit = f if inside and not band.virtual else 0.5 * f
            pj, _tj, nj = self._frame1(window, band.s_m)
            for lat in self._corner_laterals(band, inside, edge_transit_lat):
                a = pj[0] + lat * nj[0]
                b = p + lat * n
                g = np.maximum(g, np.linalg.norm(b - a, axis=-1) - limit)
            for edge in (-h, h):
                if abs(edge - (band.lo_m if edge < 0 else band.hi_m)) > _LAT_TOL * self._w:
                    continue  # band does not touch this edge
                if (inside and edge_transit_lat is not None
                        and np.sign(edge_transit_lat) == np.sign(edge)):
                    continue  # the transit runs along this edge
                # at least one edge point per _EDGE_SPACING_M of route: the uncovered stretch
                # an inner-edge bulge leaves can be only a few metres long
                span = (float(np.max(s)) if s_max is None else s_max) - band.s_m
                kk = int(min(_EDGE_MAX_SAMPLES, max(k, np.ceil(span / _EDGE_SPACING_M))))
                # violation of each edge point against the old swath rectangle: along it
                # (f/2) and across it (its lateral range: an inner edge bulges past the
                # chord of the two swath ends when the spacing there is wide); the points
                # and the old rectangle's part are the same for every candidate of a step
                q, d_old = self._edge_points(window, band, edge, s, kk)
                if d_old is not None and not inside:
                    g = np.maximum(g, d_old.max(axis=1))
                    continue
                d = _outside_rect(q, p[:, None, :], t[:, None, :], n[:, None, :],
                                  e.lo_m - 0.5 * f, e.hi_m + 0.5 * f, 0.5 * f)
                if d_old is not None:
                    d = np.minimum(d_old, d)
                g = np.maximum(g, d.max(axis=1))
        s_a = 0.0 if self._s_last is None else self._s_last
        strip = edge_transit_lat if self._s_last is not None else None
        out: FloatArray = np.maximum(g, self._gap(window, s_a, s, s, e, strip, s_max))
        return out

    def _corner_laterals(self, band: _Band, inside: bool,
                         edge_transit_lat: float | None) -> tuple[float, ...]:
        """Laterals at which the corner rule compares the band's two normals.

        Normally the band's two ends. When the candidate is reached by an edge-following
        transit from the traversal that last spanned this band, the transit's strip
        (laterals within ``f/2`` of it) covers the band's edge part between the two normals,
        so the rule is applied at the strip's inner boundary instead (and not at all if the
        strip covers the whole band).
        """
        if (not inside or edge_transit_lat is None or self._s_last is None or band.virtual
                or band.s_m < self._s_last - 1e-9):
            return (band.lo_m, band.hi_m)
        return self._strip_laterals(band, edge_transit_lat)

    def _gap(self, window: RouteWindow, s_a: float, s_b: FloatArray, s_new: FloatArray | None,
             e: _Extent | None, strip_lat: float | None, s_max: float | None = None
             ) -> FloatArray:
        """Largest uncovered distance of sampled corridor points between two normals [m].

        The points are the corridor between the normals at ``s_a`` and ``s_b`` (one region per
        entry of ``s_b``), sampled on :meth:`_sample_laterals` and ``_GAP_SAMPLES`` normals. A
        point is covered if it lies in the swath rectangle of a traversal that last spanned a
        band (the rectangle is the traversal's flown extent ± f/2 across and ± f/2 along,
        *unclipped*: past ``±w/2`` where the edge curves away from the normal), or in that of
        the candidate traversal of extent ``e`` at ``s_new``, or, with ``strip_lat``, in the
        strip ``|l − strip_lat| <= f/2`` swept by an edge-following transit. The value is the
        largest, over the points, of the smallest distance outside those rectangles (``<= 0``:
        every sample covered). Across the traversal, a point must be ``_GAP_MARGIN_M`` inside;
        along it none is needed: the corner rules of :meth:`_excess` already close that
        direction exactly, and a margin there would shorten every spacing.
        """
        s_b = np.asarray(s_b, dtype=float)
        half_f = 0.5 * self._f
        mg = _GAP_MARGIN_M
        lat = self._sample_laterals()
        px, py, nx, ny, d = self._gap_samples(window, s_a, s_b, s_max, lat)
        if e is not None and s_new is not None:
            pn, tn, nn = window.frame(np.asarray(s_new, dtype=float))
            a = np.abs(_along(px, py, nx, ny, pn[:, None, :], tn[:, None, :], lat)) - half_f
            c = _along(px, py, nx, ny, pn[:, None, :], nn[:, None, :], lat)
            d = np.minimum(d, np.maximum(a, np.maximum(e.lo_m - half_f - c, c - e.hi_m - half_f)
                                         + mg))
        if strip_lat is not None:
            d = np.where((np.abs(lat - strip_lat) <= half_f)[None, None, :], -np.inf, d)
        out: FloatArray = d.reshape(s_b.size, -1).max(axis=1)
        return out

    def _frontier(self, window: RouteWindow, bands: list[_Band],
                  strip_lat: float | None = None) -> float:
        """Predicted route position up to which every band is covered [m].

        A band last spanned by the normal at ``s_j`` stays covered by that swath alone
        until its corners have moved ``f/2``; the corner at lateral ``l`` moves
        ``|1 − κ(s_j)·l|`` per metre of route, and an inner edge leaves it sideways after
        :meth:`_reach_m` (the curvature at ``s_j`` continued: a prediction for scoring only,
        no route beyond the window is read).
        """
        out = np.inf
        for b in bands:
            if b.virtual:
                out = min(out, b.s_m)
                continue
            k = float(window.curvature(np.array([b.s_m]))[0])
            lats = self._strip_laterals(b, strip_lat)
            if not lats:
                continue
            rate = max(*(abs(1.0 - k * lat) for lat in lats), 1e-9)
            out = min(out, b.s_m + 0.5 * self._f / rate)
            if lats == (b.lo_m, b.hi_m):  # no strip: the inner edge may leave the swath
                out = min(out, b.s_m + self._reach_m(b, k))
        return float(out)

    def _strip_laterals(self, b: _Band, strip_lat: float | None) -> tuple[float, ...]:
        """Laterals of band ``b`` that a swath must reach, given an edge transit's strip.

        Without ``strip_lat``: the band's two ends. With it (an edge-following transit at that
        lateral), the part of a band touching that edge within ``f/2`` of the strip is swept
        by the transit: the laterals are the band's other end and the strip's inner boundary,
        or none if the strip holds the whole band. Used by the corner rule and the frontier.
        """
        if strip_lat is None:
            return (b.lo_m, b.hi_m)
        h = 0.5 * self._w
        tol = _LAT_TOL * self._w
        side = 1.0 if strip_lat > 0 else -1.0
        if abs((b.hi_m if side > 0 else b.lo_m) - side * h) > tol:
            return (b.lo_m, b.hi_m)
        inner = strip_lat - side * 0.5 * self._f
        other = b.lo_m if side > 0 else b.hi_m
        if side * (inner - other) <= tol:
            return ()
        return (other, inner)

    def _reach_m(self, b: _Band, k: float) -> float:
        """Route length over which an inner corridor edge stays inside the band's rectangle [m].

        On an arc of curvature ``k`` the inner edge (radius ``ρ = 1/|k| − w/2``) curves away
        from the rectangle's end line at ``±w/2``; the rectangle reaches ``e`` beyond the edge,
        so the edge point stays inside it while ``ρ·(1 − cos(|k|·Δs)) <= e``.
        """
        h = 0.5 * self._w
        if abs(k) <= 1e-12:
            return np.inf
        side = 1.0 if k > 0 else -1.0
        if abs(side * h - (b.hi_m if side > 0 else b.lo_m)) > _LAT_TOL * self._w:
            return np.inf  # the band does not touch the inner edge
        rho = 1.0 / abs(k) - h
        if rho <= 1e-9:
            return np.inf  # collapsed inner edge: a point, inside every radial rectangle
        reach = (b.rect_hi_m - h) if side > 0 else (-h - b.rect_lo_m)
        c = 1.0 - max(reach, 0.0) / rho
        return np.inf if c <= -1.0 else float(np.arccos(c) / abs(k))


class _Search(_BandRules):
    """The search for the last valid position of a candidate extent, memoised per step.

    The memos hold until the next commitment (:meth:`_forget`): validity at a position does not
    depend on the window, only on the bands, which change only when a traversal is committed.
    """

    def __init__(self, w: float, f: float, overshoot: float, edge_samples: int,
                 step_m: float) -> None:
        super().__init__(w, f, overshoot, edge_samples)
        self.step_m = step_m
        #: largest regular sample found valid per (extent, s_from, edge lateral), this step
        self._clear: dict[tuple[float, float, float, float | None], float] = {}
        #: :meth:`_max_valid_s` per (lateral range, s_from, s_to, edge lateral), this step
        self._memo: dict[tuple[float, float, float, float, float | None],
                         tuple[float | None, bool]] = {}
        #: :meth:`_coarse_valid_s`, with the same keys
        self._coarse: dict[tuple[float, float, float, float, float | None],
                           tuple[float | None, float | None, bool]] = {}

    def _forget(self) -> None:
        """Drop the memos (the bands have changed)."""
        self._edge_cache.clear()
        self._gap_cache.clear()
        self._clear = {}
        self._memo = {}
        self._coarse = {}

    def _max_valid_s(self, window: RouteWindow, e: _Extent, s_from: float, s_to: float,
                     edge_lat: float | None) -> tuple[float | None, bool]:
        """Largest ``s`` in ``(s_from, s_to]`` before the first violation; and whether one was found.

        Returns ``(None, True)`` when even the first sample beyond ``s_from`` is invalid.
        Validity at a sample does not depend on the window, so samples found valid by an
        earlier call with the same ``(e, s_from, edge_lat)`` are not evaluated again (the
        planner waits through many window steps for the full traversal's position). The
        rules read an extent only through its lateral range and ``edge_lat``, so the two
        directions of one range share their search (memoised until the next commitment).
        """
        memo_key = (e.lo_m, e.hi_m, s_from, s_to, edge_lat)
        memo = self._memo.get(memo_key)
        if memo is None:
            lo, hi, found = self._coarse_valid_s(window, e, s_from, s_to, edge_lat)
            memo = ((lo, found) if hi is None or lo is None
                    else (self._refine(window, e, lo, hi, edge_lat), True))
            self._memo[memo_key] = memo
        return memo

    def _coarse_valid_s(self, window: RouteWindow, e: _Extent, s_from: float, s_to: float,
                        edge_lat: float | None) -> tuple[float | None, float | None, bool]:
        """The sampled stage of :meth:`_max_valid_s`, memoised like it.

        ``(s, None, found)`` when the samples settle the answer, else ``(lo, hi, True)``: a
        bracket of the first violation (``lo`` valid).
        """
        memo_key = (e.lo_m, e.hi_m, s_from, s_to, edge_lat)
        memo = self._coarse.get(memo_key)
        if memo is None:
            memo = self._coarse[memo_key] = self._sample_valid_s(window, e, s_from, s_to,
                                                                  edge_lat)
        return memo

    def _sample_valid_s(self, window: RouteWindow, e: _Extent, s_from: float, s_to: float,
                        edge_lat: float | None) -> tuple[float | None, float | None, bool]:
        """:meth:`_coarse_valid_s` without the memo: the rules on the ``step_m`` grid."""
        step = self.step_m
        regular = np.arange(s_from + step, s_to, step)
        grid = np.append(regular, s_to)
        grid = grid[grid > s_from + 1e-9]
        key = (e.lo_m, e.hi_m, s_from, edge_lat)
        clear = self._clear.get(key)
        if clear is not None:
            grid = grid[grid >= clear]  # keeps `clear` itself: the valid point before a violation
        if grid.size == 0:
            return None, None, False
        g = self._first_violation(window, grid, e, edge_lat)
        bad = np.flatnonzero(g > 0.0)
        if bad.size == 0:
            if regular.size:
                self._clear[key] = float(regular[-1])
            return float(grid[-1]), None, False
        k = int(bad[0])
        hi = float(grid[k])
        lo = float(grid[k - 1]) if k > 0 else s_from
        if k == 0:
            g_lo = float(self._excess(window, np.array([lo + 1e-9]), e, edge_lat)[0])
            if g_lo > 0.0:
                return None, None, True
            lo = lo + 1e-9
        return lo, hi, True

    def _first_violation(self, window: RouteWindow, grid: FloatArray, e: _Extent,
                         edge_lat: float | None) -> FloatArray:
        """:meth:`_excess` on ``grid``, in parts of growing size up to the first violation.

        The values are those of one call on the whole grid (its largest position sets the
        sample density); after a part with a violation the rest is ``+inf`` (not evaluated).
        """
        out = np.full(grid.shape, np.inf)
        s_max = float(grid[-1])
        a, size = 0, _FIRST_PART
        while a < grid.size:
            b = min(grid.size, a + size)
            out[a:b] = self._excess(window, grid[a:b], e, edge_lat, s_max)
            if np.any(out[a:b] > 0.0):
                break
            a, size = b, 2 * size
        return out

    def _refine(self, window: RouteWindow, e: _Extent, lo: float, hi: float,
                edge_lat: float | None) -> float:
        """The last valid position in the bracket ``[lo, hi]`` (Brent's method, then a step back)."""
        def fn(x: float) -> float:
            return float(self._excess(window, np.array([x]), e, edge_lat)[0])

        try:
            s_star = brentq(fn, lo, hi, xtol=1e-6, rtol=1e-12)
        except ValueError:
            s_star = lo
        # step back onto the valid side of the root
        while fn(s_star) > 0.0 and s_star > lo:
            s_star = max(lo, s_star - 1e-6)
        return float(s_star)

    def _excess_outside(self, window: RouteWindow, s_end: float) -> float:
        """Violation of the f/2 rule of every band against the normal at ``s_end`` [m]."""
        f = self._f
        h = 0.5 * self._w
        p, _t, n = window.frame(np.array([s_end]))
        g = -np.inf
        k = self.edge_samples
        for band in self._bands:
            pj, tj, nj = self._frame1(window, band.s_m)
            for lat in (band.lo_m, band.hi_m):
                g = max(g, float(np.linalg.norm(p[0] + lat * n[0] - pj[0] - lat * nj[0])) - f / 2)
            for edge in (-h, h):
                if abs(edge - (band.lo_m if edge < 0 else band.hi_m)) > _LAT_TOL * self._w:
                    continue
                sig = band.s_m + (np.arange(1, k + 1) / k) * (s_end - band.s_m)
                pe, _te, ne = window.frame(sig)
                q = pe + edge * ne
                g = max(g, float(np.abs((q - pj[0]) @ tj[0]).max()) - f / 2)
        return g


class _TrimmedRun(_Search):
    """One trimmed plan in progress: the greedy choice of the next traversal, and its state."""

    def __init__(self, w: float, f: float, overshoot: float, edge_samples: int, side: float,
                 trim_step_m: float, step_m: float) -> None:
        super().__init__(w, f, overshoot, edge_samples, step_m)
        self._trim_step_m = trim_step_m
        self._lat_uav = side * self._hf
        self._pos_uav: FloatArray | None = None
        self._done = False
        self._extents = self._make_extents()

    def update(self, window: RouteWindow) -> list[Commitment]:
        """Commit every traversal the window already determines (Algorithm 1, steps 2–5)."""
        if self._done:
            return []
        out: list[Commitment] = []
        stalled = 0
        while not self._done:
            s_before = self._s_last
            step = self._next(window)
            if step is None:
                break
            out.extend(step)
            moved = s_before is None or self._s_last is None or self._s_last > s_before + 1e-6
            stalled = 0 if moved else stalled + 1
            if stalled > _MAX_STALLED:
                raise SolverError(f"trimmed planner: no progress at route position "
                                  f"{self._s_last:.3f} m after {stalled} traversals "
                                  "(a bug: please report the route)")
        return out

    def _make_extents(self) -> list[_Extent]:
        hf0 = 0.5 * (self._w - self._f)
        hf = self._hf
        step = self._trim_step_m
        pairs = [(-hf, hf)]
        if step < self._w:
            n = int(np.floor(2 * hf0 / step + 1e-9))
            trims = [-hf0 + k * step for k in range(1, n + 1) if -hf0 + k * step < hf0 - 1e-9]
            pairs += [(-hf, t) for t in trims] + [(t, hf) for t in trims]
        return [_Extent(lo, hi, fw) for lo, hi in pairs for fw in (True, False)]

    def _at_edge(self, lat: float) -> bool:
        """True if ``lat`` is the lateral of a traversal's edge end (``±_hf``)."""
        return abs(abs(lat) - self._hf) <= _LAT_TOL * self._w

    def _edge_lat(self, e: _Extent) -> float | None:
        """Lateral of the edge-following transit to ``e``'s start, if one is flown."""
        if self._s_last is None:
            return None
        if abs(e.start_m - self._lat_uav) <= _LAT_TOL * self._w and self._at_edge(e.start_m):
            return e.start_m
        return None

    def _connection(self, window: RouteWindow, e: _Extent, s: float) -> ArcPath | None:
        """The flight from the UAV's position to the start of ``e`` at ``s`` (None: none needed)."""
        assert self._s_last is not None and self._pos_uav is not None
        p, _t, n = window.frame(np.array([s]))
        start = p[0] + e.start_m * n[0]
        if abs(e.start_m - self._lat_uav) <= _LAT_TOL * self._w and s > self._s_last + 1e-9:
            try:
                return window.subpath(self._s_last, s).offset(e.start_m)
            except RouteError:  # outside ℙ: the parallel curve has a cusp; go straight
                pass
        if np.hypot(*(start - self._pos_uav)) <= 1e-9:
            return None
        return ArcPath.line(self._pos_uav, start)

    def _traversal(self, window: RouteWindow, e: _Extent, s: float) -> ArcPath:
        p, _t, n = window.frame(np.array([s]))
        return ArcPath.line(p[0] + e.start_m * n[0], p[0] + e.end_m * n[0])

    def _commit(self, window: RouteWindow, e: _Extent, s: float) -> list[Commitment]:
        out: list[Commitment] = []
        # the choice compared candidates whose positions were searched up to the window's
        # end, so it needed the whole window, not just the route up to s
        info = max(s, window.known_m)
        if self._s_last is not None:
            conn = self._connection(window, e, s)
            if conn is not None:
                out.append(Commitment(conn, "transit", info, s))
        trav = self._traversal(window, e, s)
        out.append(Commitment(trav, "traversal", info, s))
        c_lo, c_hi = self._coverage(e)
        kept = [b for b, inside in self._split(c_lo, c_hi) if not inside]
        half_f = 0.5 * self._f
        new = _Band(c_lo, c_hi, s, rect_lo_m=e.lo_m - half_f, rect_hi_m=e.hi_m + half_f)
        self._bands = sorted([*kept, new], key=lambda b: b.lo_m)
        self._s_last = s
        self._forget()
        self._lat_uav = e.end_m
        x, y, _h = trav.end_pose()
        self._pos_uav = np.array([x, y])
        return out

    def _finished(self, window: RouteWindow, end_m: float) -> bool:
        """True when every band's last swath reaches the route end (a virtual line at ``end_m``)."""
        if any(b.virtual for b in self._bands):
            return False
        if self._excess_outside(window, end_m) > 0.0:
            return False
        s_a = 0.0 if self._s_last is None else self._s_last
        return float(self._gap(window, s_a, np.array([end_m]), None, None, None)[0]) <= 0.0

    def _frontier_after(self, window: RouteWindow, e: _Extent, s: float) -> float:
        c_lo, c_hi = self._coverage(e)
        kept = [b for b, inside in self._split(c_lo, c_hi) if not inside]
        strip = e.end_m if self._at_edge(e.end_m) else None
        return self._frontier(window, [*kept, _Band(c_lo, c_hi, s)], strip)

    def _next(self, window: RouteWindow) -> list[Commitment] | None:
        """The next traversal (with its transit), or None if the window does not fix it yet."""
        known = window.known_m
        complete = window.is_complete
        s_from = 0.0 if self._s_last is None else self._s_last
        if complete and self._s_last is not None and self._finished(window, known):
            self._done = True
            return None
        if known <= s_from + 1e-9:
            if complete:  # zero-length remainder
                self._done = True
            return None
        full = [e for e in self._extents if e.lo_m < 0 < e.hi_m
                and abs(e.hi_m - e.lo_m - 2.0 * self._hf) <= _LAT_TOL * self._w]
        # the full traversal reaches farthest; wait until the window fixes its position
        if self._s_last is None:
            start_lat = self._lat_uav
            full = [e for e in full if abs(e.start_m - start_lat) <= _LAT_TOL * self._w]
            candidates = full
        else:
            candidates = self._extents
        for e in full:
            _s, _hi, found = self._coarse_valid_s(window, e, s_from, known, self._edge_lat(e))
            if not found and not complete:
                return None
        strip_now = (self._lat_uav if self._s_last is not None and self._at_edge(self._lat_uav)
                     else None)
        frontier_now = self._frontier(window, self._bands, strip_now)
        if complete and self._s_last is not None:
            choices, finals = self._evaluate_all(window, candidates, s_from, known, frontier_now)
        else:
            choices, finals = self._evaluate_pruned(window, candidates, s_from, known,
                                                    frontier_now), []
        if finals:  # the plan can end here: with the cheapest final traversal
            _cost, s_fin, e_fin = min(finals, key=lambda x: x[0])
            out = self._commit(window, e_fin, s_fin)
            # a final traversal reaches the route end by construction; ending here (rather
            # than asking _finished again) keeps the plan finite even if the two tests
            # disagree: a stricter _finished once made the planner commit the same final
            # traversal forever
            self._done = True
            return out
        if not choices:
            # cannot advance with any extent: fall back to Algorithm 1's rule for a full
            # traversal at the smallest useful step (never happens for routes in ℙ)
            e = full[0] if full else self._extents[0]
            s_e = min(known, s_from + self.step_m)
            return self._commit(window, e, s_e)
        useful = [c for c in choices if c.advance_m > 1e-9] or choices
        best = min(useful, key=lambda c: (c.cost_m / max(c.advance_m, 1e-12), -c.advance_m))
        return self._commit(window, best.extent, best.s_m)

    def _choice(self, window: RouteWindow, e: _Extent, s_e: float, frontier_now: float
                ) -> _Choice:
        """Candidate ``e`` at ``s_e``: its flight (transit + traversal) and its advance."""
        conn = (self._connection(window, e, s_e) if self._s_last is not None else None)
        cost = (0.0 if conn is None else conn.total_length) + (e.hi_m - e.lo_m)
        return _Choice(e, s_e, cost, self._frontier_after(window, e, s_e) - frontier_now)

    def _evaluate_all(self, window: RouteWindow, candidates: list[_Extent], s_from: float,
                      known: float, frontier_now: float
                      ) -> tuple[list[_Choice], list[tuple[float, float, _Extent]]]:
        """Every candidate at its exact position, and those that can end the plan.

        For a complete window: ``(choices, finals)``, a final as ``(flight, position, extent)``.
        """
        choices: list[_Choice] = []
        finals: list[tuple[float, float, _Extent]] = []
        for e in candidates:
            s_e, _found = self._max_valid_s(window, e, s_from, known, self._edge_lat(e))
            if s_e is None:
                continue
            s_fin = self._final_position(window, e, s_from, s_e, known)
            if s_fin is not None:
                c_fin = self._connection(window, e, s_fin)
                finals.append(((0.0 if c_fin is None else c_fin.total_length)
                               + (e.hi_m - e.lo_m), s_fin, e))
                continue
            choices.append(self._choice(window, e, s_e, frontier_now))
        return choices, finals

    def _evaluate_pruned(self, window: RouteWindow, candidates: list[_Extent], s_from: float,
                         known: float, frontier_now: float) -> list[_Choice]:
        """The candidates the choice of :meth:`_next` needs, each at its exact position.

        The same choice as with every candidate refined, with fewer refinements: a candidate
        whose sampled stage leaves a bracket ``[lo, hi]`` gets a lower bound of its score
        (:meth:`_score_bound`); those are refined best bound first, and once a refined
        candidate's score is below a bound, that candidate and every later one cannot be
        chosen and are left out. The list keeps the candidates' order (ties go to the first).
        """
        exact: list[tuple[int, _Choice]] = []
        pending: list[tuple[float, int, _Extent]] = []
        for i, e in enumerate(candidates):
            lo, hi, _found = self._coarse_valid_s(window, e, s_from, known, self._edge_lat(e))
            if lo is None:
                continue
            bound = (None if hi is None or not _PRUNE
                     else self._score_bound(window, e, lo, hi, frontier_now))
            if hi is None:
                exact.append((i, self._choice(window, e, lo, frontier_now)))
            elif bound is None:  # no bound: refine it now
                s_e, _ = self._max_valid_s(window, e, s_from, known, self._edge_lat(e))
                if s_e is not None:
                    exact.append((i, self._choice(window, e, s_e, frontier_now)))
            else:
                pending.append((bound, i, e))
        best = min((c.cost_m / max(c.advance_m, 1e-12) for _i, c in exact
                    if c.advance_m > 1e-9), default=np.inf)
        for bound, i, e in sorted(pending, key=lambda x: (x[0], x[1])):
            if bound > best * (1.0 + 1e-9):
                break  # its score, and every later one's, is above the best refined score
            s_e, _ = self._max_valid_s(window, e, s_from, known, self._edge_lat(e))
            if s_e is None:
                continue
            c = self._choice(window, e, s_e, frontier_now)
            exact.append((i, c))
            if c.advance_m > 1e-9:
                best = min(best, c.cost_m / max(c.advance_m, 1e-12))
        return [c for _i, c in sorted(exact, key=lambda x: x[0])]

    def _score_bound(self, window: RouteWindow, e: _Extent, lo: float, hi: float,
                     frontier_now: float) -> float | None:
        """A lower bound of ``flight / advance`` of candidate ``e`` anywhere in ``[lo, hi]``.

        ``inf`` when its advance cannot exceed 1e-9 there (not a useful choice); None when the
        curvature changes inside the bracket (no bound is taken). With the curvature ``κ``
        constant, the start of ``e`` moves at ``|1 − κ·l| <= 1 + |κ|·|l|`` per metre, so the
        transit (at least its chord from the UAV) is at least the chord at ``lo`` less that
        times ``hi − lo``; and the predicted frontier of :meth:`_frontier_after` is a minimum of
        terms constant or ``s + const`` in ``s``, so the advance is at most that at ``hi``.
        """
        sub = window.subpath(lo, hi)
        k = float(sub.curvature[0])
        if np.any(sub.curvature != k) or float(window.curvature(np.array([hi]))[0]) != k:
            return None
        trav = e.hi_m - e.lo_m
        if self._s_last is None or self._pos_uav is None:
            cost_lb = trav
        else:
            p, _t, n = window.frame(np.array([lo]))
            chord = float(np.hypot(*(p[0] + e.start_m * n[0] - self._pos_uav)))
            rate = 1.0 + abs(k) * abs(e.start_m)
            cost_lb = max(0.0, chord - rate * (hi - lo)) + trav
        adv_ub = self._frontier_after(window, e, hi) - frontier_now
        if adv_ub <= 1e-9:
            return np.inf
        return cost_lb / adv_ub

    def _final_position(self, window: RouteWindow, e: _Extent, s_from: float, s_max: float,
                        end_m: float) -> float | None:
        """Position of a full traversal that finishes the plan, if one in ``(s_from, s_max]`` does.

        The smallest valid position whose swath reaches the route end on both edges.
        """
        if e.hi_m - e.lo_m < 2.0 * self._hf - _LAT_TOL * self._w:
            return None
        half_f = 0.5 * self._f
        h = 0.5 * self._w

        def reach(x: float) -> float:
            p, _t, n = window.frame(np.array([x, end_m]))
            corners = max(float(np.linalg.norm(p[1] + lat * n[1] - p[0] - lat * n[0]))
                          for lat in (-h, h)) - half_f
            xs = np.array([x])
            return max(corners, float(self._gap(window, x, np.array([end_m]), xs, e, None)[0]))

        if reach(s_max) > 0.0:
            return None
        lo = s_from + 1e-9
        if reach(lo) <= 0.0:
            return lo
        return min(s_max, float(brentq(reach, lo, s_max, xtol=1e-10)) + 1e-9)
