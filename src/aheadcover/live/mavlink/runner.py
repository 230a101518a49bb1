"""The live link's loop: GV positions in, the session's commands out, link loss handled.

:class:`LiveLink` runs one session — a :class:`~aheadcover.live.session.LiveSession` (known
route) or an :class:`~aheadcover.live.mavlink.sessions.UnknownLink` (no route: the arc policy) —
against two MAVLink
links (or a recorded track in place of the GV's). Each :meth:`LiveLink.step`:

1. reads what the GV link has (:class:`~aheadcover.live.mavlink.gvfeed.GVFeed`) and feeds the
   newest good fix to the session (at most one per step: a flood of messages costs a read,
   not a replan per message) — from the first UAV position on: the plan starts when there is a
   UAV to fly it;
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
from aheadcover.geometry.path import ArcPath
from aheadcover.io.frame import LocalFrame
from aheadcover.live.gv import LiveEvent
from aheadcover.live.mavlink.commands import (
    AUTOPILOTS,
    FIXED_WING_TYPES,
    MissionCommander,
    SetpointStreamer,
    Snapshot,
    TakeControl,
)
from aheadcover.live.mavlink.endpoint import Endpoint
from aheadcover.live.mavlink.gvfeed import GVFeed, GVFix
from aheadcover.live.mavlink.record import write_header
from aheadcover.live.mavlink.sessions import LinkSession
from aheadcover.live.mavlink.setpoints import (
    ALTITUDE_FRAMES,
    SetpointLimits,
)
from aheadcover.live.risk import RiskMonitor, RiskReport
from aheadcover.live.session import LiveSession
from aheadcover.plans.plan import Plan
from aheadcover.simulation.raster import CorridorRaster, subset_raster
from aheadcover.simulation.simulate import simulate

#: ``--command`` choices.
COMMAND_MODES = ("setpoints", "mission")
#: Why a run ended, and the exit status of ``aheadcover live`` for each.
EXIT_CODES = {"finished": 0, "max-duration": 3, "gv-lost": 4, "uav-lost": 5,
              "upload-failed": 6, "interrupted": 130}
#: Ticks of the session while the UAV is idle, at most this often [s of link time].
TICK_S = 0.1
#: Status reports, at most this often [s of wall time].
STATUS_EVERY_S = 1.0


def warm_up(raster: CorridorRaster) -> None:
    """Run the simulator once on a few cells of ``raster``.

    Its first call (loading the compiled kernels, ~0.2 s) must not stall the loop mid-run.
    """
    keep = np.zeros(raster.n_cells, dtype=bool)
    keep[: min(10, raster.n_cells)] = True
    x, y = float(raster.x[0]), float(raster.y[0])
    simulate(Plan.from_segments([ArcPath.line((x, y), (x + 1.0, y))], ["warm-up"], 1.0, [0.0]),
             subset_raster(raster, keep))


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
    brake_mps2: float = 3.0
    take_control: bool = False
    autopilot: str | None = None

    def __post_init__(self) -> None:
        check_choice("--command", self.command, COMMAND_MODES)
        check_choice("--altitude-frame", self.altitude_frame, tuple(ALTITUDE_FRAMES))
        if self.autopilot is not None:
            check_choice("--autopilot", self.autopilot, ("px4", "ardupilot"))
        for name in ("altitude_m", "mission_horizon_s", "gv_timeout_s", "uav_timeout_s",
                     "give_up_s", "clock_rate", "max_lead_m", "brake_mps2"):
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
    gv_heartbeat_told: bool = False  # while lost: the operator was told heartbeats still arrive
    uav_lost: bool = False
    gv_fixes: list[tuple[float, float, float]] = field(default_factory=list)
    uav_track: list[tuple[float, float, float]] = field(default_factory=list)
    stop: str | None = None

    def uav_velocity(self) -> tuple[float, float]:
        """The UAV's velocity from its last two positions [m/s] (0 if not known)."""
        tr = self.uav_track
        if len(tr) < 2 or tr[-1][0] - tr[-2][0] <= 1e-6:
            return (0.0, 0.0)
        dt = tr[-1][0] - tr[-2][0]
        return ((tr[-1][1] - tr[-2][1]) / dt, (tr[-1][2] - tr[-2][2]) / dt)

    @property
    def gv_state(self) -> str:
        """``'waiting'``, ``'ok'`` or ``'lost'``."""
        return "waiting" if self.last_gv_s is None else ("lost" if self.gv_lost else "ok")

    @property
    def uav_state(self) -> str:
        """``'waiting'``, ``'ok'`` or ``'lost'``."""
        return "waiting" if self.last_uav_s is None else ("lost" if self.uav_lost else "ok")


class LiveLink:
    """One live run: a session, a GV source, a UAV link (see the module docstring).

    Parameters
    ----------
    session : LiveSession or UnknownLink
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
    raster : CorridorRaster, optional
        Cells of the session's corridor: with it, the status says what is lost and at risk and
        the margin (:class:`~aheadcover.live.risk.RiskMonitor`, every ``risk_every_s``).
    risk_every_s : float
        Link seconds between two risk checks.
    """

    def __init__(self, session: LinkSession, frame: LocalFrame, gv: GVSource, uav: Endpoint,
                 options: LinkOptions, report: Callable[[dict[str, Any]], None] | None = None,
                 start_monotonic_s: float | None = None, raster: CorridorRaster | None = None,
                 risk_every_s: float = 10.0) -> None:
        self.session, self.frame, self.gv, self.uav, self.options = session, frame, gv, uav, options
        self.report = report or (lambda _d: None)
        self.state = LinkState()
        v_max = options.max_speed_mps or 1.25 * session.uav_speed_mps
        self.limits = SetpointLimits(v_max, session.options.max_range_m, options.max_lead_m)
        self._t0 = time.monotonic() if start_monotonic_s is None else float(start_monotonic_s)
        self._next_status = 0.0
        self._next_tick = 0.0
        self._told = 0
        self._plan_key: tuple[int, float] = (0, 0.0)
        self._plan: Plan | None = None
        self.control: TakeControl | None = None
        self.uav_heartbeat: tuple[int, int] | None = None  # the UAV's (autopilot, type)
        self.streamer, self.mission = _commanders(self, session.uav_speed_mps)
        self.uav_system_id = options.uav_system_id
        self.events: list[LiveEvent] = []
        self._monitor = None if raster is None else RiskMonitor(raster)
        if raster is not None:
            warm_up(raster)
        self._risk_every = check_positive("risk_every_s", risk_every_s)
        self._next_risk = 0.0
        self.risk: RiskReport | None = None
        if uav.tlog is not None:
            write_header(uav.tlog, options.clock_rate, time.time() - (time.monotonic() - self._t0))

    # ------------------------------------------------------------------ time
    def now(self) -> float:
        """Link time [s]: ``clock_rate`` × wall seconds since the start."""
        return self.options.clock_rate * (time.monotonic() - self._t0)

    def event(self, t: float, kind: str, message: str) -> None:
        """Report an event (kept in :attr:`events`, passed to ``report``)."""
        ev = LiveEvent(t, kind, message)
        self.events.append(ev)
        self.report({"kind": "event", "t_s": t, "event": kind, "message": message})

    # ------------------------------------------------------------------ one step
    def step(self) -> str | None:
        """One pass of the loop; the reason to stop, or None."""
        if self.streamer is not None:
            self.streamer.start()
        st = self.state
        t = max(self.now(), st.t_s)
        st.t_s = t
        self._read_gv(t)
        self._read_uav(t)
        self._watch_links(t)
        s = self.session
        if (not st.gv_lost and st.gv_fixes and t >= self._next_tick
                and s.uav_free_at_s <= t and not s.holding):
            s.tick(t)
            self._next_tick = t + TICK_S
        if (self._monitor is not None and isinstance(s, LiveSession) and t >= self._next_risk
                and s.flown):
            self.risk = self._monitor.check(s)
            self._next_risk = t + self._risk_every
        self._take_events()
        self._command(t)
        if self.options.take_control:
            take_control_step(self, t)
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
        st.last_gv_s = t
        if st.gv_lost:
            st.gv_lost = st.gv_heartbeat_told = False
            self.event(t, "gv-back", "GV positions again: the UAV flies on")
        if st.last_uav_s is None:  # the plan starts once the UAV is there to fly it
            return
        st.gv_fixes.append((t, fix.x_m, fix.y_m))
        self.session.feed_fix(t, fix.x_m, fix.y_m)

    def _read_uav(self, t: float) -> None:
        self.uav.heartbeat()
        for msg in self.uav.poll():
            kind = msg.get_type()
            src = int(msg.get_srcSystem())
            if self.uav_system_id is None and (
                    kind == "GLOBAL_POSITION_INT"
                    or (kind == "HEARTBEAT" and int(msg.type) != 6)):  # 6: MAV_TYPE_GCS
                self.uav_system_id = src  # the first vehicle heard
                self.event(t, "uav-link", f"the UAV is MAVLink system {src}")
            if src != self.uav_system_id:
                continue
            if kind == "GLOBAL_POSITION_INT":
                self._uav_position(t, msg)
                continue
            if kind == "HEARTBEAT":
                self.uav_heartbeat = (int(msg.autopilot), int(msg.type))
                if self.mission is not None:
                    self.mission.home_slot = self.autopilot == "ardupilot"
            if self.control is not None:
                self.control.on_message(msg, time.monotonic())
            if self.mission is not None:
                self.mission.on_message(msg)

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
            self.event(t, "uav-back", "UAV telemetry again: commands resume")
        if self.session.flown and t >= self.session.flown[0].start_s:
            self.session.observe_uav(t, x, y)

    def _watch_links(self, t: float) -> None:
        st, o = self.state, self.options
        hb = getattr(getattr(self.gv, "feed", None), "last_heartbeat_s", None)
        heard = hb is not None and t - hb <= o.gv_timeout_s
        if st.last_gv_s is not None and not st.gv_lost and t - st.last_gv_s > o.gv_timeout_s:
            st.gv_lost, st.gv_heartbeat_told = True, heard
            why = ("its heartbeats still arrive: its GPS or its position stream stopped"
                   if heard else "nothing is heard from it")
            self.event(t, "gv-lost", f"no GV position for {o.gv_timeout_s:g} s ({why}): the UAV "
                                     "holds")
        elif st.gv_lost and heard and not st.gv_heartbeat_told:
            # heard again while lost (a rebooted publisher heartbeats before its GPS is back):
            # the diagnosis changes, and the operator is told once
            st.gv_heartbeat_told = True
            self.event(t, "gv-heartbeat", "GV heartbeats again but no position: it is on the "
                                          "link and its GPS or its position stream stopped; "
                                          "the UAV still holds")
        if st.last_uav_s is not None and not st.uav_lost and t - st.last_uav_s > o.uav_timeout_s:
            st.uav_lost = True
            self.event(t, "uav-lost", f"no UAV telemetry for {o.uav_timeout_s:g} s: nothing "
                                       "is sent to it until it is heard again")
        if st.gv_lost and st.last_gv_s is not None and t - st.last_gv_s > o.give_up_s:
            st.stop = "gv-lost"
        if st.uav_lost and st.last_uav_s is not None and t - st.last_uav_s > o.give_up_s:
            st.stop = "uav-lost"

    def _take_events(self) -> None:
        for ev in self.gv.events:
            self.event(ev.t_s, ev.kind, ev.message)
        self.gv.events.clear()
        evs = self.session.events
        for ev in evs[self._told:]:
            self.event(ev.t_s, ev.kind, ev.message)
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

    def _snapshot(self, t: float) -> Snapshot:
        """The loop's state for the setpoint thread (the plan rebuilt only when it grew)."""
        s, st = self.session, self.state
        key = (len(s.flown), s.flown[-1].start_s if s.flown else 0.0)
        if key != self._plan_key:
            self._plan_key, self._plan = key, (s.plan() if s.flown else None)
        gx, gy = (float(v) for v in s.gv_position())
        send = not st.uav_lost and st.last_uav_s is not None and self.uav_system_id is not None
        return Snapshot(t, self._plan, s.uav_lag_s, self.holding(), (gx, gy), st.uav_xy, send,
                        self.uav_system_id or 1, st.uav_velocity())

    def _command(self, t: float) -> None:
        st = self.state
        if self.streamer is not None:
            self.streamer.publish(self._snapshot(t))
            for ev in self.streamer.take_events():
                self.event(ev.t_s, ev.kind, ev.message)
            if self.streamer.error is not None:
                raise self.streamer.error
            return
        if st.uav_lost or st.last_uav_s is None or self.uav_system_id is None:
            return
        assert self.mission is not None
        err = self.mission.step(self.session, t, self.holding(), st.uav_xy, self.uav_system_id)
        if err is not None:
            self.event(t, "upload-failed", err)
            st.stop = "upload-failed"

    @property
    def autopilot(self) -> str | None:
        """``'px4'``, ``'ardupilot'`` (``--autopilot``, else the UAV's HEARTBEAT), or None."""
        if self.options.autopilot is not None:
            return self.options.autopilot
        return None if self.uav_heartbeat is None else AUTOPILOTS.get(self.uav_heartbeat[0])

    # ------------------------------------------------------------------ run
    def status(self) -> dict[str, Any]:
        """The status line's values (JSON-ready)."""
        st, s = self.state, self.session
        return {"kind": "status", "t_s": round(st.t_s, 3), "deadline_m": round(s.deadline_m, 1),
                "gv": st.gv_state, "uav": st.uav_state,
                "mode": "hold" if self.holding() else ("fly" if s.flown else "wait"),
                "uav_lag_s": round(s.uav_lag_s, 2), "segments": len(s.flown),
                "setpoints": self.setpoints_sent, "uploads": self.uploads,
                "limited": 0 if self.streamer is None else self.streamer.track.limited,
                **risk_status(self._monitor, self.risk)}

    @property
    def setpoints_sent(self) -> int:
        """Setpoints sent so far."""
        return 0 if self.streamer is None else self.streamer.track.sent

    @property
    def uploads(self) -> int:
        """Mission uploads started so far."""
        return 0 if self.mission is None else self.mission.uploads

    def final_hold(self) -> None:
        """After a stop: hold where the UAV is (:func:`hold_at_end`). Nothing is sent after."""
        hold_at_end(self)

    def run(self, idle_s: float = 0.002) -> str:
        """Loop until the run ends; the reason (a key of :data:`EXIT_CODES`).

        Every exit leaves the UAV holding (:meth:`final_hold`), and nothing more is sent:
        Ctrl-C (KeyboardInterrupt) ends the run as ``'interrupted'``; any other exception
        (a socket error, our own bug) is reported as an ``error`` event, the UAV is held,
        and the exception is raised again.
        """
        reason: str | None = None
        failure: Exception | None = None
        try:
            while reason is None:
                reason = self.step()
                time.sleep(idle_s)
        except KeyboardInterrupt:
            reason = "interrupted"
        except Exception as exc:  # held first, raised again below
            failure, reason = exc, "failed"
            self.event(self.state.t_s, "error", f"{type(exc).__name__}: {exc}")
        self.event(self.state.t_s, "stop", f"the run ends: {reason}")
        try:
            self.final_hold()  # finished or not, the UAV is left holding
        except KeyboardInterrupt:
            pass
        except Exception as exc:  # the hold failed too: keep the first error
            self.event(self.state.t_s, "error", f"the final hold failed: {type(exc).__name__}: {exc}")
            failure = failure or exc
        self.report(self.status())
        if failure is not None:
            raise failure
        return reason


def hold_at_end(link: LiveLink) -> None:
    """After a stop: hold where the UAV is (a burst of setpoints, or a hold mission).

    With ``--take-control`` the UAV is then put in its autopilot's hold mode
    (:meth:`~aheadcover.live.mavlink.commands.TakeControl.release`). Nothing is sent after.
    """
    st = link.state
    if link.streamer is not None:
        link.streamer.stop()
    if st.uav_lost or st.uav_xy is None or link.uav_system_id is None:
        return
    if link.streamer is not None:
        link.streamer.final_hold(st.uav_xy, link.uav_system_id)
    else:
        assert link.mission is not None
        sysid = link.uav_system_id
        err = link.mission.final_hold(st.uav_xy, sysid, lambda: [
            m for m in link.uav.poll() if int(m.get_srcSystem()) == sysid])
        if err is not None:
            link.event(st.t_s, "upload-failed", f"the hold mission failed: {err}")
    if link.control is not None:
        link.control.release()
        link.event(st.t_s, "control", "the UAV was switched to its autopilot's hold mode")


def _commanders(link: LiveLink, uav_speed_mps: float
                ) -> tuple[SetpointStreamer | None, MissionCommander | None]:
    """The setpoint stream or the rolling mission of ``link.options.command``."""
    o = link.options
    frame = ALTITUDE_FRAMES[o.altitude_frame]
    if o.command == "setpoints":
        return SetpointStreamer(link.uav, link.frame, o.altitude_m, frame, o.setpoint_rate_hz,
                                link.limits, uav_speed_mps, link.now, o.brake_mps2), None
    mission = MissionCommander(link.uav, link.frame, o.altitude_m, o.mission_horizon_s, frame)
    mission.home_slot = o.autopilot == "ardupilot"
    return None, mission


def take_control_step(link: LiveLink, t: float) -> None:
    """``--take-control``: arm and switch mode once commands are flowing."""
    if link.control is None:
        flowing = link.setpoints_sent > 0 or link.uploads > 0
        if not flowing or link.uav_system_id is None or (
                link.uav_heartbeat is None and link.options.autopilot is None):
            return
        hb = link.uav_heartbeat or (0, 2)
        autopilot = link.options.autopilot or AUTOPILOTS.get(hb[0], f"MAV_AUTOPILOT {hb[0]}")
        vehicle = "fixed-wing" if hb[1] in FIXED_WING_TYPES else "multirotor"
        try:
            link.control = TakeControl(link.uav, link.uav_system_id, autopilot,
                                       link.options.command, vehicle, time.monotonic())
        except ParameterError as exc:
            link.options = dataclasses.replace(link.options, take_control=False)
            link.event(t, "control-failed", str(exc))
            return
    link.control.step(time.monotonic())
    for kind, message in link.control.events:
        link.event(t, kind, message)
    link.control.events.clear()


def risk_status(monitor: RiskMonitor | None, r: RiskReport | None) -> dict[str, Any]:
    """The status's risk values: coverage behind the deadline, cells lost and at risk, margin."""
    if r is None or monitor is None:
        return {}
    behind = int(np.count_nonzero(monitor.raster.s_m <= r.deadline_m))
    return {"coverage_so_far": None if behind == 0 else round(1.0 - r.cells_lost / behind, 5),
            "cells_lost": r.cells_lost, "cells_at_risk": r.cells_at_risk,
            "margin_s": None if math.isinf(r.margin_s) else round(r.margin_s, 2)}
