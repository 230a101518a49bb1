"""The sessions a live link can run: a known route (:class:`LiveSession`) or none (the arc policy).

:class:`LinkSession` is what :class:`~aheadcover.live.mavlink.runner.LiveLink` needs of a
session. :class:`~aheadcover.live.session.LiveSession` has it all; :class:`UnknownLink` gives
an :class:`~aheadcover.live.unknown.UnknownRouteSession` (ch. 4: the route is not known, the
arc policy plans from the GV's past) the same face: its committed segments are what the UAV is
given, it keeps no schedule the UAV could lag behind (it re-plans from the GV every step), and
its run ends only when the operator or a lost link ends it.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from aheadcover.live.gv import LiveEvent
from aheadcover.live.session import DEFAULT_MAX_RANGE_M, FlownSegment, Waypoint, plan_waypoints
from aheadcover.live.unknown import UnknownRouteSession
from aheadcover.plans.plan import Plan


class LinkSession(Protocol):
    """The face of a session the live link drives."""

    @property
    def uav_speed_mps(self) -> float:
        """The plan's speed [m/s]."""

    @property
    def options(self) -> Any:
        """Its options (``max_range_m`` is read)."""

    @property
    def flown(self) -> tuple[FlownSegment, ...]:
        """What the UAV has been given."""

    @property
    def events(self) -> tuple[LiveEvent, ...]:
        """What it reported."""

    @property
    def holding(self) -> bool:
        """Whether the UAV must hold (the GV off the route)."""

    @property
    def uav_lag_s(self) -> float:
        """How late the UAV is on its schedule [s]."""

    @property
    def uav_free_at_s(self) -> float:
        """When the UAV has flown all it was given [s]."""

    @property
    def deadline_m(self) -> float:
        """Where the deadline is (or how far the GV has come) [m]."""

    @property
    def finished(self) -> bool:
        """Whether there is nothing more to plan or give."""

    def feed_fix(self, t_s: float, x_m: float, y_m: float) -> Any:
        """A GV fix."""

    def tick(self, t_s: float) -> Any:
        """Time passes without a fix."""

    def observe_uav(self, t_s: float, x_m: float, y_m: float) -> float:
        """Where the UAV was seen; its lag [s]."""

    def gv_position(self) -> Any:
        """Where the GV is [m]."""

    def plan(self, since_s: float | None = None) -> Plan:
        """What the UAV was given, as a timed plan."""

    def commands(self, t_s: float, horizon_s: float = 30.0, spacing_m: float = 20.0
                 ) -> list[Waypoint]:
        """Timed waypoints from ``t_s``."""


class _Options:
    """What the link reads of an unknown-route session's options."""

    def __init__(self, max_range_m: float) -> None:
        self.max_range_m = max_range_m


class UnknownLink:
    """An :class:`UnknownRouteSession` with the face of :class:`LinkSession`.

    Parameters
    ----------
    session : UnknownRouteSession
    max_range_m : float
        The link range the setpoints are limited to [m].
    """

    def __init__(self, session: UnknownRouteSession, max_range_m: float = DEFAULT_MAX_RANGE_M
                 ) -> None:
        self.session = session
        self.options = _Options(max_range_m)
        self._xy: tuple[float, float] | None = None
        self._flown: list[FlownSegment] = []
        self._free = -math.inf

    @property
    def uav_speed_mps(self) -> float:
        """The UAV's speed [m/s]."""
        return self.session.params.uav_speed_mps

    @property
    def flown(self) -> tuple[FlownSegment, ...]:
        """Every committed segment, started when it may and the UAV is free."""
        return tuple(self._flown)

    @property
    def events(self) -> tuple[LiveEvent, ...]:
        """The session's events."""
        return self.session.events

    holding = False
    uav_lag_s = 0.0
    finished = False

    @property
    def uav_free_at_s(self) -> float:
        """When the UAV has flown everything committed [s]."""
        return self._free

    @property
    def deadline_m(self) -> float:
        """How far the GV has come along its past [m]."""
        return float(self.session.history.known_m)

    def feed_fix(self, t_s: float, x_m: float, y_m: float) -> list[FlownSegment]:
        """A GV fix: the segments it commits, queued after what the UAV has."""
        self._xy = (float(x_m), float(y_m))
        v = self.uav_speed_mps
        out = []
        for seg in self.session.feed_fix(t_s, x_m, y_m):
            start = max(seg.earliest_start_s, self._free)
            f = FlownSegment(seg.segment, seg.label, start, start)
            self._flown.append(f)
            out.append(f)
            self._free = start + seg.segment.total_length / v
        return out

    def tick(self, t_s: float) -> list[FlownSegment]:
        """Nothing: the arc policy decides on fixes."""
        return []

    def observe_uav(self, t_s: float, x_m: float, y_m: float) -> float:
        """Nothing to re-time (no schedule ahead is kept): 0."""
        return 0.0

    def gv_position(self) -> np.ndarray:
        """The last GV fix [m] (the origin before any)."""
        return np.asarray(self._xy if self._xy is not None else (0.0, 0.0), dtype=float)

    def plan(self, since_s: float | None = None) -> Plan:
        """What the UAV was given, as a timed plan."""
        f = self._flown
        return Plan.from_segments([x.segment for x in f], [x.label for x in f], self.uav_speed_mps,
                                  [x.start_s for x in f], planner="arc-policy-live")

    def commands(self, t_s: float, horizon_s: float = 30.0, spacing_m: float = 20.0
                 ) -> list[Waypoint]:
        """Timed waypoints from ``t_s`` (:func:`~aheadcover.live.session.plan_waypoints`)."""
        if not self._flown:
            return []
        return plan_waypoints(self.plan(), t_s, horizon_s, spacing_m)
