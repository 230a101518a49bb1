"""The live link end to end (issue 20) against MAVSDK's MAVLink stack on loopback.

The GV (:class:`~live.mavlink.sim.GVSim`) publishes GLOBAL_POSITION_INT through MAVSDK's
TelemetryServer; the UAV (:class:`~live.mavlink.sim.UAVSim`) receives our setpoints through
MAVSDK's MavlinkDirect (or missions through MissionRawServer), flies them with the project's
kinematic model and publishes its position back. Link time runs at ``RATE`` × the wall clock.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.path import ArcPath
from aheadcover.geometry.route import Route
from aheadcover.io.frame import LocalFrame
from aheadcover.live.mavlink.endpoint import Endpoint
from aheadcover.live.mavlink.gvfeed import GVFeed
from aheadcover.live.mavlink.record import read_tlog, score_run
from aheadcover.live.mavlink.runner import LinkOptions, LiveLink, MavlinkGV
from aheadcover.live.mavlink.tlog import Tlog
from aheadcover.live.profiles import GVMotion, parse_profile
from aheadcover.live.replay import scored_raster, track_motion
from aheadcover.live.session import LiveOptions, LiveSession
from aheadcover.live.track import Fixes
from aheadcover.live.uav import fly, trajectory_plan, vehicle_limits
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.routes.generators import thesis_route
from aheadcover.simulation.raster import rasterize
from aheadcover.simulation.simulate import simulate
from live.mavlink.sim import Clock, GVSim, MissionUAVSim, UAVSim
from live.mavlink.vehicle import free_udp_port

ZURICH = LocalFrame(47.3977419, 8.5455938, 488.0)
D_MAP = 100.0
GV_SYS, UAV_SYS = 1, 2
#: Coarse cells for scoring [m].
CELL_M = 10.0


def with_lead_in(route: Route, d: float = D_MAP) -> Route:
    """The GV's route: ``d`` of straight lead-in, then ``route``."""
    x, y, h = route.path.start_pose()
    lead = ArcPath.line((x - d * math.cos(h), y - d * math.sin(h)), (x, y))
    return Route(ArcPath.from_pieces([lead, route.path]))


@dataclass
class Run:
    """One live run and what the vehicles saw."""

    link: LiveLink
    reason: str
    gv: GVSim
    uav: UAVSim
    corridor: Corridor
    gv_route: Route
    wall_s: float
    reports: list[dict[str, Any]] = field(default_factory=list)

    def events(self, kind: str) -> list[dict[str, Any]]:
        return [r for r in self.reports if r["kind"] == "event" and r["event"] == kind]

    def coverage(self) -> float:
        """What the UAV really flew (its model's trajectory) against the GV's real progress."""
        pub = np.asarray(self.gv.published)
        motion = track_motion(self.gv_route, Fixes(pub[:, 0], pub[:, 1], pub[:, 2]))
        ras = scored_raster(rasterize(self.corridor, CELL_M), motion)
        return simulate(trajectory_plan(self.uav.trajectory()), ras).coverage_fraction

    def model_coverage(self) -> float:
        """The same UAV model flying the session's plan directly (no link), for comparison."""
        pub = np.asarray(self.gv.published)
        motion = track_motion(self.gv_route, Fixes(pub[:, 0], pub[:, 1], pub[:, 2]))
        ras = scored_raster(rasterize(self.corridor, CELL_M), motion)
        plan = self.link.session.plan()
        traj = fly(self.uav.limits, plan, float(plan.start_time_s[0]), plan.end_time_s, 0.05)
        return simulate(trajectory_plan(traj), ras).coverage_fraction


def run_link(route: Route, *, uav_speed: float = 48.0, rate: float = 10.0,
             motion: GVMotion | None = None, command: str = "setpoints",
             tlog: Path | None = None, during: Any = None, max_duration_s: float = 900.0,
             uav_cls: type[UAVSim] = UAVSim, **link_kw: Any) -> Run:
    """Run ``route`` live: GV and UAV on MAVSDK, the link in this thread."""
    gv_route = with_lead_in(route)
    corridor = Corridor(route, 400.0, 5.0, 100.0, d_map_m=D_MAP)
    clock = Clock(rate)
    motion = motion or parse_profile("constant", 5.0, gv_route.length_m,
                                     start_delay_s=corridor.delay_s)
    gp, up = free_udp_port(), free_udp_port()
    # an agile multirotor: Conformal's 90° corners at ~50 m/s need it (issue 19: a 3 m/s²
    # quad loses half the cells whatever commands it); the link is what is tested here. The
    # model brakes at half its acceleration far from the track: brake_mps2 = 50 below
    limits = vehicle_limits("multirotor", uav_speed, max_accel_mps2=100.0)
    x0, y0 = gv_route.position(0.0)
    gv = GVSim(gp, gv_route, motion, ZURICH, clock, system_id=GV_SYS)
    uav = uav_cls(up, ZURICH, clock, limits, (float(x0), float(y0)), system_id=UAV_SYS)
    log = Tlog(tlog) if tlog is not None else None
    session = LiveSession(corridor, ConformalPlanner(), uav_speed, LiveOptions(), gv_route=gv_route)
    reports: list[dict[str, Any]] = []
    gv_ep = Endpoint(f"udpin:127.0.0.1:{gp}", "GV link", log)
    uav_ep = Endpoint(f"udpin:127.0.0.1:{up}", "UAV link", log)
    opts = LinkOptions(command=command, clock_rate=rate, setpoint_rate_hz=50.0,
                       max_duration_s=max_duration_s, brake_mps2=50.0, **link_kw)
    link = LiveLink(session, ZURICH, MavlinkGV(gv_ep, GVFeed(ZURICH, gv_route.sample(20.0))),
                    uav_ep, opts, reports.append, start_monotonic_s=clock.t0,
                    raster=rasterize(corridor, 20.0), risk_every_s=30.0)
    gv.start()
    uav.start()
    t0 = time.monotonic()
    try:
        if during is None:
            reason = link.run()
        else:
            reason = None
            while reason is None:
                reason = link.step()
                during(link, gv, uav, clock)
                time.sleep(0.002)
            link.final_hold()
    finally:
        gv.close()
        uav.close()
        gv_ep.close()
        uav_ep.close()
        if log is not None:
            log.close()
    assert gv.error is None and uav.error is None, (gv.error, uav.error)
    return Run(link, reason, gv, uav, corridor, gv_route, time.monotonic() - t0, reports)


@pytest.fixture(scope="module")
def r200_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Run]:
    tlog = tmp_path_factory.mktemp("link") / "r200.tlog"
    yield run_link(thesis_route("r200"), tlog=tlog)


def test_r200_end_to_end_covers_the_corridor(r200_run: Run) -> None:
    run = r200_run
    assert run.reason == "finished"
    assert run.wall_s < 60.0
    cov = run.coverage()
    assert cov >= 0.995, cov
    # the link loses next to nothing beyond what the same UAV model loses flying the plan
    assert cov >= run.model_coverage() - 0.003
    assert run.events("uav-joined") and not run.events("gv-lost") and not run.events("uav-lost")
    st = run.link.state
    assert run.link.setpoints_sent > 4 * st.t_s / run.link.options.clock_rate  # ≥ 4 Hz (wall)
    status = [r for r in run.reports if r["kind"] == "status"]
    assert status and "coverage_so_far" in status[-1] and status[-1]["cells_lost"] >= 0


def test_r200_setpoints_are_sane(r200_run: Run) -> None:
    """Every setpoint MAVSDK received: the GCS's system, our type mask and frame, within limits."""
    sps = r200_run.uav.vehicle.setpoints if r200_run.uav.vehicle else []
    assert len(sps) > 1000
    assert {sp["system_id"] for sp in sps} == {255}
    assert {sp["type_mask"] for sp in sps} == {0b1001_1100_0000}
    assert {sp["coordinate_frame"] for sp in sps} == {6}
    v = np.hypot([sp["vx"] for sp in sps], [sp["vy"] for sp in sps])
    assert v.max() <= r200_run.link.limits.max_speed_mps + 1e-3
    ll = np.array([[sp["lon_int"] * 1e-7, sp["lat_int"] * 1e-7] for sp in sps])
    xy = ZURICH.lonlat_to_xy(ll)
    pts = r200_run.gv_route.sample(5.0)
    d = np.min(np.hypot(xy[:, None, 0] - pts[None, :, 0], xy[:, None, 1] - pts[None, :, 1]), axis=1)
    assert d.max() <= 200.0 + 100.0  # inside the corridor and its footprint margin


def test_r200_tlog_replays_to_the_same_result(r200_run: Run, tmp_path_factory: Any) -> None:
    run = r200_run
    path = next(Path(p) for p in tmp_path_factory.getbasetemp().rglob("r200.tlog"))
    rec = read_tlog(path, ZURICH, GV_SYS, UAV_SYS)
    assert rec.clock_rate == run.link.options.clock_rate
    assert rec.setpoints == run.link.setpoints_sent
    assert len(rec.gv) >= len(run.link.state.gv_fixes)
    st = run.link.state
    live = score_run(run.corridor, run.gv_route, np.asarray(st.gv_fixes),
                     np.asarray(st.uav_track), CELL_M).coverage_fraction
    logged = score_run(run.corridor, run.gv_route, rec.gv, rec.uav, CELL_M).coverage_fraction
    assert abs(live - logged) <= 0.002, (live, logged)
    assert logged >= 0.99  # the UAV's 10 Hz telemetry, interpolated, is the flight


def test_mission_mode_end_to_end() -> None:
    """Rolling missions through MAVSDK's MissionRawServer: uploaded, replaced, flown, covered."""
    route = Route(ArcPath.from_pieces([ArcPath.line((0.0, 0.0), (600.0, 0.0))]))
    # link time at 5 × the wall clock: an upload's round trips (tens of ms of wall time on a
    # loaded machine) stay a fraction of a second of flight
    run = run_link(route, command="mission", uav_cls=MissionUAVSim, mission_horizon_s=40.0,
                   rate=5.0)
    assert run.reason == "finished"
    missions = run.uav.vehicle.missions if run.uav.vehicle else []
    assert len(missions) >= 3 and run.link.uploads == len(missions)
    assert all(m[0]["command"] in (16, 178) for m in missions[:-1])
    assert [it["command"] for it in missions[-1]] == [17]  # the end: a hold (NAV_LOITER_UNLIM)
    # a mission has no times: the UAV flies its waypoints at its speed, re-synchronised at
    # every upload (each starts where the UAV is on its schedule); it stays near the schedule
    cov, model = run.coverage(), run.model_coverage()
    assert cov >= 0.96 and cov >= model - 0.015, (cov, model)


def test_unknown_route_end_to_end() -> None:
    """No route: the arc policy (ch. 4) plans from the GV's MAVLink positions alone."""
    from aheadcover.live.mavlink.sessions import UnknownLink
    from aheadcover.live.unknown import UnknownRouteSession
    from aheadcover.plans.predictive import ArcPolicyPlanner

    d, speed = 500.0, 190.0  # the arc policy's gap-free speed is of this order (ch. 4)
    route = Route(ArcPath.from_pieces([ArcPath.line((0.0, 0.0), (700.0, 0.0))]))
    gv_route = with_lead_in(route, d)
    corridor = Corridor(route, 400.0, 5.0, 100.0, d_map_m=d)
    clock = Clock(10.0)
    motion = parse_profile("constant", 5.0, gv_route.length_m, start_delay_s=5.0)
    gp, up = free_udp_port(), free_udp_port()
    limits = vehicle_limits("multirotor", speed, max_accel_mps2=100.0)
    gv = GVSim(gp, gv_route, motion, ZURICH, clock, system_id=GV_SYS)
    x0, y0 = gv_route.position(0.0)
    uav = UAVSim(up, ZURICH, clock, limits, (float(x0), float(y0)), system_id=UAV_SYS)
    session = UnknownLink(UnknownRouteSession(ArcPolicyPlanner(), 400.0, 100.0, d, 5.0, speed))
    reports: list[dict[str, Any]] = []
    gv_ep, uav_ep = Endpoint(f"udpin:127.0.0.1:{gp}", "GV"), Endpoint(f"udpin:127.0.0.1:{up}", "UAV")
    end = float(motion.time_at_m(gv_route.length_m))
    link = LiveLink(session, ZURICH, MavlinkGV(gv_ep, GVFeed(ZURICH, np.zeros((1, 2)))), uav_ep,
                    LinkOptions(clock_rate=10.0, setpoint_rate_hz=50.0, max_duration_s=end,
                                brake_mps2=50.0), reports.append, start_monotonic_s=clock.t0)
    gv.start()
    uav.start()
    try:
        reason = link.run()
    finally:
        for x in (gv, uav, gv_ep, uav_ep):
            x.close()
    assert reason == "max-duration"  # an unknown route has no end: the operator ends the run
    assert len(session.flown) > 100
    run = Run(link, reason, gv, uav, corridor, gv_route, 0.0, reports)
    cov, model = run.coverage(), run.model_coverage()
    # the arc policy at this speed sees a part only (ch. 4), and how much varies with timing;
    # what the link must do is lose nothing beyond the same UAV model flying the plan itself
    assert cov > 0.2 and cov >= model - 0.02, (cov, model)
    sps = uav.vehicle.setpoints if uav.vehicle else []
    v = np.hypot([sp["vx"] for sp in sps], [sp["vy"] for sp in sps])
    assert v.max() <= link.limits.max_speed_mps + 1e-3
