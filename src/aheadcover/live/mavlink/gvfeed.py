"""The GV's position from MAVLink: GLOBAL_POSITION_INT of one system, checked, in local metres.

:class:`GVFeed` takes every message of the GV link and keeps what a planner may trust:

* messages of one system only — ``system_id``, or the first that sends a position (others are
  ignored and named once); its HEARTBEATs say whether a silent GV is still on the link
  (:attr:`GVFeed.last_heartbeat_s`);
* ``GPS_RAW_INT``'s ``fix_type``: below a 3D fix (3) positions are ignored until it recovers
  (a GV without GPS_RAW_INT is taken at its word);
* a position that is a position: not the (0, 0) of "no fix", inside ±90°/±180°, within
  ``max_distance_m`` of the route (a GV 1000 km away is a wrong origin or a corrupt message,
  not a detour);
* ``time_boot_ms`` going forward: a repeat or an older message (a duplicate, a reordered or
  replayed datagram) is dropped; a jump back by more than :data:`REBOOT_MS` that goes on — a
  new clock, :data:`REBOOT_CONFIRM` positions in a row with none on the old one between —
  is the GV's autopilot restarting, and its new clock is taken from then on.

What it drops it counts and reports as events, at most one per kind every
:data:`REPORT_EVERY_S` (a flood of bad messages gives a line a few seconds, not one per message).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aheadcover.io.frame import LocalFrame
from aheadcover.live.gv import LiveEvent

#: ``time_boot_ms`` falling back by more than this is a restart of the GV's autopilot [ms].
REBOOT_MS = 3000
#: Positions in a row on a new clock that confirm a restart.
REBOOT_CONFIRM = 3
#: Smallest GPS fix type whose positions are used (3 = 3D fix).
MIN_FIX_TYPE = 3
#: Shortest time between two reports of one kind of dropped message [s].
REPORT_EVERY_S = 5.0


@dataclass(frozen=True)
class GVFix:
    """One accepted GV position: link time [s], local metres, WGS84 degrees, its boot time [ms]."""

    t_s: float
    x_m: float
    y_m: float
    lat_deg: float
    lon_deg: float
    boot_ms: int


@dataclass
class _Reports:
    """Counts of dropped messages by kind, reported at most every REPORT_EVERY_S."""

    counts: dict[str, int] = field(default_factory=dict)
    last_s: dict[str, float] = field(default_factory=dict)

    def drop(self, t: float, kind: str, message: str) -> LiveEvent | None:
        n = self.counts.get(kind, 0) + 1
        self.counts[kind] = n
        if t - self.last_s.get(kind, -math.inf) < REPORT_EVERY_S:
            return None
        self.last_s[kind] = t
        return LiveEvent(t, kind, f"{message} ({n} so far)" if n > 1 else message)


class GVFeed:
    """The GV link's messages in, :class:`GVFix` es out (see the module docstring).

    Parameters
    ----------
    frame : LocalFrame
        The local frame of the route.
    route_xy_m : (N, 2) array
        Points of the route (its extent is what ``max_distance_m`` is measured from).
    system_id : int, optional
        The GV's MAVLink system id; default the first system that sends a position.
    max_distance_m : float
        Farthest a fix may be from the route's bounding box [m].
    """

    def __init__(self, frame: LocalFrame, route_xy_m: Any, system_id: int | None = None,
                 max_distance_m: float = 50_000.0) -> None:
        self.frame = frame
        pts = np.asarray(route_xy_m, dtype=float).reshape(-1, 2)
        self._lo, self._hi = pts.min(axis=0), pts.max(axis=0)
        self.system_id = system_id
        self.max_distance_m = float(max_distance_m)
        self.events: list[LiveEvent] = []
        self.fix_type: int | None = None
        self.last: GVFix | None = None
        self.last_heartbeat_s: float | None = None
        self.accepted = 0
        self._reports = _Reports()
        self._foreign: set[int] = set()
        self._candidate: tuple[int, int] | None = None  # a new clock: its last boot_ms, count

    @property
    def dropped(self) -> dict[str, int]:
        """Messages dropped so far, by the kind of event that reports them."""
        return dict(self._reports.counts)

    def _drop(self, t: float, kind: str, message: str) -> None:
        ev = self._reports.drop(t, kind, message)
        if ev is not None:
            self.events.append(ev)

    def on_message(self, msg: Any, t_s: float) -> GVFix | None:
        """One message of the GV link, received at link time ``t_s`` [s]; a fix if it is one."""
        kind = msg.get_type()
        if kind == "HEARTBEAT" and self.system_id is not None:
            if int(msg.get_srcSystem()) == self.system_id:
                self.last_heartbeat_s = t_s
            return None
        if kind not in ("GLOBAL_POSITION_INT", "GPS_RAW_INT"):
            return None
        src = int(msg.get_srcSystem())
        if self.system_id is None:
            if kind != "GLOBAL_POSITION_INT":
                return None  # not known yet whose it is (PX4 sends GPS_RAW_INT first, too)
            self.system_id = src
            self.events.append(LiveEvent(t_s, "gv-link", f"the GV is MAVLink system {src}"))
        if src != self.system_id:
            if src not in self._foreign:
                self._foreign.add(src)
                self.events.append(LiveEvent(t_s, "foreign-system", (
                    f"ignoring system {src} on the GV link (the GV is system {self.system_id})")))
            return None
        if kind == "GPS_RAW_INT":
            self._gps(int(msg.fix_type), t_s)
            return None
        return self._position(msg, t_s)

    def _gps(self, fix_type: int, t: float) -> None:
        was = self.fix_type
        self.fix_type = fix_type
        good, was_good = fix_type >= MIN_FIX_TYPE, was is None or was >= MIN_FIX_TYPE
        if was_good and not good:
            self.events.append(LiveEvent(t, "gps-poor", (
                f"the GV's GPS has no 3D fix (fix_type {fix_type}): its positions are ignored")))
        elif good and not was_good:
            self.events.append(LiveEvent(t, "gps-ok", f"the GV's GPS has a fix again "
                                                     f"(fix_type {fix_type})"))

    def _position(self, msg: Any, t: float) -> GVFix | None:
        if self.fix_type is not None and self.fix_type < MIN_FIX_TYPE:
            self._drop(t, "fix-dropped", "GV position ignored: no 3D GPS fix")
            return None
        lat_i, lon_i, boot = int(msg.lat), int(msg.lon), int(msg.time_boot_ms)
        lat, lon = lat_i * 1e-7, lon_i * 1e-7
        if (lat_i == 0 and lon_i == 0) or not (abs(lat) <= 90.0 and abs(lon) <= 180.0):
            self._drop(t, "fix-rejected", f"GV position ({lat:.7f}, {lon:.7f}) is not a position")
            return None
        last = self.last
        if last is not None and boot <= last.boot_ms:
            if not self._rebooted(boot, last.boot_ms):
                self._drop(t, "fix-stale", "GV position repeated or out of order (time_boot_ms "
                                           f"{boot} after {last.boot_ms}): dropped")
                return None
            self.events.append(LiveEvent(t, "gv-reboot", (
                f"the GV's clock restarted (time_boot_ms {boot} after {last.boot_ms}, "
                f"{REBOOT_CONFIRM} positions in a row on the new clock): its autopilot rebooted "
                "or its publisher restarted")))
        else:
            self._candidate = None  # the old clock goes on: no reboot
        x, y = self._local(lat, lon)
        if x is None or y is None:
            self._drop(t, "fix-rejected", (
                f"GV position ({lat:.7f}, {lon:.7f}) is more than {self.max_distance_m / 1e3:g} km "
                "from the route: ignored (wrong origin or a corrupt message?)"))
            return None
        fix = GVFix(t, x, y, lat, lon, boot)
        self.last = fix
        self.accepted += 1
        return fix

    def _rebooted(self, boot: int, last_ms: int) -> bool:
        """Whether ``boot``, earlier than the last accepted ``last_ms``, confirms a new clock.

        A restart is a clock that jumped back by more than :data:`REBOOT_MS` *and goes on*:
        :data:`REBOOT_CONFIRM` positions in a row, each later than the one before, and none on
        the old clock between them. A lone old datagram (a duplicate link, a replay) is not one.
        """
        c = self._candidate
        if c is not None and c[0] < boot <= last_ms:  # the new clock goes on (even close to the old)
            c = (boot, c[1] + 1)
        elif last_ms - boot > REBOOT_MS:
            c = (boot, 1)
        else:
            return False
        self._candidate = c
        if c[1] >= REBOOT_CONFIRM:
            self._candidate = None
            return True
        return False

    def _local(self, lat: float, lon: float) -> tuple[float | None, float | None]:
        """Local metres of a position, or Nones when it is too far from the route."""
        # the great-circle distance to the origin first: no projection of a point 1000 km away
        f = self.frame
        c = math.sin(math.radians(lat)) * math.sin(math.radians(f.lat0_deg)) + math.cos(
            math.radians(lat)) * math.cos(math.radians(f.lat0_deg)) * math.cos(
            math.radians(lon - f.lon0_deg))
        d0 = 6_371_000.0 * math.acos(max(-1.0, min(1.0, c)))
        reach = float(np.hypot(*np.maximum(np.abs(self._lo), np.abs(self._hi))))
        if d0 > reach + self.max_distance_m:
            return None, None
        xy = f.lonlat_to_xy(np.array([[lon, lat]]))
        x, y = float(xy[0, 0]), float(xy[0, 1])
        gap = np.maximum(np.maximum(self._lo - (x, y), (x, y) - self._hi), 0.0)
        if float(np.hypot(*gap)) > self.max_distance_m:
            return None, None
        return x, y
