"""Reachable set of the ground vehicle (GV) and the set of possible deadlines (ch. 4, app. A).

Frame and conventions (used throughout this module)
---------------------------------------------------
The GV starts at the origin with heading ``pi/2`` (pointing along +y), as in (4.2)-(4.3). Headings
are measured counter-clockwise from +x [rad]. A pose is a row ``(x [m], y [m], heading [rad])`` of
an ``(N, 3)`` array. The GV is a Dubins vehicle: constant speed, path curvature in
``[-1/rho, 1/rho]``. The right half plane ``x > 0`` is reached by turning right (clockwise).

The deadline at a pose is the segment of width ``w`` centred on the pose and normal to the heading
(ch. 4.2): its *left* end is ``q + (w/2) n`` and its *right* end ``q - (w/2) n`` with
``n = (-sin(h), cos(h))`` the unit normal to the left of the heading ``h``.

What is here
------------
* :func:`reachable_boundary` - the closed-form boundary (4.2)-(4.3) and its mirror, in the corrected
  form (checked against forward simulation) or exactly as printed.
* :func:`turn_then_straight_poses` - end poses of the "turn at radius rho, then straight" family.
* :func:`sample_random_paths` - seeded random curvature-bounded paths (piecewise-constant
  curvature).
* :func:`deadline_endpoints`, :func:`deadline_points` - deadline segments at end poses.
* :func:`tangent_deadlines` - the tangent deadlines (A.5)-(A.8), corrected or as printed.
* :func:`tangent_left_end_theta_max` - (A.13)-(A.16): the turn angle that maximises the left end.
* :func:`extremal_end_poses`, :func:`deadline_boundary` - the outer boundary of the deadline set
  computed numerically to a stated accuracy (:class:`DeadlineBoundary`).
* :func:`movement_transform`, :func:`shifted_deadline_sets` - (A.9)-(A.10): the deadline set after
  the GV has moved for ``t_mov`` (the data of Fig. 4.1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from aheadcover.errors import ParameterError, check_choice, check_nonnegative, check_positive
from aheadcover.geometry.path import advance

__all__ = [
    "DeadlineBoundary",
    "RandomPaths",
    "deadline_boundary",
    "deadline_endpoints",
    "deadline_points",
    "extremal_end_poses",
    "integrate_piecewise_curvature",
    "movement_transform",
    "polar_envelope",
    "reachable_boundary",
    "sample_random_paths",
    "shifted_deadline_sets",
    "tangent_deadlines",
    "tangent_left_end_theta_max",
    "turn_then_straight_poses",
]

Side = Literal["right", "left"]
Convention = Literal["corrected", "printed"]

START_HEADING_RAD = 0.5 * np.pi
"""Initial GV heading of (4.2)-(4.3): along +y [rad]."""


def _check_side(side: str) -> float:
    if side == "right":
        return 1.0
    if side == "left":
        return -1.0
    raise ParameterError(f"{side!r} is not a valid side, must be one of 'right', 'left'")


def _check_convention(convention: str) -> None:
    check_choice("convention", convention, ("corrected", "printed"))


# ---------------------------------------------------------------------------------------------
# Closed-form boundary (4.2)-(4.3) and the turn-then-straight family
# ---------------------------------------------------------------------------------------------


def reachable_boundary(
    theta_rad: ArrayLike,
    rho_m: float,
    gv_speed_mps: float,
    horizon_s: float,
    *,
    mirror: bool = False,
    convention: Convention = "corrected",
) -> NDArray[np.float64]:
    """Boundary of the GV's Dubins reachable set, (4.2)-(4.3), vectorised over ``theta``.

    The point reached by turning right at radius ``rho`` through ``theta`` and then driving straight
    for the rest of the length ``v_gv t``::

        x(theta) = rho (1 - cos theta) + sin theta (v_gv t - rho theta)
        y(theta) = rho sin theta        + cos theta (v_gv t - rho theta)

    As printed, (4.2)-(4.3) have ``-`` in front of both straight-line terms; that puts the vehicle
    at
    ``(0, -v_gv t)`` for ``theta = 0``, i.e. *behind* a vehicle that starts at heading ``pi/2``
    (the straight part is driven in reverse). Forward simulation gives the ``+`` signs above, which
    are also the only signs for which the thesis's own derivatives (A.3)-(A.4) hold. See
    ``docs/thesis-notes.md``, chapter 4.

    Parameters
    ----------
    theta_rad : array_like
        Turn angle(s) ``0 <= theta <= v_gv t / rho`` [rad] (values outside are rejected).
    rho_m : float
        Minimum turning radius of the GV [m].
    gv_speed_mps : float
        GV speed [m/s].
    horizon_s : float
        Length of the time interval [s].
    mirror : bool, optional
        Return the mirror image in the y-axis (left turns, ``x < 0``).
    convention : {'corrected', 'printed'}
        ``'printed'`` evaluates (4.2)-(4.3) literally.

    Returns
    -------
    ndarray, shape (..., 2)
        Boundary points [m] in the frame of the GV at the origin with heading ``pi/2``.

    Examples
    --------
    >>> reachable_boundary([0.0], 10.0, 2.0, 50.0).round(6).tolist()
    [[0.0, 100.0]]
    >>> reachable_boundary([], 10.0, 2.0, 50.0).shape
    (0, 2)
    """
    rho = check_positive("rho_m", rho_m)
    v = check_positive("gv_speed_mps", gv_speed_mps)
    t = check_nonnegative("horizon_s", horizon_s)
    _check_convention(convention)
    theta = np.asarray(theta_rad, dtype=float)
    length = v * t
    if theta.size and (np.nanmin(theta) < 0.0 or np.nanmax(theta) > length / rho * (1 + 1e-12)):
        raise ParameterError(f"theta_rad must lie in [0, v_gv t / rho] = [0, {length / rho:.6g}]")
    straight = length - rho * theta
    sign = 1.0 if convention == "corrected" else -1.0
    x = rho * (1.0 - np.cos(theta)) + sign * np.sin(theta) * straight
    y = rho * np.sin(theta) + sign * np.cos(theta) * straight
    if mirror:
        x = -x
    return np.stack([x, y], axis=-1)


def turn_then_straight_poses(
    theta_rad: ArrayLike, rho_m: float, length_m: float, *, side: Side = "right"
) -> NDArray[np.float64]:
    """End poses of paths that turn at radius ``rho`` through ``theta`` and then drive straight.

    Parameters
    ----------
    theta_rad : array_like
        Turn angle(s), ``0 <= theta <= length / rho`` [rad].
    rho_m : float
        Turning radius [m].
    length_m : float
        Total path length ``v_gv t`` [m].
    side : {'right', 'left'}
        Turn direction; ``'right'`` gives the ``x > 0`` half of (4.2)-(4.3).

    Returns
    -------
    ndarray, shape (N, 3)
        End poses ``(x [m], y [m], heading [rad])``.

    Examples
    --------
    >>> turn_then_straight_poses([np.pi / 2], 1.0, np.pi / 2).round(6).tolist()
    [[1.0, 1.0, 0.0]]
    """
    rho = check_positive("rho_m", rho_m)
    length = check_nonnegative("length_m", length_m)
    sgn = _check_side(side)
    theta = np.atleast_1d(np.asarray(theta_rad, dtype=float))
    if theta.size and (theta.min() < 0.0 or theta.max() > length / rho * (1 + 1e-12)):
        raise ParameterError(
            f"theta_rad must lie in [0, length_m / rho_m] = [0, {length / rho:.6g}]"
        )
    straight = length - rho * theta
    x = rho * (1.0 - np.cos(theta)) + np.sin(theta) * straight
    y = rho * np.sin(theta) + np.cos(theta) * straight
    return np.stack([sgn * x, y, START_HEADING_RAD - sgn * theta], axis=-1)


# ---------------------------------------------------------------------------------------------
# Exact integration of piecewise-constant curvature, random paths
# ---------------------------------------------------------------------------------------------


def integrate_piecewise_curvature(
    curvature_per_m: ArrayLike,
    segment_length_m: ArrayLike,
    *,
    start_pose: ArrayLike = (0.0, 0.0, START_HEADING_RAD),
    n_path_points: int = 0,
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Integrate paths of piecewise-constant curvature exactly (arcs and straight lines).

    Parameters
    ----------
    curvature_per_m : array_like, shape (N, K)
        Curvature of each of the ``K`` segments of each of the ``N`` paths [1/m]; positive turns
        left.
    segment_length_m : array_like, shape (N, K)
        Segment lengths [m], ``>= 0``.
    start_pose : array_like, shape (3,)
        Common start pose ``(x [m], y [m], heading [rad])``.
    n_path_points : int
        If ``> 0``, also return each path sampled at that many points equally spaced in arc length.

    Returns
    -------
    end_poses : ndarray, shape (N, 3)
    paths : ndarray, shape (N, n_path_points, 2) or None
    """
    kappa = np.atleast_2d(np.asarray(curvature_per_m, dtype=float))
    seg = np.atleast_2d(np.asarray(segment_length_m, dtype=float))
    if kappa.shape != seg.shape:
        raise ParameterError("curvature_per_m and segment_length_m must have the same shape")
    if np.any(seg < 0.0):
        raise ParameterError("segment_length_m must be >= 0")
    x0, y0, h0 = (float(v) for v in np.asarray(start_pose, dtype=float))
    n, k = kappa.shape
    # poses at the start of every segment (N, K+1)
    xs = np.empty((n, k + 1))
    ys = np.empty((n, k + 1))
    hs = np.empty((n, k + 1))
    xs[:, 0], ys[:, 0], hs[:, 0] = x0, y0, h0
    for j in range(k):  # K is small (segments), the loop is over columns, vectorised over paths
        xs[:, j + 1], ys[:, j + 1], hs[:, j + 1] = advance(
            xs[:, j], ys[:, j], hs[:, j], kappa[:, j], seg[:, j]
        )
    end = np.stack([xs[:, -1], ys[:, -1], hs[:, -1]], axis=-1)
    if n_path_points <= 0:
        return end, None
    cum = np.concatenate([np.zeros((n, 1)), np.cumsum(seg, axis=1)], axis=1)
    s = np.linspace(0.0, 1.0, n_path_points)[None, :] * cum[:, -1:]
    idx = np.empty((n, n_path_points), dtype=np.intp)
    for i in range(n):
        idx[i] = np.clip(np.searchsorted(cum[i], s[i], side="right") - 1, 0, k - 1)
    rows = np.arange(n)[:, None]
    ds = s - cum[rows, idx]
    px, py, _ = advance(xs[rows, idx], ys[rows, idx], hs[rows, idx], kappa[rows, idx], ds)
    return end, np.stack([px, py], axis=-1)


@dataclass(frozen=True)
class RandomPaths:
    """Random curvature-bounded GV paths of a common length.

    Attributes
    ----------
    end_poses : ndarray, shape (N, 3)
        End poses ``(x [m], y [m], heading [rad])``.
    paths : ndarray, shape (N, P, 2) or None
        The paths sampled at ``P`` points, if requested.
    length_m, rho_m : float
        Path length and minimum turning radius [m].
    """

    end_poses: NDArray[np.float64]
    paths: NDArray[np.float64] | None
    length_m: float
    rho_m: float


def sample_random_paths(
    n_paths: int,
    length_m: float,
    rho_m: float,
    rng: np.random.Generator | int | None = None,
    *,
    n_segments: int = 6,
    extreme_fraction: float = 0.5,
    per_path_limit: bool = False,
    n_path_points: int = 0,
) -> RandomPaths:
    """Sample random curvature-bounded paths of length ``length_m`` from the GV start pose.

    Each path has ``n_segments`` pieces of constant curvature whose lengths are a uniform random
    partition of ``length_m`` (Dirichlet(1, ..., 1)). The curvature of a piece is, with probability
    ``extreme_fraction``, one of ``-1/rho, 0, +1/rho`` (the extremal controls, so that samples reach
    the boundary of the reachable set), and otherwise uniform in ``[-1/rho, 1/rho]``. With
    ``per_path_limit`` every path first draws its own curvature limit ``c/rho``, ``c ~ U(0, 1]``,
    and all its curvatures are scaled by ``c`` (gentler paths; end points spread over the set).

    Parameters
    ----------
    n_paths : int
        Number of paths (``>= 0``).
    length_m : float
        Path length ``d`` [m].
    rho_m : float
        Minimum turning radius [m].
    rng : numpy.random.Generator or int or None
        Random generator or seed.
    n_segments : int
        Number of constant-curvature pieces per path (``>= 1``).
    extreme_fraction : float
        Probability in ``[0, 1]`` that a piece uses an extremal curvature.
    per_path_limit : bool
        Scale each path's curvatures by its own random factor in ``(0, 1]``.
    n_path_points : int
        If ``> 0``, also return the paths sampled at this many points.

    Returns
    -------
    RandomPaths
    """
    length = check_positive("length_m", length_m)
    rho = check_positive("rho_m", rho_m)
    if int(n_paths) != n_paths or n_paths < 0:
        raise ParameterError(f"n_paths must be an integer >= 0, got {n_paths!r}")
    if int(n_segments) != n_segments or n_segments < 1:
        raise ParameterError(f"n_segments must be an integer >= 1, got {n_segments!r}")
    if not 0.0 <= extreme_fraction <= 1.0:
        raise ParameterError(f"extreme_fraction must lie in [0, 1], got {extreme_fraction!r}")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    n, k = int(n_paths), int(n_segments)
    seg = gen.dirichlet(np.ones(k), size=n) * length if n else np.zeros((0, k))
    extreme = gen.random((n, k)) < extreme_fraction
    kappa = (
        np.where(
            extreme, gen.integers(-1, 2, size=(n, k)).astype(float), gen.uniform(-1.0, 1.0, (n, k))
        )
        / rho
    )
    if per_path_limit:
        kappa = kappa * (1.0 - gen.random((n, 1)))
    end, paths = integrate_piecewise_curvature(kappa, seg, n_path_points=n_path_points)
    return RandomPaths(end_poses=end, paths=paths, length_m=length, rho_m=rho)


# ---------------------------------------------------------------------------------------------
# Deadlines
# ---------------------------------------------------------------------------------------------


def deadline_points(poses: ArrayLike, offset_m: ArrayLike) -> NDArray[np.float64]:
    """Points of the deadline segments at lateral offsets ``l`` from the poses.

    ``p = q + l n(h)`` with ``n = (-sin h, cos h)``: positive ``l`` is to the left of the heading,
    the set of possible deadlines of ch. 4.2 uses ``l in [-w/2, w/2]``.

    Parameters
    ----------
    poses : array_like, shape (N, 3)
    offset_m : array_like, shape (M,)
        Lateral offsets [m].

    Returns
    -------
    ndarray, shape (N, M, 2)
    """
    p = np.atleast_2d(np.asarray(poses, dtype=float))
    off = np.atleast_1d(np.asarray(offset_m, dtype=float))
    nx, ny = -np.sin(p[:, 2]), np.cos(p[:, 2])
    x = p[:, None, 0] + off[None, :] * nx[:, None]
    y = p[:, None, 1] + off[None, :] * ny[:, None]
    return np.stack([x, y], axis=-1)


def deadline_endpoints(
    poses: ArrayLike, width_m: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Left and right ends of the deadlines of width ``w`` normal to the heading at ``poses``.

    Parameters
    ----------
    poses : array_like, shape (N, 3)
        Poses ``(x [m], y [m], heading [rad])``.
    width_m : float
        Deadline (corridor) width ``w`` [m].

    Returns
    -------
    left, right : ndarray, shape (N, 2)
        ``q + (w/2) n`` and ``q - (w/2) n`` [m].

    Examples
    --------
    >>> left, right = deadline_endpoints([[0.0, 10.0, np.pi / 2]], 4.0)
    >>> left.round(6).tolist(), right.round(6).tolist()
    ([[-2.0, 10.0]], [[2.0, 10.0]])
    """
    w = check_positive("width_m", width_m)
    pts = deadline_points(poses, [0.5 * w, -0.5 * w])
    return pts[:, 0, :], pts[:, 1, :]


def tangent_deadlines(
    theta_rad: ArrayLike,
    rho_m: float,
    length_m: float,
    width_m: float,
    *,
    convention: Convention = "corrected",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Deadlines tangent to the reachable-set boundary, (A.5)-(A.8), for the right half (``x > 0``).

    Corrected (default): the deadline at the end pose of the turn-then-straight path lies along the
    boundary tangent ``(cos theta, -sin theta)`` and its ends are ``w/2`` (not ``w``) from the
    tangent point::

        D_r = q(theta) + (w/2) (cos theta, -sin theta)
        D_l = q(theta) - (w/2) (cos theta, -sin theta)

    with ``q`` the corrected (4.2)-(4.3). ``convention='printed'`` evaluates (A.5)-(A.8) literally
    (printed signs of (4.2)-(4.3) and offset ``w``).

    Parameters
    ----------
    theta_rad : array_like
        Turn angles in ``[0, length / rho]`` [rad].
    rho_m, length_m, width_m : float
        Turning radius, path length ``v t`` and deadline width [m].
    convention : {'corrected', 'printed'}

    Returns
    -------
    left, right : ndarray, shape (N, 2)
        ``(D_{x,l}, D_{y,l})`` and ``(D_{x,r}, D_{y,r})`` [m]. Mirror ``x`` for the left half.
    """
    w = check_positive("width_m", width_m)
    _check_convention(convention)
    theta = np.atleast_1d(np.asarray(theta_rad, dtype=float))
    q = reachable_boundary(theta, rho_m, 1.0, length_m, convention=convention)
    half = 0.5 * w if convention == "corrected" else w
    t = np.stack([np.cos(theta), -np.sin(theta)], axis=-1)
    return q - half * t, q + half * t


def tangent_left_end_theta_max(
    length_m: float,
    width_m: float,
    rho_m: float,
    *,
    criterion: Literal["height", "distance"] = "height",
) -> float:
    """Turn angle that maximises the left end of the tangent deadline, (A.13)-(A.16), corrected.

    With the corrected (4.3) the left end of the tangent deadline has height
    ``y_l = rho sin theta + cos theta (d - rho theta) + (w/2) sin theta``;
    ``dy_l/dtheta = -sin theta (d - rho theta) + (w/2) cos theta = 0`` gives

    * ``criterion='height'``: ``tan theta = (w/2) / (d - rho theta)`` - (A.16) with ``w/2``;

    its squared distance from the GV is
    ``|D_l|^2 = 2 rho^2 (1 - cos theta) + s^2 + 2 rho s sin theta + w rho (1 - cos theta) + w^2/4``
    with ``s = d - rho theta``; the derivative ``rho (w sin theta - 2 s (1 - cos theta))`` vanishes
    at

    * ``criterion='distance'``: ``tan(theta/2) = (w/2) / (d - rho theta)``.

    Parameters
    ----------
    length_m : float
        Path length ``d = v t`` [m].
    width_m : float
        Deadline width ``w`` [m].
    rho_m : float
        Turning radius [m].
    criterion : {'height', 'distance'}

    Returns
    -------
    float
        ``theta_max`` [rad], the root in ``(0, min(pi/2, d/rho))`` (``d/rho`` if there is none).
    """
    d = check_positive("length_m", length_m)
    w = check_positive("width_m", width_m)
    rho = check_positive("rho_m", rho_m)
    if criterion == "height":

        def g(th: float) -> float:
            return float(np.sin(th) * (d - rho * th) - 0.5 * w * np.cos(th))

    elif criterion == "distance":

        def g(th: float) -> float:
            return float(2.0 * (d - rho * th) * (1.0 - np.cos(th)) - w * np.sin(th))

    else:
        raise ParameterError(
            f"{criterion!r} is not a valid criterion, must be one of 'height', 'distance'"
        )
    hi = min(0.5 * np.pi if criterion == "height" else np.pi, d / rho)
    lo = 1e-12
    if g(lo) * g(hi) > 0.0:
        return float(hi)
    return float(brentq(g, lo, hi, xtol=1e-14))


# ---------------------------------------------------------------------------------------------
# Numerical outer boundary of the set of possible deadlines
# ---------------------------------------------------------------------------------------------


def _grid(upper: float, step: float) -> NDArray[np.float64]:
    """``0, step, 2 step, ...`` up to ``upper`` inclusive (nested under halving of ``step``)."""
    if upper <= 0.0:
        return np.zeros(1)
    g = np.arange(0.0, upper, step)
    return np.append(g, upper) if upper - g[-1] > 1e-12 * max(upper, 1.0) else g


def extremal_end_poses(
    length_m: float,
    rho_m: float,
    width_m: float,
    *,
    spacing_m: float,
    final_turn_max_rad: float = np.pi,
    include_ccc: bool | None = None,
    mirror: bool = True,
) -> NDArray[np.float64]:
    """End poses of the paths that can put a deadline point on the outer boundary of the set D(t).

    A deadline point is a point rigidly attached to the vehicle at lateral offset ``l`` (``|l| <=
    w/2``). By the maximum principle, a pose whose deadline point lies on the boundary of the set of
    possible deadlines (with outward normal ``e``) is reached by a bang-bang path whose switches lie
    on the line through that point parallel to ``e``, with any straight piece on that line: turn,
    straight, turn (CSC) or turns only (CC, CCC). This returns a grid over

    * CSC, first turn right by ``a in [0, min(2 pi, d/rho)]``, straight, final turn right or left by
      ``b in [0, final_turn_max]``, straight length ``d - rho (a + b) >= 0``;
    * CC, the ``d - rho (a + b) = 0`` edge of the CSC grid;
    * CCC (right-left-right, ``a, b <= 2 pi``), only when its end points can reach the outer
      boundary at all: every point of a CCC path is within ``6 rho`` of the start, so with
      ``include_ccc=None`` it is added only if ``6 rho + w/2 >= d - (pi + 2) rho`` (in every
      direction a turn of at most pi followed by a straight reaches that far);

    and, with ``mirror``, their mirror images (paths that turn left first). The grid steps are
    ``spacing / d`` for ``a`` and ``spacing / (2 rho + w/2)`` for ``b``, so neighbouring end points
    move by at most about ``spacing`` [m]; halving ``spacing`` gives a grid that contains this one.

    Parameters
    ----------
    length_m : float
        Path length ``d`` [m].
    rho_m : float
        Minimum turning radius [m].
    width_m : float
        Deadline width ``w`` [m] (sets the ``b`` step and the CCC test).
    spacing_m : float
        Target distance between neighbouring end points [m].
    final_turn_max_rad : float
        Largest final turn ``b`` [rad]; ``pi`` suffices (checked in the tests against ``2 pi``).
    include_ccc : bool or None
        Force CCC paths in or out; ``None`` decides as above.
    mirror : bool
        Append the mirror images ``(-x, y, pi - heading)``.

    Returns
    -------
    ndarray, shape (N, 3)
        End poses ``(x [m], y [m], heading [rad])``.
    """
    d = check_positive("length_m", length_m)
    rho = check_positive("rho_m", rho_m)
    w = check_positive("width_m", width_m)
    h = check_positive("spacing_m", spacing_m)
    bmax_req = check_positive("final_turn_max_rad", final_turn_max_rad)
    total = d / rho  # total turning budget [rad] if the whole path were an arc
    da = h / d
    db = h / (2.0 * rho + 0.5 * w)
    a = _grid(min(2.0 * np.pi, total), da)
    b = _grid(min(bmax_req, total), db)
    poses = []
    A, B = np.meshgrid(a, b, indexing="ij")
    ok = rho * (A + B) <= d * (1 + 1e-12)
    A, B = A[ok], B[ok]
    s = np.maximum(d - rho * (A + B), 0.0)
    for final in (-1.0, 1.0):  # final turn right (-1, clockwise) or left (+1)
        kappa = np.stack([-np.ones_like(A), np.zeros_like(A), final * np.ones_like(A)], -1) / rho
        seg = np.stack([rho * A, s, rho * B], -1)
        end, _ = integrate_piecewise_curvature(kappa, seg)
        poses.append(end)
        # CC edge: the straight part vanishes exactly
        a_cc = a[a <= total]
        b_cc = total - a_cc
        keep = b_cc <= 2.0 * np.pi
        a_cc, b_cc = a_cc[keep], b_cc[keep]
        kappa = np.stack([-np.ones_like(a_cc), final * np.ones_like(a_cc)], -1) / rho
        end, _ = integrate_piecewise_curvature(kappa, np.stack([rho * a_cc, rho * b_cc], -1))
        poses.append(end)
    if include_ccc is None:
        include_ccc = 6.0 * rho + 0.5 * w >= d - (np.pi + 2.0) * rho
    if include_ccc:
        step = h / (2.0 * rho + 0.5 * w)
        a3 = _grid(min(2.0 * np.pi, total), step)
        A3, B3 = np.meshgrid(a3, a3, indexing="ij")
        C3 = total - A3 - B3
        ok3 = (C3 >= 0.0) & (C3 <= 2.0 * np.pi)
        A3, B3, C3 = A3[ok3], B3[ok3], C3[ok3]
        kappa = np.stack([-np.ones_like(A3), np.ones_like(A3), -np.ones_like(A3)], -1) / rho
        end, _ = integrate_piecewise_curvature(kappa, rho * np.stack([A3, B3, C3], -1))
        poses.append(end)
    out = np.concatenate(poses, axis=0)
    if mirror:
        out = np.concatenate([out, out * np.array([-1.0, 1.0, -1.0]) + [0.0, 0.0, np.pi]], axis=0)
    out[:, 2] = np.mod(out[:, 2] + np.pi, 2.0 * np.pi) - np.pi
    return out


def polar_envelope(
    points: ArrayLike,
    n_bins: int,
    *,
    out: NDArray[np.float64] | None = None,
    argmax_points: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """Largest distance from the origin of the points in each of ``n_bins`` equal polar sectors.

    Sector ``j`` covers polar angles ``[-pi + j 2pi/n, -pi + (j+1) 2pi/n)``.

    Parameters
    ----------
    points : array_like, shape (N, 2)
    n_bins : int
    out : ndarray, shape (n_bins,), optional
        Running maxima to update in place (start with ``-inf``).
    argmax_points : ndarray, shape (n_bins, 2), optional
        Updated in place with the point attaining each sector's maximum.

    Returns
    -------
    ndarray, shape (n_bins,)
        Sector maxima [m]; ``-inf`` for empty sectors.

    Examples
    --------
    >>> polar_envelope(np.zeros((0, 2)), 4).tolist()
    [-inf, -inf, -inf, -inf]
    >>> polar_envelope([[1.0, 0.0], [0.0, 2.0], [0.0, 3.0]], 4).tolist()
    [-inf, -inf, 1.0, 3.0]
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    env = np.full(n_bins, -np.inf) if out is None else out
    if p.shape[0] == 0:
        return env
    r = np.hypot(p[:, 0], p[:, 1])
    j = _sector_index(np.arctan2(p[:, 1], p[:, 0]), n_bins)
    chunk_max = np.full(n_bins, -np.inf)
    np.maximum.at(chunk_max, j, r)
    if argmax_points is not None:
        hit = r >= chunk_max[j]  # points attaining their sector's maximum within this batch
        better = chunk_max > env
        sel = hit & better[j]
        argmax_points[j[sel]] = p[sel]
    np.maximum(env, chunk_max, out=env)
    return env


def _sector_index(angle_rad: NDArray[np.float64], n_bins: int) -> NDArray[np.intp]:
    j = np.floor((np.asarray(angle_rad) + np.pi) * (n_bins / (2.0 * np.pi))).astype(np.intp)
    return np.clip(j, 0, n_bins - 1)


@dataclass(frozen=True)
class DeadlineBoundary:
    """Outer boundary of the set of possible deadlines, as a polar envelope around the GV.

    ``radius_m[j]`` is the largest distance from the GV of any possible deadline point whose polar
    angle lies in sector ``j`` (``[-pi + j dphi, -pi + (j+1) dphi)``, ``dphi = 2 pi / n``), for the
    GV at the origin with heading ``pi/2``. The numeric value is a lower bound of the exact one
    (all samples are possible deadline points); ``tolerance_m`` is the largest change of any sector
    maximum between spacing ``2 h`` and ``h``. Under first-order (or faster) convergence in ``h``
    the exact sector maxima lie in ``[radius_m, radius_m + tolerance_m]``.

    Attributes
    ----------
    sector_center_rad : ndarray, shape (n,)
        Sector centres [rad].
    radius_m : ndarray, shape (n,)
        Sector maxima [m] (``nan`` where a sector holds no deadline point).
    argmax_points_m : ndarray, shape (n, 2)
        The deadline point attaining each sector maximum [m].
    tolerance_m : float
        Accuracy estimate by refinement [m] (``nan`` if not estimated).
    length_m, width_m, rho_m, spacing_m : float
        ``d_map``, ``w``, ``rho`` and the grid spacing ``h`` used [m].
    """

    sector_center_rad: NDArray[np.float64]
    radius_m: NDArray[np.float64]
    argmax_points_m: NDArray[np.float64]
    tolerance_m: float
    length_m: float
    width_m: float
    rho_m: float
    spacing_m: float
    coarse_radius_m: NDArray[np.float64] | None = field(default=None, repr=False)

    @property
    def n_sectors(self) -> int:
        """Number of polar sectors."""
        return int(self.radius_m.size)

    @property
    def max_radius_m(self) -> float:
        """Largest distance of any possible deadline point from the GV [m]."""
        return float(np.nanmax(self.radius_m))

    @property
    def forward_min_radius_m(self) -> float:
        """Nearest forward extent: the smallest sector maximum over the half plane ``y >= 0`` [m].

        This estimates the radius of the largest half disc ``{|p| <= r, y >= 0}`` whose arc lies
        inside the outer envelope. Because a sector maximum may sit anywhere in its sector, each
        forward sector (polar angle in ``[0, pi]``) is credited with the smallest of its own and
        its two neighbours' maxima (which also brings in the sectors just below ``0`` and ``pi``).
        An empty sector counts as radius 0.
        """
        r = np.where(np.isfinite(self.radius_m), self.radius_m, 0.0)
        n = r.size
        j = np.arange(n // 2, n)
        lowest = np.minimum(np.minimum(r[j - 1], r[j]), r[(j + 1) % n])
        return float(lowest.min())

    def polyline(self) -> NDArray[np.float64]:
        """The envelope as a closed polyline through the sector maxima at the sector centres [m]."""
        ok = np.isfinite(self.radius_m)
        c, r = self.sector_center_rad[ok], self.radius_m[ok]
        pts = np.stack([r * np.cos(c), r * np.sin(c)], axis=-1)
        return np.concatenate([pts, pts[:1]], axis=0)

    def forward_arc_length_m(self) -> float:
        """Length of the envelope polyline over the forward half plane (polar angle 0..pi) [m]."""
        c = self.sector_center_rad
        ok = np.isfinite(self.radius_m) & (c >= 0.0) & (c <= np.pi)
        r, c = self.radius_m[ok], c[ok]
        pts = np.stack([r * np.cos(c), r * np.sin(c)], axis=-1)
        return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))

    def excess_m(self, points: ArrayLike) -> NDArray[np.float64]:
        """How far each point lies beyond the envelope of its sector [m] (``<= 0`` means inside)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        j = _sector_index(np.arctan2(p[:, 1], p[:, 0]), self.n_sectors)
        r = self.radius_m[j]
        beyond: NDArray[np.float64] = np.hypot(p[:, 0], p[:, 1]) - np.where(np.isfinite(r), r, 0.0)
        return beyond

    def contains(self, points: ArrayLike, tolerance_m: float | None = None) -> NDArray[np.bool_]:
        """Whether points lie within the envelope of their sector plus ``tolerance_m`` [m]."""
        tol = self.tolerance_m if tolerance_m is None else float(tolerance_m)
        tol = 0.0 if not np.isfinite(tol) else tol
        return self.excess_m(points) <= tol


def _envelope_at_spacing(
    length_m: float,
    width_m: float,
    rho_m: float,
    spacing_m: float,
    n_sectors: int,
    n_interior: int,
    final_turn_max_rad: float,
    include_ccc: bool | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    poses = extremal_end_poses(
        length_m,
        rho_m,
        width_m,
        spacing_m=spacing_m,
        final_turn_max_rad=final_turn_max_rad,
        include_ccc=include_ccc,
    )
    offsets = np.linspace(-0.5 * width_m, 0.5 * width_m, 2 + n_interior)
    env = np.full(n_sectors, -np.inf)
    arg = np.full((n_sectors, 2), np.nan)
    chunk = max(1, 2_000_000 // offsets.size)
    for i in range(0, poses.shape[0], chunk):
        pts = deadline_points(poses[i : i + chunk], offsets).reshape(-1, 2)
        polar_envelope(pts, n_sectors, out=env, argmax_points=arg)
    env[~np.isfinite(env)] = np.nan
    return env, arg


def deadline_boundary(
    length_m: float,
    width_m: float,
    rho_m: float,
    *,
    spacing_m: float | None = None,
    n_sectors: int = 720,
    n_interior: int = 0,
    final_turn_max_rad: float = np.pi,
    include_ccc: bool | None = None,
    estimate_tolerance: bool = True,
) -> DeadlineBoundary:
    """Outer boundary of the set of possible deadlines D(t) (ch. 4.2) computed numerically.

    The thesis calls the exact boundary "computationally difficult" and only bounds it. Here the
    deadline points of a dense family of extremal end poses (:func:`extremal_end_poses`) are
    reduced to their polar envelope: in each of ``n_sectors`` polar sectors around the GV, the
    largest distance of a deadline point. By default only the two ends of each deadline are used
    (``n_interior=0``): an interior point of a deadline is never farther out than the sector
    envelope of its neighbours' ends, which the tests check with ``n_interior > 0``.

    Accuracy: the envelope is computed at spacing ``h`` and ``2 h`` (the coarse grid is a subset of
    the fine one, so the sector maxima can only grow); ``tolerance_m`` is the largest growth.

    Parameters
    ----------
    length_m : float
        Map distance ``d_map = v_gv t_map`` [m], the length of every GV path.
    width_m : float
        Deadline width ``w`` [m].
    rho_m : float
        Minimum turning radius of the GV [m].
    spacing_m : float, optional
        Grid spacing ``h`` of end points [m]; default ``(d_map + w/2) / 500``.
    n_sectors : int
        Number of polar sectors (default 720, i.e. 0.5 deg).
    n_interior : int
        Interior points per deadline in addition to its two ends.
    final_turn_max_rad : float
        Largest final turn of the CSC family [rad].
    include_ccc : bool or None
        Passed to :func:`extremal_end_poses`.
    estimate_tolerance : bool
        Also compute at ``2 h`` and set ``tolerance_m``; otherwise ``tolerance_m`` is ``nan``.

    Returns
    -------
    DeadlineBoundary
    """
    d = check_positive("length_m", length_m)
    w = check_positive("width_m", width_m)
    rho = check_positive("rho_m", rho_m)
    if int(n_sectors) != n_sectors or n_sectors < 4 or n_sectors % 4:
        raise ParameterError(f"n_sectors must be a multiple of 4 and >= 4, got {n_sectors!r}")
    if int(n_interior) != n_interior or n_interior < 0:
        raise ParameterError(f"n_interior must be an integer >= 0, got {n_interior!r}")
    h = (d + 0.5 * w) / 500.0 if spacing_m is None else check_positive("spacing_m", spacing_m)
    n = int(n_sectors)
    env, arg = _envelope_at_spacing(
        d, w, rho, h, n, int(n_interior), final_turn_max_rad, include_ccc
    )
    tol = float("nan")
    coarse = None
    if estimate_tolerance:
        coarse, _ = _envelope_at_spacing(
            d, w, rho, 2.0 * h, n, int(n_interior), final_turn_max_rad, include_ccc
        )
        both = np.isfinite(env) & np.isfinite(coarse)
        tol = float(np.max(env[both] - coarse[both])) if both.any() else float("nan")
    centers = np.asarray(-np.pi + (np.arange(n) + 0.5) * (2.0 * np.pi / n), dtype=np.float64)
    return DeadlineBoundary(
        sector_center_rad=centers,
        radius_m=env,
        argmax_points_m=arg,
        tolerance_m=tol,
        length_m=d,
        width_m=w,
        rho_m=rho,
        spacing_m=h,
        coarse_radius_m=coarse,
    )


# ---------------------------------------------------------------------------------------------
# Movement transform (A.9)-(A.10)
# ---------------------------------------------------------------------------------------------


def movement_transform(points: ArrayLike, gv_poses: ArrayLike) -> NDArray[np.float64]:
    """Move points given relative to the GV start pose to a new GV pose, (A.9)-(A.10) corrected.

    A point ``p`` defined for the GV at the origin with heading ``pi/2`` becomes
    ``P + Rot(h - pi/2) p`` for the GV at ``(P, h)``. After a right turn through ``phi`` the heading
    is ``h = pi/2 - phi``, so the rotation is by ``-phi`` (clockwise); (A.9)-(A.10) as printed
    rotate by ``+phi``. (A.11)-(A.12) additionally repeat the x-expression where the y-expression
    belongs, and use the right end (``+w cos``, ``-w sin``) while the text says left end.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        Points in the start frame [m].
    gv_poses : array_like, shape (M, 3)
        New GV poses ``(x [m], y [m], heading [rad])``.

    Returns
    -------
    ndarray, shape (M, N, 2)
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    g = np.atleast_2d(np.asarray(gv_poses, dtype=float))
    rot = g[:, 2] - START_HEADING_RAD
    c, s = np.cos(rot)[:, None], np.sin(rot)[:, None]
    x = g[:, 0:1] + c * p[None, :, 0] - s * p[None, :, 1]
    y = g[:, 1:2] + s * p[None, :, 0] + c * p[None, :, 1]
    return np.stack([x, y], axis=-1)


def shifted_deadline_sets(
    boundary_points_m: ArrayLike,
    rho_m: float,
    gv_speed_mps: float,
    t_mov_s: float,
    *,
    n_moves: int = 21,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Deadline-set boundaries after the GV moves for ``t_mov`` (Fig. 4.1), (A.9)-(A.12) corrected.

    The GV moves ``v_gv t_mov`` along the turn-then-straight paths of
    :func:`turn_then_straight_poses`
    (both sides, ``n_moves`` turn angles ``phi`` from the largest left to the largest right turn),
    and the given boundary is carried along by :func:`movement_transform`. The union over *all*
    reachable GV moves is exactly the deadline set for path length ``d_map + v_gv t_mov`` (paths
    concatenate), which the tests use as an independent check.

    Parameters
    ----------
    boundary_points_m : array_like, shape (N, 2)
        Boundary of the deadline set for the GV at the origin with heading ``pi/2`` [m].
    rho_m : float
        Minimum turning radius [m].
    gv_speed_mps : float
        GV speed [m/s].
    t_mov_s : float
        Time the GV moves [s].
    n_moves : int
        Number of GV moves (odd includes straight ahead).

    Returns
    -------
    gv_poses : ndarray, shape (n_moves, 3)
        The GV poses after the move.
    shifted : ndarray, shape (n_moves, N, 2)
        The carried boundaries [m].
    """
    rho = check_positive("rho_m", rho_m)
    v = check_positive("gv_speed_mps", gv_speed_mps)
    t = check_nonnegative("t_mov_s", t_mov_s)
    if int(n_moves) != n_moves or n_moves < 1:
        raise ParameterError(f"n_moves must be an integer >= 1, got {n_moves!r}")
    move = v * t
    phi_max = move / rho
    phi = np.linspace(-phi_max, phi_max, int(n_moves))
    right = turn_then_straight_poses(np.abs(phi), rho, move, side="right")
    left = turn_then_straight_poses(np.abs(phi), rho, move, side="left")
    poses = np.where((phi >= 0.0)[:, None], right, left)
    return poses, movement_transform(boundary_points_m, poses)
