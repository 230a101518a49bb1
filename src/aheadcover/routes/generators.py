"""Route generators: the shapes of the thesis's simulations (ch. 3.5), defined precisely.

The thesis names its test routes "straight, r200 … r1000, random, spiral" without
defining them; ``docs/thesis-notes.md`` records the definitions chosen here:

* ``straight(length)``
* ``arc(radius, angle)``: a lead-in straight then one constant-radius arc;
* ``s_curve(radius)``: a lead-in straight, then alternating left/right arcs of
  ``radius`` and ``turn_deg`` each until ``length`` (the last arc is cut to fit);
  ``rN`` in Table 3.2 is ``s_curve(N)``;
* ``spiral``: radius of curvature falling linearly with arc length from
  ``start_radius`` to ``end_radius`` (no self-overlap for the defaults);
* ``random_route``: piecewise-constant curvature, uniform in
  ``[-max_curvature, max_curvature]`` on stretches of random length, seeded.
"""

from __future__ import annotations

import re

import numpy as np

from aheadcover.errors import ParameterError, check_nonnegative, check_positive
from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import Route

#: Length of the thesis's test routes [m] (Table 3.1: 400 s at 5 m/s).
THESIS_LENGTH_M = 2000.0
#: Straight lead-in before the first curve [m].
LEAD_IN_M = 200.0

KINDS = ("straight", "arc", "s-curve", "spiral", "random")


def straight(length_m: float = THESIS_LENGTH_M) -> Route:
    """A straight route along +x."""
    return Route.straight(length_m)


def arc(radius_m: float, angle_deg: float = 90.0, lead_in_m: float = LEAD_IN_M,
        lead_out_m: float = LEAD_IN_M) -> Route:
    """Lead-in straight, one arc (positive angle turns left), lead-out straight."""
    r = check_positive("radius", radius_m)
    parts: list[tuple[str, float] | tuple[str, float, float]] = []
    if check_nonnegative("lead-in", lead_in_m) > 0:
        parts.append(("straight", lead_in_m))
    parts.append(("arc", r, np.radians(angle_deg)))
    if check_nonnegative("lead-out", lead_out_m) > 0:
        parts.append(("straight", lead_out_m))
    return Route.from_primitives(parts)


def s_curve(radius_m: float, length_m: float = THESIS_LENGTH_M, turn_deg: float = 90.0,
            lead_in_m: float = LEAD_IN_M) -> Route:
    """Lead-in straight, then alternating left/right arcs of ``radius_m``, ``turn_deg`` each."""
    r = check_positive("radius", radius_m)
    total = check_positive("length", length_m)
    turn = np.radians(check_positive("turn angle", turn_deg))
    lead = min(check_nonnegative("lead-in", lead_in_m), total)
    lengths: list[float] = [lead] if lead > 0 else []
    curvs: list[float] = [0.0] if lead > 0 else []
    remaining = total - lead
    sign = 1.0
    while remaining > 1e-9:
        piece = min(r * turn, remaining)
        lengths.append(piece)
        curvs.append(sign / r)
        remaining -= piece
        sign = -sign
    return Route(ArcPath.from_lengths_curvatures(lengths, curvs))


def spiral(start_radius_m: float = 1000.0, end_radius_m: float = 200.0,
           length_m: float = THESIS_LENGTH_M, piece_m: float = 1.0) -> Route:
    """Radius of curvature falling linearly from ``start_radius_m`` to ``end_radius_m``.

    Built from ``piece_m`` pieces, then merged into longer arcs within 2 mm
    (:meth:`ArcPath.simplified`) so planners and the simulator see few pieces.
    """
    r0 = check_positive("start radius", start_radius_m)
    r1 = check_positive("end radius", end_radius_m)
    total = check_positive("length", length_m)
    n = max(1, int(np.ceil(total / check_positive("piece length", piece_m))))
    ds = total / n
    s_mid = (np.arange(n) + 0.5) * ds
    radius = r0 + (r1 - r0) * s_mid / total
    return Route(ArcPath.from_lengths_curvatures(np.full(n, ds), 1.0 / radius).simplified())


def random_route(seed: int, max_curvature_per_m: float = 1 / 200.0,
                 length_m: float = THESIS_LENGTH_M, min_stretch_m: float = 50.0,
                 max_stretch_m: float = 300.0, lead_in_m: float = LEAD_IN_M) -> Route:
    """Random smooth route: stretches of constant curvature drawn uniformly, seeded."""
    kmax = check_positive("max curvature", max_curvature_per_m)
    total = check_positive("length", length_m)
    lo = check_positive("min stretch", min_stretch_m)
    hi = check_positive("max stretch", max_stretch_m)
    if hi < lo:
        raise ParameterError("max stretch must be >= min stretch")
    rng = np.random.default_rng(seed)
    lead = min(check_nonnegative("lead-in", lead_in_m), total)
    lengths: list[float] = [lead] if lead > 0 else []
    curvs: list[float] = [0.0] if lead > 0 else []
    remaining = total - lead
    while remaining > 1e-9:
        piece = min(float(rng.uniform(lo, hi)), remaining)
        lengths.append(piece)
        curvs.append(float(rng.uniform(-kmax, kmax)))
        remaining -= piece
    return Route(ArcPath.from_lengths_curvatures(lengths, curvs))


#: The route types of Table 3.2, in the thesis's order.
THESIS_ROUTES = ("straight", "r200", "r400", "r600", "r800", "r1000", "random", "spiral")


def thesis_route(name: str, seed: int = 0, width_m: float = 400.0) -> Route:
    """A route of Table 3.2 by name (``straight``, ``r200`` … ``r1000``, ``random``, ``spiral``).

    ``random`` has max curvature 1/200 (the thesis's "minimum curvature of 1/200"
    means minimum radius 200 m); ``spiral`` tightens to radius ``w/2``.
    """
    if name == "straight":
        return straight()
    m = re.fullmatch(r"r(\d+(?:\.\d+)?)", name)
    if m:
        return s_curve(float(m.group(1)))
    if name == "random":
        return random_route(seed, 1 / 200.0)
    if name == "spiral":
        return spiral(1000.0, width_m / 2.0)
    raise ParameterError(f"{name!r} is not a thesis route, must be one of "
                         + ", ".join(repr(n) for n in THESIS_ROUTES) + " (or rN for any N)")
