"""Known-route commands (ch. 3 and beyond): route, cover, animate, export, min-speed, bounds."""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from aheadcover.cli.common import (
    Progress,
    add_output_options,
    clean,
    emit,
    float_range,
    fraction,
    int_range,
    nonneg,
    positive,
)
from aheadcover.cli.view import add_view_args, check_view_args, write_views, wrote_text
from aheadcover.errors import ParameterError
from aheadcover.limits import MAX_FRAMES, MAX_SEED, MAX_TOLERANCE_MPS, MAX_UAVS, MIN_TOLERANCE_MPS
from aheadcover.plans.registry import PLANNERS as _PLANNER_NAMES

if TYPE_CHECKING:
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.io.frame import LocalFrame

__all__ = ["PLANNERS", "KnownRouteInputs", "add_parsers", "load_inputs"]

PLANNERS = tuple(_PLANNER_NAMES)  # the CLI's choices: aheadcover.plans.registry


# ---------------------------------------------------------------------- shared options
def add_corridor_args(p: argparse.ArgumentParser, uav_speed: bool) -> None:
    """The corridor, camera, planner and output options of the known-route commands."""
    p.add_argument("--route", required=True, metavar="FILE",
                   help="route file: GeoJSON LineString (WGS84 lon/lat, RFC 7946, unless "
                        "marked as local metres as aheadcover writes them), CSV with header "
                        "lat,lon (WGS84) or x_m,y_m (local metres), .gpx or .kml (WGS84)")
    p.add_argument("--width", type=positive("width"), required=True, metavar="W",
                   help="corridor width w [m]")
    p.add_argument("--footprint", type=positive("footprint"), default=None, metavar="F",
                   help="UAV camera footprint side f [m] (square); or give --altitude with "
                        "--hfov/--vfov or --sensor")
    p.add_argument("--gv-speed", type=positive("gv-speed"), required=True, metavar="V",
                   help="ground-vehicle speed v_gv [m/s]")
    if uav_speed:
        p.add_argument("--uav-speed", type=positive("uav-speed"), required=True, metavar="U",
                       help="UAV speed [m/s]")
    p.add_argument("--planner", choices=PLANNERS, default="conformal",
                   help="conformal: Algorithm 1 online (default); trimmed: Algorithm 1 with "
                        "partial traversals where the corridor is already covered and the "
                        "corridor edge flown between them (same window; needs less speed on "
                        "every route tried); refined: the trimmed plan with tooth tips "
                        "raised online wherever the swaths already flown or known still see "
                        "every cell in time (same window; the plan depends on the UAV speed; "
                        "live, each decision uses the route known 3 s before: min-speed "
                        "--live gives its speed); "
                        "lawnmower: static boustrophedon over the corridor's bounding strip")
    p.add_argument("--d-map", type=nonneg("d-map"), default=500.0, metavar="D",
                   help="map distance from vehicle to deadline [m] (default 500)")
    p.add_argument("--cell", type=positive("cell"), default=1.0, metavar="C",
                   help="simulation cell size [m] (default 1)")
    p.add_argument("--lookahead", type=nonneg("lookahead"), default=None, metavar="L",
                   help="route known beyond the deadline [m] (default 2·footprint)")
    p.add_argument("--startup-delay", type=nonneg("startup-delay"), default=None, metavar="S",
                   help="time before the deadline starts to move [s] (default f/v_gv, as the thesis)")
    p.add_argument("--orientation", choices=("heading", "north"), default="heading",
                   help="footprint aligned with the UAV heading (default) or north-up")
    p.add_argument("--start-side", choices=("left", "right"), default="left",
                   help="side of the corridor the first traversal starts from (default left)")
    p.add_argument("--turn-radius", type=positive("turn-radius"), default=None, metavar="R",
                   help="fly the plan's transits as Dubins paths of this minimum turning radius "
                        "[m] (thesis 6.4.1); default: turn on the spot")
    p.add_argument("--uavs", type=int_range("uavs", 1, MAX_UAVS), default=1, metavar="K",
                   help="number of UAVs at the same speed, each flying Conformal on one of K "
                        f"equal lanes (thesis 6.2.1; conformal planner only; 1-{MAX_UAVS}; "
                        "default 1)")
    p.add_argument("--tracking-error", type=nonneg("tracking-error"), default=0.0, metavar="D",
                   help="largest distance the UAV may stray from its plan [m]: plan and judge "
                        "with the effective footprint f - D (thesis 6.1.1)")
    p.add_argument("--geo", action="store_true",
                   help="read the route file as WGS84 even if it is marked as local metres "
                        "(WGS84 files are detected: GeoJSON, CSV lat,lon, .gpx, .kml); a WGS84 "
                        "route is planned in a local frame at --origin (default: the origin "
                        "the file records, else its first point); default off")
    _add_geo_args(p, required=False)
    from aheadcover.io.camera import SENSOR_PRESETS

    p.add_argument("--hfov", type=positive("hfov"), default=None, metavar="DEG",
                   help="camera horizontal field of view [deg] (with --altitude: sets f)")
    p.add_argument("--vfov", type=positive("vfov"), default=None, metavar="DEG",
                   help="camera vertical field of view [deg]")
    p.add_argument("--sensor", choices=tuple(SENSOR_PRESETS), default=None,
                   help="camera preset (with --altitude: sets f)")
    add_output_options(p)


def _add_geo_args(p: argparse.ArgumentParser, required: bool) -> None:
    p.add_argument("--origin", metavar="LAT,LON[,ALT]", required=required,
                   help="WGS84 position of the local origin (x east, y north) [deg, deg, m AMSL]")
    p.add_argument("--altitude", type=positive("altitude"), default=None, metavar="A",
                   required=required, help="flight altitude above ground/home [m]")


#: The ``--vehicle`` names: the mission builder's ``VEHICLE_TYPES`` spelt as options are
#: (``fixed-wing`` for ``fixed_wing``; the parser does not import the builder, a test checks
#: that the two lists agree).
VEHICLES = ("multirotor", "fixed-wing")


def mission_vehicle(option: str) -> str:
    """The mission builder's name of the ``--vehicle`` choice ``option``."""
    return option.replace("-", "_")


def _add_mission_args(p: argparse.ArgumentParser, required: bool) -> None:
    if required:  # export: the plan CSV may record its origin
        p.add_argument("--origin", metavar="LAT,LON[,ALT]", default=None,
                       help="WGS84 position of the plan's local origin [deg, deg, m AMSL] "
                            "(default: the origin the plan CSV records; refused if it differs)")
        p.add_argument("--altitude", type=positive("altitude"), default=None, metavar="A",
                       required=True, help="flight altitude above ground/home [m]")
    else:
        p.add_argument("--mission-out", metavar="FILE",
                       help="also write the plan as a mission (.plan, .waypoints, .geojson, .kml); "
                            "needs --altitude and --origin (or a WGS84 route)")
    if required:
        p.add_argument("--footprint", type=positive("footprint"), default=None, metavar="F",
                       help="the camera's footprint side f along track [m], for --overlap")
    p.add_argument("--vehicle", choices=VEHICLES, default="multirotor",
                   help="waits as hold time (multirotor) or loiter time (fixed wing); the "
                        "mission's speeds are checked against what its autopilots fly (default "
                        "multirotor)")
    p.add_argument("--overlap", type=float_range("overlap", 0.0, 0.95), default=None,
                   metavar="P", help="trigger the camera every f·(1 − P) m over the sweeps "
                                     "(DO_SET_CAM_TRIGG_DIST; P the forward overlap in [0, 0.95]; "
                                     "default 0 when a camera is described by --sensor or "
                                     "--hfov/--vfov, else no triggers)")
    p.add_argument("--trigger-over", choices=("survey", "sweeps"), default="survey",
                   help="where the camera triggers: survey = from the first sweep to the last, "
                        "transits included (two camera items in all; default); sweeps = over "
                        "the sweeps only (two camera items per sweep)")
    p.add_argument("--max-chord-error", type=positive("max-chord-error"), default=None,
                   metavar="M", help="largest distance of the planned path from the waypoint legs "
                                     "[m] (default 1)")


# ---------------------------------------------------------------------- inputs and outputs
@dataclass(frozen=True)
class KnownRouteInputs:
    """What the known-route options describe, resolved once.

    The corridor to plan, the local frame of a WGS84 route (None for a route in local metres),
    the flight altitude [m] and the camera's footprint [m].
    """

    corridor: Corridor
    frame: LocalFrame | None
    altitude_m: float | None
    #: the camera's footprint [m]; the corridor's is smaller by a tracking error (6.1.1)
    camera_footprint_m: float | None = None


def trigger_distance(args: argparse.Namespace, footprint_m: float | None,
                     altitude_m: float | None) -> float | None:
    """The camera trigger distance of ``--overlap`` and the camera options [m], or None.

    A camera described (``--sensor``, ``--hfov``/``--vfov``) at ``altitude_m``: its along-track
    footprint × (1 − overlap), overlap 0 by default. Else ``--overlap`` with ``footprint_m``.
    """
    from aheadcover.io.camera import resolve_camera

    overlap = args.overlap
    camera = resolve_camera(getattr(args, "hfov", None), getattr(args, "vfov", None),
                            getattr(args, "sensor", None))
    if camera is not None and altitude_m is not None:
        return camera.trigger_distance_m(altitude_m, overlap or 0.0)
    if overlap is None:
        return None
    if footprint_m is None:
        raise ParameterError("--overlap needs the footprint: give --footprint (or a camera with "
                             "--sensor or --hfov/--vfov and --altitude)")
    return float(footprint_m * (1.0 - overlap))


def _export(plan: Any, args: argparse.Namespace, path: str, fmt: str | None = None, *,
            frame: LocalFrame | None = None, altitude_m: float | None = None,
            trigger_m: float | None = None) -> dict[str, Any]:
    """Write ``plan`` as a mission at ``path``; returns its summary for the output.

    ``frame`` and ``altitude_m`` default to ``--origin`` and ``--altitude``; ``trigger_m``: the
    camera trigger distance (None: no camera items).
    """
    from aheadcover.io.frame import LocalFrame
    from aheadcover.io.missions import MissionOptions, export_mission

    if frame is None and args.origin is not None:
        frame = LocalFrame.parse(args.origin)
    altitude = altitude_m if altitude_m is not None else args.altitude
    if frame is None or altitude is None:
        raise ParameterError("writing a mission needs --altitude and --origin LAT,LON (or a "
                             "WGS84 route, or a plan CSV that records its origin)")
    opts: dict[str, Any] = {"vehicle": mission_vehicle(args.vehicle), "camera_trigger_m": trigger_m,
                            "camera_span": getattr(args, "trigger_over", "survey")}
    if args.max_chord_error is not None:
        opts["max_chord_error_m"] = args.max_chord_error
    mission = export_mission(plan, frame, path, fmt, altitude_m=altitude,
                             options=MissionOptions(**opts))
    return {"mission_out": str(path), **mission.summary()}


def load_inputs(args: argparse.Namespace) -> KnownRouteInputs:
    """The corridor, frame and altitude of the known-route options.

    The options read: camera, route file, tracking error, start-up delay.
    """
    from aheadcover.geometry.corridor import Corridor
    from aheadcover.io.camera import resolve_camera, resolve_footprint
    from aheadcover.io.routes import read_route, route_file_is_wgs84

    camera = resolve_camera(args.hfov, args.vfov, args.sensor)
    altitude, footprint = resolve_footprint(camera, args.altitude, args.footprint)
    frame = None
    if args.geo or route_file_is_wgs84(args.route):
        from aheadcover.io.frame import LocalFrame
        from aheadcover.io.geodetic import read_geo_route

        origin = LocalFrame.parse(args.origin) if args.origin else None
        route, frame = read_geo_route(args.route, origin)
    else:
        route = read_route(args.route)
    route.check_curvature(args.width)
    f = footprint
    if args.tracking_error:
        from aheadcover.theory.known import effective_footprint

        f = effective_footprint(footprint, args.tracking_error)
    delay = args.startup_delay if args.startup_delay is not None else footprint / args.gv_speed
    corridor = Corridor(route, args.width, args.gv_speed, f, d_map_m=args.d_map,
                        startup_delay_s=delay)
    return KnownRouteInputs(corridor, frame, altitude, footprint)


def make_planner_of(args: argparse.Namespace) -> Any:
    """The planner the ``--planner``, ``--uavs``, ``--turn-radius``, … options describe."""
    from aheadcover.plans.registry import make_planner

    return make_planner(args.planner, uavs=getattr(args, "uavs", 1),
                        turn_radius_m=getattr(args, "turn_radius", None),
                        start_side=args.start_side,
                        lookahead_m=getattr(args, "lookahead", None))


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
    frame = None
    if args.origin:
        from aheadcover.io.frame import LocalFrame

        frame = LocalFrame.parse(args.origin)
    write_route(route, args.out, frame)
    data = {"kind": kind, "out": str(args.out), "length_m": route.length_m,
            "pieces": route.path.n_pieces, "max_curvature_per_m": route.max_abs_curvature(),
            "crs": "local metres" if frame is None else "WGS84",
            "origin": None if frame is None else [frame.lat0_deg, frame.lon0_deg, frame.alt0_m]}
    where = ("in local metres" if frame is None else
             f"WGS84, origin {frame.lat0_deg:.6f},{frame.lon0_deg:.6f}")
    emit(args, clean(data), f"wrote {args.out}: {kind} route, {route.length_m:.1f} m, "
                            f"max curvature {route.max_abs_curvature():.4g} 1/m, {where}")
    return 0


def cmd_cover(args: argparse.Namespace) -> int:
    from aheadcover.coverage import cover
    from aheadcover.plans.plan import TeamPlan

    check_view_args(args)
    inputs = load_inputs(args)
    corridor = inputs.corridor
    prog = Progress("simulating", not args.quiet)
    result = cover(corridor, make_planner_of(args), args.uav_speed, cell_m=args.cell,
                   orientation=args.orientation, progress=prog)
    plan = result.plan
    prog.done()
    data = result.summary()
    data["route_length_m"] = corridor.length_m
    data["curvature_violations"] = len(corridor.route.curvature_violations(args.width))
    plans = plan.plans if isinstance(plan, TeamPlan) else (plan,)  # one per UAV
    if args.plan_out:
        from aheadcover.io.plans import write_plan_csv

        outs = _per_uav(args.plan_out, len(plans))
        frame = inputs.frame
        if frame is None and args.origin is not None:
            from aheadcover.io.frame import LocalFrame

            frame = LocalFrame.parse(args.origin)
        data["plan_rows"] = sum(write_plan_csv(p, o, frame=frame)
                                for p, o in zip(plans, outs, strict=True))
        data["plan_out"] = outs[0] if len(outs) == 1 else outs
    if args.plot:
        from aheadcover.plotting.coverage import plot_coverage

        plot_coverage(result, path=args.plot, frame=inputs.frame)
        data["plot"] = str(args.plot)
    if args.mission_out:
        outs = _per_uav(args.mission_out, len(plans))
        trig = trigger_distance(args, args.footprint or inputs.corridor.footprint_m,
                                inputs.altitude_m or args.altitude)
        missions = [_export(p, args, o, frame=inputs.frame, altitude_m=inputs.altitude_m,
                            trigger_m=trig) for p, o in zip(plans, outs, strict=True)]
        for m in missions:
            m["start"] = _start_timing(inputs.corridor, plans[0])
        data["mission"] = missions[0] if len(missions) == 1 else missions
    _write_known_views(args, inputs, result, data)
    text = (f"{data['planner']} at {data['uav_speed_mps']:g} m/s: "
            f"{100 * data['coverage_fraction']:.3f} % of {data['cells_total']:,} cells seen in time "
            f"({data['cells_expired']:,} expired, {data['cells_unseen']:,} never seen); "
            f"UAV flew {data['uav_distance_m']:.0f} m (waited {data['uav_wait_s']:.1f} s), "
            f"vehicle {data['gv_distance_m']:.0f} m")
    emit(args, clean(data), text + _cover_context(args, inputs, data) + wrote_text(data))
    return 0


def _write_known_views(args: argparse.Namespace, inputs: KnownRouteInputs, result: Any,
                       data: dict[str, Any], what: str = "cover") -> None:
    """``--run-out`` / ``--view-out`` of a known-route run."""
    from aheadcover.viewer.scene import known_scene

    c = inputs.corridor
    notes = [f"route {Path(args.route).name}, {c.length_m:.0f} m", f"width {c.width_m:g} m",
             f"footprint {c.footprint_m:g} m", f"vehicle {c.gv_speed_mps:g} m/s",
             f"d_map {c.d_map_m:g} m", f"cells {args.cell:g} m"]
    camera = inputs.camera_footprint_m
    if camera is not None and camera > c.footprint_m:
        notes.append(f"tracking error {args.tracking_error:g} m: planned and judged with the "
                     f"effective footprint {c.footprint_m:g} m of the camera's {camera:g} m")
    title = f"{what}: {result.plan.planner} at {result.plan.speed_mps:.2f} m/s"
    write_views(args, lambda: known_scene(result, frame=inputs.frame, title=title, notes=notes,
                                          camera_footprint_m=camera), data)


def _start_timing(corridor: Any, plan: Any) -> dict[str, float]:
    """When to start a mission relative to the GV (the corridor's clock, t = 0 at P(0))."""
    return {"gv_behind_route_start_m": corridor.d_map_m, "gv_starts_s": corridor.delay_s,
            "gv_speed_mps": corridor.gv_speed_mps,
            "uav_leaves_first_waypoint_s": float(plan.start_time_s[0])}


def _cover_context(args: argparse.Namespace, inputs: KnownRouteInputs, data: dict[str, Any]
                   ) -> str:
    """What the text output adds below the result: where it is, the footprint, files written."""
    lines: list[str] = []
    if args.footprint is None:
        lines.append(f"footprint {inputs.corridor.footprint_m:.1f} m from the camera at "
                     f"{inputs.altitude_m:g} m")
    if inputs.frame is not None:
        lines.append(f"local frame origin {inputs.frame.lat0_deg:.6f},{inputs.frame.lon0_deg:.6f}")
    for key, what in (("plan_out", "plan CSV"), ("plot", "figure")):
        if key in data:
            paths = data[key] if isinstance(data[key], list) else [data[key]]
            lines.append(f"wrote {what}: {', '.join(map(str, paths))}")
    if "mission" in data:
        missions = data["mission"] if isinstance(data["mission"], list) else [data["mission"]]
        lines.append("wrote mission: " + ", ".join(f"{m['mission_out']} ({m['items']} items)"
                                                   for m in missions))
        st = missions[0]["start"]
        lines.append(f"timing: t = 0 when the deadline is at the route's first point — the GV "
                     f"{st['gv_behind_route_start_m']:g} m before it (--d-map), driving off at "
                     f"t = {st['gv_starts_s']:g} s at {st['gv_speed_mps']:g} m/s; the UAV leaves "
                     f"its first waypoint at t = {st['uav_leaves_first_waypoint_s']:.1f} s. A GV "
                     "off this schedule: aheadcover live (docs/guide-live.md)")
        for m in missions:
            lines.extend(f"warning: {n}" for n in m.get("notes", []) if "m/s" in n)
    return "".join(f"\n{line}" for line in lines)


def _per_uav(path: str, n: int) -> list[str]:
    """``path`` for one UAV; ``stem_uav1.ext`` … for a team."""
    if n == 1:
        return [str(path)]
    p = Path(path)
    return [str(p.with_name(f"{p.stem}_uav{k + 1}{p.suffix}")) for k in range(n)]


#: Largest distance between the origin a plan CSV records and an ``--origin`` [m].
MAX_ORIGIN_MISMATCH_M = 1.0


def _origin_distance_m(a: LocalFrame, b: LocalFrame) -> float:
    e, n, _ = a.to_enu(b.lat0_deg, b.lon0_deg)
    return float(math.hypot(float(e), float(n)))


def cmd_export(args: argparse.Namespace) -> int:
    from aheadcover.io.frame import LocalFrame
    from aheadcover.io.plans import read_plan_csv, read_plan_frame

    rows = read_plan_csv(args.plan)
    recorded = read_plan_frame(args.plan)
    frame = recorded
    if args.origin is not None:
        given = LocalFrame.parse(args.origin)
        if recorded is not None:
            apart = _origin_distance_m(recorded, given)
            if apart > MAX_ORIGIN_MISMATCH_M:
                raise ParameterError(
                    f"{args.plan} was planned at origin {recorded.lat0_deg:.6f},"
                    f"{recorded.lon0_deg:.6f}; --origin {args.origin} is {apart / 1000:.3g} km "
                    "from it (LAT,LON swapped?): leave --origin out to use the plan's")
        frame = given
    data = _export(rows, args, args.out, args.format, frame=frame,
                   trigger_m=trigger_distance(args, args.footprint, args.altitude))
    if recorded is not None:
        data["origin_from_plan"] = [recorded.lat0_deg, recorded.lon0_deg]
    emit(args, clean(data), f"wrote {args.out}: {data.get('items', '?')} mission items")
    return 0


def cmd_animate(args: argparse.Namespace) -> int:
    from aheadcover.coverage import cover
    from aheadcover.plotting.animation import animate_coverage, animation_suffix

    animation_suffix(args.out)  # before any work
    corridor = load_inputs(args).corridor
    if args.uavs != 1:
        raise ParameterError("animate shows one UAV; use --uavs 1")
    result = cover(corridor, make_planner_of(args), args.uav_speed, cell_m=args.cell,
                   orientation=args.orientation)
    frames = animate_coverage(result, args.out, frames=args.frames, fps=args.fps)
    data = {"out": str(args.out), "frames": frames, **result.summary()}
    emit(args, clean(data), f"wrote {args.out}: {frames} frames, "
                              f"{100 * data['coverage_fraction']:.2f} % seen in time")
    return 0


def cmd_min_speed(args: argparse.Namespace) -> int:
    from aheadcover.coverage import min_uav_speed
    from aheadcover.simulation.raster import rasterize

    check_view_args(args)
    inputs = load_inputs(args)
    corridor = inputs.corridor
    planner = make_planner_of(args)
    if args.live:
        from aheadcover.plans.base import for_live

        planner = for_live(planner)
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
    if res.min_uav_speed_mps is not None and (args.run_out or args.view_out):
        from aheadcover.coverage import cover

        best = cover(corridor, planner, res.min_uav_speed_mps, raster=raster,
                     orientation=args.orientation)
        _write_known_views(args, inputs, best, data, "min-speed")
    elif args.run_out or args.view_out:
        data["view_skipped"] = "no speed was enough: there is no run to view"
    if res.min_uav_speed_mps is None:
        text = _no_speed_text(planner, corridor, raster, res, args, data)
    else:
        text = (f"{planner.name}: minimum UAV speed {res.min_uav_speed_mps:.2f} m/s "
                f"(covers {100 * res.coverage_fraction:.3f} %, required "
                f"{100 * args.required_coverage:g} %); bounds for 100 %: necessary w/f·v_gv = "
                f"{res.lower_bound_mps:.2f} m/s, sufficient 2w/f·v_gv = {res.upper_bound_mps:.2f} m/s")
    emit(args, clean(data), text + wrote_text(data))
    return 0


def _no_speed_text(planner: Any, corridor: Any, raster: Any, res: Any, args: argparse.Namespace,
                   data: dict[str, Any]) -> str:
    """Why no speed is enough: too slow still, or cells the plan never sees at any speed."""
    from aheadcover.simulation.simulate import simulate

    v_top = res.evaluations[-1][0]
    top = simulate(planner.plan(corridor, v_top), raster, orientation=args.orientation).summary()
    data["at_max_speed"] = {"speed_mps": v_top, "coverage_fraction": top["coverage_fraction"],
                            "cells_expired": top["cells_expired"],
                            "cells_unseen": top["cells_unseen"]}
    text = (f"{planner.name}: no speed up to {v_top:g} m/s covers "
            f"{100 * args.required_coverage:g} % of the cells; at {v_top:g} m/s it sees "
            f"{100 * top['coverage_fraction']:.3f} % in time")
    if top["cells_unseen"] and not top["cells_expired"]:
        n = top["cells_unseen"]
        text += (f" and never sees {n:,} cell{'s' if n != 1 else ''} at any speed (the plan's "
                 f"geometry leaves them out: corridor-edge slivers where the curvature changes, "
                 f"docs/thesis-notes.md §3.3): ask for "
                 f"--required-coverage {math.floor(top['coverage_fraction'] * 1e4) / 1e4:g} or "
                 "less, or try --planner trimmed")
    return text


def cmd_bounds(args: argparse.Namespace) -> int:
    if args.which == "known":
        from aheadcover.theory.known import known_route_speeds

        data: dict[str, Any] = known_route_speeds(args.width, args.footprint, args.gv_speed)
        text = (f"known route: necessary {data['lower_bound_mps']:.3f} m/s (w/f·v_gv), "
                f"sufficient for Conformal {data['upper_bound_mps']:.3f} m/s (2w/f·v_gv)")
    else:
        from aheadcover.theory.predictive import predictive_bounds

        data = predictive_bounds(args.d_map, args.width, args.footprint, args.rho, args.gv_speed)
        text = (f"unknown route: a UAV needs at least {data['necessary_uav_speed_mps']:.1f} m/s "
                f"(proven: deadline set {data['deadline_set_width_m']:.0f} m wide); the gap-free "
                f"arc policy covers at {data['sufficient_uav_speed_mps']:.1f} m/s (simulated, "
                f"not proven). Thesis: (4.5) "
                f"{data['thesis_4_5_necessary_uav_speed_mps']:.1f} m/s (not proven necessary), "
                f"(4.8) {data['thesis_4_8_sufficient_uav_speed_mps']:.1f} m/s (leaves gaps); "
                f"deadline-set radius {data['r_lower_m']:.1f}–{data['r_upper_m']:.1f} m, numeric "
                f"{data['r_exact_min_m']:.1f}–{data['r_exact_max_m']:.1f} m")
    emit(args, clean(data), text)
    return 0


# ---------------------------------------------------------------------- parsers
def _route_parser(sub: Any) -> None:
    r = sub.add_parser("route", help="make a route file (straight, arc, s-curve, spiral, random, "
                                     "thesis)",
                       description="Write a route: GeoJSON (a LineString, with the exact "
                                   "pieces kept for aheadcover), CSV, and with --origin GPX or "
                                   "KML. With --origin the file is WGS84 (GeoJSON as RFC 7946 "
                                   "and every map tool expect it, CSV lat,lon); without, local "
                                   "metres (GeoJSON marked so, CSV x_m,y_m).")
    r.add_argument("kind", choices=("straight", "arc", "s-curve", "spiral", "random", "thesis"))
    r.add_argument("--out", required=True, metavar="FILE",
                   help="output .geojson, .csv, or with --origin .gpx/.kml")
    r.add_argument("--origin", metavar="LAT,LON[,ALT]", default=None,
                   help="WGS84 position of the route's local origin [deg, deg, m]: write WGS84 "
                        "(default: none, local metres)")
    r.add_argument("--length", type=positive("length"), default=2000.0, metavar="M",
                   help="route length [m] (default 2000)")
    r.add_argument("--radius", type=positive("radius"), default=None, metavar="R",
                   help="arc radius [m] (arc, s-curve; default 200)")
    r.add_argument("--angle-deg", type=float, default=90.0, help="arc turning angle [deg]; "
                                                                 "negative turns right (default 90)")
    r.add_argument("--turn-deg", type=positive("turn-deg"), default=90.0,
                   help="turning per arc of an s-curve [deg] (default 90)")
    r.add_argument("--lead-in", type=nonneg("lead-in"), default=200.0,
                   help="straight before the first curve [m] (default 200)")
    r.add_argument("--start-radius", type=positive("start-radius"), default=1000.0,
                   help="spiral start radius [m] (default 1000)")
    r.add_argument("--end-radius", type=positive("end-radius"), default=200.0,
                   help="spiral end radius [m] (default 200)")
    r.add_argument("--max-curvature", type=float_range("max-curvature", 1e-9, 1.0),
                   default=1 / 200,
                   help="random route curvature bound [1/m], at most 1 (default 1/200)")
    r.add_argument("--seed", type=int_range("seed", 0, MAX_SEED), default=0,
                   help="random seed, 0 to 2^32-1 (default 0)")
    r.add_argument("--name", default=None,
                   help="thesis route name: straight, r200…r1000, random, spiral")
    add_output_options(r, quiet=False)
    r.set_defaults(func=cmd_route)


def _cover_parser(sub: Any) -> None:
    c = sub.add_parser("cover", help="plan and simulate one run on a known route",
                       description="Plan a UAV path over the corridor and simulate which cells "
                                   "are seen before the deadline passes them.")
    add_corridor_args(c, uav_speed=True)
    c.add_argument("--plot", metavar="PNG", help="write a coverage figure (PNG or SVG)")
    c.add_argument("--plan-out", metavar="CSV", help="write the flown plan: t_s,x_m,y_m,heading_rad")
    add_view_args(c)
    _add_mission_args(c, required=False)
    c.set_defaults(func=cmd_cover)


def _animate_parser(sub: Any) -> None:
    an = sub.add_parser("animate", help="GIF of a run: vehicle, deadline, footprint, cells",
                        description="Plan and simulate like cover, then write an animated GIF of "
                                    "cells turning seen (dark) or expired (light).")
    add_corridor_args(an, uav_speed=True)
    an.add_argument("--out", required=True, metavar="GIF", help="output .gif")
    an.add_argument("--frames", type=int_range("frames", 1, MAX_FRAMES), default=80,
                    help=f"frames, 1-{MAX_FRAMES} (default 80)")
    an.add_argument("--fps", type=positive("fps"), default=12.0,
                    help="frames per second (default 12)")
    an.set_defaults(func=cmd_animate, cell=4.0)


def _export_parser(sub: Any) -> None:
    e = sub.add_parser("export", help="write a plan CSV as a mission an autopilot accepts",
                       description="Turn a plan CSV (local metres about the origin it records, "
                                   "as written by cover --plan-out, or --origin) into a "
                                   "QGroundControl .plan, a MAVLink QGC WPL 110 file, GeoJSON, "
                                   "KML or CSV in WGS84.")
    e.add_argument("--plan", required=True, metavar="CSV", help="plan CSV: t_s,x_m,y_m,heading_rad")
    e.add_argument("--out", required=True, metavar="FILE", help="output file")
    e.add_argument("--format", choices=("qgc-plan", "wpl", "geojson", "kml", "csv"), default=None,
                   help="default: from the extension (.plan, .waypoints, .geojson, .kml, .csv)")
    _add_mission_args(e, required=True)
    add_output_options(e, quiet=False)
    e.set_defaults(func=cmd_export)


def _min_speed_parser(sub: Any) -> None:
    m = sub.add_parser("min-speed", help="smallest UAV speed for the required coverage, with "
                                         "the bounds",
                       description="Bisect the UAV speed until the planner covers the required "
                                   "fraction of cells; report the bounds w/f·v_gv (necessary "
                                   "for every cell: a 99.5 % answer may lie below it) and "
                                   "2w/f·v_gv (enough for Conformal on routes in ℙ). When no "
                                   "speed is enough, say whether the plan never sees some "
                                   "cells at any speed.")
    add_corridor_args(m, uav_speed=False)
    m.add_argument("--required-coverage", type=fraction, default=0.995, metavar="FRAC",
                   help="fraction of cells that must be seen in time (default 0.995, the "
                        "thesis's own Table 3.2 convention; 1 = every cell)")
    m.add_argument("--tolerance", default=0.05,
                   type=float_range("tolerance", MIN_TOLERANCE_MPS, MAX_TOLERANCE_MPS),
                   help=f"speed tolerance [m/s], {MIN_TOLERANCE_MPS:g} to {MAX_TOLERANCE_MPS:g} "
                        "(default 0.05)")
    m.add_argument("--max-speed", type=positive("max-speed"), default=None,
                   help="give up above this speed [m/s] (default 4·2w/f·v_gv)")
    m.add_argument("--live", action="store_true",
                   help="the speed for the plan as replay and live fly it: refined decides "
                        "with the route known 3 s before each turn, as live fixes arrive late "
                        "(default off: the offline plan; other planners are the same both ways)")
    m.add_argument("--plot", metavar="PNG", help="write coverage against speed")
    add_view_args(m)
    m.set_defaults(func=cmd_min_speed)


def _bounds_parser(sub: Any) -> None:
    import textwrap

    from aheadcover.theory.keys import PREDICTIVE_KEYS

    keys = "\n".join(textwrap.fill(f"{k}: {v}", width=96, initial_indent="  ",
                                   subsequent_indent="      ") for k, v in PREDICTIVE_KEYS.items())
    b = sub.add_parser("bounds", help="closed-form and numeric speed bounds (ch. 3, ch. 4)",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="known: w/f·v_gv and 2w/f·v_gv; predictive: the deadline-set "
                                   "radii and UAV speeds of ch. 4.",
                       epilog="predictive --json keys, the answer first:\n" + keys)
    which = b.add_subparsers(dest="which", required=True, metavar="{known,predictive}",
                             parser_class=type(b))
    k = which.add_parser("known", help="known route (ch. 3): w/f·v_gv and 2w/f·v_gv",
                         description="The known-route bounds of ch. 3.4: w/f·v_gv is necessary "
                                     "for every cell, 2w/f·v_gv enough for Conformal on routes "
                                     "in ℙ.")
    p = which.add_parser("predictive", help="unknown route (ch. 4): deadline-set radii, speeds",
                         formatter_class=argparse.RawDescriptionHelpFormatter,
                         description="The unknown-route bounds of ch. 4 and appendix A.",
                         epilog="--json keys, the answer first:\n" + keys)
    for q in (k, p):
        q.add_argument("--width", type=positive("width"), required=True,
                       help="corridor width w [m]")
        q.add_argument("--footprint", type=positive("footprint"), required=True,
                       help="footprint side f [m]")
        q.add_argument("--gv-speed", type=positive("gv-speed"), required=True,
                       help="vehicle speed [m/s]")
    p.add_argument("--d-map", type=positive("d-map"), required=True,
                   help="map distance from the vehicle to the deadline [m]")
    p.add_argument("--rho", type=positive("rho"), required=True,
                   help="vehicle minimum turning radius [m]")
    for q in (k, p):
        add_output_options(q, quiet=False)
        q.set_defaults(func=cmd_bounds)


def add_parsers(sub: Any) -> None:
    """Add the known-route commands to the sub-parsers ``sub``."""
    _route_parser(sub)
    _cover_parser(sub)
    _animate_parser(sub)
    _export_parser(sub)
    _min_speed_parser(sub)
    _bounds_parser(sub)
