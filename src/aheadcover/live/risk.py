"""What a live session has at risk: cells its UAV can no longer see in time, the margin, why.

:func:`assess` takes the session's *schedule* — every segment given to the UAV, then every
commitment made but held, flown back to back as soon as the UAV is free (the range hold left
out: it is a choice the session can undo) — and scores it with the simulator against

* behind the deadline (``s* <= s(t)``): the time the deadline really reached ``s*`` (the
  session's history; from matched GPS fixes, the time it passed ``s*`` by two noise
  deviations: noise pushes a matched progress ahead, never back);
* ahead of it: the *worst case under the bound*, the earliest the deadline can get there:
  ``max(t + (s* − s(t)) / v_max, Δ + s* / v_max)`` (a deadline that starts no earlier than
  the corridor's delay ``Δ``, the premise of the session's guarantee).

A cell is

* **lost** when it is behind the deadline and was not seen before the deadline reached it,
  and its fate is decided: the planner can make no more commitments that see it (it lies a
  planner step behind the deadline, or the whole route is known and planned);
* **at risk** when it is ahead of the deadline and the schedule sees it only after its worst
  case expiry: a GV at its bound from now on makes it expire unseen.

Cells the schedule does not see yet and whose fate is not decided are neither: commitments
still to come will see them (this is what the session's guarantee covers).

The *margin* is the smallest slack (worst-case expiry − time seen) of the cells ahead of the
deadline that the schedule sees: how much earlier than it may the GV reach them. The
*reasons* are the session's conditions at the time (GV faster than its bound, GV off the
route, no GV fixes, the UAV held by the link range, the UAV behind its schedule); with none of
them, cells at risk mean the UAV speed is too low for this route at the bound.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from aheadcover.errors import ParameterError
from aheadcover.live.gv import LiveEvent
from aheadcover.plans.plan import Plan
from aheadcover.simulation.raster import CorridorRaster
from aheadcover.simulation.simulate import simulate

if TYPE_CHECKING:
    from aheadcover.live.session import LiveSession

#: How late the UAV may be on its schedule before it is a reason [s].
UAV_BEHIND_S = 2.0


@dataclass(frozen=True)
class RiskReport:
    """The outcome of :func:`assess` at time ``t_s``.

    Attributes
    ----------
    t_s, deadline_m : float
        When, and where the deadline was [s], [m].
    cells_lost : int
        Cells behind the deadline, not seen in time, with their fate decided.
    cells_at_risk : int
        Cells ahead of the deadline that the schedule sees after their worst-case expiry.
    margin_s : float
        Smallest slack of the cells ahead that the schedule sees (``inf`` if none).
    reasons : tuple of str
        The conditions that explain a loss or a risk (see the module docstring).
    """

    t_s: float
    deadline_m: float
    cells_lost: int
    cells_at_risk: int
    margin_s: float
    reasons: tuple[str, ...]

    def as_dict(self) -> dict[str, object]:
        """The report as a JSON-ready mapping (an infinite margin as None)."""
        d = dataclasses.asdict(self)
        d["margin_s"] = None if math.isinf(self.margin_s) else self.margin_s
        d["reasons"] = list(self.reasons)
        return d


def schedule(session: LiveSession, t_s: float) -> Plan | None:
    """The UAV's schedule at ``t_s``: the segments given, then the held ones as soon as possible."""
    segments = [f.segment for f in session.flown]
    labels = [f.label for f in session.flown]
    starts = [f.start_s for f in session.flown]
    free = max(session.uav_free_at_s, t_s)
    for c in session.queued:
        segments.append(c.segment)
        labels.append(c.label)
        starts.append(free)
        free += c.segment.total_length / session.uav_speed_mps
    if not segments:
        return None
    return Plan.from_segments(segments, labels, session.uav_speed_mps, starts,
                              planner=f"{session.planner.name}-schedule")


def forecast_expiry(session: LiveSession, raster: CorridorRaster, t_s: float,
                    lag_m: float | None = None) -> np.ndarray:
    """Each cell's expiry: the deadline's history behind it, its worst case ahead of it [s].

    ``lag_m``: how far behind its matched value the true deadline may be (default: two GPS
    noise deviations when the session matches fixes, 0 when it is told the deadline): a cell
    counts as behind only once the matched deadline passed it by that much, so a deadline
    that GPS noise pushed ahead (a matched progress never goes back) reports no cell lost
    that the UAV still sees in time.
    """
    ht, hs = session.deadline_history
    s_now = session.deadline_m
    lag = matched_lag_m(session) if lag_m is None else lag_m
    star = raster.s_m
    v = session.gv_max_speed_mps
    # the earliest the deadline can get there: from where it is now, and from its start
    out = np.maximum(t_s + np.maximum(star - s_now, 0.0) / v,
                     session.corridor.delay_s + star / v)
    # behind: what the deadline was *seen* to pass (not a dead-reckoned tick's deadline)
    behind = star + lag <= (hs[-1] if hs.size else -np.inf)
    if ht.size:
        # the first time the deadline reached s* (+ lag): the first record at or beyond it
        k = np.minimum(np.searchsorted(hs, star[behind] + lag, side="left"), hs.size - 1)
        out[behind] = ht[k]
    return out


def matched_lag_m(session: LiveSession) -> float:
    """How far behind its matched value the true deadline may be [m] (:func:`forecast_expiry`)."""
    return 2.0 * session.options.gps_noise_m if session.tracker is not None else 0.0


def assess(session: LiveSession, raster: CorridorRaster, t_s: float | None = None,
           since_s: float = -math.inf) -> RiskReport:
    """What is at risk at ``t_s`` (default the session's last time); see the module docstring.

    The reasons include the incidents the session reported after ``since_s`` (the previous
    report's time) as well as the conditions at ``t_s``.

    Pure: a :class:`RiskMonitor` reports the events.
    """
    if raster.corridor is not session.corridor and raster.corridor != session.corridor:
        raise ParameterError("the raster is of another corridor than the session's")
    t = session.last_time_s if t_s is None else float(t_s)
    s_now = session.deadline_m
    plan = schedule(session, t)
    expiry = forecast_expiry(session, raster, t)
    if plan is None:
        seen = np.full(raster.n_cells, np.inf)
    else:
        seen = simulate(plan, dataclasses.replace(raster, expiry_s=expiry)).cover_time_s
    late = seen > expiry + 1e-9
    ahead = raster.s_m > s_now
    decided_m = (session.corridor.length_m if session.planning_done
                 else s_now - session.step_m) - matched_lag_m(session)
    lost = int(np.count_nonzero(late & ~ahead & (raster.s_m <= decided_m)))
    at_risk = int(np.count_nonzero(late & ahead & np.isfinite(seen)))
    slack = (expiry - seen)[ahead & np.isfinite(seen)]
    margin = float(slack.min()) if slack.size else math.inf
    return RiskReport(t, s_now, lost, at_risk, margin, _reasons(session, t, lost + at_risk, since_s))


class RiskMonitor:
    """:func:`assess` a session again and again on one raster, reporting ``at-risk`` events.

    An event is reported when cells are lost or at risk and their number has grown since the
    last check; each check's reasons include the incidents since the one before.
    """

    def __init__(self, raster: CorridorRaster) -> None:
        self.raster = raster
        self._since = -math.inf
        self._trouble = 0

    def check(self, session: LiveSession) -> RiskReport:
        """The session's risk now; an ``at-risk`` event if it grew."""
        report = assess(session, self.raster, since_s=self._since)
        self._since = report.t_s
        trouble = report.cells_lost + report.cells_at_risk
        if trouble > self._trouble:
            session.add_event(LiveEvent(report.t_s, "at-risk", (
                f"{report.cells_lost} cells lost, {report.cells_at_risk} at risk at "
                f"{report.deadline_m:.0f} m ({', '.join(report.reasons)})")))
        self._trouble = trouble
        return report


#: The events that explain a loss, and how a report words them.
_INCIDENTS = {"over-speed": "GV faster than its bound", "jump": "GV jumped ahead (GPS outage?)",
              "off-route": "GV off the route", "fix-gap": "no GV fixes",
              "range-hold": "UAV held by the link range"}


def _reasons(session: LiveSession, t: float, trouble: int, since_s: float) -> tuple[str, ...]:
    """The conditions now, and the incidents reported after ``since_s``, in a fixed order."""
    now: set[str] = {e.kind for e in session.events if e.t_s > since_s and e.kind in _INCIDENTS}
    tr = session.tracker
    if tr is not None:
        if tr.over_speed:
            now.add("over-speed")
        if tr.off_route:
            now.add("off-route")
        last = tr.matcher.last
        if last is not None and t - last.t_s > tr.gap_s:
            now.add("fix-gap")
    if session.range_held:
        now.add("range-hold")
    out = [text for kind, text in _INCIDENTS.items() if kind in now]
    if session.uav_lag_s > UAV_BEHIND_S:
        out.append("UAV behind its schedule")
    if trouble and not out:
        out.append("UAV too slow for this route at the GV's bound")
    return tuple(out)
