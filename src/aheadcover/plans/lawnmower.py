"""The naive, static comparison: a classic boustrophedon over the corridor's bounding strip.

This is what a ground-control station's survey pattern would fly if handed the
corridor as an area: take the smallest rectangle that contains the corridor
(shapely's minimum rotated rectangle of its outline), sweep lines across its
long axis spaced ``≤ f`` apart with the footprint centred (line length =
strip width − f), alternating direction, joined by straight moves along the
strip's sides. It is planned once with the whole route known (offline) and
flown without waits; on a straight route it is the optimal plan of Fig. 3.3,
on a curved one it wastes effort on everything the strip holds beyond the corridor.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import shapely

from aheadcover.errors import check_choice
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.plans.base import SIDES
from aheadcover.plans.plan import Plan


class LawnmowerPlanner:
    """Boustrophedon over the corridor's minimum bounding rectangle (offline).

    Parameters
    ----------
    start_side : {'left', 'right'}
        The first line starts on this side of the route's start.
    """

    name = "lawnmower"

    def __init__(self, start_side: str = "left") -> None:
        self.start_side = check_choice("start side", start_side, SIDES)

    def strip(self, corridor: Corridor) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[float, ...]]:
        """Origin, long-axis unit vector ``u``, cross-axis ``v`` and extents ``(u0, u1, v0, v1)``."""
        route = corridor.route
        s = route.path.sample(max(1.0, min(corridor.footprint_m, corridor.width_m) / 4))
        p, _, n = route.frame(s)
        h = 0.5 * corridor.width_m
        outline = np.concatenate([p + h * n, p - h * n])
        rect = shapely.minimum_rotated_rectangle(shapely.MultiPoint(outline))
        corners = np.asarray(rect.exterior.coords)[:4]
        e1 = corners[1] - corners[0]
        e2 = corners[2] - corners[1]
        u = e1 if np.hypot(*e1) >= np.hypot(*e2) else e2
        u = u / np.hypot(*u)
        # orient u along the route's overall direction of travel
        if np.dot(route.position(route.length_m) - route.position(0.0), u) < 0:
            u = -u
        v = np.array([-u[1], u[0]])
        origin = route.position(0.0)
        pu = (outline - origin) @ u
        pv = (outline - origin) @ v
        return origin, u, v, (float(pu.min()), float(pu.max()), float(pv.min()), float(pv.max()))

    def plan(self, corridor: Corridor, uav_speed_mps: float,
             progress: Callable[[float], None] | None = None) -> Plan:
        """The boustrophedon over the corridor's strip, flown at ``uav_speed_mps`` [m/s]."""
        return self.plans_by_speed(corridor, progress)(uav_speed_mps)

    def plans_by_speed(self, corridor: Corridor, progress: Callable[[float], None] | None = None
                       ) -> Callable[[float], Plan]:
        """The plan at any speed (the geometry does not depend on it)."""
        segments, labels = self._segments(corridor)
        return lambda v: Plan.from_segments(segments, labels, v, planner=self.name)

    def _segments(self, corridor: Corridor) -> tuple[list[ArcPath], list[str]]:
        f = corridor.footprint_m
        origin, u, v, (u0, u1, v0, v1) = self.strip(corridor)
        length = u1 - u0
        n_lines = max(1, int(np.ceil(max(0.0, length - f) / f - 1e-9)) + 1)
        us = np.array([0.5 * (u0 + u1)]) if n_lines == 1 else np.linspace(u0 + f / 2, u1 - f / 2,
                                                                          n_lines)
        a, b = v0 + f / 2, v1 - f / 2
        segments: list[ArcPath] = []
        labels: list[str] = []
        if b - a <= 1e-9:  # strip no wider than the footprint: fly its centre line
            c = 0.5 * (v0 + v1)
            segments.append(ArcPath.line(origin + (u0 + f / 2) * u + c * v,
                                         origin + (u1 - f / 2) * u + c * v))
            return segments, ["traversal"]
        # the route's left at its start is +v when the route starts along +u
        left_first = self.start_side == "left"
        ends = (b, a) if left_first else (a, b)
        prev = None
        for k, uk in enumerate(us):
            start, stop = (ends if k % 2 == 0 else ends[::-1])
            p0 = origin + uk * u + start * v
            p1 = origin + uk * u + stop * v
            if prev is not None:
                segments.append(ArcPath.line(prev, p0))
                labels.append("transit")
            segments.append(ArcPath.line(p0, p1))
            labels.append("traversal")
            prev = p1
        return segments, labels
