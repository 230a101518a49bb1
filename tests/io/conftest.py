"""Shared fixtures for the io tests: a real place, test plans, WGS84 test inputs, and the real
.plan consumer.

The independent reader of QGroundControl ``.plan`` files is MAVSDK's C++ importer
(``MissionRaw::import_qgroundcontrol_mission``, ``src/mavsdk/plugins/mission_raw/
mission_import.cpp``), reached through the ``mavsdk`` 4.x wheel, which bundles
``libcmavsdk.so`` and needs no ``mavsdk_server`` and no network. Its plugin
needs a ``System``, so the fixture opens a ``raw://`` connection (bytes passed
by hand) and feeds it one HEARTBEAT made with pymavlink: MAVSDK then discovers
an autopilot in-process and the importer runs on the file as MAVSDK would for a
real vehicle. For an ArduPilot heartbeat MAVSDK inserts the planned home as item 0.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from aheadcover.geometry.corridor import Corridor
from aheadcover.geometry.route import Route
from aheadcover.io.frame import LocalFrame
from aheadcover.plans.conformal import ConformalPlanner
from aheadcover.plans.plan import Plan

#: PX4's SITL home on the Zürich Irchel campus (QGC's own doc example uses it).
ZURICH = (47.3977419, 8.5455938, 488.0)


@pytest.fixture(scope="session")
def zurich() -> LocalFrame:
    return LocalFrame(*ZURICH)


@pytest.fixture(scope="session")
def straight_plan() -> Plan:
    return ConformalPlanner().plan(Corridor(Route.straight(2000), 400, 5, 100), 25)


@pytest.fixture(scope="session")
def curved_route() -> Route:
    return Route.from_primitives([("straight", 800), ("arc", 800, np.pi / 3), ("straight", 500)])


@pytest.fixture(scope="session")
def curved_plan(curved_route: Route) -> Plan:
    return ConformalPlanner().plan(Corridor(curved_route, 400, 5, 100), 25)


# ---------------------------------------------------------------------- WGS84 test inputs
def _ring(radius_m: float, n: int = 72) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.stack([radius_m * np.cos(a), radius_m * np.sin(a)], axis=-1)


@pytest.fixture(scope="session")
def ring() -> Callable[..., np.ndarray]:
    """``ring(radius_m, n=72)``: ``n`` points on a circle about the origin [m]."""
    return _ring


@pytest.fixture
def drawn_route_lonlat() -> np.ndarray:
    """A road-like polyline near Zürich drawn in degrees (not through LocalFrame)."""
    lat0, lon0 = 47.3977419, 8.5455938
    s = np.linspace(0.0, 1500.0, 61)
    north = s
    east = 150.0 * np.sin(s / 500.0)
    return np.stack([lon0 + east / (111_320.0 * math.cos(math.radians(lat0))),
                     lat0 + north / 111_132.0], axis=-1)


def _write_geojson_line(path: Path, coords: list[list[float]], wrap: str = "feature") -> None:
    geom = {"type": "LineString", "coordinates": coords}
    obj: dict = geom
    if wrap == "feature":
        obj = {"type": "Feature", "properties": {}, "geometry": geom}
    elif wrap == "collection":
        obj = {"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {}, "geometry": {"type": "Point",
                                                               "coordinates": coords[0]}},
            {"type": "Feature", "properties": {}, "geometry": geom}]}
    path.write_text(json.dumps(obj))


@pytest.fixture(scope="session")
def write_geojson_line() -> Callable[..., None]:
    """``write_geojson_line(path, coords, wrap)``: a LineString, bare, as a Feature or in a
    FeatureCollection after a Point (``wrap`` = 'bare', 'feature', 'collection')."""
    return _write_geojson_line


def _heartbeat(autopilot: int) -> bytes:
    from pymavlink.dialects.v20 import common as mav

    class _Sink:
        def write(self, _b: bytes) -> None:
            pass

    link = mav.MAVLink(_Sink(), srcSystem=1, srcComponent=1)
    return link.heartbeat_encode(mav.MAV_TYPE_QUADROTOR, autopilot, 0, 0,
                                 mav.MAV_STATE_STANDBY).pack(link)


@pytest.fixture(scope="session")
def mavsdk_import() -> Iterator[Callable[[Path, str], list[Any]]]:
    """``f(path, autopilot)`` → MAVSDK ``MissionRaw.MissionItem`` list of a .plan file.

    ``autopilot`` is ``'px4'`` or ``'ardupilot'`` (the heartbeat MAVSDK sees).
    """
    mavsdk = pytest.importorskip("mavsdk", minversion="4.0")
    from mavsdk import logging as mlog
    from mavsdk import mavsdk as msdk
    from mavsdk.component_type import ComponentType
    from mavsdk.plugins.mission_raw.mission_raw import MissionRaw
    from pymavlink.dialects.v20 import common as mav

    mlog.log_subscribe(lambda *_a: True)  # keep MAVSDK's log off the test output
    autopilots = {"px4": mav.MAV_AUTOPILOT_PX4, "ardupilot": mav.MAV_AUTOPILOT_ARDUPILOTMEGA}
    instances: dict[str, Any] = {}

    def system_for(autopilot: str) -> Any:
        if autopilot not in instances:
            sdk = msdk.Mavsdk(msdk.Configuration.create_with_component_type(
                ComponentType.GROUND_STATION))
            result = sdk.add_any_connection("raw://")
            assert result == mavsdk.ConnectionResult.SUCCESS, result
            sdk.subscribe_raw_bytes_to_be_sent(lambda _b: None)
            hb = _heartbeat(autopilots[autopilot])
            deadline = time.monotonic() + 10.0
            while sdk.system_count() == 0 and time.monotonic() < deadline:
                sdk.pass_received_raw_bytes(hb)
                time.sleep(0.05)
            systems = sdk.get_systems()
            assert systems, "MAVSDK did not discover the heartbeat's system"
            instances[autopilot] = (sdk, systems[0], MissionRaw(systems[0]))
        return instances[autopilot][2]

    def do_import(path: Path, autopilot: str = "px4") -> list[Any]:
        data = system_for(autopilot).import_qgroundcontrol_mission(str(path))
        return list(data.mission_items)

    yield do_import
    for sdk, *_ in instances.values():
        sdk.destroy()
    mlog.log_unsubscribe()
