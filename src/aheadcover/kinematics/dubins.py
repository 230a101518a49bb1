"""Dubins curves for UAV steering: a thin layer over OMPL's ``DubinsStateSpace``.

The thesis uses Dubins curves as the UAV's steering function and "adds a radius of 1 m to
all turns" (ch. 5.5). Travel between sweep lines is directed (from the end of one line,
heading along it, to the start of the next, heading along that one), so the *asymmetric*
Dubins distance is needed: ``DubinsStateSpace(radius, isSymmetric=False)``. With
``isSymmetric=True`` OMPL returns ``min(d(a, b), d(b, a))``, which is not a travel length.

Poses are ``(x_m, y_m, heading_rad)`` with the heading counter-clockwise from +x.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aheadcover.errors import ParameterError, check_positive

__all__ = ["dubins_length_matrix", "dubins_lengths", "dubins_path"]

FloatArray = NDArray[np.float64]


def _poses(name: str, value: ArrayLike) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ParameterError(f"{name} must be (x_m, y_m, heading_rad) poses, shape (n, 3)")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} contain NaN or infinite values")
    return arr


def _space(radius_m: float) -> Any:
    from ompl import base as ob
    from ompl import util as ou

    ou.noOutputHandler()
    return ob.DubinsStateSpace(check_positive("turn radius", radius_m), False)


def dubins_lengths(start: ArrayLike, end: ArrayLike, radius_m: float) -> FloatArray:
    """Length [m] of the shortest Dubins path from each ``start`` pose to each ``end`` pose.

    Parameters
    ----------
    start, end : (n, 3) array_like
        Poses ``(x_m, y_m, heading_rad)``; pairs are taken row by row.
    radius_m : float
        Minimum turning radius [m].

    Returns
    -------
    (n,) array

    Examples
    --------
    >>> float(dubins_lengths([0, 0, 0], [10, 0, 0], 1.0)[0])
    10.0
    """
    a = _poses("start", start)
    b = _poses("end", end)
    if a.shape != b.shape:
        raise ParameterError(f"start and end must have the same shape, got {a.shape}, {b.shape}")
    sp = _space(radius_m)
    sa, sb = sp.allocState(), sp.allocState()
    out = np.empty(a.shape[0])
    dist = sp.distance
    for k in range(a.shape[0]):
        sa.setX(a[k, 0])
        sa.setY(a[k, 1])
        sa.setYaw(a[k, 2])
        sb.setX(b[k, 0])
        sb.setY(b[k, 1])
        sb.setYaw(b[k, 2])
        out[k] = dist(sa, sb)
    del sa, sb, dist, sp
    return out


def dubins_length_matrix(start: ArrayLike, end: ArrayLike, radius_m: float) -> FloatArray:
    """``(n, m)`` Dubins lengths [m] from every ``start`` pose to every ``end`` pose."""
    a = _poses("start", start)
    b = _poses("end", end)
    sp = _space(radius_m)
    sa, sb = sp.allocState(), sp.allocState()
    out = np.empty((a.shape[0], b.shape[0]))
    dist = sp.distance
    for i in range(a.shape[0]):
        sa.setX(a[i, 0])
        sa.setY(a[i, 1])
        sa.setYaw(a[i, 2])
        row = out[i]
        for j in range(b.shape[0]):
            sb.setX(b[j, 0])
            sb.setY(b[j, 1])
            sb.setYaw(b[j, 2])
            row[j] = dist(sa, sb)
    del sa, sb, dist, sp
    return out


def dubins_path(start: ArrayLike, end: ArrayLike, radius_m: float,
                step_m: float = 1.0) -> FloatArray:
    """Points ``(k, 3)`` (x_m, y_m, heading_rad) every ``step_m`` or closer along the path."""
    a = _poses("start", start)[0]
    b = _poses("end", end)[0]
    step = check_positive("step_m", step_m)
    sp = _space(radius_m)
    sa, sb, so = sp.allocState(), sp.allocState(), sp.allocState()
    for s, p in ((sa, a), (sb, b)):
        s.setX(p[0])
        s.setY(p[1])
        s.setYaw(p[2])
    length = sp.distance(sa, sb)
    n = max(2, int(np.ceil(length / step)) + 1)
    out = np.empty((n, 3))
    for k, t in enumerate(np.linspace(0.0, 1.0, n)):
        sp.interpolate(sa, sb, float(t), so)
        out[k] = (so.getX(), so.getY(), so.getYaw())
    del sa, sb, so, sp
    return out
