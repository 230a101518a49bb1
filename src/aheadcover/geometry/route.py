"""The ground vehicle's route: a smooth planar path parametrised by arc length.

A :class:`Route` is a continuous, tangent-continuous :class:`ArcPath`: straight
lines and circular arcs. Routes made by the generators are exact; routes read
from polylines are fitted (:meth:`Route.from_polyline`) — never differenced: a dense
polyline becomes the lines, arcs and clothoids it shows
(:func:`aheadcover.geometry.fit.fit_segments`; exact pieces come back to about 1e-6,
a GPS track is smoothed by its own noise level), and sparse waypoint lists get
circular fillets at their corners.

The curvature class of the thesis (ch. 3.2) is ℙ = {c(s) <= 2/w}. A route outside
ℙ — by more than :data:`CURVATURE_TOLERANCE` — is accepted with a
:class:`RouteCurvatureWarning` that names where and by how much.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import ParameterError, RouteError, check_nonnegative, check_positive
from aheadcover.geometry.fit import clean_points, fit_segments
from aheadcover.geometry.path import ArcPath, FloatArray

#: Largest heading jump between consecutive pieces of a route [rad].
HEADING_TOL_RAD = 1e-6
#: Largest |x| or |y| of a polyline fitted to a route [m] (10 000 km: any local-metre route is
#: far inside; beyond it is a file in degrees read as metres, or garbage).
MAX_COORDINATE_M = 1e7
#: Longest route [m] (10 000 km, a quarter of the Earth's circumference).
MAX_ROUTE_LENGTH_M = 1e7
#: Most knots of a spline fit (a guard against a long polyline with a tiny knot spacing).
MAX_SPLINE_KNOTS = 20_000
#: Relative tolerance of the curvature class ℙ: a route is outside it where |c| > (1 + tol)·2/w.
#: A fitted route recovers the radius of an exact arc to about 1e-6 from a 0.5 m polyline
#: with micrometre coordinates, and to about 1e-4 from coordinates rounded to the centimetre;
#: 0.1 % keeps both inside, while any real excess (a 199 m radius at w = 400 m is 0.5 % over)
#: is still reported. docs/planners.md, "Route fitting (issue 21 item 4)".
CURVATURE_TOLERANCE = 1e-3
#: Polyline fitting methods of :meth:`Route.from_polyline`.
POLYLINE_METHODS = ("auto", "segments", "spline", "fillet")


class RouteCurvatureWarning(UserWarning):
    """The route leaves the curvature class ℙ = {c <= 2/w} of thesis ch. 3.2."""


@dataclass(frozen=True)
class CurvatureViolation:
    """A stretch of route whose curvature exceeds the limit.

    Attributes
    ----------
    s_start_m, s_end_m : float
        Arc-length interval of the stretch [m].
    max_curvature_per_m : float
        Largest |curvature| on the stretch [1/m].
    limit_per_m : float
        The limit 2/w [1/m].
    """

    s_start_m: float
    s_end_m: float
    max_curvature_per_m: float
    limit_per_m: float

    @property
    def excess_ratio(self) -> float:
        """How many times the limit the worst curvature is."""
        return self.max_curvature_per_m / self.limit_per_m

    def describe(self) -> str:
        """One line for a message: the stretch [m], its worst curvature and radius, and the limit."""
        return (f"s = {self.s_start_m:.1f}–{self.s_end_m:.1f} m: |curvature| up to "
                f"{self.max_curvature_per_m:.4g} 1/m (radius {1 / self.max_curvature_per_m:.1f} m), "
                f"{self.excess_ratio:.2f}× the limit 2/w = {self.limit_per_m:.4g} 1/m")


class Route:
    """A smooth ground-vehicle route parametrised by arc length ``s`` in ``[0, length_m]``.

    Use the constructors :meth:`straight`, :meth:`from_primitives`,
    :meth:`from_polyline`; or wrap an existing tangent-continuous :class:`ArcPath`.
    """

    __slots__ = ("path",)

    def __init__(self, path: ArcPath) -> None:
        ends = path.piece_ends()
        xy = np.concatenate([np.stack([path.x0, path.y0], axis=1), ends[:, :2]])
        if not np.all(np.isfinite(xy)) or np.any(np.abs(xy) > MAX_COORDINATE_M):
            raise RouteError(f"route pieces must lie within {MAX_COORDINATE_M:g} m of the origin "
                             "(local metres, x east and y north of an origin)")
        if not path.total_length <= MAX_ROUTE_LENGTH_M:
            raise RouteError(f"a route may be at most {MAX_ROUTE_LENGTH_M:g} m long, got "
                             f"{path.total_length:.3g} m")
        if path.n_pieces > 1:
            gap = np.hypot(ends[:-1, 0] - path.x0[1:], ends[:-1, 1] - path.y0[1:])
            if np.any(gap > 1e-6 * max(1.0, path.total_length)):
                raise RouteError("route pieces do not join in position")
            dh = np.angle(np.exp(1j * (path.heading0[1:] - ends[:-1, 2])))
            if np.any(np.abs(dh) > HEADING_TOL_RAD):
                k = int(np.argmax(np.abs(dh)))
                raise RouteError(f"route has a corner of {np.degrees(dh[k]):.3g}° at "
                                 f"s = {path.s0[k + 1]:.1f} m; routes must be smooth "
                                 f"(use Route.from_polyline to fillet corners)")
        self.path = path

    # ---------------------------------------------------------------- constructors
    @classmethod
    def straight(cls, length_m: float, start: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Route:
        """A straight route of ``length_m`` [m] from pose ``start``."""
        length = check_positive("route length", length_m)
        return cls(ArcPath.from_lengths_curvatures([length], [0.0], start))

    @classmethod
    def from_primitives(
        cls,
        primitives: Iterable[tuple[str, float] | tuple[str, float, float]],
        start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> Route:
        """Build from ``("straight", length_m)`` and ``("arc", radius_m, angle_rad)`` items.

        A positive arc angle turns left, a negative one turns right.

        Examples
        --------
        >>> r = Route.from_primitives([("straight", 100.0), ("arc", 200.0, np.pi / 2)])
        >>> round(r.length_m, 3)
        414.159
        """
        lengths: list[float] = []
        curvs: list[float] = []
        for item in primitives:
            kind = item[0]
            if kind == "straight":
                lengths.append(check_positive("straight length", item[1]))
                curvs.append(0.0)
            elif kind == "arc":
                if len(item) != 3:
                    raise RouteError("an arc primitive is ('arc', radius_m, angle_rad)")
                radius = check_positive("arc radius", item[1])
                angle = float(item[2])
                if not np.isfinite(angle) or angle == 0.0:
                    raise RouteError("arc angle must be finite and non-zero")
                lengths.append(radius * abs(angle))
                curvs.append(np.sign(angle) / radius)
            else:
                raise RouteError(f"unknown route primitive {kind!r}, must be 'straight' or 'arc'")
        if not lengths:
            raise RouteError("a route needs at least one primitive")
        return cls(ArcPath.from_lengths_curvatures(lengths, curvs, start))

    @classmethod
    def from_polyline(
        cls,
        points: ArrayLike,
        *,
        method: str = "auto",
        knot_spacing_m: float | None = None,
        fillet_radius_m: float = 50.0,
        piece_length_m: float | None = None,
        noise_m: float | None = None,
    ) -> Route:
        """Fit a smooth route to an ``(N, 2)`` polyline.

        Parameters
        ----------
        points : (N, 2) array_like
            Polyline vertices [m], N >= 2.
        method : {'auto', 'segments', 'spline', 'fillet'}
            ``'segments'``: the lines, arcs and clothoids the points show, fitted by
            least squares to their positions with a model chosen by the noise level
            (:func:`aheadcover.geometry.fit.fit_segments`; for dense polylines and GPS
            tracks). ``'spline'``: least-squares cubic B-spline with knots every
            ``knot_spacing_m`` along the polyline, converted to short arcs (it
            overshoots curvature where a line meets an arc). ``'fillet'``: keep the
            straight legs and replace every corner by a circular arc of
            ``fillet_radius_m`` (shrunk where legs are too short; for sparse waypoint
            lists). ``'auto'`` picks ``'segments'`` for at least 8 points whose median
            spacing is below a quarter of the knot spacing, else ``'fillet'``.
        knot_spacing_m : float, optional
            Spline knot spacing [m]; default ``max(10, 8 × median spacing, length / 20000)``
            (at most :data:`MAX_SPLINE_KNOTS` knots).
        fillet_radius_m : float
            Corner radius for ``'fillet'`` [m].
        piece_length_m : float, optional
            Length of the constant-curvature pieces the spline is converted to [m];
            default ``knot_spacing_m / 10``.
        noise_m : float, optional
            Position noise per axis of the points for ``'segments'`` [m]; default:
            estimated from the points.
        """
        pts = _clean_polyline(points)
        seg = np.hypot(*np.diff(pts, axis=0).T)
        median = float(np.median(seg))
        total = float(seg.sum())
        knots = knot_spacing_m if knot_spacing_m is not None else \
            max(10.0, 8.0 * median, total / MAX_SPLINE_KNOTS)
        knots = check_positive("knot spacing", knots)
        if method == "auto":
            method = "segments" if (median < knots / 4 and pts.shape[0] >= 8) else "fillet"
        if method == "segments":
            noise = None if noise_m is None else check_nonnegative("noise", noise_m)
            try:
                return cls(fit_segments(pts, noise_m=noise).path)
            except RouteError:
                raise
            except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
                raise RouteError(f"could not fit a smooth route to the points: {exc}") from None
        if method == "spline":
            return cls(_spline_path(pts, knots, piece_length_m or knots / 10.0))
        if method == "fillet":
            return cls(_fillet_path(pts, check_positive("fillet radius", fillet_radius_m)))
        raise ParameterError(f"{method!r} is not a valid polyline method, must be one of "
                             + ", ".join(repr(m) for m in POLYLINE_METHODS))

    # ---------------------------------------------------------------- queries
    @property
    def length_m(self) -> float:
        """Route length [m]."""
        return self.path.total_length

    def position(self, s: ArrayLike) -> FloatArray:
        """``(..., 2)`` position at arc length ``s`` [m]."""
        return self.path.position(s)

    def heading(self, s: ArrayLike) -> FloatArray:
        """Heading [rad] at ``s``."""
        return self.path.heading(s)

    def tangent(self, s: ArrayLike) -> FloatArray:
        """``(..., 2)`` unit tangent at ``s``."""
        h = self.heading(s)
        return np.stack([np.cos(h), np.sin(h)], axis=-1)

    def normal(self, s: ArrayLike) -> FloatArray:
        """``(..., 2)`` unit left normal at ``s``."""
        h = self.heading(s)
        return np.stack([-np.sin(h), np.cos(h)], axis=-1)

    def curvature(self, s: ArrayLike) -> FloatArray:
        """Signed curvature [1/m] at ``s`` (positive = turning left)."""
        return self.path.curvature_at(s)

    def frame(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, unit tangent and unit left normal at ``s`` (each ``(..., 2)``)."""
        return self.path.frame(s)

    def max_abs_curvature(self) -> float:
        """Largest |curvature| along the route [1/m]."""
        return float(np.max(np.abs(self.path.curvature)))

    def subroute(self, s_a: float, s_b: float) -> Route:
        """The part of the route between arc lengths ``s_a < s_b`` [m] (within the route)."""
        return Route(self.path.subpath(s_a, s_b))

    def sample(self, spacing_m: float) -> FloatArray:
        """``(N, 2)`` points every ``spacing_m`` [m] or closer (piece joins included)."""
        return self.position(self.path.sample(check_positive("spacing", spacing_m)))

    # ---------------------------------------------------------------- curvature class ℙ
    def curvature_violations(self, width_m: float) -> list[CurvatureViolation]:
        """Stretches where |curvature| > 2/w (thesis ch. 3.2, class ℙ).

        Within the relative :data:`CURVATURE_TOLERANCE` of the limit is inside ℙ.
        """
        limit = 2.0 / check_positive("width", width_m)
        bad = np.abs(self.path.curvature) > limit * (1 + CURVATURE_TOLERANCE)
        out: list[CurvatureViolation] = []
        if not bad.any():
            return out
        idx = np.flatnonzero(bad)
        # group consecutive pieces
        breaks = np.flatnonzero(np.diff(idx) > 1)
        starts = np.concatenate([[0], breaks + 1])
        stops = np.concatenate([breaks, [idx.size - 1]])
        for a, b in zip(starts, stops, strict=True):
            i0, i1 = idx[a], idx[b]
            out.append(CurvatureViolation(
                float(self.path.s0[i0]), float(self.path.s0[i1] + self.path.length[i1]),
                float(np.max(np.abs(self.path.curvature[i0:i1 + 1]))), limit))
        return out

    def check_curvature(self, width_m: float) -> list[CurvatureViolation]:
        """Warn (:class:`RouteCurvatureWarning`) if the route is outside ℙ; return the stretches."""
        v = self.curvature_violations(width_m)
        if v:
            more = f" (and {len(v) - 1} more stretches)" if len(v) > 1 else ""
            worst = max(v, key=lambda c: c.excess_ratio)
            warnings.warn(
                f"route leaves the curvature class P = {{c <= 2/w}} for w = {width_m:g} m at "
                f"{worst.describe()}{more}; the thesis bounds do not apply there",
                RouteCurvatureWarning, stacklevel=2)
        return v

    def __repr__(self) -> str:
        return (f"Route(length_m={self.length_m:.3f}, pieces={self.path.n_pieces}, "
                f"max|curvature|={self.max_abs_curvature():.4g} 1/m)")


# ---------------------------------------------------------------------- polyline fitting
def _clean_polyline(points: ArrayLike) -> NDArray[np.float64]:
    return clean_points(points, MAX_COORDINATE_M)


def _spline_path(pts: NDArray[np.float64], knot_spacing: float, piece_len: float) -> ArcPath:
    """Least-squares cubic spline in chord length, converted to constant-curvature pieces."""
    from scipy.interpolate import make_lsq_spline

    u = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    total = float(u[-1])
    k = 3
    if not total / knot_spacing <= MAX_SPLINE_KNOTS:
        raise RouteError(f"a {total:.6g} m polyline with knots every {knot_spacing:.3g} m needs more "
                         f"than {MAX_SPLINE_KNOTS:,} spline knots; pass a larger knot spacing")
    n_int = max(1, int(np.floor(total / knot_spacing)))
    interior = np.linspace(0.0, total, n_int + 1)[1:-1]
    # Schoenberg–Whitney needs enough data per knot span; thin knots where data is sparse
    if pts.shape[0] < n_int + k + 1:
        interior = np.linspace(0.0, total, max(2, pts.shape[0] - k) )[1:-1]
    t = np.concatenate([[0.0] * (k + 1), interior, [total] * (k + 1)])
    try:
        spl = make_lsq_spline(u, pts, t, k=k)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise RouteError(f"could not fit a smooth route to the points: {exc}") from None
    d1 = spl.derivative(1)
    # arc length of the spline by dense Simpson integration
    n_fine = max(64, int(np.ceil(total / min(piece_len, knot_spacing) * 8)))
    uu = np.linspace(0.0, total, 2 * n_fine + 1)
    speed = np.hypot(*d1(uu).T)
    if not np.all(np.isfinite(speed)):
        raise RouteError("could not fit a smooth route to the points (the fit is not finite)")
    if np.any(speed <= 1e-9 * max(1.0, total)):
        raise RouteError("fitted route has a cusp (points double back); use fewer, cleaner points")
    h = uu[1] - uu[0]
    seg = h / 3.0 * (speed[:-2:2] + 4 * speed[1:-1:2] + speed[2::2])
    s_knots = np.concatenate([[0.0], np.cumsum(seg)])  # arc length at uu[::2]
    u_st = uu[::2]
    length = float(s_knots[-1])
    if not length <= 4.0 * total + knot_spacing:  # a smooth fit is hardly longer than the polyline
        raise RouteError(f"the spline fitted to the points oscillates ({length:.4g} m long for a "
                         f"{total:.4g} m polyline); use cleaner points or method 'fillet'")
    n_pieces = max(1, int(np.ceil(length / piece_len)))
    s_st = np.linspace(0.0, length, n_pieces + 1)
    u_at = np.interp(s_st, s_knots, u_st)
    # refine u by one Newton step on s(u) using the local speed
    s_lin = np.interp(u_at, u_st, s_knots)
    u_at = u_at + (s_st - s_lin) / np.interp(u_at, uu, speed)
    der = d1(u_at)
    heading = np.unwrap(np.arctan2(der[:, 1], der[:, 0]))
    lengths = np.diff(s_st)
    curv = np.diff(heading) / lengths
    p0 = spl(0.0)
    fine = ArcPath.from_lengths_curvatures(lengths, curv, (float(p0[0]), float(p0[1]),
                                                           float(heading[0])))
    return fine.simplified()


def _fillet_path(pts: NDArray[np.float64], radius: float) -> ArcPath:
    """Straight legs joined by circular arcs at each corner."""
    d = np.diff(pts, axis=0)
    leg = np.hypot(d[:, 0], d[:, 1])
    hdg = np.arctan2(d[:, 1], d[:, 0])
    turn = np.angle(np.exp(1j * np.diff(hdg)))  # signed turn at interior vertices
    # tangent length per corner, limited so fillets never overlap on a leg
    tan_half = np.tan(np.abs(turn) / 2.0)
    avail_in = leg[:-1].copy()
    avail_out = leg[1:].copy()
    if avail_in.size > 1:
        avail_in[1:] *= 0.5
        avail_out[:-1] *= 0.5
    tl = np.minimum(radius * tan_half, np.minimum(avail_in, avail_out))
    with np.errstate(divide="ignore", invalid="ignore"):
        r_eff = np.where(tan_half > 1e-12, tl / tan_half, np.inf)
    if np.any(np.abs(np.abs(turn) - np.pi) < 1e-9):
        raise RouteError("polyline reverses on itself (a 180° corner); cannot make a smooth route")
    lengths: list[float] = []
    curvs: list[float] = []
    consumed_prev = 0.0
    for i in range(leg.size):
        consumed_next = tl[i] if i < tl.size else 0.0
        straight = leg[i] - consumed_prev - consumed_next
        if straight > 1e-9:
            lengths.append(float(straight))
            curvs.append(0.0)
        if i < tl.size and tl[i] > 1e-12 and np.isfinite(r_eff[i]):
            lengths.append(float(r_eff[i] * abs(turn[i])))
            curvs.append(float(np.sign(turn[i]) / r_eff[i]))
        consumed_prev = consumed_next
    if not lengths:
        raise RouteError("polyline is too short to make a route")
    return ArcPath.from_lengths_curvatures(lengths, curvs,
                                           (float(pts[0, 0]), float(pts[0, 1]), float(hdg[0])))

