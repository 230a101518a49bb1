"""Scenario files: one TOML file describes a whole run (``aheadcover run scenario.toml``).

A scenario names a command and gives its options as keys — every CLI flag is a key, with
dashes written as underscores (``--gv-speed 5`` is ``gv_speed = 5``; a switch such as
``--json`` is ``json = true``; positional arguments use their names: ``kind``, ``name``,
``which``). The file is checked against the command's own argument parser, so the CLI and
the file share one set of options, types and allowed values, and a scenario run is exactly
the CLI run it spells out. Relative paths are taken relative to the scenario file.
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path
from typing import Any

from aheadcover.errors import FileFormatError, ParameterError
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.inputs import parse_toml, read_input_text

#: Option keys whose values are file paths (resolved relative to the scenario file).
PATH_KEYS = {"route", "world", "out", "plot", "plan_out", "mission_out", "plan", "store"}
#: Commands a scenario may not run.
NOT_IN_SCENARIOS = {"run", "init"}

EXAMPLE = '''\
# aheadcover scenario: a command and its options. Every flag of `aheadcover COMMAND --help`
# is a key here, with dashes written as underscores; switches are true/false; relative paths
# are relative to this file. Run it with:  aheadcover run {name}

command = "cover"            # one of: cover, min-speed, animate, route, bounds, reproduce, …

# the ground vehicle and its corridor (thesis ch. 3.5: w = 400 m, f = 100 m, v_gv = 5 m/s)
route = "route.geojson"      # GeoJSON (WGS84 lon/lat), GPX, KML, CSV lat,lon or x_m,y_m
width = 400.0                # corridor width w [m]
footprint = 100.0            # UAV footprint side f [m]
gv_speed = 5.0               # ground-vehicle speed [m/s]
d_map = 500.0                # vehicle-to-deadline distance [m]

# the UAV and its planner
uav_speed = 32.0             # [m/s]
planner = "conformal"        # conformal | trimmed | refined | lawnmower
# lookahead = 200.0          # route known beyond the deadline [m] (default 2·footprint)
orientation = "heading"      # footprint turns with the UAV (heading) or stays north-up (north)

# simulation and outputs
cell = 2.0                   # cell size [m]
plot = "out/coverage.png"
plan_out = "out/plan.csv"
view_out = "out/run.html"    # the run as one HTML page: open it in a browser
json = true
'''


def _actions(sub: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    return {a.dest: a for a in sub._actions
            if a.dest not in ("help",) and not isinstance(a, argparse._HelpAction)}


def scenario_argv(path: str | Path, parser: argparse.ArgumentParser) -> list[str]:
    """The command line a scenario file stands for, after checking every key."""
    path = Path(path)
    try:
        data = parse_toml(read_input_text(path, "scenario"), str(path))
    except tomllib.TOMLDecodeError as exc:
        raise FileFormatError(f"{path} is not valid TOML: {exc}") from None
    command = data.pop("command", None)
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    allowed = sorted(set(subparsers.choices) - NOT_IN_SCENARIOS)
    if not isinstance(command, str) or command not in allowed:
        raise ParameterError(f"{path}: key 'command' must be one of {', '.join(allowed)}, "
                             f"got {command!r}")
    sub = subparsers.choices[command]
    actions = _actions(sub)
    positional = [a for a in sub._actions if not a.option_strings and a.dest != "help"]
    argv = [command]
    for a in positional:
        if a.dest not in data:
            if a.required:
                raise ParameterError(f"{path}: command '{command}' needs key '{a.dest}'")
            continue
        argv.append(_value(path, a.dest, data.pop(a.dest), a))
    for key, value in data.items():
        act = actions.get(key)
        if act is None or not act.option_strings:
            keys = sorted(k for k, a in actions.items() if a.option_strings and k != "help")
            raise ParameterError(f"{path}: unknown key '{key}' for command '{command}'; allowed: "
                                 + ", ".join(keys))
        flag = act.option_strings[-1]
        if isinstance(act, argparse._StoreTrueAction):
            if not isinstance(value, bool):
                raise ParameterError(f"{path}: key '{key}' must be true or false, got {value!r}")
            if value:
                argv.append(flag)
            continue
        argv += [flag, _value(path, key, value, act)]
    return argv


def _value(path: Path, key: str, value: Any, act: argparse.Action) -> str:
    if isinstance(value, bool) or not isinstance(value, str | int | float):
        raise ParameterError(f"{path}: key '{key}' must be a string or a number, got "
                             f"{type(value).__name__} {value!r}")
    text = str(value)
    if key in PATH_KEYS and isinstance(value, str) and not Path(text).is_absolute():
        text = str(path.parent / text)
    if act.type is not None and callable(act.type):
        try:
            act.type(text)
        except (argparse.ArgumentTypeError, ValueError, TypeError) as exc:
            raise ParameterError(f"{path}: key '{key}': {exc}") from None
    if act.choices is not None and text not in act.choices:
        raise ParameterError(f"{path}: key '{key}' must be one of "
                             + ", ".join(repr(c) for c in act.choices) + f", got {value!r}")
    return text


def write_example(out: str | Path, force: bool = False) -> list[str]:
    """Write an example scenario (and the route it uses) to ``out``; return the files."""
    from aheadcover.defaults import DEMO_ORIGIN
    from aheadcover.io.frame import LocalFrame
    from aheadcover.io.routes import write_route
    from aheadcover.routes.generators import thesis_route

    out = Path(out)
    route = out.parent / "route.geojson"
    for p in (out, route):
        if p.exists() and not force:
            raise ParameterError(f"{p} exists; use --force to overwrite")
    write_route(thesis_route("r400"), route, frame=LocalFrame(*DEMO_ORIGIN))  # RFC 7946
    write_text_atomic(out, EXAMPLE.format(name=out.name))
    return [str(out), str(route)]
