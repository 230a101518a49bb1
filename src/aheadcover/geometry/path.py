"""Piecewise constant-curvature paths (straight lines and circular arcs).

:class:`ArcPath` is the one geometric value type shared by ground-vehicle routes
(:class:`aheadcover.geometry.route.Route`, which adds smoothness and the normal
frame) and UAV plans (:class:`aheadcover.plans.plan.Plan`, which adds timing).
Each piece starts at a pose ``(x0, y0, heading0)`` and has a constant signed
curvature ``kappa`` (positive = turning left) and a length. Positions are
evaluated in closed form, vectorised over arrays of arc length ``s``.

Pieces need not join smoothly: a UAV plan has corners where a traversal meets a
transit. Positions are continuous by construction only when built with
:meth:`ArcPath.from_lengths_curvatures`; :meth:`ArcPath.from_pieces` accepts
arbitrary poses and checks position continuity.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import RouteError
from aheadcover.limits import MAX_SPLIT_PIECES

FloatArray = NDArray[np.float64]

#: Tolerance on position continuity between consecutive pieces [m].
JOIN_TOL_M = 1e-6
#: ``np.sinc``'s stand-in for 0 (its machine epsilon), so that :meth:`ArcPath.frame` matches it.
_EPS = float(np.finfo(float).eps)


def chord_factor(kappa_ds: FloatArray) -> FloatArray:
    """Return ``sin(a/2)/(a/2)`` for ``a = kappa*ds``, stable at ``a -> 0``."""
    return np.sinc(kappa_ds / (2.0 * np.pi))


def advance(
    x0: ArrayLike, y0: ArrayLike, h0: ArrayLike, kappa: ArrayLike, ds: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Pose after travelling ``ds`` [m] on a constant-curvature piece from ``(x0, y0, h0)``.

    Closed form through the chord: the chord length is ``ds*sinc`` and its
    direction is the mean heading, which is exact for arcs and lines alike.
    """
    x0 = np.asarray(x0, dtype=float)
    y0 = np.asarray(y0, dtype=float)
    h0 = np.asarray(h0, dtype=float)
    kappa = np.asarray(kappa, dtype=float)
    ds = np.asarray(ds, dtype=float)
    a = kappa * ds
    chord = ds * chord_factor(a)
    hm = h0 + 0.5 * a
    return x0 + chord * np.cos(hm), y0 + chord * np.sin(hm), h0 + a


@dataclass(frozen=True, eq=False)
class ArcPath:
    """A sequence of constant-curvature pieces.

    Parameters
    ----------
    x0, y0 : (n,) arrays
        Start position of each piece [m].
    heading0 : (n,) array
        Start heading of each piece [rad], counter-clockwise from +x.
    curvature : (n,) array
        Signed curvature of each piece [1/m], positive turning left.
    length : (n,) array
        Length of each piece [m], all > 0.
    """

    x0: FloatArray
    y0: FloatArray
    heading0: FloatArray
    curvature: FloatArray
    length: FloatArray
    s0: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        arrays = [np.ascontiguousarray(a, dtype=float) for a in
                  (self.x0, self.y0, self.heading0, self.curvature, self.length)]
        n = arrays[0].shape
        if len(n) != 1 or n[0] == 0 or any(a.shape != n for a in arrays):
            raise RouteError("a path needs at least one piece and equally long piece arrays")
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise RouteError("path pieces contain NaN or infinite values")
        if np.any(arrays[4] <= 0.0):
            raise RouteError("every path piece must have positive length")
        for name, a in zip(("x0", "y0", "heading0", "curvature", "length"), arrays, strict=True):
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        s0 = np.concatenate([[0.0], np.cumsum(arrays[4])[:-1]])
        s0.setflags(write=False)
        object.__setattr__(self, "s0", s0)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_lengths_curvatures(
        cls,
        lengths: ArrayLike,
        curvatures: ArrayLike,
        start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> ArcPath:
        """Build a continuous, smooth path from piece lengths [m] and curvatures [1/m]."""
        lengths = np.asarray(lengths, dtype=float).ravel()
        curvatures = np.asarray(curvatures, dtype=float).ravel()
        if lengths.shape != curvatures.shape or lengths.size == 0:
            raise RouteError("need equally many (>= 1) piece lengths and curvatures")
        if np.any(~np.isfinite(lengths)) or np.any(lengths <= 0):
            raise RouteError("piece lengths must be finite and > 0")
        x, y, h = (np.empty(lengths.size) for _ in range(3))
        # heading is exact by cumulative sum; positions by chained chords
        h[:] = start[2] + np.concatenate([[0.0], np.cumsum(lengths * curvatures)[:-1]])
        a = lengths * curvatures
        chord = lengths * chord_factor(a)
        hm = h + 0.5 * a
        dx = chord * np.cos(hm)
        dy = chord * np.sin(hm)
        x[:] = start[0] + np.concatenate([[0.0], np.cumsum(dx)[:-1]])
        y[:] = start[1] + np.concatenate([[0.0], np.cumsum(dy)[:-1]])
        return cls(x, y, h, curvatures, lengths)

    @classmethod
    def from_pieces(cls, pieces: Sequence[ArcPath]) -> ArcPath:
        """Concatenate paths; consecutive paths must join in position (corners allowed)."""
        pieces = [p for p in pieces if p is not None]
        if not pieces:
            raise RouteError("cannot concatenate zero paths")
        for a, b in itertools.pairwise(pieces):
            ex, ey, _ = a.end_pose()
            if np.hypot(ex - b.x0[0], ey - b.y0[0]) > 1e3 * JOIN_TOL_M * max(1.0, a.total_length):
                raise RouteError("concatenated paths do not join in position")
        cat = [np.concatenate([getattr(p, n) for p in pieces])
               for n in ("x0", "y0", "heading0", "curvature", "length")]
        return cls(*cat)

    @classmethod
    def line(cls, p0: ArrayLike, p1: ArrayLike) -> ArcPath:
        """A straight segment from ``p0`` to ``p1`` (distinct points)."""
        p0 = np.asarray(p0, dtype=float)
        p1 = np.asarray(p1, dtype=float)
        d = p1 - p0
        length = float(np.hypot(d[0], d[1]))
        if not length > 0:
            raise RouteError("a line needs two distinct points")
        return cls(np.array([p0[0]]), np.array([p0[1]]), np.array([np.arctan2(d[1], d[0])]),
                   np.array([0.0]), np.array([length]))

    # ------------------------------------------------------------------ queries
    @property
    def n_pieces(self) -> int:
        """Number of pieces (lines and arcs)."""
        return int(self.length.size)

    @property
    def total_length(self) -> float:
        """Total arc length [m]."""
        return float(self.s0[-1] + self.length[-1])

    def piece_index(self, s: ArrayLike) -> NDArray[np.intp]:
        """Index of the piece containing arc length ``s`` (clipped to the first/last piece)."""
        idx = np.searchsorted(self.s0, np.asarray(s, dtype=float), side="right") - 1
        return np.clip(idx, 0, self.n_pieces - 1)

    def pose(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position and heading at arc length ``s`` [m] (vectorised).

        Outside ``[0, total_length]`` the first/last piece is extended.
        """
        s = np.asarray(s, dtype=float)
        i = self.piece_index(s)
        ds = s - self.s0[i]
        return advance(self.x0[i], self.y0[i], self.heading0[i], self.curvature[i], ds)

    def frame(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, unit tangent and unit left normal at ``s`` (each ``(..., 2)``).

        The same arithmetic as :meth:`pose` (:func:`advance`, :func:`chord_factor`) fused into
        one pass: the planners ask for frames of a few points tens of thousands of times per
        plan, where numpy's per-call overhead, not the arithmetic, is the cost. The values are
        bit-identical (``tests/geometry/test_path.py``).
        """
        return _fused_frame(self, s)

    def position(self, s: ArrayLike) -> FloatArray:
        """``(..., 2)`` positions at arc length ``s`` [m]."""
        x, y, _ = self.pose(s)
        return np.stack([x, y], axis=-1)

    def heading(self, s: ArrayLike) -> FloatArray:
        """Heading [rad] at arc length ``s``."""
        s = np.asarray(s, dtype=float)
        i = self.piece_index(s)
        h: FloatArray = self.heading0[i] + self.curvature[i] * (s - self.s0[i])
        return h

    def curvature_at(self, s: ArrayLike) -> FloatArray:
        """Signed curvature [1/m] at arc length ``s`` (right-continuous at piece joins)."""
        return self.curvature[self.piece_index(s)]

    def end_pose(self) -> tuple[float, float, float]:
        """Pose ``(x, y, heading)`` at the end of the path."""
        x, y, h = advance(self.x0[-1], self.y0[-1], self.heading0[-1], self.curvature[-1],
                          self.length[-1])
        return float(x), float(y), float(h)

    def start_pose(self) -> tuple[float, float, float]:
        """Pose ``(x, y, heading)`` at the start of the path."""
        return float(self.x0[0]), float(self.y0[0]), float(self.heading0[0])

    def piece_ends(self) -> FloatArray:
        """``(n, 3)`` end pose of every piece."""
        x, y, h = advance(self.x0, self.y0, self.heading0, self.curvature, self.length)
        return np.stack([x, y, h], axis=-1)

    def sample(self, max_spacing_m: float) -> FloatArray:
        """Arc-length stations covering every piece with spacing <= ``max_spacing_m``.

        Piece joins are always included, so corners are sampled exactly.
        """
        n_sub = np.maximum(1, np.ceil(self.length / max_spacing_m).astype(np.int64))
        total = int(n_sub.sum())
        piece = np.repeat(np.arange(self.n_pieces), n_sub)
        start = np.cumsum(n_sub) - n_sub
        k = np.arange(total) - np.repeat(start, n_sub)
        s = self.s0[piece] + self.length[piece] * k / n_sub[piece]
        return np.concatenate([s, [self.total_length]])

    def subpath(self, s_a: float, s_b: float) -> ArcPath:
        """The part of the path between arc lengths ``s_a < s_b`` (within the path)."""
        L = self.total_length
        s_a = max(0.0, float(s_a))
        s_b = min(L, float(s_b))
        if not s_b > s_a:
            raise RouteError(f"empty sub-path [{s_a}, {s_b}]")
        ends = self.s0 + self.length
        i0 = int(self.piece_index(s_a))
        i1 = int(np.searchsorted(self.s0, s_b, side="left") - 1)
        i1 = max(i0, min(i1, self.n_pieces - 1))
        idx = np.arange(i0, i1 + 1)
        a = np.maximum(self.s0[idx], s_a)
        b = np.minimum(ends[idx], s_b)
        keep = b - a > 1e-12
        idx, a, b = idx[keep], a[keep], b[keep]
        if idx.size == 0:
            raise RouteError(f"empty sub-path [{s_a}, {s_b}]")
        x, y, h = advance(self.x0[idx], self.y0[idx], self.heading0[idx], self.curvature[idx],
                          a - self.s0[idx])
        return ArcPath(x, y, h, self.curvature[idx].copy(), b - a)

    def reversed(self) -> ArcPath:
        """The same curve flown backwards."""
        ends = self.piece_ends()[::-1]
        return ArcPath(ends[:, 0].copy(), ends[:, 1].copy(), ends[:, 2] + np.pi,
                       -self.curvature[::-1], self.length[::-1].copy())

    def offset(self, lateral_m: float) -> ArcPath:
        """The parallel curve at signed lateral offset ``lateral_m`` (left positive).

        Each piece of curvature ``k`` maps to a piece of curvature ``k/(1-k*l)`` and
        length ``len*(1-k*l)``. Raises :class:`RouteError` where ``1 - k*l <= 0``
        (the offset curve would have a cusp).
        """
        lat = float(lateral_m)
        factor = 1.0 - self.curvature * lat
        if np.any(factor <= 1e-12):
            raise RouteError("offset curve has a cusp: curvature too high for this offset")
        nx = -np.sin(self.heading0)
        ny = np.cos(self.heading0)
        return ArcPath(self.x0 + lat * nx, self.y0 + lat * ny, self.heading0.copy(),
                       self.curvature / factor, self.length * factor)

    def offset_clipped(self, lateral_m: float) -> ArcPath | None:
        """:meth:`offset`, with every piece too tight for it replaced by the chord of its ends.

        A piece with ``1 - k*l <= 0`` (a turn tighter than the offset, on its inner side) has
        no parallel curve; its offset ends — the points ``l`` beside its two ends — are joined
        by a straight line instead (dropped where they coincide), so the curve stays
        continuous. None if nothing is left (every piece collapsed to one point).
        """
        lat = float(lateral_m)
        factor = 1.0 - self.curvature * lat
        if np.all(factor > 1e-12):
            return self.offset(lat)
        ends = self.piece_ends()
        starts = np.stack([self.x0, self.y0, self.heading0], axis=-1)
        pieces: list[ArcPath] = []
        for i in range(self.n_pieces):
            if factor[i] > 1e-12:
                pieces.append(ArcPath(self.x0[i:i + 1] - lat * np.sin(self.heading0[i:i + 1]),
                                      self.y0[i:i + 1] + lat * np.cos(self.heading0[i:i + 1]),
                                      self.heading0[i:i + 1].copy(),
                                      self.curvature[i:i + 1] / factor[i],
                                      self.length[i:i + 1] * factor[i]))
                continue
            a = starts[i, :2] + lat * np.array([-np.sin(starts[i, 2]), np.cos(starts[i, 2])])
            b = ends[i, :2] + lat * np.array([-np.sin(ends[i, 2]), np.cos(ends[i, 2])])
            if float(np.hypot(*(b - a))) > 1e-9:
                pieces.append(ArcPath.line(a, b))
        return ArcPath.from_pieces(pieces) if pieces else None

    def bounds(self, pad_m: float = 0.0) -> tuple[float, float, float, float]:
        """Axis-aligned bounding box ``(xmin, ymin, xmax, ymax)`` expanded by ``pad_m``.

        Computed from samples every 1/16 rad of turning (and piece ends), then padded
        by the largest sagitta so it always contains the curve.
        """
        step = np.where(np.abs(self.curvature) > 0, 1.0 / 16 / np.maximum(np.abs(self.curvature),
                                                                          1e-300), np.inf)
        spacing = float(min(np.min(step), self.total_length))
        pts = self.position(self.sample(max(spacing, 1e-3)))
        sag = float(np.max(np.abs(self.curvature))) * spacing**2 / 8.0
        pad = pad_m + sag
        return (float(pts[:, 0].min() - pad), float(pts[:, 1].min() - pad),
                float(pts[:, 0].max() + pad), float(pts[:, 1].max() + pad))

    def simplified(self, tol_m: float = 0.002) -> ArcPath:
        """The path with runs of tangent-continuous pieces merged within ``tol_m`` [m].

        See :func:`simplify_path`.
        """
        return simplify_path(self, tol_m)

    def split_for_raster(self, max_turn_rad: float, max_len_m: float) -> ArcPath:
        """Same curve with pieces subdivided to turn <= ``max_turn_rad`` and be <= ``max_len_m``."""
        return self.split_with_parent(max_turn_rad, max_len_m)[0]

    def split_with_parent(self, max_turn_rad: float, max_len_m: float
                          ) -> tuple[ArcPath, NDArray[np.intp]]:
        """:meth:`split_for_raster` plus the index of the original piece of every new piece."""
        n_t = np.ceil(np.abs(self.curvature) * self.length / max_turn_rad)
        n_l = np.ceil(self.length / max_len_m)
        n_float = np.maximum(1.0, np.maximum(n_t, n_l))
        total = float(n_float.sum())
        if not total <= MAX_SPLIT_PIECES:  # before any allocation (also catches inf/nan)
            turn = float(np.sum(np.abs(self.curvature) * self.length))
            raise RouteError(
                f"this path would be split into {total:.3g} pieces (at most "
                f"{MAX_SPLIT_PIECES:,}): it turns {turn:.3g} rad over {self.total_length:.3g} m "
                f"(curvature up to {float(np.max(np.abs(self.curvature))):.3g} 1/m); "
                "a ground vehicle's route turns far less")
        n_sub = n_float.astype(np.int64)
        piece = np.repeat(np.arange(self.n_pieces), n_sub)
        if np.all(n_sub == 1):
            return self, piece
        start = np.cumsum(n_sub) - n_sub
        k = np.arange(int(n_sub.sum())) - np.repeat(start, n_sub)
        sub_len = self.length[piece] / n_sub[piece]
        ds = sub_len * k
        x, y, h = advance(self.x0[piece], self.y0[piece], self.heading0[piece],
                          self.curvature[piece], ds)
        return ArcPath(x, y, h, self.curvature[piece].copy(), sub_len), piece


def _fused_frame(path: ArcPath, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:meth:`ArcPath.frame`: :meth:`ArcPath.pose` and the tangent/normal in one pass."""
    s = np.asarray(s, dtype=float)
    i = np.searchsorted(path.s0, s, side="right") - 1
    i = np.minimum(np.maximum(i, 0), path.length.size - 1)
    ds = s - path.s0[i]
    h0 = path.heading0[i]
    a = path.curvature[i] * ds
    xs = np.pi * (a / (2.0 * np.pi))  # np.sinc(a / 2π), inlined
    y = np.where(xs, xs, _EPS)
    chord = ds * (np.sin(y) / y)
    hm = h0 + 0.5 * a
    h = h0 + a
    out = np.empty((3, *s.shape, 2))
    out[0, ..., 0] = path.x0[i] + chord * np.cos(hm)
    out[0, ..., 1] = path.y0[i] + chord * np.sin(hm)
    c, si = np.cos(h), np.sin(h)
    out[1, ..., 0] = c
    out[1, ..., 1] = si
    out[2, ..., 0] = -si
    out[2, ..., 1] = c
    return out[0], out[1], out[2]


def simplify_path(path: ArcPath, tol_m: float = 0.002) -> ArcPath:
    """Merge runs of tangent-continuous pieces into single arcs within ``tol_m`` [m].

    A run of pieces is replaced by one arc of the same total length and total
    turning (so headings at run ends are exact) when the merged arc stays within
    ``tol_m`` of the original at every original piece join. Corners are kept.
    Greedy, longest run first from the start; O(n log n) vectorised checks.
    """
    n = path.n_pieces
    if n == 1:
        return path
    ends = path.piece_ends()
    dh = np.angle(np.exp(1j * (path.heading0[1:] - ends[:-1, 2])))
    smooth_join = np.abs(dh) <= 1e-9  # join i (between piece i and i+1) is G1
    turn = path.curvature * path.length
    cum_turn = np.concatenate([[0.0], np.cumsum(turn)])
    cum_len = np.concatenate([[0.0], np.cumsum(path.length)])
    joins = np.concatenate([np.stack([path.x0, path.y0], -1), ends[-1:, :2]])  # n+1 points

    def run_ok(i: int, j: int) -> bool:  # merge pieces i..j-1
        total = cum_len[j] - cum_len[i]
        k = (cum_turn[j] - cum_turn[i]) / total
        ds = cum_len[i + 1:j + 1] - cum_len[i]
        x, y, _ = advance(path.x0[i], path.y0[i], path.heading0[i], k, ds)
        err = np.hypot(x - joins[i + 1:j + 1, 0], y - joins[i + 1:j + 1, 1])
        return bool(np.all(err <= tol_m))

    # max run end allowed by corners: next corner after i
    corner_after = np.full(n + 1, n)
    idx = np.flatnonzero(~smooth_join)
    for c in idx[::-1]:
        corner_after[: c + 1] = np.where(corner_after[: c + 1] > c + 1, c + 1,
                                         corner_after[: c + 1])
    lengths: list[float] = []
    curvs: list[float] = []
    starts: list[int] = []
    i = 0
    while i < n:
        limit = int(corner_after[i])
        good = i + 1
        step = 1
        while good + step <= limit and run_ok(i, good + step):
            good += step
            step *= 2
        step //= 2
        while step >= 1:
            if good + step <= limit and run_ok(i, good + step):
                good += step
            step //= 2
        total = cum_len[good] - cum_len[i]
        starts.append(i)
        lengths.append(float(total))
        curvs.append(float((cum_turn[good] - cum_turn[i]) / total))
        i = good
    if not np.all(smooth_join):
        st = np.asarray(starts)
        return ArcPath(path.x0[st], path.y0[st], path.heading0[st], np.asarray(curvs),
                       np.asarray(lengths))
    # smooth path: rebuild so the pieces join exactly (drift <= runs × tol)
    return ArcPath.from_lengths_curvatures(lengths, curvs, path.start_pose())
