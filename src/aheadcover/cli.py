"""The ``aheadcover`` command line: thin over the library.

Conventions: SI units (m, m/s, s); ``--json`` prints exactly one JSON object on
stdout and nothing else there; progress and warnings go to stderr; exit status
0 ok, 2 bad input, 1 internal failure.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from aheadcover import __version__
from aheadcover.errors import AheadcoverError, ParameterError
from aheadcover.limits import (
    DEFAULT_OPTION_RANGE,
    MAX_FRAMES,
    MAX_OBSTACLES,
    MAX_SEED,
    MAX_TOLERANCE_MPS,
    MAX_TRIALS,
    MAX_UAVS,
    MAX_WORKERS,
    MIN_TOLERANCE_MPS,
    OPTION_RANGES,
)
from aheadcover.plans.registry import PLANNERS as _PLANNER_NAMES
from aheadcover.resources import memory_limit

PLANNERS = tuple(_PLANNER_NAMES)  # the CLI's choices: aheadcover.plans.registry
#: optw solve --format (aheadcover.optw.io.FORMATS; importing the optw package here would cost
#: every command a second of start-up, tests/plans/test_registry.py checks they agree)
OPTW_FORMATS = ("auto", "righini-salani", "json")


# ---------------------------------------------------------------------- plumbing
def _one_line(text: object) -> str:
    """``text`` with every control character escaped (``\\x1c``, ``\\n``, ...).

    Messages echo user input (file names, option values); a line break or a separator that
    ``str.splitlines`` counts as one would split the one-line error message.
    """
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {_one_line(message)} (see --help)\n")
        raise SystemExit(2)


class Progress:
    """A progress bar on stderr (tqdm), shown only on a terminal and not with --quiet.

    Library code reports through a plain callback: a fraction done (``progress(0.4)``) or,
    for pipelines, a stage name (``progress.stage("visibility")``).
    """

    def __init__(self, label: str, enabled: bool) -> None:
        self.label = label
        self.enabled = enabled and sys.stderr.isatty()
        self._bar: Any = None
        self._last = 0

    def _ensure(self) -> Any:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=100, desc=self.label, file=sys.stderr, leave=False,
                             bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")
        return self._bar

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        pct = int(100 * min(1.0, max(0.0, fraction)))
        if pct > self._last:
            self._ensure().update(pct - self._last)
            self._last = pct

    def stage(self, name: str) -> None:
        """Show the name of the current stage (for pipelines that report stages, not fractions)."""
        if self.enabled:
            self._ensure().set_description_str(f"{self.label}: {name}")

    def done(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _number(name: str, strict: bool) -> Callable[[str], float]:
    """A number option > 0 (``strict``) or >= 0, at most its largest value (OPTION_RANGES)."""
    lo, hi = OPTION_RANGES.get(name, DEFAULT_OPTION_RANGE)
    rel = ">" if strict else ">="

    def conv(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not ((v > 0 if strict else v >= 0) and math.isfinite(v)):
            raise argparse.ArgumentTypeError(f"{name} must be a finite number {rel} 0, got "
                                             f"{text!r}")
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name} must be in [{lo:g}, {hi:g}], got {text!r}")
        return v

    conv.__name__ = name
    low = f"{lo:g}" if lo > 0 else ("> 0" if strict else "0")
    conv.range_text = f"range {low} to {hi:g}"  # type: ignore[attr-defined]  # in --help
    return conv


def _positive(name: str) -> Callable[[str], float]:
    return _number(name, strict=True)


def _nonneg(name: str) -> Callable[[str], float]:
    return _number(name, strict=False)


def _in_range(name: str, lo: float, hi: float, integer: bool) -> Callable[[str], Any]:
    """An integer or number option in ``[lo, hi]`` (a bad value: a one-line usage error)."""
    kind = "an integer" if integer else "a number"
    span = f"[{int(lo)}, {int(hi)}]" if integer else f"[{lo:g}, {hi:g}]"

    def conv(text: str) -> int | float:
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be {kind}, got {text!r}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name} must be {kind} in {span}, got {text!r}")
        return v

    conv.__name__ = name
    return conv


def _int_range(name: str, lo: int, hi: int) -> Callable[[str], int]:
    return _in_range(name, lo, hi, integer=True)


def _float_range(name: str, lo: float, hi: float) -> Callable[[str], float]:
    return _in_range(name, lo, hi, integer=False)


#: Options that name a file or folder: an empty name is a usage error, never "no output".
PATH_OPTIONS = frozenset({"--route", "--mission-out", "--out", "--plot", "--plan-out", "--plan",
                          "--world", "--graph", "--animate", "--store"})


def _path_name(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError("needs a file name, got an empty one")
    return text


def _finish_options(parser: argparse.ArgumentParser) -> None:
    """For ``parser`` and its subcommands: the non-empty check on every path option, and the
    range of every number option at the end of its ``--help`` line."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs and parser.prog != "aheadcover":  # a command: the memory limit is one of its options
        parser.add_argument("--max-memory", type=_memory_size, default=None, metavar="SIZE",
                            help="refuse, before allocating, a run that would need more memory "
                                 "(e.g. 4G, 800M; default 80 %% of the memory available, or "
                                 "$AHEADCOVER_MAX_MEMORY)")
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _finish_options(sub)
        elif action.type is None and PATH_OPTIONS.intersection(action.option_strings):
            action.type = _path_name
        elif (span := getattr(action.type, "range_text", None)) and action.help is not None \
                and action.help != argparse.SUPPRESS:
            action.help = f"{action.help} [{span}]"


def _memory_size(text: str) -> int:
    from aheadcover.resources import parse_size

    try:
        return parse_size(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _fraction(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number in (0, 1], got {text!r}") from None
    if not 0 < v <= 1:
        raise argparse.ArgumentTypeError(f"must be a number in (0, 1], got {text!r}")
    return v


def _valid_text(value: Any) -> Any:
    """``value`` with every string made valid Unicode: a file name that is not UTF-8 reaches
    Python with lone surrogates (``\\udcff``), which are no characters of any JSON text;
    they become U+FFFD, as a terminal shows them."""
    if isinstance(value, str):
        try:
            raw = value.encode("utf-8", "surrogateescape")  # undo Python's escape of bad bytes
        except UnicodeEncodeError:  # other lone surrogates
            raw = value.encode("utf-8", "surrogatepass")
        return raw.decode("utf-8", "replace")
    if isinstance(value, dict):
        return {_valid_text(k): _valid_text(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_valid_text(v) for v in value]
    return value


def _emit(args: argparse.Namespace, data: dict[str, Any], text: str) -> None:
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps(_valid_text(data), default=_json_default) + "\n")
    else:
        sys.stdout.write(_valid_text(text).rstrip("\n") + "\n")


def _json_default(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _clean(v: Any) -> Any:
    """Replace non-finite floats by None so the JSON is standard."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_clean(x) for x in v]
    return v


# ---------------------------------------------------------------------- shared options
def _add_corridor_args(p: argparse.ArgumentParser, uav_speed: bool) -> None:
    p.add_argument("--route", required=True, metavar="FILE",
                   help="route file: GeoJSON LineString or CSV with header x_m,y_m (local metres); "
                        "WGS84 GeoJSON/CSV with --geo; .gpx and .kml are WGS84")
    p.add_argument("--width", type=_positive("width"), required=True, metavar="W",
                   help="corridor width w [m]")
    p.add_argument("--footprint", type=_positive("footprint"), default=None, metavar="F",
                   help="UAV camera footprint side f [m] (square); or give --altitude with "
                        "--hfov/--vfov or --sensor")
    p.add_argument("--gv-speed", type=_positive("gv-speed"), required=True, metavar="V",
                   help="ground-vehicle speed v_gv [m/s]")
    if uav_speed:
        p.add_argument("--uav-speed", type=_positive("uav-speed"), required=True, metavar="U",
                       help="UAV speed [m/s]")
    p.add_argument("--planner", choices=PLANNERS, default="conformal",
                   help="conformal: Algorithm 1 online (default); trimmed: Algorithm 1 with "
                        "partial traversals where the corridor is already covered and the "
                        "corridor edge flown between them (same window; needs less speed on "
                        "every route tried); refined: the trimmed plan with tooth tips "
                        "raised online wherever the swaths already flown or known still see "
                        "every cell in time (same window; the plan depends on the UAV speed); "
                        "lawnmower: static boustrophedon over the corridor's bounding strip")
    p.add_argument("--d-map", type=_nonneg("d-map"), default=500.0, metavar="D",
                   help="map distance from vehicle to deadline [m] (default 500)")
    p.add_argument("--cell", type=_positive("cell"), default=1.0, metavar="C",
                   help="simulation cell size [m] (default 1)")
    p.add_argument("--lookahead", type=_nonneg("lookahead"), default=None, metavar="L",
                   help="route known beyond the deadline [m] (default 2·footprint)")
    p.add_argument("--startup-delay", type=_nonneg("startup-delay"), default=None, metavar="S",
                   help="time before the deadline starts to move [s] (default f/v_gv, as the thesis)")
    p.add_argument("--orientation", choices=("heading", "north"), default="heading",
                   help="footprint aligned with the UAV heading (default) or north-up")
    p.add_argument("--start-side", choices=("left", "right"), default="left",
                   help="side of the corridor the first traversal starts from (default left)")
    p.add_argument("--turn-radius", type=_positive("turn-radius"), default=None, metavar="R",
                   help="fly the plan's transits as Dubins paths of this minimum turning radius "
                        "[m] (thesis 6.4.1); default: turn on the spot")
    p.add_argument("--uavs", type=_int_range("uavs", 1, MAX_UAVS), default=1, metavar="K",
                   help="number of UAVs at the same speed, each flying Conformal on one of K "
                        f"equal lanes (thesis 6.2.1; conformal planner only; 1-{MAX_UAVS})")
    p.add_argument("--tracking-error", type=_nonneg("tracking-error"), default=0.0, metavar="D",
                   help="largest distance the UAV may stray from its plan [m]: plan and judge "
                        "with the effective footprint f - D (thesis 6.1.1)")
    p.add_argument("--geo", action="store_true",
                   help="the route file is in WGS84 (GeoJSON lon/lat, CSV lat,lon; implied for "
                        ".gpx and .kml); it is planned in a local frame at --origin (default: "
                        "its first point)")
    _add_geo_args(p, required=False)
    from aheadcover.io.camera import SENSOR_PRESETS

    p.add_argument("--hfov", type=_positive("hfov"), default=None, metavar="DEG",
                   help="camera horizontal field of view [deg] (with --altitude: sets f)")
    p.add_argument("--vfov", type=_positive("vfov"), default=None, metavar="DEG",
                   help="camera vertical field of view [deg]")
    p.add_argument("--sensor", choices=tuple(SENSOR_PRESETS), default=None,
                   help="camera preset (with --altitude: sets f)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def _add_geo_args(p: argparse.ArgumentParser, required: bool) -> None:
    p.add_argument("--origin", metavar="LAT,LON[,ALT]", required=required,
                   help="WGS84 position of the local origin (x east, y north) [deg, deg, m AMSL]")
    p.add_argument("--altitude", type=_positive("altitude"), default=None, metavar="A",
                   required=required, help="flight altitude above ground/home [m]")


def _add_mission_args(p: argparse.ArgumentParser, required: bool) -> None:
    if required:
        _add_geo_args(p, required=True)
    else:
        p.add_argument("--mission-out", metavar="FILE",
                       help="also write the plan as a mission (.plan, .waypoints, .geojson, .kml); "
                            "needs --altitude and --origin (or a WGS84 route)")
    p.add_argument("--vehicle", choices=("multirotor", "fixed-wing"), default="multirotor",
                   help="waits as hold time (multirotor) or loiter time (fixed wing)")
    p.add_argument("--max-chord-error", type=_positive("max-chord-error"), default=None,
                   metavar="M", help="largest distance of the flown arcs from the waypoint legs [m]")


def _export(plan: Any, args: argparse.Namespace, path: str, fmt: str | None = None) -> dict[str, Any]:
    from aheadcover.io.geodetic import LocalFrame
    from aheadcover.io.missions import export_mission

    frame = getattr(args, "frame", None)
    if frame is None and args.origin is not None:
        frame = LocalFrame.parse(args.origin)
    if frame is None or args.altitude is None:
        raise ParameterError("writing a mission needs --altitude and --origin LAT,LON (or a "
                             "WGS84 route with --geo)")
    opts: dict[str, Any] = {"vehicle": args.vehicle}
    if args.max_chord_error is not None:
        opts["max_chord_error_m"] = args.max_chord_error
    mission = export_mission(plan, frame, path, fmt, altitude_m=args.altitude, **opts)
    return {"mission_out": str(path), **mission.summary()}


def _load_corridor(args: argparse.Namespace) -> Any:
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.io.camera import resolve_camera, resolve_footprint
    from aheadcover.io.routes import read_route

    camera = resolve_camera(args.hfov, args.vfov, args.sensor)
    args.altitude, args.footprint = resolve_footprint(camera, args.altitude, args.footprint)
    if args.geo or Path(args.route).suffix.lower() in (".gpx", ".kml"):
        from aheadcover.io.geodetic import LocalFrame, read_geo_route

        origin = LocalFrame.parse(args.origin) if args.origin else None
        route, args.frame = read_geo_route(args.route, origin)
    else:
        route = read_route(args.route)
    route.check_curvature(args.width)
    f = args.footprint
    if args.tracking_error:
        from aheadcover.theory.known import effective_footprint

        f = effective_footprint(args.footprint, args.tracking_error)
    delay = args.startup_delay if args.startup_delay is not None else args.footprint / args.gv_speed
    return Corridor(route, args.width, args.gv_speed, f, d_map_m=args.d_map, startup_delay_s=delay)


def _make_planner(args: argparse.Namespace) -> Any:
    from aheadcover.plans.registry import make_planner

    return make_planner(args.planner, uavs=getattr(args, "uavs", 1),
                        turn_radius_m=getattr(args, "turn_radius", None),
                        start_side=args.start_side,
                        lookahead_m=getattr(args, "lookahead", None))


# ---------------------------------------------------------------------- commands
def cmd_route(args: argparse.Namespace) -> int:
    from aheadcover.io.routes import write_route
    from aheadcover.routes import generators as g

    kind = args.kind
    if kind == "straight":
        route = g.straight(args.length)
    elif kind == "arc":
        route = g.arc(args.radius or 200.0, args.angle_deg, lead_in_m=args.lead_in,
                      lead_out_m=args.lead_in)
    elif kind == "s-curve":
        route = g.s_curve(args.radius or 200.0, args.length, args.turn_deg, lead_in_m=args.lead_in)
    elif kind == "spiral":
        route = g.spiral(args.start_radius, args.end_radius, args.length)
    elif kind == "random":
        route = g.random_route(args.seed, args.max_curvature, args.length, lead_in_m=args.lead_in)
    else:  # thesis name
        route = g.thesis_route(args.name or "r200", seed=args.seed)
    write_route(route, args.out)
    data = {"kind": kind, "out": str(args.out), "length_m": route.length_m,
            "pieces": route.path.n_pieces, "max_curvature_per_m": route.max_abs_curvature()}
    _emit(args, data, f"wrote {args.out}: {kind} route, {route.length_m:.1f} m, "
                      f"max curvature {route.max_abs_curvature():.4g} 1/m")
    return 0


def cmd_cover(args: argparse.Namespace) -> int:
    from aheadcover.simulation.raster import rasterize
    from aheadcover.simulation.simulate import simulate

    corridor = _load_corridor(args)
    planner = _make_planner(args)
    prog = Progress("simulating", not args.quiet)
    raster = rasterize(corridor, args.cell)
    plan = planner.plan(corridor, args.uav_speed)
    result = simulate(plan, raster, orientation=args.orientation, progress=prog)
    prog.done()
    data = result.summary()
    data["route_length_m"] = corridor.length_m
    data["curvature_violations"] = len(corridor.route.curvature_violations(args.width))
    plans = getattr(plan, "plans", (plan,))
    if args.plan_out:
        from aheadcover.io.plans import write_plan_csv

        outs = _per_uav(args.plan_out, len(plans))
        data["plan_rows"] = sum(write_plan_csv(p, o) for p, o in zip(plans, outs, strict=True))
        data["plan_out"] = outs[0] if len(outs) == 1 else outs
    if args.plot:
        from aheadcover.plotting.coverage import plot_coverage

        plot_coverage(result, path=args.plot)
        data["plot"] = str(args.plot)
    if args.mission_out:
        outs = _per_uav(args.mission_out, len(plans))
        missions = [_export(p, args, o) for p, o in zip(plans, outs, strict=True)]
        data["mission"] = missions[0] if len(missions) == 1 else missions
    text = (f"{data['planner']} at {data['uav_speed_mps']:g} m/s: "
            f"{100 * data['coverage_fraction']:.3f} % of {data['cells_total']:,} cells seen in time "
            f"({data['cells_expired']:,} expired, {data['cells_unseen']:,} never seen); "
            f"UAV flew {data['uav_distance_m']:.0f} m (waited {data['uav_wait_s']:.1f} s), "
            f"vehicle {data['gv_distance_m']:.0f} m")
    _emit(args, _clean(data), text)
    return 0


def _per_uav(path: str, n: int) -> list[str]:
    """``path`` for one UAV; ``stem_uav1.ext`` … for a team."""
    if n == 1:
        return [str(path)]
    p = Path(path)
    return [str(p.with_name(f"{p.stem}_uav{k + 1}{p.suffix}")) for k in range(n)]


def cmd_export(args: argparse.Namespace) -> int:
    from aheadcover.io.plans import read_plan_csv

    rows = read_plan_csv(args.plan)
    data = _export(rows, args, args.out, args.format)
    _emit(args, _clean(data), f"wrote {args.out}: {data.get('items', '?')} mission items")
    return 0


def cmd_animate(args: argparse.Namespace) -> int:
    from aheadcover.plotting.animation import animate_coverage, animation_suffix
    from aheadcover.simulation.raster import rasterize
    from aheadcover.simulation.simulate import simulate

    animation_suffix(args.out)  # before any work
    corridor = _load_corridor(args)
    if args.uavs != 1:
        raise ParameterError("animate shows one UAV; use --uavs 1")
    plan = _make_planner(args).plan(corridor, args.uav_speed)
    result = simulate(plan, rasterize(corridor, args.cell), orientation=args.orientation)
    frames = animate_coverage(result, args.out, frames=args.frames, fps=args.fps)
    data = {"out": str(args.out), "frames": frames, **result.summary()}
    _emit(args, _clean(data), f"wrote {args.out}: {frames} frames, "
                              f"{100 * data['coverage_fraction']:.2f} % seen in time")
    return 0


def cmd_min_speed(args: argparse.Namespace) -> int:
    from aheadcover.simulation.raster import rasterize
    from aheadcover.simulation.speed import min_uav_speed

    corridor = _load_corridor(args)
    planner = _make_planner(args)
    raster = rasterize(corridor, args.cell)
    prog = Progress("searching", not args.quiet)
    res = min_uav_speed(planner, corridor, raster, required_fraction=args.required_coverage,
                        tolerance_mps=args.tolerance, max_speed_mps=args.max_speed,
                        orientation=args.orientation, progress=prog)
    prog.done()
    data = res.summary()
    if args.plot:
        from aheadcover.plotting.coverage import plot_speed_curve

        plot_speed_curve(list(res.evaluations), res.lower_bound_mps, res.upper_bound_mps,
                         path=args.plot, label=f"{planner.name}: speeds tried by the search",
                         connect=False)
        data["plot"] = str(args.plot)
    if res.min_uav_speed_mps is None:
        text = (f"{planner.name}: no speed up to {res.evaluations[-1][0]:g} m/s covers "
                f"{100 * args.required_coverage:g} % of the cells")
    else:
        text = (f"{planner.name}: minimum UAV speed {res.min_uav_speed_mps:.2f} m/s "
                f"(covers {100 * res.coverage_fraction:.3f} %, required "
                f"{100 * args.required_coverage:g} %); bounds: necessary w/f·v_gv = "
                f"{res.lower_bound_mps:.2f} m/s, sufficient 2w/f·v_gv = {res.upper_bound_mps:.2f} m/s")
    _emit(args, _clean(data), text)
    return 0


def cmd_bounds(args: argparse.Namespace) -> int:
    if args.which == "known":
        from aheadcover.theory.known import known_route_speeds

        data: dict[str, Any] = known_route_speeds(args.width, args.footprint, args.gv_speed)
        text = (f"known route: necessary {data['lower_bound_mps']:.3f} m/s (w/f·v_gv), "
                f"sufficient for Conformal {data['upper_bound_mps']:.3f} m/s (2w/f·v_gv)")
    else:
        from aheadcover.theory.predictive import predictive_bounds

        for name in ("d_map", "rho"):
            if getattr(args, name) is None:
                raise ParameterError(f"bounds predictive needs --{name.replace('_', '-')}")
        data = predictive_bounds(args.d_map, args.width, args.footprint, args.rho, args.gv_speed)
        text = (f"unknown route: deadline-set radius between {data['r_lower_m']:.1f} m (lower "
                f"bound) and {data['r_upper_m']:.1f} m (upper bound); numeric boundary "
                f"{data['r_exact_min_m']:.1f}–{data['r_exact_max_m']:.1f} m; necessary UAV speed "
                f"{data['necessary_uav_speed_mps']:.1f} m/s, arc policy sufficient "
                f"{data['sufficient_uav_speed_mps']:.1f} m/s")
    _emit(args, _clean(data), text)
    return 0


def cmd_selective(args: argparse.Namespace) -> int:
    from aheadcover.selective import pipeline

    if args.which == "world":
        data = pipeline.world_command(args.obstacles, args.seed, args.out, plan=not args.no_route)
        text = (f"wrote {args.out}: {data['obstacles']} obstacles, start–finish "
                f"{data['start_finish_distance_m']:.0f} m"
                + (f", route {data['route_length_m']:.0f} m" if "route_length_m" in data else ""))
    else:
        if args.world is None:
            raise ParameterError(f"selective {args.which} needs --world FILE")
        tmp_world: str | None = None
        try:
            if args.geo:
                tmp_world = _local_world_from_geo(args)
            return _selective_on_world(args, tmp_world or args.world)
        finally:
            if tmp_world is not None:
                Path(tmp_world).unlink(missing_ok=True)
    _emit(args, _clean(data), text)
    return 0


def _local_world_from_geo(args: argparse.Namespace) -> str:
    """Project a WGS84 world to local metres in a temporary file; returns its path."""
    import json as _json
    import tempfile

    from aheadcover.errors import FileFormatError
    from aheadcover.io.geodetic import LocalFrame, geojson_to_local
    from aheadcover.io.inputs import parse_json, read_input_text

    try:
        doc = parse_json(read_input_text(args.world, "world"), str(args.world))
    except ValueError as exc:
        raise FileFormatError(f"{args.world}: not readable GeoJSON ({exc})") from None
    origin = LocalFrame.parse(args.origin) if args.origin else None
    local, _ = geojson_to_local(doc, origin, source=str(args.world))
    tmp = tempfile.NamedTemporaryFile("w", suffix=".geojson", delete=False)
    with tmp:
        _json.dump(local, tmp)
    return tmp.name


def _selective_on_world(args: argparse.Namespace, world: str) -> int:
    """``selective graph`` / ``selective plan`` on a world file in local metres."""
    from aheadcover.selective import pipeline

    prog = Progress("building graph" if args.which == "graph" else "planning", not args.quiet)
    extra = {"cutoff": args.cutoff, "hull": args.hull, "windows": args.windows,
             "travel": args.travel, "turn_radius_m": args.turn_radius,
             "visibility": args.visibility}
    if args.which == "plan":
        from aheadcover.selective.plan import plan_command

        data = plan_command(world, graph=args.graph, method=args.method,
                            backend=args.backend, time_limit_s=args.time_limit,
                            deadline=args.started + args.time_limit,
                            turn_radius_m=args.turn_radius, seed=args.seed, plot=args.plot,
                            animate=args.animate, frames=args.frames,
                            plan_out=args.plan_out, progress=prog.stage, cell=args.cell,
                            width=args.width, d=args.d, footprint=args.footprint,
                            gv_speed=args.gv_speed, uav_speed=args.uav_speed,
                            step=args.step,
                            **{k: v for k, v in extra.items() if k != "turn_radius_m"})
        prog.done()
        var = data.get("max_subgraph_variables")
        text = (f"{data['method']} ({data['status']}): reward {data['reward']:.0f}; "
                f"simulated {data['simulated_covered']:,} of {data['hidden_cells']:,} hidden "
                f"cells covered in time; UAV {data['uav_distance_m']:,.0f} m; "
                f"{data.get('subgraphs') or 1} subgraph(s), max subgraph variables "
                f"{var if var is not None else 'n/a'}; solve {data['solve_time_s']:.1f} s"
                + (f"; LATE by up to {data['lateness_s']:.2f} s at vertices "
                   f"{data['late_vertices']}" if data["lateness_s"] > 1e-6 else ""))
        _emit(args, _clean(data), text)
        return 0
    data = pipeline.graph_command(world, args.out, cell=args.cell, width=args.width,
                                  d=args.d, footprint=args.footprint, gv_speed=args.gv_speed,
                                  uav_speed=args.uav_speed, step=args.step, seed=args.seed,
                                  plot=args.plot, progress=prog.stage, **extra)
    prog.done()
    text = (f"{data['hidden_cells']:,} hidden cells ({data['hidden_area_m2']:,.0f} m²) in "
            f"{data['polygons']} polygons, {data['sweep_lines']} sweep lines; graph: "
            f"{data['vertices']} vertices, {data['edges']} edges"
            + (f"; wrote {args.out}" if args.out else ""))
    _emit(args, _clean(data), text)
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from aheadcover.scenario import scenario_argv

    argv = scenario_argv(args.scenario, build_parser())
    sub = build_parser().parse_args(argv)
    return int(sub.func(sub))


def cmd_init(args: argparse.Namespace) -> int:
    from aheadcover.scenario import write_example

    files = write_example(args.out, force=args.force)
    _emit(args, {"files": files}, "wrote " + ", ".join(files)
          + f"\nrun it with: aheadcover run {args.out}")
    return 0


def cmd_optw(args: argparse.Namespace) -> int:
    from aheadcover.optw.io import benchmark_record, instance_format, load_instance
    from aheadcover.optw.solve import solve

    path = Path(args.file)
    fmt = instance_format(path, args.format)
    inst = load_instance(path, fmt)
    prog = Progress("solving", not args.quiet)
    import time as _time

    t0 = _time.perf_counter()
    sol = solve(inst, backend=args.backend, formulation=args.method, time_limit_s=args.time_limit,
                seed=args.seed, threads=args.threads, deadline=args.started + args.time_limit,
                progress=lambda _event: prog((_time.perf_counter() - t0) / args.time_limit))
    prog.done()
    data = benchmark_record(inst, sol) if fmt == "righini-salani" else {
        "instance": str(path), "score": sol.reward, "status": sol.status,
        **{k: v for k, v in sol.to_dict().items() if k != "status"}}
    text = (f"{path.name}: score {data['score']:g} ({data['status']}; bound "
            f"{data['bound'] if data['bound'] is not None else '-'}, gap "
            f"{100 * data['gap']:.2f} %)" if data.get("gap") is not None else
            f"{path.name}: score {data['score']:g} ({data['status']})")
    _emit(args, _clean(data), text + f", {sol.runtime_s:.1f} s with {sol.backend}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from aheadcover.experiments import runner

    prog = Progress(args.experiment, not args.quiet)
    data = runner.sweep_command(
        args.experiment, trials=args.trials, store=args.store, executor=args.executor,
        workers=args.workers, scheduler=args.scheduler, retry_failed=args.retry_failed,
        time_limit_s=args.time_limit, no_time_limit=args.no_time_limit,
        solver_time_limit_s=args.solver_time_limit, set_params=args.set,
        first_seed=args.first_seed, out=args.out, tls_ca_file=args.tls_ca_file,
        tls_cert=args.tls_cert, tls_key=args.tls_key, progress=prog)
    prog.done()
    _emit(args, _clean(data), runner.format_sweep(data))
    return 0


def cmd_results(args: argparse.Namespace) -> int:
    from aheadcover.experiments import runner

    if args.which == "show":
        data = runner.results_show(args.store, args.experiment)
        text = runner.format_results(data)
    else:
        if args.out is None:
            raise ParameterError("results export needs --out FILE")
        data = runner.results_export(args.store, args.out, args.experiment, fmt=args.format,
                                     status=args.status)
        text = f"wrote {data['rows']} rows to {data['out']}"
    _emit(args, _clean(data), text)
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from aheadcover.experiments.registry import get
    from aheadcover.experiments.runner import parse_overrides as runner_overrides

    entry = get(args.name)
    out = Path(args.out) if args.out else Path("out") / args.name
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out {out} is a file; reproduce writes a folder of results there")
    prog = Progress(args.name, not args.quiet)
    options = {"trials": args.trials, "time_limit_s": args.time_limit, "store": args.store,
               "executor": args.executor, "workers": args.workers,
               "overrides": runner_overrides(args.set) if args.set else None}
    data = {"experiment": entry.name, "out": str(out),
            **entry.call(out, args.cell or entry.default_cell_m, prog, **options)}
    prog.done()
    rows = data.get("rows", [])
    lines = [f"{entry.name}: {entry.description} -> {out}/"]
    for r in rows[:40]:
        lines.append("  " + ", ".join(f"{k}={_fmt(v)}" for k, v in r.items()))
    _emit(args, _clean(data), "\n".join(lines))
    return 0


def _fmt(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def cmd_demo(args: argparse.Namespace) -> int:
    from aheadcover.demo import run_demo

    prog = Progress("demo", not args.quiet)
    data = run_demo(Path(args.out), cell_m=args.cell, progress=prog)
    prog.done()
    lines = [f"demo written to {args.out}/"]
    for row in data["runs"]:
        lines.append(f"  {row['planner']:>10} at {row['uav_speed_mps']:5.1f} m/s: "
                     f"{100 * row['coverage_fraction']:7.3f} % seen in time, "
                     f"UAV {row['uav_distance_m']:7.0f} m")
    ms = data["min_speed"]
    lines.append(f"  minimum Conformal speed on {data['route']}: {ms['min_uav_speed_mps']:.2f} m/s "
                 f"(bounds {ms['lower_bound_mps']:.0f}–{ms['upper_bound_mps']:.0f} m/s)")
    lines.append("  files: " + ", ".join(data["files"]))
    _emit(args, _clean(data), "\n".join(lines))
    return 0


# ---------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="aheadcover",
                description="Plan where a UAV must fly so the terrain ahead of a moving ground "
                            "vehicle is seen before the vehicle gets there.")
    p.add_argument("--version", action="version", version=f"aheadcover {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("route", help="make a route file (straight, arc, s-curve, spiral, random, "
                                     "thesis)",
                       description="Write a route as GeoJSON (exact pieces + LineString) or CSV.")
    r.add_argument("kind", choices=("straight", "arc", "s-curve", "spiral", "random", "thesis"))
    r.add_argument("--out", required=True, metavar="FILE", help="output .geojson or .csv")
    r.add_argument("--length", type=_positive("length"), default=2000.0, metavar="M",
                   help="route length [m] (default 2000)")
    r.add_argument("--radius", type=_positive("radius"), default=None, metavar="R",
                   help="arc radius [m] (arc, s-curve; default 200)")
    r.add_argument("--angle-deg", type=float, default=90.0, help="arc turning angle [deg]; "
                                                                 "negative turns right")
    r.add_argument("--turn-deg", type=_positive("turn-deg"), default=90.0,
                   help="turning per arc of an s-curve [deg] (default 90)")
    r.add_argument("--lead-in", type=_nonneg("lead-in"), default=200.0,
                   help="straight before the first curve [m] (default 200)")
    r.add_argument("--start-radius", type=_positive("start-radius"), default=1000.0,
                   help="spiral start radius [m]")
    r.add_argument("--end-radius", type=_positive("end-radius"), default=200.0,
                   help="spiral end radius [m]")
    r.add_argument("--max-curvature", type=_float_range("max-curvature", 1e-9, 1.0),
                   default=1 / 200,
                   help="random route curvature bound [1/m], at most 1 (default 1/200)")
    r.add_argument("--seed", type=_int_range("seed", 0, MAX_SEED), default=0,
                   help="random seed, 0 to 2^32-1 (default 0)")
    r.add_argument("--name", default=None,
                   help="thesis route name: straight, r200…r1000, random, spiral")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=cmd_route)

    c = sub.add_parser("cover", help="plan and simulate one run on a known route",
                       description="Plan a UAV path over the corridor and simulate which cells "
                                   "are seen before the deadline passes them.")
    _add_corridor_args(c, uav_speed=True)
    c.add_argument("--plot", metavar="PNG", help="write a coverage figure (PNG or SVG)")
    c.add_argument("--plan-out", metavar="CSV", help="write the flown plan: t_s,x_m,y_m,heading_rad")
    _add_mission_args(c, required=False)
    c.set_defaults(func=cmd_cover)

    an = sub.add_parser("animate", help="GIF of a run: vehicle, deadline, footprint, cells",
                        description="Plan and simulate like cover, then write an animated GIF of "
                                    "cells turning seen (dark) or expired (light).")
    _add_corridor_args(an, uav_speed=True)
    an.add_argument("--out", required=True, metavar="GIF", help="output .gif")
    an.add_argument("--frames", type=_int_range("frames", 1, MAX_FRAMES), default=80,
                    help=f"frames, 1-{MAX_FRAMES} (default 80)")
    an.add_argument("--fps", type=_positive("fps"), default=12.0, help="frames per second")
    an.set_defaults(func=cmd_animate, cell=4.0)

    e = sub.add_parser("export", help="write a plan CSV as a mission an autopilot accepts",
                       description="Turn a plan CSV (local metres about --origin, as written by "
                                   "cover --plan-out) into a QGroundControl .plan, a MAVLink "
                                   "QGC WPL 110 file, GeoJSON, KML or CSV in WGS84.")
    e.add_argument("--plan", required=True, metavar="CSV", help="plan CSV: t_s,x_m,y_m,heading_rad")
    e.add_argument("--out", required=True, metavar="FILE", help="output file")
    e.add_argument("--format", choices=("qgc-plan", "wpl", "geojson", "kml", "csv"), default=None,
                   help="default: from the extension (.plan, .waypoints, .geojson, .kml, .csv)")
    _add_mission_args(e, required=True)
    e.add_argument("--json", action="store_true")
    e.set_defaults(func=cmd_export)

    m = sub.add_parser("min-speed", help="smallest UAV speed for full coverage, with the bounds",
                       description="Bisect the UAV speed until the planner covers the required "
                                   "fraction of cells; report the bounds w/f·v_gv and 2w/f·v_gv.")
    _add_corridor_args(m, uav_speed=False)
    m.add_argument("--required-coverage", type=_fraction, default=0.995, metavar="FRAC",
                   help="fraction of cells that must be seen in time (default 0.995, the "
                        "thesis's own Table 3.2 convention; 1 = every cell)")
    m.add_argument("--tolerance", default=0.05,
                   type=_float_range("tolerance", MIN_TOLERANCE_MPS, MAX_TOLERANCE_MPS),
                   help=f"speed tolerance [m/s], {MIN_TOLERANCE_MPS:g} to {MAX_TOLERANCE_MPS:g} "
                        "(default 0.05)")
    m.add_argument("--max-speed", type=_positive("max-speed"), default=None,
                   help="give up above this speed [m/s] (default 4·2w/f·v_gv)")
    m.add_argument("--plot", metavar="PNG", help="write coverage against speed")
    m.set_defaults(func=cmd_min_speed)

    b = sub.add_parser("bounds", help="closed-form and numeric speed bounds (ch. 3, ch. 4)",
                       description="known: w/f·v_gv and 2w/f·v_gv; predictive: the deadline-set "
                                   "radii and UAV speeds of ch. 4.")
    b.add_argument("which", choices=("known", "predictive"))
    b.add_argument("--width", type=_positive("width"), required=True, help="corridor width w [m]")
    b.add_argument("--footprint", type=_positive("footprint"), required=True,
                   help="footprint side f [m]")
    b.add_argument("--gv-speed", type=_positive("gv-speed"), required=True,
                   help="vehicle speed [m/s]")
    b.add_argument("--d-map", type=_positive("d-map"), default=None,
                   help="map distance [m] (predictive)")
    b.add_argument("--rho", type=_positive("rho"), default=None,
                   help="vehicle minimum turning radius [m] (predictive)")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bounds)

    sl = sub.add_parser("selective", help="obstacles -> hidden regions -> OPTW graph -> flown "
                                          "plan (ch. 5)",
                        description="world: a random world of buildings with an RRT* route "
                                    "(ch. 5.5); graph: the hidden regions of its corridor, sweep "
                                    "lines with time windows, and the OPTW graph (ch. 5.2-5.3); "
                                    "plan: solve the graph (optimal, exact-dnc, dnc30, dnc50; "
                                    "ch. 5.4), fly the tour with Dubins transits and waits, and "
                                    "simulate the hidden cells covered in time (ch. 5.5).")
    sl.add_argument("which", choices=("world", "graph", "plan"))
    sl.add_argument("--obstacles", type=_int_range("obstacles", 0, MAX_OBSTACLES), default=50,
                    help=f"world: number of obstacles, 0-{MAX_OBSTACLES} (default 50; thesis "
                         "20-100)")
    sl.add_argument("--seed", type=_int_range("seed", 0, MAX_SEED), default=0,
                    help="world and RRT* seed, 0 to 2^32-1 (default 0)")
    sl.add_argument("--no-route", action="store_true", help="world: do not plan the RRT* route")
    sl.add_argument("--world", metavar="FILE", help="graph: world GeoJSON")
    sl.add_argument("--out", metavar="FILE", help="world: GeoJSON out (required); graph: JSON out")
    sl.add_argument("--cell", type=_positive("cell"), default=5.0, help="cell size [m] (default 5)")
    sl.add_argument("--width", type=_positive("width"), default=200.0,
                    help="corridor width [m] (default 200)")
    sl.add_argument("--d", type=_positive("d"), default=300.0,
                    help="observation distance ahead of the vehicle [m] (default 300)")
    sl.add_argument("--footprint", type=_positive("footprint"), default=25.0,
                    help="UAV footprint [m] (default 25)")
    sl.add_argument("--gv-speed", type=_positive("gv-speed"), default=1.0,
                    help="vehicle speed [m/s] (default 1)")
    sl.add_argument("--uav-speed", type=_positive("uav-speed"), default=5.0,
                    help="UAV speed [m/s] (default 5)")
    sl.add_argument("--step", type=_positive("step"), default=5.0,
                    help="visibility sampling step along the route [m] (default 5)")
    sl.add_argument("--visibility", choices=("builtin", "cgal"), default="builtin",
                    help="visibility solver: the built-in exact sweep (default) or CGAL "
                         "(needs the 'cgal' extra, pyvispoly; Linux)")
    sl.add_argument("--cutoff", choices=("close", "open"), default="close",
                    help="hidden if unseen before the close time (default) or the open time")
    sl.add_argument("--hull", choices=("convex", "concave"), default="convex")
    sl.add_argument("--windows", choices=("thesis", "directed"), default="thesis",
                    help="time windows as printed (5.3.1) or exact per direction of flight")
    sl.add_argument("--travel", choices=("straight", "dubins"), default="straight")
    sl.add_argument("--turn-radius", type=_positive("turn-radius"), default=1.0,
                    help="Dubins turn radius [m] (default 1, as the thesis)")
    sl.add_argument("--plot", metavar="PNG", help="graph: write the Fig. 5.5-style figure; "
                                                  "plan: hidden cells covered/missed, lines "
                                                  "and UAV path")
    sl.add_argument("--graph", metavar="FILE", help="plan: solve this graph JSON (from 'selective "
                                                    "graph --out') instead of rebuilding it")
    sl.add_argument("--method", default="optimal",
                    choices=("optimal", "exact-dnc", "dnc30", "dnc50"),
                    help="plan: OPTW method (default optimal)")
    sl.add_argument("--time-limit", type=_positive("time-limit"), default=1000.0,
                    help="plan: time limit of the whole command [s]; the solver gets what "
                         "building the graph leaves (default 1000, the thesis's solver budget)")
    sl.add_argument("--backend", default="highs",
                    help="plan: OPTW backend: highs (default), cpsat, dp, gurobi (if installed), heuristic")
    sl.add_argument("--animate", metavar="GIF", help="plan: write a GIF of the flight")
    sl.add_argument("--frames", type=_int_range("frames", 1, MAX_FRAMES), default=60,
                    help=f"plan: GIF frames, 1-{MAX_FRAMES} (default 60)")
    sl.add_argument("--plan-out", metavar="CSV",
                    help="plan: write the flown plan: t_s,x_m,y_m,heading_rad")
    sl.add_argument("--geo", action="store_true",
                    help="graph: the world file is WGS84 GeoJSON (lon, lat); projected to a local "
                         "frame at --origin (default: the file's recorded origin or first point)")
    sl.add_argument("--origin", metavar="LAT,LON", help="local origin for --geo")
    sl.add_argument("--json", action="store_true")
    sl.add_argument("--quiet", action="store_true")
    sl.set_defaults(func=cmd_selective)

    ow = sub.add_parser("optw", help="solve an orienteering problem with time windows",
                        description="Solve an OPTW instance: the Righini–Salani / Cordeau text "
                                    "format of the benchmark sets, an OPTWInstance JSON, or a "
                                    "graph written by 'selective graph --out'.")
    ow.add_argument("action", choices=("solve",))
    ow.add_argument("file", metavar="FILE")
    ow.add_argument("--format", choices=OPTW_FORMATS, default="auto",
                    help="default: JSON for .json, else the benchmark text format")
    ow.add_argument("--backend", choices=("highs", "cpsat", "gurobi", "heuristic", "dp"),
                    default="highs", help="solver (default HiGHS; dp: labelling DP)")
    ow.add_argument("--method", default=None,
                    help="formulation / algorithm: strong (default) or thesis for the MILPs, "
                         "circuit for CP-SAT, dssr (default) or hybrid for dp, lns (default) "
                         "or ils for the heuristic")
    ow.add_argument("--time-limit", type=_positive("time-limit"), default=60.0, metavar="S",
                    help="wall-clock limit of the whole command, reading and pre-solve included [s] "
                         "(default 60)")
    ow.add_argument("--threads", type=_int_range("threads", 1, MAX_WORKERS), default=2,
                    help=f"solver threads, 1-{MAX_WORKERS} (default 2)")
    ow.add_argument("--seed", type=_int_range("seed", 0, MAX_SEED), default=0,
                    help="random seed of the heuristics, 0 to 2^32-1 (default 0)")
    ow.add_argument("--json", action="store_true")
    ow.add_argument("--quiet", action="store_true")
    ow.set_defaults(func=cmd_optw)

    from aheadcover.experiments.runner import EXECUTORS
    from aheadcover.experiments.sweeps import SWEEPS

    sw = sub.add_parser("sweep", help="many trials: local processes or a Dask cluster, resumable",
                        description="Run an experiment's trials and store one row per finished "
                                    "trial in SQLite; re-running skips finished trials "
                                    "(docs/distributed.md).")
    sw.add_argument("experiment", choices=tuple(SWEEPS))
    sw.add_argument("--trials", type=_int_range("trials", 1, MAX_TRIALS), default=None,
                    help=f"number of trials (seeds), 1-{MAX_TRIALS:,}")
    sw.add_argument("--store", default="results.sqlite", help="SQLite store (default "
                                                              "results.sqlite)")
    sw.add_argument("--executor", choices=tuple(EXECUTORS), default="local")
    sw.add_argument("--workers", type=_int_range("workers", 1, MAX_WORKERS), default=None,
                    help=f"local worker processes, 1-{MAX_WORKERS}")
    sw.add_argument("--scheduler", default=None, metavar="ADDR",
                    help="Dask scheduler address, e.g. tcp://host:8786 (with --executor dask)")
    sw.add_argument("--retry-failed", action="store_true", help="re-run trials that failed")
    sw.add_argument("--time-limit", type=_positive("time-limit"), default=None, metavar="S",
                    help="wall-clock limit per trial [s]")
    sw.add_argument("--no-time-limit", action="store_true", help="no per-trial limit")
    sw.add_argument("--solver-time-limit", type=_positive("solver-time-limit"), default=None,
                    metavar="S", help="solver time limit inside each trial [s]")
    sw.add_argument("--set", action="append", default=None, metavar="KEY=VALUE",
                    help="override an experiment parameter (repeatable)")
    sw.add_argument("--first-seed", type=_int_range("first-seed", 0, MAX_SEED), default=0,
                    help="seed of the first trial; trial k uses first-seed + k (default 0)")
    sw.add_argument("--out", default=None, help="also write the reduced table here")
    sw.add_argument("--tls-ca-file", default=None)
    sw.add_argument("--tls-cert", default=None)
    sw.add_argument("--tls-key", default=None)
    sw.add_argument("--json", action="store_true")
    sw.add_argument("--quiet", action="store_true")
    sw.set_defaults(func=cmd_sweep)

    rs = sub.add_parser("results", help="show or export a sweep's stored rows")
    rs.add_argument("which", choices=("show", "export"))
    rs.add_argument("experiment", nargs="?", default=None)
    rs.add_argument("--store", default="results.sqlite")
    rs.add_argument("--out", default=None, help="export: output file")
    rs.add_argument("--format", choices=("csv", "parquet"), default="csv")
    rs.add_argument("--status", default=None, help="export only rows with this status")
    rs.add_argument("--json", action="store_true")
    rs.set_defaults(func=cmd_results)

    from aheadcover.experiments.registry import REGISTRY

    rp = sub.add_parser("reproduce", help="a thesis table or figure (" + ", ".join(REGISTRY) + ")",
                        description="Reproduce a table or figure of the thesis; writes CSV and PNG "
                                    "to --out (default out/NAME).")
    rp.add_argument("name", choices=tuple(REGISTRY))
    rp.add_argument("--out", default=None, metavar="DIR", help="output folder (default out/NAME)")
    rp.add_argument("--cell", type=_positive("cell"), default=None,
                    help="simulation cell size [m] (default per entry: 2 for ch. 3 - the "
                         "thesis-quality run: 1 -, 10 for ch. 4, 5 for ch. 5)")
    rp.add_argument("--trials", type=_int_range("trials", 1, MAX_TRIALS), default=None,
                    help="ch. 5 entries: trials (random worlds; default 3, thesis 100 / 1000)")
    rp.add_argument("--time-limit", type=_positive("time-limit"), default=None, metavar="S",
                    help="ch. 5 entries: solve budget t_total per method [s] (default 5, "
                         "thesis 1000 / 120)")
    rp.add_argument("--store", default=None, metavar="FILE",
                    help="ch. 5 entries: SQLite result store (default OUT/results.sqlite); "
                         "finished trials are not run again")
    rp.add_argument("--executor", choices=tuple(EXECUTORS), default=None,
                    help="ch. 5 entries: where trials run (default inline)")
    rp.add_argument("--workers", type=_int_range("workers", 1, MAX_WORKERS), default=None,
                    help=f"ch. 5 entries: worker processes, 1-{MAX_WORKERS}")
    rp.add_argument("--set", action="append", default=None, metavar="KEY=VALUE",
                    help="ch. 5 entries: override a trial parameter, e.g. obstacles_max=40")
    rp.add_argument("--json", action="store_true")
    rp.add_argument("--quiet", action="store_true")
    rp.set_defaults(func=cmd_reproduce)

    ru = sub.add_parser("run", help="run a TOML scenario file (every CLI flag is a key)",
                        description="Run the command a scenario file describes; keys are the "
                                    "command's flags with dashes as underscores.")
    ru.add_argument("scenario", metavar="FILE", help="scenario .toml")
    ru.set_defaults(func=cmd_run)
    it = sub.add_parser("init", help="write a commented example scenario (and its route)")
    it.add_argument("--out", default="scenario.toml", help="scenario file to write")
    it.add_argument("--force", action="store_true", help="overwrite existing files")
    it.add_argument("--json", action="store_true")
    it.set_defaults(func=cmd_init)

    d = sub.add_parser("demo", help="end-to-end demo on embedded defaults (the main job)",
                       description="Make the thesis's r200 route, plan it with Conformal and the "
                                   "lawn mower, simulate, search the minimum speed, and write a "
                                   "summary, figures and the plan to an output folder.")
    d.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    d.add_argument("--cell", type=_positive("cell"), default=2.0, help="cell size [m] (default 2)")
    d.add_argument("--json", action="store_true")
    d.add_argument("--quiet", action="store_true")
    d.set_defaults(func=cmd_demo)
    _finish_options(p)
    return p


def _one_line_warnings(message: Any, category: Any, filename: str, lineno: int,
                       file: Any = None, line: Any = None) -> None:
    sys.stderr.write(f"aheadcover: warning: {_one_line(message)}\n")


class Terminated(KeyboardInterrupt):
    """SIGTERM (what ``timeout``, Slurm and ``docker stop`` send), raised where the program is,
    like Ctrl-C: every cleanup and resume path for Ctrl-C also runs for it."""


def _terminate_like_ctrl_c() -> Any:
    """Make SIGTERM raise :class:`Terminated` in the main thread; returns the old handler."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum: int, frame: Any) -> None:
        raise Terminated()

    try:
        return signal.signal(signal.SIGTERM, handler)
    except (ValueError, OSError):  # pragma: no cover - not the main interpreter
        return None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    warnings.showwarning = _one_line_warnings
    previous = _terminate_like_ctrl_c()
    args.started = time.monotonic()  # a time limit covers the whole command
    try:
        with memory_limit(getattr(args, "max_memory", None)):
            return int(args.func(args))
    except AheadcoverError as exc:
        sys.stderr.write(f"aheadcover: error: {_one_line(exc)}\n")
        return exc.exit_code
    except Terminated:
        sys.stderr.write("aheadcover: terminated (SIGTERM); finished work is kept\n")
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        sys.stderr.write("aheadcover: interrupted\n")
        return 130
    except Exception as exc:
        sys.stderr.write(f"aheadcover: internal error: {type(exc).__name__}: {_one_line(exc)} "
                         "(please report this with the command you ran)\n")
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
