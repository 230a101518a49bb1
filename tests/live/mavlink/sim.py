"""Vehicles for the live-link tests: a GV and a UAV made of MAVSDK (``vehicle.FakeVehicle``).

* :class:`GVSim` drives a :class:`~aheadcover.live.profiles.GVMotion` along a route and
  publishes GLOBAL_POSITION_INT at ``rate_hz`` (link time); it can be paused (the publisher
  stopped) and restarted (a new MAVSDK instance: a new boot clock).
* :class:`UAVSim` is the UAV: MAVSDK receives our setpoints (or missions), the project's
  kinematic model (:mod:`aheadcover.live.uav`) flies them, MAVSDK publishes its position. What
  it flew is recorded for scoring.

Both run in threads on a shared :class:`Clock` (link time = rate × wall time).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aheadcover.geometry.route import Route
from aheadcover.io.frame import LocalFrame
from aheadcover.live.profiles import GVMotion
from aheadcover.live.uav import Trajectory, UAVLimits, UAVState, step
from live.mavlink.vehicle import FakeVehicle


@dataclass
class Clock:
    """Link time: ``rate`` × wall seconds since ``t0``."""

    rate: float
    t0: float = field(default_factory=time.monotonic)

    def now(self) -> float:
        return self.rate * (time.monotonic() - self.t0)

    def of(self, monotonic_s: float) -> float:
        return self.rate * (monotonic_s - self.t0)


class _Loop:
    """A thread calling ``self.tick()`` every ``period_s`` of wall time until stopped."""

    period_s = 0.005

    def __init__(self) -> None:
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self.error: BaseException | None = None

    def start(self) -> None:
        self._thread.start()

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                self.tick()
                time.sleep(self.period_s)
        except BaseException as exc:  # reported by the test, never lost in the thread
            self.error = exc

    def tick(self) -> None:
        raise NotImplementedError

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(5.0)


class GVSim(_Loop):
    """The GV: ``motion`` along ``route`` published on ``port`` as system ``system_id``."""

    def __init__(self, port: int, route: Route, motion: GVMotion, frame: LocalFrame,
                 clock: Clock, *, rate_hz: float = 1.0, system_id: int = 1) -> None:
        super().__init__()
        self.port, self.route, self.motion, self.frame, self.clock = port, route, motion, frame, clock
        self.rate_hz, self.system_id = rate_hz, system_id
        self.vehicle: FakeVehicle | None = FakeVehicle(port, system_id, mission_server=False,
                                                       listen_setpoints=False)
        self.published: list[tuple[float, float, float]] = []  # link t, x, y
        self.paused_until = -math.inf
        self._next = 0.0
        self._lock = threading.Lock()

    def position(self, t: float) -> tuple[float, float]:
        s = float(np.clip(self.motion.progress_m(t), 0.0, self.route.length_m))
        x, y = self.route.position(s)
        return float(x), float(y)

    def tick(self) -> None:
        t = self.clock.now()
        with self._lock:
            if t < self._next or t < self.paused_until or self.vehicle is None:
                return
            self._next = t + 1.0 / self.rate_hz
            x, y = self.position(t)
            lat, lon = self.frame.xy_to_latlon(np.array([[x, y]]))
            self.vehicle.publish_position(float(lat[0]), float(lon[0]), 0.0, vn_mps=0.0,
                                          ve_mps=0.0)
            self.published.append((t, x, y))

    def pause(self, link_s: float, restart: bool = True) -> None:
        """Stop publishing for ``link_s``; with ``restart`` the MAVSDK instance is replaced."""
        with self._lock:
            self.paused_until = self.clock.now() + link_s
            if restart and self.vehicle is not None:
                self.vehicle.close()
                self.vehicle = FakeVehicle(self.port, self.system_id, mission_server=False,
                                           listen_setpoints=False)

    def close(self) -> None:
        self.stop()
        if self.vehicle is not None:
            self.vehicle.close()


class UAVSim(_Loop):
    """The UAV: flies the latest setpoint (position + velocity, extrapolated) with ``limits``."""

    def __init__(self, port: int, frame: LocalFrame, clock: Clock, limits: UAVLimits,
                 start_xy: tuple[float, float], *, system_id: int = 2,
                 publish_hz: float = 10.0, dt_s: float = 0.05) -> None:
        super().__init__()
        self.port, self.frame, self.clock, self.limits = port, frame, clock, limits
        self.system_id, self.publish_hz, self.dt_s = system_id, publish_hz, dt_s
        self.vehicle: FakeVehicle | None = FakeVehicle(port, system_id)
        self.state = UAVState(0.0, start_xy[0], start_xy[1], 0.0, limits.min_speed_mps)
        self.flown: list[tuple[float, float, float, float, float]] = []
        self.silent_until = -math.inf
        self._next_pub = 0.0
        self._lock = threading.Lock()
        self._used = 0

    def _setpoint(self) -> tuple[float, float, float, float, float] | None:
        """The newest setpoint: link time received, x, y, v_east, v_north."""
        if self.vehicle is None:
            return None
        sps = self.vehicle.setpoints
        if not sps:
            return None
        sp = sps[-1]
        lat, lon = sp["lat_int"] * 1e-7, sp["lon_int"] * 1e-7
        xy = self.frame.lonlat_to_xy(np.array([[lon, lat]]))[0]
        return (self.clock.of(sp["rx_monotonic_s"]), float(xy[0]), float(xy[1]),
                float(sp["vy"]), float(sp["vx"]))

    def tick(self) -> None:
        t = self.clock.now()
        with self._lock:
            sp = self._setpoint()
            while self.state.t_s + self.dt_s <= t:
                if sp is None:  # no command: hover where it is
                    ref_xy, v = (self.state.x_m, self.state.y_m), (0.0, 0.0)
                    t_sp = self.state.t_s
                else:
                    t_sp, ref_xy, v = sp[0], (sp[1], sp[2]), (sp[3], sp[4])

                def ref(tt: Any, t_sp: float = t_sp, ref_xy: tuple[float, float] = ref_xy,
                        v: tuple[float, float] = v) -> Any:
                    tt = np.asarray(tt, dtype=float)
                    dt = np.maximum(tt - t_sp, 0.0)
                    return (ref_xy[0] + v[0] * dt, ref_xy[1] + v[1] * dt,
                            np.full_like(tt, v[0]), np.full_like(tt, v[1]))

                self.state = step(self.limits, ref, self.state, self.dt_s)
                s = self.state
                self.flown.append((s.t_s, s.x_m, s.y_m, s.heading_rad, s.speed_mps))
            if t >= self._next_pub and t >= self.silent_until and self.vehicle is not None:
                self._next_pub = t + 1.0 / self.publish_hz
                lat, lon = self.frame.xy_to_latlon(np.array([[self.state.x_m, self.state.y_m]]))
                self.vehicle.publish_position(float(lat[0]), float(lon[0]), 100.0)

    def restart(self, link_s: float) -> None:
        """The UAV's endpoint goes away for ``link_s`` and comes back as a new MAVSDK instance."""
        with self._lock:
            self.silent_until = self.clock.now() + link_s
            if self.vehicle is not None:
                self.vehicle.close()
            self.vehicle = FakeVehicle(self.port, self.system_id)

    def trajectory(self, t0: float | None = None) -> Trajectory:
        with self._lock:
            rows = np.asarray(self.flown, dtype=float)
        if t0 is not None:
            rows = rows[rows[:, 0] >= t0]
        return Trajectory(rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4])

    def close(self) -> None:
        self.stop()
        if self.vehicle is not None:
            self.vehicle.close()


class MissionUAVSim(UAVSim):
    """The UAV in mission mode: flies the newest uploaded mission from its first item.

    DO_CHANGE_SPEED sets the speed; NAV_WAYPOINT is flown to in a straight line at that speed
    (reached within one step), then held for its param1 [s]; NAV_LOITER_UNLIM is held.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._mission_n = 0
        self._items: list[dict[str, Any]] = []
        self._k = 0
        self._speed = 0.0
        self._hold_until: float | None = None

    def _next_target(self, t: float) -> tuple[float, float] | None:
        """The point flown to now (None: hover), stepping through the mission."""
        while self._k < len(self._items):
            it = self._items[self._k]
            cmd = int(it["command"])
            if cmd == 178:  # DO_CHANGE_SPEED
                self._speed = float(it["param2"])
                self._k += 1
                continue
            xy = self.frame.lonlat_to_xy(np.array([[it["y"] * 1e-7, it["x"] * 1e-7]]))[0]
            target = (float(xy[0]), float(xy[1]))
            if cmd == 17:  # LOITER_UNLIM
                return target
            if math.hypot(target[0] - self.state.x_m, target[1] - self.state.y_m) > 1e-6:
                return target
            hold = float(it["param1"] or 0.0)
            if hold > 0 and self._hold_until is None:
                self._hold_until = t + hold
            if self._hold_until is not None and t < self._hold_until:
                return None
            self._hold_until = None
            self._k += 1
        return None

    def tick(self) -> None:
        t = self.clock.now()
        with self._lock:
            if self.vehicle is not None:
                missions = self.vehicle.missions
                if len(missions) > self._mission_n:
                    self._mission_n = len(missions)
                    self._items, self._k, self._hold_until = missions[-1], 0, None
            while self.state.t_s + self.dt_s <= t:
                tt = self.state.t_s + self.dt_s
                target = self._next_target(tt)
                x, y, h, v = self.state.x_m, self.state.y_m, self.state.heading_rad, 0.0
                if target is not None and self._speed > 0:
                    d = math.hypot(target[0] - x, target[1] - y)
                    step_m = min(d, self._speed * self.dt_s)
                    if d > 0:
                        h = math.atan2(target[1] - y, target[0] - x)
                        x, y = x + step_m * math.cos(h), y + step_m * math.sin(h)
                        v = step_m / self.dt_s
                self.state = UAVState(tt, x, y, h, min(v, self.limits.max_speed_mps))
                self.flown.append((tt, x, y, h, self.state.speed_mps))
            if t >= self._next_pub and t >= self.silent_until and self.vehicle is not None:
                self._next_pub = t + 1.0 / self.publish_hz
                lat, lon = self.frame.xy_to_latlon(np.array([[self.state.x_m, self.state.y_m]]))
                self.vehicle.publish_position(float(lat[0]), float(lon[0]), 100.0)
