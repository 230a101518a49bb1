"""Turn-aware plans (thesis 6.4.1): fly any plan's transits as Dubins paths.

The thesis's plans have corners — a single integrator turns on the spot. A UAV with a
minimum turning radius ρ cannot; the honest way to fly a plan is to keep what covers the
corridor (the traversals, exactly) and replace each transit by the shortest Dubins path from
the end of one traversal to the start of the next (OMPL's Dubins state space, rebuilt as exact
arcs and lines by :func:`aheadcover.kinematics.dubins.dubins_arcpath`). Every traversal still
starts no earlier than it did in the original plan (its information), so the smoothed plan is
as online as the original; it is only longer, and the simulator tells what that costs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from aheadcover.errors import check_positive
from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.kinematics.dubins import dubins_arcpath
from aheadcover.plans.base import Planner, plans_by_speed
from aheadcover.plans.plan import Plan

#: Labels of the pieces kept exactly; everything between two of them is re-flown.
KEPT = ("traversal", "sweep", "route")


def _blocks(plan: Plan) -> list[tuple[str, ArcPath, float]]:
    """Runs of equally labelled pieces: (label, their path, start time of the first)."""
    out: list[tuple[str, ArcPath, float]] = []
    i = 0
    labels = plan.labels
    while i < len(labels):
        j = i
        while j + 1 < len(labels) and labels[j + 1] == labels[i] and labels[i] not in KEPT:
            j += 1
        p = plan.path
        sub = ArcPath(p.x0[i:j + 1], p.y0[i:j + 1], p.heading0[i:j + 1], p.curvature[i:j + 1],
                      p.length[i:j + 1])
        out.append((labels[i], sub, float(plan.start_time_s[i])))
        i = j + 1
    return out


def with_dubins_transits(plan: Plan, turn_radius_m: float) -> Plan:
    """``plan`` with every transit between two kept pieces replaced by a Dubins path."""
    rho = check_positive("turn radius", turn_radius_m)
    blocks = _blocks(plan)
    segs: list[ArcPath] = []
    labels: list[str] = []
    earliest: list[float] = []
    k = 0
    while k < len(blocks):
        label, path, t0 = blocks[k]
        if label in KEPT or not segs or k == len(blocks) - 1:
            if label in KEPT and segs and labels[-1] in KEPT:  # two kept pieces meet at a corner
                turn = dubins_arcpath(segs[-1].end_pose(), path.start_pose(), rho)
                if turn is not None:
                    segs.append(turn)
                    labels.append("turn")
                    earliest.append(0.0)
            segs.append(path)
            labels.append(label)
            earliest.append(t0 if label in KEPT else 0.0)
            k += 1
            continue
        # a run of non-kept pieces between kept ones: fly it as one Dubins path
        nxt = k
        while nxt < len(blocks) and blocks[nxt][0] not in KEPT:
            nxt += 1
        if nxt == len(blocks):  # trailing transit: keep as planned
            for lab, pth, _ in blocks[k:]:
                segs.append(pth)
                labels.append(lab)
                earliest.append(0.0)
            break
        turn = dubins_arcpath(segs[-1].end_pose(), blocks[nxt][1].start_pose(), rho)
        if turn is not None:
            segs.append(turn)
            labels.append("transit")
            earliest.append(0.0)
        k = nxt
    return Plan.from_segments(segs, labels, plan.speed_mps, earliest,
                              planner=f"{plan.planner}+dubins({rho:g} m)")


@dataclass
class TurnAwarePlanner:
    """Any planner, flown with Dubins transits of radius ``turn_radius_m``."""

    base: Planner
    turn_radius_m: float

    @property
    def name(self) -> str:
        """The base planner's name with ``+dubins``."""
        return f"{self.base.name}+dubins"

    def plan(self, corridor: Corridor, uav_speed_mps: float,
             progress: Callable[[float], None] | None = None) -> Plan:
        """The base planner's plan with Dubins transits."""
        return self.plans_by_speed(corridor, progress)(uav_speed_mps)

    def plans_by_speed(self, corridor: Corridor, progress: Callable[[float], None] | None = None
                       ) -> Callable[[float], Plan]:
        """The plan at any speed (the base planner's geometry reused where it can be)."""
        base = plans_by_speed(self.base, corridor, progress)
        return lambda v: with_dubins_transits(base(v), self.turn_radius_m)
