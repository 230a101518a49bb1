"""Bounds for predictive coverage of an unknown GV route (thesis ch. 4.2-4.3, appendix A.2-A.3).

Symbols: ``d_map`` map distance [m], ``w`` deadline (corridor) width [m], ``f`` UAV camera
footprint [m], ``rho`` (the thesis's ``r_gv``) minimum turning radius of the GV [m], ``v_gv`` GV
speed [m/s]. Every equation is one function; its docstring cites the number and says where the
printed text was corrected (details and evidence: ``docs/thesis-notes.md``, chapter 4).

Readings
--------
``reading='corrected'`` (default) and ``reading='printed'`` select between the derivation-checked
form and the literal text where they differ:

* (4.4)/(A.2): ``L = sqrt(d_map^2 + (w/2)^2) - (pi/2) rho`` (corrected) vs ``+ w^2/2`` (printed).
* (4.8) and the rotation term: ``r_uav = r + 3f/2`` is the arc *radius* (corrected) vs
  ``r_uav = (r + 3f/2) pi`` (printed, which (4.8) then multiplies by ``pi`` again).
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq, minimize_scalar

from aheadcover.defaults import (
    DEADLINE_WIDTH_M,
    PREDICTIVE_D_MAP_M,
)
from aheadcover.errors import ParameterError, check_choice, check_positive
from aheadcover.kinematics.reachable import (
    DeadlineBoundary,
    deadline_boundary,
    reachable_boundary,
)
from aheadcover.theory.keys import PREDICTIVE_KEYS

__all__ = [
    "PREDICTIVE_KEYS",
    "arc_policy_radius",
    "arc_policy_speed",
    "boustrophedon_revisit_factor",
    "deadline_end_distance",
    "deadline_set_width",
    "farthest_deadline_distance",
    "gap_free_arc_policy_speed",
    "lower_bound_angle",
    "necessary_uav_speed",
    "predictive_bounds",
    "r_lower",
    "r_upper",
    "string_free_length",
    "tangent_shell_side_extent",
    "validate_predictive_parameters",
    "worked_example_ratio",
    "worked_example_rho",
]

Reading = Literal["corrected", "printed"]


def _check_reading(reading: str) -> None:
    check_choice("reading", reading, ("corrected", "printed"))


def validate_predictive_parameters(
    d_map_m: float,
    width_m: float,
    footprint_m: float | None = None,
    rho_m: float | None = None,
    gv_speed_mps: float | None = None,
) -> tuple[float, ...]:
    """Check the parameters of ch. 4; raise a one-line :class:`ParameterError` naming the culprit.

    Rules: every value finite and ``> 0``; ``footprint_m < width_m``; ``d_map_m >= rho_m pi/2``
    (below that the GV cannot even turn a quarter circle within ``d_map`` and the lower-bound
    construction of A.2 has no meaning).

    Returns
    -------
    tuple of float
        The given values as floats, in the order given (``None`` entries dropped).
    """
    d = check_positive("d_map_m", d_map_m)
    w = check_positive("width_m", width_m)
    out = [d, w]
    if footprint_m is not None:
        f = check_positive("footprint_m", footprint_m)
        if f >= w:
            raise ParameterError(f"footprint_m must be smaller than width_m ({w:g}), got {f:g}")
        out.append(f)
    if rho_m is not None:
        rho = check_positive("rho_m", rho_m)
        if d < 0.5 * np.pi * rho:
            raise ParameterError(
                f"d_map_m must be >= rho_m*pi/2 = {0.5 * np.pi * rho:g} for the bounds of ch. 4, "
                f"got {d:g}"
            )
        out.append(rho)
    if gv_speed_mps is not None:
        out.append(check_positive("gv_speed_mps", gv_speed_mps))
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# Lower bound r_D (4.4), appendix A.2-A.3
# ---------------------------------------------------------------------------------------------


def deadline_end_distance(
    d_map_m: float, width_m: float, *, reading: Reading = "corrected"
) -> float:
    """Distance from the GV to either end of the deadline at top dead centre, the ``sqrt`` in (4.4).

    The deadline at top dead centre has its centre at ``(0, d_map)`` and its ends at
    ``(+-w/2, d_map)``, so the distance is ``sqrt(d_map^2 + (w/2)^2)`` (corrected). The thesis
    prints ``sqrt(d_map^2 + w^2/2)``.

    Parameters
    ----------
    d_map_m, width_m : float
        Map distance and deadline width [m].
    reading : {'corrected', 'printed'}

    Returns
    -------
    float
        Distance [m].

    Examples
    --------
    >>> round(deadline_end_distance(400.0, 600.0), 6)
    500.0
    """
    d = check_positive("d_map_m", d_map_m)
    w = check_positive("width_m", width_m)
    _check_reading(reading)
    return float(np.hypot(d, 0.5 * w) if reading == "corrected" else np.sqrt(d * d + 0.5 * w * w))


def string_free_length(
    d_map_m: float, width_m: float, rho_m: float, *, reading: Reading = "corrected"
) -> float:
    """Free string length ``l = L - (pi/2) rho`` of A.2 (the quantity called ``L`` in (4.4)).

    In A.2 the string of length ``L`` (the deadline-end distance, :func:`deadline_end_distance`)
    first wraps a quarter of the turning circle (length ``(pi/2) rho``); ``l`` is what is left.
    (4.4) names this ``L`` and plugs it in directly; A.2 subtracts ``(pi/2) rho`` once, from ``L``,
    to get ``l``. Subtracting it twice would be wrong; this function subtracts it once.

    Returns
    -------
    float
        ``l`` [m].
    """
    rho = check_positive("rho_m", rho_m)
    return deadline_end_distance(d_map_m, width_m, reading=reading) - 0.5 * np.pi * rho


def lower_bound_angle(
    free_length_m: float, rho_m: float, *, method: Literal["small_angle", "exact"] = "small_angle"
) -> float:
    """Angle ``theta`` at which the string leaves the turning circle, (A.17)-(A.18).

    The string leaves the circle after wrapping a further ``theta`` past the top and meets the
    x-axis at a right angle to the radius, so ``tan theta = rho / (l - rho theta)`` (A.2).

    * ``'small_angle'``: ``tan theta >= theta`` gives ``rho theta^2 - l theta + rho >= 0``, whose
      smaller root (A.18) ``(l - sqrt(l^2 - 4 rho^2)) / (2 rho)`` is an upper bound of the true
      angle (Lemma A.3.1); needs ``l >= 2 rho``.
    * ``'exact'``: the root of ``tan theta = rho / (l - rho theta)`` in ``(0, pi/2)``, unique
      because the height of the unwinding string end decreases monotonically; it exists iff
      ``l >= (pi/2) rho`` (the string reaches the x-axis).

    Parameters
    ----------
    free_length_m : float
        ``l`` [m] (:func:`string_free_length`).
    rho_m : float
        Turning radius [m].
    method : {'small_angle', 'exact'}

    Returns
    -------
    float
        ``theta`` [rad].
    """
    free = float(free_length_m)
    rho = check_positive("rho_m", rho_m)
    if not np.isfinite(free) or free <= 0.0:
        raise ParameterError(f"free string length l = L - (pi/2) rho must be > 0, got {free:g}")
    if method == "small_angle":
        disc = free * free - 4.0 * rho * rho
        if disc < 0.0:
            raise ParameterError(
                f"d_map_m too small for the small-angle estimate (A.18): l = L - (pi/2) rho = "
                f"{free:g} must be >= 2 rho = {2.0 * rho:g}"
            )
        # numerically stable form of (l - sqrt(disc)) / (2 rho)
        return float(2.0 * rho / (free + np.sqrt(disc)))
    if method == "exact":

        def g(th: float) -> float:
            return float(np.sin(th) * (free - rho * th) - rho * np.cos(th))

        if free < 0.5 * np.pi * rho:
            raise ParameterError(
                f"d_map_m too small for A.2: the string (free length l = {free:g}) must reach the "
                f"x-axis, l >= (pi/2) rho = {0.5 * np.pi * rho:g}"
            )
        return float(brentq(g, 0.0, 0.5 * np.pi, xtol=1e-15, rtol=4 * np.finfo(float).eps))
    raise ParameterError(f"{method!r} is not a valid method, must be one of 'small_angle', 'exact'")


def r_lower(
    d_map_m: float,
    width_m: float,
    rho_m: float,
    *,
    reading: Reading = "corrected",
    method: Literal["small_angle", "exact"] = "small_angle",
) -> float:
    """Radius of the deadline lower bound [m], (4.4) / (A.19).

    ::

        r_D = rho + sqrt(rho^2 + (l - rho theta)^2),   l = L - (pi/2) rho

    with ``theta`` from :func:`lower_bound_angle`. With the small-angle ``theta`` of (A.18) this is
    (4.4): ``rho + sqrt(rho^2 + (l/2 + sqrt(l^2 - 4 rho^2)/2)^2)``. ``reading`` selects
    ``L = sqrt(d^2 + (w/2)^2)`` (corrected) or ``sqrt(d^2 + w^2/2)`` (printed).

    Geometry: the distance from the GV (origin) to the turning-circle centre ``(rho, 0)`` is
    ``rho``; from the centre to where the string meets the x-axis is the hypotenuse
    ``sqrt(rho^2 + c^2)`` with ``c = l - rho theta`` the free straight piece.

    Parameters
    ----------
    d_map_m, width_m, rho_m : float
        Map distance, deadline width and GV turning radius [m].
    reading : {'corrected', 'printed'}
    method : {'small_angle', 'exact'}
        ``'small_angle'`` is (4.4) itself; ``'exact'`` solves A.2's ``tan`` equation.

    Returns
    -------
    float
        ``r_D`` [m].
    """
    d, w, rho = validate_predictive_parameters(d_map_m, width_m, rho_m=rho_m)
    return _radius_from_free_length(string_free_length(d, w, rho, reading=reading), rho, method)


def _radius_from_free_length(free: float, rho: float,
                             method: Literal["small_angle", "exact"] = "small_angle") -> float:
    """A.2's ``r_D = rho + sqrt(rho^2 + (l - rho theta)^2)`` for the free string length ``l``."""
    theta = lower_bound_angle(free, rho, method=method)
    return float(rho + np.hypot(rho, free - rho * theta))


def tangent_shell_side_extent(
    d_map_m: float, width_m: float, rho_m: float, *, n_grid: int = 4001
) -> float:
    """Farthest point on the positive x-axis of the tangent deadlines (A.5)-(A.8), corrected.

    A.2 defines ``r_D`` as the radius of the largest forward half disc that fits within the set of
    tangent deadlines; the tightest such radius is limited on the x-axis, where this function finds
    the largest x-intercept of the (corrected, half-width ``w/2``) tangent deadline segments::

        q(theta) + u (cos theta, -sin theta),   |u| <= w/2,   y = 0

    by a grid over ``theta`` and a bounded scalar refinement. The string model (4.4) with the
    corrected ``L`` is a lower bound of this value; with the printed ``w^2/2`` it is not (tests).

    Returns
    -------
    float
        Largest x-intercept [m].
    """
    d, w, rho = validate_predictive_parameters(d_map_m, width_m, rho_m=rho_m)

    def intercept(th: NDArray[np.float64]) -> NDArray[np.float64]:
        th = np.atleast_1d(th)
        q = reachable_boundary(th, rho, 1.0, d)
        s = np.sin(th)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = q[:, 1] / s
        x = q[:, 0] + u * np.cos(th)
        ok = (np.abs(u) <= 0.5 * w) & (s > 0.0)
        return np.where(ok, x, -np.inf)

    th = np.linspace(0.0, min(np.pi, d / rho), int(n_grid))
    x = intercept(th)
    i = int(np.argmax(x))
    if not np.isfinite(x[i]):
        raise ParameterError("no tangent deadline reaches the x-axis; d_map_m too small")
    lo, hi = th[max(i - 1, 0)], th[min(i + 1, th.size - 1)]

    def neg(t: float) -> float:
        v = float(intercept(np.array([t]))[0])
        return -v if np.isfinite(v) else 1e300

    res = minimize_scalar(neg, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
    return float(max(x[i], -res.fun))


# ---------------------------------------------------------------------------------------------
# Upper bound (4.7) and the exact farthest extent
# ---------------------------------------------------------------------------------------------


def r_upper(d_map_m: float, width_m: float) -> float:
    """Radius of the deadline upper bound, (4.7): ``r_D_bar = d_map + w/2``.

    Every deadline point is ``q + l n`` with ``|q| <= d_map`` (a path of length ``d_map``) and
    ``|l| <= w/2``, so ``|q + l n| <= d_map + w/2`` by the triangle inequality.

    Examples
    --------
    >>> r_upper(500.0, 200.0)
    600.0
    """
    d = check_positive("d_map_m", d_map_m)
    w = check_positive("width_m", width_m)
    return d + 0.5 * w


def farthest_deadline_distance(d_map_m: float, width_m: float, rho_m: float) -> float:
    """Exact largest distance of a possible deadline point from the GV (not in the thesis).

    Drive straight, then turn at radius ``rho`` through ``beta`` away from the deadline end: that
    end moves on a circle of radius ``rho + w/2`` around the turn centre, so its forward distance is
    ``d - rho beta + (rho + w/2) sin beta``, largest at ``cos beta = rho / (rho + w/2)``::

        r_max = d_map - rho arccos(rho / (rho + w/2)) + sqrt((rho + w/2)^2 - rho^2)

    (end point on the y-axis). That this is the overall maximum, in every direction, is checked
    against the numeric boundary (:func:`aheadcover.kinematics.reachable.deadline_boundary`).
    Requires ``d_map >= rho arccos(rho / (rho + w/2))``.

    Returns
    -------
    float
        ``r_max`` [m].
    """
    d = check_positive("d_map_m", d_map_m)
    w = check_positive("width_m", width_m)
    rho = check_positive("rho_m", rho_m)
    big = rho + 0.5 * w
    beta = float(np.arccos(rho / big))
    if d < rho * beta:
        raise ParameterError(
            f"d_map_m must be >= rho_m*arccos(rho/(rho+w/2)) = {rho * beta:g} for the closed form"
        )
    return d - rho * beta + float(np.sqrt(big * big - rho * rho))


# ---------------------------------------------------------------------------------------------
# Speeds (4.5)-(4.6), (4.8) and the rotation term
# ---------------------------------------------------------------------------------------------


def necessary_uav_speed(r_lower_m: float, footprint_m: float, gv_speed_mps: float) -> float:
    """Necessary UAV speed, (4.5)/(4.6): ``v_uav = pi r_D / f * v_gv``.

    The half-disc arc of radius ``r_D`` (length ``pi r_D``) advances at ``v_gv`` and creates demand
    at ``pi r_D v_gv`` [m^2/s]; the UAV maps at most ``f v_uav``.

    Parameters
    ----------
    r_lower_m : float
        Radius of a half disc inside the deadline set [m] (``r_D`` or the numeric one).
    footprint_m : float
        Footprint ``f`` [m].
    gv_speed_mps : float
        GV speed [m/s].

    Returns
    -------
    float
        [m/s].
    """
    r = check_positive("r_lower_m", r_lower_m)
    f = check_positive("footprint_m", footprint_m)
    v = check_positive("gv_speed_mps", gv_speed_mps)
    return float(np.pi * r / f * v)


def arc_policy_radius(r_outer_m: float, footprint_m: float) -> float:
    """Radius of the arc the predictive (arc) policy flies, ch. 4.3: ``R = r_D_bar + 3f/2``.

    Each pass maps the annulus ``[R - f/2, R + f/2]`` around the GV and takes ``f / v_gv`` (the GV
    advances one footprint per pass). A point just ahead of the pass, at forward distance
    ``R - f/2`` from the GV at the start of the pass, may be mapped only at its end, when the GV
    has advanced ``f``; it must still be outside ``r_D_bar`` then: ``R - f/2 - f >= r_D_bar``,
    i.e. ``R >= r_D_bar + 3f/2``. The footprint then covers ``[r_D_bar + f, r_D_bar + 2 f]``: "one
    footprint beyond D_bar" (Fig. 4.3). This is a radius; the thesis's
    ``r_uav = (r_D_bar + 3f/2) pi`` is the half-circle length.

    Returns
    -------
    float
        ``R`` [m].
    """
    r = check_positive("r_outer_m", r_outer_m)
    f = check_positive("footprint_m", footprint_m)
    return r + 1.5 * f


def arc_policy_speed(
    r_outer_m: float,
    footprint_m: float,
    rho_m: float,
    gv_speed_mps: float,
    *,
    reading: Reading = "corrected",
    include_rotation: bool = True,
    pass_rate: float = 1.0,
) -> float:
    """Sufficient UAV speed of the arc policy [m/s], (4.8) plus the rotation term (ch. 4.3).

    ::

        v_uav = ((c pi R + f) / f + R / rho) v_gv,     R = r_D_bar + 3f/2   (corrected)

    with passes ``c = pass_rate`` times as frequent as one per advance ``f`` (the thesis:
    ``c = 1``; the gap-free policy of :mod:`aheadcover.plans.predictive` needs ``c = 1.158``).

    One pass flies the half circle ``pi R`` plus the GV's advance ``f`` (the path relative to the
    ground is at most the sum) in the time ``f / v_gv`` the GV needs to advance one footprint; to
    stay on the arc while the GV turns at ``v_gv / rho`` the UAV needs ``R v_gv / rho`` more.
    ``reading='printed'`` uses ``r_uav = R pi`` in both terms, as printed (``pi`` twice in (4.8)).

    Parameters
    ----------
    r_outer_m : float
        Radius of a disc containing every possible deadline [m] (``r_D_bar`` or the numeric one).
    footprint_m, rho_m : float
        Footprint ``f`` and GV turning radius [m].
    gv_speed_mps : float
        GV speed [m/s].
    reading : {'corrected', 'printed'}
    include_rotation : bool
        Add the rotation term ``r_uav / rho v_gv``.
    pass_rate : float
        Passes per advance ``f`` of the ground vehicle (``c`` above), > 0.

    Returns
    -------
    float
        [m/s].
    """
    f = check_positive("footprint_m", footprint_m)
    rho = check_positive("rho_m", rho_m)
    v = check_positive("gv_speed_mps", gv_speed_mps)
    _check_reading(reading)
    radius = arc_policy_radius(r_outer_m, f)
    r_uav = radius if reading == "corrected" else radius * np.pi
    c = check_positive("pass_rate", pass_rate)
    ratio = (c * r_uav * np.pi + f) / f + (r_uav / rho if include_rotation else 0.0)
    return float(ratio * v)


def worked_example_ratio(
    footprint_m: float,
    rho_m: float | None,
    *,
    d_map_m: float = PREDICTIVE_D_MAP_M,
    width_m: float = DEADLINE_WIDTH_M,
    reading: Reading = "corrected",
) -> float:
    """Speed ratio ``v_uav / v_gv`` of ch. 4.3's worked example for a footprint and turning radius.

    ``rho_m=None`` drops the rotation term (``rho -> infinity``).
    """
    r = r_upper(d_map_m, width_m)
    if rho_m is None:
        return arc_policy_speed(r, footprint_m, 1.0, 1.0, reading=reading, include_rotation=False)
    return arc_policy_speed(r, footprint_m, rho_m, 1.0, reading=reading)


def worked_example_rho(
    footprint_m: float,
    *,
    target_ratio: float = 60.0,
    d_map_m: float = PREDICTIVE_D_MAP_M,
    width_m: float = DEADLINE_WIDTH_M,
    reading: Reading = "corrected",
) -> float:
    """Turning radius that makes the worked example of ch. 4.3 give ``target_ratio`` for ``f``.

    The ratio is ``A(f) + r_uav(f) / rho`` with ``A`` the rotation-free part, so
    ``rho = r_uav / (target - A)``; ``inf`` if the rotation-free part alone reaches the target
    exactly and ``nan`` if it already exceeds it (no ``rho > 0`` reproduces the example).

    Returns
    -------
    float
        ``rho`` [m].
    """
    f = check_positive("footprint_m", footprint_m)
    base = worked_example_ratio(f, None, d_map_m=d_map_m, width_m=width_m, reading=reading)
    radius = arc_policy_radius(r_upper(d_map_m, width_m), f)
    r_uav = radius if reading == "corrected" else radius * np.pi
    gap = float(target_ratio) - base
    if gap < 0.0:
        return float("nan")
    if gap == 0.0:
        return float("inf")
    return float(r_uav / gap)


# ---------------------------------------------------------------------------------------------
# Everything at once (for the CLI)
# ---------------------------------------------------------------------------------------------


def boustrophedon_revisit_factor() -> float:
    """Worst radial drift between two visits of a back-and-forth half-circle sweep, in units of ``f``.

    Passes of duration ``T`` sweep the relative angle ``a`` (from the heading) back and forth over
    ``[-pi/2, pi/2]``. Two consecutive visits of the angle ``a`` are ``T (1 - 2a/pi)`` and
    ``T (1 + 2a/pi)`` apart, alternately; meanwhile a ground point at that angle comes closer to the
    GV at ``v_gv cos a``. With ``T = f / v_gv`` (one pass per advance ``f``, ch. 4.3) the longer
    interval lets it move ``f (1 + 2|a|/pi) cos a``, more than the footprint ``f`` for every
    ``0 < |a| < 1.24`` rad: consecutive annuli leave a gap and the points in it are never seen.
    The factor returned is ``max_a (1 + 2a/pi) cos a`` = 1.15846 (at ``a`` = 0.458 rad, 26°);
    passes ``T = f / (factor v_gv)`` leave no gap (tested by simulation).

    Returns
    -------
    float
        The factor (dimensionless).

    Examples
    --------
    >>> round(boustrophedon_revisit_factor(), 5)
    1.15846
    """
    global _REVISIT_FACTOR
    if _REVISIT_FACTOR is None:
        from scipy.optimize import minimize_scalar

        res = minimize_scalar(lambda a: -(1.0 + 2.0 * a / math.pi) * math.cos(a),
                              bounds=(0.0, 0.5 * math.pi), method="bounded",
                              options={"xatol": 1e-12})
        _REVISIT_FACTOR = float(-res.fun)
    return _REVISIT_FACTOR


_REVISIT_FACTOR: float | None = None


def gap_free_arc_policy_speed(r_outer_m: float, footprint_m: float, rho_m: float,
                              gv_speed_mps: float) -> float:
    """Sufficient speed of the gap-free arc policy [m/s]: (4.8) plus rotation, passes ``c`` times faster.

    ::

        v_uav = ((c pi R + f) / f + R / rho) v_gv,   R = r_D_bar + 3f/2,   c = 1.15846

    ``c`` is :func:`boustrophedon_revisit_factor`; with ``c = 1`` this is the corrected (4.8) with
    the rotation term (:func:`arc_policy_speed`). A pass lasts
    ``f / (c v_gv)``: the half circle ``pi R`` plus the GV's advance ``f / c`` in that time, plus the
    rotation term ``R v_gv / rho``.

    Parameters
    ----------
    r_outer_m : float
        Radius of a disc holding every possible deadline [m] (``r_D_bar``, (4.7)).
    footprint_m, rho_m : float
        Footprint ``f`` and GV turning radius ``rho`` [m].
    gv_speed_mps : float
        GV speed [m/s].

    Returns
    -------
    float
        [m/s].
    """
    return arc_policy_speed(r_outer_m, footprint_m, rho_m, gv_speed_mps,
                            pass_rate=boustrophedon_revisit_factor())


def _r_lower_third_reading(d: float, w: float, rho: float) -> float:
    """(4.4) under a third reading of A.2, not used [m].

    A.2's ``l`` read as ``L - (pi/2) rho`` taken twice (``l = L - pi rho``) and the printed
    ``L = sqrt(d^2 + w^2/2)``: 476.3 m for d = 500, w = 200, rho = 20 (466.6 m with the
    corrected ``L``). A third reading of A.2 (docs/thesis-notes.md, ch. 4 #2), not used.
    """
    return _radius_from_free_length(deadline_end_distance(d, w, reading="printed") - np.pi * rho,
                                    rho)


def deadline_set_width(boundary: DeadlineBoundary) -> float:
    """Width of the set of possible deadlines across the GV's heading [m].

    The spread of the boundary's sector maxima perpendicular to the heading
    (:attr:`~aheadcover.kinematics.reachable.DeadlineBoundary.argmax_points_m`, GV heading
    ``pi/2``). Every one of those points is a possible deadline point (the end of a path the GV
    can drive, or a point of that path's deadline segment), so the value is a lower bound of the
    exact width. For d = 500, w = 300, rho = 20 m: 1256.7 m, from the path that turns a quarter
    at ``rho``, drives straight and turns back by only ``pi/2 - phi``, ``phi = asin(rho / (rho +
    w/2))``: its deadline segment's far end lies ``rho + d - pi rho + rho phi + (rho + w/2)
    cos(phi)`` = 628.35 m to each side (the numeric width is 0.016 m less;
    ``tests/theory/test_predictive.py``).
    """
    p = boundary.argmax_points_m
    p = p[np.all(np.isfinite(p), axis=1)]
    if p.size == 0:
        raise ParameterError("the deadline boundary holds no point")
    return float(p[:, 0].max() - p[:, 0].min())




def predictive_bounds(
    d_map_m: float,
    width_m: float,
    footprint_m: float,
    rho_m: float,
    gv_speed_mps: float,
    *,
    boundary: DeadlineBoundary | None = None,
    spacing_m: float | None = None,
) -> dict[str, Any]:
    """The speeds and radii of ch. 4 for one parameter set, the proven answer first.

    Then the thesis's formulas under names that say so (:data:`PREDICTIVE_KEYS` says what each
    key is).

    Parameters
    ----------
    d_map_m, width_m, footprint_m, rho_m : float
        Map distance, deadline width, footprint and GV turning radius [m].
    gv_speed_mps : float
        GV speed [m/s].
    boundary : DeadlineBoundary, optional
        A precomputed numeric boundary for these ``d_map``, ``w`` and ``rho``.
    spacing_m : float, optional
        Grid spacing of the numeric boundary (see :func:`deadline_boundary`).

    Returns
    -------
    dict
    """
    d, w, f, rho, v = validate_predictive_parameters(
        d_map_m, width_m, footprint_m, rho_m, gv_speed_mps
    )
    if boundary is None:
        boundary = deadline_boundary(d, w, rho, spacing_m=spacing_m)
    elif (boundary.length_m, boundary.width_m, boundary.rho_m) != (d, w, rho):
        raise ParameterError("boundary was computed for other d_map_m, width_m or rho_m")
    tol = boundary.tolerance_m if np.isfinite(boundary.tolerance_m) else 0.0
    r_lo = r_lower(d, w, rho)
    r_lo_printed = r_lower(d, w, rho, reading="printed")
    r_up = r_upper(d, w)
    r_ex_min = boundary.forward_min_radius_m - tol
    r_ex_max = boundary.max_radius_m + tol
    width = deadline_set_width(boundary)
    nec = width * v / f
    suf = gap_free_arc_policy_speed(r_up, f, rho, v)
    l_third = deadline_end_distance(d, w, reading="printed") - math.pi * rho
    out = {
        "necessary_uav_speed_mps": nec,
        "sufficient_uav_speed_mps": suf,
        "necessary_uav_speed_any_footprint_motion_mps": nec / math.sqrt(2.0),
        "deadline_set_width_m": width,
        "r_lower_m": r_lo,
        "r_upper_m": r_up,
        "r_exact_min_m": r_ex_min,
        "r_exact_max_m": r_ex_max,
        "thesis_4_5_necessary_uav_speed_mps": necessary_uav_speed(r_lo, f, v),
        "thesis_4_5_necessary_uav_speed_exact_mps": necessary_uav_speed(r_ex_min, f, v),
        "thesis_4_5_necessary_uav_speed_printed_mps": necessary_uav_speed(r_lo_printed, f, v),
        "thesis_4_8_sufficient_uav_speed_mps": arc_policy_speed(r_up, f, rho, v),
        "thesis_4_8_sufficient_uav_speed_exact_mps": arc_policy_speed(r_ex_max, f, rho, v),
        "thesis_4_8_sufficient_uav_speed_printed_mps":
            arc_policy_speed(r_up, f, rho, v, reading="printed"),
        "necessary_speed_ratio": nec / v,
        "sufficient_speed_ratio": suf / v,
        "revisit_factor": boustrophedon_revisit_factor(),
        "r_lower_printed_m": r_lo_printed,
        "r_lower_exact_angle_m": r_lower(d, w, rho, method="exact"),
        "r_lower_third_reading_m": (_r_lower_third_reading(d, w, rho) if l_third > 2 * rho
                                    else math.nan),
        "r_tangent_shell_side_m": tangent_shell_side_extent(d, w, rho),
        "r_farthest_closed_form_m": farthest_deadline_distance(d, w, rho),
        "arc_radius_m": arc_policy_radius(r_up, f),
        "arc_radius_exact_m": arc_policy_radius(r_ex_max, f),
        "boundary_tolerance_m": tol,
        "boundary_spacing_m": boundary.spacing_m,
    }
    assert list(out) == list(PREDICTIVE_KEYS)
    return out
