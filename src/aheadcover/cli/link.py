"""``aheadcover live``: the live session over MAVLink (issue 20), thin over :mod:`aheadcover.live.mavlink`."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from typing import Any

from aheadcover.cli.common import clean, int_range, positive
from aheadcover.cli.known import add_corridor_args, load_inputs, make_planner_of
from aheadcover.cli.view import add_view_args, check_view_args, write_views, wrote_text
from aheadcover.errors import ParameterError

__all__ = ["add_parsers", "cmd_live"]


def _frame(args: argparse.Namespace, inputs: Any) -> Any:
    """The local frame: the route's (WGS84 routes), else ``--origin``."""
    from aheadcover.io.frame import LocalFrame

    if inputs.frame is not None:
        return inputs.frame
    if not args.origin:
        raise ParameterError("the route is in local metres: give --origin LAT,LON[,ALT] (where its "
                             "0,0 is), or a WGS84 route (GPX, KML, or GeoJSON/CSV with --geo)")
    return LocalFrame.parse(args.origin)


def _known_session(args: argparse.Namespace) -> tuple[Any, Any, Any, Any]:
    """The session, frame, route points and cells of a known route (the GV drives it from its start)."""
    from aheadcover.live.session import LiveOptions, LiveSession
    from aheadcover.plans.base import for_live, is_online
    from aheadcover.simulation.raster import rasterize

    inputs = load_inputs(args)
    frame = _frame(args, inputs)
    c = inputs.corridor
    planner = make_planner_of(args)
    if not is_online(planner):
        raise ParameterError("live needs an online planner: --planner conformal, trimmed or "
                             "refined, one UAV")
    planner = for_live(planner)  # refined: decisions on the route of 3 s before
    route, d = c.route, c.d_map_m
    if route.length_m <= d + c.footprint_m:
        raise ParameterError(f"the route ({route.length_m:.0f} m) must be longer than --d-map "
                             f"({d:g} m) plus the footprint: the GV drives it from its start")
    corridor = dataclasses.replace(c, route=route.subroute(d, route.length_m))
    session = LiveSession(corridor, planner, args.uav_speed,
                          LiveOptions(gv_max_speed_mps=args.gv_max_speed, max_range_m=args.max_range,
                                      off_route_m=args.off_route),
                          gv_route=route)
    return session, frame, route.sample(max(2.0, route.length_m / 2000)), rasterize(
        corridor, max(args.cell, corridor.footprint_m / 4))


def _unknown_session(args: argparse.Namespace) -> tuple[Any, Any, Any, None]:
    """No route: the arc policy on the GV's fixes (ch. 4), in the frame of ``--origin``."""
    import numpy as np

    from aheadcover.io.camera import resolve_camera, resolve_footprint
    from aheadcover.io.frame import LocalFrame
    from aheadcover.live.mavlink.sessions import UnknownLink
    from aheadcover.live.unknown import UnknownRouteSession
    from aheadcover.plans.predictive import ArcPolicyPlanner

    if not args.origin:
        raise ParameterError("without --route the GV's route is unknown: give --origin LAT,LON[,ALT] "
                             "(the local frame, near where the GV starts)")
    if args.d_map <= 0:
        raise ParameterError("an unknown route needs --d-map > 0 (the arc policy sweeps ahead of "
                             "the GV by it)")
    camera = resolve_camera(args.hfov, args.vfov, args.sensor)
    _, footprint = resolve_footprint(camera, args.altitude, args.footprint)
    session = UnknownRouteSession(ArcPolicyPlanner(), args.width, footprint, args.d_map,
                                  args.gv_max_speed or args.gv_speed, args.uav_speed)
    return (UnknownLink(session, args.max_range), LocalFrame.parse(args.origin),
            np.zeros((1, 2)), None)


def _gv_source(args: argparse.Namespace, frame: Any, route_xy: Any, tlog: Any) -> Any:
    from aheadcover.live.mavlink.endpoint import Endpoint
    from aheadcover.live.mavlink.gvfeed import GVFeed
    from aheadcover.live.mavlink.runner import MavlinkGV, TrackGV

    if args.gv.startswith("replay:"):
        from aheadcover.live.track import load_track

        loaded = load_track(args.gv[len("replay:"):], frame)
        return TrackGV(loaded.fixes.t_s, loaded.fixes.xy, frame)
    ep = Endpoint(args.gv, "GV link", tlog)
    return MavlinkGV(ep, GVFeed(frame, route_xy, args.gv_sysid))


def _reporter(args: argparse.Namespace) -> Any:
    """Status and events: one line on stderr (a terminal: rewritten in place), or JSON lines."""
    tty = sys.stderr.isatty()

    def report(d: dict[str, Any]) -> None:
        if args.json_lines:
            sys.stdout.write(json.dumps(clean(d)) + "\n")
            sys.stdout.flush()
            return
        if args.quiet:
            return
        if d["kind"] == "event":
            sys.stderr.write(("\n" if tty else "") + f"{d['t_s']:9.1f} s  {d['event']}: "
                             f"{d['message']}\n")
        else:
            risk = ""
            if d.get("coverage_so_far") is not None:
                margin = d.get("margin_s")
                risk = (f"  covered {100 * d['coverage_so_far']:.2f} %  at risk "
                        f"{d['cells_at_risk']}  margin "
                        + ("-" if margin is None else f"{margin:.0f} s"))
            line = (f"t {d['t_s']:8.1f} s  deadline {d['deadline_m']:7.1f} m  GV {d['gv']}  UAV "
                    f"{d['uav']}  {d['mode']}  lag {d['uav_lag_s']:.1f} s{risk}  segments "
                    f"{d['segments']}  sent {d['setpoints']}/{d['uploads']}")
            sys.stderr.write(("\r" + line) if tty else (line + "\n"))
        sys.stderr.flush()

    return report


def cmd_live(args: argparse.Namespace) -> int:
    """Fly the live session: GV positions over MAVLink in, UAV setpoints or missions out."""
    from aheadcover.live.mavlink.endpoint import Endpoint, check_connection
    from aheadcover.live.mavlink.runner import EXIT_CODES, LinkOptions, LiveLink
    from aheadcover.live.mavlink.tlog import Tlog

    check_view_args(args)
    if args.route is None and (args.view_out or args.run_out):
        raise ParameterError("--view-out and --run-out need --route: with the route unknown "
                             "there is no corridor to score (replay --route-known none views "
                             "such a run against the route driven)")
    if not args.gv.startswith("replay:"):
        check_connection(args.gv, "--gv")
    check_connection(args.uav, "--uav")
    link_opts = LinkOptions(command=args.command, altitude_m=args.altitude or 100.0,
                            altitude_frame=args.altitude_frame, setpoint_rate_hz=args.setpoint_rate,
                            mission_horizon_s=args.horizon, gv_timeout_s=args.gv_timeout,
                            uav_timeout_s=args.uav_timeout, give_up_s=args.give_up,
                            clock_rate=args.clock_rate, max_duration_s=args.max_duration,
                            uav_system_id=args.uav_sysid, max_speed_mps=args.max_speed,
                            brake_mps2=args.brake, take_control=args.take_control,
                            autopilot=args.autopilot)
    if args.route is None:
        session, frame, route_xy, raster = _unknown_session(args)
    else:
        session, frame, route_xy, raster = _known_session(args)
    tlog = Tlog(args.tlog) if args.tlog else None
    gv = uav = None
    try:
        gv = _gv_source(args, frame, route_xy, tlog)
        uav = Endpoint(args.uav, "UAV link", tlog)
        link = LiveLink(session, frame, gv, uav, link_opts, _reporter(args), raster=raster,
                        risk_every_s=args.risk_every)
        reason = link.run()
    finally:
        for x in (gv, uav, tlog):
            if x is not None:
                x.close()
    if not args.json_lines and not args.quiet:
        sys.stderr.write("\n")
    views: dict[str, Any] = {}
    if raster is not None:
        _write_live_views(args, link, frame, raster, reason, views)
    summary = clean({**link.status(), "kind": "summary", "reason": reason, **views})
    if args.json_lines or args.json:
        print(json.dumps(summary))
    else:
        print(f"live run ended: {reason} (GV {link.state.gv_state}, UAV {link.state.uav_state}, "
              f"{len(link.session.flown)} segments given, {link.setpoints_sent} setpoints, "
              f"{link.uploads} mission uploads)" + wrote_text(views))
    return EXIT_CODES[reason]


def _write_live_views(args: argparse.Namespace, link: Any, frame: Any, raster: Any, reason: str,
                      data: dict[str, Any]) -> None:
    """``--view-out`` / ``--run-out``: the commands given, scored against the observed deadline."""
    from aheadcover.viewer.replay import session_scene

    c = raster.corridor
    notes = [f"route {args.route}", f"width {c.width_m:g} m", f"footprint {c.footprint_m:g} m",
             f"GV from {args.gv}", f"run ended: {reason}",
             "the UAV's commands scored against the deadline the GV's positions gave"]
    title = f"live: {link.session.planner.name} at {link.session.uav_speed_mps:g} m/s"
    write_views(args, lambda: session_scene(link.session, raster, frame=frame, notes=notes,
                                            title=title), data)


def add_parsers(sub: Any) -> None:
    """Add ``live`` to the sub-parsers ``sub``."""
    r = sub.add_parser(
        "live", help="the live session over MAVLink: GV positions in, UAV commands out",
        description="Plan live against the GV's real progress over MAVLink: read the GV's "
                    "GLOBAL_POSITION_INT (--gv), send the UAV setpoints (PX4 offboard, ArduPilot "
                    "guided) or a rolling mission (--uav, --command), read the UAV's position "
                    "back. No GV position for --gv-timeout s: the UAV holds. No UAV telemetry: "
                    "nothing is sent. Ctrl-C leaves the UAV holding. Mode changes and arming are "
                    "the pilot's unless --take-control (docs/guide-live.md). Exit status: 0 "
                    "finished, 2 bad input, 3 --max-duration, "
                    "4 GV lost, 5 UAV lost (each longer than --give-up), 6 a mission upload "
                    "failed, 130 Ctrl-C.")
    add_corridor_args(r, uav_speed=True)
    for action in r._actions:  # --route is optional here: without it the route is unknown
        if action.dest == "route":
            action.required = False
            action.help = ("the GV's route (as for cover); without it the route is unknown and the "
                           "arc policy of ch. 4 plans from the GV's past (then --origin is needed)")
    lk = r.add_argument_group("the links")
    lk.add_argument("--gv", required=True, metavar="CONN",
                    help="where the GV's position comes from: udpin:HOST:PORT, udpout:HOST:PORT, "
                         "tcp:HOST:PORT, a serial device (/dev/ttyUSB0,57600), or replay:TRACK "
                         "(a GPX/CSV track played in time, for a dry run)")
    lk.add_argument("--uav", required=True, metavar="CONN",
                    help="the UAV's autopilot, e.g. udpin:0.0.0.0:14540 for PX4 SITL")
    lk.add_argument("--gv-sysid", type=int_range("gv-sysid", 1, 255), default=None,
                    help="the GV's MAVLink system id (default the first that sends a position)")
    lk.add_argument("--uav-sysid", type=int_range("uav-sysid", 1, 255), default=None,
                    help="the UAV's system id (default the first vehicle heard on --uav)")
    lk.add_argument("--command", choices=("setpoints", "mission"), default="setpoints",
                    help="setpoints: SET_POSITION_TARGET_GLOBAL_INT at --setpoint-rate; mission: "
                         "the next --horizon uploaded as a mission and replaced as it advances "
                         "(default setpoints)")
    lk.add_argument("--setpoint-rate", type=positive("setpoint-rate"), default=5.0, metavar="HZ",
                    help="setpoints per second, at least 4 (default 5)")
    lk.add_argument("--horizon", type=positive("horizon"), default=60.0, metavar="S",
                    help="how far ahead a mission upload reaches [s] (default 60)")
    lk.add_argument("--altitude-frame", choices=("home", "amsl"), default="home",
                    help="--altitude above home (MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, default) or "
                         "above mean sea level (MAV_FRAME_GLOBAL_INT)")
    lk.add_argument("--gv-timeout", type=positive("gv-timeout"), default=3.0, metavar="S",
                    help="no GV position for this long: the UAV holds [s] (default 3)")
    lk.add_argument("--uav-timeout", type=positive("uav-timeout"), default=3.0, metavar="S",
                    help="no UAV telemetry for this long: stop sending [s] (default 3)")
    lk.add_argument("--give-up", type=positive("give-up"), default=300.0, metavar="S",
                    help="a link lost for this long ends the run [s] (default 300)")
    lk.add_argument("--max-duration", type=positive("max-duration"), default=None, metavar="S",
                    help="end the run after this long [s]")
    lk.add_argument("--clock-rate", type=positive("clock-rate"), default=1.0, metavar="X",
                    help="link seconds per wall second (a SITL speed-up; default 1)")
    lk.add_argument("--max-speed", type=positive("max-speed"), default=None, metavar="V",
                    help="largest speed a setpoint may ask for [m/s] (default 1.25 × --uav-speed)")
    lk.add_argument("--take-control", action="store_true",
                    help="arm the UAV and switch it to OFFBOARD/GUIDED (setpoints) or AUTO "
                         "(mission) once commands flow; default: the pilot does both")
    lk.add_argument("--autopilot", choices=("px4", "ardupilot"), default=None,
                    help="the UAV's firmware for --take-control (default from its HEARTBEAT)")
    lk.add_argument("--brake", type=positive("brake"), default=3.0, metavar="A",
                    help="the UAV's braking deceleration: a hold is placed where it stops "
                         "[m/s²] (default 3, PX4's MPC_ACC_HOR)")
    lk.add_argument("--tlog", metavar="FILE", help="log every MAVLink message in and out")
    ses = r.add_argument_group("the live session")
    ses.add_argument("--gv-max-speed", type=positive("gv-max-speed"), default=None, metavar="V",
                     help="the bound on the GV's speed the plan is safe for [m/s] (default "
                          "--gv-speed)")
    ses.add_argument("--max-range", type=positive("max-range"), default=1500.0, metavar="M",
                     help="largest UAV-GV distance the UAV may be sent to [m] (default 1500)")
    ses.add_argument("--risk-every", type=positive("risk-every"), default=10.0, metavar="S",
                     help="how often the status takes the cells lost and at risk and the margin "
                          "(known route) [s] (default 10)")
    ses.add_argument("--off-route", type=positive("off-route"), default=25.0, metavar="M",
                     help="largest distance of a fix from the route on it [m] (default 25)")
    r.add_argument("--json-lines", action="store_true",
                   help="status and events as JSON lines on stdout")
    add_view_args(r)
    r.set_defaults(func=cmd_live)
