"""Setpoints for PX4 offboard / ArduPilot guided: the session's reference, limited, encoded.

The UAV is told where its schedule puts it now and how fast it moves there:
``SET_POSITION_TARGET_GLOBAL_INT`` with position and velocity (acceleration and yaw rate
ignored: :data:`TYPE_MASK`) and yaw along the course (the footprint the simulator scores is
aligned with the heading). While the schedule hovers, the velocity is zero and the yaw the
last course. Frames: ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT`` (altitude above home, the default)
or ``MAV_FRAME_GLOBAL_INT`` (above mean sea level). Velocities are NED: ``vx`` north = our
``y``, ``vy`` east = our ``x``; yaw is clockwise from north.

:func:`limited` applies the limits before anything is sent: a finite target, a speed of at
most ``max_speed_mps``, a target within ``max_range_m`` of the GV (else hold where the UAV
is), and within ``max_lead_m`` of the UAV (a UAV far behind its schedule is led towards it
rather than given a point kilometres away).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from aheadcover.errors import ParameterError, check_positive
from aheadcover.io.frame import LocalFrame
from aheadcover.live.uav import as_reference
from aheadcover.plans.plan import Plan

#: Ignore acceleration (bits 6–8) and yaw rate (bit 11): position, velocity and yaw are used.
TYPE_MASK = 0b1001_1100_0000
#: ``MAV_FRAME_GLOBAL_INT`` (AMSL) and ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT`` (above home).
FRAME_AMSL, FRAME_RELATIVE = 5, 6
#: The altitude references of ``--altitude-frame``.
ALTITUDE_FRAMES = {"home": FRAME_RELATIVE, "amsl": FRAME_AMSL}


@dataclass(frozen=True)
class Setpoint:
    """Where the UAV should be at ``t_s`` [s]: local metres, velocity [m/s] (east, north), yaw.

    ``yaw_rad`` is the course clockwise from north; ``hold`` marks a hover (zero velocity).
    """

    t_s: float
    x_m: float
    y_m: float
    ve_mps: float
    vn_mps: float
    yaw_rad: float
    hold: bool = False


@dataclass(frozen=True)
class SetpointLimits:
    """What a setpoint may ask of the UAV (checked in :func:`limited`)."""

    max_speed_mps: float
    max_range_m: float
    max_lead_m: float

    def __post_init__(self) -> None:
        for name in ("max_speed_mps", "max_range_m", "max_lead_m"):
            check_positive(name, getattr(self, name))


def yaw_of(ve: float, vn: float, fallback: float) -> float:
    """The course clockwise from north of a velocity; ``fallback`` when it is (near) zero."""
    if math.hypot(ve, vn) < 1e-6:
        return fallback
    return math.atan2(ve, vn)


def reference_setpoint(plan: Plan, t_s: float, last_yaw_rad: float = 0.0) -> Setpoint:
    """The setpoint of ``plan`` (the session's plan of what the UAV was given) at ``t_s``."""
    x, y, vx, vy = (float(np.ravel(a)[0]) for a in as_reference(plan)(np.array([float(t_s)])))
    hold = math.hypot(vx, vy) < 1e-9
    return Setpoint(float(t_s), x, y, vx, vy, yaw_of(vx, vy, last_yaw_rad), hold)


def hold_setpoint(t_s: float, x_m: float, y_m: float, yaw_rad: float) -> Setpoint:
    """Hover at ``(x_m, y_m)``."""
    return Setpoint(float(t_s), float(x_m), float(y_m), 0.0, 0.0, float(yaw_rad), True)


def limited(sp: Setpoint, uav_xy: tuple[float, float] | None, gv_xy: tuple[float, float],
            limits: SetpointLimits) -> tuple[Setpoint, str | None]:
    """``sp`` within ``limits``, and what was changed (None: nothing).

    Parameters
    ----------
    sp : Setpoint
    uav_xy : (float, float), optional
        Where the UAV last reported itself [m] (None: not known; no lead limit).
    gv_xy : (float, float)
        Where the GV is [m].
    limits : SetpointLimits
    """
    vals = (sp.x_m, sp.y_m, sp.ve_mps, sp.vn_mps, sp.yaw_rad)
    if not all(math.isfinite(v) for v in vals):
        if uav_xy is None:
            raise ParameterError(f"a setpoint is not finite and the UAV's position is unknown: {sp}")
        return hold_setpoint(sp.t_s, *uav_xy, 0.0), "a setpoint was not finite: hold"
    why: list[str] = []
    v = math.hypot(sp.ve_mps, sp.vn_mps)
    if v > limits.max_speed_mps:
        k = limits.max_speed_mps / v
        sp = replace(sp, ve_mps=sp.ve_mps * k, vn_mps=sp.vn_mps * k)
        why.append(f"speed {v:.1f} m/s cut to {limits.max_speed_mps:g}")
    if math.hypot(sp.x_m - gv_xy[0], sp.y_m - gv_xy[1]) > limits.max_range_m:
        if uav_xy is not None and math.hypot(uav_xy[0] - gv_xy[0],
                                             uav_xy[1] - gv_xy[1]) <= limits.max_range_m:
            return hold_setpoint(sp.t_s, *uav_xy, sp.yaw_rad), (
                f"the target is beyond the link range {limits.max_range_m:g} m of the GV: hold")
        g = np.asarray(gv_xy, dtype=float)
        d = np.asarray((sp.x_m, sp.y_m)) - g
        p = g + d * (limits.max_range_m / float(np.hypot(*d)))
        return hold_setpoint(sp.t_s, float(p[0]), float(p[1]), sp.yaw_rad), (
            f"the target is beyond the link range {limits.max_range_m:g} m of the GV: hold at "
            "the range's edge")
    if uav_xy is not None:
        d_uav = math.hypot(sp.x_m - uav_xy[0], sp.y_m - uav_xy[1])
        if d_uav > limits.max_lead_m:
            k = limits.max_lead_m / d_uav
            sp = replace(sp, x_m=uav_xy[0] + (sp.x_m - uav_xy[0]) * k,
                         y_m=uav_xy[1] + (sp.y_m - uav_xy[1]) * k)
            why.append(f"target {d_uav:.0f} m ahead of the UAV led in at {limits.max_lead_m:g} m")
    return sp, ("; ".join(why) or None)


def setpoint_message(mav: Any, sp: Setpoint, frame: LocalFrame, altitude_m: float,
                     mav_frame: int, target_system: int, target_component: int,
                     time_boot_ms: int) -> Any:
    """The ``SET_POSITION_TARGET_GLOBAL_INT`` of ``sp`` (``mav``: the pymavlink dialect)."""
    lat, lon = frame.xy_to_latlon(np.array([[sp.x_m, sp.y_m]]))
    lat_i = round(float(lat[0]) * 1e7)
    lon_i = round(float(lon[0]) * 1e7)
    return mav.MAVLink_set_position_target_global_int_message(
        int(time_boot_ms) & 0xFFFFFFFF, target_system, target_component, mav_frame, TYPE_MASK,
        lat_i, lon_i, float(altitude_m), float(sp.vn_mps), float(sp.ve_mps), 0.0,
        0.0, 0.0, 0.0, float(sp.yaw_rad), 0.0)
