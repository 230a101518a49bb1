"""The live commands: ``replay`` (a live session against a GV that does not keep to schedule)."""

from __future__ import annotations

import argparse
from typing import Any

from aheadcover.cli.common import Progress, clean, emit, int_range, nonneg, positive
from aheadcover.cli.known import add_corridor_args, load_inputs, make_planner_of
from aheadcover.errors import ParameterError
from aheadcover.limits import MAX_SEED

__all__ = ["add_parsers", "cmd_replay"]


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a live session on a GV speed profile; report live and fixed-schedule coverage."""
    from aheadcover.live.profiles import parse_profile
    from aheadcover.live.replay import replay
    from aheadcover.live.session import LiveOptions
    from aheadcover.plans.base import WindowPlanner

    inputs = load_inputs(args)
    c = inputs.corridor
    planner = make_planner_of(args)
    if not isinstance(planner, WindowPlanner):
        raise ParameterError("replay needs a window planner: --planner conformal or trimmed, one "
                             "UAV, no --turn-radius (the others are not live yet)")
    motion = parse_profile(args.gv_profile, c.gv_speed_mps, c.length_m, start_delay_s=c.delay_s)
    options = LiveOptions(gv_max_speed_mps=args.gv_max_speed, max_range_m=args.max_range,
                          route_known=args.route_known)
    prog = Progress("replaying", not args.quiet)
    res = replay(c, planner, args.uav_speed, motion, rate_hz=args.fix_rate, cell_m=args.cell,
                 options=options, gps_noise_m=args.gps_noise, drop_fraction=args.drop_fixes,
                 seed=args.seed)
    prog.done()
    if args.drop_fixes and args.gps_noise is None:
        raise ParameterError("--drop-fixes needs --gps-noise (the fixes go through the matcher)")
    data: dict[str, Any] = {"planner": planner.name, "uav_speed_mps": args.uav_speed,
                            "gv_profile": args.gv_profile, "gps_noise_m": args.gps_noise,
                            "drop_fixes": args.drop_fixes,
                            "gv_max_speed_mps": options.gv_max_speed_mps or c.gv_speed_mps,
                            "profile_max_speed_mps": motion.max_speed_mps, **res.summary()}
    text = (f"live {data['planner']} at {args.uav_speed:g} m/s, GV {args.gv_profile}: "
            f"{100 * data['coverage_fraction']:.3f} % of {data['cells_total']:,} cells in time "
            f"({data['cells_expired']:,} expired), UAV at most "
            f"{data['max_uav_gv_distance_m']:.0f} m from the GV; the fixed schedule: "
            f"{100 * data['fixed_schedule_coverage_fraction']:.3f} %, at most "
            f"{data['fixed_schedule_max_uav_gv_distance_m']:.0f} m")
    emit(args, clean(data), text)
    return 0


def _replay_parser(sub: Any) -> None:
    r = sub.add_parser(
        "replay", help="a live session against a GV that does not keep to schedule",
        description="Plan live against the deadline's actual progress (a GV speed profile) and "
                    "score it against the actual deadline, beside the fixed schedule made for "
                    "the planned --gv-speed. Not built yet: recorded tracks, the UAV kinematic "
                    "model (issue 19).")
    add_corridor_args(r, uav_speed=True)
    r.add_argument("--gv-profile", default="constant", metavar="SPEC",
                   help="the GV's speed along the route: constant | sine:AMP,PERIOD | "
                        "stop-and-go:N,DURATION | stop:AT_S,DURATION | surge:FROM_M,TO_M,FACTOR "
                        "(default constant)")
    r.add_argument("--gv-max-speed", type=positive("gv-max-speed"), default=None, metavar="V",
                   help="the bound on the GV's speed the plan is safe for [m/s] (default "
                        "--gv-speed)")
    r.add_argument("--max-range", type=positive("max-range"), default=1500.0, metavar="M",
                   help="largest UAV-GV distance the UAV may be sent to [m] (default 1500)")
    r.add_argument("--route-known", choices=("window", "all"), default="window",
                   help="the planner sees the route up to the deadline plus the look-ahead "
                        "(default) or all of it")
    r.add_argument("--fix-rate", type=positive("fix-rate"), default=1.0, metavar="HZ",
                   help="how often the GV's position arrives [Hz] (default 1)")
    r.add_argument("--gps-noise", type=nonneg("gps-noise"), default=None, metavar="SIGMA",
                   help="feed the session noisy GV fixes (σ per axis [m]) matched to the route, "
                        "instead of the true progress")
    r.add_argument("--drop-fixes", type=nonneg("drop-fixes"), default=0.0, metavar="P",
                   help="with --gps-noise: the share of fixes lost, in [0, 1) (default 0)")
    r.add_argument("--seed", type=int_range("seed", 0, MAX_SEED), default=0,
                   help="seed of the GPS noise and of the dropped fixes (default 0)")
    r.set_defaults(func=cmd_replay)


def add_parsers(sub: Any) -> None:
    """Add the live commands to the sub-parsers ``sub``."""
    _replay_parser(sub)
