"""``aheadcover view``, and the ``--view-out`` / ``--run-out`` options other commands share."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

from aheadcover.cli.common import emit
from aheadcover.errors import ParameterError

#: ``--tiles`` names (anything else must be a URL template with {z}, {x}, {y}).
TILE_NAMES = ("none", "osm")
_MISSION_SUFFIXES = (".plan", ".waypoints", ".txt")
TILES_HELP = ("map background of a WGS84 page: none (default: a plain background, the page "
              "makes no request), osm (OpenStreetMap tiles) or a tile URL template with "
              "{z}/{x}/{y}; tiles are fetched only when the browser is online and one loads")


def _tiles(value: str | None) -> str | None:
    from aheadcover.viewer.html import OSM_TILES

    if value is None or value == "none":
        return None
    if value == "osm":
        return OSM_TILES
    if not all(k in value for k in ("{z}", "{x}", "{y}")) or not value.startswith(
            ("http://", "https://")):
        raise ParameterError(f"--tiles must be none, osm or an http(s) URL template with {{z}}, "
                             f"{{x}} and {{y}}, got {value!r}")
    return value


def _check_html_path(path: str | None, option: str) -> None:
    if path is not None and Path(path).suffix.lower() not in (".html", ".htm"):
        raise ParameterError(f"{option} {path}: write the view as a .html file")


def add_view_args(p: argparse.ArgumentParser) -> None:
    """``--view-out``, ``--run-out`` and ``--tiles`` on a command that makes a run."""
    p.add_argument("--view-out", metavar="HTML",
                   help="write the run as one self-contained HTML page (open it in a browser; "
                        "no server, no network needed); default none")
    p.add_argument("--run-out", metavar="FILE",
                   help="write the run file that 'aheadcover view' turns into a page later "
                        "(NumPy .npz); default none")
    p.add_argument("--tiles", metavar="none|osm|URL", default="none",
                   help=TILES_HELP)


def check_view_args(args: argparse.Namespace) -> None:
    """Refuse bad view options before any planning."""
    _check_html_path(getattr(args, "view_out", None), "--view-out")
    _tiles(getattr(args, "tiles", None))


def write_views(args: argparse.Namespace, build: Callable[[], Any], data: dict[str, Any]) -> None:
    """Write ``--run-out`` and ``--view-out`` of the scene ``build()`` makes; record them in ``data``.

    Nothing is built unless one is asked for. A run with nothing to show (a selective world
    without hidden cells, a live run that gave the UAV nothing) writes neither: the command's
    result still stands, so that is a warning (and ``view_skipped``), not an error after all
    the work.
    """
    if not (getattr(args, "run_out", None) or getattr(args, "view_out", None)):
        return
    import sys

    from aheadcover.errors import FileFormatError
    from aheadcover.viewer.runfile import validate

    try:
        scene = build()
        validate(scene, "the run")
    except FileFormatError as exc:
        data["view_skipped"] = str(exc)
        sys.stderr.write(f"aheadcover: warning: no view or run file written: {exc}\n")
        return
    if getattr(args, "run_out", None):
        from aheadcover.viewer.runfile import save_run

        save_run(scene, args.run_out)
        data["run_out"] = str(args.run_out)
    if getattr(args, "view_out", None):
        from aheadcover.viewer.html import write_html

        data["view_bytes"] = write_html(scene, args.view_out, _tiles(args.tiles))
        data["view_out"] = str(args.view_out)


def wrote_text(data: dict[str, Any]) -> str:
    """The lines naming the run file and page written, for a command's text output."""
    lines = []
    if "run_out" in data:
        lines.append(f"\nwrote run file: {data['run_out']}")
    if "view_out" in data:
        lines.append(f"\nwrote view: {data['view_out']} ({data['view_bytes'] / 1e6:.1f} MB)")
    return "".join(lines)


def cmd_view(args: argparse.Namespace) -> int:
    """``aheadcover view RESULT --out HTML``: a run file or a mission file → one page."""
    from aheadcover.viewer.html import write_html
    from aheadcover.viewer.runfile import load_run
    from aheadcover.viewer.scene import mission_file_scene

    _check_html_path(args.out, "--out")
    tiles = _tiles(args.tiles)
    if Path(args.result).suffix.lower() in _MISSION_SUFFIXES:
        scene = mission_file_scene(args.result)
    else:
        scene = load_run(args.result)
    size = write_html(scene, args.out, tiles)
    data = {"result": str(args.result), "kind": scene.kind, "view_out": str(args.out),
            "view_bytes": size, "wgs84": scene.frame is not None}
    emit(args, data, f"{scene.kind} view of {args.result}" + wrote_text(data))
    return 0


def add_parsers(sub: Any) -> None:
    """Add the ``view`` command."""
    v = sub.add_parser("view", help="turn a run file or a mission into one HTML page",
                       description="Write one self-contained HTML page of a run (a run file "
                                   "from --run-out of cover, min-speed, selective plan, replay "
                                   "or live) or of a mission file (.plan, .waypoints): a time "
                                   "slider and a play button, the cells by state, the UAV, "
                                   "the vehicle and the deadline; a mission's items in order "
                                   "with their commands.")
    v.add_argument("result", metavar="RESULT",
                   help="run file (.npz, from --run-out) or mission file (.plan, .waypoints)")
    v.add_argument("--out", metavar="HTML", required=True, help="the page to write (.html)")
    v.add_argument("--tiles", metavar="none|osm|URL", default="none", help=TILES_HELP)
    v.add_argument("--json", action="store_true", help="print one JSON object; default text")
    v.set_defaults(func=cmd_view)
