"""A fake vehicle for the live-link tests: MAVSDK's real MAVLink stack, configured as an autopilot.

The ``mavsdk`` 4.x wheel bundles ``libcmavsdk.so`` and is driven in-process through ctypes: no
``mavsdk_server``, no network beyond 127.0.0.1. The vehicle sends to ``127.0.0.1:PORT``
(MAVSDK ``udpout://``); the ground-station side (pymavlink) listens with
``udpin:127.0.0.1:PORT`` and its replies go back to the vehicle's source port.

What MAVSDK does by itself: it sends HEARTBEAT (MAV_TYPE_GENERIC, MAV_AUTOPILOT_GENERIC) at
1 Hz and PING. What the vehicle exposes:

* :meth:`FakeVehicle.publish_position` / :meth:`FakeVehicle.publish_gps` — TelemetryServer:
  GLOBAL_POSITION_INT, GPS_RAW_INT;
* :attr:`FakeVehicle.missions`, :attr:`FakeVehicle.current_items` — MissionRawServer: the
  missions uploaded to it (it asks for the items with MISSION_REQUEST_INT and ACKs), the
  current-item changes (MISSION_SET_CURRENT; MAVSDK also reports item 0 after every upload);
* :attr:`FakeVehicle.setpoints`, :meth:`FakeVehicle.messages` — MavlinkDirect subscribed to
  every message of a ground station. MAVSDK only knows a ground station after its first
  HEARTBEAT; the subscription is attached a few ms later (:meth:`FakeVehicle.wait_for_gcs`), and
  what the station sent before that is not seen.

Callbacks run on MAVSDK's threads, so everything they record is behind one lock.
"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Callable
from types import TracebackType
from typing import Any

from mavsdk import logging as mlog
from mavsdk import mavsdk as msdk
from mavsdk.component_type import ComponentType
from mavsdk.connection_result import ConnectionResult
from mavsdk.plugins.mavlink_direct.mavlink_direct import MavlinkDirect
from mavsdk.plugins.mission_raw_server.mission_raw_server import (
    MissionRawServer,
    MissionRawServerResult,
)
from mavsdk.plugins.telemetry_server.telemetry_server import (
    FixType,
    GpsInfo,
    Heading,
    Position,
    RawGps,
    TelemetryServer,
    VelocityNed,
)

SETPOINT = "SET_POSITION_TARGET_GLOBAL_INT"
MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID = 6, 8
#: The fields of a MissionRawServer item, as recorded in :attr:`FakeVehicle.missions`.
ITEM_FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3",
               "param4", "x", "y", "z", "mission_type")


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that was free a moment ago (bind to port 0, read it, close)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_until(condition: Callable[[], object], timeout_s: float, step_s: float = 0.005) -> bool:
    """Poll ``condition`` until it is true (→ True) or ``timeout_s`` passed (→ False)."""
    deadline = time.monotonic() + timeout_s
    while True:
        if condition():
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(step_s)


def _quiet_mavsdk_log() -> None:
    # One subscription per process: replacing it while MAVSDK logs from another thread could
    # free the trampoline it is running.
    if getattr(mlog, "_log_callback_ref", None) is None:
        mlog.log_subscribe(lambda *_a: True)


def heartbeat(conn: Any) -> None:
    """Send one GCS HEARTBEAT on ``conn``."""
    conn.mav.heartbeat_send(MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, 0)


def connect(vehicle: FakeVehicle, conn: Any, *, gcs: bool = True, timeout_s: float = 5.0) -> None:
    """Make ``conn`` (pymavlink ``udpin``) and ``vehicle`` know each other.

    Waits for the vehicle's first message on ``conn`` (``udpin`` replies to the last sender, so
    it cannot send before), sends a HEARTBEAT and, with ``gcs``, waits until the vehicle's
    MavlinkDirect listens to this station. Raises TimeoutError if that takes over ``timeout_s``.
    """
    deadline = time.monotonic() + timeout_s
    while conn.recv_match(blocking=True, timeout=0.05) is None:
        if time.monotonic() > deadline:
            raise TimeoutError(f"nothing arrived from the fake vehicle on port {vehicle.port}")
        vehicle.publish_position(0.0, 0.0)
    heartbeat(conn)
    if gcs and not vehicle.wait_for_gcs(max(deadline - time.monotonic(), 0.5), conn.mav.srcSystem):
        raise TimeoutError(f"the fake vehicle did not see ground station {conn.mav.srcSystem}")


class FakeVehicle:
    """A vehicle made of MAVSDK's real MAVLink stack, configured as an autopilot.

    It sends to 127.0.0.1:port (MAVSDK ``udpout://127.0.0.1:PORT``); the GCS side (pymavlink)
    listens with ``udpin:127.0.0.1:PORT``.

    Parameters
    ----------
    port : int
        The UDP port the ground station listens on.
    system_id : int
        The vehicle's MAVLink system id (its component is 1, the autopilot).
    mission_server : bool
        Run MAVSDK's MissionRawServer (accept mission uploads).
    listen_setpoints : bool
        Attach MavlinkDirect to every ground station that appears; without it
        :attr:`setpoints` and :meth:`messages` stay empty.
    """

    def __init__(self, port: int, system_id: int, *, mission_server: bool = True,
                 listen_setpoints: bool = True) -> None:
        _quiet_mavsdk_log()
        self.port, self.system_id = port, system_id
        self._lock = threading.Lock()
        self._messages: dict[str, list[dict[str, Any]]] = {}
        self._missions: list[list[dict[str, Any]]] = []
        self._mission_errors: list[str] = []
        self._current: list[int] = []
        self._direct: dict[int, tuple[Any, MavlinkDirect]] = {}  # GCS system id → (System, plugin)
        self._closed = False
        self._stop = threading.Event()
        self._new_system = threading.Event()
        self._attacher: threading.Thread | None = None
        self._cfg = msdk.Configuration.create_with_component_type(ComponentType.AUTOPILOT)
        self._cfg.system_id = system_id
        self._sdk = msdk.Mavsdk(self._cfg)
        try:
            result = self._sdk.add_any_connection(f"udpout://127.0.0.1:{port}")
            if result != ConnectionResult.SUCCESS:
                raise RuntimeError(f"MAVSDK cannot send to 127.0.0.1:{port}: {result!r}")
            component = self._sdk.server_component()
            self._telemetry = TelemetryServer(component)
            if mission_server:
                self._mission = MissionRawServer(component)
                self._mission.subscribe_incoming_mission(self._on_mission)
                self._mission.subscribe_current_item_changed(self._on_current)
            if listen_setpoints:
                self._sdk.subscribe_on_new_system(lambda _ud: self._new_system.set())
                self._attacher = threading.Thread(target=self._attach_loop, daemon=True,
                                                  name=f"FakeVehicle-{system_id}-attach")
                self._attacher.start()
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ telemetry out
    def publish_position(self, lat_deg: float, lon_deg: float, rel_alt_m: float = 0.0, *,
                         abs_alt_m: float = 500.0, vn_mps: float = 0.0, ve_mps: float = 0.0,
                         heading_deg: float = float("nan")) -> None:
        """Send one GLOBAL_POSITION_INT (TelemetryServer.publish_position)."""
        self._telemetry.publish_position(Position(lat_deg, lon_deg, abs_alt_m, rel_alt_m),
                                         VelocityNed(vn_mps, ve_mps, 0.0), Heading(heading_deg))

    def publish_gps(self, fix_type: int, lat_deg: float, lon_deg: float) -> None:
        """Send one GPS_RAW_INT (TelemetryServer.publish_raw_gps), 10 satellites."""
        raw = RawGps(timestamp_us=int(time.monotonic() * 1e6), latitude_deg=lat_deg,
                     longitude_deg=lon_deg, absolute_altitude_m=500.0, hdop=1.0, vdop=1.0)
        self._telemetry.publish_raw_gps(raw, GpsInfo(10, FixType(fix_type)))

    # ------------------------------------------------------------------ what arrived
    @property
    def setpoints(self) -> list[dict[str, Any]]:
        """Every SET_POSITION_TARGET_GLOBAL_INT received: its fields (as MAVSDK parsed them; NaN
        arrives as None) plus ``rx_monotonic_s``, ``system_id`` and ``component_id``."""
        return self.messages(SETPOINT)

    def messages(self, name: str) -> list[dict[str, Any]]:
        """Every message called ``name`` (e.g. ``'HEARTBEAT'``) received from a ground station."""
        with self._lock:
            return [dict(m) for m in self._messages.get(name, [])]

    @property
    def missions(self) -> list[list[dict[str, Any]]]:
        """Every mission uploaded to the MissionRawServer, each a list of items (:data:`ITEM_FIELDS`)."""
        with self._lock:
            return [[dict(item) for item in mission] for mission in self._missions]

    @property
    def mission_errors(self) -> list[str]:
        """The MissionRawServerResult names of the uploads that did not succeed."""
        with self._lock:
            return list(self._mission_errors)

    @property
    def current_items(self) -> list[int]:
        """The MissionRawServer's current-item changes, in order (seq of the item)."""
        with self._lock:
            return list(self._current)

    @property
    def gcs_ids(self) -> list[int]:
        """The ground stations' system ids MavlinkDirect is attached to."""
        with self._lock:
            return sorted(self._direct)

    def wait_for_gcs(self, timeout_s: float = 5.0, system_id: int | None = None) -> bool:
        """Wait until MavlinkDirect listens to a ground station (``system_id``, or any)."""
        return wait_until(lambda: (system_id in self.gcs_ids) if system_id is not None
                          else bool(self.gcs_ids), timeout_s)

    # ------------------------------------------------------------------ MAVSDK callbacks
    def _attach_loop(self) -> None:
        while not self._stop.is_set():
            self._new_system.wait(0.05)
            self._new_system.clear()
            if self._stop.is_set():
                return
            with self._lock:
                known = len(self._direct)
            if self._sdk.system_count() <= known:
                continue
            for system in self._sdk.get_systems():
                sid = system.get_system_id()
                with self._lock:
                    if sid in self._direct:
                        continue
                direct = MavlinkDirect(system)
                direct.subscribe_message("", self._on_message)
                with self._lock:
                    self._direct[sid] = (system, direct)

    def _on_message(self, msg: Any, _user_data: Any) -> None:
        rx = time.monotonic()
        try:
            fields = json.loads(msg.fields_json)
        except ValueError:
            fields = {"fields_json": msg.fields_json}
        fields.update(rx_monotonic_s=rx, system_id=msg.system_id, component_id=msg.component_id)
        with self._lock:
            self._messages.setdefault(msg.message_name, []).append(fields)

    def _on_mission(self, result: Any, plan: Any, _user_data: Any) -> None:
        if result != MissionRawServerResult.SUCCESS:
            with self._lock:
                self._mission_errors.append(MissionRawServerResult(result).name)
            return
        items = [{f: getattr(it, f) for f in ITEM_FIELDS} for it in plan.mission_items]
        with self._lock:
            self._missions.append(items)

    def _on_current(self, item: Any, _user_data: Any) -> None:
        with self._lock:
            self._current.append(int(item.seq))

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Destroy the MAVSDK instance (idempotent)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._stop.set()
        self._new_system.set()
        if self._attacher is not None:
            self._attacher.join(5.0)
        self._sdk.destroy()  # also destroys its systems, server component and their plugins
        self._cfg.destroy()

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` ran."""
        return self._closed

    def __enter__(self) -> FakeVehicle:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
