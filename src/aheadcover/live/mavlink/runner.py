"""The live link's loop: GV positions in, the session's commands out, link loss handled.

:class:`LiveLink` runs one :class:`~aheadcover.live.session.LiveSession` against two MAVLink
links (or a recorded track in place of the GV's). Each :meth:`LiveLink.step`:

1. reads what the GV link has (:class:`~aheadcover.live.mavlink.gvfeed.GVFeed`) and feeds the
   newest good fix to the session (at most one per step: a flood of messages costs a read,
   not a replan per message);
2. reads the UAV's ``GLOBAL_POSITION_INT`` and tells the session where the UAV is (it re-times
   what the UAV has not started when it falls behind, :meth:`LiveSession.observe_uav`);
3. watches both links: no GV position for ``gv_timeout_s`` → the UAV **holds** where it is
   (and is told so) until positions come back; no UAV telemetry for ``uav_timeout_s`` →
   nothing is sent to it (only heartbeats) until it is heard again;
4. sends the commands: setpoints at ``setpoint_rate_hz`` (wall clock), or a rolling mission
   re-uploaded as the plan grows (:class:`~aheadcover.live.mavlink.upload.MissionUpload`);
5. reports a status line every second and every event.

Time: the link's clock is ``clock_rate`` × the wall clock since the start (1 for real flights;
a SITL run at a speed-up, or a test, runs faster). Every time in the options is link time
except ``setpoint_rate_hz``, which is per wall-clock second (what an autopilot's offboard
timeout counts).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from aheadcover.errors import ParameterError, check_choice, check_positive
from aheadcover.io.frame import LocalFrame
from aheadcover.io.missions.build import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_MISSION,
    SPEED_TYPE_GROUNDSPEED,
    MissionItem,
)
from aheadcover.live.gv import LiveEvent
from aheadcover.live.mavlink.endpoint import Endpoint
from aheadcover.live.mavlink.gvfeed import GVFeed, GVFix
from aheadcover.live.mavlink.setpoints import (
    ALTITUDE_FRAMES,
    FRAME_RELATIVE,
    Setpoint,
    SetpointLimits,
    hold_setpoint,
    limited,
    reference_setpoint,
    setpoint_message,
)
from aheadcover.live.mavlink.upload import MissionUpload, hold_items
from aheadcover.live.session import LiveSession

#: ``--command`` choices.
COMMAND_MODES = ("setpoints", "mission")
#: Why a run ended, and the exit status of ``aheadcover live`` for each.
EXIT_CODES = {"finished": 0, "max-duration": 3, "gv-lost": 4, "uav-lost": 5,
              "upload-failed": 6, "interrupted": 130}
#: Ticks of the session while the UAV is idle, at most this often [s of link time].
TICK_S = 0.1
#: Status reports, at most this often [s of wall time].
STATUS_EVERY_S = 1.0
#: A UAV later than this on its schedule is led along the path, not to where it should be [s].
FOLLOW_LAG_S = 1.0
#: The UAV has joined the plan once it is this close to the plan's start [m].
JOIN_M = 15.0
#: How far ahead of the UAV's place on the schedule its carrot is then [s].
CARROT_S = 1.0
#: Hold setpoints sent after a stop, over this long [s of wall time].
FINAL_HOLD_S = 0.5


class GVSource(Protocol):
    """Where GV fixes come from: a MAVLink link or a recorded track."""

    def poll(self, t_s: float) -> list[GVFix]:
        """The fixes that have arrived by link time ``t_s`` (oldest first)."""

    @property
    def events(self) -> list[LiveEvent]:
        """What the source has to report (taken and cleared by the caller)."""

    def close(self) -> None:
        """Release the source."""


class MavlinkGV:
    """GV fixes from a MAVLink link (:class:`Endpoint` + :class:`GVFeed`)."""

    def __init__(self, endpoint: Endpoint, feed: GVFeed) -> None:
        self.endpoint, self.feed = endpoint, feed

    def poll(self, t_s: float) -> list[GVFix]:
        """The fixes that arrived since the last poll."""
        self.endpoint.heartbeat()
        out = []
        for msg in self.endpoint.poll():
            fix = self.feed.on_message(msg, t_s)
            if fix is not None:
                out.append(fix)
        return out

    @property
    def events(self) -> list[LiveEvent]:
        """The feed's events."""
        return self.feed.events

    def close(self) -> None:
        """Close the link."""
        self.endpoint.close()


class TrackGV:
    """GV fixes from a recorded track (``--gv replay:FILE``): each at its own time from the start."""

    def __init__(self, t_s: Any, xy_m: Any, frame: LocalFrame) -> None:
        self._t = np.asarray(t_s, dtype=float) - float(np.asarray(t_s, dtype=float)[0])
        self._xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
        self._frame = frame
        self._next = 0
        self._events: list[LiveEvent] = []

    def poll(self, t_s: float) -> list[GVFix]:
        """The track's fixes up to ``t_s``, each stamped with its own time."""
        out = []
        while self._next < len(self._t) and self._t[self._next] <= t_s:
            k = self._next
            x, y = float(self._xy[k, 0]), float(self._xy[k, 1])
            lat, lon = self._frame.xy_to_latlon(np.array([[x, y]]))
            out.append(GVFix(float(self._t[k]), x, y, float(lat[0]), float(lon[0]),
                             int(1000 * self._t[k])))
            self._next += 1
        return out

    @property
    def done(self) -> bool:
        """Whether every fix has been given."""
        return self._next >= len(self._t)

    @property
    def events(self) -> list[LiveEvent]:
        """Nothing to report."""
        return self._events

    def close(self) -> None:
        """Nothing to release."""


@dataclass(frozen=True)
class LinkOptions:
    """How :class:`LiveLink` talks to the vehicles; checked when made (times in link seconds)."""

    command: str = "setpoints"
    altitude_m: float = 100.0
    altitude_frame: str = "home"
    setpoint_rate_hz: float = 5.0
    mission_horizon_s: float = 60.0
    gv_timeout_s: float = 3.0
    uav_timeout_s: float = 3.0
    give_up_s: float = 300.0
    clock_rate: float = 1.0
    max_duration_s: float | None = None
    uav_system_id: int | None = None
    max_speed_mps: float | None = None
    max_lead_m: float = 150.0

    def __post_init__(self) -> None:
        check_choice("--command", self.command, COMMAND_MODES)
        check_choice("--altitude-frame", self.altitude_frame, tuple(ALTITUDE_FRAMES))
        for name in ("altitude_m", "mission_horizon_s", "gv_timeout_s", "uav_timeout_s",
                     "give_up_s", "clock_rate", "max_lead_m"):
            check_positive(name, getattr(self, name))
        if not self.setpoint_rate_hz >= 4.0:
            raise ParameterError(f"--setpoint-rate must be at least 4 Hz (offboard modes time "
                                 f"out below ~2 Hz), got {self.setpoint_rate_hz:g}")
        if self.max_duration_s is not None:
            check_positive("max_duration_s", self.max_duration_s)


@dataclass
class LinkState:
    """What the loop knows about the links (link time [s])."""

    t_s: float = 0.0
    last_gv_s: float | None = None
    last_uav_s: float | None = None
    uav_xy: tuple[float, float] | None = None
    gv_lost: bool = False
    uav_lost: bool = False
    hold_xy: tuple[float, float] | None = None
    yaw_rad: float = 0.0
    gv_fixes: list[tuple[float, float, float]] = field(default_factory=list)
    uav_track: list[tuple[float, float, float]] = field(default_factory=list)
    setpoints_sent: int = 0
    uploads: int = 0
    refused: int = 0
    joined: bool = False
    stop: str | None = None

    @property
    def gv_state(self) -> str:
        """``'waiting'``, ``'ok'`` or ``'lost'``."""
        return "waiting" if self.last_gv_s is None else ("lost" if self.gv_lost else "ok")

    @property
    def uav_state(self) -> str:
        """``'waiting'``, ``'ok'`` or ``'lost'``."""
        return "waiting" if self.last_uav_s is None else ("lost" if self.uav_lost else "ok")


def waypoint_items(session: LiveSession, t_s: float, horizon_s: float, frame: LocalFrame,
                   altitude_m: float) -> list[MissionItem]:
    """The next ``horizon_s`` of the session's commands as mission items (speeds, waypoints, holds)."""
    wps = session.commands(t_s, horizon_s)
    items: list[MissionItem] = []
    speed = math.nan
    for k, w in enumerate(wps):
        nxt = wps[k + 1] if k + 1 < len(wps) else None
        hold = 0.0 if nxt is None or w.speed_mps > 0 else max(0.0, nxt.t_s - w.t_s)
        if w.speed_mps > 0 and w.speed_mps != speed:
            speed = w.speed_mps
            items.append(MissionItem(MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION,
                                     (float(SPEED_TYPE_GROUNDSPEED), speed, -1.0, 0.0),
                                     kind="speed", t_s=w.t_s))
        lat, lon = frame.xy_to_latlon(np.array([[w.x_m, w.y_m]]))
        items.append(MissionItem(MAV_CMD_NAV_WAYPOINT, FRAME_RELATIVE, (hold, 0.0, 0.0, math.nan),
                                 float(lat[0]), float(lon[0]), altitude_m,
                                 "wait" if hold > 0 else "waypoint", w.x_m, w.y_m, w.t_s, hold))
    return items


class LiveLink:
    """One live run: a session, a GV source, a UAV link (see the module docstring).

    Parameters
    ----------
    session : LiveSession
    frame : LocalFrame
        The local frame of the session's metres.
    gv : GVSource
    uav : Endpoint
    options : LinkOptions
    report : callable, optional
        Called with every status (``{'kind': 'status', …}``) and event (``{'kind': 'event',
        …}``) as a JSON-ready mapping.
    start_monotonic_s : float, optional
        The ``time.monotonic()`` at which link time is 0 (default: now), e.g. a simulator's.
    """

    def __init__(self, session: LiveSession, frame: LocalFrame, gv: GVSource, uav: Endpoint,
                 options: LinkOptions, report: Callable[[dict[str, Any]], None] | None = None,
                 start_monotonic_s: float | None = None) -> None:
        self.session, self.frame, self.gv, self.uav, self.options = session, frame, gv, uav, options
        self.report = report or (lambda _d: None)
        self.state = LinkState()
        v_max = options.max_speed_mps or 1.25 * session.uav_speed_mps
        self.limits = SetpointLimits(v_max, session.options.max_range_m, options.max_lead_m)
        self._t0 = time.monotonic() if start_monotonic_s is None else float(start_monotonic_s)
        self._next_sp = 0.0
        self._next_status = 0.0
        self._next_tick = 0.0
        self._upload: MissionUpload | None = None
        self._uploaded_until = -math.inf
        self._told = 0
        self.uav_system_id = options.uav_system_id
        self.events: list[LiveEvent] = []

    def _tx(self, msg: Any) -> None:
        """Send on the UAV link (a refused send is counted by the endpoint)."""
        self.uav.send(msg)

    # ------------------------------------------------------------------ time
    def now(self) -> float:
        """Link time [s]: ``clock_rate`` × wall seconds since the start."""
        return self.options.clock_rate * (time.monotonic() - self._t0)

    def _event(self, t: float, kind: str, message: str) -> None:
        ev = LiveEvent(t, kind, message)
        self.events.append(ev)
        self.report({"kind": "event", "t_s": t, "event": kind, "message": message})

    # ------------------------------------------------------------------ one step
    def step(self) -> str | None:
        """One pass of the loop; the reason to stop, or None."""
        st = self.state
        t = max(self.now(), st.t_s)
        st.t_s = t
        self._read_gv(t)
        self._read_uav(t)
        self._watch_links(t)
        s = self.session
        if (not st.gv_lost and st.last_gv_s is not None and t >= self._next_tick
                and s.uav_free_at_s <= t and not s.holding):
            s.tick(t)
            self._next_tick = t + TICK_S
        self._take_events()
        self._command(t)
        wall = time.monotonic()
        if wall >= self._next_status:
            self._next_status = wall + STATUS_EVERY_S
            self.report(self.status())
        return st.stop or self._should_stop(t)

    def _read_gv(self, t: float) -> None:
        st = self.state
        fixes = self.gv.poll(t)
        if not fixes:
            return
        fix = fixes[-1]  # the newest: one replan per step, whatever arrived
        if st.gv_fixes and t <= st.gv_fixes[-1][0]:
            return
        t_fix = t
        st.gv_fixes.append((t_fix, fix.x_m, fix.y_m))
        st.last_gv_s = t
        if st.gv_lost:
            st.gv_lost = False
            st.hold_xy = None
            self._event(t, "gv-back", "GV positions again: the UAV flies on")
        self.session.feed_fix(t_fix, fix.x_m, fix.y_m)

    def _read_uav(self, t: float) -> None:
        self.uav.heartbeat()
        for msg in self.uav.poll():
            kind = msg.get_type()
            src = int(msg.get_srcSystem())
            if kind == "HEARTBEAT" and self.uav_system_id is None and int(msg.type) != 6:
                self.uav_system_id = src  # the first vehicle heard (MAV_TYPE_GCS = 6 is not one)
                self._event(t, "uav-link", f"the UAV is MAVLink system {src}")
            if src != self.uav_system_id:
                continue
            if kind == "GLOBAL_POSITION_INT":
                self._uav_position(t, msg)
            elif self._upload is not None:
                self._upload.on_message(msg, self._tx, time.monotonic())

    def _uav_position(self, t: float, msg: Any) -> None:
        st = self.state
        lat, lon = int(msg.lat) * 1e-7, int(msg.lon) * 1e-7
        if (msg.lat == 0 and msg.lon == 0) or not (abs(lat) <= 90 and abs(lon) <= 180):
            return
        xy = self.frame.lonlat_to_xy(np.array([[lon, lat]]))[0]
        x, y = float(xy[0]), float(xy[1])
        if math.hypot(x, y) > 1e6:
            return
        st.uav_xy = (x, y)
        st.last_uav_s = t
        st.uav_track.append((t, x, y))
        if st.uav_lost:
            st.uav_lost = False
            self._event(t, "uav-back", "UAV telemetry again: commands resume")
        if self.session.flown and t >= self.session.flown[0].start_s:
            self.session.observe_uav(t, x, y)

    def _watch_links(self, t: float) -> None:
        st, o = self.state, self.options
        if st.last_gv_s is not None and not st.gv_lost and t - st.last_gv_s > o.gv_timeout_s:
            st.gv_lost = True
            st.hold_xy = st.uav_xy
            self._event(t, "gv-lost", f"no GV position for {o.gv_timeout_s:g} s: the UAV holds")
        if st.last_uav_s is not None and not st.uav_lost and t - st.last_uav_s > o.uav_timeout_s:
            st.uav_lost = True
            self._event(t, "uav-lost", f"no UAV telemetry for {o.uav_timeout_s:g} s: nothing "
                                       "is sent to it until it is heard again")
        if st.gv_lost and st.last_gv_s is not None and t - st.last_gv_s > o.give_up_s:
            st.stop = "gv-lost"
        if st.uav_lost and st.last_uav_s is not None and t - st.last_uav_s > o.give_up_s:
            st.stop = "uav-lost"

    def _take_events(self) -> None:
        for ev in self.gv.events:
            self._event(ev.t_s, ev.kind, ev.message)
        self.gv.events.clear()
        evs = self.session.events
        for ev in evs[self._told:]:
            self._event(ev.t_s, ev.kind, ev.message)
        self._told = len(evs)

    def _should_stop(self, t: float) -> str | None:
        o = self.options
        if o.max_duration_s is not None and t >= o.max_duration_s:
            return "max-duration"
        s = self.session
        if s.finished and s.flown and t >= s.plan().end_time_s:
            return "finished"
        return None

    # ------------------------------------------------------------------ commands
    def holding(self) -> bool:
        """Whether the UAV is to hold now (GV lost, or the session holds: GV off the route)."""
        return self.state.gv_lost or self.session.holding

    def target(self, t: float) -> Setpoint | None:
        """The setpoint for link time ``t`` (None: nothing to send yet)."""
        st, s = self.state, self.session
        if self.holding() or not s.flown:
            if st.hold_xy is None:
                st.hold_xy = st.uav_xy
            if st.hold_xy is None:
                return None
            return hold_setpoint(t, *st.hold_xy, st.yaw_rad)
        st.hold_xy = None
        if not st.joined:  # first to where the plan starts, then along it
            first = s.flown[0].segment.position(np.array([0.0]))[0]
            start = (float(first[0]), float(first[1]))
            if st.uav_xy is not None and math.hypot(st.uav_xy[0] - start[0],
                                                    st.uav_xy[1] - start[1]) > JOIN_M:
                return hold_setpoint(t, *start, st.yaw_rad)
            st.joined = True
            self._event(t, "uav-joined", "the UAV is at the plan's start: it flies the plan")
        lag = s.uav_lag_s
        if lag > FOLLOW_LAG_S:  # behind: a carrot on the path ahead of it, at the catch-up speed
            tau = t - lag + CARROT_S
            sp = reference_setpoint(s.plan(since_s=tau), tau, st.yaw_rad)
            k = self.limits.max_speed_mps / s.uav_speed_mps
            sp = dataclasses.replace(sp, t_s=t, ve_mps=k * sp.ve_mps, vn_mps=k * sp.vn_mps)
        else:
            sp = reference_setpoint(s.plan(since_s=t), t, st.yaw_rad)
        sp, why = limited(sp, st.uav_xy, tuple(s.gv_position()), self.limits)
        if why is not None:
            st.refused += 1
        st.yaw_rad = sp.yaw_rad
        return sp

    def _command(self, t: float) -> None:
        st = self.state
        if st.uav_lost or st.last_uav_s is None or self.uav_system_id is None:
            return
        if self.options.command == "setpoints":
            wall = time.monotonic()
            if wall < self._next_sp:
                return
            self._next_sp = wall + 1.0 / self.options.setpoint_rate_hz
            sp = self.target(t)
            if sp is not None:
                self._send_setpoint(sp)
            return
        self._mission(t)

    def _send_setpoint(self, sp: Setpoint) -> None:
        o = self.options
        msg = setpoint_message(self.uav.mav, sp, self.frame, o.altitude_m,
                               ALTITUDE_FRAMES[o.altitude_frame], self.uav_system_id or 1, 1,
                               int(1000 * (time.monotonic() - self._t0)))
        if self.uav.send(msg):
            self.state.setpoints_sent += 1

    def _mission(self, t: float) -> None:
        up, st, o, now = self._upload, self.state, self.options, time.monotonic()
        if up is not None and not (up.done or up.failed):
            up.poll(self._tx, now)
            return
        if up is not None and up.failed:
            self._event(t, "upload-failed", up.error or "the mission upload failed")
            st.stop = "upload-failed"
            return
        items: list[MissionItem] = []
        if self.holding():
            if st.hold_xy is None and st.uav_xy is not None:
                st.hold_xy = st.uav_xy
                lat, lon = self.frame.xy_to_latlon(np.array([st.hold_xy]))
                items = hold_items(float(lat[0]), float(lon[0]), o.altitude_m)
        elif self.session.flown and t >= self._uploaded_until - o.mission_horizon_s / 2:
            st.hold_xy = None
            items = waypoint_items(self.session, t, o.mission_horizon_s, self.frame, o.altitude_m)
            self._uploaded_until = t + o.mission_horizon_s
        if items:
            self._upload = MissionUpload(items, self.uav_system_id or 1, 1)
            self._upload.start(self._tx, now)
            st.uploads += 1

    # ------------------------------------------------------------------ run
    def status(self) -> dict[str, Any]:
        """The status line's values (JSON-ready)."""
        st, s = self.state, self.session
        return {"kind": "status", "t_s": round(st.t_s, 3), "deadline_m": round(s.deadline_m, 1),
                "gv": st.gv_state, "uav": st.uav_state,
                "mode": "hold" if self.holding() else ("fly" if s.flown else "wait"),
                "uav_lag_s": round(s.uav_lag_s, 2), "segments": len(s.flown),
                "setpoints": st.setpoints_sent, "uploads": st.uploads, "limited": st.refused}

    def final_hold(self) -> None:
        """After a stop: hold where the UAV is (a burst of setpoints, or a hold mission)."""
        st = self.state
        if st.uav_lost or st.uav_xy is None or self.uav_system_id is None:
            return
        t = st.t_s
        if self.options.command == "setpoints":
            end = time.monotonic() + FINAL_HOLD_S
            while time.monotonic() < end:
                self._send_setpoint(hold_setpoint(t, *st.uav_xy, st.yaw_rad))
                time.sleep(1.0 / self.options.setpoint_rate_hz)
            return
        lat, lon = self.frame.xy_to_latlon(np.array([st.uav_xy]))
        up = MissionUpload(hold_items(float(lat[0]), float(lon[0]), self.options.altitude_m),
                           self.uav_system_id, 1)
        up.start(self._tx, time.monotonic())
        while not (up.done or up.failed):
            for msg in self.uav.poll():
                if int(msg.get_srcSystem()) == self.uav_system_id:
                    up.on_message(msg, self._tx, time.monotonic())
            up.poll(self._tx, time.monotonic())
            time.sleep(0.01)

    def run(self, idle_s: float = 0.002) -> str:
        """Loop until the run ends; the reason (a key of :data:`EXIT_CODES`).

        Ctrl-C (KeyboardInterrupt) ends it as ``'interrupted'``: the UAV is left holding
        (:meth:`final_hold`), and nothing more is sent.
        """
        reason: str | None = None
        try:
            while reason is None:
                reason = self.step()
                time.sleep(idle_s)
        except KeyboardInterrupt:
            reason = "interrupted"
        self._event(self.state.t_s, "stop", f"the run ends: {reason}")
        if reason != "finished":
            try:
                self.final_hold()
            except KeyboardInterrupt:
                pass
        self.report(self.status())
        return reason
