"""The GV feed: one system, plausible positions, time going forward, GPS quality, rate-limited
reports, local metres — driven with pymavlink messages packed and decoded as on the wire."""

from __future__ import annotations

from typing import Any

import numpy as np
import pymap3d
import pytest
from pymavlink.dialects.v20 import common as mav

from aheadcover.io.frame import LocalFrame
from aheadcover.live.mavlink.gvfeed import REBOOT_CONFIRM, REBOOT_MS, REPORT_EVERY_S, GVFeed

LAT0, LON0, ALT0 = 47.3977419, 8.5455938, 488.0
FRAME = LocalFrame(LAT0, LON0, ALT0)
ROUTE = np.array([[0.0, 0.0], [300.0, 0.0], [600.0, 0.0]])


def _wire(msg: Any, system: int, component: int = 1) -> Any:
    """``msg`` as received: packed by ``system`` and decoded by another parser."""
    buf = msg.pack(mav.MAVLink(None, srcSystem=system, srcComponent=component))
    (got,) = mav.MAVLink(None).parse_buffer(bytes(buf))
    assert got.get_srcSystem() == system
    return got


def _ll(x: float, y: float) -> tuple[int, int]:
    """MAVLink lat/lon ints of local (x east, y north) [m] on the origin's height (pymap3d)."""
    lat, lon, _ = pymap3d.enu2geodetic(x, y, -(x * x + y * y) / (2 * 6.371e6), LAT0, LON0, ALT0)
    return round(float(lat) * 1e7), round(float(lon) * 1e7)


def gpi(lat_i: int, lon_i: int, boot_ms: int, system: int = 1) -> Any:
    return _wire(mav.MAVLink_global_position_int_message(boot_ms, lat_i, lon_i, 500000, 12000,
                                                         0, 0, 0, 0), system)


def at(x: float, y: float, boot_ms: int, system: int = 1) -> Any:
    return gpi(*_ll(x, y), boot_ms, system)


def gps(fix_type: int, system: int = 1) -> Any:
    lat_i, lon_i = _ll(0.0, 0.0)
    return _wire(mav.MAVLink_gps_raw_int_message(1, fix_type, lat_i, lon_i, 488000, 90, 110,
                                                 500, 4500, 10), system)


def kinds(feed: GVFeed) -> list[str]:
    return [e.kind for e in feed.events]


def test_a_fix_is_in_local_metres_of_its_position():
    feed = GVFeed(FRAME, ROUTE)
    for k, (x, y) in enumerate([(0.0, 0.0), (123.456, -7.89), (599.0, 40.0), (-80.0, 2500.0)]):
        lat_i, lon_i = _ll(x, y)
        fix = feed.on_message(gpi(lat_i, lon_i, 1000 + 100 * k), t_s=10.0 + k)
        assert fix is not None
        lat, lon = lat_i * 1e-7, lon_i * 1e-7
        e, n, _ = pymap3d.geodetic2enu(lat, lon, ALT0, LAT0, LON0, ALT0)
        assert (fix.x_m, fix.y_m) == pytest.approx((float(e), float(n)), abs=1e-3)
        xy = FRAME.lonlat_to_xy(np.array([[lon, lat]]))[0]
        assert (fix.x_m, fix.y_m) == pytest.approx((xy[0], xy[1]), abs=1e-3)
        assert (fix.x_m, fix.y_m) == pytest.approx((x, y), abs=0.02)  # the int rounding
        assert (fix.lat_deg, fix.lon_deg) == pytest.approx((lat, lon), abs=1e-12)
        assert (fix.t_s, fix.boot_ms) == (10.0 + k, 1000 + 100 * k)
        assert feed.last == fix
    assert feed.accepted == 4 and feed.dropped == {}
    assert kinds(feed) == ["gv-link"]


def test_other_messages_are_ignored_without_locking_a_system():
    feed = GVFeed(FRAME, ROUTE)
    hb = _wire(mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), 9)
    assert feed.on_message(hb, 0.0) is None
    assert feed.system_id is None and feed.events == []
    assert feed.on_message(at(10, 0, 100, system=4), 1.0) is not None
    assert feed.system_id == 4


def test_the_first_system_with_a_position_is_the_gv_and_others_are_named_once():
    feed = GVFeed(FRAME, ROUTE)
    assert feed.on_message(at(0, 0, 100, system=7), 0.0) is not None
    assert feed.system_id == 7
    for k in range(5):
        assert feed.on_message(at(50, 0, 200 + k, system=8), 1.0 + k) is None
        assert feed.on_message(gps(0, system=9), 1.5 + k) is None
    assert feed.on_message(at(60, 0, 300, system=8), 20.0) is None
    assert feed.fix_type is None                 # system 9's GPS is not the GV's
    assert feed.last is not None and feed.last.boot_ms == 100
    fix = feed.on_message(at(10, 0, 400, system=7), 21.0)
    assert fix is not None and fix.boot_ms == 400
    foreign = [e for e in feed.events if e.kind == "foreign-system"]
    assert len(foreign) == 2
    assert "system 8" in foreign[0].message and "system 7" in foreign[0].message
    assert "system 9" in foreign[1].message
    assert kinds(feed).count("gv-link") == 1
    assert feed.accepted == 2 and feed.dropped == {}


def test_a_given_system_id_is_kept_from_the_start():
    feed = GVFeed(FRAME, ROUTE, system_id=5)
    assert feed.on_message(at(0, 0, 100, system=1), 0.0) is None
    assert feed.on_message(at(0, 0, 100, system=5), 0.5) is not None
    assert kinds(feed) == ["foreign-system"]


def test_the_gvs_own_gps_raw_int_before_its_first_position_is_not_foreign():
    feed = GVFeed(FRAME, ROUTE)
    feed.on_message(gps(3, system=1), 0.0)       # PX4 streams both: either may come first
    assert feed.on_message(at(0, 0, 100, system=1), 0.1) is not None
    assert "foreign-system" not in kinds(feed), [e.message for e in feed.events]


@pytest.mark.parametrize("lat_i, lon_i", [
    (0, 0), (900_000_001, 85455938), (-900_000_001, 85455938), (473977419, 1_800_000_001),
    (473977419, -1_800_000_001), (2_147_483_647, -2_147_483_648)])
def test_a_position_that_is_not_one_is_rejected(lat_i, lon_i):
    feed = GVFeed(FRAME, ROUTE)
    assert feed.on_message(gpi(lat_i, lon_i, 100), 3.0) is None
    assert feed.accepted == 0 and feed.last is None
    assert feed.dropped == {"fix-rejected": 1}
    (ev,) = [e for e in feed.events if e.kind == "fix-rejected"]
    assert "is not a position" in ev.message and ev.t_s == 3.0


def test_a_fix_1000_km_away_is_rejected():
    feed = GVFeed(FRAME, ROUTE)
    lat, lon, _ = pymap3d.enu2geodetic(0.0, 1_000_000.0, 0.0, LAT0, LON0, ALT0)
    assert feed.on_message(gpi(round(float(lat) * 1e7), round(float(lon) * 1e7), 100), 0.0) is None
    assert feed.dropped == {"fix-rejected": 1} and feed.accepted == 0
    assert "km from the route" in feed.events[-1].message


@pytest.mark.parametrize("max_distance_m, accepted", [(50_000.0, True), (20_000.0, False),
                                                      (30_500.0, True), (29_500.0, False)])
def test_a_fix_30_km_off_the_route_against_max_distance(max_distance_m, accepted):
    feed = GVFeed(FRAME, ROUTE, max_distance_m=max_distance_m)
    fix = feed.on_message(at(300.0, 30_000.0, 100), 0.0)
    assert (fix is not None) == accepted
    if accepted:
        assert fix.y_m == pytest.approx(30_000.0, abs=0.05)
    else:
        assert feed.dropped == {"fix-rejected": 1}
    # the distance is from the route's extent: 30 km east of its end is as far
    feed2 = GVFeed(FRAME, ROUTE, max_distance_m=max_distance_m)
    assert (feed2.on_message(at(30_600.0, 0.0, 100), 0.0) is not None) == accepted


def test_repeated_and_older_boot_times_are_stale():
    feed = GVFeed(FRAME, ROUTE)
    assert feed.on_message(at(0, 0, 10_000), 0.0) is not None
    assert feed.on_message(at(5, 0, 10_000), 1.0) is None                      # repeat
    assert feed.on_message(at(5, 0, 9_000), 2.0) is None                       # reordered
    assert feed.on_message(at(5, 0, 10_000 - REBOOT_MS), 3.0) is None          # edge: stale
    assert feed.dropped == {"fix-stale": 3}
    assert feed.last.boot_ms == 10_000 and feed.accepted == 1
    assert "gv-reboot" not in kinds(feed)
    assert feed.on_message(at(6, 0, 10_001), 4.0) is not None                  # the clock goes on


def test_a_restart_is_taken_after_reboot_confirm_positions_on_the_new_clock():
    feed = GVFeed(FRAME, ROUTE)
    assert feed.on_message(at(0, 0, 600_000), 0.0) is not None        # up for 10 min
    new = [2_000 + 200 * k for k in range(REBOOT_CONFIRM + 2)]         # rebooted: 2 s, 2.2 s…
    got = [feed.on_message(at(10 + k, 0, b), 1.0 + k) for k, b in enumerate(new)]
    # the first REBOOT_CONFIRM - 1 on the new clock are dropped, then it is taken
    assert [g is not None for g in got] == [False] * (REBOOT_CONFIRM - 1) + [True] * 3
    fix = got[REBOOT_CONFIRM - 1]
    assert fix.boot_ms == new[REBOOT_CONFIRM - 1] and fix.t_s == float(REBOOT_CONFIRM)
    assert fix.x_m == pytest.approx(10.0 + REBOOT_CONFIRM - 1, abs=0.02)
    (reboot,) = [e for e in feed.events if e.kind == "gv-reboot"]
    assert reboot.t_s == float(REBOOT_CONFIRM)
    assert str(new[REBOOT_CONFIRM - 1]) in reboot.message and "600000" in reboot.message
    assert feed.dropped == {"fix-stale": REBOOT_CONFIRM - 1}
    assert feed.last.boot_ms == new[-1] and feed.accepted == 4
    # and from then on the new clock is the clock: a repeat of it is stale
    assert feed.on_message(at(1, 0, new[-1]), 20.0) is None


def test_a_new_clock_that_goes_on_into_the_last_reboot_ms_confirms_the_restart():
    feed = GVFeed(FRAME, ROUTE)
    assert feed.on_message(at(0, 0, 10_000), 0.0) is not None
    # a jump back by REBOOT_MS + 1, then the new clock goes on at 1 Hz
    new = [10_000 - REBOOT_MS - 1 + 1000 * k for k in range(REBOOT_CONFIRM + 1)]
    got = [feed.on_message(at(10 + k, 0, b), 1.0 + k) for k, b in enumerate(new)]
    assert "gv-reboot" in kinds(feed)
    assert got[REBOOT_CONFIRM - 1] is not None and got[REBOOT_CONFIRM] is not None


def test_a_lone_old_datagram_or_an_old_clock_between_is_no_reboot():
    feed = GVFeed(FRAME, ROUTE)
    assert feed.on_message(at(0, 0, 50_000), 0.0) is not None
    boot = 50_001
    for k in range(3 * REBOOT_CONFIRM):
        # a replayed datagram from long ago, each time followed by the running clock
        assert feed.on_message(at(1, 0, 1_000 + 100 * k), 1.0 + k) is None
        assert feed.on_message(at(2, 0, boot), 1.5 + k) is not None
        boot += 1
    assert "gv-reboot" not in kinds(feed)
    # a new clock that does not advance does not confirm a restart either
    for k in range(3 * REBOOT_CONFIRM):
        assert feed.on_message(at(3, 0, 500), 20.0 + k) is None
    assert "gv-reboot" not in kinds(feed)
    assert feed.dropped == {"fix-stale": 6 * REBOOT_CONFIRM}


def test_without_a_3d_fix_positions_are_ignored_until_it_is_back():
    feed = GVFeed(FRAME, ROUTE)
    assert feed.on_message(at(0, 0, 100), 0.0) is not None
    assert feed.on_message(gps(3), 0.5) is None and feed.fix_type == 3
    assert kinds(feed) == ["gv-link"]                       # a good fix is nothing to report
    feed.on_message(gps(2), 1.0)
    assert feed.fix_type == 2
    for k in range(4):
        assert feed.on_message(at(10 + k, 0, 200 + k), 1.1 + k * 0.1) is None
        feed.on_message(gps(k % 3), 1.15 + k * 0.1)         # 0, 1, 2: still no 3D fix
    assert kinds(feed).count("gps-poor") == 1
    assert "fix_type 2" in next(e for e in feed.events if e.kind == "gps-poor").message
    assert feed.dropped == {"fix-dropped": 4} and feed.accepted == 1
    feed.on_message(gps(3), 2.0)
    assert kinds(feed).count("gps-ok") == 1
    fix = feed.on_message(at(20, 0, 300), 2.1)
    assert fix is not None and fix.x_m == pytest.approx(20.0, abs=0.02)
    feed.on_message(gps(6), 2.2)                            # RTK fixed: still good, no report
    assert feed.on_message(at(21, 0, 301), 2.3) is not None
    order = [k for k in kinds(feed) if k in ("gps-poor", "gps-ok", "fix-dropped")]
    assert order == ["gps-poor", "fix-dropped", "gps-ok"]


def test_a_first_gps_raw_int_without_a_fix_is_reported():
    feed = GVFeed(FRAME, ROUTE, system_id=1)
    feed.on_message(gps(0), 0.0)
    assert kinds(feed) == ["gps-poor"]
    assert feed.on_message(at(0, 0, 100), 0.5) is None


@pytest.mark.parametrize("kind", ["fix-rejected", "fix-stale", "fix-dropped"])
def test_a_flood_of_dropped_messages_gives_one_report_per_kind_and_counts_them_all(kind):
    feed = GVFeed(FRAME, ROUTE)
    assert feed.on_message(at(0, 0, 50_000), 0.0) is not None
    if kind == "fix-rejected":
        bad = gpi(0, 0, 60_000)
    elif kind == "fix-stale":
        bad = at(1, 0, 50_000)
    else:
        feed.on_message(gps(1), 0.0)
        bad = at(1, 0, 60_000)
    n_before = len(feed.events)
    for t in np.linspace(0.0, 1.0, 10_000):
        assert feed.on_message(bad, float(t)) is None
    new = feed.events[n_before:]
    assert [e.kind for e in new] == [kind]
    assert new[0].t_s == 0.0
    assert feed.dropped == {kind: 10_000}
    # reported again once REPORT_EVERY_S has passed, with the count so far
    feed.on_message(bad, REPORT_EVERY_S - 1e-6)
    assert len(feed.events) == n_before + 1
    feed.on_message(bad, REPORT_EVERY_S)
    assert [e.kind for e in feed.events[n_before:]] == [kind, kind]
    assert "(10002 so far)" in feed.events[-1].message
    assert feed.dropped == {kind: 10_002} and feed.accepted == 1


def test_reports_of_different_kinds_are_limited_separately():
    feed = GVFeed(FRAME, ROUTE)
    feed.on_message(at(0, 0, 5_000), 0.0)
    for t in (0.1, 0.2):
        feed.on_message(gpi(0, 0, 6_000), t)
        feed.on_message(at(0, 0, 5_000), t)
    assert kinds(feed) == ["gv-link", "fix-rejected", "fix-stale"]
    assert feed.dropped == {"fix-rejected": 2, "fix-stale": 2}


def test_the_gvs_heartbeats_are_kept_apart_from_other_systems() -> None:
    from aheadcover.live.mavlink.endpoint import mavlink2
    from aheadcover.live.mavlink.gvfeed import GVFeed

    with mavlink2() as mavutil:
        m = mavutil.mavlink

        def packed(msg: object, sysid: int) -> object:
            link = m.MAVLink(None, srcSystem=sysid, srcComponent=1)
            return link.decode(bytearray(msg.pack(link)))  # type: ignore[attr-defined]

        pos = m.MAVLink_global_position_int_message(1000, 473977419, 85455938, 0, 0, 0, 0, 0, 0)
        hb = m.MAVLink_heartbeat_message(10, 12, 0, 0, 4, 3)
    feed = GVFeed(LocalFrame(47.3977419, 8.5455938, 488.0), [[0.0, 0.0], [100.0, 0.0]])
    feed.on_message(packed(hb, 1), 0.5)  # before the GV is known: not taken
    assert feed.last_heartbeat_s is None
    assert feed.on_message(packed(pos, 1), 1.0) is not None
    feed.on_message(packed(hb, 9), 2.0)  # another system's
    assert feed.last_heartbeat_s is None
    feed.on_message(packed(hb, 1), 3.0)
    assert feed.last_heartbeat_s == 3.0
