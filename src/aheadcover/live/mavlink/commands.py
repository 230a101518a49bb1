"""The UAV's commands: setpoints streamed from their own thread, or a rolling mission.

**Setpoints** (:class:`SetpointStreamer`) go out at a steady rate whatever the planner is
doing: the loop publishes an immutable :class:`Snapshot` (the plan given to the UAV, its lag,
whether to hold, where the GV and the UAV are) after every step, and a thread turns the newest
snapshot into a setpoint at ``rate_hz`` of wall time — a replan that takes a second does not
starve PX4's offboard mode (which fails safe after ``COM_OF_LOSS_T``) of setpoints. The target:

* nothing given yet, or a hold (GV lost, GV off the route): hover where the UAV stops when
  it brakes at ``brake_mps2`` from its last reported velocity (:meth:`~SetpointStreamer.
  stopping_point`);
* before the UAV has *joined* the plan: the plan's first point (the UAV is flown there first,
  not made to chase a schedule that has started without it);
* on the plan: the schedule's position and velocity now; when the UAV is more than
  :data:`FOLLOW_LAG_S` late, a carrot :data:`CARROT_S` ahead of its own place on the schedule,
  at the catch-up speed (``max_speed_mps``): it follows the path rather than cutting across;
* then :func:`~aheadcover.live.mavlink.setpoints.limited`: speed, link range, lead.

**Missions** (:class:`MissionCommander`): the next ``horizon_s`` of commands as waypoints with
speeds and holds, uploaded (:class:`~aheadcover.live.mavlink.upload.MissionUpload`) and
replaced whenever the session has given the UAV more (the planner commits segments as the GV's
progress reveals the route, so a horizon is rarely full) or half of it is flown, one upload at
a time; a hold is a one-item NAV_LOITER_UNLIM mission.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from aheadcover.errors import ParameterError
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
from aheadcover.live.mavlink.sessions import LinkSession
from aheadcover.live.mavlink.setpoints import (
    FRAME_RELATIVE,
    Setpoint,
    SetpointLimits,
    hold_setpoint,
    limited,
    reference_setpoint,
    setpoint_message,
)
from aheadcover.live.mavlink.upload import MissionUpload, hold_items
from aheadcover.plans.plan import Plan

#: A UAV later than this on its schedule is led along the path, not to where it should be [s].
FOLLOW_LAG_S = 1.0
#: How far ahead of the UAV's place on the schedule its carrot is then [s].
CARROT_S = 1.0
#: The UAV has joined the plan once it is this close to the plan's start [m].
JOIN_M = 15.0
#: Hold setpoints sent after a stop, over this long [s of wall time].
FINAL_HOLD_S = 0.5


@dataclass(frozen=True)
class Snapshot:
    """What the setpoint thread needs from the loop, taken at link time ``t_s``."""

    t_s: float
    plan: Plan | None
    lag_s: float
    hold: bool
    gv_xy: tuple[float, float]
    uav_xy: tuple[float, float] | None
    send: bool
    target_system: int
    uav_v: tuple[float, float] = (0.0, 0.0)


@dataclass
class _Track:
    """The streamer's own state (its thread only, and the loop after it stopped)."""

    yaw_rad: float = 0.0
    hold_xy: tuple[float, float] | None = None
    joined: bool = False
    sent: int = 0
    limited: int = 0


class SetpointStreamer:
    """Setpoints at ``rate_hz`` from the newest :class:`Snapshot` (see the module docstring).

    Parameters
    ----------
    endpoint : Endpoint
        The UAV link.
    frame : LocalFrame
    altitude_m : float
    mav_frame : int
        ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT`` or ``MAV_FRAME_GLOBAL_INT``.
    rate_hz : float
        Setpoints per wall-clock second.
    limits : SetpointLimits
    uav_speed_mps : float
        The plan's speed (the catch-up speed is ``limits.max_speed_mps``).
    now : callable
        Link time now [s].
    brake_mps2 : float
        The UAV's braking deceleration, for where a hold is placed [m/s²].
    """

    def __init__(self, endpoint: Endpoint, frame: LocalFrame, altitude_m: float, mav_frame: int,
                 rate_hz: float, limits: SetpointLimits, uav_speed_mps: float,
                 now: Callable[[], float], brake_mps2: float = 3.0) -> None:
        self.endpoint, self.frame, self.altitude_m, self.mav_frame = endpoint, frame, altitude_m, mav_frame
        self.rate_hz, self.limits, self.uav_speed_mps, self.now = rate_hz, limits, uav_speed_mps, now
        self.brake_mps2 = brake_mps2
        self.track = _Track()
        self._snap: Snapshot | None = None
        self._lock = threading.Lock()
        self._events: list[LiveEvent] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._wall0 = time.monotonic()
        self.error: BaseException | None = None

    def publish(self, snap: Snapshot) -> None:
        """The loop's newest state (replaces the last)."""
        self._snap = snap

    def take_events(self) -> list[LiveEvent]:
        """The events since the last call."""
        with self._lock:
            out, self._events = self._events, []
        return out

    def target(self, snap: Snapshot, t: float) -> Setpoint | None:
        """The setpoint for link time ``t`` (None: nothing to send yet)."""
        tr = self.track
        if snap.hold or snap.plan is None:
            if tr.hold_xy is None and snap.uav_xy is not None:
                tr.hold_xy = self.stopping_point(snap.uav_xy, snap.uav_v)
            return None if tr.hold_xy is None else hold_setpoint(t, *tr.hold_xy, tr.yaw_rad)
        tr.hold_xy = None
        plan = snap.plan
        if not tr.joined:  # first to where the plan starts, then along it
            x0, y0, _ = plan.pose_at(np.array([float(plan.start_time_s[0])]))
            start = (float(x0[0]), float(y0[0]))
            if snap.uav_xy is not None and math.hypot(snap.uav_xy[0] - start[0],
                                                      snap.uav_xy[1] - start[1]) > JOIN_M:
                sp, why = limited(hold_setpoint(t, *start, tr.yaw_rad), snap.uav_xy, snap.gv_xy,
                                  self.limits)
                tr.limited += why is not None
                return sp
            tr.joined = True
            with self._lock:
                self._events.append(LiveEvent(t, "uav-joined", "the UAV is at the plan's start: "
                                                               "it flies the plan"))
        if snap.lag_s > FOLLOW_LAG_S:  # behind: a carrot ahead of it on the path, faster
            tau = t - snap.lag_s + CARROT_S
            sp = reference_setpoint(plan, tau, tr.yaw_rad)
            k = self.limits.max_speed_mps / self.uav_speed_mps
            sp = dataclasses.replace(sp, t_s=t, ve_mps=k * sp.ve_mps, vn_mps=k * sp.vn_mps)
        else:
            sp = reference_setpoint(plan, t, tr.yaw_rad)
        sp, why = limited(sp, snap.uav_xy, snap.gv_xy, self.limits)
        if why is not None:
            tr.limited += 1
        tr.yaw_rad = sp.yaw_rad
        return sp

    def stopping_point(self, xy: tuple[float, float], v: tuple[float, float]) -> tuple[float, float]:
        """Where a UAV at ``xy`` flying at ``v`` stops braking at ``brake_mps2``.

        A hold there is flown straight into; a hold where the UAV was when told would make it
        overshoot and come back.
        """
        speed = math.hypot(*v)
        if speed < 1e-6:
            return xy
        d = speed / (2.0 * self.brake_mps2)  # braking distance / speed
        return (xy[0] + v[0] * d, xy[1] + v[1] * d)

    def send(self, sp: Setpoint, target_system: int) -> None:
        """Send one setpoint."""
        msg = setpoint_message(self.endpoint.mav, sp, self.frame, self.altitude_m, self.mav_frame,
                               target_system, 1, int(1000 * (time.monotonic() - self._wall0)))
        if self.endpoint.send(msg):
            self.track.sent += 1

    def send_once(self) -> None:
        """The setpoint of the newest snapshot now, if there is one to send."""
        snap = self._snap
        if snap is None or not snap.send:
            return
        sp = self.target(snap, self.now())
        if sp is not None:
            self.send(sp, snap.target_system)

    def _run(self) -> None:
        period = 1.0 / self.rate_hz
        nxt = time.monotonic()
        try:
            while not self._stop.is_set():
                self.send_once()
                nxt = max(nxt + period, time.monotonic())
                self._stop.wait(max(0.0, nxt - time.monotonic()))
        except BaseException as exc:  # the loop reports it; the stream stops
            self.error = exc

    def start(self) -> None:
        """Start the thread (idempotent)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, daemon=True, name="setpoints")
            self._thread.start()

    def stop(self) -> None:
        """Stop the thread; nothing is sent after this returns."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5.0)

    def final_hold(self, xy: tuple[float, float], target_system: int) -> None:
        """After :meth:`stop`: hover at ``xy`` — a burst over :data:`FINAL_HOLD_S`, then silence."""
        end = time.monotonic() + FINAL_HOLD_S
        while time.monotonic() < end:
            self.send(hold_setpoint(self.now(), *xy, self.track.yaw_rad), target_system)
            time.sleep(1.0 / self.rate_hz)


def waypoint_items(session: LinkSession, t_s: float, horizon_s: float, frame: LocalFrame,
                   altitude_m: float, mav_frame: int = FRAME_RELATIVE) -> list[MissionItem]:
    """The next ``horizon_s`` of the session's commands as mission items (speeds, waypoints, holds).

    ``mav_frame``: the waypoints' altitude frame (above home, or AMSL for ``MAV_FRAME_GLOBAL_INT``).
    """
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
        items.append(MissionItem(MAV_CMD_NAV_WAYPOINT, mav_frame, (hold, 0.0, 0.0, math.nan),
                                 float(lat[0]), float(lon[0]), altitude_m,
                                 "wait" if hold > 0 else "waypoint", w.x_m, w.y_m, w.t_s, hold))
    return items


class MissionCommander:
    """The rolling mission of ``--command mission`` (see the module docstring).

    ``mav_frame`` is the waypoints' altitude frame. With ``home_slot`` (ArduPilot: a mission's
    item 0 is the vehicle's home, never flown) every upload starts with a placeholder item 0 and
    the mission is started at item 1.
    """

    def __init__(self, endpoint: Endpoint, frame: LocalFrame, altitude_m: float,
                 horizon_s: float, mav_frame: int = FRAME_RELATIVE) -> None:
        self.endpoint, self.frame, self.altitude_m, self.horizon_s = (endpoint, frame, altitude_m,
                                                                      horizon_s)
        self.mav_frame = mav_frame
        self.home_slot = False
        self.upload: MissionUpload | None = None
        self.uploads = 0
        self._until = -math.inf
        self._given = 0
        self._held_at: tuple[float, float] | None = None

    def _start(self, items: list[MissionItem], target_system: int, now: float) -> MissionUpload:
        """Upload ``items`` (after ArduPilot's home slot) and start the mission at the first."""
        first = 0
        if self.home_slot:
            it = next((i for i in items if i.has_position), items[0])
            items = [MissionItem(MAV_CMD_NAV_WAYPOINT, self.mav_frame, (0.0, 0.0, 0.0, math.nan),
                                 it.lat_deg, it.lon_deg, it.alt_m, "home"), *items]
            first = 1
        up = MissionUpload(items, target_system, 1, set_current=first)
        up.start(self._tx, now)
        self.upload = up
        self.uploads += 1
        return up

    def _tx(self, msg: Any) -> None:
        self.endpoint.send(msg)

    def on_message(self, msg: Any) -> None:
        """A message from the UAV (the upload's answers)."""
        if self.upload is not None:
            self.upload.on_message(msg, self._tx, time.monotonic())

    def step(self, session: LinkSession, t: float, hold: bool,
             uav_xy: tuple[float, float] | None, target_system: int) -> str | None:
        """Upload what is due; the error if an upload failed."""
        up, now = self.upload, time.monotonic()
        if up is not None and not (up.done or up.failed):
            up.poll(self._tx, now)
            return None
        if up is not None and up.failed:
            return up.error or "the mission upload failed"
        items: list[MissionItem] = []
        if hold:
            if self._held_at is None and uav_xy is not None:
                self._held_at = uav_xy
                items = self._hold_items(uav_xy)
        elif session.flown and (len(session.flown) > self._given or self._held_at is not None
                                or t >= self._until - self.horizon_s / 2):
            self._held_at = None
            self._given = len(session.flown)
            # from where the UAV is on its schedule: a new mission continues the flight, it
            # does not send the UAV back (ahead) or make it cut across (behind)
            t0 = max(t - session.uav_lag_s, session.flown[0].start_s)
            items = waypoint_items(session, t0, self.horizon_s, self.frame, self.altitude_m,
                                   self.mav_frame)
            self._until = t + self.horizon_s
        if items:
            self._start(items, target_system, now)
        return None

    def _hold_items(self, xy: tuple[float, float]) -> list[MissionItem]:
        lat, lon = self.frame.xy_to_latlon(np.array([xy]))
        return [dataclasses.replace(it, frame=self.mav_frame)
                for it in hold_items(float(lat[0]), float(lon[0]), self.altitude_m)]

    def final_hold(self, xy: tuple[float, float], target_system: int,
                   poll: Callable[[], list[Any]]) -> str | None:
        """Upload a hold at ``xy`` and wait for it (its error, or None)."""
        up = self._start(self._hold_items(xy), target_system, time.monotonic())
        while not (up.done or up.failed):
            for msg in poll():
                up.on_message(msg, self._tx, time.monotonic())
            up.poll(self._tx, time.monotonic())
            time.sleep(0.01)
        return up.error


#: ``MAV_CMD_DO_SET_MODE`` parameters (base mode, custom main mode, custom sub mode) of the mode
#: the UAV flies our commands in, by autopilot, command mode and vehicle kind. PX4: custom main
#: modes AUTO = 4 (sub MISSION = 4) and OFFBOARD = 6; ArduCopter GUIDED = 4, AUTO = 3; ArduPlane
#: GUIDED = 15, AUTO = 10 (the firmwares' mode tables).
CONTROL_MODES = {
    ("px4", "setpoints", "multirotor"): (1.0, 6.0, 0.0),
    ("px4", "setpoints", "fixed-wing"): (1.0, 6.0, 0.0),
    ("px4", "mission", "multirotor"): (1.0, 4.0, 4.0),
    ("px4", "mission", "fixed-wing"): (1.0, 4.0, 4.0),
    ("ardupilot", "setpoints", "multirotor"): (1.0, 4.0, 0.0),
    ("ardupilot", "mission", "multirotor"): (1.0, 3.0, 0.0),
    ("ardupilot", "setpoints", "fixed-wing"): (1.0, 15.0, 0.0),
    ("ardupilot", "mission", "fixed-wing"): (1.0, 10.0, 0.0),
}
#: The autopilot's own hold mode (DO_SET_MODE parameters), where ``--take-control`` leaves the
#: UAV when a run ends: PX4 AUTO.LOITER (4, sub 3), ArduCopter LOITER (5), ArduPlane LOITER (12).
HOLD_MODES = {("px4", "multirotor"): (1.0, 4.0, 3.0), ("px4", "fixed-wing"): (1.0, 4.0, 3.0),
              ("ardupilot", "multirotor"): (1.0, 5.0, 0.0),
              ("ardupilot", "fixed-wing"): (1.0, 12.0, 0.0)}
#: ``MAV_AUTOPILOT`` values of the autopilots ``--take-control`` knows.
AUTOPILOTS = {12: "px4", 3: "ardupilot"}
#: ``MAV_TYPE`` of fixed wings (the rest are taken as multirotors).
FIXED_WING_TYPES = {1, 19, 20, 21, 22, 23, 24, 25}
#: ``MAV_CMD_COMPONENT_ARM_DISARM`` and ``MAV_CMD_DO_SET_MODE``.
CMD_ARM, CMD_SET_MODE = 400, 176


class TakeControl:
    """``--take-control``: arm the UAV and put it in the mode that flies our commands.

    After ``after_s`` of streaming (PX4 refuses OFFBOARD without setpoints), it sends
    COMMAND_LONG ARM, then DO_SET_MODE (:data:`CONTROL_MODES`), each until its COMMAND_ACK
    (resent every ``timeout_s``, at most ``retries`` times). ``state`` ends ``'done'`` or
    ``'failed'`` with ``error`` saying why; :attr:`events` tell the operator each step.
    """

    def __init__(self, endpoint: Endpoint, target_system: int, autopilot: str, command: str,
                 vehicle: str, start_s: float, *, after_s: float = 1.0, timeout_s: float = 1.0,
                 retries: int = 3) -> None:
        key = (autopilot, command, vehicle)
        if key not in CONTROL_MODES:
            raise ParameterError(f"--take-control knows PX4 and ArduPilot, not {autopilot!r}: "
                                 "switch the mode and arm yourself")
        self.endpoint, self.target_system = endpoint, target_system
        self.hold_mode = HOLD_MODES[(autopilot, vehicle)]
        base, main, sub = CONTROL_MODES[key]
        self._steps = [(CMD_ARM, (1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), "arm"),
                       (CMD_SET_MODE, (base, main, sub, 0.0, 0.0, 0.0, 0.0),
                        f"mode {'OFFBOARD/GUIDED' if command == 'setpoints' else 'AUTO'}")]
        self._k = 0
        self._next_s = start_s + after_s
        self._tries = 0
        self.timeout_s, self.retries = timeout_s, retries
        self.state = "waiting"
        self.error: str | None = None
        self.events: list[tuple[str, str]] = []

    def step(self, now_s: float) -> None:
        """Send what is due (wall-clock seconds)."""
        if self.state in ("done", "failed") or now_s < self._next_s:
            return
        cmd, params, what = self._steps[self._k]
        if self._tries > self.retries:
            self.state, self.error = "failed", (f"no COMMAND_ACK for {what} from system "
                                                f"{self.target_system} after {self.retries} retries")
            self.events.append(("control-failed", self.error))
            return
        m = self.endpoint.mav
        self.endpoint.send(m.MAVLink_command_long_message(self.target_system, 1, cmd,
                                                          self._tries, *params))
        self.state = "sending"
        self._tries += 1
        self._next_s = now_s + self.timeout_s

    def release(self) -> None:
        """At the end of a run: switch the UAV to its autopilot's hold mode (:data:`HOLD_MODES`).

        Sent whatever the state (an arm or mode switch may be half done); the autopilot then
        holds by itself, with no commands from us.
        """
        m = self.endpoint.mav
        self.endpoint.send(m.MAVLink_command_long_message(self.target_system, 1, CMD_SET_MODE, 0,
                                                          *self.hold_mode, 0.0, 0.0, 0.0, 0.0))

    def on_message(self, msg: Any, now_s: float) -> None:
        """A COMMAND_ACK from the UAV."""
        if self.state != "sending" or msg.get_type() != "COMMAND_ACK":
            return
        cmd, _, what = self._steps[self._k]
        if int(msg.command) != cmd:
            return
        if int(msg.result) != 0:  # MAV_RESULT_ACCEPTED
            self.state = "failed"
            self.error = f"system {self.target_system} refused to {what} (MAV_RESULT {int(msg.result)})"
            self.events.append(("control-failed", self.error))
            return
        self.events.append(("control", f"the UAV accepted: {what}"))
        self._k += 1
        self._tries = 0
        self._next_s = now_s
        if self._k == len(self._steps):
            self.state = "done"
