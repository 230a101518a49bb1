"""Every closed-form bound of thesis ch. 3–4 and appendix A, one function each.

Known route (ch. 3): :mod:`aheadcover.theory.known`.
"""

from aheadcover.theory.known import (
    effective_footprint,
    known_route_speeds,
    lawnmower_period_ratio,
    single_curve_ratio,
    straight_ratio,
    sufficient_ratio,
    worst_case_gv_distance,
    worst_case_ratio,
    worst_case_uav_distance,
)

__all__ = [
    "effective_footprint",
    "known_route_speeds",
    "lawnmower_period_ratio",
    "single_curve_ratio",
    "straight_ratio",
    "sufficient_ratio",
    "worst_case_gv_distance",
    "worst_case_ratio",
    "worst_case_uav_distance",
]
