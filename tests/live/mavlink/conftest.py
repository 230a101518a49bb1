"""Fixtures for the live MAVLink link tests: pymavlink (MAVLink 2) ground stations and
:class:`~live.mavlink.vehicle.FakeVehicle` s, all on 127.0.0.1, all closed after each test."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from mavsdk import mavsdk as msdk
from mavsdk.component_type import ComponentType
from mavsdk.plugins.action_server.action_server import ActionServer, AllowableFlightModes
from mavsdk.plugins.telemetry_server.telemetry_server import TelemetryServer

from aheadcover.live.mavlink.endpoint import Endpoint
from live.mavlink.vehicle import FakeVehicle, connect, free_udp_port

GCS_SYSTEM, GCS_COMPONENT = 255, 190


@pytest.fixture
def mavutil() -> Iterator[Any]:
    """pymavlink's ``mavutil`` on MAVLink 2, the common dialect, for one test (then as before:
    pymavlink picks the wire protocol from the environment, for the whole process)."""
    from pymavlink import mavutil as mu

    dialect, env = mu.current_dialect, os.environ.get("MAVLINK20")
    os.environ["MAVLINK20"] = "1"
    mu.set_dialect("common")
    yield mu
    if env is None:
        del os.environ["MAVLINK20"]
    else:
        os.environ["MAVLINK20"] = env
    mu.set_dialect(dialect)


@pytest.fixture
def gcs(mavutil: Any) -> Iterator[Callable[..., Any]]:
    """``gcs(port=None, system_id=255)`` → a pymavlink ``udpin:127.0.0.1:PORT`` connection (a
    fresh port if None; the port is ``conn.listen_port``), closed after the test."""
    conns: list[Any] = []

    def make(port: int | None = None, system_id: int = GCS_SYSTEM) -> Any:
        port = free_udp_port() if port is None else port
        conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=system_id,
                                          source_component=GCS_COMPONENT)
        conn.listen_port = port
        conns.append(conn)
        return conn

    yield make
    for conn in conns:
        conn.close()


@pytest.fixture
def vehicle_link(gcs: Callable[..., Any]) -> Iterator[Callable[..., tuple[FakeVehicle, Any]]]:
    """``vehicle_link(system_id=7, **FakeVehicle options)`` → (vehicle, connected GCS connection);
    the vehicles are closed after the test."""
    vehicles: list[FakeVehicle] = []

    def make(system_id: int = 7, **kwargs: Any) -> tuple[FakeVehicle, Any]:
        conn = gcs()  # listening before the vehicle starts sending
        vehicle = FakeVehicle(conn.listen_port, system_id, **kwargs)
        vehicles.append(vehicle)
        connect(vehicle, conn, gcs=kwargs.get("listen_setpoints", True))
        return vehicle, conn

    yield make
    for vehicle in vehicles:
        vehicle.close()


@pytest.fixture
def px4_like() -> Iterator[tuple[Endpoint, list[tuple[str, Any]], Any]]:
    """A MAVSDK autopilot (system 2) with an ActionServer that accepts arming and every mode."""
    port = free_udp_port()
    cfg = msdk.Configuration.create_with_component_type(ComponentType.AUTOPILOT)
    cfg.system_id = 2
    sdk = msdk.Mavsdk(cfg)
    assert sdk.add_any_connection(f"udpout://127.0.0.1:{port}") == 0
    comp = sdk.server_component()
    act, tele = ActionServer(comp), TelemetryServer(comp)
    act.set_armable(True, True)
    act.set_allowable_flight_modes(AllowableFlightModes(True, True, True, True, True, True, True))
    got: list[tuple[str, Any]] = []
    act.subscribe_arm_disarm(lambda _r, d, _u: got.append(("arm", d.arm)))
    act.subscribe_flight_mode_change(lambda _r, mode, _u: got.append(("mode", mode)))
    ep = Endpoint(f"udpin:127.0.0.1:{port}", "UAV")
    try:
        yield ep, got, tele
    finally:
        ep.close()
        sdk.destroy()
