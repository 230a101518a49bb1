"""The UAV's commands (issue 20): the setpoint stream's targets and the rolling mission's items."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest

from aheadcover.geometry.path import ArcPath
from aheadcover.live.mavlink.commands import (
    JOIN_M,
    MissionCommander,
    SetpointStreamer,
    Snapshot,
    TakeControl,
    waypoint_items,
)
from aheadcover.live.mavlink.endpoint import Endpoint
from aheadcover.live.mavlink.setpoints import FRAME_AMSL, FRAME_RELATIVE, SetpointLimits
from aheadcover.plans.plan import Plan
from live.mavlink.test_link_e2e import ZURICH
from live.mavlink.test_take_control import _drive
from live.mavlink.vehicle import FakeVehicle, free_udp_port, wait_until

LIMITS = SetpointLimits(max_speed_mps=25.0, max_range_m=1500.0, max_lead_m=150.0)


def _plan() -> Plan:
    """Two lines flown at 20 m/s from t = 10 s: (0,0)→(200,0), a wait, then (200,0)→(200,200)."""
    segs = [ArcPath.line((0.0, 0.0), (200.0, 0.0)), ArcPath.line((200.0, 0.0), (200.0, 200.0))]
    return Plan.from_segments(segs, ["traversal", "transit"], 20.0, [10.0, 25.0])


class _Null:
    mav = None

    def send(self, _msg: Any) -> bool:
        return True


def _streamer() -> SetpointStreamer:
    return SetpointStreamer(_Null(), ZURICH, 100.0, FRAME_RELATIVE, 10.0, LIMITS, 20.0,  # type: ignore[arg-type]
                            lambda: 0.0, brake_mps2=4.0)


def _snap(plan: Plan | None, uav: tuple[float, float] | None, *, lag: float = 0.0,
          hold: bool = False, v: tuple[float, float] = (0.0, 0.0),
          gv: tuple[float, float] = (0.0, -50.0)) -> Snapshot:
    return Snapshot(0.0, plan, lag, hold, gv, uav, True, 2, v)


def test_before_the_plan_and_on_a_hold_the_uav_hovers_where_it_stops_braking() -> None:
    s = _streamer()
    sp = s.target(_snap(None, (10.0, 5.0), v=(8.0, 0.0)), 0.0)
    assert sp is not None and sp.hold
    assert (sp.x_m, sp.y_m) == pytest.approx((10.0 + 8.0 ** 2 / (2 * 4.0), 5.0))
    again = s.target(_snap(None, (30.0, 5.0), v=(0.0, 0.0)), 1.0)  # the same hold point
    assert again is not None and (again.x_m, again.y_m) == (sp.x_m, sp.y_m)


def test_the_uav_joins_the_plan_at_its_start_then_follows_it() -> None:
    s, plan = _streamer(), _plan()
    far = s.target(_snap(plan, (0.0, -100.0)), 12.0)
    assert far is not None and far.hold and (far.x_m, far.y_m) == pytest.approx((0.0, 0.0))
    near = s.target(_snap(plan, (0.0, -JOIN_M / 2)), 12.0)
    assert near is not None and not near.hold
    assert (near.x_m, near.y_m) == pytest.approx((40.0, 0.0))  # on schedule: 2 s × 20 m/s
    assert (near.ve_mps, near.vn_mps) == pytest.approx((20.0, 0.0))


def test_a_late_uav_is_led_along_the_path_at_the_catch_up_speed() -> None:
    s, plan = _streamer(), _plan()
    s.track.joined = True
    sp = s.target(_snap(plan, (20.0, 0.0), lag=4.0), 15.0)  # on schedule at 11 s: 20 m
    assert sp is not None
    assert (sp.x_m, sp.y_m) == pytest.approx((40.0, 0.0))  # a carrot 1 s ahead of its place
    assert math.hypot(sp.ve_mps, sp.vn_mps) == pytest.approx(LIMITS.max_speed_mps)


def test_the_first_leg_obeys_the_limits_too() -> None:
    s, plan = _streamer(), _plan()
    sp = s.target(_snap(plan, (0.0, -900.0)), 12.0)  # the plan's start is 900 m away
    assert sp is not None and math.hypot(sp.x_m - 0.0, sp.y_m + 900.0) == pytest.approx(150.0)
    assert s.track.limited == 1


class _Session:
    """What waypoint_items reads of a session."""

    def __init__(self, plan: Plan) -> None:
        self._plan = plan
        self.uav_lag_s = 0.0
        self.flown = [type("F", (), {"start_s": 10.0})()]

    def commands(self, t_s: float, horizon_s: float = 30.0, spacing_m: float = 20.0) -> Any:
        from aheadcover.live.session import plan_waypoints

        return plan_waypoints(self._plan, t_s, horizon_s, spacing_m)


def test_mission_items_follow_the_altitude_frame_and_the_schedule() -> None:
    items = waypoint_items(_Session(_plan()), 10.0, 30.0, ZURICH, 80.0, FRAME_AMSL)  # type: ignore[arg-type]
    nav = [it for it in items if it.kind in ("waypoint", "wait")]
    assert {it.frame for it in nav} == {FRAME_AMSL} and {it.alt_m for it in nav} == {80.0}
    assert items[0].kind == "speed" and items[0].params[1] == 20.0
    waits = [it for it in nav if it.kind == "wait"]
    assert len(waits) == 1 and waits[0].hold_s == pytest.approx(5.0)  # 20 s → 25 s at (200, 0)
    xy = ZURICH.lonlat_to_xy(np.array([[it.lon_deg, it.lat_deg] for it in nav]))
    assert np.allclose(xy[-1], (200.0, 200.0), atol=0.01)


@pytest.mark.parametrize("ardupilot", [False, True])
def test_a_mission_arrives_whole_and_starts_at_its_first_item(ardupilot: bool) -> None:
    """On ArduPilot item 0 is the home slot: a placeholder goes there and the mission starts at 1."""
    port = free_udp_port()
    with FakeVehicle(port, 2) as v:
        ep = Endpoint(f"udpin:127.0.0.1:{port}", "UAV")
        try:
            mc = MissionCommander(ep, ZURICH, 60.0, 30.0, FRAME_RELATIVE)
            mc.home_slot = ardupilot
            session = _Session(_plan())
            session.flown = [type("F", (), {"start_s": 10.0})()] * 3
            end = time.monotonic() + 5.0
            while time.monotonic() < end and not (mc.upload and mc.upload.done):
                v.publish_position(47.3977419, 8.5455938, 60.0)
                ep.heartbeat()
                for m in ep.poll():
                    if m.get_srcSystem() == 2:
                        mc.on_message(m)
                assert mc.step(session, 10.0, False, (0.0, 0.0), 2) is None  # type: ignore[arg-type]
                time.sleep(0.01)
            assert mc.upload is not None and mc.upload.done, mc.upload and mc.upload.error
            assert wait_until(lambda: v.missions and v.current_items, 2.0)
            sent = waypoint_items(session, 10.0, 30.0, ZURICH, 60.0)  # type: ignore[arg-type]
            got = v.missions[-1]
            assert len(got) == len(sent) + ardupilot
            assert [g["command"] for g in got[ardupilot:]] == [it.command for it in sent]
            assert wait_until(lambda: v.current_items[-1] == int(ardupilot), 2.0)
        finally:
            ep.close()


def test_take_control_leaves_the_uav_in_its_hold_mode(px4_like: Any) -> None:
    from mavsdk.plugins.action_server.action_server import FlightMode

    ep, got, tele = px4_like
    tc = TakeControl(ep, 2, "px4", "setpoints", "multirotor", time.monotonic(), after_s=0.2)
    _drive(ep, tele, tc, 8.0)
    assert tc.state == "done"
    tc.release()
    assert wait_until(lambda: got[-1] == ("mode", FlightMode.HOLD), 3.0), got
