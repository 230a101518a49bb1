"""Closed-form results for a known route (thesis ch. 3.4), one function per equation.

Ratios are UAV distance (or speed) over ground-vehicle distance (or speed).
"""

from __future__ import annotations

from aheadcover.errors import ParameterError, check_positive


def _wf(width_m: float, footprint_m: float) -> tuple[float, float]:
    w = check_positive("width_m", width_m)
    f = check_positive("footprint_m", footprint_m)
    if f >= w:
        raise ParameterError(f"footprint_m ({f:g}) must be < width_m ({w:g}); for f >= w the "
                             "UAV simply follows the route at the vehicle's speed (ratio 1)")
    return w, f


def straight_ratio(width_m: float, footprint_m: float) -> float:
    """(3.3) Lemma 3.4.2: the optimal plan on a straight route needs ``w/f``."""
    w, f = _wf(width_m, footprint_m)
    return w / f


def lawnmower_period_ratio(width_m: float, footprint_m: float) -> float:
    """Remark after Lemma 3.4.2: ``(2(w−f) + 2f) / (2f) = w/f`` for the straight lawn mower."""
    w, f = _wf(width_m, footprint_m)
    return (2 * (w - f) + 2 * f) / (2 * f)


def worst_case_gv_distance(width_m: float, footprint_m: float, radius_m: float) -> float:
    """(3.5) Vehicle distance between two traversals on an arc of radius ``r >= w/2``.

    Traversal ends are ``f`` apart at the corridor edge: ``d_gv = r·f/(w/2 + r)``.
    """
    w, f = _wf(width_m, footprint_m)
    r = check_positive("radius_m", radius_m)
    if r < w / 2:
        raise ParameterError(f"radius_m ({r:g}) must be >= w/2 = {w / 2:g} (class P)")
    return r * f / (w / 2 + r)


def worst_case_uav_distance(width_m: float, footprint_m: float, radius_m: float) -> float:
    """(3.6) UAV distance per traversal + transit on the outer side: ``(w−f) + ((w−f)/2 + r)·θ``.

    ``θ = f/(w/2 + r)``; the thesis bounds it by ``w``.
    """
    w, f = _wf(width_m, footprint_m)
    theta = worst_case_gv_distance(w, f, radius_m) / radius_m
    return (w - f) + ((w - f) / 2 + radius_m) * theta


def worst_case_ratio(width_m: float, footprint_m: float, radius_m: float | None = None) -> float:
    """(3.7) ``d_uav/d_gv`` of the alternating-arc path of Fig. 3.4 (exact, not the bound).

    At ``r = w/2`` this is ``2w/f − f/w``, just under the bound (3.8) ``2w/f``.
    """
    w, f = _wf(width_m, footprint_m)
    r = w / 2 if radius_m is None else radius_m
    return worst_case_uav_distance(w, f, r) / worst_case_gv_distance(w, f, r)


def sufficient_ratio(width_m: float, footprint_m: float) -> float:
    """(3.8) Theorem 3.4.4: Conformal needs at most ``2w/f``."""
    w, f = _wf(width_m, footprint_m)
    return 2 * w / f


def single_curve_ratio(width_m: float, footprint_m: float, radius_m: float | None = None) -> float:
    """(3.9) Near-worst single curve: ``1 + (w−f)/f · (r + w/2)/r``; ``2w/f − 1`` at ``r = w/2``."""
    w, f = _wf(width_m, footprint_m)
    r = w / 2 if radius_m is None else check_positive("radius_m", radius_m)
    return 1 + (w - f) / f * (r + w / 2) / r


def known_route_speeds(width_m: float, footprint_m: float, gv_speed_mps: float) -> dict[str, float]:
    """The necessary (3.3) and sufficient (3.8) UAV speeds [m/s] for a known route.

    For ``f >= w`` both are ``v_gv`` (ch. 3.2: fly along the route).
    """
    v = check_positive("gv_speed_mps", gv_speed_mps)
    if check_positive("footprint_m", footprint_m) >= check_positive("width_m", width_m):
        # ch. 3.2: with f >= w the UAV simply follows the route at the vehicle's speed
        return {"lower_bound_mps": v, "upper_bound_mps": v, "lower_ratio": 1.0, "upper_ratio": 1.0}
    return {
        "lower_bound_mps": straight_ratio(width_m, footprint_m) * v,
        "upper_bound_mps": sufficient_ratio(width_m, footprint_m) * v,
        "lower_ratio": straight_ratio(width_m, footprint_m),
        "upper_ratio": sufficient_ratio(width_m, footprint_m),
    }


def effective_footprint(footprint_m: float, tracking_error_m: float) -> float:
    """(6.1.1) Footprint left for planning when the UAV may be ``d_err`` off its path.

    ``f_eff = f·(1 − d_err/f) = f − d_err``; every speed bound scales with ``1/f_eff``.
    """
    f = check_positive("footprint_m", footprint_m)
    d = float(tracking_error_m)
    if not (0.0 <= d < f):
        raise ParameterError(f"tracking error must be in [0, footprint) = [0, {f:g}), got {d!r}")
    return f * (1.0 - d / f)
