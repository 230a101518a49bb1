"""Selective coverage (ch. 5) and the OPTW solver: ``selective world|graph|plan``, ``optw solve``."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from aheadcover import defaults as D
from aheadcover.cli.common import Progress, add_output_options, clean, emit, int_range, positive
from aheadcover.cli.common import deadline as command_deadline
from aheadcover.cli.view import add_view_args, check_view_args, write_views, wrote_text
from aheadcover.errors import ParameterError
from aheadcover.limits import MAX_FRAMES, MAX_OBSTACLES, MAX_SEED, MAX_WORKERS

if TYPE_CHECKING:
    from aheadcover.io.frame import LocalFrame
    from aheadcover.routes.rrtstar import RRTStarOptions
    from aheadcover.selective.pipeline import SelectiveParams, SelectiveResult
    from aheadcover.selective.plan import SelectivePlanResult

__all__ = ["OPTW_BACKENDS", "OPTW_FORMATS", "add_parsers", "graph_command", "plan_command",
           "selective_params", "world_command"]

#: optw solve --format and the OPTW backends (aheadcover.optw.io.FORMATS,
#: aheadcover.optw.solvers.BACKENDS; importing the optw package here would cost every command a
#: second of start-up, tests/plans/test_registry.py checks they agree)
OPTW_FORMATS = ("auto", "righini-salani", "json")
OPTW_BACKENDS = ("highs", "cpsat", "gurobi", "dp", "heuristic")


def world_command(obstacles: int, seed: int, out: str | Path, *,
                  plan: bool = True, rrt: RRTStarOptions | None = None) -> dict[str, Any]:
    """``selective world``: a random world (ch. 5.5) written as GeoJSON; returns a summary.

    The world has its RRT* route unless ``plan`` is False; the RRT* seed defaults to ``seed``.
    """
    from aheadcover.routes.rrtstar import RRTStarOptions, plan_route
    from aheadcover.selective.environment import random_environment

    if out is None or not str(out):
        raise ParameterError("selective world needs --out FILE (the world GeoJSON to write)")
    env = random_environment(obstacles, seed)
    info: dict[str, Any] = {}
    if plan:
        res = plan_route(env, rrt or RRTStarOptions(seed=seed))
        env = env.with_route(res.route)
        info = {"route_length_m": res.route.length_m, "rrt_iterations": res.iterations,
                "rrt_stopped_by": res.stopped_by,
                "fillet_radius_m": res.fillet_radius_used_m,
                "route_clearance_m": res.min_clearance_m}
    env.save(out)
    return {"out": str(out), "obstacles": env.n_obstacles, "seed": seed,
            "bounds_m": list(env.bounds_m), "start_m": list(env.start_m),
            "finish_m": list(env.finish_m),
            "start_finish_distance_m": env.start_finish_distance_m, **info}


def graph_command(world: str | Path, params: SelectiveParams | None = None,
                  out: str | Path | None = None, *, plot: str | Path | None = None,
                  progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """``selective graph``: the pipeline on a world file; returns its summary with the file names.

    The pipeline plans a route if the world has none; the graph is written as JSON to ``out``
    and the Fig. 5.5-style figure to ``plot`` if given.
    """
    from aheadcover.selective.environment import Environment
    from aheadcover.selective.pipeline import build_selective_graph

    res = build_selective_graph(Environment.load(world), params, progress=progress)
    if out is not None:
        res.graph.save_json(out)
    if plot is not None:
        from aheadcover.plotting.selective import plot_selective

        plot_selective(res, plot)
    return {**res.summary(), "plot": None if plot is None else str(plot),
            "out": None if out is None else str(out), "world": str(world)}


def plan_command(world: str | Path, params: SelectiveParams | None = None, *,
                 graph: str | Path | None = None, method: str = "optimal",
                 backend: str = "highs", time_limit_s: float = 1000.0, turn_radius_m: float = 1.0,
                 seed: int = 0, plot: str | Path | None = None, animate: str | Path | None = None,
                 frames: int = 60, plan_out: str | Path | None = None,
                 progress: Callable[[str], None] | None = None,
                 deadline: float | None = None,
                 on_plan: Callable[[SelectiveResult, SelectivePlanResult], None] | None = None,
                 frame: LocalFrame | None = None) -> dict[str, Any]:
    """``selective plan``: the selective graph of the world solved, flown and simulated.

    The pipeline on the world with ``params`` — or, with ``graph``, that
    saved graph, the hidden cells recomputed from the world with the parameters stored in it —
    solved, flown with transits of ``turn_radius_m`` and simulated
    (:func:`~aheadcover.selective.plan.plan_selective`); optionally the figure, the GIF and
    the plan CSV. ``deadline`` (a :func:`time.monotonic` time) ends the whole command: the
    solver gets ``time_limit_s`` or what building the graph leaves, whichever is less.
    ``on_plan``, if given, is called with the pipeline's and the plan's results (the
    ``--view-out`` / ``--run-out`` of the command). ``frame``: the WGS84 origin of a world read
    from lon/lat (the figure then has longitude and latitude axes).
    """
    from dataclasses import replace

    import numpy as np

    from aheadcover.errors import check_choice
    from aheadcover.optw.solvers.registry import BACKENDS
    from aheadcover.selective.environment import Environment
    from aheadcover.selective.graph import SelectiveGraph
    from aheadcover.selective.pipeline import build_selective_graph, params_of_graph
    from aheadcover.selective.plan import METHODS, plan_selective

    check_choice("selective method", method, METHODS)
    check_choice("backend", backend, tuple(BACKENDS))  # before the pipeline runs
    env = Environment.load(world)
    loaded = SelectiveGraph.load_json(graph) if graph is not None else None
    stored = params_of_graph(loaded) if loaded is not None else None
    res = build_selective_graph(env, stored or params, progress=progress)
    extra: dict[str, Any] = {}
    if loaded is not None:
        rebuilt = res.graph
        same = (rebuilt.n_vertices == loaded.n_vertices
                and bool(np.allclose(rebuilt.close_s, loaded.close_s))
                and bool(np.allclose(rebuilt.entry_m, loaded.entry_m)))
        res = replace(res, graph=loaded)
        extra = {"graph": str(graph), "graph_matches_world": same}
    if deadline is not None:
        left = deadline - time.monotonic()
        if left < 0.05:
            raise ParameterError(
                f"building the graph took the whole time limit and {max(0.0, -left):.3g} s more; "
                "raise --time-limit")
        time_limit_s = min(time_limit_s, left)
    out = plan_selective(res, method, backend=backend, time_limit_s=time_limit_s,
                         turn_radius_m=turn_radius_m, seed=seed, progress=progress)
    summary = {**out.summary(), **extra, "world": str(world), "vertices": res.graph.n_vertices,
               "sweep_lines": res.graph.n_lines, "travel_model": res.graph.travel_model}
    if plan_out is not None:
        from aheadcover.io.plans import write_plan_csv

        summary["plan_rows"] = write_plan_csv(out.plan, plan_out)
    if plot is not None:
        from aheadcover.plotting.selective import plot_selective_plan

        plot_selective_plan(res, out, plot, frame=frame)
    if animate is not None:
        from aheadcover.plotting.selective import animate_selective_plan

        summary["frames"] = animate_selective_plan(res, out, animate, frames=frames)
    summary["plan_out"] = None if plan_out is None else str(plan_out)
    summary["plot"] = None if plot is None else str(plot)
    summary["animate"] = None if animate is None else str(animate)
    if on_plan is not None:
        on_plan(res, out)
    return summary


def selective_params(args: argparse.Namespace) -> SelectiveParams:
    """The pipeline's parameters from the ``selective`` options."""
    from aheadcover.routes.rrtstar import RRTStarOptions
    from aheadcover.selective.pipeline import SelectiveParams

    return SelectiveParams(cell_m=args.cell, width_m=args.width, d_m=args.d,
                           footprint_m=args.footprint, gv_speed_mps=args.gv_speed,
                           uav_speed_mps=args.uav_speed, step_m=args.step, cutoff=args.cutoff,
                           hull=args.hull, windows=args.windows, travel=args.travel,
                           turn_radius_m=args.turn_radius, visibility=args.visibility,
                           rrt=RRTStarOptions(seed=args.seed))


def _check_selective_view_args(args: argparse.Namespace) -> None:
    """Refuse bad view options, and view options on ``world`` / ``graph``, before any work."""
    check_view_args(args)
    if args.which != "plan" and (args.view_out or args.run_out or args.tiles != "none"):
        raise ParameterError(f"--view-out, --run-out and --tiles are options of selective plan, "
                             f"not of selective {args.which}")


def cmd_selective(args: argparse.Namespace) -> int:
    _check_selective_view_args(args)
    if args.which == "world":
        data = world_command(args.obstacles, args.seed, args.out, plan=not args.no_route)
        text = (f"wrote {args.out}: {data['obstacles']} obstacles, start–finish "
                f"{data['start_finish_distance_m']:.0f} m"
                + (f", route {data['route_length_m']:.0f} m" if "route_length_m" in data else ""))
    else:
        if args.world is None:
            raise ParameterError(f"selective {args.which} needs --world FILE")
        tmp_world: str | None = None
        frame: LocalFrame | None = None
        try:
            if args.geo:
                tmp_world, frame = _local_world_from_geo(args)
            return _selective_on_world(args, tmp_world or args.world, frame)
        finally:
            if tmp_world is not None:
                Path(tmp_world).unlink(missing_ok=True)
    emit(args, clean(data), text)
    return 0


def _local_world_from_geo(args: argparse.Namespace) -> tuple[str, LocalFrame]:
    """Project a WGS84 world to local metres in a temporary file; returns it and the frame."""
    import json as _json
    import tempfile

    from aheadcover.errors import FileFormatError
    from aheadcover.io.frame import LocalFrame
    from aheadcover.io.geojson import geojson_to_local
    from aheadcover.io.inputs import parse_json, read_input_text

    try:
        doc = parse_json(read_input_text(args.world, "world"), str(args.world))
    except ValueError as exc:
        raise FileFormatError(f"{args.world}: not readable GeoJSON ({exc})") from None
    origin = LocalFrame.parse(args.origin) if args.origin else None
    local, frame = geojson_to_local(doc, origin, source=str(args.world))
    tmp = tempfile.NamedTemporaryFile("w", suffix=".geojson", delete=False)
    with tmp:
        _json.dump(local, tmp)
    return tmp.name, frame


def _selective_on_world(args: argparse.Namespace, world: str,
                        frame: LocalFrame | None = None) -> int:
    """``selective graph`` / ``selective plan`` on a world file in local metres.

    ``frame``: the WGS84 origin of a ``--geo`` world (the page is then drawn in lon/lat).
    """
    prog = Progress("building graph" if args.which == "graph" else "planning", not args.quiet,
                    budget_s=args.time_limit if args.which == "plan" else None)
    params = selective_params(args)
    if args.which == "plan":
        got: list[tuple[SelectiveResult, SelectivePlanResult]] = []
        data = plan_command(world, params, graph=args.graph, method=args.method,
                            backend=args.backend, time_limit_s=args.time_limit,
                            deadline=command_deadline(args.time_limit),
                            turn_radius_m=args.turn_radius, seed=args.seed, plot=args.plot,
                            animate=args.animate, frames=args.frames, plan_out=args.plan_out,
                            progress=prog.stage, frame=frame,
                            on_plan=(lambda res, out: got.append((res, out)))
                            if args.view_out or args.run_out else None)
        prog.done()
        if got:
            _write_selective_views(args, *got[0], frame, data)
        var = data.get("max_subgraph_variables")
        text = (f"{data['method']} ({data['status']}): reward {data['reward']:.0f}; "
                f"simulated {data['simulated_covered']:,} of {data['hidden_cells']:,} hidden "
                f"cells covered in time; UAV {data['uav_distance_m']:,.0f} m; "
                f"{data.get('subgraphs') or 1} subgraph(s), max subgraph variables "
                f"{var if var is not None else 'n/a'}; solve {data['solve_time_s']:.1f} s"
                + (f"; LATE by up to {data['lateness_s']:.2f} s at vertices "
                   f"{data['late_vertices']}" if data["lateness_s"] > 1e-6 else "")
                + wrote_text(data))
        emit(args, clean(data), text)
        return 0
    data = graph_command(world, params, args.out, plot=args.plot, progress=prog.stage)
    prog.done()
    text = (f"{data['hidden_cells']:,} hidden cells ({data['hidden_area_m2']:,.0f} m²) in "
            f"{data['polygons']} polygons, {data['sweep_lines']} sweep lines; graph: "
            f"{data['vertices']} vertices, {data['edges']} edges"
            + (f"; wrote {args.out}" if args.out else ""))
    emit(args, clean(data), text)
    return 0


def _write_selective_views(args: argparse.Namespace, res: SelectiveResult,
                           out: SelectivePlanResult, frame: LocalFrame | None,
                           data: dict[str, Any]) -> None:
    """``--run-out`` / ``--view-out`` of a selective plan."""
    from aheadcover.viewer.selective import selective_scene

    p = res.params
    notes = [f"world {Path(args.world).name}, {res.env.n_obstacles} obstacles",
             f"width {p.width_m:g} m", f"d {p.d_m:g} m", f"footprint {p.footprint_m:g} m",
             f"vehicle {p.gv_speed_mps:g} m/s", f"UAV {p.uav_speed_mps:g} m/s",
             f"cells {p.cell_m:g} m", f"{res.graph.travel_model} travel",
             f"turns {out.turn_radius_m:g} m"]
    title = (f"selective plan: {out.method} ({out.status}), reward {out.reward:.0f}, "
             f"{out.simulated_covered} of {out.hidden_cells} hidden cells covered in time")
    write_views(args, lambda: selective_scene(res, out, frame=frame, title=title, notes=notes),
                data)


def cmd_optw(args: argparse.Namespace) -> int:
    from aheadcover.optw.io import benchmark_record, distance_rule, instance_format
    from aheadcover.optw.solve import solve
    from aheadcover.selective.graph import load_instance

    path = Path(args.file)
    fmt = instance_format(path, args.format)
    rule = None
    if fmt == "righini-salani":
        rule = distance_rule(path.name, args.decimals, args.rounding)
        if rule.source == "default" and not args.quiet:
            sys.stderr.write(f"aheadcover: warning: {path.name} is named as no benchmark set "
                             "(c*, r*, rc*: 1 decimal, pr*: 2): its travel times are the exact "
                             "distances; --decimals N truncates them as the benchmarks do\n")
    elif args.decimals is not None or args.rounding is not None:
        raise ParameterError("--decimals and --rounding are for benchmark text files; a JSON "
                             "instance holds its travel times")
    inst = load_instance(path, fmt, *((rule.decimals, rule.rounding) if rule else (None, None)))
    prog = Progress("solving", not args.quiet)
    import time as _time

    t0 = _time.perf_counter()
    sol = solve(inst, backend=args.backend, formulation=args.method, time_limit_s=args.time_limit,
                seed=args.seed, threads=args.threads, deadline=command_deadline(args.time_limit),
                progress=lambda _event: prog((_time.perf_counter() - t0) / args.time_limit))
    prog.done()
    data = benchmark_record(inst, sol) if fmt == "righini-salani" else {
        "instance": str(path), "score": sol.reward, "status": sol.status,
        **{k: v for k, v in sol.to_dict().items() if k != "status"}}
    if rule is not None:
        data["distances"] = rule.as_dict()
    text = (f"{path.name}: score {data['score']:g} ({data['status']}; bound "
            f"{data['bound'] if data['bound'] is not None else '-'}, gap "
            f"{100 * data['gap']:.2f} %)" if data.get("gap") is not None else
            f"{path.name}: score {data['score']:g} ({data['status']})")
    emit(args, clean(data), text + f", {sol.runtime_s:.1f} s with {sol.backend}")
    return 0


def _selective_parser(sub: Any) -> None:
    sl = sub.add_parser("selective", help="obstacles -> hidden regions -> OPTW graph -> flown "
                                          "plan (ch. 5)",
                        description="world: a random world of buildings with an RRT* route "
                                    "(ch. 5.5); graph: the hidden regions of its corridor, sweep "
                                    "lines with time windows, and the OPTW graph (ch. 5.2-5.3); "
                                    "plan: solve the graph (optimal, exact-dnc, dnc30, dnc50; "
                                    "ch. 5.4), fly the tour with Dubins transits and waits, and "
                                    "simulate the hidden cells covered in time (ch. 5.5).")
    sl.add_argument("which", choices=("world", "graph", "plan"))
    sl.add_argument("--obstacles", type=int_range("obstacles", 0, MAX_OBSTACLES), default=50,
                    help=f"world: number of obstacles, 0-{MAX_OBSTACLES} (default 50; thesis "
                         "20-100)")
    sl.add_argument("--seed", type=int_range("seed", 0, MAX_SEED), default=0,
                    help="world and RRT* seed, 0 to 2^32-1 (default 0)")
    sl.add_argument("--no-route", action="store_true", help="world: do not plan the RRT* route")
    sl.add_argument("--world", metavar="FILE", help="graph: world GeoJSON")
    sl.add_argument("--out", metavar="FILE", help="world: GeoJSON out (required); graph: JSON out")
    sl.add_argument("--cell", type=positive("cell"), default=D.SELECTIVE_CELL_M,
                    help=f"cell size [m] (default {D.SELECTIVE_CELL_M:g})")
    sl.add_argument("--width", type=positive("width"), default=D.SELECTIVE_WIDTH_M,
                    help=f"corridor width [m] (default {D.SELECTIVE_WIDTH_M:g})")
    sl.add_argument("--d-map", "--d", dest="d", type=positive("d-map"), default=D.SELECTIVE_D_M,
                    metavar="D", help="map distance from the vehicle to the deadline, ch. 5's d "
                                      f"(as --d-map of cover; --d is the old name) [m] "
                                      f"(default {D.SELECTIVE_D_M:g})")
    sl.add_argument("--footprint", type=positive("footprint"), default=D.SELECTIVE_FOOTPRINT_M,
                    help=f"UAV footprint [m] (default {D.SELECTIVE_FOOTPRINT_M:g})")
    sl.add_argument("--gv-speed", type=positive("gv-speed"), default=D.SELECTIVE_GV_SPEED_MPS,
                    help=f"vehicle speed [m/s] (default {D.SELECTIVE_GV_SPEED_MPS:g})")
    sl.add_argument("--uav-speed", type=positive("uav-speed"), default=D.SELECTIVE_UAV_SPEED_MPS,
                    help=f"UAV speed [m/s] (default {D.SELECTIVE_UAV_SPEED_MPS:g})")
    sl.add_argument("--step", type=positive("step"), default=D.SELECTIVE_STEP_M,
                    help=f"visibility sampling step along the route [m] (default {D.SELECTIVE_STEP_M:g})")
    sl.add_argument("--visibility", choices=("builtin", "cgal"), default="builtin",
                    help="visibility solver: the built-in exact sweep (default) or CGAL "
                         "(needs the 'cgal' extra, pyvispoly; Linux)")
    sl.add_argument("--cutoff", choices=("close", "open"), default="close",
                    help="hidden if unseen before the close time (default) or the open time")
    sl.add_argument("--hull", choices=("convex", "concave"), default="convex",
                    help="hull of each hidden region: convex (default, as the thesis) or concave")
    sl.add_argument("--windows", choices=("thesis", "directed"), default="thesis",
                    help="time windows as printed (5.3.1, default) or exact per direction of "
                         "flight")
    sl.add_argument("--travel", choices=("straight", "dubins"), default="dubins",
                    help="graph travel costs between sweep lines: Dubins paths of --turn-radius "
                         "(default, as the thesis's §2.2: the flown tour, Dubins too, is then "
                         "never late) or straight lines")
    sl.add_argument("--turn-radius", type=positive("turn-radius"), default=D.SELECTIVE_TURN_RADIUS_M,
                    help=f"Dubins turn radius [m] (default {D.SELECTIVE_TURN_RADIUS_M:g}, as the thesis)")
    sl.add_argument("--plot", metavar="PNG", help="graph: write the Fig. 5.5-style figure; "
                                                  "plan: hidden cells covered/missed, lines "
                                                  "and UAV path")
    sl.add_argument("--graph", metavar="FILE", help="plan: solve this graph JSON (from 'selective "
                                                    "graph --out') instead of rebuilding it")
    sl.add_argument("--method", default="optimal",
                    choices=("optimal", "exact-dnc", "dnc30", "dnc50"),
                    help="plan: OPTW method (default optimal)")
    sl.add_argument("--time-limit", type=positive("time-limit"), default=D.SELECTIVE_TIME_LIMIT_S,
                    help="plan: time limit of the whole command [s]; the solver gets what "
                         f"building the graph leaves (default {D.SELECTIVE_TIME_LIMIT_S:g}, the "
                         "thesis's solver budget)")
    sl.add_argument("--backend", default="highs", choices=OPTW_BACKENDS,
                    help="plan: OPTW backend: highs (default), cpsat, dp, gurobi (if installed), heuristic")
    sl.add_argument("--animate", metavar="GIF", help="plan: write a GIF of the flight")
    sl.add_argument("--frames", type=int_range("frames", 1, MAX_FRAMES), default=60,
                    help=f"plan: GIF frames, 1-{MAX_FRAMES} (default 60)")
    sl.add_argument("--plan-out", metavar="CSV",
                    help="plan: write the flown plan: t_s,x_m,y_m,heading_rad")
    sl.add_argument("--geo", action="store_true",
                    help="graph, plan: the world file is WGS84 GeoJSON (lon, lat); projected to "
                         "a local frame at --origin (default: the file's recorded origin or first "
                         "point); plan: the view is then drawn in lon/lat")
    sl.add_argument("--origin", metavar="LAT,LON", help="local origin for --geo")
    add_view_args(sl)
    add_output_options(sl)
    sl.set_defaults(func=cmd_selective)


def _optw_parser(sub: Any) -> None:
    ow = sub.add_parser("optw", help="solve an orienteering problem with time windows",
                        description="Solve an OPTW instance: the Righini–Salani / Cordeau text "
                                    "format of the benchmark sets, an OPTWInstance JSON, or a "
                                    "graph written by 'selective graph --out'.")
    ow.add_argument("action", choices=("solve",))
    ow.add_argument("file", metavar="FILE")
    ow.add_argument("--format", choices=OPTW_FORMATS, default="auto",
                    help="default: JSON for .json, else the benchmark text format")
    ow.add_argument("--backend", choices=OPTW_BACKENDS,
                    default="highs", help="solver (default HiGHS; dp: labelling DP)")
    ow.add_argument("--method", default=None,
                    help="formulation / algorithm: strong (default) or thesis for the MILPs, "
                         "circuit for CP-SAT, dssr (default) or hybrid for dp, lns (default) "
                         "or ils for the heuristic")
    ow.add_argument("--time-limit", type=positive("time-limit"), default=60.0, metavar="S",
                    help="wall-clock limit of the whole command, reading and pre-solve included [s] "
                         "(default 60)")
    ow.add_argument("--threads", type=int_range("threads", 1, MAX_WORKERS), default=2,
                    help=f"solver threads, 1-{MAX_WORKERS} (default 2)")
    ow.add_argument("--seed", type=int_range("seed", 0, MAX_SEED), default=0,
                    help="random seed of the heuristics, 0 to 2^32-1 (default 0)")
    ow.add_argument("--decimals", type=int_range("decimals", 0, 9), default=None, metavar="N",
                    help="benchmark text files: travel times keep N decimals, 0-9 (default from "
                         "the file name as the benchmark sets have it: c*, r*, rc* 1, pr* 2; "
                         "any other name: exact distances)")
    ow.add_argument("--rounding", choices=("truncate", "round", "none"), default=None,
                    help="benchmark text files: distances truncated to --decimals (the sets' "
                         "convention; default with a benchmark name or --decimals), rounded to "
                         "nearest, or exact (none; default for any other name)")
    add_output_options(ow)
    ow.set_defaults(func=cmd_optw)


def add_parsers(sub: Any) -> None:
    """Add ``selective`` and ``optw`` to the sub-parsers ``sub``."""
    _selective_parser(sub)
    _optw_parser(sub)
