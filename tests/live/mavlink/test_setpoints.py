"""Setpoints: the plan's reference, the limits, and SET_POSITION_TARGET_GLOBAL_INT on the wire."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pymap3d
import pytest
from pymavlink.dialects.v20 import common as mav

from aheadcover.errors import ParameterError
from aheadcover.geometry.path import ArcPath
from aheadcover.io.frame import LocalFrame
from aheadcover.live.mavlink.setpoints import (
    ALTITUDE_FRAMES,
    FRAME_AMSL,
    FRAME_RELATIVE,
    TYPE_MASK,
    Setpoint,
    SetpointLimits,
    hold_setpoint,
    limited,
    reference_setpoint,
    setpoint_message,
    yaw_of,
)
from aheadcover.plans.plan import Plan

LAT0, LON0, ALT0 = 47.3977419, 8.5455938, 488.0
FRAME = LocalFrame(LAT0, LON0, ALT0)
LIMITS = SetpointLimits(max_speed_mps=25.0, max_range_m=1000.0, max_lead_m=150.0)


def _wire(msg: Any) -> Any:
    """``msg`` packed as we send it (system 255, component 190) and decoded by pymavlink."""
    buf = msg.pack(mav.MAVLink(None, srcSystem=255, srcComponent=190))
    assert buf[0] == 0xFD
    (got,) = mav.MAVLink(None).parse_buffer(bytes(buf))
    assert got.get_type() == "SET_POSITION_TARGET_GLOBAL_INT"
    return got


def _angle(a: float, b: float) -> float:
    """|a − b| on the circle."""
    return abs(math.remainder(a - b, 2 * math.pi))


# ---------------------------------------------------------------------- the message
def test_type_mask_uses_position_velocity_and_yaw_and_ignores_acceleration_and_yaw_rate():
    # MAVLink POSITION_TARGET_TYPEMASK: bit set = ignore. x,y,z 1,2,4; vx,vy,vz 8,16,32;
    # ax,ay,az 64,128,256; force 512; yaw 1024; yaw rate 2048.
    assert TYPE_MASK == 64 + 128 + 256 + 2048 == 2496
    assert TYPE_MASK == (mav.POSITION_TARGET_TYPEMASK_AX_IGNORE
                         | mav.POSITION_TARGET_TYPEMASK_AY_IGNORE
                         | mav.POSITION_TARGET_TYPEMASK_AZ_IGNORE
                         | mav.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)
    for used in ("X", "Y", "Z", "VX", "VY", "VZ", "YAW"):
        assert not TYPE_MASK & getattr(mav, f"POSITION_TARGET_TYPEMASK_{used}_IGNORE"), used
    assert not TYPE_MASK & mav.POSITION_TARGET_TYPEMASK_FORCE_SET


def test_frames_are_mavlinks_global_int_and_relative_alt_int():
    assert (FRAME_AMSL, FRAME_RELATIVE) == (mav.MAV_FRAME_GLOBAL_INT,
                                            mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT) == (5, 6)
    assert ALTITUDE_FRAMES == {"amsl": 5, "home": 6}


@pytest.mark.parametrize("frame_name", ["home", "amsl"])
def test_the_wire_message_has_our_setpoint(frame_name):
    sp = Setpoint(12.0, 250.0, -130.0, ve_mps=7.5, vn_mps=-3.25, yaw_rad=1.9)
    got = _wire(setpoint_message(mav, sp, FRAME, 87.5, ALTITUDE_FRAMES[frame_name], 2, 1,
                                 123_456))
    assert (got.time_boot_ms, got.target_system, got.target_component) == (123_456, 2, 1)
    assert got.coordinate_frame == {"home": 6, "amsl": 5}[frame_name]
    assert got.type_mask == 2496
    assert got.alt == pytest.approx(87.5)
    assert (got.vx, got.vy, got.vz) == pytest.approx((-3.25, 7.5, 0.0))   # NED: north, east
    assert (got.afx, got.afy, got.afz, got.yaw_rate) == (0.0, 0.0, 0.0, 0.0)
    assert got.yaw == pytest.approx(1.9, abs=1e-6)
    e, n, _ = pymap3d.geodetic2enu(got.lat_int * 1e-7, got.lon_int * 1e-7, ALT0, LAT0, LON0,
                                   ALT0)
    assert math.hypot(float(e) - 250.0, float(n) + 130.0) < 0.01


@pytest.mark.parametrize("xy", [(0.0, 0.0), (1.0, 0.0), (0.0, -1.0), (4321.5, 987.25),
                                (-9000.0, 7000.0), (0.004, 0.006)])
def test_lat_lon_ints_round_trip_to_the_local_point_within_a_centimetre(xy):
    sp = hold_setpoint(0.0, *xy, 0.0)
    got = _wire(setpoint_message(mav, sp, FRAME, 30.0, FRAME_RELATIVE, 1, 1, 0))
    back = FRAME.lonlat_to_xy(np.array([[got.lon_int * 1e-7, got.lat_int * 1e-7]]))[0]
    assert math.hypot(back[0] - xy[0], back[1] - xy[1]) < 0.01
    e, n, _ = pymap3d.geodetic2enu(got.lat_int * 1e-7, got.lon_int * 1e-7, ALT0, LAT0, LON0,
                                   ALT0)
    assert math.hypot(float(e) - xy[0], float(n) - xy[1]) < 0.01
    # the nearest ints: one LSB either way is farther from the point
    for dl in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        lat, lon = (got.lat_int + dl[0]) * 1e-7, (got.lon_int + dl[1]) * 1e-7
        e2, n2, _ = pymap3d.geodetic2enu(lat, lon, ALT0, LAT0, LON0, ALT0)
        assert math.hypot(float(e2) - xy[0], float(n2) - xy[1]) >= math.hypot(
            float(e) - xy[0], float(n) - xy[1]) - 1e-9


def test_time_boot_ms_wraps_to_32_bits():
    sp = hold_setpoint(0.0, 0.0, 0.0, 0.0)
    got = _wire(setpoint_message(mav, sp, FRAME, 30.0, FRAME_RELATIVE, 1, 1, 2**32 + 17))
    assert got.time_boot_ms == 17


# ---------------------------------------------------------------------- the reference
@pytest.fixture(scope="module")
def plan() -> Plan:
    """East 600 m (0–30 s), hover to 50 s, north 400 m (50–70 s), west 600 m (70–100 s), south
    400 m (100–120 s); 20 m/s."""
    pts = [(0.0, 0.0), (600.0, 0.0), (600.0, 400.0), (0.0, 400.0), (0.0, 0.0)]
    segs = [ArcPath.line(a, b) for a, b in itertools.pairwise(pts)]
    return Plan.from_segments(segs, ["a", "b", "c", "d"], 20.0, [0.0, 50.0, 0.0, 0.0])


@pytest.mark.parametrize("t, xy, v_en, yaw", [
    (0.0, (0.0, 0.0), (20.0, 0.0), math.pi / 2),           # east
    (10.0, (200.0, 0.0), (20.0, 0.0), math.pi / 2),
    (29.5, (590.0, 0.0), (20.0, 0.0), math.pi / 2),
    (60.0, (600.0, 200.0), (0.0, 20.0), 0.0),               # north
    (85.0, (300.0, 400.0), (-20.0, 0.0), -math.pi / 2),     # west
    (110.0, (0.0, 200.0), (0.0, -20.0), math.pi),           # south
])
def test_a_moving_reference_is_the_plans_position_and_speed_along_its_heading(plan, t, xy, v_en,
                                                                              yaw):
    sp = reference_setpoint(plan, t, last_yaw_rad=0.3)
    assert sp.t_s == t and sp.hold is False
    assert (sp.x_m, sp.y_m) == pytest.approx(xy, abs=1e-6)
    assert (sp.ve_mps, sp.vn_mps) == pytest.approx(v_en, abs=1e-9)
    assert _angle(sp.yaw_rad, yaw) < 1e-9
    got = _wire(setpoint_message(mav, sp, FRAME, 50.0, FRAME_RELATIVE, 1, 1, 0))
    assert (got.vx, got.vy) == pytest.approx((v_en[1], v_en[0]), abs=1e-5)   # north, east
    assert _angle(got.yaw, yaw) < 1e-6


@pytest.mark.parametrize("t, xy", [(-5.0, (0.0, 0.0)), (30.0, (600.0, 0.0)),
                                   (40.0, (600.0, 0.0)), (49.9, (600.0, 0.0)),
                                   (120.0, (0.0, 0.0)), (500.0, (0.0, 0.0))])
def test_a_hovering_reference_holds_with_zero_velocity_and_the_last_yaw(plan, t, xy):
    sp = reference_setpoint(plan, t, last_yaw_rad=-2.5)
    assert sp.hold is True
    assert (sp.ve_mps, sp.vn_mps) == (0.0, 0.0)
    assert sp.yaw_rad == -2.5
    assert (sp.x_m, sp.y_m) == pytest.approx(xy, abs=1e-6)
    got = _wire(setpoint_message(mav, sp, FRAME, 50.0, FRAME_RELATIVE, 1, 1, 0))
    assert (got.vx, got.vy) == (0.0, 0.0) and got.yaw == pytest.approx(-2.5)


def test_yaw_of_is_clockwise_from_north_with_a_fallback_at_rest():
    assert yaw_of(1.0, 0.0, 9.0) == pytest.approx(math.pi / 2)
    assert yaw_of(0.0, 1.0, 9.0) == 0.0
    assert yaw_of(-1.0, 0.0, 9.0) == pytest.approx(-math.pi / 2)
    assert _angle(yaw_of(0.0, -1.0, 9.0), math.pi) < 1e-12
    assert yaw_of(1.0, 1.0, 9.0) == pytest.approx(math.pi / 4)
    assert yaw_of(0.0, 0.0, 9.0) == 9.0 and yaw_of(1e-9, -1e-9, -1.0) == -1.0


# ---------------------------------------------------------------------- the limits
def _sp(x: float = 100.0, y: float = 50.0, ve: float = 10.0, vn: float = 5.0,
        yaw: float = 1.1) -> Setpoint:
    return Setpoint(7.0, x, y, ve, vn, yaw)


def test_a_setpoint_within_the_limits_is_unchanged_and_the_reason_is_none():
    sp = _sp()
    out, why = limited(sp, (90.0, 40.0), (0.0, 0.0), LIMITS)
    assert out == sp and why is None
    out, why = limited(sp, None, (0.0, 0.0), LIMITS)           # UAV unknown: no lead limit
    assert out == sp and why is None


def test_limits_at_their_exact_values_change_nothing():
    # speed exactly max, exactly max_range from the GV, exactly max_lead from the UAV
    sp = _sp(x=600.0, y=800.0, ve=15.0, vn=20.0)
    out, why = limited(sp, (600.0 - 90.0, 800.0 - 120.0), (0.0, 0.0), LIMITS)
    assert out == sp and why is None


def test_the_speed_is_clipped_to_max_speed_keeping_its_direction():
    sp = _sp(ve=30.0, vn=-40.0)
    out, why = limited(sp, (100.0, 50.0), (0.0, 0.0), LIMITS)
    assert (out.ve_mps, out.vn_mps) == pytest.approx((15.0, -20.0))
    assert math.hypot(out.ve_mps, out.vn_mps) == pytest.approx(25.0)
    assert (out.x_m, out.y_m, out.yaw_rad, out.t_s, out.hold) == (100.0, 50.0, 1.1, 7.0, False)
    assert why is not None and "speed" in why and "25" in why


def test_a_target_beyond_range_holds_at_the_uav_when_it_is_within_range():
    sp = _sp(x=1500.0, y=0.0)
    out, why = limited(sp, (200.0, 300.0), (0.0, 0.0), LIMITS)
    assert (out.x_m, out.y_m, out.ve_mps, out.vn_mps, out.hold) == (200.0, 300.0, 0.0, 0.0, True)
    assert out.yaw_rad == 1.1 and out.t_s == 7.0
    assert why is not None and "range" in why
    # a UAV exactly at the range still counts as within it
    out, _ = limited(sp, (600.0, 800.0), (0.0, 0.0), LIMITS)
    assert (out.x_m, out.y_m, out.hold) == (600.0, 800.0, True)


@pytest.mark.parametrize("uav", [(0.0, 2000.0), None])
def test_a_target_beyond_range_holds_at_the_edge_when_the_uav_is_not_within_range(uav):
    gv = (100.0, -50.0)
    sp = _sp(x=100.0 + 1200.0, y=-50.0 + 900.0)              # 1500 m from the GV
    out, why = limited(sp, uav, gv, LIMITS)
    assert (out.x_m, out.y_m) == pytest.approx((100.0 + 800.0, -50.0 + 600.0))
    assert math.hypot(out.x_m - gv[0], out.y_m - gv[1]) == pytest.approx(1000.0)
    assert (out.ve_mps, out.vn_mps, out.hold, out.yaw_rad) == (0.0, 0.0, True, 1.1)
    assert why is not None and "edge" in why


def test_a_target_too_far_ahead_of_the_uav_is_led_in_to_max_lead():
    uav = (20.0, -10.0)
    sp = _sp(x=20.0 + 300.0, y=-10.0 + 400.0)                 # 500 m ahead
    out, why = limited(sp, uav, (0.0, 0.0), LIMITS)
    assert (out.x_m, out.y_m) == pytest.approx((20.0 + 90.0, -10.0 + 120.0))
    assert math.hypot(out.x_m - uav[0], out.y_m - uav[1]) == pytest.approx(150.0)
    # on the UAV–target line: the cross product of the two directions is zero
    assert (out.x_m - uav[0]) * 400.0 - (out.y_m - uav[1]) * 300.0 == pytest.approx(0.0, abs=1e-9)
    assert (out.ve_mps, out.vn_mps, out.hold, out.yaw_rad) == (10.0, 5.0, False, 1.1)
    assert why is not None and "led in" in why


def test_speed_and_lead_are_both_applied_and_both_named():
    out, why = limited(_sp(x=500.0, y=0.0, ve=0.0, vn=50.0), (0.0, 0.0), (0.0, 0.0), LIMITS)
    assert (out.x_m, out.y_m, out.ve_mps, out.vn_mps) == pytest.approx((150.0, 0.0, 0.0, 25.0))
    assert why is not None and len(why.split("; ")) == 2
    assert "speed" in why.split("; ")[0] and "led in" in why.split("; ")[1]


@pytest.mark.parametrize("field", ["x_m", "y_m", "ve_mps", "vn_mps", "yaw_rad"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_setpoint_holds_at_the_uav(field, bad):
    import dataclasses

    sp = dataclasses.replace(_sp(), **{field: bad})
    out, why = limited(sp, (12.0, 34.0), (0.0, 0.0), LIMITS)
    assert (out.x_m, out.y_m, out.ve_mps, out.vn_mps, out.hold) == (12.0, 34.0, 0.0, 0.0, True)
    assert math.isfinite(out.yaw_rad) and out.t_s == 7.0
    assert why is not None and "not finite" in why
    with pytest.raises(ParameterError):
        limited(sp, None, (0.0, 0.0), LIMITS)


@pytest.mark.parametrize("field", ["max_speed_mps", "max_range_m", "max_lead_m"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_setpoint_limits_reject_non_positive_values(field, bad):
    kw = {"max_speed_mps": 20.0, "max_range_m": 1000.0, "max_lead_m": 100.0, field: bad}
    with pytest.raises(ParameterError, match=field):
        SetpointLimits(**kw)
