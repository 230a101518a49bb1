"""The live link when links fail or lie (issue 20): GV gone and back, UAV endpoint restarted,
duplicated, reordered, foreign and hostile messages, a flood, a mission upload never acked.

All on loopback against MAVSDK; every case ends by itself (``max_duration_s``) in well under
60 s of wall time.
"""

from __future__ import annotations

import socket
import threading
import time
from typing import Any

import numpy as np
import pytest

from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import Route
from aheadcover.live.mavlink.endpoint import mavlink2
from aheadcover.live.mavlink.runner import LiveLink
from live.mavlink.sim import Clock, GVSim, UAVSim
from live.mavlink.test_link_e2e import ZURICH, run_link
from live.mavlink.vehicle import FakeVehicle

STRAIGHT = Route(ArcPath.from_pieces([ArcPath.line((0.0, 0.0), (600.0, 0.0))]))


def _setpoints_between(uav: UAVSim, clock: Clock, t0: float, t1: float) -> list[dict[str, Any]]:
    sps = uav.vehicle.setpoints if uav.vehicle is not None else []
    return [sp for sp in sps if t0 <= clock.of(sp["rx_monotonic_s"]) <= t1]


def test_gv_lost_for_12_s_the_uav_holds_then_flies_on() -> None:
    marks: dict[str, float] = {}

    def during(link: LiveLink, gv: GVSim, uav: UAVSim, clock: Clock) -> None:
        t = clock.now()
        if "pause" not in marks and t >= 60.0:
            marks["pause"] = t
            gv.pause(12.0, restart=True)  # the publisher stops, then comes back rebooted
        if "pause" in marks and "speeds" not in marks and t >= marks["pause"] + 11.5:
            marks["speeds"] = t
            t_hold = link.state.last_gv_s + link.options.gv_timeout_s
            sps = _setpoints_between(uav, clock, t_hold + 0.5, t)
            # the model brakes from ~50 m/s to a fifth in 2 s and settles (its position loop's
            # time constant is 2 s): stationary 6 s later
            near = uav.trajectory(t0=t_hold + 2.0)
            marks["speed_2s"] = float(near.speed_mps[0]) if len(near) else 0.0
            traj = uav.trajectory(t0=t_hold + 6.0)
            marks["max_speed"] = float(np.max(traj.speed_mps)) if len(traj) else 0.0
            if sps and len(traj):
                la, lo = sps[-1]["lat_int"] * 1e-7, sps[-1]["lon_int"] * 1e-7
                hx, hy = ZURICH.lonlat_to_xy(np.array([[lo, la]]))[0]
                marks["off_hold_m"] = float(np.max(np.hypot(traj.x_m - hx, traj.y_m - hy)))
            marks["moving_setpoints"] = sum(np.hypot(sp["vx"], sp["vy"]) > 0 for sp in sps)
            marks["hold_setpoints"] = len(sps)
            marks["hold_points"] = len({(sp["lat_int"], sp["lon_int"]) for sp in sps})

    run = run_link(STRAIGHT, during=during, max_duration_s=400.0)
    assert run.reason == "finished", run.reason
    lost, back = run.events("gv-lost"), run.events("gv-back")
    assert len(lost) == 1 and len(back) == 1 and run.events("gv-reboot")
    # the restarted publisher heartbeats from the start but sends no position until its pause
    # ends: the operator is told the GV is on the link and its positions stopped — at the loss,
    # or (when the new instance took longer than the timeout to start, as on a loaded machine)
    # once, as soon as its heartbeats arrive
    hb = run.events("gv-heartbeat")
    if "heartbeats still arrive" in lost[0]["message"]:
        assert not hb
    else:
        assert "nothing is heard" in lost[0]["message"] and len(hb) == 1
        assert lost[0]["t_s"] < hb[0]["t_s"] < back[0]["t_s"]
    # the hold began within the timeout of the last position (plus a loop step)
    assert lost[0]["t_s"] - marks["pause"] <= run.link.options.gv_timeout_s + 1.5
    # holding within 2 s of the timeout: only hover setpoints, at one point; then the UAV is
    # still there
    assert marks["hold_setpoints"] > 5 and marks["moving_setpoints"] == 0
    assert marks["hold_points"] == 1
    assert marks["speed_2s"] < 0.25 * run.link.session.uav_speed_mps
    assert marks["max_speed"] < 1.0 and marks["off_hold_m"] < 5.0
    assert back[0]["t_s"] >= marks["pause"] + 12.0
    # the GV drove on unseen for 12 s; still, next to nothing is lost beyond what the same UAV
    # model loses flying the plan directly
    cov, model = run.coverage(), run.model_coverage()
    assert cov >= model - 0.015, (cov, model)


def test_uav_endpoint_restarted_mid_run() -> None:
    marks: dict[str, float] = {}

    def during(link: LiveLink, gv: GVSim, uav: UAVSim, clock: Clock) -> None:
        t = clock.now()
        if "restart" not in marks and t >= 70.0:
            marks["restart"] = t
            marks["sent"] = link.setpoints_sent
            uav.restart(8.0)  # a new MAVSDK instance, silent for 8 s of link time
        if "restart" in marks and "lost" not in marks and link.state.uav_lost:
            marks["lost"] = t
            marks["sent_at_loss"] = link.setpoints_sent
        if "lost" in marks and "back" not in marks and not link.state.uav_lost:
            marks["back"] = t
            marks["sent_at_back"] = link.setpoints_sent

    run = run_link(STRAIGHT, during=during, max_duration_s=400.0)
    assert run.reason == "finished", run.reason
    assert run.events("uav-lost") and run.events("uav-back")
    # nothing was sent while the UAV was not heard (one in flight at most)
    assert marks["sent_at_back"] - marks["sent_at_loss"] <= 1
    assert marks["back"] >= marks["restart"] + 8.0
    assert run.link.setpoints_sent > marks["sent_at_back"]  # and it resumed


def _inject(port: int, messages: list[bytes], stop: threading.Event, period_s: float) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        while not stop.is_set():
            for m in messages:
                s.sendto(m, ("127.0.0.1", port))
            stop.wait(period_s)


def _position_bytes(system_id: int, boot_ms: int, lat_deg: float, lon_deg: float) -> bytes:
    with mavlink2() as mavutil:
        mav = mavutil.mavlink.MAVLink(None, srcSystem=system_id, srcComponent=1)
        msg = mavutil.mavlink.MAVLink_global_position_int_message(
            boot_ms, round(lat_deg * 1e7), round(lon_deg * 1e7), 500_000, 100_000, 0, 0, 0, 0)
        return bytes(msg.pack(mav))


def test_foreign_stale_hostile_and_flooded_gv_messages() -> None:
    """Wrong system, positions that are not positions, a GV 1000 km away, duplicates, reordered
    datagrams and a flood of 10⁴ messages/s for 2 s: no crash, bounded work, a clear message,
    sane commands, and the run still covers the corridor."""
    lat, lon = ZURICH.xy_to_latlon(np.array([[300.0, 250.0]]))  # 250 m off the route
    marks: dict[str, Any] = {}
    stop = threading.Event()

    def during(link: LiveLink, gv: GVSim, uav: UAVSim, clock: Clock) -> None:
        t = clock.now()
        feed = link.gv.feed  # type: ignore[attr-defined]
        port = gv.port
        if "hostile" not in marks and t >= 40.0 and feed.last is not None:
            b = feed.last.boot_ms
            msgs = [_position_bytes(42, b + 100, float(lat[0]), float(lon[0])),   # foreign
                    _position_bytes(1, b, float(lat[0]), float(lon[0])),          # duplicate time
                    _position_bytes(1, b - 1500, float(lat[0]), float(lon[0])),   # reordered
                    _position_bytes(1, max(0, b - 3500), float(lat[0]), float(lon[0])),  # replayed
                    _position_bytes(1, b + 10**6, 91.5, 8.5),                      # not a position
                    _position_bytes(1, b + 10**6, 0.0, 0.0),                       # no fix
                    _position_bytes(1, b + 10**6, 47.4, 22.0)]                     # ~1000 km east
            marks["hostile"] = t
            threading.Thread(target=_inject, args=(port, msgs, stop, 0.05), daemon=True).start()
        if "flood" not in marks and t >= 90.0 and feed.last is not None:
            marks["flood"] = t
            stale = _position_bytes(1, max(0, feed.last.boot_ms - 2000), float(lat[0]),
                                    float(lon[0]))
            junk = bytes(range(256))

            def flood() -> None:
                with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                    end = time.monotonic() + 2.0
                    n = 0
                    while time.monotonic() < end:
                        s.sendto(stale if n % 2 else junk, ("127.0.0.1", port))
                        n += 1
                        if n % 100 == 0:
                            time.sleep(max(0.0, n / 1e4 - (2.0 - (end - time.monotonic()))))
                    marks["flood_n"] = n
            threading.Thread(target=flood, daemon=True).start()

    try:
        run = run_link(STRAIGHT, during=during, max_duration_s=400.0)
    finally:
        stop.set()
    assert run.reason == "finished", run.reason
    feed = run.link.gv.feed  # type: ignore[attr-defined]
    dropped = feed.dropped
    assert dropped.get("fix-stale", 0) > 50 and dropped.get("fix-rejected", 0) > 50
    assert len(run.events("foreign-system")) == 1  # told once, not per message
    assert not run.events("off-route")  # no injected position got through
    assert marks.get("flood_n", 0) >= 15_000
    # reports are rate-limited: a few lines, not one per message
    assert len(run.link.events) < 60
    assert len(run.link.state.gv_fixes) <= len(run.gv.published) + 1
    sps = run.uav.vehicle.setpoints if run.uav.vehicle else []
    v = np.hypot([sp["vx"] for sp in sps], [sp["vy"] for sp in sps])
    assert v.max() <= run.link.limits.max_speed_mps + 1e-3
    cov, model = run.coverage(), run.model_coverage()
    assert cov >= model - 0.01, (cov, model)


def test_a_mission_upload_never_acked_fails_clearly() -> None:
    """A UAV that never answers the mission protocol: retries, then a clear one-line failure."""
    from aheadcover.live.mavlink.endpoint import Endpoint
    from aheadcover.live.mavlink.gvfeed import GVFeed
    from aheadcover.live.mavlink.runner import LinkOptions, MavlinkGV
    from aheadcover.live.profiles import parse_profile
    from aheadcover.live.session import LiveOptions, LiveSession
    from aheadcover.plans.conformal import ConformalPlanner
    from live.mavlink.test_link_e2e import Corridor, with_lead_in
    from live.mavlink.vehicle import free_udp_port

    gv_route = with_lead_in(STRAIGHT)
    corridor = Corridor(STRAIGHT, 400.0, 5.0, 100.0, d_map_m=100.0)
    clock = Clock(10.0)
    gp, up = free_udp_port(), free_udp_port()
    gv = GVSim(gp, gv_route, parse_profile("constant", 5.0, gv_route.length_m, start_delay_s=20.0),
               ZURICH, clock)
    deaf = FakeVehicle(up, 2, mission_server=False)  # hears nothing of the mission protocol
    pub_stop = threading.Event()

    def publish() -> None:
        la, lo = ZURICH.xy_to_latlon(np.array([[-100.0, 0.0]]))
        while not pub_stop.is_set():
            deaf.publish_position(float(la[0]), float(lo[0]), 100.0)
            pub_stop.wait(0.05)

    threading.Thread(target=publish, daemon=True).start()
    gv.start()
    gv_ep, uav_ep = Endpoint(f"udpin:127.0.0.1:{gp}", "GV"), Endpoint(f"udpin:127.0.0.1:{up}", "UAV")
    reports: list[dict[str, Any]] = []
    link = LiveLink(LiveSession(corridor, ConformalPlanner(), 48.0, LiveOptions(), gv_route=gv_route),
                    ZURICH, MavlinkGV(gv_ep, GVFeed(ZURICH, gv_route.sample(20.0))), uav_ep,
                    LinkOptions(command="mission", clock_rate=10.0, max_duration_s=300.0,
                                uav_system_id=2), reports.append, start_monotonic_s=clock.t0)
    t0 = time.monotonic()
    try:
        reason = link.run()
    finally:
        pub_stop.set()
        gv.close()
        deaf.close()
        gv_ep.close()
        uav_ep.close()
    assert reason == "upload-failed"
    fails = [r for r in reports if r.get("event") == "upload-failed"]
    assert fails and "system 2" in fails[0]["message"] and "\n" not in fails[0]["message"]
    assert "retries" in fails[0]["message"]
    assert time.monotonic() - t0 < 30.0


@pytest.mark.parametrize("bad", ["udpin:127.0.0.1", "tcp:host:99999", "ftp://x"])
def test_bad_connection_strings_are_refused_before_anything_opens(bad: str) -> None:
    from aheadcover.errors import ParameterError
    from aheadcover.live.mavlink.endpoint import Endpoint

    with pytest.raises(ParameterError, match=r"MAVLink connection|port"):
        Endpoint(bad, "UAV link")


def test_an_unexpected_error_mid_run_still_leaves_the_uav_holding(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Not only Ctrl-C: any exception in the loop (here a socket error at t = 60 s) ends the run
    with the final hold — hover setpoints at one point, the UAV braking — and is raised again."""
    sims: list[UAVSim] = []
    links: list[LiveLink] = []
    marks: dict[str, float] = {}

    class Recorded(UAVSim):
        def __init__(self, *a: Any, **kw: Any) -> None:
            super().__init__(*a, **kw)
            sims.append(self)

    step = LiveLink.step

    def failing_step(self: LiveLink) -> str | None:
        reason = step(self)
        if self.state.t_s >= 60.0 and self.setpoints_sent > 0:
            marks["fail"] = self.state.t_s
            links.append(self)
            raise OSError("the UAV link's socket died")
        return reason

    monkeypatch.setattr(LiveLink, "step", failing_step)
    with pytest.raises(OSError, match="socket died"):
        run_link(STRAIGHT, uav_cls=Recorded, max_duration_s=400.0)
    uav, clock = sims[0], sims[0].clock
    after = _setpoints_between(uav, clock, marks["fail"] + 0.05, marks["fail"] + 60.0)
    assert len(after) >= 3, "no final hold after the error"
    assert all(np.hypot(sp["vx"], sp["vy"]) == 0 for sp in after)
    assert len({(sp["lat_int"], sp["lon_int"]) for sp in after}) == 1
    kinds = [e.kind for e in links[0].events]
    assert kinds[-2:] == ["error", "stop"], kinds[-4:]
    assert "socket died" in links[0].events[-2].message


def test_gv_loss_diagnosis_follows_the_heartbeats() -> None:
    """The loss is told with what is heard at the time; heartbeats heard later are told once."""
    from types import SimpleNamespace

    from aheadcover.live.mavlink.runner import LinkOptions, LinkState

    def watch(heartbeats: list[float], times: list[float]) -> list[tuple[float, str, str]]:
        told: list[tuple[float, str, str]] = []
        feed = SimpleNamespace(last_heartbeat_s=None)
        link = SimpleNamespace(state=LinkState(last_gv_s=10.0, last_uav_s=1e9),
                               options=LinkOptions(), gv=SimpleNamespace(feed=feed),
                               event=lambda t, k, m: told.append((t, k, m)))
        for t in times:
            heard = [h for h in heartbeats if h <= t]
            feed.last_heartbeat_s = heard[-1] if heard else None
            LiveLink._watch_links(link, t)  # type: ignore[arg-type]
        return told

    steps = [10.0 + 0.5 * k for k in range(30)]
    # heartbeats throughout: told at the loss, nothing more
    told = watch([10.0 + k for k in range(30)], steps)
    assert [k for _, k, _ in told] == ["gv-lost"] and "heartbeats still arrive" in told[0][2]
    # silent, then heartbeats from 17 s on (a publisher restarting slowly): told once, at 17 s
    told = watch([17.0 + k for k in range(10)], steps)
    assert [k for _, k, _ in told] == ["gv-lost", "gv-heartbeat"]
    assert "nothing is heard" in told[0][2] and told[0][0] == 13.5 and told[1][0] == 17.0
    # silent throughout: only the loss
    told = watch([], steps)
    assert [k for _, k, _ in told] == ["gv-lost"] and "nothing is heard" in told[0][2]
