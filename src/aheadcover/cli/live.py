"""The live commands: ``replay`` (a live session against a GV that does not keep to schedule)."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any

from aheadcover.cli.common import Progress, clean, emit, int_range, nonneg, positive
from aheadcover.cli.known import add_corridor_args, load_inputs, make_planner_of
from aheadcover.cli.view import add_view_args, check_view_args, write_views, wrote_text
from aheadcover.errors import ParameterError
from aheadcover.limits import MAX_SEED

__all__ = ["add_parsers", "cmd_replay"]

#: The UAV models of ``replay --vehicle`` (``none``: the commands are flown exactly).
UAV_MODELS = ("none", "multirotor", "fixed-wing")


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse bad option combinations and output names before any work."""
    if args.drop_fixes and args.gps_noise is None:
        raise ParameterError("--drop-fixes needs --gps-noise (the fixes go through the matcher)")
    if args.track is not None and (args.gv_profile != "constant" or args.gps_noise is not None
                                   or args.fix_rate != 1.0):
        raise ParameterError("--track replays a recorded drive: it takes no --gv-profile, "
                             "--gps-noise, --drop-fixes or --fix-rate")
    if args.vehicle == "none" and (args.max_accel is not None or args.min_turn_radius is not None):
        raise ParameterError("--max-accel and --min-turn-radius need a UAV model: --vehicle "
                             "multirotor or fixed-wing")
    if args.plot:
        from aheadcover.plotting.coverage import figure_format

        figure_format(args.plot)
    if args.animate:
        from aheadcover.plotting.animation import animation_suffix

        animation_suffix(args.animate)
    check_view_args(args)


def _uav_model(args: argparse.Namespace) -> Any:
    if args.vehicle == "none":
        return None
    from aheadcover.live.uav import vehicle_limits

    overrides = {k: v for k, v in (("max_accel_mps2", args.max_accel),
                                   ("min_turn_radius_m", args.min_turn_radius)) if v is not None}
    return vehicle_limits(args.vehicle, args.uav_speed, **overrides)


class _LogWriter:
    """``--log``: JSON lines written to a temporary file, moved into place when complete."""

    def __init__(self, path: str | None, header: dict[str, Any]) -> None:
        self.path = Path(path) if path else None
        self._lines: list[str] = []
        if self.path is not None:
            self(header)

    def __call__(self, record: dict[str, Any]) -> None:
        self._lines.append(json.dumps(clean(record)))

    def close(self, summary: dict[str, Any]) -> None:
        if self.path is None:
            return
        from aheadcover.io.atomic import write_text_atomic

        self({"kind": "summary", **summary})
        write_text_atomic(self.path, "\n".join(self._lines) + "\n")


def _track_inputs(args: argparse.Namespace, corridor: Any, frame: Any) -> tuple[Any, Any, Any, list[str]]:
    """The corridor, GV route and fixes of ``--track`` (see the ``replay`` description)."""
    from aheadcover.live.track import load_track, replay_log_header

    header = replay_log_header(args.track)
    loaded = load_track(args.track, frame)
    if loaded.frame is not None and frame is None:
        raise ParameterError(f"{args.track} is in longitude/latitude but the route is in local "
                             "metres: give a WGS84 route (or --geo with --origin)")
    if header is not None and header.get("gv_route") == "lead-in":
        return corridor, None, loaded.fixes, list(loaded.dropped)
    route, d = corridor.route, corridor.d_map_m
    if route.length_m <= d + corridor.footprint_m:
        raise ParameterError(f"the route ({route.length_m:.0f} m) must be longer than --d-map "
                             f"({d:g} m) plus the footprint for a recorded drive")
    sub = dataclasses.replace(corridor, route=route.subroute(d, route.length_m))
    return sub, route, loaded.fixes, list(loaded.dropped)


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a live session on a GV track or speed profile; report live and fixed coverage."""
    from aheadcover.live.profiles import parse_profile
    from aheadcover.live.replay import replay, replay_track
    from aheadcover.live.session import LiveOptions
    from aheadcover.plans.base import for_live, is_online

    _check_outputs(args)
    inputs = load_inputs(args)
    if args.route_known == "none":
        return _replay_unknown(args, inputs)
    c = inputs.corridor
    planner = make_planner_of(args)
    if not is_online(planner):
        raise ParameterError("replay needs an online planner: --planner conformal, trimmed or "
                             "refined, one UAV, no --turn-radius (the others are not live yet)")
    planner = for_live(planner)  # refined: decisions on the route of 3 s before
    options = LiveOptions(gv_max_speed_mps=args.gv_max_speed, max_range_m=args.max_range,
                          route_known=args.route_known, off_route_m=args.off_route,
                          gps_noise_m=args.gps_noise or 3.0, max_uav_lag_s=args.max_uav_lag)
    uav = _uav_model(args)
    common = {"options": options, "risk_every_s": args.risk_every, "uav": uav}
    data: dict[str, Any] = {"planner": planner.name, "uav_speed_mps": args.uav_speed,
                            "vehicle": args.vehicle,
                            "gv_max_speed_mps": options.gv_max_speed_mps or c.gv_speed_mps}
    prog = Progress("replaying", not args.quiet)
    if args.track is not None:
        corridor, gv_route, fixes, dropped = _track_inputs(args, c, inputs.frame)
        log = _LogWriter(args.log, {"kind": "replay", "gv_route": "route" if gv_route else
                                    "lead-in", **data, "track": str(args.track)})
        res = replay_track(corridor, planner, args.uav_speed, fixes, gv_route=gv_route,
                           cell_m=args.cell, rejected=dropped, log=log, **common)
        data |= {"track": str(args.track), "fixes": len(fixes), "fixes_dropped": len(dropped)}
        label = f"track {Path(args.track).name}"
    else:
        corridor = c
        motion = parse_profile(args.gv_profile, c.gv_speed_mps, c.length_m,
                               start_delay_s=c.delay_s)
        log = _LogWriter(args.log, {"kind": "replay", "gv_route": "lead-in", **data,
                                    "gv_profile": args.gv_profile})
        res = replay(c, planner, args.uav_speed, motion, rate_hz=args.fix_rate, cell_m=args.cell,
                     gps_noise_m=args.gps_noise, drop_fraction=args.drop_fixes, seed=args.seed,
                     log=log, **common)
        data |= {"gv_profile": args.gv_profile, "gps_noise_m": args.gps_noise,
                 "drop_fixes": args.drop_fixes, "profile_max_speed_mps": motion.max_speed_mps}
        label = f"GV {args.gv_profile}"
    prog.done()
    data |= res.summary()
    log.close(clean(data))
    _write_figures(args, res, corridor, data, inputs.frame)
    _write_replay_views(args, inputs, res, label, data)
    emit(args, clean({**data, "event_log": [e.as_dict() for e in res.events]}),
         _text(data, label, res) + wrote_text(data))
    return 0


def _replay_unknown(args: argparse.Namespace, inputs: Any) -> int:
    """``--route-known none``: the arc policy live on the GV's fixes (ch. 4)."""
    import numpy as np

    from aheadcover.live.profiles import parse_profile
    from aheadcover.live.replay import replay_unknown
    from aheadcover.live.track import load_track, synthesize_fixes
    from aheadcover.live.unknown import UnknownOptions
    from aheadcover.plans.predictive import ArcPolicyPlanner
    from aheadcover.theory.predictive import gap_free_arc_policy_speed, r_upper

    c = inputs.corridor
    v_max = args.gv_max_speed or c.gv_speed_mps
    noise = args.gps_noise
    if args.track is not None:
        loaded = load_track(args.track, inputs.frame)
        fixes, dropped, truth, label = loaded.fixes, list(loaded.dropped), None, args.track
    else:
        truth = parse_profile(args.gv_profile, c.gv_speed_mps, c.length_m - c.d_map_m)
        fixes = synthesize_fixes(c.route, truth, args.fix_rate, noise or 0.0, args.drop_fixes,
                                 args.seed)
        dropped, label = [], f"GV {args.gv_profile}"
    prog = Progress("replaying", not args.quiet)
    log = _LogWriter(args.log, {"kind": "replay", "route_known": "none", "planner": "arc-policy",
                                "uav_speed_mps": args.uav_speed, "vehicle": args.vehicle,
                                "gv_max_speed_mps": v_max, "source": str(label)})
    res = replay_unknown(c, ArcPolicyPlanner(), args.uav_speed, fixes, gv_max_speed_mps=v_max,
                         truth=truth, cell_m=args.cell, rejected=dropped,
                         options=UnknownOptions(gps_noise_m=max(noise or 0.0, 0.5)),
                         uav=_uav_model(args), log=log)
    prog.done()
    k = float(np.max(np.abs(c.route.path.curvature)))
    rho = 1.0 / k if k > 0 else float("inf")
    gap_free = gap_free_arc_policy_speed(r_upper(c.d_map_m, c.width_m), c.footprint_m, rho,
                                         v_max)
    data = {"planner": "arc-policy", "route_known": "none", "uav_speed_mps": args.uav_speed,
            "vehicle": args.vehicle, "gv_max_speed_mps": v_max, "route_min_radius_m": rho,
            "gap_free_speed_mps": gap_free, **res.summary()}
    log.close(clean(data))
    _write_unknown_figures(args, res, data, inputs.frame)
    _write_unknown_views(args, inputs, res, label, v_max, data)
    data["event_log"] = [e.as_dict() for e in res.events]
    text = (f"live arc policy at {args.uav_speed:g} m/s (route unknown), {label}: "
            f"{100 * data['coverage_fraction']:.3f} % of {data['cells_total']:,} cells in time "
            f"({data['cells_premapped']:,} premapped), UAV at most "
            f"{data['max_uav_gv_distance_m']:.0f} m from the GV; the gap-free arc-policy speed "
            f"for this route's tightest turn ({rho:.0f} m) is {gap_free:.1f} m/s")
    emit(args, clean(data), text + wrote_text(data))
    return 0


def _write_unknown_figures(args: argparse.Namespace, res: Any, data: dict[str, Any],
                           frame: Any = None) -> None:
    """``--plot`` and ``--animate`` of ``--route-known none``.

    The animation's deadline is ``d_map`` ahead of the GV's actual progress along its route.
    """
    if args.plot:
        from aheadcover.plotting.live import plot_unknown_replay

        plot_unknown_replay(res, path=args.plot, frame=frame)
        data["plot"] = str(args.plot)
    if args.animate:
        import numpy as np

        from aheadcover.plotting.animation import animate_coverage

        motion, route = res.motion, res.gv_route
        d = res.live.raster.corridor.d_map_m

        def gv_xy(t: float) -> tuple[float, float]:
            x, y = route.position(float(np.clip(motion.progress_m(t), 0.0, route.length_m)))
            return float(x), float(y)

        data["frames"] = animate_coverage(
            res.live, args.animate, frames=args.frames,
            deadline_m=lambda t: float(motion.progress_m(t)) + d, gv_xy=gv_xy)
        data["animate"] = str(args.animate)


def _write_replay_views(args: argparse.Namespace, inputs: Any, res: Any, label: str,
                        data: dict[str, Any]) -> None:
    """``--run-out`` / ``--view-out`` of a known-route replay."""
    c = res.live.raster.corridor
    notes = [f"route {Path(args.route).name}, {c.length_m:.0f} m", f"width {c.width_m:g} m",
             f"footprint {c.footprint_m:g} m", f"vehicle planned at {c.gv_speed_mps:g} m/s, "
             f"actually {label}", f"d_map {c.d_map_m:g} m", f"cells {args.cell:g} m",
             "scored against the actual deadline; the fixed schedule: "
             f"{100 * data['fixed_schedule_coverage_fraction']:.2f} % in time"]
    title = f"replay: {res.live.plan.planner} at {args.uav_speed:g} m/s, {label}"
    from aheadcover.viewer.replay import replay_scene

    write_views(args, lambda: replay_scene(res, frame=inputs.frame, title=title, notes=notes),
                data)


def _write_unknown_views(args: argparse.Namespace, inputs: Any, res: Any, label: str,
                         v_max: float, data: dict[str, Any]) -> None:
    """``--run-out`` / ``--view-out`` of ``--route-known none``."""
    from aheadcover.viewer.unknown import unknown_scene

    c = res.live.raster.corridor
    notes = [f"route {Path(args.route).name}, {c.length_m:.0f} m (never seen by the planner)",
             f"width {c.width_m:g} m", f"footprint {c.footprint_m:g} m", f"d_map {c.d_map_m:g} m",
             f"{label}, speed bound {v_max:g} m/s", f"cells {args.cell:g} m",
             "scored against the actual deadline"]
    title = f"replay, route unknown: arc policy at {args.uav_speed:g} m/s, {label}"
    write_views(args, lambda: unknown_scene(res, frame=inputs.frame, title=title, notes=notes,
                                            gv_max_speed_mps=v_max), data)


def _write_figures(args: argparse.Namespace, res: Any, corridor: Any, data: dict[str, Any],
                   frame: Any = None) -> None:
    if args.plot:
        from aheadcover.plotting.live import plot_replay

        plot_replay(res, path=args.plot, frame=frame)
        data["plot"] = str(args.plot)
    if args.animate:
        import numpy as np

        from aheadcover.plotting.animation import animate_coverage

        motion, gv_route = res.motion, res.gv_route

        def gv_xy(t: float) -> tuple[float, float]:
            x, y = gv_route.position(float(np.clip(motion.progress_m(t), 0.0,
                                                   gv_route.length_m)))
            return float(x), float(y)

        frames = animate_coverage(res.live, args.animate, frames=args.frames,
                                  deadline_m=lambda t: float(motion.progress_m(t)), gv_xy=gv_xy)
        data["animate"] = str(args.animate)
        data["frames"] = frames


def _text(data: dict[str, Any], label: str, res: Any) -> str:
    lines = [f"live {data['planner']} at {data['uav_speed_mps']:g} m/s, {label}: "
             f"{100 * data['coverage_fraction']:.3f} % of {data['cells_total']:,} cells in time "
             f"({data['cells_expired']:,} expired), UAV at most "
             f"{data['max_uav_gv_distance_m']:.0f} m from the GV; the fixed schedule: "
             f"{100 * data['fixed_schedule_coverage_fraction']:.3f} %, at most "
             f"{data['fixed_schedule_max_uav_gv_distance_m']:.0f} m"]
    if data.get("min_margin_s") is not None:
        lines.append(f"smallest margin {data['min_margin_s']:.1f} s, at most "
                     f"{data['max_cells_at_risk']} cells at risk")
    for e in res.events[:MAX_EVENTS_SHOWN]:
        lines.append(f"  {e.t_s:8.1f} s  {e.kind}: {e.message}")
    if len(res.events) > MAX_EVENTS_SHOWN:
        lines.append(f"  … and {len(res.events) - MAX_EVENTS_SHOWN} more events (--json or "
                     "--log has them all)")
    return "\n".join(lines)


#: Most events the text output lists.
MAX_EVENTS_SHOWN = 20


def _replay_parser(sub: Any) -> None:
    r = sub.add_parser(
        "replay", help="a live session against a GV that does not keep to schedule",
        description="Plan live against the GV's actual progress — a recorded track (--track) or "
                    "a speed profile along the route (--gv-profile, optionally as noisy, "
                    "partly dropped GPS fixes) — and score it against the actual deadline, "
                    "beside the fixed schedule made for the planned --gv-speed. A recorded "
                    "track drives --route from its start: the corridor starts --d-map along "
                    "it. Bad fixes (not numbers, repeated or backward times) are dropped and "
                    "reported; gaps, the GV off the route, jumps after a GPS outage, a GV over "
                    "--gv-max-speed, link-range holds and cells at risk are reported as events.")
    add_corridor_args(r, uav_speed=True)
    src = r.add_argument_group("the GV")
    src.add_argument("--track", metavar="FILE", default=None,
                     help="a recorded GV track: GPX with times, CSV t_s,lat,lon or t_s,x_m,y_m, "
                          "or a replay log (.jsonl from --log)")
    src.add_argument("--gv-profile", default="constant", metavar="SPEC",
                     help="the GV's speed along the route: constant | sine:AMP,PERIOD | "
                          "stop-and-go:N,DURATION | stop:AT_S,DURATION | "
                          "surge:FROM_M,TO_M,FACTOR (default constant)")
    src.add_argument("--gv-max-speed", type=positive("gv-max-speed"), default=None, metavar="V",
                     help="the bound on the GV's speed the plan is safe for [m/s] (default "
                          "--gv-speed)")
    src.add_argument("--fix-rate", type=positive("fix-rate"), default=1.0, metavar="HZ",
                     help="how often the GV's position arrives [Hz] (default 1)")
    src.add_argument("--gps-noise", type=nonneg("gps-noise"), default=None, metavar="SIGMA",
                     help="feed the session noisy GV fixes (σ per axis [m]) matched to the "
                          "route, instead of the true progress")
    src.add_argument("--drop-fixes", type=nonneg("drop-fixes"), default=0.0, metavar="P",
                     help="with --gps-noise: the share of fixes lost, in [0, 1) (default 0)")
    src.add_argument("--seed", type=int_range("seed", 0, MAX_SEED), default=0,
                     help="seed of the GPS noise and of the dropped fixes (default 0)")
    src.add_argument("--off-route", type=positive("off-route"), default=25.0, metavar="M",
                     help="largest distance of a fix from the route on it [m] (default 25)")
    live = r.add_argument_group("the live session and the UAV")
    live.add_argument("--max-range", type=positive("max-range"), default=1500.0, metavar="M",
                      help="largest UAV-GV distance the UAV may be sent to [m] (default 1500)")
    live.add_argument("--route-known", choices=("window", "all", "none"), default="window",
                      help="the planner sees the route up to the deadline plus the look-ahead "
                           "(default), all of it, or none of it (the arc policy of ch. 4 on the "
                           "GV's fixes; --route is then only the truth it is scored on)")
    live.add_argument("--vehicle", choices=UAV_MODELS, default="none",
                      help="a UAV model flying the commands within its limits (presets from "
                           "--uav-speed); none: flown exactly (default)")
    live.add_argument("--max-accel", type=positive("max-accel"), default=None, metavar="A",
                      help="the UAV model's largest acceleration [m/s²] (default the preset's)")
    live.add_argument("--min-turn-radius", type=positive("min-turn-radius"), default=None,
                      metavar="R", help="the fixed-wing model's smallest turn radius [m]")
    live.add_argument("--max-uav-lag", type=nonneg("max-uav-lag"), default=10.0, metavar="S",
                      help="how late the UAV may fall before what it has not started is moved "
                           "later [s] (default 10)")
    live.add_argument("--risk-every", type=positive("risk-every"), default=30.0, metavar="S",
                      help="how often the cells at risk and the margin are taken [s] (default "
                           "30)")
    out = r.add_argument_group("outputs")
    out.add_argument("--plot", metavar="PNG", help="write the live and fixed coverage and the "
                                                   "margin over time")
    out.add_argument("--animate", metavar="GIF", help="write an animation of the live run (GV, "
                                                      "deadline, UAV, cells)")
    out.add_argument("--frames", type=int_range("frames", 1, 2000), default=80,
                     help="frames of --animate (default 80)")
    out.add_argument("--log", metavar="JSONL", help="write every fix, command, event and risk "
                                                    "report as JSON lines (replayable: --track)")
    add_view_args(r)
    r.set_defaults(func=cmd_replay)


def add_parsers(sub: Any) -> None:
    """Add the live commands to the sub-parsers ``sub``."""
    _replay_parser(sub)
