"""Mission export: a timed local plan as MAVLink mission items, in QGC, WPL, GeoJSON, KML, CSV.

Two modules: :mod:`~aheadcover.io.missions.build` turns a plan into format-neutral
:class:`MissionItem` s (waypoints, waits, speed and camera commands; options in a
:class:`MissionOptions`), and :mod:`~aheadcover.io.missions.formats` writes a
:class:`Mission` as a QGroundControl ``.plan``, a ``QGC WPL 110`` file, GeoJSON, KML or
CSV. Format facts and their sources: ``docs/missions-format.md``.
"""

from aheadcover.io.missions.build import (
    CAMERA_SPANS,
    DEFAULT_CAMERA_LABELS,
    DEFAULT_MAX_CHORD_ERROR_M,
    DEFAULT_MIN_WAIT_S,
    Mission,
    MissionItem,
    MissionOptions,
    arc_chord_count,
    mission_items,
)
from aheadcover.io.missions.formats import (
    EXTENSIONS,
    FORMATS,
    export_mission,
    format_for_path,
    mission_geojson_dict,
    qgc_plan_dict,
    read_wpl,
    write_mission,
    write_mission_csv,
    write_mission_geojson,
    write_mission_kml,
    write_qgc_plan,
    write_wpl,
)

__all__ = [
    "CAMERA_SPANS",
    "DEFAULT_CAMERA_LABELS",
    "DEFAULT_MAX_CHORD_ERROR_M",
    "DEFAULT_MIN_WAIT_S",
    "EXTENSIONS",
    "FORMATS",
    "Mission",
    "MissionItem",
    "MissionOptions",
    "arc_chord_count",
    "export_mission",
    "format_for_path",
    "mission_geojson_dict",
    "mission_items",
    "qgc_plan_dict",
    "read_wpl",
    "write_mission",
    "write_mission_csv",
    "write_mission_geojson",
    "write_mission_kml",
    "write_qgc_plan",
    "write_wpl",
]
