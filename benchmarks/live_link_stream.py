"""The live link's setpoint stream while the planner works (issue 20).

PX4 leaves Offboard when setpoints stop for ``COM_OF_LOSS_T`` (default 1 s) and needs at least
2 Hz; a replan that blocks the loop must not starve the stream. This runs ``aheadcover live``'s
loop (:class:`~aheadcover.live.mavlink.runner.LiveLink`) on Table 3.1's r200 against MAVSDK
vehicles on loopback (the test harness: a GV publishing GLOBAL_POSITION_INT at 1 Hz of link
time, a UAV receiving setpoints through MavlinkDirect) with link time at ``--rate`` × the wall
clock, for each planner, and reports in wall seconds:

* the loop's step time (what a stream sent from the loop would have waited), and
* the intervals between setpoints as the UAV received them (the stream has its own thread).

Usage: ``PYTHONPATH=tests .venv/bin/python benchmarks/live_link_stream.py [--rate 5]
[--seconds 60]`` (the harness lives in ``tests/live/mavlink``).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from aheadcover.geometry.corridor import Corridor
from aheadcover.live.mavlink.endpoint import Endpoint
from aheadcover.live.mavlink.gvfeed import GVFeed
from aheadcover.live.mavlink.runner import LinkOptions, LiveLink, MavlinkGV
from aheadcover.live.profiles import parse_profile
from aheadcover.live.session import LiveOptions, LiveSession
from aheadcover.live.uav import vehicle_limits
from aheadcover.plans.registry import make_planner
from aheadcover.routes.generators import thesis_route
from live.mavlink.sim import Clock, GVSim, UAVSim
from live.mavlink.test_link_e2e import ZURICH, with_lead_in
from live.mavlink.vehicle import free_udp_port


def run(planner: str, rate: float, seconds: float, speed: float) -> dict[str, object]:
    route = thesis_route("r200")
    gv_route = with_lead_in(route)
    corridor = Corridor(route, 400.0, 5.0, 100.0, d_map_m=100.0)
    clock = Clock(rate)
    gp, up = free_udp_port(), free_udp_port()
    gv = GVSim(gp, gv_route, parse_profile("constant", 5.0, gv_route.length_m,
                                           start_delay_s=corridor.delay_s), ZURICH, clock)
    x0, y0 = gv_route.position(0.0)
    uav = UAVSim(up, ZURICH, clock, vehicle_limits("multirotor", speed, max_accel_mps2=100.0),
                 (float(x0), float(y0)), system_id=2)
    session = LiveSession(corridor, make_planner(planner), speed, LiveOptions(),
                          gv_route=gv_route)
    gv_ep, uav_ep = Endpoint(f"udpin:127.0.0.1:{gp}", "GV"), Endpoint(f"udpin:127.0.0.1:{up}", "UAV")
    link = LiveLink(session, ZURICH, MavlinkGV(gv_ep, GVFeed(ZURICH, gv_route.sample(20.0))),
                    uav_ep, LinkOptions(clock_rate=rate, setpoint_rate_hz=5.0, brake_mps2=50.0),
                    start_monotonic_s=clock.t0)
    gv.start()
    uav.start()
    steps: list[float] = []
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end:
            t0 = time.perf_counter()
            if link.step() is not None:
                break
            steps.append(time.perf_counter() - t0)
            time.sleep(0.002)
        link.final_hold()
    finally:
        for x in (gv, uav, gv_ep, uav_ep):
            x.close()
    rx = np.array([sp["rx_monotonic_s"] for sp in (uav.vehicle.setpoints if uav.vehicle else [])])
    gaps = np.diff(rx[rx < end]) if rx.size > 1 else np.zeros(1)
    st = np.asarray(steps)
    return {"planner": planner, "segments": len(session.flown), "link_s": round(link.state.t_s, 1),
            "step_ms_p50": round(1e3 * float(np.median(st)), 2),
            "step_ms_p99": round(1e3 * float(np.percentile(st, 99)), 1),
            "step_ms_max": round(1e3 * float(st.max()), 1),
            "setpoints": int(rx.size), "interval_ms_p50": round(1e3 * float(np.median(gaps)), 1),
            "interval_ms_p99": round(1e3 * float(np.percentile(gaps, 99)), 1),
            "interval_ms_max": round(1e3 * float(gaps.max()), 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rate", type=float, default=5.0, help="link seconds per wall second")
    ap.add_argument("--seconds", type=float, default=60.0, help="wall seconds per planner")
    ap.add_argument("--speed", type=float, default=30.0, help="UAV speed [m/s]")
    ap.add_argument("--planners", default="conformal,trimmed")
    a = ap.parse_args()
    rows = [run(p, a.rate, a.seconds, a.speed) for p in a.planners.split(",")]
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(str(r[k]) for k in keys) + " |")
        print(json.dumps(r))


if __name__ == "__main__":
    main()
