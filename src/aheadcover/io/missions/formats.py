"""Mission files: the writers behind :func:`write_mission` (QGC ``.plan``, WPL, GeoJSON, KML, CSV).

Each writer takes a :class:`~aheadcover.io.missions.build.Mission` (built by
:func:`~aheadcover.io.missions.build.mission_items`) and writes it atomically;
:func:`write_mission` picks the writer from the file extension or a format name, and
:func:`export_mission` builds and writes in one call. ``QGC WPL 110`` files are written and
read with pymavlink's ``mavwp``. Format facts and their sources: ``docs/missions-format.md``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from aheadcover.errors import FileFormatError, ParameterError, check_choice
from aheadcover.io.atomic import write_text_atomic
from aheadcover.io.frame import DEG_DECIMALS, LocalFrame
from aheadcover.io.inputs import read_input_bytes
from aheadcover.io.kml import KmlDocument
from aheadcover.io.missions.build import (
    FIRMWARE_TYPES,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    VEHICLE_TYPES,
    FloatArray,
    Mission,
    MissionItem,
    MissionOptions,
    mission_items,
)
from aheadcover.plans.plan import Plan

#: Export formats and the file extensions that select them.
FORMATS = ("qgc-plan", "wpl", "geojson", "kml", "csv")
EXTENSIONS = {".plan": "qgc-plan", ".waypoints": "wpl", ".wpl": "wpl", ".txt": "wpl",
              ".geojson": "geojson", ".json": "geojson", ".kml": "kml", ".csv": "csv"}


# ---------------------------------------------------------------------- QGroundControl .plan
def _json_num(v: float) -> float | None:
    """QGC writes NaN params as JSON null (JsonHelper: "Null type signals a NaN")."""
    return None if math.isnan(v) else float(v)


def qgc_plan_dict(mission: Mission) -> dict[str, Any]:
    """The mission as a QGroundControl Plan file object (file version 1, mission version 2).

    Keys as QGC's "Plan File Format" page documents and as ``MissionItem::save``
    and ``SimpleMissionItem::save`` write them: each item is a ``SimpleItem``
    with ``autoContinue``, ``command``, ``doJumpId`` (its sequence number, from 1;
    home is 0), ``frame``, ``params`` (7 values; NaN as null); items with a
    position also carry ``Altitude``, ``AltitudeMode`` (1 = relative to home) and
    ``AMSLAltAboveTerrain`` (null).
    """
    items = []
    for seq, it in enumerate(mission.items, start=1):
        d: dict[str, Any] = {}
        if it.has_position:
            d.update({"AMSLAltAboveTerrain": None, "Altitude": it.alt_m, "AltitudeMode": 1})
        d.update({
            "autoContinue": bool(it.autocontinue),
            "command": int(it.command),
            "doJumpId": seq,
            "frame": int(it.frame),
            "params": [_json_num(p) for p in it.params] + ([it.lat_deg, it.lon_deg, it.alt_m]
                                                           if it.has_position else [0, 0, 0]),
            "type": "SimpleItem",
        })
        items.append(d)
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "aheadcover",
        "mission": {
            "cruiseSpeed": mission.speed_mps,
            "firmwareType": FIRMWARE_TYPES[mission.firmware],
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": mission.speed_mps,
            "items": items,
            "plannedHomePosition": [mission.home_lat_deg, mission.home_lon_deg,
                                    mission.home_alt_m],
            "vehicleType": VEHICLE_TYPES[mission.vehicle],
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }


def write_qgc_plan(mission: Mission, path: str | Path) -> None:
    """Write a QGroundControl ``.plan`` file (JSON), atomically."""
    write_text_atomic(path, json.dumps(qgc_plan_dict(mission), indent=4, allow_nan=False) + "\n")


# ---------------------------------------------------------------------- QGC WPL 110
def _wpl_messages(mission: Mission) -> list[Any]:
    from pymavlink import mavutil

    def msg(seq: int, frame: int, cmd: int, current: int, p: Sequence[float], x: float,
            y: float, z: float) -> Any:
        args = [0, 0, seq, frame, cmd, current, 1, *(float(v) for v in p), x, y, z]
        if mavutil.mavlink20():
            args.append(0)  # MAV_MISSION_TYPE_MISSION
        return mavutil.mavlink.MAVLink_mission_item_message(*args)

    out = [msg(0, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, 1, (0, 0, 0, 0), mission.home_lat_deg,
               mission.home_lon_deg, mission.home_alt_m)]
    for seq, it in enumerate(mission.items, start=1):
        out.append(msg(seq, it.frame, it.command, 0, it.params, it.lat_deg, it.lon_deg, it.alt_m))
    return out


def write_wpl(mission: Mission, path: str | Path) -> None:
    """Write a ``QGC WPL 110`` waypoint file with pymavlink's ``mavwp``, atomically.

    Row 0 is home (``MAV_FRAME_GLOBAL``, altitude AMSL), rows 1… the mission items.
    pymavlink formats numbers with ``%f``: positions are rounded to 1e-6 deg
    (≤ 0.11 m).
    """
    from pymavlink import mavwp

    loader = mavwp.MAVWPLoader()
    for m in _wpl_messages(mission):
        loader.add(m)
    with tempfile.TemporaryDirectory(prefix="aheadcover-wpl-") as tmp:
        tmp_path = Path(tmp) / "mission.waypoints"
        loader.save(str(tmp_path))
        text = tmp_path.read_text(encoding="utf-8")
    write_text_atomic(path, text)


def read_wpl(path: str | Path) -> list[Any]:
    """Mission items of a ``QGC WPL`` file, read with pymavlink's ``mavwp`` (row 0 = home).

    Returns pymavlink ``MISSION_ITEM`` messages (``seq``, ``frame``, ``command``,
    ``param1``–``param4``, ``x`` = lat, ``y`` = lon, ``z`` = alt).
    """
    from pymavlink import mavwp

    path = Path(path)
    read_input_bytes(path, "waypoint")  # a regular file under the size cap, before mavwp reads it
    loader = mavwp.MAVWPLoader()
    try:
        loader.load(str(path))
    except (mavwp.MAVWPError, ValueError, OSError) as exc:
        msg = getattr(exc, "message", None) or str(exc)
        raise FileFormatError(f"{path}: {msg}") from None
    return [loader.wp(i) for i in range(loader.count())]


# ---------------------------------------------------------------------- GeoJSON, KML, CSV
def mission_geojson_dict(mission: Mission) -> dict[str, Any]:
    """The mission as a WGS84 GeoJSON FeatureCollection.

    One LineString of the plan waypoints (``[lon, lat, alt above home]``), then
    a Point per position item and for home, with the command, hold time and
    planned time in the properties.
    """
    wps = mission.plan_waypoints()
    r = DEG_DECIMALS
    line = [[round(it.lon_deg, r), round(it.lat_deg, r), it.alt_m] for it in wps]
    feats: list[dict[str, Any]] = [{
        "type": "Feature",
        "properties": {"kind": "mission_path", "altitude_m": mission.altitude_m,
                       "altitude_reference": "home", "speed_mps": mission.speed_mps,
                       "max_chord_error_m": mission.max_chord_error_m,
                       "plan_distance_m": mission.plan_distance_m,
                       "plan_duration_s": mission.plan_duration_s},
        "geometry": {"type": "LineString", "coordinates": line}},
        {"type": "Feature", "properties": {"kind": "home", "seq": 0,
                                           "alt_amsl_m": mission.home_alt_m},
         "geometry": {"type": "Point", "coordinates": [round(mission.home_lon_deg, r),
                                                       round(mission.home_lat_deg, r)]}}]
    for seq, it in enumerate(mission.items, start=1):
        if not it.has_position:
            continue
        feats.append({"type": "Feature",
                      "properties": {"kind": it.kind, "seq": seq, "command": it.name,
                                     "hold_s": it.hold_s,
                                     "t_s": None if math.isnan(it.t_s) else it.t_s},
                      "geometry": {"type": "Point", "coordinates": [
                          round(it.lon_deg, r), round(it.lat_deg, r), it.alt_m]}})
    return {"type": "FeatureCollection", "features": feats,
            "aheadcover:origin": [mission.frame.lat0_deg, mission.frame.lon0_deg,
                                  mission.frame.alt0_m]}


def write_mission_geojson(mission: Mission, path: str | Path) -> None:
    """Write :func:`mission_geojson_dict` atomically."""
    write_text_atomic(path, json.dumps(mission_geojson_dict(mission), allow_nan=False))


def write_mission_kml(mission: Mission, path: str | Path) -> None:
    """Write the mission as KML: the waypoint path (``relativeToGround``) and key points.

    Points: home, the first and last plan waypoint, every wait, every camera
    switch. KML's ``relativeToGround`` is above the terrain below each point, a
    close stand-in for "above home" over flat ground.
    """
    doc = KmlDocument("aheadcover mission",
                      f"altitude {mission.altitude_m:g} m above home, speed "
                      f"{mission.speed_mps:g} m/s, max chord error {mission.max_chord_error_m:g} m")
    wps = mission.plan_waypoints()
    doc.add_linestring([[it.lon_deg, it.lat_deg] for it in wps], name="mission path",
                       alt_m=[it.alt_m for it in wps], altitude_mode="relativeToGround")
    doc.add_point(mission.home_lon_deg, mission.home_lat_deg, "home")
    last_pos: MissionItem | None = None
    for seq, it in enumerate(mission.items, start=1):
        if it.has_position:
            last_pos = it
            if it.kind == "wait" or it is wps[0] or it is wps[-1]:
                label = f"{seq}: wait {it.hold_s:.1f} s" if it.kind == "wait" else f"{seq}"
                doc.add_point(it.lon_deg, it.lat_deg, label, f"t = {it.t_s:.2f} s",
                              it.alt_m, "relativeToGround")
        elif it.kind in ("camera_on", "camera_off") and last_pos is not None:
            doc.add_point(last_pos.lon_deg, last_pos.lat_deg, f"{seq}: {it.kind}",
                          f"t = {it.t_s:.2f} s", last_pos.alt_m, "relativeToGround")
    doc.write(path)


CSV_HEADER = ("seq", "command", "name", "frame", "param1", "param2", "param3", "param4",
              "lat_deg", "lon_deg", "alt_m", "kind", "t_s", "x_m", "y_m")


def write_mission_csv(mission: Mission, path: str | Path) -> None:
    """Write one CSV row per item (row ``seq = 0`` is home, altitude AMSL), atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_HEADER)
    d = DEG_DECIMALS
    w.writerow([0, MAV_CMD_NAV_WAYPOINT, "HOME", MAV_FRAME_GLOBAL, 0, 0, 0, 0,
                f"{mission.home_lat_deg:.{d}f}", f"{mission.home_lon_deg:.{d}f}",
                f"{mission.home_alt_m:.3f}", "home", "", f"{mission.home_xy_m[0]:.6f}",
                f"{mission.home_xy_m[1]:.6f}"])
    for seq, it in enumerate(mission.items, start=1):
        pos = it.has_position
        w.writerow([seq, it.command, it.name, it.frame, *(f"{p:g}" for p in it.params),
                    f"{it.lat_deg:.{d}f}" if pos else "", f"{it.lon_deg:.{d}f}" if pos else "",
                    f"{it.alt_m:.3f}" if pos else "", it.kind,
                    "" if math.isnan(it.t_s) else f"{it.t_s:.6f}",
                    f"{it.x_m:.6f}" if pos else "", f"{it.y_m:.6f}" if pos else ""])
    write_text_atomic(path, buf.getvalue())


# ---------------------------------------------------------------------- one call
def format_for_path(path: str | Path, fmt: str | None = None) -> str:
    """The export format named by ``fmt``, or chosen by the extension of ``path``."""
    if fmt is not None:
        return check_choice("mission format", fmt, FORMATS)
    suffix = Path(path).suffix.lower()
    if suffix not in EXTENSIONS:
        raise ParameterError(f"cannot tell the mission format from {suffix or 'no extension'!r}"
                             f" of {path}; use one of {', '.join(sorted(EXTENSIONS))} or give "
                             "--format")
    return EXTENSIONS[suffix]


def write_mission(mission: Mission, path: str | Path, fmt: str | None = None) -> str:
    """Write ``mission`` in ``fmt`` (default: from the extension); return the format used."""
    fmt = format_for_path(path, fmt)
    {"qgc-plan": write_qgc_plan, "wpl": write_wpl, "geojson": write_mission_geojson,
     "kml": write_mission_kml, "csv": write_mission_csv}[fmt](mission, path)
    return fmt


def export_mission(plan: Plan | FloatArray, frame: LocalFrame, path: str | Path,
                   fmt: str | None = None, *, altitude_m: float,
                   options: MissionOptions | None = None) -> Mission:
    """Build the mission of ``plan`` and write it to ``path``.

    Parameters
    ----------
    plan : Plan or (N, 4) array
        A plan, or plan CSV rows (see :func:`~aheadcover.io.missions.build.mission_items`).
    frame : LocalFrame
        The frame of the plan's local metres (e.g. ``LocalFrame.parse(--origin)``).
    path : path
        Output file.
    fmt : {'qgc-plan', 'wpl', 'geojson', 'kml', 'csv'}, optional
        Default from the extension: ``.plan``, ``.waypoints`` (or ``.wpl``,
        ``.txt``), ``.geojson``/``.json``, ``.kml``, ``.csv``.
    altitude_m : float
        Flight altitude above home [m].
    options : MissionOptions, optional
        How the items are built (default ``MissionOptions()``).

    Returns
    -------
    Mission
        What was written.
    """
    fmt = format_for_path(path, fmt)  # fail before building
    mission = mission_items(plan, frame, altitude_m, options)
    write_mission(mission, path, fmt)
    return mission
